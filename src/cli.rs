//! The command line (clap derive) and what each command does.

use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};

use crate::config::{self, ConfigError, ExperimentSpec};
use crate::{output, runner, store};

/// The embedded default experiment (`configs/cartpole.toml`), run by `dad run` without a config.
pub const DEFAULT_CONFIG: &str = include_str!("../configs/cartpole.toml");

/// dad: DAgger system identification with Data as Demonstrator (Venkatraman et al. 2016).
#[derive(Debug, Parser)]
#[command(name = "dad", version, about)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// `dad <command>`.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run an experiment (the embedded cartpole config when CONFIG is omitted).
    Run(RunArgs),
    /// List every registered system, learner, controller and exploration policy.
    List,
    /// Parse and check a config, print it resolved (defaults filled in); run nothing.
    Validate {
        /// The config file.
        config: PathBuf,
        /// Override a key: `--set experiment.trials=2`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Run one experiment per point of seeds × grid, then combine them (sweep.csv, summary.csv).
    Sweep(crate::sweep::SweepArgs),
    /// Combine a sharded sweep's finished points into sweep.csv and summary.csv.
    Merge(crate::sweep::MergeArgs),
    /// Fit a learner without and with DaD on a trajectory file; save both models.
    Fit(crate::commands::fit::FitArgs),
    /// Multi-step and per-horizon error of a saved model on a trajectory file.
    Eval(crate::commands::eval::EvalArgs),
    /// A saved model's roll-outs from each trajectory's x_0, next to the truth.
    Predict(crate::commands::predict::PredictArgs),
    /// Replay each trajectory's x_0 and controls through a simulator.
    Simulate(crate::commands::simulate::SimulateArgs),
    /// Judge the paper's claims from finished result folders: REPORT.md.
    Report(crate::report::ReportArgs),
    /// Why learned models' LQR do or do not hold the goal: plain vs DaD fits on each
    /// method's data, closed-loop spectral radius on the true system.
    Diagnose(crate::diagnose::DiagnoseArgs),
    /// Draw each finished experiment's learning curves as SVG charts.
    Plot(crate::plot::PlotArgs),
}

/// `dad run` arguments.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The config file; omitted, the embedded cartpole experiment runs.
    pub config: Option<PathBuf>,
    /// Output folder (default `results/<experiment.name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override a key: `--set experiment.trials=2` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar, no summary on stdout.
    #[arg(long)]
    pub quiet: bool,
    /// Write into an output folder that holds results of a different config.
    #[arg(long)]
    pub force: bool,
    /// Also write trajectories.csv: every trajectory collected on the true system.
    #[arg(long)]
    pub save_trajectories: bool,
}

/// A failure with its exit code: 2 for bad input, 1 for a failure while running.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad config, arguments or input files (exit 2).
    #[error(transparent)]
    Input(#[from] ConfigError),
    /// Bad usage found after parsing (exit 2).
    #[error("{0}")]
    Usage(String),
    /// A failure while running or writing results (exit 1).
    #[error("{0:#}")]
    Run(anyhow::Error),
    /// A `dad sweep` or `dad merge` failure (its own exit code).
    #[error(transparent)]
    Sweep(#[from] crate::sweep::SweepError),
}

impl CliError {
    /// The process exit code.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) | CliError::Usage(_) => 2,
            CliError::Run(_) => 1,
            CliError::Sweep(e) => e.exit_code(),
        }
    }
}

/// Loads and validates a config file, or the embedded default.
///
/// # Errors
/// [`CliError::Input`] for any config problem.
pub fn load_spec(path: Option<&Path>, set: &[String]) -> Result<ExperimentSpec, CliError> {
    let (cfg, source) = match path {
        Some(p) => config::load(p, set)?,
        None => config::load_str("<embedded configs/cartpole.toml>", DEFAULT_CONFIG, set)?,
    };
    Ok(config::validate::validate(cfg, &source)?)
}

/// Runs the parsed command.
///
/// # Errors
/// [`CliError`] with the exit code to use.
pub fn dispatch(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::List => {
            for e in crate::registry::entries() {
                println!("{:<12} {:<14} {}", e.kind, e.name, e.about);
                for line in e.defaults.lines() {
                    println!("    {line}");
                }
            }
            Ok(())
        }
        Command::Validate { config, set } => {
            let spec = load_spec(Some(&config), &set)?;
            print!("{}", spec.resolved_toml);
            Ok(())
        }
        Command::Run(args) => run(args),
        Command::Sweep(args) => Ok(crate::sweep::run(args)?),
        Command::Merge(args) => Ok(crate::sweep::merge_command(args)?),
        Command::Fit(args) => crate::commands::fit::run(args),
        Command::Eval(args) => crate::commands::eval::run(args),
        Command::Predict(args) => crate::commands::predict::run(args),
        Command::Simulate(args) => crate::commands::simulate::run(args),
        Command::Diagnose(args) => {
            let spec = load_spec(Some(&args.config), &args.set)?;
            let (header, rows) = crate::diagnose::diagnose(&spec, args.iteration)
                .map_err(|e| CliError::Usage(format!("{}: {e}", args.config.display())))?;
            print!("{}", crate::diagnose::render(&header, &rows));
            Ok(())
        }
        Command::Report(args) => match crate::report::run(&args) {
            Ok(path) => {
                println!("report: {}", path.display());
                Ok(())
            }
            Err(e @ crate::report::ReportError::Write(_)) => {
                Err(CliError::Run(anyhow::anyhow!("{e}")))
            }
            Err(e) => Err(CliError::Usage(e.to_string())),
        },
        Command::Plot(args) => match crate::plot::run(&args) {
            Ok(paths) => {
                for p in paths {
                    println!("{}", p.display());
                }
                Ok(())
            }
            Err(e @ crate::plot::PlotError::Write(_)) => Err(CliError::Run(anyhow::anyhow!("{e}"))),
            Err(e) => Err(CliError::Usage(e.to_string())),
        },
    }
}

fn run(args: RunArgs) -> Result<(), CliError> {
    let spec = load_spec(args.config.as_deref(), &args.set)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&spec.config.experiment.name));
    let files = store::run_files(args.save_trajectories);
    check_output_dir(&out, &spec, &files, args.force)?;
    if args.threads == Some(0) {
        return Err(CliError::Usage("--threads: must be >= 1".into()));
    }
    // One process per folder; re-checked under the lock, and a finished run is not redone.
    std::fs::create_dir_all(&out).map_err(|e| {
        CliError::Usage(format!(
            "{}: cannot create the output folder: {e}",
            out.display()
        ))
    })?;
    let _lock = crate::lock::Lock::try_acquire(&out.join(crate::lock::LOCK_FILE))
        .map_err(|e| CliError::Usage(e.to_string()))?;
    check_output_dir(&out, &spec, &files, args.force)?;
    // Done only when `done` lists every file asked for: a run finished without
    // --save-trajectories is redone when they are asked for.
    if store::status(&out, spec.hash, &files) == store::Status::Done {
        if !args.quiet {
            print!(
                "{}",
                std::fs::read_to_string(out.join("summary.txt")).unwrap_or_default()
            );
            println!("results in {} (already complete)", out.display());
        }
        return Ok(());
    }
    crate::interrupt::install()
        .map_err(|e| CliError::Run(anyhow::anyhow!("cannot handle Ctrl-C: {e}")))?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .map_err(|e| CliError::Run(anyhow::anyhow!("cannot start the thread pool: {e}")))?;
    let e = &spec.config.experiment;
    let bar = runner::progress_bar(
        (e.trials * e.methods.len() * e.iterations) as u64,
        args.quiet,
    );
    let result = pool.install(|| runner::run(&spec, &bar, args.save_trajectories));
    // Every file, trajectories.csv included, then `done` listing them.
    store::prepare(&out).map_err(|e| CliError::Run(e.into()))?;
    store::write(&out, &spec, &result, args.save_trajectories)
        .map_err(|e| CliError::Run(e.into()))?;
    if let Some(line) = crate::profile::report() {
        eprint!("{line}");
    }
    if !args.quiet {
        print!("{}", output::summary(&result, &spec.config.experiment.name));
        println!("results in {}", out.display());
    }
    Ok(())
}

/// Refuses a folder holding results of a different config (unless `force`).
fn check_output_dir(
    out: &Path,
    spec: &ExperimentSpec,
    files: &[&str],
    force: bool,
) -> Result<(), CliError> {
    store::check(out, spec.hash, files, force)
        .map(|_| ())
        .map_err(|e| CliError::Usage(e.to_string()))
}
