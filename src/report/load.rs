//! Reading finished result folders for `dad report`: a `dad run` folder (or a sweep's point
//! folder) holds `config.toml`, `trials.csv` and `done`; a folder that holds none of them is
//! searched for such folders below it.

use std::path::{Path, PathBuf};

use crate::config::{load_str, validate::validate, Config};

/// Why a folder could not be reported on (exit 2, one line naming the folder).
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum ReportError {
    /// No folder was given (the command line requires one; a library caller may not).
    #[error("no result folder given")]
    NoFolders,
    /// The folder holds no result at any depth.
    #[error("{0}: not a dad result folder (no trials.csv and config.toml in it or below it)")]
    NotAResult(String),
    /// The folder is a result that did not finish.
    #[error("{0}: half-written result (no done marker listing its files; re-run the command that made it)")]
    Unfinished(String),
    /// A file of the result cannot be read or parsed.
    #[error("{path}: {msg}")]
    Bad {
        /// The file.
        path: String,
        /// What is wrong.
        msg: String,
    },
    /// Two folders of the same experiment and preset hold configs that differ beyond the
    /// seed, or the same seed twice.
    #[error(
        "{0}: same experiment and preset as {1} but a different config (or the same seed twice); report them separately"
    )]
    Mixed(String, String),
    /// The report cannot be written.
    #[error("cannot write {0}")]
    Write(String),
}

/// One trials.csv row, read back as the run recorded it ([`crate::output::read_trials`]).
pub type Row = crate::dagger::IterationRecord;

/// A finished experiment.
#[derive(Debug, Clone)]
pub struct Experiment {
    /// The folder, as given or found.
    pub dir: PathBuf,
    /// Its resolved config.
    pub config: Config,
    /// The config's cost cap.
    pub cost_cap: f64,
    /// Every trials.csv row; pooled seeds get trial numbers after the earlier seeds'.
    pub rows: Vec<Row>,
    /// The experiment seeds pooled here (one for a single run; a `dad sweep --seeds`
    /// gives several folders of one config that differ only in the seed).
    pub seeds: Vec<u64>,
}

impl Experiment {
    /// `experiment.name`.
    pub fn name(&self) -> &str {
        &self.config.experiment.name
    }
    /// `dad.preset` as written in configs.
    pub fn preset(&self) -> &'static str {
        match self.config.dad.preset {
            crate::dad::Preset::Authors => "authors",
            crate::dad::Preset::Aligned => "aligned",
        }
    }
    /// Methods and references in file order.
    pub fn methods(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for r in &self.rows {
            if !out.contains(&r.method) {
                out.push(r.method.clone());
            }
        }
        out
    }
    /// The final iteration's value of `field` per trial for `method`, in trial order.
    pub fn finals(&self, method: &str, field: fn(&Row) -> f64) -> Vec<f64> {
        crate::verdict::finals(&self.rows, method, field)
    }
    /// Whether DaD held trajectories out (`dad.validation = "holdout"`): without a split the
    /// null control `dagger_half` is `dagger` itself, and its columns are "n/a".
    pub fn splits(&self) -> bool {
        self.config.dad.validation() == crate::dad::Validation::Holdout
    }
    /// Number of trials.
    pub fn trials(&self) -> usize {
        self.config.experiment.trials
    }
}

/// Loads every experiment in or below `dirs`, sorted by folder.
///
/// # Errors
/// [`ReportError`] for the first folder that is not a finished result.
pub fn find(dirs: &[PathBuf]) -> Result<Vec<Experiment>, ReportError> {
    if dirs.is_empty() {
        return Err(ReportError::NoFolders);
    }
    let mut out = Vec::new();
    for dir in dirs {
        let found = folders(dir);
        if found.is_empty() {
            return Err(ReportError::NotAResult(dir.display().to_string()));
        }
        for f in found {
            out.push(load(&f)?);
        }
    }
    out.sort_by(|a, b| a.dir.cmp(&b.dir));
    // Pool the seeds of one config (a seed sweep), in seed order.
    out.sort_by_key(|e| e.config.experiment.seed);
    let mut pooled: Vec<Experiment> = Vec::new();
    for e in out {
        let same = |p: &Experiment| p.name() == e.name() && p.preset() == e.preset();
        match pooled.iter_mut().find(|p| same(p)) {
            None => pooled.push(e),
            Some(p) => {
                let (mut a, mut b) = (p.config.clone(), e.config.clone());
                (a.experiment.seed, b.experiment.seed) = (0, 0);
                let seed = e.config.experiment.seed;
                if a != b || p.seeds.contains(&seed) {
                    return Err(ReportError::Mixed(
                        e.dir.display().to_string(),
                        p.dir.display().to_string(),
                    ));
                }
                let offset = p.config.experiment.trials as u32;
                p.rows.extend(e.rows.into_iter().map(|mut r| {
                    r.trial += offset;
                    r
                }));
                p.config.experiment.trials += e.config.experiment.trials;
                p.seeds.push(seed);
            }
        }
    }
    pooled.sort_by(|a, b| a.dir.cmp(&b.dir));
    Ok(pooled)
}

/// Result folders at or below `dir` (a folder with `trials.csv` or `config.toml` is one and
/// is not searched further), sorted.
fn folders(dir: &Path) -> Vec<PathBuf> {
    if dir.join("trials.csv").exists() || dir.join("config.toml").exists() {
        return vec![dir.to_path_buf()];
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut subs: Vec<PathBuf> = entries
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.is_dir())
        .collect();
    subs.sort();
    subs.iter().flat_map(|d| folders(d)).collect()
}

/// Loads one result folder.
///
/// # Errors
/// [`ReportError::Unfinished`] without a `done` marker covering config.toml and trials.csv,
/// [`ReportError::Bad`] for unreadable files.
pub fn load(dir: &Path) -> Result<Experiment, ReportError> {
    let shown = dir.display().to_string();
    // Complete: `done` vouches for the two files read here (a one-line marker, from before
    // markers listed their files, was written after both) and they are there.
    let needed = ["config.toml", "trials.csv"];
    let complete = match crate::store::Marker::read(dir) {
        Ok(Some(m)) => {
            (m.files.is_empty() || needed.iter().all(|f| m.files.iter().any(|l| l == f)))
                && needed.iter().all(|f| dir.join(f).is_file())
        }
        _ => false,
    };
    if !complete {
        return Err(ReportError::Unfinished(shown));
    }
    let bad = |file: &str, msg: String| ReportError::Bad {
        path: dir.join(file).display().to_string(),
        msg,
    };
    let text = std::fs::read_to_string(dir.join("config.toml"))
        .map_err(|e| bad("config.toml", format!("cannot read: {e}")))?;
    let label = dir.join("config.toml").display().to_string();
    let (config, source) =
        load_str(&label, &text, &[]).map_err(|e| bad("config.toml", e.to_string()))?;
    let spec = validate(config, &source).map_err(|e| bad("config.toml", e.to_string()))?;
    let rows = crate::output::read_trials(&dir.join("trials.csv"))
        .map_err(|e| bad("trials.csv", e.to_string()))?;
    if rows.is_empty() {
        return Err(bad("trials.csv", "no rows".into()));
    }
    Ok(Experiment {
        dir: dir.to_path_buf(),
        cost_cap: spec.task.cost_cap,
        seeds: vec![spec.config.experiment.seed],
        config: spec.config,
        rows,
    })
}
