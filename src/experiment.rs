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

/// The embedded default experiment, run by `dad run` without a config: `configs/baxter.toml`,
/// the Baxter arm (Fig. 5), in which DAgger learns a policy within a few per cent of the
/// expert's cost in every trial, in seconds — so the first run shows the loop working (and,
/// in the same summary, what DaD does to it).
pub const DEFAULT_CONFIG: &str = include_str!("../configs/baxter.toml");

/// How messages name the embedded default.
pub const DEFAULT_LABEL: &str = "<embedded configs/baxter.toml>";

/// `dad run` settings (the command line's are in the binary, `src/cli/`).
#[derive(Debug, Clone, Default)]
pub struct RunArgs {
    /// The config files, run together on one pool; empty: the embedded [`DEFAULT_CONFIG`].
    pub configs: Vec<PathBuf>,
    /// Output folder of one config (`None`: `results/<experiment.name>`); with several,
    /// the folder holding one folder per config, named after its file (`OUT/<file stem>`).
    pub out: Option<PathBuf>,
    /// Overrides, applied to every config: `experiment.trials=2`.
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
        None => config::load_str(DEFAULT_LABEL, DEFAULT_CONFIG, set)?,
    };
    Ok(config::validate::validate(cfg, &source)?)
}

/// One experiment of a `dad run`: its spec and its output folder.
struct Planned {
    spec: ExperimentSpec,
    /// The config file (for messages).
    config: PathBuf,
    out: PathBuf,
}

/// The specs and output folders of `args`: every config loaded and validated, every
/// folder distinct, before anything is written.
fn plan(args: &RunArgs) -> Result<Vec<Planned>, Error> {
    let configs: Vec<Option<&Path>> = if args.configs.is_empty() {
        vec![None]
    } else {
        args.configs.iter().map(|c| Some(c.as_path())).collect()
    };
    let several = configs.len() > 1;
    let mut planned: Vec<Planned> = Vec::with_capacity(configs.len());
    for config in configs {
        let spec = load_spec(config, &args.set)?;
        let own = PathBuf::from("results").join(&spec.config.experiment.name);
        let out = match (&args.out, config) {
            (Some(dir), Some(path)) if several => {
                dir.join(path.file_stem().unwrap_or(path.as_os_str()))
            }
            (Some(dir), _) => dir.clone(),
            (None, _) => own,
        };
        if let Some(other) = planned.iter().find(|p| p.out == out) {
            return Err(Error::Input(format!(
                "{}: two configs would write into this folder ({} and {}); give each its own \
                 experiment.name or run them apart",
                out.display(),
                other.config.display(),
                config.unwrap_or(Path::new("<embedded>")).display()
            )));
        }
        let config = config.unwrap_or(Path::new("<embedded>")).to_path_buf();
        planned.push(Planned { spec, config, out });
    }
    Ok(planned)
}

/// Runs `dad run`: every config on one rayon pool (the sweep's scheduler), each written to
/// its folder as soon as its last job ends. Returns the text for stdout (each summary and
/// folder, in the order of the configs; empty when `quiet`).
///
/// # Errors
/// [`Error::Config`] or [`Error::Input`] before anything is written; [`Error::Run`] when a
/// run panicked (the others are still written) or its files cannot be written.
pub fn run(args: &RunArgs) -> Result<String, Error> {
    let planned = plan(args)?;
    let files = store::run_files(args.save_trajectories);
    for p in &planned {
        check_output_dir(&p.out, &p.spec, &files, args.force)?;
    }
    if args.threads == Some(0) {
        return Err(Error::Input("--threads: must be >= 1".into()));
    }
    // One process per folder; re-checked under the lock, and a finished run is not redone.
    let mut locks = Vec::with_capacity(planned.len());
    let mut texts: Vec<Option<String>> = vec![None; planned.len()];
    let mut todo = Vec::new();
    for (i, p) in planned.iter().enumerate() {
        std::fs::create_dir_all(&p.out).map_err(|e| {
            Error::Input(format!(
                "{}: cannot create the output folder: {e}",
                p.out.display()
            ))
        })?;
        let lock = crate::lock::Lock::try_acquire(&p.out.join(crate::lock::LOCK_FILE))
            .map_err(|e| Error::Input(e.to_string()))?;
        locks.push(lock);
        check_output_dir(&p.out, &p.spec, &files, args.force)?;
        // Done only when `done` lists every file asked for: a run finished without
        // --save-trajectories is redone when they are asked for.
        if store::status(&p.out, p.spec.hash, &files) == store::Status::Done {
            texts[i] = Some(format!(
                "{}results in {} (already complete)\n",
                std::fs::read_to_string(p.out.join("summary.txt")).unwrap_or_default(),
                p.out.display()
            ));
        } else {
            todo.push(i);
        }
    }
    if !todo.is_empty() {
        let written = run_planned(args, &planned, &todo)?;
        for (i, text) in written {
            texts[i] = Some(text);
        }
    }
    drop(locks);
    if args.quiet {
        return Ok(String::new());
    }
    Ok(texts.into_iter().flatten().collect())
}

/// Runs the experiments `todo` of `planned` on one pool and writes each (every file,
/// trajectories.csv included, then `done` listing them). Returns each one's summary text.
fn run_planned(
    args: &RunArgs,
    planned: &[Planned],
    todo: &[usize],
) -> Result<Vec<(usize, String)>, Error> {
    crate::interrupt::install().map_err(|e| Error::Run(format!("cannot handle Ctrl-C: {e}")))?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .map_err(|e| Error::Run(format!("cannot start the thread pool: {e}")))?;
    let specs: Vec<&ExperimentSpec> = todo.iter().map(|&i| &planned[i].spec).collect();
    let total: usize = specs
        .iter()
        .map(|s| {
            let e = &s.config.experiment;
            e.trials * e.methods.len() * e.iterations
        })
        .sum();
    let bar = runner::progress_bar(total as u64, args.quiet);
    let experts = crate::trial::ExpertCache::new();
    let options = runner::RunOptions {
        experts: &experts,
        keep_trajectories: args.save_trajectories,
    };
    let texts = std::sync::Mutex::new(Vec::new());
    let failed = pool.install(|| {
        runner::run_points_with(&specs, &bar, options, |j, result| {
            let p = &planned[todo[j]];
            store::prepare(&p.out).map_err(|e| Error::Run(e.to_string()))?;
            store::write(&p.out, &p.spec, &result, args.save_trajectories)
                .map_err(|e| Error::Run(e.to_string()))?;
            let text = format!(
                "{}results in {}\n",
                output::summary(&result, &p.spec),
                p.out.display()
            );
            texts
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner)
                .push((todo[j], text));
            Ok::<(), Error>(())
        })
    })?;
    if let Some(line) = crate::profile::report() {
        eprint!("{line}");
    }
    if let Some((j, why)) = failed.first() {
        let out = planned[todo[*j]].out.display();
        let others = if failed.len() > 1 {
            format!(" ({} of {} runs failed)", failed.len(), todo.len())
        } else {
            String::new()
        };
        return Err(Error::Run(format!(
            "{out}: {why}; nothing was written{others}"
        )));
    }
    Ok(texts
        .into_inner()
        .unwrap_or_else(std::sync::PoisonError::into_inner))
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
