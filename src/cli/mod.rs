//! The command line, on the binary's side of the crate: the clap definitions ([`args`]),
//! the dispatch to the library's plain functions, what goes to stdout, and the one mapping
//! from [`dad::Error`] to the exit code. Nothing in the library imports this module.

pub mod args;

use std::io::Write as _;

use clap::{Parser, Subcommand};
use dad::Error;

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
    /// Run experiments (the embedded configs/baxter.toml when CONFIG is omitted).
    #[command(mut_arg("out", |a| a.help(args::RUN_OUT)))]
    #[command(mut_arg("force", |a| a.help(args::RUN_FORCE)))]
    Run(args::RunArgs),
    /// List every registered system, learner, controller and exploration policy.
    List {
        /// Print the configuration reference instead: every key of every section with its
        /// default, meaning and valid range, as Markdown (docs/configuration.md).
        #[arg(long)]
        markdown: bool,
    },
    /// Parse and check a config, print it resolved (defaults filled in); run nothing.
    Validate {
        /// The config file.
        config: std::path::PathBuf,
        /// Override a key: `--set experiment.trials=2`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Run one experiment per point of seeds × grid, then combine them (sweep.csv, summary.csv).
    #[command(mut_arg("out", |a| a.help(args::SWEEP_OUT)))]
    #[command(mut_arg("force", |a| a.help(args::SWEEP_FORCE)))]
    Sweep(args::SweepArgs),
    /// Combine a sharded sweep's finished points into sweep.csv and summary.csv.
    Merge(args::MergeArgs),
    /// Fit a learner without and with DaD on a trajectory file; save both models.
    #[command(mut_arg("set", |a| a.help(args::FIT_SET)))]
    #[command(mut_arg("out", |a| a.help(args::FIT_OUT)))]
    #[command(mut_arg("force", |a| a.help(args::FIT_FORCE)))]
    #[command(mut_arg("quiet", |a| a.help(args::FIT_QUIET)))]
    Fit(args::FitArgs),
    /// Multi-step and per-horizon error of a saved model on a trajectory file.
    Eval(args::EvalArgs),
    /// A saved model's roll-outs from each trajectory's x_0, next to the truth.
    Predict(args::PredictArgs),
    /// Replay each trajectory's x_0 and controls through a simulator.
    Simulate(args::SimulateArgs),
    /// Judge the paper's claims from finished result folders: REPORT.md.
    #[command(mut_arg("dirs", |a| a.help(args::REPORT_DIRS)))]
    #[command(mut_arg("out", |a| a.help(args::REPORT_OUT)))]
    Report(args::ReportArgs),
    /// Why learned models' LQR do or do not hold the goal: plain vs DaD fits on each
    /// method's data, closed-loop spectral radius on the true system.
    Diagnose(args::DiagnoseArgs),
    /// Draw each finished experiment's learning curves as SVG charts.
    #[command(mut_arg("dirs", |a| a.help(args::PLOT_DIRS)))]
    #[command(mut_arg("out", |a| a.help(args::PLOT_OUT)))]
    Plot(args::FoldersArgs),
}

/// The process exit code of a failure: 2 for bad input (found before any result is
/// written, as clap's own usage errors), 1 for a failure while running.
pub fn exit_code(e: &Error) -> i32 {
    if e.is_input() {
        2
    } else {
        1
    }
}

/// Writes a command's text to stdout. A closed pipe (`dad predict … | head`) is the
/// reader's choice, not a failure.
///
/// # Errors
/// [`Error::Run`] when stdout cannot be written.
fn print(text: &str) -> Result<(), Error> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(Error::Run(format!("cannot write to stdout: {e}")))
        }
        _ => Ok(()),
    }
}

/// Runs the parsed command and prints what it returns.
///
/// # Errors
/// The command's [`Error`].
pub fn dispatch(cli: Cli) -> Result<(), Error> {
    let text = match cli.command {
        Command::List { markdown: false } => dad::registry::list_text(),
        Command::List { markdown: true } => dad::commands::configuration::markdown(),
        Command::Validate { config, set } => {
            dad::experiment::load_spec(Some(&config), &set)?.resolved_toml
        }
        Command::Run(a) => dad::experiment::run(&a.into())?,
        Command::Sweep(a) => dad::sweep::run(a.into())?,
        Command::Merge(a) => dad::sweep::merge_command(a.into())?,
        Command::Fit(a) => dad::commands::fit::run(a.into())?,
        Command::Eval(a) => dad::commands::eval::run(a.into())?,
        Command::Predict(a) => dad::commands::predict::run(a.into())?,
        Command::Simulate(a) => dad::commands::simulate::run(a.into())?,
        Command::Diagnose(a) => dad::diagnose::run(&a.into())?,
        Command::Report(a) => dad::report::run_command(&a.into())?,
        Command::Plot(a) => dad::plot::run_command(&a.into())?,
    };
    print(&text)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn command_line_definition_passes_clap_debug_asserts() {
        Cli::command().debug_assert();
    }
}
