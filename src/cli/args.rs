//! The commands' arguments (clap derive), each converted into the library's plain settings
//! struct of the same name (fields one to one).

use std::path::PathBuf;

/// `impl From<clap struct> for library struct`: plain fields moved, nested ones converted.
/// After `;`, fields converted with `into`; after `in NAME:`, fields of a flattened struct.
macro_rules! plain {
    ($cli:ident => $lib:path { $($f:ident),* $(; $($g:ident),*)? $(in $sub:ident: $($h:ident),*)? }) => {
        impl From<$cli> for $lib {
            fn from(a: $cli) -> Self {
                Self { $($f: a.$f,)* $($($g: a.$g.into(),)*)? $($($h: a.$sub.$h,)*)? }
            }
        }
    };
}

/// The data file and its column names, shared by every command that reads trajectories.
#[derive(Debug, Clone, clap::Args)]
pub struct DataArgs {
    /// The trajectory CSV (`traj,t,x0…,u0…[,split]`; README "Bring your own data").
    #[arg(long, value_name = "FILE")]
    pub data: PathBuf,
    /// Comma-separated state columns, in order (default: x0, x1, …).
    #[arg(long, value_name = "A,B,…")]
    pub state_columns: Option<String>,
    /// Comma-separated control columns, in order (default: u0, u1, …).
    #[arg(long, value_name = "A,B,…")]
    pub control_columns: Option<String>,
}

plain!(DataArgs => dad::commands::DataArgs { data, state_columns, control_columns });

/// `dad fit` arguments.
#[derive(Debug, clap::Args)]
pub struct FitArgs {
    /// The data file and its columns.
    #[command(flatten)]
    pub data: DataArgs,
    /// Learner, at its defaults before `--set` (`ridge` or `rff`; default ridge).
    #[arg(long, value_name = "NAME")]
    pub learner: Option<String>,
    /// Overrides, output folder, quiet, force (help worded by `FIT_*`).
    #[command(flatten)]
    pub write: WriteArgs,
}

/// `dad fit`'s help of `--set`.
pub const FIT_SET: &str =
    "Override a setting: `--set dad.iterations=10`, `--set learner.ridge.alpha=1e-3`";
/// `dad fit`'s help of `--out`.
pub const FIT_OUT: &str = "Output folder (default `results/fit-<data file stem>`)";
/// `dad fit`'s help of `--force`.
pub const FIT_FORCE: &str = "Overwrite the files of an earlier fit in the output folder";
/// `dad fit`'s help of `--quiet`.
pub const FIT_QUIET: &str = "Print nothing on success";

plain!(FitArgs => dad::commands::fit::FitArgs { learner; data in write: set, out, force, quiet });

/// A saved model and the trajectories to run it on, shared by `dad eval` and `dad predict`.
#[derive(Debug, clap::Args)]
pub struct ModelDataArgs {
    /// A model saved by `dad fit` (`dad.model.json`, `initial.model.json`).
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    /// The data file and its columns (default: the columns the model was fitted on).
    #[command(flatten)]
    pub data: DataArgs,
    /// Only the trajectories of this split (`train`, `validation`, `test`).
    #[arg(long, value_name = "SPLIT")]
    pub split: Option<String>,
}

/// `dad eval` arguments.
#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// The model and the data.
    #[command(flatten)]
    pub on: ModelDataArgs,
    /// Write `summary.csv`, `trajectories.csv` and `horizon.csv` into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite earlier files in `--out`.
    #[arg(long)]
    pub force: bool,
}

impl From<EvalArgs> for dad::commands::eval::EvalArgs {
    fn from(a: EvalArgs) -> Self {
        let ModelDataArgs { model, data, split } = a.on;
        let (data, out, force) = (data.into(), a.out, a.force);
        Self {
            model,
            data,
            split,
            out,
            force,
        }
    }
}

/// `dad predict` arguments.
#[derive(Debug, clap::Args)]
pub struct PredictArgs {
    /// The model and the data.
    #[command(flatten)]
    pub on: ModelDataArgs,
    /// Output file (default: stdout).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

impl From<PredictArgs> for dad::commands::predict::PredictArgs {
    fn from(a: PredictArgs) -> Self {
        let ModelDataArgs { model, data, split } = a.on;
        let (data, out) = (data.into(), a.out);
        Self {
            model,
            data,
            split,
            out,
        }
    }
}

/// `dad simulate` arguments.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// A registered system (`dad list`), e.g. `cartpole`.
    #[arg(long, value_name = "NAME")]
    pub system: String,
    /// Override a system parameter: `--set system.dt=0.02` (or `system.NAME.dt=0.02`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// The data file and its columns.
    #[command(flatten)]
    pub data: DataArgs,
    /// Draw the simulator's noise (off by default).
    #[arg(long)]
    pub noise: bool,
    /// Seed of the noise with `--noise`.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output file (default: stdout).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

plain!(SimulateArgs => dad::commands::simulate::SimulateArgs { system, set, noise, seed, out; data });

/// `dad diagnose` arguments.
#[derive(Debug, clap::Args)]
pub struct DiagnoseArgs {
    /// An experiment config whose controller is `lqr` (helicopter, Baxter).
    pub config: PathBuf,
    /// The DAgger iteration whose data sets are fitted (0 = the initial data).
    #[arg(long, default_value_t = 0)]
    pub iteration: usize,
    /// Override a key: `--set experiment.trials=2` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

plain!(DiagnoseArgs => dad::diagnose::DiagnoseArgs { config, iteration, set });

/// `dad report` and `dad plot` arguments: result folders in, one place to write. Each
/// command words the help of both for itself (`mut_arg` on its [`super::Command`] variant,
/// with the texts below).
#[derive(Debug, clap::Args)]
pub struct FoldersArgs {
    /// Result folders.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// What each figure's line shows over trials: the geometric mean with its 95 % interval
    /// on a log axis (the verdicts' scale), or the arithmetic mean ± standard error.
    #[arg(long, value_enum, default_value = "geometric")]
    pub statistic: StatisticArg,
}

/// `--statistic`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum StatisticArg {
    /// Geometric mean with its 95 % interval, log axis.
    Geometric,
    /// Arithmetic mean ± standard error.
    Mean,
}

impl From<StatisticArg> for dad::plot::Statistic {
    fn from(a: StatisticArg) -> Self {
        match a {
            StatisticArg::Geometric => dad::plot::Statistic::Geometric,
            StatisticArg::Mean => dad::plot::Statistic::Mean,
        }
    }
}

/// `dad report`'s help of `DIRS`.
pub const REPORT_DIRS: &str =
    "Result folders (`dad run` outputs, sweep folders, or folders holding them)";
/// `dad report`'s help of `--out`.
pub const REPORT_OUT: &str = "The Markdown file to write (default: REPORT.md in the first folder)";
/// `dad plot`'s help of `DIRS`.
pub const PLOT_DIRS: &str = "Result folders (`dad run` outputs, or folders holding them)";
/// `dad plot`'s help of `--out`.
pub const PLOT_OUT: &str = "The folder to write the SVG files into (default: the first DIR)";

/// `dad report` arguments: the folders, and where the figures go.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// Result folders, where to write, what the figures show.
    #[command(flatten)]
    pub folders: FoldersArgs,
    /// Write the figures into this folder (linked from the report by their path relative to
    /// it) instead of beside the report.
    #[arg(long, value_name = "DIR")]
    pub figures: Option<PathBuf>,
}

impl From<ReportArgs> for dad::report::ReportArgs {
    fn from(a: ReportArgs) -> Self {
        Self {
            dirs: a.folders.dirs,
            out: a.folders.out,
            statistic: a.folders.statistic.into(),
            figures: a.figures,
        }
    }
}
plain!(FoldersArgs => dad::plot::PlotArgs { dirs, out; statistic });

/// `dad sweep` arguments.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// The base config file (with its `--set` overrides it must be valid on its own).
    pub config: PathBuf,
    /// Seeds (experiment.seed): `A..B` is half-open like a Rust range (`0..4` runs 0, 1, 2,
    /// 3), `A..=B` inclusive, or a list `0,5,9`. Default: the config's seed.
    #[arg(long, value_name = "A..B")]
    pub seeds: Option<String>,
    /// A swept key and its values, `--grid dad.iterations=5,10` (repeatable; the sweep is
    /// the product of all grids and the seeds). Values are TOML, as for `--set`.
    #[arg(long = "grid", value_name = "KEY=V1,V2,...")]
    pub grid: Vec<String>,
    /// Run only shard K of N (1-based; round-robin over the sorted points). Default: from
    /// SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT when set, else the whole sweep.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Overrides, output folder, quiet, force.
    #[command(flatten)]
    pub write: WriteArgs,
    /// Worker threads, shared by all points (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

plain!(SweepArgs => dad::sweep::SweepArgs { config, seeds, grid, shard, threads in write: set, out, quiet, force });

/// `dad sweep`'s help of `--out`.
pub const SWEEP_OUT: &str = "Sweep folder (default `results/<experiment.name>-sweep`)";
/// `dad sweep`'s help of `--force`.
pub const SWEEP_FORCE: &str = "Replace a different sweep (or point results of a different \
    config) in the folder; finished points whose config is unchanged are still kept";

/// `dad merge` arguments.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The sweep folder (the `--out` of `dad sweep`).
    pub dir: PathBuf,
    /// No summary on stdout.
    #[arg(long)]
    pub quiet: bool,
}

plain!(MergeArgs => dad::sweep::MergeArgs { dir, quiet });

/// `dad run` arguments.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The config files, run together on one pool (each into its own folder); omitted,
    /// the embedded default experiment runs (configs/baxter.toml).
    pub configs: Vec<PathBuf>,
    /// Overrides, output folder, quiet, force.
    #[command(flatten)]
    pub write: WriteArgs,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Also write trajectories.csv: every trajectory collected on the true system.
    #[arg(long)]
    pub save_trajectories: bool,
}

plain!(RunArgs => dad::experiment::RunArgs { configs, threads, save_trajectories in write: set, out, quiet, force });

/// `dad run`'s help of `--out`.
pub const RUN_OUT: &str = "Output folder (default `results/<experiment.name>`); with several \
    configs, the folder holding one folder per config, named after its file";
/// `dad run`'s help of `--force`.
pub const RUN_FORCE: &str = "Write into an output folder that holds results of a different config";

/// What the commands that write results share (`dad run`, `dad sweep`, `dad fit`). Each
/// words the help for itself where these texts do not fit (`mut_arg` on its
/// [`super::Command`] variant, with the texts above).
#[derive(Debug, clap::Args)]
pub struct WriteArgs {
    /// Override a key (in every point of a sweep): `--set experiment.trials=2` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Where to write.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No progress bar, no summary on stdout.
    #[arg(long)]
    pub quiet: bool,
    /// Overwrite.
    #[arg(long)]
    pub force: bool,
}
