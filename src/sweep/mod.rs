//! `dad sweep` and `dad merge`: many experiments, one per point of seeds × grid, each in its
//! own folder under the sweep folder, on one rayon pool with one progress bar; shards for
//! job arrays (Slurm); resumable (finished points are skipped) and crash-safe (files are
//! renamed into place and a point is marked done last).
//!
//! ```text
//! DIR/sweep.toml                      the points and their config hashes (manifest.rs)
//! DIR/seed=0,dad.iterations=5/        one `dad run` folder per point (store/), `done` last
//! DIR/sweep.csv, DIR/summary.csv      the combined results (merge.rs)
//! DIR/done                            written after them: the manifest's hash and the files
//! ```
//!
//! The flow of [`run`]: parse the seeds, grid and shard (grid.rs, shard.rs); validate the
//! config and every point before anything is written; lock the folder; write or check the
//! manifest; skip the points already done; run the rest (`crate::runner`'s scheduler, the one `dad run` uses),
//! writing each point when its last job ends; then, for a whole sweep, merge.

pub mod grid;
pub mod manifest;
pub mod merge;
pub mod shard;

use std::path::{Path, PathBuf};

use crate::config::{self, validate::validate, ConfigError, ExperimentSpec};
use crate::lock::{Lock, LockError, LOCK_FILE};
use crate::store::{self, Status, StoreError};
use grid::{Axis, Point};
use manifest::{Manifest, PointEntry};

/// A sweep or merge failure: bad input ([`SweepError::is_input`]) or a failure while running.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// Bad arguments or an unusable folder, found before any result is written (exit 2).
    #[error("{0}")]
    Usage(String),
    /// The config (with `--set`) is bad (exit 2).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// One point's config is bad (exit 2).
    #[error("point {point}: {source}")]
    Point {
        /// The point's folder name.
        point: String,
        /// What is wrong.
        source: ConfigError,
    },
    /// Another process holds a lock (exit 2).
    #[error(transparent)]
    Lock(#[from] LockError),
    /// A folder holds results of a different config (exit 2).
    #[error(transparent)]
    Store(#[from] StoreError),
    /// `dad merge` before every point is done (exit 2).
    #[error("{dir}: {missing} of {total} points not done (first: {first}); run the missing shards, then merge again")]
    Incomplete {
        /// The sweep folder.
        dir: String,
        /// Points not done.
        missing: usize,
        /// All points.
        total: usize,
        /// The first missing point.
        first: String,
    },
    /// Points failed while running (a bug: a job panicked); the others were written (exit 1).
    #[error("{count} point(s) failed and were not written (first: {first}: {why}); the others are kept, and a re-run retries these")]
    Failed {
        /// Failed points.
        count: usize,
        /// The first failed point's folder.
        first: String,
        /// Why it failed.
        why: String,
    },
    /// Reading or writing results failed while running (exit 1).
    #[error("{path}: {msg}")]
    Io {
        /// The file or folder.
        path: String,
        /// What failed.
        msg: String,
    },
}

impl SweepError {
    /// Whether the input (arguments, configs, folders) was at fault rather than the run:
    /// everything but [`SweepError::Io`] and [`SweepError::Failed`].
    pub fn is_input(&self) -> bool {
        !matches!(self, SweepError::Io { .. } | SweepError::Failed { .. })
    }
}

/// `dad sweep` settings (the command line's, `src/cli/`).
#[derive(Debug, Clone, Default)]
pub struct SweepArgs {
    /// The base config file (with its `--set` overrides it must be valid on its own).
    pub config: PathBuf,
    /// Seeds (experiment.seed): `A..B` half-open, `A..=B` inclusive, or a list `0,5,9`;
    /// `None`: the config's seed.
    pub seeds: Option<String>,
    /// Swept keys and their values, `dad.iterations=5,10` (the sweep is the product of all
    /// grids and the seeds). Values are TOML, as for `--set`.
    pub grid: Vec<String>,
    /// Overrides applied to every point: `experiment.trials=2`.
    pub set: Vec<String>,
    /// Sweep folder (`None`: `results/<experiment.name>-sweep`).
    pub out: Option<PathBuf>,
    /// Shard `K/N` (1-based; round-robin over the sorted points); `None`: from
    /// SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT when set, else the whole sweep.
    pub shard: Option<String>,
    /// Worker threads shared by all points (`None`: all cores).
    pub threads: Option<usize>,
    /// No progress bar, no summary.
    pub quiet: bool,
    /// Replace a different sweep (or point results of a different config) in the folder.
    pub force: bool,
}

/// `dad merge` settings.
#[derive(Debug, Clone, Default)]
pub struct MergeArgs {
    /// The sweep folder (the `--out` of `dad sweep`).
    pub dir: PathBuf,
    /// No summary.
    pub quiet: bool,
}

/// A point with its validated experiment.
struct Planned {
    dir: String,
    point: Point,
    spec: ExperimentSpec,
}

fn usage(e: impl std::fmt::Display) -> SweepError {
    SweepError::Usage(e.to_string())
}

/// Parses the arguments and validates every point; writes nothing.
fn plan(args: &SweepArgs) -> Result<(Vec<Axis>, Vec<Planned>, PathBuf), SweepError> {
    let seeds = args
        .seeds
        .as_deref()
        .map(grid::parse_seeds)
        .transpose()
        .map_err(usage)?;
    let axes = args
        .grid
        .iter()
        .map(|g| grid::parse_axis(g))
        .collect::<Result<Vec<_>, _>>()
        .map_err(usage)?;
    let axes = grid::canonical(axes).map_err(usage)?;
    let set_key = |s: &String| s.split_once('=').map(|(k, _)| k.trim().to_string());
    for key in args.set.iter().filter_map(set_key) {
        if axes.iter().any(|a| a.key == key) {
            return Err(usage(format_args!(
                "--set {key}: the key is also swept by --grid"
            )));
        }
        if key == "experiment.seed" && seeds.is_some() {
            return Err(usage("--set experiment.seed: the seed is swept by --seeds"));
        }
    }
    let label = args.config.display().to_string();
    let text = std::fs::read_to_string(&args.config).map_err(|e| ConfigError::Io {
        path: label.clone(),
        msg: e.to_string(),
    })?;
    let (cfg, source) = config::load_str(&label, &text, &args.set)?;
    let base = validate(cfg, &source)?;
    let seeds = seeds.unwrap_or_else(|| vec![base.config.experiment.seed]);
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("results").join(format!("{}-sweep", base.config.experiment.name))
    });
    let points = grid::points(&seeds, &axes).map_err(usage)?;
    let mut planned = Vec::with_capacity(points.len());
    let mut names = std::collections::HashSet::new();
    for point in points {
        let dir = grid::dir_name(&point, &axes);
        if !names.insert(dir.clone()) {
            return Err(usage(format_args!(
                "two points share the folder name {dir}"
            )));
        }
        let mut overrides = args.set.clone();
        overrides.push(format!("experiment.seed={}", point.seed));
        for (axis, value) in axes.iter().zip(&point.values) {
            overrides.push(format!("{}={}", axis.key, value));
        }
        let point_err = |source| SweepError::Point {
            point: dir.clone(),
            source,
        };
        let (cfg, source) = config::load_str(&label, &text, &overrides).map_err(point_err)?;
        let spec = validate(cfg, &source).map_err(point_err)?;
        planned.push(Planned { dir, point, spec });
    }
    Ok((axes, planned, out))
}

/// Writes `out/sweep.toml`, or checks that the one there is the same sweep.
fn settle_manifest(out: &Path, manifest: &Manifest, force: bool) -> Result<(), SweepError> {
    // Shards may start together: one at a time compares and writes.
    let _guard = Lock::wait_acquire(&out.join(".sweep.toml.lock"))?;
    match Manifest::read(out).map_err(usage)? {
        Some(old) if old.hash == manifest.hash => Ok(()),
        Some(_) if !force => Err(usage(format_args!(
            "{}: holds a different sweep ({}); use --force to replace it (finished points of unchanged configs are kept) or --out to choose another folder",
            out.display(),
            manifest::FILE
        ))),
        _ => {
            // The merged files (and their `done`) belong to the sweep being replaced.
            store::fsio::remove_if_present(&out.join(store::DONE)).map_err(|e| {
                usage(format_args!("{}: cannot remove {}: {e}", out.display(), store::DONE))
            })?;
            store::write_atomic(out, manifest::FILE, manifest.to_toml().as_bytes()).map_err(|e| {
                usage(format_args!("{}: cannot write {}: {e}", out.display(), manifest::FILE))
            })
        }
    }
}

/// Writes a finished point (under its own lock, unless another process already did).
fn write_point(
    dir: &Path,
    spec: &ExperimentSpec,
    result: &crate::runner::RunResult,
) -> Result<(), SweepError> {
    // `dir: cannot write trials.csv: <OS error>`, the folder named once.
    let io = |e: StoreError| match e {
        StoreError::Io { dir, msg } => SweepError::Io { path: dir, msg },
        other => SweepError::Io {
            path: dir.display().to_string(),
            msg: other.to_string(),
        },
    };
    std::fs::create_dir_all(dir).map_err(|e| SweepError::Io {
        path: dir.display().to_string(),
        msg: format!("cannot create the folder: {e}"),
    })?;
    let _lock = Lock::wait_acquire(&dir.join(LOCK_FILE)).map_err(|e| SweepError::Io {
        path: dir.display().to_string(),
        msg: e.to_string(),
    })?;
    if store::status(dir, spec.hash, &store::RUN_FILES) == Status::Done {
        return Ok(());
    }
    store::prepare(dir).map_err(io)?;
    store::write(dir, spec, result, false).map_err(io)
}

/// Runs `dad sweep`; returns the text for stdout (the merged table, or the shard's note;
/// empty when `quiet`). Progress goes to stderr.
///
/// # Errors
/// [`SweepError`]: bad input before anything is written, or a failure while running.
pub fn run(args: SweepArgs) -> Result<String, SweepError> {
    let (shard, shard_from) =
        shard::resolve(args.shard.as_deref(), |k| std::env::var(k).ok()).map_err(usage)?;
    if args.threads == Some(0) {
        return Err(usage("--threads: must be >= 1"));
    }
    let (axes, planned, out) = plan(&args)?;
    let mut keys = vec!["seed".to_string()];
    keys.extend(axes.iter().map(|a| a.key.clone()));
    let entries = planned
        .iter()
        .map(|p| {
            let mut values = vec![p.point.seed.to_string()];
            values.extend(p.point.values.iter().cloned());
            PointEntry {
                dir: p.dir.clone(),
                values,
                hash: format!("{:016x}", p.spec.hash),
            }
        })
        .collect();
    let manifest = Manifest::new(keys, entries);

    std::fs::create_dir_all(&out).map_err(|e| {
        usage(format_args!(
            "{}: cannot create the sweep folder: {e}",
            out.display()
        ))
    })?;
    let lock_name = if shard.n == 1 {
        LOCK_FILE.to_string()
    } else {
        format!("{LOCK_FILE}.shard-{}-of-{}", shard.k, shard.n)
    };
    let lock = Lock::try_acquire(&out.join(lock_name))?;
    if let (Some(prev), false) = (lock.taken_over(), args.quiet) {
        eprintln!("took over a stale lock ({prev})");
    }
    settle_manifest(&out, &manifest, args.force)?;
    crate::interrupt::install().map_err(|e| usage(format_args!("cannot handle Ctrl-C: {e}")))?;

    let mine: Vec<usize> = (0..planned.len()).filter(|&i| shard.contains(i)).collect();
    let mut todo = Vec::new();
    for &i in &mine {
        let p = &planned[i];
        let status = store::check(
            &out.join(&p.dir),
            p.spec.hash,
            &store::RUN_FILES,
            args.force,
        )?;
        if status != Status::Done {
            todo.push(i);
        }
    }
    if !args.quiet {
        let which = if shard.n == 1 {
            String::new()
        } else {
            format!(", shard {shard} ({shard_from}): {} of them", mine.len())
        };
        eprintln!(
            "sweep: {} points{which}; {} already done, {} to run; in {}",
            planned.len(),
            mine.len() - todo.len(),
            todo.len(),
            out.display()
        );
    }
    let total: usize = todo
        .iter()
        .map(|&i| {
            let e = &planned[i].spec.config.experiment;
            e.trials * e.methods.len() * e.iterations
        })
        .sum();
    let bar = crate::runner::progress_bar(total as u64, args.quiet);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .map_err(|e| SweepError::Io {
            path: out.display().to_string(),
            msg: format!("cannot start the thread pool: {e}"),
        })?;
    let specs: Vec<&ExperimentSpec> = todo.iter().map(|&i| &planned[i].spec).collect();
    let failures = pool.install(|| {
        crate::runner::run_points(&specs, &bar, |j, result| {
            let p = &planned[todo[j]];
            write_point(&out.join(&p.dir), &p.spec, &result)
        })
    })?;
    if let Some((j, why)) = failures.first() {
        for (j, why) in &failures {
            eprintln!("point {} failed: {why}", planned[todo[*j]].dir);
        }
        return Err(SweepError::Failed {
            count: failures.len(),
            first: planned[todo[*j]].dir.clone(),
            why: why.to_string(),
        });
    }
    if shard.n > 1 {
        if args.quiet {
            return Ok(String::new());
        }
        return Ok(format!(
            "shard {shard} finished; when every shard has, run: dad merge {}\n",
            out.display()
        ));
    }
    let merged = merge::merge(&out)?;
    drop(lock);
    if args.quiet {
        return Ok(String::new());
    }
    let keys: Vec<String> = axes.iter().map(|a| a.key.clone()).collect();
    Ok(format!(
        "{}results in {}/{{{},{}}}\n",
        merge::table(&keys, &merged.summary),
        out.display(),
        merge::SWEEP_CSV,
        merge::SUMMARY_CSV
    ))
}

/// Runs `dad merge`; returns the text for stdout (empty when `quiet`).
///
/// # Errors
/// [`SweepError`]: an unfinished or foreign folder (bad input), or a failed write.
pub fn merge_command(args: MergeArgs) -> Result<String, SweepError> {
    let merged = merge::merge(&args.dir)?;
    if args.quiet {
        return Ok(String::new());
    }
    let keys = Manifest::read(&args.dir)
        .ok()
        .flatten()
        .and_then(|m| m.keys.get(1..).map(<[String]>::to_vec))
        .unwrap_or_default();
    Ok(format!(
        "{}merged {} points into {}/{{{},{}}}\n",
        merge::table(&keys, &merged.summary),
        merged.points,
        args.dir.display(),
        merge::SWEEP_CSV,
        merge::SUMMARY_CSV
    ))
}
