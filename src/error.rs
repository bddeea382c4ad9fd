//! The library's error type: every command-level function ([`crate::experiment::run`],
//! [`crate::commands`], [`crate::sweep`]) returns [`Error`]. Each variant says whether the
//! input was at fault (found before any result is written) or the run failed; the binary
//! maps that to its exit code (`src/cli/`), the library knows no exit codes.

use crate::config::ConfigError;
use crate::sweep::SweepError;

/// A command's failure: bad input, or a failure while running.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A bad config or `--set` override (bad input).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Bad arguments, data or files, or an unusable output folder, found before any result
    /// is written (bad input).
    #[error("{0}")]
    Input(String),
    /// A failure while running or writing results.
    #[error("{0}")]
    Run(String),
    /// A `dad sweep` or `dad merge` failure (either kind: [`SweepError::is_input`]).
    #[error(transparent)]
    Sweep(#[from] SweepError),
}

impl Error {
    /// Whether the input was at fault (nothing was written), rather than the run.
    pub fn is_input(&self) -> bool {
        match self {
            Error::Config(_) | Error::Input(_) => true,
            Error::Run(_) => false,
            Error::Sweep(e) => e.is_input(),
        }
    }
}
