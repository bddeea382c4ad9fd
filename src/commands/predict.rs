//! `dad predict`: a saved model's open-loop roll-out (Eq. 3) from each trajectory's true
//! x_0 under its recorded controls, written next to the truth in the trajectory format:
//! the input columns unchanged, then `pred_<state column>` for x̂_t and `error` for
//! ‖x_t − x̂_t‖₂ (`NaN` after a roll-out diverged).

use std::path::PathBuf;

use faer::ColRef;

use super::eval::load;
use super::{emit, DataArgs};
use crate::dad::rollout;
use crate::error::Error;

/// `dad predict` arguments.
#[derive(Debug, Clone, Default)]
pub struct PredictArgs {
    /// A model saved by `dad fit`.
    pub model: PathBuf,
    /// The data file and its columns (default: the columns the model was fitted on).
    pub data: DataArgs,
    /// Only the trajectories of this split (`train`, `validation`, `test`).
    pub split: Option<String>,
    /// Output file (default: stdout).
    pub out: Option<PathBuf>,
}

/// Runs `dad predict`.
///
/// # Errors
/// Exit 2 for bad input or a name clash of the added columns (nothing written), 1 when the
/// file cannot be written.
pub fn run(args: PredictArgs) -> Result<String, Error> {
    let (_, model, file, projection) = load(&args.model, &args.data, args.split.as_deref())?;
    let mut more: Vec<String> = file
        .state_columns
        .iter()
        .map(|c| format!("pred_{c}"))
        .collect();
    more.push("error".into());
    let taken: Vec<&String> = file
        .state_columns
        .iter()
        .chain(&file.control_columns)
        .chain(&file.extra_columns)
        .collect();
    if let Some(c) = more.iter().find(|c| taken.contains(c) || *c == "split") {
        return Err(Error::Input(format!(
            "{}: already has a column `{c}`, which dad predict adds",
            args.data.data.display()
        )));
    }
    let apply = |x: &mut [f64]| projection.apply(x);
    let project = projection.projects().then_some(&apply as _);
    let preds: Vec<_> = file
        .trajectories
        .iter()
        .map(|l| {
            rollout(
                model.as_ref(),
                &l.trajectory.states[0],
                &l.trajectory.controls,
                project,
            )
        })
        .collect();
    let n = file.state_dim();
    let value = |i: usize, t: usize| -> Vec<f64> {
        match preds[i].get(t) {
            Some(p) if p.iter().all(|v| v.is_finite()) => {
                let truth = file.trajectories[i].trajectory.states.col(t);
                let mut row: Vec<f64> = p.to_vec();
                row.push((truth - ColRef::from_slice(p)).norm_l2());
                row
            }
            _ => vec![f64::NAN; n + 1],
        }
    };
    emit(args.out.as_deref(), file.to_csv_with(&more, &value))
}
