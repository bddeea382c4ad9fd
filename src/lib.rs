//! `dad`: DAgger system identification with Data as Demonstrator (Venkatraman et al.,
//! *Improved Learning of Dynamics Models for Control*, ISER 2016).
#![warn(missing_docs)]

pub mod config;
pub mod control;
pub mod dad;
pub mod data;
pub mod learn;
pub mod rng;
pub mod system;
pub mod task;
