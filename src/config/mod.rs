//! Experiment configuration (TOML): schema, overrides and validation.

pub mod check;
