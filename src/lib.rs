//! `dad`: DAgger system identification with Data as Demonstrator (Venkatraman et al.,
//! *Improved Learning of Dynamics Models for Control*, ISER 2016).
//!
//! The data flow, in the order a run takes it:
//!
//! ```text
//! config::load + config::validate   TOML → ExperimentSpec (system, task, learner, controller)
//! runner::run                       one scheduler (rayon) for `dad run` and every sweep point:
//!                                   the expert, one job per trial, the references
//!   trial::TrialData                the data both methods of a trial share
//!   dagger::run                     DAgger: collect → learn (dad/mod.rs: Alg. 1, roll-outs in
//!                                   dad/rollouts/) → synthesize (control/) → evaluate
//! output, store                     trials.csv, curves.csv, config.toml, summary; `done` last
//! sweep                             `dad sweep`/`dad merge`: seeds × grid, shards, resume
//! report                            `dad report`: result folders → REPORT.md, claims judged
//! ```
//!
//! Every fit — a DAgger iteration's, `dad fit`'s, the diagnosis's — goes through
//! `dad::Fitter` (plain, the split's null control, or DaD with one split rule).
//!
//! On logged data instead of a simulator (`dad fit`, `eval`, `predict`, `simulate`):
//! `trajio` (the trajectory CSV) → `commands::fit` (the learner with and without DaD) →
//! `model_file` (saved models) → `commands::{eval, predict}`; `demo` rebuilds the authors'
//! DaD demo data set.
#![warn(missing_docs)]

pub mod check;
pub mod commands;
pub mod config;
pub mod control;
pub mod dad;
pub mod dagger;
pub mod data;
pub mod demo;
pub mod diagnose;
pub mod error;
pub mod experiment;
pub mod interrupt;
pub mod kind;
pub mod learn;
pub mod lock;
pub mod model_file;
pub mod output;
pub mod planar;
pub mod plot;
pub mod pool;
pub mod profile;
pub mod registry;
pub mod report;
pub mod rng;
pub mod rollout;
pub mod runner;
pub mod simd;
pub mod stats;
pub mod store;
pub mod sweep;
pub mod system;
pub mod table;
pub mod task;
pub mod trajio;
pub mod trial;
pub mod verdict;

pub use error::Error;
