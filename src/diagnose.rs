//! `dad diagnose CONFIG --iteration K`: why a learned model's steady-state LQR does or does
//! not hold the goal on the true system, compared like with like. For each trial, each data
//! source (the data set `dagger`'s loop collected by iteration K, and the one `dagger+dad`'s
//! loop collected) is fitted three ways through the one [`Fitter`] — plain, DaD, and DaD with
//! synthetic pairs from the exploration roll-outs only (`dad.sources = "exploration"`, the
//! open-loop-only test) — and for each fit it reports the LQR's closed-loop spectral radius
//! on the *true* linearisation at the goal (≥ 1: unstable on the real system), the radius the
//! model itself claims, the one-step and multi-step errors on the trial's test trajectories,
//! and the Jacobian entries that matter: for the helicopter the position and velocity
//! self-couplings `A[p,p]`, `A[v,v]` and the velocity-to-position `A[p,v]` (mean over the three
//! axes; the truth beside), for the arm the trim error ‖ū − ū*‖∞.

use std::fmt::Write as _;

use faer::Mat;

use crate::config::{ExperimentSpec, Method};
use crate::control::dare::spectral_radius;
use crate::control::lqr::{linearize, Linearization, Lqr};
use crate::control::oracle::TrueModel;
use crate::control::ControlError;
use crate::dad::{learner_seed, multistep_error, FitKind, Fitter, Sources};
use crate::data::Trajectory;
use crate::learn::{FitError, Model};
use crate::registry::ControllerConfig;
use crate::rng::{stream, Purpose};
use crate::trial::{Shared, TrialData};

/// Why `dad diagnose` cannot study a config (one line; the command prefixes the config).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DiagnoseError {
    /// The controller is not LQR.
    #[error("the controller is {controller}, not lqr: dad diagnose studies steady-state LQR")]
    NotLqr {
        /// The controller's registry name.
        controller: &'static str,
    },
    /// `--iteration` is past the experiment's last DAgger iteration.
    #[error("--iteration {iteration}: the experiment has iterations 0..{iterations}")]
    Iteration {
        /// The iteration asked for.
        iteration: usize,
        /// `experiment.iterations`.
        iterations: usize,
    },
    /// The expert (LQR on the true model) cannot be solved.
    #[error("LQR on the true model: {0}")]
    Expert(#[source] ControlError),
    /// The true system cannot be linearised at the goal.
    #[error("true linearisation: {0}")]
    TrueLinearization(#[source] ControlError),
    /// One of the three fits failed.
    #[error("trial {trial}: {fit} fit failed: {source}")]
    Fit {
        /// Trial index.
        trial: u32,
        /// `plain`, `dad` or `dad_exploration`.
        fit: &'static str,
        /// The learner's error.
        source: FitError,
    },
}

/// One fit's diagnosis.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnosis {
    /// Trial index.
    pub trial: u32,
    /// Whose loop collected the data: `dagger` or `dagger+dad`.
    pub data: &'static str,
    /// `plain`, `dad` or `dad_exploration`.
    pub fit: &'static str,
    /// ρ(A − BK) on the model's own linearisation (NaN when the LQR failed).
    pub rho_model: f64,
    /// ρ(A* − B*K) with the true linearisation.
    pub rho_true: f64,
    /// One-step error on the test trajectories.
    pub one_step: f64,
    /// Multi-step error on the test trajectories.
    pub multi_step: f64,
    /// The system's Jacobian entries (name, model value), see the module docs.
    pub entries: Vec<(&'static str, f64)>,
}

/// The three fits of a data source.
const FITS: [(&str, FitKind, Sources); 3] = [
    ("plain", FitKind::Plain, Sources::All),
    ("dad", FitKind::Dad, Sources::All),
    ("dad_exploration", FitKind::Dad, Sources::Exploration),
];

/// Helicopter indices: NED velocity and position.
const VEL: usize = 8;
const POS: usize = crate::system::helicopter::P0;

/// The Jacobian entries of `model` at (x̄, ū) that the module docs name for `system`.
fn entries(system: &str, a: &Mat<f64>, trim_error: f64) -> Vec<(&'static str, f64)> {
    let diag_mean = |r0: usize, c0: usize| (0..3).map(|i| a[(r0 + i, c0 + i)]).sum::<f64>() / 3.0;
    match system {
        "helicopter" if a.nrows() > POS + 2 => vec![
            ("A[p,p]", diag_mean(POS, POS)),
            ("A[v,v]", diag_mean(VEL, VEL)),
            ("A[p,v]", diag_mean(POS, VEL)),
        ],
        _ => vec![("|u-u*|", trim_error)],
    }
}

/// Diagnoses every trial of `spec` at DAgger iteration `iteration`.
///
/// # Errors
/// A [`DiagnoseError`]: the controller is not LQR, the iteration is out of range, the
/// expert cannot be built, or a fit fails.
pub fn diagnose(
    spec: &ExperimentSpec,
    iteration: usize,
) -> Result<(String, Vec<Diagnosis>), DiagnoseError> {
    let ControllerConfig::Lqr(lqr) = spec.config.controller.clone() else {
        return Err(DiagnoseError::NotLqr {
            controller: spec.config.controller.name(),
        });
    };
    if iteration >= spec.config.experiment.iterations {
        return Err(DiagnoseError::Iteration {
            iteration,
            iterations: spec.config.experiment.iterations,
        });
    }
    let (sys, task) = (spec.system.as_ref(), &spec.task);
    let truth = TrueModel::new(sys);
    let x_ref = task.reference_at(task.horizon).clone();
    let expert = lqr
        .solve(&truth, sys, task)
        .map_err(DiagnoseError::Expert)?;
    let star = linearize(
        &truth,
        sys,
        x_ref.as_ref(),
        expert.u_ref.as_ref(),
        lqr.error_map_step,
    )
    .map_err(DiagnoseError::TrueLinearization)?;
    let (a_true, _) = truth.jacobians(x_ref.as_ref(), expert.u_ref.as_ref());
    let mut header = format!(
        "{}: expert ρ(A* − B*K*) = {:.4}; iteration {iteration}; true",
        sys.name(),
        expert.rho
    );
    for (name, v) in entries(sys.name(), &a_true, 0.0) {
        let _ = write!(header, " {name} = {v:.4}");
    }
    let shared = Shared::build(spec);
    let seed = spec.config.experiment.seed;
    let mut rows = Vec::new();
    let project = |x: &mut [f64]| sys.project(x);
    for trial in 0..spec.config.experiment.trials as u32 {
        let data = TrialData::build(spec, &shared, trial);
        for method in [Method::Dagger, Method::DaggerDad] {
            // The data set of `method`'s loop at DAgger iteration `iteration`.
            let mut set: Vec<Trajectory> = data.initial.clone();
            let mut closed = vec![false; set.len()];
            if iteration > 0 {
                let (_, collected) =
                    crate::dagger::run_labelled(spec, &shared, &data, method, &|| {});
                for c in collected.into_iter().filter(|c| c.iteration <= iteration) {
                    set.push(c.trajectory);
                    closed.push(c.closed_loop);
                }
            }
            for (fit, kind, sources) in FITS {
                let dad = crate::dad::Dad {
                    sources,
                    ..spec.config.dad.clone()
                };
                let fitter = Fitter {
                    learner: spec.learner.as_ref(),
                    dad: &dad,
                    project: Some(&project),
                };
                // Fitted as `dad run` fits at that iteration: the same split and seeds.
                let mut rng = stream(seed, trial, Purpose::Dad, iteration as u32);
                let seed_k = learner_seed(seed, trial, iteration);
                let model = fitter
                    .fit_labelled(kind, &set, Some(&closed), seed_k, &mut rng)
                    .map_err(|source| DiagnoseError::Fit { trial, fit, source })?
                    .model;
                rows.push(one(
                    trial,
                    method.as_str(),
                    fit,
                    model.as_ref(),
                    &lqr,
                    spec,
                    &star,
                    &expert.u_ref,
                    &data,
                ));
            }
        }
    }
    Ok((header, rows))
}

/// One fit's row.
#[allow(clippy::too_many_arguments)]
fn one(
    trial: u32,
    data_source: &'static str,
    fit: &'static str,
    model: &dyn Model,
    lqr: &Lqr,
    spec: &ExperimentSpec,
    star: &Linearization,
    u_star: &faer::Col<f64>,
    data: &TrialData,
) -> Diagnosis {
    let (sys, task) = (spec.system.as_ref(), &spec.task);
    let project = |x: &mut [f64]| sys.project(x);
    let multi_step = multistep_error(model, &data.test, Some(&project));
    let one_step = {
        let steps: Vec<Trajectory> = data.test.iter().flat_map(|t| t.segments(1)).collect();
        multistep_error(model, &steps, Some(&project))
    };
    let (a_model, _) = model.jacobians(star.x_ref.as_ref(), u_star.as_ref());
    let nan_row = |entries| Diagnosis {
        trial,
        data: data_source,
        fit,
        rho_model: f64::NAN,
        rho_true: f64::NAN,
        one_step,
        multi_step,
        entries,
    };
    let Ok(policy) = lqr.solve(model, sys, task) else {
        return nan_row(entries(sys.name(), &a_model, f64::NAN));
    };
    let trim_error = (&policy.u_ref - u_star).norm_max();
    let Ok(lin) = linearize(
        model,
        sys,
        star.x_ref.as_ref(),
        policy.u_ref.as_ref(),
        lqr.error_map_step,
    ) else {
        return nan_row(entries(sys.name(), &a_model, trim_error));
    };
    // u − ū = F ẽ on the kept error coordinates: the true closed loop is A* + B* F.
    let f = Mat::from_fn(sys.control_dim(), star.keep.len(), |i, j| {
        policy.feedback[(i, star.keep[j])]
    });
    Diagnosis {
        trial,
        data: data_source,
        fit,
        rho_model: spectral_radius((&lin.a + &lin.b * &f).as_ref()).unwrap_or(f64::NAN),
        rho_true: spectral_radius((&star.a + &star.b * &f).as_ref()).unwrap_or(f64::NAN),
        one_step,
        multi_step,
        entries: entries(sys.name(), &a_model, trim_error),
    }
}

/// The printed table: every row, then the mean over trials per (data, fit) with the count
/// of trials whose true closed loop is stable (ρ < 1).
pub fn render(header: &str, rows: &[Diagnosis]) -> String {
    let mut s = format!("{header}\n");
    let names: Vec<&str> = rows
        .first()
        .map(|r| r.entries.iter().map(|e| e.0).collect())
        .unwrap_or_default();
    let _ = write!(
        s,
        "{:>5} {:<11} {:<16} {:>9} {:>9} {:>10} {:>11}",
        "trial", "data", "fit", "rho_model", "rho_true", "one-step", "multi-step"
    );
    for n in &names {
        let _ = write!(s, " {n:>9}");
    }
    s.push('\n');
    let line = |s: &mut String, trial: &str, r: &Diagnosis, rho_m: f64, rho_t: f64| {
        let _ = write!(
            s,
            "{trial:>5} {:<11} {:<16} {rho_m:>9.4} {rho_t:>9.4} {:>10.4} {:>11.4}",
            r.data, r.fit, r.one_step, r.multi_step
        );
        for (_, v) in &r.entries {
            let _ = write!(s, " {v:>9.4}");
        }
        s.push('\n');
    };
    for r in rows {
        line(&mut s, &r.trial.to_string(), r, r.rho_model, r.rho_true);
    }
    s.push_str("mean over trials (stable = trials with rho_true < 1):\n");
    let mut keys: Vec<(&str, &str)> = Vec::new();
    for r in rows {
        if !keys.contains(&(r.data, r.fit)) {
            keys.push((r.data, r.fit));
        }
    }
    for (data, fit) in keys {
        let mine: Vec<&Diagnosis> = rows
            .iter()
            .filter(|r| r.data == data && r.fit == fit)
            .collect();
        let mean = |f: &dyn Fn(&Diagnosis) -> f64| {
            crate::stats::mean(&mine.iter().map(|r| f(r)).collect::<Vec<_>>())
        };
        let stable = mine.iter().filter(|r| r.rho_true < 1.0).count();
        let avg = Diagnosis {
            trial: 0,
            data,
            fit,
            rho_model: mean(&|r| r.rho_model),
            rho_true: mean(&|r| r.rho_true),
            one_step: mean(&|r| r.one_step),
            multi_step: mean(&|r| r.multi_step),
            entries: (0..names.len())
                .map(|i| (names[i], mean(&|r: &Diagnosis| r.entries[i].1)))
                .collect(),
        };
        line(
            &mut s,
            &format!("{stable}/{}", mine.len()),
            &avg,
            avg.rho_model,
            avg.rho_true,
        );
    }
    s
}

/// Runs `dad diagnose`: loads the config and returns the rendered table.
///
/// # Errors
/// [`crate::Error::Config`] for a bad config, [`crate::Error::Input`] for one `dad diagnose`
/// cannot study (not LQR) or fits that fail.
pub fn run(args: &DiagnoseArgs) -> Result<String, crate::Error> {
    let spec = crate::experiment::load_spec(Some(&args.config), &args.set)?;
    let (header, rows) = diagnose(&spec, args.iteration)
        .map_err(|e| crate::Error::Input(format!("{}: {e}", args.config.display())))?;
    Ok(render(&header, &rows))
}

/// `dad diagnose` settings.
#[derive(Debug, Clone, Default)]
pub struct DiagnoseArgs {
    /// An experiment config whose controller is `lqr` (helicopter, Baxter).
    pub config: std::path::PathBuf,
    /// The DAgger iteration whose data sets are fitted (0 = the initial data).
    pub iteration: usize,
    /// Override a key: `--set experiment.trials=2` (repeatable).
    pub set: Vec<String>,
}
