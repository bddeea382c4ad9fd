//! `dad fit`: the configured learner fitted on logged trajectories without and with Data as
//! Demonstrator (Alg. 1), as the authors' DaD demo does: the initial model is the learner on
//! the training trajectories' one-step pairs (Alg. 1, line 1–2), the DaD model the one
//! (initial included) with the lowest multi-step error on the validation trajectories
//! (line 11). Test trajectories are only reported on.
//!
//! Settings: the embedded [`DEFAULT_CONFIG`] with `--learner NAME` (that learner at its
//! defaults) and `--set key=value` overrides, checked and located as experiment configs.

use std::path::PathBuf;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

mod summary;

pub use super::projection::{FitSection, ProjectionError, StateProjection};
use super::{write_folder, DataArgs};
use crate::check::Invalid;
use crate::config::load::{load_str_as, ConfigError};
use crate::dad::{multistep_error, Dad, DadResult, FitKind, Fitter, Projection};
use crate::data::Trajectory;
use crate::error::Error;
use crate::learn::{FitError, Model};
use crate::model_file::{ModelFile, ModelFileError};
use crate::registry::LearnerConfig;
use crate::rng::{stream, Purpose, TrialRng};
use crate::trajio::{Columns, Split, TrajectoryFile};
pub use summary::{fit_csv, summary_csv, summary_text};

/// The `dad fit` defaults: this project's DaD (`dad.preset = "aligned"`), which selects its
/// model by the aligned multi-step error with the initial model among the candidates, so
/// the model it returns is never worse than the plain fit on the selection set (the
/// training trajectories, or those the data marks `validation`); the authors' demo values
/// otherwise (ridge α = 1e-4 with an unpenalised intercept, 25 DaD iterations).
/// `--set dad.preset='"authors"'` runs the authors' DaD exactly (a seeded half held out,
/// their offset error, the raw penalty). `[learner.ridge]` is replaced by `--learner NAME`.
pub const DEFAULT_CONFIG: &str = r#"# dad fit defaults; change with --learner NAME and --set KEY=VALUE.
[fit]
seed = 0

[learner.ridge]
alpha = 1e-4
standardize = true

[dad]
preset = "aligned"
iterations = 25
power_filter = 1.0
error_filter = 1.5
segment_length = 0
validation_fraction = 0.5
max_train_pairs = 200000
max_pairs = 900000
"#;

impl StateProjection {
    /// The projection a saved model was fitted with: `fit.projection` of its resolved
    /// config (`ModelFile::config`), checked against its `n` state entries.
    ///
    /// # Errors
    /// A [`ProjectionError`] when the config does not parse or names a projection that
    /// does not fit.
    pub fn of_saved(config: &str, n: usize) -> Result<Self, ProjectionError> {
        let cfg = toml::from_str::<FitConfig>(config).map_err(|e| {
            // One line: where in the embedded config, and the parser's first line.
            let line = e.span().map_or(0, |sp| {
                let before = &config.as_bytes()[..sp.start.min(config.len())];
                1 + before.iter().filter(|&&b| b == b'\n').count()
            });
            let msg = e.message().lines().next().unwrap_or("invalid").trim();
            ProjectionError::Config {
                line,
                msg: msg.to_string(),
            }
        })?;
        let p = Self::of(&cfg.fit).map_err(|e| ProjectionError::Unknown(e.within("fit")))?;
        p.check(n)?;
        Ok(p)
    }
}

/// The `dad fit` settings: `[fit]`, `[learner.<name>]` (as in experiment configs) and
/// `[dad]` (Alg. 1; [`Dad`] documents the keys). With no trajectory marked `validation` in
/// the data, `dad.validation = "holdout"` holds out a seeded `dad.validation_fraction` of
/// the training trajectories (at least one, and one left to train on), and `"train"`
/// selects on the training trajectories themselves.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FitConfig {
    /// `[fit]`.
    #[serde(default)]
    pub fit: FitSection,
    /// `[learner.<name>]`.
    #[serde(default)]
    pub learner: LearnerConfig,
    /// `[dad]`.
    #[serde(default)]
    pub dad: Dad,
}

impl FitConfig {
    /// Parses [`DEFAULT_CONFIG`] with the learner `learner` (at its defaults, when given)
    /// and `overrides`, and checks ranges.
    ///
    /// # Errors
    /// [`ConfigError`] naming the key (or the `--set` argument) at fault.
    pub fn load(
        learner: Option<&str>,
        overrides: &[String],
    ) -> Result<(FitConfig, String), ConfigError> {
        let label = "<dad fit defaults>";
        let mut text = DEFAULT_CONFIG.to_string();
        if let Some(name) = learner {
            let entries = crate::registry::entries();
            let learners: Vec<_> = entries.iter().filter(|e| e.kind == "learner").collect();
            let entry =
                learners
                    .iter()
                    .find(|e| e.name == name)
                    .ok_or_else(|| ConfigError::Override {
                        arg: format!("--learner {name}"),
                        msg: format!(
                            "unknown learner; expected one of {}",
                            learners
                                .iter()
                                .map(|e| e.name)
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    })?;
            let start = text.find("[learner.").unwrap_or(text.len());
            let end = text.find("[dad]").unwrap_or(text.len());
            text.replace_range(start..end, &format!("{}\n", entry.defaults));
        }
        let (mut cfg, source): (FitConfig, _) = load_str_as(label, &text, overrides)?;
        let src = &source;
        let at = |section: String| move |e: Invalid| src.reject(&section, e);
        cfg.learner
            .validate()
            .map_err(at(format!("learner.{}", cfg.learner.name())))?;
        cfg.dad.validate().map_err(at("dad".into()))?;
        StateProjection::of(&cfg.fit).map_err(at("fit".into()))?;
        cfg.learner.resolve_preset(cfg.dad.preset);
        cfg.dad.resolve();
        let resolved = toml::to_string(&cfg)
            .map_err(|e| source.invalid("", format!("cannot serialise: {e}")))?;
        Ok((cfg, resolved))
    }
}

/// Why a fit could not be made.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum FitCommandError {
    /// The data has no trajectory to fit on.
    #[error("{0}: no training trajectories (every trajectory is marked validation or test)")]
    NoTraining(String),
    /// The learner failed on the training pairs.
    #[error("fit failed: {0}")]
    Fit(#[from] FitError),
    /// A fitted model has no file format.
    #[error("cannot save the model: {0}")]
    Save(String),
    /// `fit.projection` does not fit the data.
    #[error("{0}")]
    Projection(String),
}

/// One summary row: a model's multi-step error on one set of trajectories.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    /// `initial` or `dad`.
    pub model: &'static str,
    /// `train`, `validation` or `test`.
    pub set: &'static str,
    /// Number of trajectories (0: the error is NaN).
    pub trajectories: usize,
    /// Mean multi-step error (README, "Multi-step error").
    pub error: f64,
}

/// What `dad fit` computed.
pub struct FitOutcome {
    /// Indices (into the file's trajectories) of the training trajectories.
    pub train: Vec<usize>,
    /// Of the validation trajectories.
    pub validation: Vec<usize>,
    /// Of the test trajectories.
    pub test: Vec<usize>,
    /// Where the validation set came from.
    pub validation_source: &'static str,
    /// The learner alone on the training trajectories.
    pub initial: Arc<dyn Model>,
    /// Alg. 1's result (its `model` is the DaD model).
    pub dad: DadResult,
    /// Initial and DaD model on train, validation and test.
    pub summary: Vec<SummaryRow>,
    /// The state projection both models were fitted and evaluated with (`fit.projection`).
    pub projection: StateProjection,
}

/// Which trajectories a fit trains on, selects with and reports on (indices into the
/// file's trajectories), and the generator DaD continues with.
pub struct Selection {
    /// Training trajectories.
    pub train: Vec<usize>,
    /// Validation trajectories.
    pub validation: Vec<usize>,
    /// Test trajectories.
    pub test: Vec<usize>,
    /// Where the validation set came from.
    pub source: &'static str,
    /// Stream (seed, 0, Dad, 0) after the split's draw.
    pub rng: TrialRng,
}

/// The trajectories of each role: `split` marks, and without `validation` marks DaD's split
/// rule ([`Dad::split`]: `dad.validation`, `dad.validation_fraction`).
pub fn select(file: &TrajectoryFile, cfg: &FitConfig) -> Selection {
    let of = |s: Split| -> Vec<usize> {
        (0..file.trajectories.len())
            .filter(|&i| file.trajectories[i].split == s)
            .collect()
    };
    let (train, marked, test) = (of(Split::Train), of(Split::Validation), of(Split::Test));
    let mut rng = stream(cfg.fit.seed, 0, Purpose::Dad, 0);
    let (train, validation, source) = if !marked.is_empty() {
        (train, marked, "marked validation in the data")
    } else {
        let (tr, va) = cfg.dad.split(train.len(), &mut rng);
        if tr.len() == train.len() {
            (train.clone(), train, "the training trajectories")
        } else {
            let to_file = |idx: Vec<usize>| idx.into_iter().map(|i| train[i]).collect();
            (
                to_file(tr),
                to_file(va),
                "held out of the training trajectories (seeded)",
            )
        }
    };
    Selection {
        train,
        validation,
        test,
        source,
        rng,
    }
}

/// Fits the initial and the DaD model on `file` (see the module docs).
///
/// # Errors
/// [`FitCommandError`] when there is nothing to train on or the learner fails.
pub fn fit(
    file: &TrajectoryFile,
    cfg: &FitConfig,
    label: &str,
) -> Result<FitOutcome, FitCommandError> {
    let sel = select(file, cfg);
    let sets = Sets::of(&sel, |idx| {
        idx.iter()
            .map(|&i| file.trajectories[i].trajectory.clone())
            .collect()
    });
    fit_sets(sets, sel, file.state_dim(), cfg, label)
}

/// [`fit`] that takes the file's trajectories over instead of copying them (`dad.fit`
/// from Python, whose file is built for the one call).
///
/// # Errors
/// As [`fit`].
pub fn fit_owned(
    file: TrajectoryFile,
    cfg: &FitConfig,
    label: &str,
) -> Result<FitOutcome, FitCommandError> {
    let sel = select(&file, cfg);
    let n_x = file.state_dim();
    let mut slots: Vec<Option<Trajectory>> = file
        .trajectories
        .into_iter()
        .map(|l| Some(l.trajectory))
        .collect();
    // Each trajectory has one role (the validation set is either disjoint from the
    // training one or is it), so each is taken once.
    let sets = Sets::of(&sel, |idx| {
        idx.iter()
            .filter_map(|&i| slots.get_mut(i).and_then(Option::take))
            .collect()
    });
    fit_sets(sets, sel, n_x, cfg, label)
}

/// The trajectories of each role; no `validation` when it is the training set itself.
struct Sets {
    train: Vec<Trajectory>,
    validation: Option<Vec<Trajectory>>,
    test: Vec<Trajectory>,
}

impl Sets {
    /// The sets of `sel`, each made by `take` from its file indices.
    fn of(sel: &Selection, mut take: impl FnMut(&[usize]) -> Vec<Trajectory>) -> Self {
        Sets {
            train: take(&sel.train),
            validation: (sel.validation != sel.train).then(|| take(&sel.validation)),
            test: take(&sel.test),
        }
    }
}

/// [`fit`] on the chosen sets (`n_x` state entries).
fn fit_sets(
    sets: Sets,
    sel: Selection,
    n_x: usize,
    cfg: &FitConfig,
    label: &str,
) -> Result<FitOutcome, FitCommandError> {
    let learner = cfg.learner.build();
    let projection = StateProjection::of(&cfg.fit)
        .map_err(|e| FitCommandError::Projection(e.within("fit").to_string()))?;
    projection
        .check(n_x)
        .map_err(|e| FitCommandError::Projection(format!("{label}: {e}")))?;
    let apply = |x: &mut [f64]| projection.apply(x);
    let project: Projection = projection.projects().then_some(&apply);
    let fitter = Fitter {
        learner: learner.as_ref(),
        dad: &cfg.dad,
        project,
    };
    let Selection {
        train,
        validation,
        test,
        source: validation_source,
        mut rng,
    } = sel;
    if train.is_empty() {
        return Err(FitCommandError::NoTraining(label.to_string()));
    }
    let (tr, te) = (&sets.train, &sets.test);
    let va = sets.validation.as_ref().unwrap_or(&sets.train);
    let seed = cfg.fit.seed;
    // The initial model is the learner on DaD's training share, the DaD model Alg. 1 on it.
    // DaD's own first fit is that plain fit, bit for bit, unless it sub-sampled; the plain
    // fit draws nothing from `rng`, so it is made only then (or to report its error first,
    // as when it ran first).
    let dad = match fitter.fit_split(FitKind::Dad, tr, va, seed, &mut rng) {
        Ok(f) => f.dad.ok_or(FitCommandError::Fit(FitError::Empty))?,
        Err(e) => {
            fitter.plain(tr, seed)?;
            return Err(e.into());
        }
    };
    let initial = match &dad.plain_initial {
        Some(m) => m.clone(),
        None => fitter.plain(tr, seed)?,
    };
    // DaD measured its models on the validation set already (the same roll-outs).
    let validated = |it: Option<usize>| {
        it.and_then(|it| dad.iterations.get(it))
            .map(|i| i.validation_aligned_error)
    };
    let initial_it = dad.plain_initial.as_ref().map(|_| 0);
    // When DaD selected its initial model, that is the initial model itself (one `Arc`):
    // its errors are the initial model's rows, not computed again.
    let same_model = Arc::ptr_eq(&initial, &dad.model);
    let mut summary: Vec<SummaryRow> = Vec::new();
    for (name, model, it) in [
        ("initial", &initial, initial_it),
        ("dad", &dad.model, Some(dad.best_iteration)),
    ] {
        for (set, trajs) in [("train", tr), ("validation", va), ("test", te)] {
            let known = if same_model && name == "dad" {
                let initial_row = summary
                    .iter()
                    .find(|r| r.model == "initial" && r.set == set);
                initial_row.map(|r| r.error)
            } else if set == "validation" {
                validated(it)
            } else {
                None
            };
            summary.push(SummaryRow {
                model: name,
                set,
                trajectories: trajs.len(),
                error: known.unwrap_or_else(|| multistep_error(model.as_ref(), trajs, project)),
            });
        }
    }
    Ok(FitOutcome {
        train,
        validation,
        test,
        validation_source,
        initial,
        dad,
        summary,
        projection,
    })
}

/// `dad fit` arguments.
#[derive(Debug, Clone, Default)]
pub struct FitArgs {
    /// The data file and its columns.
    pub data: DataArgs,
    /// Learner, at its defaults before `--set` (`ridge` or `rff`; default ridge).
    pub learner: Option<String>,
    /// Override a setting: `--set dad.iterations=10`, `--set learner.ridge.alpha=1e-3`.
    pub set: Vec<String>,
    /// Output folder (default `results/fit-<data file stem>`).
    pub out: Option<PathBuf>,
    /// Overwrite the files of an earlier fit in the output folder.
    pub force: bool,
    /// Print nothing on success.
    pub quiet: bool,
}

/// Runs `dad fit`.
///
/// # Errors
/// Exit 2 for bad settings, data the learner cannot fit, or an occupied output folder
/// (nothing written); exit 1 when the files cannot be written (the folder then reads as
/// incomplete: no `done`). Returns the text for stdout (the summary; empty when `quiet`).
pub fn run(args: FitArgs) -> Result<String, Error> {
    let (cfg, resolved) = FitConfig::load(args.learner.as_deref(), &args.set)?;
    let file = args.data.read(None)?;
    let label = args.data.data.display().to_string();
    // The learner failing on the data (non-finite pairs, a singular fit) is bad input too.
    let outcome = fit(&file, &cfg, &label).map_err(|e| match e {
        FitCommandError::NoTraining(_) | FitCommandError::Projection(_) => {
            Error::Input(e.to_string())
        }
        FitCommandError::Fit(_) => Error::Input(format!("{label}: {e}")),
        FitCommandError::Save(_) => Error::Run(format!("{label}: {e}")),
    })?;
    let save = |method: &str, model: &dyn Model, iteration: usize, err: f64| {
        ModelFile::new(
            method,
            model,
            iteration,
            err,
            file.state_columns.clone(),
            file.control_columns.clone(),
            &label,
            &resolved,
        )
        .map(|f| f.to_json())
        .map_err(|e| match e {
            // Finite data near the largest floats can still give a model that is not.
            ModelFileError::Invalid { msg, .. } => Error::Input(format!(
                "{label}: the fitted {method} model cannot be saved: {msg}"
            )),
            e => Error::Run(format!("{label}: {e}")),
        })
    };
    let initial_err = outcome
        .dad
        .iterations
        .first()
        .map_or(f64::NAN, |i| i.validation_error);
    let files = [
        ("fit.csv", fit_csv(&outcome.dad)),
        ("summary.csv", summary_csv(&outcome.summary)),
        ("config.toml", resolved.clone()),
        (
            "initial.model.json",
            save("initial", outcome.initial.as_ref(), 0, initial_err)?,
        ),
        (
            "dad.model.json",
            save(
                "dad",
                outcome.dad.model.as_ref(),
                outcome.dad.best_iteration,
                outcome.dad.validation_error,
            )?,
        ),
    ];
    let out = args.out.clone().unwrap_or_else(|| {
        let stem = args
            .data
            .data
            .file_stem()
            .map_or("data".into(), |s| s.to_string_lossy().into_owned());
        PathBuf::from("results").join(format!("fit-{stem}"))
    });
    write_folder(&out, &files, args.force)?;
    if args.quiet {
        return Ok(String::new());
    }
    Ok(format!(
        "{}models: {} and {}\n",
        summary_text(
            &outcome,
            cfg.learner.name(),
            cfg.dad.preset,
            &label,
            file.state_dim(),
            file.control_dim()
        ),
        out.join("initial.model.json").display(),
        out.join("dad.model.json").display()
    ))
}

/// The columns a saved model was fitted on, as a mapping for reading more data.
pub fn model_columns(m: &ModelFile) -> Columns {
    Columns {
        state: Some(m.state_columns.clone()),
        control: Some(m.control_columns.clone()),
    }
}
