//! Trajectories collected on a system and the input–target pairs learners fit (Eq. 5).

use faer::Col;

mod series;
pub use series::Series;

/// The entries of an owned column as a slice (an owned `Col` is always contiguous), for the
/// inner loops where faer's generic iterators cost more than the arithmetic.
#[inline]
pub fn values(c: &Col<f64>) -> &[f64] {
    c.try_as_col_major()
        .expect("an owned column is contiguous")
        .as_slice()
}

/// [`values`], mutable.
#[inline]
pub fn values_mut(c: &mut Col<f64>) -> &mut [f64] {
    c.try_as_col_major_mut()
        .expect("an owned column is contiguous")
        .as_slice_mut()
}

/// One roll-out: T+1 states x_0..x_T (each n, the system's observations) and the T controls
/// u_0..u_{T-1} (each m) applied between them.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// States x_0..x_T.
    pub states: Series,
    /// Controls u_0..u_{T-1}.
    pub controls: Series,
}

impl Trajectory {
    /// Number of transitions T.
    pub fn len(&self) -> usize {
        self.controls.len()
    }
    /// True when the trajectory holds no transition.
    pub fn is_empty(&self) -> bool {
        self.controls.is_empty()
    }
    /// RMS power sqrt(mean_t ‖x_t‖²) over t = 0..T (DaD's first filter scale).
    pub fn rms_power(&self) -> f64 {
        let s: f64 = self.states.cols().map(|x| x.squared_norm_l2()).sum();
        (s / self.states.len().max(1) as f64).sqrt()
    }
    /// Splits into consecutive segments of at most `len` transitions, each starting from
    /// its own true state (the paper's footnote 1). `len == 0` keeps the whole trajectory.
    pub fn segments(&self, len: usize) -> Vec<Trajectory> {
        if len == 0 || len >= self.len() {
            return vec![self.clone()];
        }
        let mut out = Vec::new();
        let mut start = 0;
        while start < self.len() {
            let end = (start + len).min(self.len());
            out.push(Trajectory {
                states: self.states.slice(start..end + 1),
                controls: self.controls.slice(start..end),
            });
            start = end;
        }
        out
    }
}

/// Input–target pairs for a delta model: inputs z = [x, u] (n + m) and targets
/// Δ = x_next − x (n), stored row-major.
#[derive(Debug, Clone, Default)]
pub struct PairSet {
    /// State dimension n.
    pub n_x: usize,
    /// Control dimension m.
    pub n_u: usize,
    /// Row-major inputs, `len() × (n + m)`.
    pub inputs: Vec<f64>,
    /// Row-major targets, `len() × n`.
    pub targets: Vec<f64>,
}

impl PairSet {
    /// An empty set for n states and m controls.
    pub fn new(n_x: usize, n_u: usize) -> Self {
        Self {
            n_x,
            n_u,
            inputs: Vec::new(),
            targets: Vec::new(),
        }
    }
    /// Makes room for `additional` more pairs.
    pub fn reserve(&mut self, additional: usize) {
        self.inputs.reserve(additional * self.input_dim());
        self.targets.reserve(additional * self.n_x);
    }
    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.targets.len() / self.n_x.max(1)
    }
    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.targets.is_empty()
    }
    /// Input width n + m.
    pub fn input_dim(&self) -> usize {
        self.n_x + self.n_u
    }
    /// Adds the pair ([x, u], x_next − x).
    pub fn push(&mut self, x: &Col<f64>, u: &Col<f64>, x_next: &Col<f64>) {
        self.push_values(values(x), values(u), values(x_next));
    }
    /// [`PairSet::push`] on the entries (n, m, n).
    pub fn push_values(&mut self, x: &[f64], u: &[f64], x_next: &[f64]) {
        self.inputs.extend_from_slice(x);
        self.inputs.extend_from_slice(u);
        self.targets
            .extend(x_next.iter().zip(x).map(|(a, b)| a - b));
    }
    /// Input row i.
    pub fn input(&self, i: usize) -> &[f64] {
        let w = self.input_dim();
        &self.inputs[i * w..(i + 1) * w]
    }
    /// Target row i.
    pub fn target(&self, i: usize) -> &[f64] {
        &self.targets[i * self.n_x..(i + 1) * self.n_x]
    }
    /// Removes every pair (keeping the allocation).
    pub fn clear(&mut self) {
        self.inputs.clear();
        self.targets.clear();
    }
    /// Appends all pairs of `other`.
    pub fn extend(&mut self, other: &PairSet) {
        self.inputs.extend_from_slice(&other.inputs);
        self.targets.extend_from_slice(&other.targets);
    }
    /// The pairs at `rows`, in that order.
    pub fn select(&self, rows: &[usize]) -> PairSet {
        let mut out = PairSet::new(self.n_x, self.n_u);
        for &i in rows {
            out.inputs.extend_from_slice(self.input(i));
            out.targets.extend_from_slice(self.target(i));
        }
        out
    }
    /// The one-step pairs ([x_t, u_t], x_{t+1} − x_t) of every trajectory (Alg. 1, line 1).
    pub fn from_trajectories<'a>(
        n_x: usize,
        n_u: usize,
        trajectories: impl IntoIterator<Item = &'a Trajectory>,
    ) -> PairSet {
        let mut out = PairSet::new(n_x, n_u);
        for tr in trajectories {
            for t in 0..tr.len() {
                out.push_values(&tr.states[t], &tr.controls[t], &tr.states[t + 1]);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn traj(t: usize) -> Trajectory {
        Trajectory {
            states: (0..=t)
                .map(|i| Col::from_fn(2, |j| (i * 2 + j) as f64))
                .collect(),
            controls: (0..t).map(|i| Col::from_fn(1, |_| i as f64)).collect(),
        }
    }

    #[test]
    fn segments_cover_every_transition_once() {
        let tr = traj(7);
        let segs = tr.segments(3);
        assert_eq!(
            segs.iter().map(|s| s.len()).collect::<Vec<_>>(),
            vec![3, 3, 1]
        );
        assert_eq!(segs[1].states[0], tr.states[3]);
        assert_eq!(segs[2].states[1], tr.states[7]);
    }

    #[test]
    fn pairs_hold_delta_targets() {
        let p = PairSet::from_trajectories(2, 1, [&traj(3)]);
        assert_eq!(p.len(), 3);
        assert_eq!(p.input(1), &[2.0, 3.0, 1.0]);
        assert_eq!(p.target(1), &[2.0, 2.0]);
    }
}
