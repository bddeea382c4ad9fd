//! `dad eval`: a saved model's multi-step error on trajectories (per trajectory, per split
//! and overall, the aligned error of [`crate::dad::trajectory_error`]) and its error as a
//! function of the prediction horizon k = 1…T: the k-step error ‖x_k − x̂_k‖ of the
//! open-loop roll-out x̂ from x_0 under the recorded controls (Eq. 3), the curve DaD lowers.

use std::path::PathBuf;

use faer::ColRef;

use super::fit::{model_columns, StateProjection};
use super::{num, write_folder, DataArgs, SummaryLine};
use crate::dad::{multistep_error, rollout, trajectory_error, Projection};
use crate::data::Trajectory;
use crate::error::Error;
use crate::learn::Model;
use crate::model_file::ModelFile;
use crate::table::{self, Num};
use crate::trajio::{Logged, Split, TrajectoryFile};

/// One point of the horizon curve (one `horizon.csv` row).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct HorizonPoint {
    /// k.
    pub horizon: usize,
    /// Mean over the trajectories with at least k steps of ‖x_k − x̂_k‖₂ (infinite when a
    /// roll-out diverged before k).
    #[serde(serialize_with = "crate::table::as_num")]
    pub error: f64,
    /// How many trajectories have at least k steps.
    pub trajectories: usize,
    /// The multi-step error with roll-outs cut at k: mean over the same trajectories of
    /// sqrt(mean over t = 1..k of ‖x_t − x̂_t‖²). At k = T it is the multi-step error when
    /// all trajectories have T steps.
    #[serde(serialize_with = "crate::table::as_num")]
    pub multistep_error: f64,
}

/// ‖x_t − x̂_t‖₂ for t = 1..T along `tr` (infinite after the roll-out stopped).
pub fn step_errors(model: &dyn Model, tr: &Trajectory, project: Projection<'_>) -> Vec<f64> {
    let pred = rollout(model, &tr.states[0], &tr.controls, project);
    (1..tr.states.len())
        .map(|t| match pred.get(t) {
            Some(p) => {
                let e = (tr.states.col(t) - ColRef::from_slice(p)).norm_l2();
                if e.is_finite() {
                    e
                } else {
                    f64::INFINITY
                }
            }
            None => f64::INFINITY,
        })
        .collect()
}

/// The horizon curve of `model` on `trajectories`, k = 1 … the longest T.
pub fn horizon_curve(
    model: &dyn Model,
    trajectories: &[Trajectory],
    project: Projection<'_>,
) -> Vec<HorizonPoint> {
    let errors: Vec<Vec<f64>> = trajectories
        .iter()
        .map(|t| step_errors(model, t, project))
        .collect();
    let longest = errors.iter().map(Vec::len).max().unwrap_or(0);
    let mut cumulative: Vec<f64> = vec![0.0; errors.len()];
    (1..=longest)
        .map(|k| {
            let (mut sum, mut ms, mut n) = (0.0, 0.0, 0);
            for (e, c) in errors.iter().zip(cumulative.iter_mut()) {
                if let Some(v) = e.get(k - 1) {
                    *c += v * v;
                    sum += v;
                    ms += (*c / k as f64).sqrt();
                    n += 1;
                }
            }
            HorizonPoint {
                horizon: k,
                error: sum / n as f64,
                trajectories: n,
                multistep_error: ms / n as f64,
            }
        })
        .collect()
}

/// `horizon.csv`: `horizon,error,trajectories,multistep_error`.
pub fn horizon_csv(curve: &[HorizonPoint]) -> String {
    table::csv(curve.iter().copied())
}

/// `dad eval` arguments.
#[derive(Debug, Clone, Default)]
pub struct EvalArgs {
    /// A model saved by `dad fit` (`dad.model.json`, `initial.model.json`).
    pub model: PathBuf,
    /// The data file and its columns (default: the columns the model was fitted on).
    pub data: DataArgs,
    /// Only the trajectories of this split (`train`, `validation`, `test`).
    pub split: Option<String>,
    /// Write `summary.csv`, `trajectories.csv` and `horizon.csv` into this folder.
    pub out: Option<PathBuf>,
    /// Overwrite earlier files in `--out`.
    pub force: bool,
}

/// Reads the model and the data (its columns default to the model's), keeps `split`,
/// checks that the dimensions agree, and returns the state projection the model was fitted
/// with (`fit.projection` in its config).
///
/// # Errors
/// [`Error::Input`] (exit 2) for a bad model file, bad data, an unknown split or a
/// dimension mismatch.
pub fn load(
    model: &std::path::Path,
    data: &DataArgs,
    split: Option<&str>,
) -> Result<(ModelFile, Box<dyn Model>, TrajectoryFile, StateProjection), Error> {
    let mf = ModelFile::read(model).map_err(|e| Error::Input(e.to_string()))?;
    let m = mf.build().map_err(|e| Error::Input(e.to_string()))?;
    let mut file = data.read(Some(&model_columns(&mf)))?;
    if file.state_dim() != m.state_dim() || file.control_dim() != m.control_dim() {
        return Err(Error::Input(format!(
            "{}: {} states and {} controls, but the model {} has {} and {}",
            data.data.display(),
            file.state_dim(),
            file.control_dim(),
            model.display(),
            m.state_dim(),
            m.control_dim()
        )));
    }
    let projection = StateProjection::of_saved(&mf.config, m.state_dim())
        .map_err(|e| Error::Input(format!("{}: {e}", model.display())))?;
    if let Some(s) = split {
        let s = Split::parse(s).ok_or_else(|| {
            Error::Input(format!("--split {s}: expected train, validation or test"))
        })?;
        file.trajectories.retain(|l| l.split == s);
        if file.trajectories.is_empty() {
            return Err(Error::Input(format!(
                "{}: no trajectory has split {}",
                data.data.display(),
                s.as_str()
            )));
        }
    }
    Ok((mf, m, file, projection))
}

/// Runs `dad eval`.
///
/// # Errors
/// [`Error::Input`] for bad input (nothing written), [`Error::Run`] when files cannot be
/// written. Returns the text for stdout.
pub fn run(args: EvalArgs) -> Result<String, Error> {
    use std::fmt::Write as _;
    let (mf, model, file, projection) = load(&args.model, &args.data, args.split.as_deref())?;
    let m = model.as_ref();
    let apply = |x: &mut [f64]| projection.apply(x);
    let project: Projection = projection.projects().then_some(&apply);
    let all: Vec<Trajectory> = file
        .trajectories
        .iter()
        .map(|l| l.trajectory.clone())
        .collect();
    let mut sets: Vec<(&str, Vec<Trajectory>)> = vec![("all", all.clone())];
    for s in [Split::Train, Split::Validation, Split::Test] {
        let t = file.of_split(s);
        if !t.is_empty() {
            sets.push((s.as_str(), t));
        }
    }
    let summary = table::csv(sets.iter().map(|(name, trajs)| SummaryLine {
        model: &mf.method,
        set: name,
        trajectories: trajs.len(),
        error: Num(multistep_error(m, trajs, project)),
    }));
    let per = per_trajectory_csv(m, &file.trajectories, project);
    let curve = horizon_curve(m, &all, project);
    if let Some(out) = &args.out {
        write_folder(
            out,
            &[
                ("summary.csv", summary.clone()),
                ("trajectories.csv", per),
                ("horizon.csv", horizon_csv(&curve)),
            ],
            args.force,
        )?;
    }
    let mut text = String::new();
    let _ = writeln!(
        text,
        "dad eval {} ({}, {}, DaD iteration {}) on {}",
        args.model.display(),
        mf.model.learner(),
        mf.method,
        mf.dad_iteration,
        args.data.data.display()
    );
    let _ = writeln!(text, "multi-step error:");
    for (name, trajs) in &sets {
        let _ = writeln!(
            text,
            "  {name:<12} {:>5} trajectories  {}",
            trajs.len(),
            num(multistep_error(m, trajs, project))
        );
    }
    let marks: Vec<String> = curve
        .iter()
        .filter(|p| {
            [1, 2, 5, 10, 20, 50, 100, 200, 500].contains(&p.horizon) || p.horizon == curve.len()
        })
        .map(|p| format!("k={} {:.6}", p.horizon, p.error))
        .collect();
    let _ = writeln!(text, "k-step error: {}", marks.join(", "));
    if let Some(out) = &args.out {
        let _ = writeln!(text, "files in {}", out.display());
    }
    Ok(text)
}

/// `trajectories.csv`: `traj,split,steps,error`, one row per trajectory.
fn per_trajectory_csv(
    model: &dyn Model,
    trajectories: &[Logged],
    project: Projection<'_>,
) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let _ = w.write_record(["traj", "split", "steps", "error"]);
    for l in trajectories {
        let e = trajectory_error(model, &l.trajectory, project);
        let _ = w.write_record([
            l.id.clone(),
            l.split.as_str().to_string(),
            l.trajectory.len().to_string(),
            num(e),
        ]);
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::ridge::RidgeModel;
    use crate::learn::Learned;
    use crate::learn::Standardizer;
    use faer::{Col, Mat};

    /// x' = x + 0.1 (one state, one control, ignored).
    fn drift() -> Learned {
        let mut w = Mat::zeros(3, 1);
        w[(2, 0)] = 0.1;
        Learned::Ridge(RidgeModel::new(
            w,
            Standardizer {
                mean: vec![0.0; 2],
                std: vec![1.0; 2],
            },
            1,
            1,
        ))
    }

    #[test]
    fn horizon_curve_of_a_constant_bias_grows_linearly_and_ends_at_the_multistep_error() {
        // Truth stays at 0; the model drifts by 0.1 per step: ‖x_k − x̂_k‖ = 0.1 k.
        let tr = Trajectory {
            states: vec![Col::zeros(1); 5].into(),
            controls: vec![Col::zeros(1); 4].into(),
        };
        let short = Trajectory {
            states: vec![Col::zeros(1); 3].into(),
            controls: vec![Col::zeros(1); 2].into(),
        };
        let m = drift();
        let curve = horizon_curve(&m, &[tr.clone(), short], None);
        assert_eq!(curve.len(), 4);
        for p in &curve {
            assert!((p.error - 0.1 * p.horizon as f64).abs() < 1e-12, "{p:?}");
        }
        assert_eq!(
            curve.iter().map(|p| p.trajectories).collect::<Vec<_>>(),
            [2, 2, 1, 1]
        );
        let last = &curve[3];
        let whole = trajectory_error(&m, &tr, None);
        assert!((last.multistep_error - whole).abs() < 1e-15);
    }
}
