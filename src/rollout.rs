//! Running a policy on the true system: one roll-out with its cumulative cost (Eq. 6), and
//! the evaluation of a policy over the trial's fixed evaluation roll-outs. The loop holds the
//! simulator state; everything else sees its observation (`System::observe`).

use faer::{Col, ColRef};

use crate::control::Policy;
use crate::data::{Series, Trajectory};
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
    let x0 = system.observe(s0.as_ref());
    let mut states = Series::with_capacity(x0.nrows(), task.horizon + 1);
    states.push_col(x0.as_ref());
    let mut s = s0;
    let mut controls = Series::with_capacity(system.control_dim(), task.horizon);
    let mut cost = 0.0;
    let mut failed = false;
    for t in 0..task.horizon {
        let x = states.col(t);
        let u = policy.act(t, x, rng);
        cost += task.stage_cost(system, t, x, u.as_ref());
        let next = system.step(s.as_ref(), u.as_ref(), Some(rng));
        let finite = next.iter().all(|v| v.is_finite()) && u.iter().all(|v| v.is_finite());
        if !finite || system.is_failed(next.as_ref()) || !cost.is_finite() {
            failed = true;
            if finite {
                controls.push_col(u.as_ref());
                states.push_col(system.observe(next.as_ref()).as_ref());
            }
            break;
        }
        controls.push_col(u.as_ref());
        states.push_col(system.observe(next.as_ref()).as_ref());
        s = next;
    }
    if !failed {
        cost += task.terminal_cost(system, states.col(task.horizon));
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

/// Roll-outs from the simulator states `s0` advanced in lockstep, roll-out k driven by
/// `policies[k]` and drawing its noise from `rngs[k]`: at each step every roll-out still running acts and is
/// costed on its own, then one [`System::step_batch`] advances them all. Each roll-out gets
/// the bits of [`rollout`] alone: the same draws from its generator in the same order, and
/// `step_batch` has the bits of `step`.
pub fn rollouts(
    system: &dyn System,
    policies: &[&dyn Policy],
    task: &Task,
    s0: Vec<Col<f64>>,
    rngs: &mut [TrialRng],
) -> Vec<Rollout> {
    let (ns, m) = (system.state_dim(), system.control_dim());
    let b = s0.len().min(rngs.len()).min(policies.len());
    let mut sims: Vec<f64> = Vec::with_capacity(b * ns);
    let mut out: Vec<Rollout> = Vec::with_capacity(b);
    for s in s0.iter().take(b) {
        sims.extend(s.iter().copied());
        let x0 = system.observe(s.as_ref());
        let mut states = Series::with_capacity(x0.nrows(), task.horizon + 1);
        states.push_col(x0.as_ref());
        out.push(Rollout {
            trajectory: Trajectory {
                states,
                controls: Series::with_capacity(m, task.horizon),
            },
            cost: 0.0,
            failed: false,
        });
    }
    // Roll-outs still running; their simulator states, commands and generators gathered.
    let mut active: Vec<usize> = (0..b).collect();
    let mut x = Vec::with_capacity(b * ns);
    let mut u = Vec::with_capacity(b * m);
    let mut commands: Vec<Col<f64>> = Vec::with_capacity(b);
    for t in 0..task.horizon {
        if active.is_empty() {
            break;
        }
        crate::pool::lend();
        x.clear();
        u.clear();
        commands.clear();
        for &k in &active {
            let ro = &mut out[k];
            let xt = ro.trajectory.states.col(t);
            let uk = policies[k].act(t, xt, &mut rngs[k]);
            ro.cost += task.stage_cost(system, t, xt, uk.as_ref());
            x.extend_from_slice(&sims[k * ns..(k + 1) * ns]);
            u.extend(uk.iter().copied());
            commands.push(uk);
        }
        {
            let mut gens: Vec<&mut TrialRng> = Vec::with_capacity(active.len());
            let mut rest: &mut [TrialRng] = rngs;
            let mut at = 0;
            for &k in &active {
                let (_, tail) = std::mem::take(&mut rest).split_at_mut(k - at);
                let (one, tail) = tail.split_at_mut(1);
                gens.push(&mut one[0]);
                rest = tail;
                at = k + 1;
            }
            crate::profile::SIM_STEPS.add(active.len());
            system.step_batch(&mut x, &u, Some(&mut gens));
        }
        let mut still = Vec::with_capacity(active.len());
        for (j, (&k, uk)) in active.iter().zip(commands.drain(..)).enumerate() {
            let next = &x[j * ns..(j + 1) * ns];
            let ro = &mut out[k];
            let next_col = ColRef::from_slice(next);
            let finite = next.iter().all(|v| v.is_finite()) && uk.iter().all(|v| v.is_finite());
            if !finite || system.is_failed(next_col) || !ro.cost.is_finite() {
                ro.failed = true;
                if finite {
                    ro.trajectory.controls.push_col(uk.as_ref());
                    ro.trajectory
                        .states
                        .push_col(system.observe(next_col).as_ref());
                }
                continue;
            }
            ro.trajectory.controls.push_col(uk.as_ref());
            ro.trajectory
                .states
                .push_col(system.observe(next_col).as_ref());
            sims[k * ns..(k + 1) * ns].copy_from_slice(next);
            still.push(k);
        }
        active = still;
    }
    for ro in &mut out {
        if !ro.failed {
            ro.cost += task.terminal_cost(system, ro.trajectory.states.col(task.horizon));
        }
        ro.cost = if ro.failed || !ro.cost.is_finite() {
            task.cost_cap
        } else {
            ro.cost.min(task.cost_cap)
        };
    }
    out
}

/// Roll-outs to run together in lockstep, of any policies: each with its generator, which
/// gives its initial state and then its noise.
#[derive(Default)]
pub struct Batch<'a> {
    policies: Vec<&'a dyn Policy>,
    rngs: Vec<TrialRng>,
}

impl<'a> Batch<'a> {
    /// An empty batch.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `n` roll-outs of `policy`, roll-out r on stream (seed, trial, purpose, base + r);
    /// returns their indices in [`Batch::run`]'s result.
    #[allow(clippy::too_many_arguments)]
    pub fn add(
        &mut self,
        policy: &'a dyn Policy,
        n: usize,
        seed: u64,
        trial: u32,
        purpose: Purpose,
        base: u32,
    ) -> std::ops::Range<usize> {
        let start = self.rngs.len();
        for r in 0..n {
            self.policies.push(policy);
            self.rngs
                .push(stream(seed, trial, purpose, base + r as u32));
        }
        start..self.rngs.len()
    }

    /// Runs every roll-out ([`rollouts`]), in the order added.
    pub fn run(mut self, system: &dyn System, task: &Task) -> Vec<Rollout> {
        let s0 = self
            .rngs
            .iter_mut()
            .map(|rng| system.sample_initial_state(rng))
            .collect();
        rollouts(system, &self.policies, task, s0, &mut self.rngs)
    }
}

/// The mean cost and the failures of `rollouts`.
pub fn score(rollouts: &[Rollout]) -> (f64, usize) {
    let (total, failures) = rollouts
        .iter()
        .fold((0.0, 0), |(c, f), ro| (c + ro.cost, f + ro.failed as usize));
    (total / rollouts.len() as f64, failures)
}

/// The non-empty trajectories of `rollouts` (what [`collect`] keeps).
pub fn trajectories(rollouts: Vec<Rollout>) -> Vec<Trajectory> {
    rollouts
        .into_iter()
        .map(|ro| ro.trajectory)
        .filter(|t| !t.is_empty())
        .collect()
}

/// `n` roll-outs of `policy`, roll-out r drawing its initial state and noise from stream
/// (seed, trial, purpose, base + r), in lockstep ([`rollouts`]).
#[allow(clippy::too_many_arguments)]
fn seeded_rollouts(
    system: &dyn System,
    policy: &dyn Policy,
    task: &Task,
    n: usize,
    seed: u64,
    trial: u32,
    purpose: Purpose,
    base: u32,
) -> Vec<Rollout> {
    let mut b = Batch::new();
    b.add(policy, n, seed, trial, purpose, base);
    b.run(system, task)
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
    score(&seeded_rollouts(
        system, policy, task, n, seed, trial, purpose, 0,
    ))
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
    trajectories(seeded_rollouts(
        system, policy, task, n, seed, trial, purpose, base,
    ))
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
        assert!(tr.states.iter().all(|x| x.len() == 3));
        assert_eq!(tr.states.to_col(0), sys.observe(s0.as_ref()));
        // The cost is Eq. 6 on the recorded observations.
        let mut cost = task.terminal_cost(&sys, tr.states.col(20));
        for t in 0..20 {
            cost += task.stage_cost(&sys, t, tr.states.col(t), tr.controls.col(t));
        }
        assert!((cost - ro.cost).abs() <= 1e-12 * cost);
        // The hidden velocities carried on: with the lag the pose moved less than the commanded
        // 0.3 m/s for 2 s would move it, but it did move.
        let travelled = tr.states[20][0].hypot(tr.states[20][1]);
        assert!(travelled > 0.3 && travelled < 0.6, "{travelled}");
    }
}

#[cfg(test)]
mod lockstep_tests {
    use super::*;
    use crate::control::explore::random_policy;
    use crate::system::cartpole::Cartpole;
    use std::sync::Arc;

    /// Roll-outs one at a time against lockstep, bit for bit, for `system` under random
    /// commands of size `std`.
    fn compare(system: Arc<dyn System>, std: f64, horizon: usize) -> usize {
        let std = vec![std; system.control_dim()];
        let policy = random_policy(system.clone(), Some(&std));
        let mut task = crate::task::Task {
            horizon,
            q: vec![1.0; system.observed_dim()],
            r: vec![0.01; system.control_dim()],
            qf: vec![1.0; system.observed_dim()],
            reference: vec![Col::zeros(system.observed_dim()); horizon + 1],
            cost_cap: 1e6,
        };
        task.cost_cap = 1e6;
        let n = 11;
        let alone: Vec<Rollout> = (0..n)
            .map(|r| {
                let mut rng = stream(3, 1, Purpose::Eval, r);
                let s0 = system.sample_initial_state(&mut rng);
                rollout(system.as_ref(), policy.as_ref(), &task, s0, &mut rng)
            })
            .collect();
        let together = seeded_rollouts(
            system.as_ref(),
            policy.as_ref(),
            &task,
            n as usize,
            3,
            1,
            Purpose::Eval,
            0,
        );
        let bits = |r: &Rollout| {
            let t = &r.trajectory;
            let xs: Vec<u64> = t
                .states
                .iter()
                .flat_map(|x| x.iter().map(|v| v.to_bits()))
                .collect();
            let us: Vec<u64> = t
                .controls
                .iter()
                .flat_map(|x| x.iter().map(|v| v.to_bits()))
                .collect();
            (xs, us, r.cost.to_bits(), r.failed)
        };
        for (a, b) in alone.iter().zip(&together) {
            assert_eq!(bits(a), bits(b));
        }
        together.iter().filter(|r| r.failed).count()
    }

    #[test]
    fn lockstep_rollouts_give_the_bits_of_single_ones() {
        // The cartpole on lanes (with actuation noise), the Erratic by the default batch.
        let cart = Cartpole {
            actuation_noise_std: 0.5,
            max_substep: 0.005,
            ..Cartpole::default()
        };
        compare(Arc::new(cart), 5.0, 30);
        compare(
            Arc::new(crate::system::erratic::Erratic::default()),
            0.5,
            30,
        );
        // Wild commands make some cartpole roll-outs fail early (|x| ≥ 1e6): lanes drop out.
        let wild = Cartpole {
            force_limit: 1e9,
            max_substep: 0.01,
            ..Cartpole::default()
        };
        let failed = compare(Arc::new(wild), 3e4, 40);
        assert!(failed > 0 && failed < 11, "{failed} failed");
    }
}
