//! `dad run`: one experiment from its config to its results folder. Loads and validates
//! the config (or the embedded default), refuses a folder holding another config's results,
//! takes the folder's lock, skips a run already done, runs it as a one-point sweep on the
//! scheduler `dad sweep` uses ([`crate::runner`]) and writes the files, `done` last
//! ([`crate::store`]).
//!
//! A panic inside the run (a bug) is caught and returned as [`Error::Run`] (nothing is
//! written, so the same command retries), as for each point of `dad sweep`.

use std::path::{Path, PathBuf};

use crate::config::{self, ExperimentSpec};
use crate::error::Error;
use crate::{output, runner, store};

/// The embedded default experiment (`configs/cartpole.toml`), run by `dad run` without a config.
pub const DEFAULT_CONFIG: &str = include_str!("../configs/cartpole.toml");

/// `dad run` settings (the command line's are in the binary, `src/cli/`).
#[derive(Debug, Clone, Default)]
pub struct RunArgs {
    /// The config file; `None`: the embedded [`DEFAULT_CONFIG`].
    pub config: Option<PathBuf>,
    /// Output folder (`None`: `results/<experiment.name>`).
    pub out: Option<PathBuf>,
    /// Overrides: `experiment.trials=2`.
    pub set: Vec<String>,
    /// Worker threads (`None`: all cores).
    pub threads: Option<usize>,
    /// No progress bar, no summary.
    pub quiet: bool,
    /// Write into an output folder that holds results of a different config.
    pub force: bool,
    /// Also write trajectories.csv: every trajectory collected on the true system.
    pub save_trajectories: bool,
}

/// Loads and validates a config file, or the embedded default.
///
/// # Errors
/// [`Error::Config`] for any config problem.
pub fn load_spec(path: Option<&Path>, set: &[String]) -> Result<ExperimentSpec, Error> {
    let (cfg, source) = match path {
        Some(p) => config::load(p, set)?,
        None => config::load_str("<embedded configs/cartpole.toml>", DEFAULT_CONFIG, set)?,
    };
    Ok(config::validate::validate(cfg, &source)?)
}

/// Runs `dad run`; returns the text for stdout (the summary and the folder; empty when
/// `quiet`).
///
/// # Errors
/// [`Error::Config`] or [`Error::Input`] before anything is written; [`Error::Run`] when a
/// run panicked or its files cannot be written.
pub fn run(args: &RunArgs) -> Result<String, Error> {
    let spec = load_spec(args.config.as_deref(), &args.set)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&spec.config.experiment.name));
    let files = store::run_files(args.save_trajectories);
    check_output_dir(&out, &spec, &files, args.force)?;
    if args.threads == Some(0) {
        return Err(Error::Input("--threads: must be >= 1".into()));
    }
    // One process per folder; re-checked under the lock, and a finished run is not redone.
    std::fs::create_dir_all(&out).map_err(|e| {
        Error::Input(format!(
            "{}: cannot create the output folder: {e}",
            out.display()
        ))
    })?;
    let _lock = crate::lock::Lock::try_acquire(&out.join(crate::lock::LOCK_FILE))
        .map_err(|e| Error::Input(e.to_string()))?;
    check_output_dir(&out, &spec, &files, args.force)?;
    // Done only when `done` lists every file asked for: a run finished without
    // --save-trajectories is redone when they are asked for.
    if store::status(&out, spec.hash, &files) == store::Status::Done {
        if args.quiet {
            return Ok(String::new());
        }
        return Ok(format!(
            "{}results in {} (already complete)\n",
            std::fs::read_to_string(out.join("summary.txt")).unwrap_or_default(),
            out.display()
        ));
    }
    crate::interrupt::install().map_err(|e| Error::Run(format!("cannot handle Ctrl-C: {e}")))?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .map_err(|e| Error::Run(format!("cannot start the thread pool: {e}")))?;
    let e = &spec.config.experiment;
    let bar = runner::progress_bar(
        (e.trials * e.methods.len() * e.iterations) as u64,
        args.quiet,
    );
    let result = pool
        .install(|| runner::run(&spec, &bar, args.save_trajectories))
        .map_err(|failed| {
            Error::Run(format!("{}: {failed}; nothing was written", out.display()))
        })?;
    // Every file, trajectories.csv included, then `done` listing them.
    store::prepare(&out).map_err(|e| Error::Run(e.to_string()))?;
    store::write(&out, &spec, &result, args.save_trajectories)
        .map_err(|e| Error::Run(e.to_string()))?;
    if let Some(line) = crate::profile::report() {
        eprint!("{line}");
    }
    if args.quiet {
        return Ok(String::new());
    }
    Ok(format!(
        "{}results in {}\n",
        output::summary(&result, &spec.config.experiment.name),
        out.display()
    ))
}

/// Refuses a folder holding results of a different config (unless `force`).
fn check_output_dir(
    out: &Path,
    spec: &ExperimentSpec,
    files: &[&str],
    force: bool,
) -> Result<(), Error> {
    store::check(out, spec.hash, files, force)
        .map(|_| ())
        .map_err(|e| Error::Input(e.to_string()))
}
