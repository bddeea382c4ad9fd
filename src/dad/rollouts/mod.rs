//! Multi-step roll-outs of a learned model (Eq. 3) and their errors (docs/method.md, "Multi-step errors"): the
//! aligned error (the predicted state against the true one) and the authors' offset error
//! (prediction and truth one step apart). What DaD does twice per iteration (along the
//! training trajectories, then on the validation ones), and what `dad eval` reports.

use faer::{Col, ColRef};

use crate::data::{values, values_mut, Series, Trajectory};
use crate::learn::Model;

/// Maps a predicted state (its n entries) back onto the state manifold (e.g. quaternion
/// renormalisation); `None` when states need no projection, and roll-outs skip the call.
pub type Projection<'a> = Option<&'a (dyn Fn(&mut [f64]) + Sync)>;

/// Eq. 3 with projection: x̂_0 = x_0, x̂_{t+1} = project(f̂(x̂_t, u_t)). Stops after the
/// first non-finite prediction (which it returns).
pub fn rollout(model: &dyn Model, x0: &[f64], us: &Series, project: Projection<'_>) -> Series {
    let mut states = Series::with_capacity(x0.len(), us.len() + 1);
    states.push(x0);
    let mut next = Col::zeros(x0.len());
    for u in us.cols() {
        if let Some(x) = states.last() {
            model.predict_to(ColRef::from_slice(x), u, next.as_mut());
        }
        if let Some(project) = project {
            project(values_mut(&mut next));
        }
        let finite = values(&next).iter().all(|v| v.is_finite());
        states.push(values(&next));
        if !finite {
            break;
        }
    }
    states
}

/// Multi-step error of one trajectory: sqrt(mean over t = 1..T of ‖x_t − x̂_t‖²), x̂ rolled
/// out from the true x_0 with the recorded controls (the aligned form of docs/method.md).
/// Infinite when the roll-out diverges; 0 for a trajectory without transitions.
pub fn trajectory_error(model: &dyn Model, tr: &Trajectory, project: Projection<'_>) -> f64 {
    let mut r = Rollouts::default();
    r.run(model, std::slice::from_ref(tr), project);
    r.aligned_error(0)
}

/// The authors' error of one trajectory: sqrt(mean over k = 0..T−1 of ‖x̂_k − x_{k+1}‖²),
/// x̂ rolled out from the true x_0 (so the k = 0 term is the true first step). Infinite when
/// a state x̂_0..x̂_{T−1} is not finite; 0 for a trajectory without transitions.
pub fn trajectory_offset_error(model: &dyn Model, tr: &Trajectory, project: Projection<'_>) -> f64 {
    let mut r = Rollouts::default();
    r.run(model, std::slice::from_ref(tr), project);
    r.offset_error(0)
}

/// Mean of [`trajectory_offset_error`] over `trajectories` (NaN when there are none).
pub fn multistep_offset_error(
    model: &dyn Model,
    trajectories: &[Trajectory],
    project: Projection<'_>,
) -> f64 {
    mean_errors(model, trajectories, project).0
}

/// Mean of [`trajectory_error`] over `trajectories` (NaN when there are none).
pub fn multistep_error(
    model: &dyn Model,
    trajectories: &[Trajectory],
    project: Projection<'_>,
) -> f64 {
    mean_errors(model, trajectories, project).1
}

/// [`Rollouts::mean_errors`] of `trajectories`: (offset, aligned).
fn mean_errors(
    model: &dyn Model,
    trajectories: &[Trajectory],
    project: Projection<'_>,
) -> (f64, f64) {
    let mut r = Rollouts::default();
    r.prepare(model.state_dim(), model.control_dim(), trajectories);
    r.mean_errors(model, project)
}

/// Row t of `rows` (its first `w` entries) into lane k of step t of `out` (steps of w rows
/// of `b` entries: entry i at t·w·b + i·b + k).
#[inline(always)]
fn scatter_lane<'a>(
    out: &mut [f64],
    rows: impl Iterator<Item = &'a [f64]>,
    w: usize,
    b: usize,
    k: usize,
) {
    for (t, x) in rows.enumerate() {
        let step = &mut out[t * w * b..][..w * b];
        for (i, v) in x.iter().take(w).enumerate() {
            step[i * b + k] = *v;
        }
    }
}

/// Whether every entry of `v` is finite (no early exit, so it vectorises).
#[inline(always)]
fn all_finite(v: &[f64]) -> bool {
    v.iter().fold(true, |ok, x| ok & x.is_finite())
}

/// Whether trajectory k's state in one step (`step`: n rows of B entries) is finite.
#[inline(always)]
fn lane_finite(step: &[f64], b: usize, k: usize) -> bool {
    step.iter().skip(k).step_by(b.max(1)).all(|v| v.is_finite())
}

/// Projects the state of trajectory k of one step (`step`: n rows of B entries) through
/// `point` (its n entries gathered, projected, scattered back).
fn project_lane(
    step: &mut [f64],
    b: usize,
    k: usize,
    point: &mut Vec<f64>,
    project: &(dyn Fn(&mut [f64]) + Sync),
) {
    let n = step.len() / b.max(1);
    point.clear();
    point.extend((0..n).map(|i| step[i * b + k]));
    project(point);
    for (i, v) in point.iter().enumerate() {
        step[i * b + k] = *v;
    }
}

/// ‖a − b‖², summed in coordinate order (what each lane of [`lane_distances`] sums).
#[cfg(test)]
#[inline(always)]
fn squared_distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum()
}

/// Roll-outs of a set of B trajectories advanced in lockstep: step t of every trajectory is
/// one [`Model::predict_lanes`], then step t + 1. A roll-out is a chain of dependent
/// predictions; a batch of independent ones costs one call instead of B and lets the
/// processor predict them side by side, one trajectory per vector lane. Each roll-out gets
/// the same bits as alone (`predict_lanes` is `predict_to` pair by pair).
///
/// The set is prepared once ([`Rollouts::prepare`]: its true states and controls copied
/// time-major and component-major, entry i of step t of every trajectory side by side) and
/// rolled out by any number of models ([`Rollouts::run_prepared`]: DaD's iterations), so a
/// roll-out reads contiguous memory and allocates nothing.
#[derive(Default)]
pub(super) struct Rollouts {
    /// State and control dimensions n, m of the prepared set.
    n: usize,
    m: usize,
    /// Trajectories B of the prepared set.
    count: usize,
    /// The longest T of the set.
    max_steps: usize,
    /// True states, time-major then component-major: entry i of x_t of trajectory k at
    /// `(t · n + i) · B + k`, t = 0..=max T (zeros past a trajectory's end).
    truth: Vec<f64>,
    /// Controls, laid out alike: entry j of u_t of trajectory k at `(t · m + j) · B + k`.
    controls: Vec<f64>,
    /// T_k, and the number of states T_k + 1, of each trajectory.
    steps: Vec<usize>,
    state_count: Vec<usize>,
    /// Whether trajectory k has an x_0 of n entries (its roll-out starts only then).
    starts: Vec<bool>,
    /// Time-major predicted states x̂_t, laid out as `truth`.
    states: Vec<f64>,
    /// States filled per trajectory (x̂_0 included).
    len: Vec<usize>,
    /// False once a trajectory's prediction was not finite (its roll-out stops there).
    alive: Vec<bool>,
    /// Per step when some trajectory has stopped: those still rolling, and their states,
    /// controls and predictions in lanes (A of them).
    active: Vec<usize>,
    x: Vec<f64>,
    u: Vec<f64>,
    out: Vec<f64>,
    /// [`Model::predict_lanes`]'s scratch, and one state (n) for the projection.
    scratch: Vec<f64>,
    point: Vec<f64>,
    /// One step's squared distances, per trajectory: offset and aligned terms.
    step_offsets: Vec<f64>,
    step_aligned: Vec<f64>,
    /// [`Rollouts::set_pairs`]'s write position per trajectory.
    cursor: Vec<usize>,
    /// ‖x_{t+1} − x̂_t‖² of the last run, time-major at `t · B + k`, for t < min(len_k, T_k)
    /// (NaN past that): the offset error's terms and DaD's deviations, computed once.
    offsets: Vec<f64>,
    /// Σ_t ‖x_t − x̂_t‖² (t = 1..T_k) and Σ_t offsets of the last run, per trajectory, over
    /// the states it reached (the errors are infinite when it stopped short).
    aligned_sums: Vec<f64>,
    offset_sums: Vec<f64>,
    /// Whether the last run summed the aligned terms.
    aligned: bool,
}

impl Rollouts {
    /// Rolls `model` out along every trajectory from its x_0 with its recorded controls.
    pub(super) fn run(
        &mut self,
        model: &dyn Model,
        trajectories: &[Trajectory],
        project: Projection<'_>,
    ) {
        self.prepare(model.state_dim(), model.control_dim(), trajectories);
        self.run_prepared(model, project);
    }

    /// Copies `trajectories` (states of n, controls of m) time-major for
    /// [`Rollouts::run_prepared`].
    pub(super) fn prepare(&mut self, n: usize, m: usize, trajectories: &[Trajectory]) {
        let b = trajectories.len();
        let max = trajectories.iter().map(Trajectory::len).max().unwrap_or(0);
        (self.n, self.m, self.count, self.max_steps) = (n, m, b, max);
        self.truth.clear();
        self.truth.resize((max + 1) * b * n, 0.0);
        self.controls.clear();
        self.controls.resize(max * b * m, 0.0);
        self.steps.clear();
        self.state_count.clear();
        self.starts.clear();
        // Trajectory by trajectory, each read in its memory order (its rows are contiguous).
        for (k, tr) in trajectories.iter().enumerate() {
            scatter_lane(&mut self.truth, tr.states.iter().take(max + 1), n, b, k);
            scatter_lane(&mut self.controls, tr.controls.iter().take(max), m, b, k);
        }
        for tr in trajectories {
            self.steps.push(tr.len());
            self.state_count.push(tr.states.len());
            self.starts
                .push(tr.states.first().is_some_and(|x| x.len() == n));
        }
    }

    /// Rolls `model` out along every trajectory of the prepared set, with both errors.
    pub(super) fn run_prepared(&mut self, model: &dyn Model, project: Projection<'_>) {
        self.roll(model, project, true);
    }

    /// [`Rollouts::run_prepared`] with the offset terms only ([`Rollouts::aligned_error`]
    /// is then NaN): DaD's training roll-outs when its filter uses the offset error.
    pub(super) fn run_offsets(&mut self, model: &dyn Model, project: Projection<'_>) {
        self.roll(model, project, false);
    }

    /// The roll-out, and its error terms (the aligned ones when `aligned`), compiled for
    /// AVX2 when the processor has it: its finiteness tests and distances are elementwise
    /// IEEE operations (Rust fuses none), so the bits are those of the portable build.
    fn roll(&mut self, model: &dyn Model, project: Projection<'_>, aligned: bool) {
        #[cfg(target_arch = "x86_64")]
        if crate::simd::isa() >= crate::simd::Isa::Avx2 {
            // SAFETY: `isa()` only returns instruction sets the processor supports.
            return unsafe { self.roll_avx2(model, project, aligned) };
        }
        self.roll_portable(model, project, aligned);
    }

    /// [`Rollouts::roll`] with AVX2 enabled.
    ///
    /// # Safety
    /// The processor must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn roll_avx2(&mut self, model: &dyn Model, project: Projection<'_>, aligned: bool) {
        self.roll_portable(model, project, aligned);
    }

    /// [`Rollouts::roll`] for any instruction set.
    #[inline(always)]
    fn roll_portable(&mut self, model: &dyn Model, project: Projection<'_>, aligned: bool) {
        let (n, m, b) = (self.n, self.m, self.count);
        self.states.resize((self.max_steps + 1) * b * n, 0.0);
        self.len.clear();
        self.alive.clear();
        for k in 0..b {
            if self.starts[k] {
                for i in 0..n {
                    self.states[i * b + k] = self.truth[i * b + k];
                }
            }
            self.len.push(usize::from(self.starts[k]));
            self.alive.push(self.starts[k]);
        }
        // Until the shortest trajectory ends or one stops, every trajectory steps (no
        // per-trajectory test).
        let shortest = self.steps.iter().copied().min().unwrap_or(0);
        let mut all_alive = self.starts.iter().all(|&s| s);
        // Every trajectory starts and has the same length: the model may roll them all out
        // over the whole horizon at once (its states kept in registers), and the stops are
        // found afterwards.
        let whole = project.is_none() && all_alive && shortest == self.max_steps && b > 0;
        if whole
            && model.rollout_lanes(
                b,
                self.max_steps,
                &mut self.states,
                &self.controls,
                &mut self.scratch,
            )
        {
            self.mark_stops();
            self.sum_errors(aligned);
            return;
        }
        for t in 0..self.max_steps {
            self.active.clear();
            if all_alive && t < shortest {
                self.active.extend(0..b);
            } else {
                self.active
                    .extend((0..b).filter(|&k| self.alive[k] && t < self.steps[k]));
                if self.active.is_empty() {
                    break;
                }
            }
            crate::profile::PREDICTIONS.add(self.active.len());
            let (done, rest) = self.states.split_at_mut((t + 1) * b * n);
            let (x, next) = (&done[t * b * n..], &mut rest[..b * n]);
            let u = &self.controls[t * b * m..(t + 1) * b * m];
            let a = self.active.len();
            if a == b {
                model.predict_lanes(b, x, u, next, &mut self.scratch);
                // Every trajectory stepped: one finiteness test over the whole step, and the
                // per-trajectory one only when it fails.
                if let Some(project) = project {
                    for k in 0..b {
                        project_lane(next, b, k, &mut self.point, project);
                    }
                }
                self.len.iter_mut().for_each(|l| *l += 1);
                if !all_finite(next) {
                    for k in 0..b {
                        self.alive[k] = lane_finite(next, b, k);
                    }
                    all_alive = false;
                }
                continue;
            }
            // The trajectories still rolling, gathered into A lanes and scattered back.
            self.x.resize(a * n, 0.0);
            self.u.resize(a * m, 0.0);
            self.out.resize(a * n, 0.0);
            for (l, &k) in self.active.iter().enumerate() {
                for i in 0..n {
                    self.x[i * a + l] = x[i * b + k];
                }
                for j in 0..m {
                    self.u[j * a + l] = u[j * b + k];
                }
            }
            model.predict_lanes(a, &self.x, &self.u, &mut self.out, &mut self.scratch);
            for (l, &k) in self.active.iter().enumerate() {
                for i in 0..n {
                    next[i * b + k] = self.out[i * a + l];
                }
                if let Some(project) = project {
                    project_lane(next, b, k, &mut self.point, project);
                }
                self.len[k] += 1;
                self.alive[k] = lane_finite(next, b, k);
                all_alive &= self.alive[k];
            }
        }
        self.sum_errors(aligned);
    }

    /// After a whole-horizon roll-out ([`Model::rollout_lanes`]) of trajectories of equal
    /// length: each one's filled states end at its first non-finite prediction (included),
    /// where the step-by-step loop stops it. Inlined into the roll-out (its AVX2 build).
    #[inline(always)]
    fn mark_stops(&mut self) {
        let (n, b, steps) = (self.n, self.count, self.max_steps);
        self.len.iter_mut().for_each(|l| *l = steps + 1);
        for t in 1..=steps {
            let row = &self.states[t * n * b..(t + 1) * n * b];
            if all_finite(row) {
                continue;
            }
            for k in 0..b {
                if self.alive[k] && !lane_finite(row, b, k) {
                    self.alive[k] = false;
                    self.len[k] = t + 1;
                }
            }
        }
        // The profile's count as the step-by-step loop keeps it: one batch per step, of the
        // trajectories still rolling (k is predicted at steps 0..len_k − 1).
        if crate::profile::enabled() {
            for t in 0..steps {
                let rolling = self.len.iter().filter(|&&l| l > t + 1).count();
                if rolling == 0 {
                    break;
                }
                crate::profile::PREDICTIONS.add(rolling);
            }
        }
    }

    /// Trajectories B of the prepared set.
    pub(super) fn count(&self) -> usize {
        self.count
    }

    /// ‖x_{t+1} − x̂_t‖² of trajectory k's last roll-out (t < min(len_k, T_k)).
    #[cfg(test)]
    pub(super) fn offset(&self, k: usize, t: usize) -> f64 {
        self.offsets[t * self.count + k]
    }

    /// States x̂_0..x̂_{len−1} filled for trajectory k by the last run.
    #[cfg(test)]
    pub(super) fn len(&self, k: usize) -> usize {
        self.len[k]
    }

    /// The aligned error of trajectory k's last roll-out (see [`trajectory_error`]); NaN after
    /// [`Rollouts::run_offsets`].
    pub(super) fn aligned_error(&self, k: usize) -> f64 {
        if !self.aligned {
            return f64::NAN;
        }
        let steps = self.steps[k];
        if steps == 0 {
            return 0.0;
        }
        if self.len[k] < self.state_count[k] || !self.alive[k] {
            return f64::INFINITY;
        }
        let e = (self.aligned_sums[k] / steps as f64).sqrt();
        if e.is_finite() {
            e
        } else {
            f64::INFINITY
        }
    }

    /// The offset error of trajectory k's last roll-out (see [`trajectory_offset_error`]).
    pub(super) fn offset_error(&self, k: usize) -> f64 {
        let steps = self.steps[k];
        if steps == 0 {
            return 0.0;
        }
        if self.len[k] < steps {
            return f64::INFINITY;
        }
        let e = (self.offset_sums[k] / steps as f64).sqrt();
        if e.is_finite() {
            e
        } else {
            f64::INFINITY
        }
    }

    /// Rolls `model` out along the prepared set and returns both mean errors over it:
    /// (offset, aligned), the aligned one with the bits of [`multistep_error`]; NaN when
    /// the set is empty.
    pub(super) fn mean_errors(&mut self, model: &dyn Model, project: Projection<'_>) -> (f64, f64) {
        if self.count == 0 {
            return (f64::NAN, f64::NAN);
        }
        self.run_prepared(model, project);
        let b = self.count as f64;
        let (mut offset, mut aligned) = (0.0, 0.0);
        for k in 0..self.count {
            offset += self.offset_error(k);
            aligned += self.aligned_error(k);
        }
        (offset / b, aligned / b)
    }
}

mod pairs;
mod sums;
#[cfg(test)]
mod tests;
#[cfg(test)]
use pairs::below_root;
