//! iLQR's backtracking line search: step sizes α = 1, ½, ¼, … (`line_search_steps` of
//! them), the first whose cost decrease is a fair share of the predicted one is taken.
//!
//! A model that advances a batch of states for about the cost of one
//! ([`Model::batch_width`]: the true simulators, whose steps run on SIMD lanes) rolls that
//! many step sizes out together, in lockstep, one [`Model::predict_batch`] per time step.
//! The step taken, and every bit of its plan, are those of trying one step size at a time:
//! each candidate's roll-out does the same arithmetic as [`Ilqr::forward`] (a batch
//! prediction has the bits of single ones), and the candidates are judged in order.

use faer::prelude::*;
use faer::{Col, Mat};

use super::{Ilqr, Plan, Problem};
#[cfg(doc)]
use crate::learn::Model;

/// The descent direction of one backward pass about `plan`: feed-forward terms k_t (m),
/// gains K_t (m × n) and the predicted decrease of a full step.
pub(super) struct Direction<'a> {
    pub plan: &'a Plan,
    pub ks: &'a [Col<f64>],
    pub gains: &'a [Mat<f64>],
    pub expected: f64,
}

/// One candidate's roll-out in progress.
struct Lane {
    alpha: f64,
    xs: Vec<Col<f64>>,
    vs: Vec<Col<f64>>,
    us: Vec<Col<f64>>,
    cost: f64,
    alive: bool,
}

impl Ilqr {
    /// The first acceptable step along `dir` (see the module doc), or `None`.
    pub(super) fn line_search(
        &self,
        p: &Problem<'_>,
        dir: &Direction<'_>,
        zeros: &[Col<f64>],
    ) -> Option<Plan> {
        let alphas: Vec<f64> = std::iter::successors(Some(1.0), |a| Some(a * 0.5))
            .take(self.line_search_steps)
            .collect();
        let accept = |alpha: f64, p: &Plan| {
            let (cost, predicted) = (dir.plan.cost, alpha * dir.expected.max(0.0));
            p.cost < cost && (cost - p.cost) >= 1e-4 * predicted.min(cost - p.cost + 1.0)
        };
        for group in alphas.chunks(p.model.batch_width().max(1)) {
            let plans = if let [alpha] = group {
                let step = Some((dir.plan, dir.ks, dir.gains, *alpha));
                vec![self.forward(p, step, zeros)]
            } else {
                self.forward_lanes(p, dir, group)
            };
            for (&alpha, p) in group.iter().zip(plans) {
                if let Some(p) = p.filter(|p| accept(alpha, p)) {
                    return Some(p);
                }
            }
        }
        None
    }

    /// [`Ilqr::forward`] for every step size of `alphas` at once: the roll-outs advance
    /// together, one batch prediction per time step over the candidates still finite.
    fn forward_lanes(
        &self,
        p: &Problem<'_>,
        dir: &Direction<'_>,
        alphas: &[f64],
    ) -> Vec<Option<Plan>> {
        let (horizon, n) = (dir.plan.vs.len(), p.model.state_dim());
        let mut lanes: Vec<Lane> = alphas
            .iter()
            .map(|&alpha| Lane {
                alpha,
                xs: vec![p.x0.clone()],
                vs: Vec::with_capacity(horizon),
                us: Vec::with_capacity(horizon),
                cost: 0.0,
                alive: true,
            })
            .collect();
        let (mut x, mut u, mut out) = (Vec::new(), Vec::new(), Vec::new());
        for t in 0..horizon {
            x.clear();
            u.clear();
            for lane in lanes.iter_mut().filter(|l| l.alive) {
                let dx = &lane.xs[t] - &dir.plan.xs[t];
                let v = &dir.plan.vs[t] + Scale(lane.alpha) * &dir.ks[t] + &dir.gains[t] * &dx;
                let (ut, _) = p.squash.apply(&v);
                lane.cost += self.stage_cost(p.sys, p.task, t, &lane.xs[t], &v, &ut);
                x.extend(lane.xs[t].iter());
                u.extend(ut.iter());
                lane.vs.push(v);
                lane.us.push(ut);
            }
            if x.is_empty() {
                break;
            }
            out.resize(x.len(), 0.0);
            p.model.predict_batch(&x, &u, &mut out);
            let live = lanes.iter_mut().filter(|l| l.alive);
            for (lane, pred) in live.zip(out.chunks_exact(n.max(1))) {
                let mut next = Col::from_fn(n, |i| pred[i]);
                p.sys.project(crate::data::values_mut(&mut next));
                lane.alive = next.iter().all(|v| v.is_finite()) && lane.cost.is_finite();
                lane.xs.push(next);
            }
        }
        lanes
            .into_iter()
            .map(|lane| {
                if !lane.alive {
                    return None;
                }
                let cost = lane.cost + p.task.terminal_cost(p.sys, lane.xs[horizon].as_ref());
                cost.is_finite().then_some(Plan {
                    xs: lane.xs,
                    vs: lane.vs,
                    us: lane.us,
                    cost,
                })
            })
            .collect()
    }
}
