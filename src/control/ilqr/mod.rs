//! Iterative LQR (Li & Todorov 2004; the paper's cartpole controller, §3.1) on a learned
//! model about a nominal reference trajectory, starting from an all-zero control sequence.
//!
//! Box limits on the control are respected inside the optimisation by smooth saturation:
//! the optimiser works on an unconstrained v and the model sees u = c + h·tanh((v − c)/h)
//! (c, h the centre and half-width of the box), so every plan is feasible. Backward pass
//! with Levenberg–Marquardt regularisation μ on Q_uu, forward pass with a backtracking line
//! search. The result runs on the true system as u_t = clip(ū_t + K_t (x_t − x̄_t)), where
//! (x̄, ū) is the optimised plan and K_t the feedback gain mapped through the saturation.
//!
//! The expert (iLQR on the true dynamics, [`Controller::expert`]) runs with its own cap and
//! tolerance (`expert_max_iterations`, `expert_tolerance`) so that it converges: the learned
//! models' plans keep `max_iterations` and `tolerance`. How it ended is reported
//! ([`IlqrReport`], one line in summary.txt).

mod line_search;

use faer::prelude::*;
use faer::{Col, ColRef, Mat};
use serde::{Deserialize, Serialize};

use super::{require_full_observation, ControlError, Controller, Expert, Policy};
use crate::check::Invalid;
use crate::control::oracle::TrueModel;
use crate::learn::Model;
use crate::rng::TrialRng;
use crate::system::System;
use crate::task::Task;

/// iLQR parameters.
///
#[doc = include_str!("../../keys/controller.ilqr.md")]
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Ilqr {
    /// Outer iterations.
    pub max_iterations: usize,
    /// Relative convergence tolerance.
    pub tolerance: f64,
    /// Outer iterations of the expert's plan on the true dynamics.
    pub expert_max_iterations: usize,
    /// Relative convergence tolerance of the expert's plan.
    pub expert_tolerance: f64,
    /// Initial regularisation.
    pub mu_init: f64,
    /// Largest regularisation before giving up.
    pub mu_max: f64,
    /// Line-search halvings.
    pub line_search_steps: usize,
    /// Penalty on the saturated part of the control.
    pub saturation_penalty: f64,
}

crate::kind::keys!(Ilqr, "../../keys/controller.ilqr.md");

impl Default for Ilqr {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            tolerance: 1e-6,
            expert_max_iterations: 2000,
            expert_tolerance: 1e-9,
            mu_init: 1e-6,
            mu_max: 1e10,
            line_search_steps: 12,
            saturation_penalty: 1e-3,
        }
    }
}

impl Ilqr {
    /// Checks ranges.
    ///
    /// # Errors
    /// `(key, reason)` for the first invalid parameter.
    pub fn validate(&self) -> Result<(), Invalid> {
        use crate::check::*;
        if self.max_iterations == 0 {
            return Err(Invalid::new("max_iterations".into(), "must be >= 1".into()));
        }
        positive("tolerance", self.tolerance)?;
        if self.expert_max_iterations == 0 {
            return Err(Invalid::new(
                "expert_max_iterations".into(),
                "must be >= 1".into(),
            ));
        }
        positive("expert_tolerance", self.expert_tolerance)?;
        non_negative("mu_init", self.mu_init)?;
        positive("mu_max", self.mu_max)?;
        if self.mu_max <= self.mu_init {
            return Err(Invalid::new("mu_max".into(), "must be > mu_init".into()));
        }
        if self.line_search_steps == 0 {
            return Err(Invalid::new(
                "line_search_steps".into(),
                "must be >= 1".into(),
            ));
        }
        non_negative("saturation_penalty", self.saturation_penalty)
    }
}

/// The smooth box u = c + h·tanh((v − c)/h) per coordinate, or the identity.
#[derive(Debug, Clone)]
struct Squash {
    bounds: Option<(Col<f64>, Col<f64>)>,
}

impl Squash {
    /// (u, du/dv) for v.
    fn apply(&self, v: &Col<f64>) -> (Col<f64>, Col<f64>) {
        match &self.bounds {
            None => (v.clone(), Col::from_fn(v.nrows(), |_| 1.0)),
            Some((lo, hi)) => {
                let mut u = Col::zeros(v.nrows());
                let mut d = Col::zeros(v.nrows());
                for i in 0..v.nrows() {
                    let (c, h) = ((hi[i] + lo[i]) / 2.0, (hi[i] - lo[i]) / 2.0);
                    let th = ((v[i] - c) / h).tanh();
                    u[i] = c + h * th;
                    d[i] = 1.0 - th * th;
                }
                (u, d)
            }
        }
    }
}

/// A backward pass: feed-forward steps k_t, gains K_t, and the expected cost decrease.
type Gains = (Vec<Col<f64>>, Vec<Mat<f64>>, f64);

/// A forward pass about a plan: (plan, k_t, K_t, step size α).
type Step<'a> = (&'a Plan, &'a [Col<f64>], &'a [Mat<f64>], f64);

/// A plan: states x̄_0..x̄_T, unconstrained v_0..v_{T−1}, applied ū_t and its cost.
struct Plan {
    xs: Vec<Col<f64>>,
    vs: Vec<Col<f64>>,
    us: Vec<Col<f64>>,
    cost: f64,
}

/// Why an iLQR optimisation stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IlqrStop {
    /// An accepted step lowered the cost by less than the tolerance (relative).
    Converged,
    /// The iteration cap was reached first.
    IterationCap,
    /// No descent step was found even with the regularisation at `mu_max`.
    NoDescent,
}

/// How an iLQR optimisation ended.
#[derive(Debug, Clone, PartialEq)]
pub struct IlqrReport {
    /// Outer iterations run (rejected ones included).
    pub iterations: usize,
    /// The cap they ran under.
    pub max_iterations: usize,
    /// Accepted steps.
    pub accepted: usize,
    /// (J_old − J_new)/|J_old| of the last accepted step; NaN when none was accepted.
    pub last_relative_decrease: f64,
    /// The tolerance on it.
    pub tolerance: f64,
    /// Why it stopped.
    pub stop: IlqrStop,
    /// Cost of the final plan (on the model it planned with).
    pub cost: f64,
}

impl IlqrReport {
    /// One line for summary.txt.
    pub fn line(&self) -> String {
        let how = match self.stop {
            IlqrStop::Converged => "converged: yes",
            IlqrStop::IterationCap => "converged: no (iteration cap)",
            IlqrStop::NoDescent => "converged: no (no descent step at mu_max)",
        };
        format!(
            "iLQR {how}, {} of {} iterations ({} accepted), last relative decrease {:.3e} \
             (tolerance {:e}), plan cost {:.4}",
            self.iterations,
            self.max_iterations,
            self.accepted,
            self.last_relative_decrease,
            self.tolerance,
            self.cost
        )
    }
}

/// The time-varying affine feedback u_t = clip(ū_t + K_t (x_t − x̄_t)).
pub struct IlqrPolicy {
    /// Planned states x̄_0..x̄_T.
    pub states: Vec<Col<f64>>,
    /// Planned (feasible) controls ū_0..ū_{T−1}.
    pub controls: Vec<Col<f64>>,
    /// Gains K_t (m × n) in applied-control units.
    pub gains: Vec<Mat<f64>>,
    bounds: Option<(Col<f64>, Col<f64>)>,
}

impl Policy for IlqrPolicy {
    fn act(&self, t: usize, x: ColRef<'_, f64>, _rng: &mut TrialRng) -> Col<f64> {
        let t = t.min(self.controls.len() - 1);
        let dx = Col::from_fn(x.nrows(), |i| x[i] - self.states[t][i]);
        let mut u = &self.controls[t] + &self.gains[t] * &dx;
        if let Some((lo, hi)) = &self.bounds {
            for i in 0..u.nrows() {
                u[i] = u[i].clamp(lo[i], hi[i]);
            }
        }
        if !u.iter().all(|v| v.is_finite()) {
            u = self.controls[t].clone();
        }
        u
    }
}

/// What every roll-out of one [`Ilqr::plan_report`] shares: the model rolled out, the
/// system (its cost terms and projection), the task, the control squashing and x_0.
struct Problem<'a> {
    model: &'a dyn Model,
    sys: &'a dyn System,
    task: &'a Task,
    squash: &'a Squash,
    x0: &'a Col<f64>,
}

impl Ilqr {
    fn stage_cost(
        &self,
        sys: &dyn System,
        task: &Task,
        t: usize,
        x: &Col<f64>,
        v: &Col<f64>,
        u: &Col<f64>,
    ) -> f64 {
        let sat: f64 = v.iter().zip(u.iter()).map(|(a, b)| (a - b) * (a - b)).sum();
        task.stage_cost(sys, t, x.as_ref(), u.as_ref()) + self.saturation_penalty * sat
    }

    /// Rolls the model forward with v_t = v̄_t + α k_t + K_t (x_t − x̄_t).
    fn forward(&self, p: &Problem<'_>, base: Option<Step<'_>>, vs0: &[Col<f64>]) -> Option<Plan> {
        let horizon = vs0.len();
        let mut xs = Vec::with_capacity(horizon + 1);
        let mut vs = Vec::with_capacity(horizon);
        let mut us = Vec::with_capacity(horizon);
        xs.push(p.x0.clone());
        let mut cost = 0.0;
        for t in 0..horizon {
            let v = match base {
                None => vs0[t].clone(),
                Some((plan, ks, gains, alpha)) => {
                    let dx = &xs[t] - &plan.xs[t];
                    &plan.vs[t] + Scale(alpha) * &ks[t] + &gains[t] * &dx
                }
            };
            let (u, _) = p.squash.apply(&v);
            cost += self.stage_cost(p.sys, p.task, t, &xs[t], &v, &u);
            let mut next = p.model.predict(xs[t].as_ref(), u.as_ref());
            p.sys.project(crate::data::values_mut(&mut next));
            if !next.iter().all(|x| x.is_finite()) || !cost.is_finite() {
                return None;
            }
            xs.push(next);
            vs.push(v);
            us.push(u);
        }
        cost += p.task.terminal_cost(p.sys, xs[horizon].as_ref());
        cost.is_finite().then_some(Plan { xs, vs, us, cost })
    }

    /// Optimises the plan from `x0`; returns the policy and its predicted cost.
    ///
    /// # Errors
    /// As [`Ilqr::plan_report`].
    pub fn plan(
        &self,
        model: &dyn Model,
        sys: &dyn System,
        task: &Task,
        x0: &Col<f64>,
    ) -> Result<(IlqrPolicy, f64), ControlError> {
        self.plan_report(model, sys, task, x0)
            .map(|(policy, report)| (policy, report.cost))
    }

    /// Optimises the plan from `x0` under `max_iterations` and `tolerance`; returns the
    /// policy and how the optimisation ended.
    ///
    /// # Errors
    /// [`ControlError::Diverged`] when the model's roll-out of the initial controls is not
    /// finite, [`ControlError::NoConvergence`] when the regularisation exceeds `mu_max`
    /// before any step was accepted.
    pub fn plan_report(
        &self,
        model: &dyn Model,
        sys: &dyn System,
        task: &Task,
        x0: &Col<f64>,
    ) -> Result<(IlqrPolicy, IlqrReport), ControlError> {
        let squash = Squash {
            bounds: sys.control_bounds(),
        };
        let problem = Problem {
            model,
            sys,
            task,
            squash: &squash,
            x0,
        };
        let m = model.control_dim();
        let zeros = vec![Col::zeros(m); task.horizon];
        let mut plan = self.forward(&problem, None, &zeros).ok_or_else(|| {
            ControlError::Diverged("roll-out of the zero control sequence is not finite".into())
        })?;
        let mut mu = self.mu_init;
        let mut gains = vec![Mat::zeros(m, model.state_dim()); task.horizon];
        let mut have_gains = false;
        let (mut iterations, mut accepted_steps, mut last_rel) = (0, 0, f64::NAN);
        let mut stop = IlqrStop::IterationCap;
        // The Jacobians along the current plan: recomputed only when a step is accepted (a
        // raised µ or a failed line search keeps the plan, and so its Jacobians).
        let along = |plan: &Plan| model.jacobians_along(&plan.xs[..task.horizon], &plan.us);
        let mut jac: Option<Vec<(Mat<f64>, Mat<f64>)>> = None;
        for _ in 0..self.max_iterations {
            iterations += 1;
            let j = jac.get_or_insert_with(|| along(&plan));
            crate::profile::ILQR.add(0);
            let Some((ks, ks_gain, expected)) = self.backward(j, task, &squash, &plan, mu) else {
                mu = (mu * 10.0).max(1e-6);
                if mu > self.mu_max {
                    stop = IlqrStop::NoDescent;
                    break;
                }
                continue;
            };
            let dir = line_search::Direction {
                plan: &plan,
                ks: &ks,
                gains: &ks_gain,
                expected,
            };
            let accepted = self.line_search(&problem, &dir, &zeros);
            match accepted {
                Some(p) => {
                    let rel = (plan.cost - p.cost) / plan.cost.abs().max(1e-300);
                    plan = p;
                    jac = None;
                    gains = ks_gain;
                    have_gains = true;
                    mu = (mu / 10.0).max(self.mu_init);
                    accepted_steps += 1;
                    last_rel = rel;
                    if rel < self.tolerance {
                        stop = IlqrStop::Converged;
                        break;
                    }
                }
                None => {
                    mu = (mu * 10.0).max(1e-6);
                    if mu > self.mu_max {
                        stop = IlqrStop::NoDescent;
                        break;
                    }
                }
            }
        }
        if !have_gains {
            // No accepted step: recompute the gains about the initial plan so the policy still
            // has feedback; fail only if even that is impossible.
            let (_, g, _) = self
                .backward(
                    jac.get_or_insert_with(|| along(&plan)),
                    task,
                    &squash,
                    &plan,
                    self.mu_max,
                )
                .ok_or_else(|| {
                    ControlError::NoConvergence("no positive-definite backward pass".into())
                })?;
            gains = g;
        }
        // Gains in applied-control units: du = diag(∂u/∂v)·K dx.
        let applied: Vec<Mat<f64>> = plan
            .vs
            .iter()
            .zip(&gains)
            .map(|(v, k)| {
                let (_, du) = squash.apply(v);
                Mat::from_fn(k.nrows(), k.ncols(), |i, j| du[i] * k[(i, j)])
            })
            .collect();
        let report = IlqrReport {
            iterations,
            max_iterations: self.max_iterations,
            accepted: accepted_steps,
            last_relative_decrease: last_rel,
            tolerance: self.tolerance,
            stop,
            cost: plan.cost,
        };
        Ok((
            IlqrPolicy {
                states: plan.xs,
                controls: plan.us,
                gains: applied,
                bounds: sys.control_bounds(),
            },
            report,
        ))
    }

    /// These settings with the expert's cap and tolerance in place of the learned model's.
    pub fn for_expert(&self) -> Ilqr {
        Ilqr {
            max_iterations: self.expert_max_iterations,
            tolerance: self.expert_tolerance,
            ..self.clone()
        }
    }
}

impl Controller for Ilqr {
    fn name(&self) -> &'static str {
        "ilqr"
    }
    fn synthesize(
        &self,
        model: &dyn Model,
        system: &dyn System,
        task: &Task,
    ) -> Result<Box<dyn Policy>, ControlError> {
        crate::profile::SYNTHESES.add(0);
        let x0 = system.observe(system.nominal_initial_state().as_ref());
        let (policy, _) = self.plan(model, system, task, &x0)?;
        Ok(Box::new(policy))
    }
    /// [`Controller::expert_report`]'s policy.
    fn expert(&self, system: &dyn System, task: &Task) -> Result<Box<dyn Policy>, ControlError> {
        self.expert_report(system, task).map(|e| e.policy)
    }
    /// The plan on [`TrueModel`] (exact Jacobians where the system has them) with
    /// `expert_max_iterations` and `expert_tolerance` ([`Ilqr::for_expert`]); the note is
    /// [`IlqrReport::line`].
    fn expert_report(&self, system: &dyn System, task: &Task) -> Result<Expert, ControlError> {
        require_full_observation(self.name(), system)?;
        let x0 = system.observe(system.nominal_initial_state().as_ref());
        let (policy, report) =
            self.for_expert()
                .plan_report(&TrueModel::new(system), system, task, &x0)?;
        Ok(Expert {
            policy: Box::new(policy),
            note: Some(report.line()),
        })
    }
}

mod backward;

#[cfg(test)]
mod tests;
