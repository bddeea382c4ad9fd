//! Running a policy on the true system: one roll-out with its cumulative cost (Eq. 6), and
//! the evaluation of a policy over the trial's fixed evaluation roll-outs. The loop holds the
//! simulator state; everything else sees its observation (`System::observe`).

use faer::Col;

use crate::control::Policy;
use crate::data::Trajectory;
use crate::rng::{stream, Purpose, TrialRng};
use crate::system::System;
use crate::task::Task;

/// A roll-out on the true system.
pub struct Rollout {
    /// The observations ([`System::observe`] of the simulator states) and controls, truncated
    /// before the first non-finite state.
    pub trajectory: Trajectory,
    /// Cumulative cost, capped at the task's `cost_cap`.
    pub cost: f64,
    /// True when the system left its valid region (crash, blow-up); the cost is then the cap.
    pub failed: bool,
}

/// Runs `policy` for the task's horizon from the simulator state `s0`, noise from `rng`.
///
/// The simulator state s_t stays here: [`System::step`] and [`System::is_failed`] take it.
/// The policy, the cost (Eq. 6) and the recorded trajectory see x_t = `observe(s_t)` only.
pub fn rollout(
    system: &dyn System,
    policy: &dyn Policy,
    task: &Task,
    s0: Col<f64>,
    rng: &mut TrialRng,
) -> Rollout {
    let mut states = vec![system.observe(s0.as_ref())];
    let mut s = s0;
    let mut controls = Vec::with_capacity(task.horizon);
    let mut cost = 0.0;
    let mut failed = false;
    for t in 0..task.horizon {
        let x = &states[t];
        let u = policy.act(t, x.as_ref(), rng);
        cost += task.stage_cost(system, t, x.as_ref(), u.as_ref());
        let next = system.step(s.as_ref(), u.as_ref(), Some(rng));
        let finite = next.iter().all(|v| v.is_finite()) && u.iter().all(|v| v.is_finite());
        if !finite || system.is_failed(next.as_ref()) || !cost.is_finite() {
            failed = true;
            if finite {
                controls.push(u);
                states.push(system.observe(next.as_ref()));
            }
            break;
        }
        controls.push(u);
        states.push(system.observe(next.as_ref()));
        s = next;
    }
    if !failed {
        cost += task.terminal_cost(system, states[task.horizon].as_ref());
    }
    let cost = if failed || !cost.is_finite() {
        task.cost_cap
    } else {
        cost.min(task.cost_cap)
    };
    Rollout {
        trajectory: Trajectory { states, controls },
        cost,
        failed,
    }
}

/// `n` roll-outs of `policy`, roll-out r drawing its initial state and noise from stream
/// (seed, trial, purpose, base + r).
#[allow(clippy::too_many_arguments)]
fn seeded_rollouts<'a>(
    system: &'a dyn System,
    policy: &'a dyn Policy,
    task: &'a Task,
    n: usize,
    seed: u64,
    trial: u32,
    purpose: Purpose,
    base: u32,
) -> impl Iterator<Item = Rollout> + 'a {
    (0..n).map(move |r| {
        let mut rng = stream(seed, trial, purpose, base + r as u32);
        let x0 = system.sample_initial_state(&mut rng);
        rollout(system, policy, task, x0, &mut rng)
    })
}

/// Mean cost of `policy` over the trial's `n` roll-outs of `purpose` (roll-out r: initial
/// state and noise from stream (seed, trial, purpose, r)), and how many of them failed.
/// `purpose` is [`Purpose::Eval`] (the roll-outs every iteration is scored on, so
/// best-so-far selects on them) or [`Purpose::FreshEval`] (roll-outs no selection has
/// seen, for the returned policy).
pub fn evaluate(
    system: &dyn System,
    policy: &dyn Policy,
    task: &Task,
    n: usize,
    seed: u64,
    trial: u32,
    purpose: Purpose,
) -> (f64, usize) {
    let (total, failures) = seeded_rollouts(system, policy, task, n, seed, trial, purpose, 0)
        .fold((0.0, 0), |(c, f), ro| (c + ro.cost, f + ro.failed as usize));
    (total / n as f64, failures)
}

/// `n` roll-outs of `policy`, roll-out r drawing from stream (seed, trial, purpose, base + r).
#[allow(clippy::too_many_arguments)]
pub fn collect(
    system: &dyn System,
    policy: &dyn Policy,
    task: &Task,
    n: usize,
    seed: u64,
    trial: u32,
    purpose: Purpose,
    base: u32,
) -> Vec<Trajectory> {
    seeded_rollouts(system, policy, task, n, seed, trial, purpose, base)
        .map(|ro| ro.trajectory)
        .filter(|t| !t.is_empty())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;
    use crate::system::erratic::Erratic;
    use faer::ColRef;

    /// A constant command that checks it is handed a 3-D observation.
    struct Probe;
    impl Policy for Probe {
        fn act(&self, _t: usize, x: ColRef<'_, f64>, _rng: &mut TrialRng) -> Col<f64> {
            assert_eq!(x.nrows(), 3, "policy saw the simulator state");
            Col::from_fn(2, |i| [0.3, 0.4][i])
        }
    }

    #[test]
    fn erratic_rollout_records_and_scores_the_observed_pose() {
        let sys = Erratic::default();
        let task = sys.goal_task(20);
        let mut rng = stream(0, 0, Purpose::Eval, 0);
        let s0 = sys.sample_initial_state(&mut rng);
        assert_eq!(s0.nrows(), 5);
        let ro = rollout(&sys, &Probe, &task, s0.clone(), &mut rng);
        assert!(!ro.failed);
        let tr = &ro.trajectory;
        assert_eq!((tr.states.len(), tr.len()), (21, 20));
        assert!(tr.states.iter().all(|x| x.nrows() == 3));
        assert_eq!(tr.states[0], sys.observe(s0.as_ref()));
        // The cost is Eq. 6 on the recorded observations.
        let mut cost = task.terminal_cost(&sys, tr.states[20].as_ref());
        for t in 0..20 {
            cost += task.stage_cost(&sys, t, tr.states[t].as_ref(), tr.controls[t].as_ref());
        }
        assert!((cost - ro.cost).abs() <= 1e-12 * cost);
        // The hidden velocities carried on: with the lag the pose moved less than the commanded
        // 0.3 m/s for 2 s would move it, but it did move.
        let travelled = tr.states[20][0].hypot(tr.states[20][1]);
        assert!(travelled > 0.3 && travelled < 0.6, "{travelled}");
    }
}
