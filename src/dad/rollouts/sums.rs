//! The error terms of a set's last roll-out, summed once per run: each step's squared
//! distances of every trajectory side by side across lanes, kept where the trajectory has
//! that term, and added to its sums in time order.

use super::Rollouts;

impl Rollouts {
    /// Fills [`Rollouts::offsets`] and the per-trajectory sums of both errors' terms (the
    /// aligned ones when `aligned`) from the last run, in one time-major pass: each
    /// trajectory's sums add its terms in time order, as a sum over its own states would.
    #[inline(always)]
    pub(super) fn sum_errors(&mut self, aligned: bool) {
        self.aligned = aligned;
        let (n, b) = (self.n, self.count);
        self.offsets.clear();
        self.offsets.resize(self.max_steps * b, f64::NAN);
        self.aligned_sums.clear();
        self.aligned_sums.resize(b, 0.0);
        self.offset_sums.clear();
        self.offset_sums.resize(b, 0.0);
        match n {
            1 => self.sum_steps::<1>(aligned),
            2 => self.sum_steps::<2>(aligned),
            3 => self.sum_steps::<3>(aligned),
            4 => self.sum_steps::<4>(aligned),
            5 => self.sum_steps::<5>(aligned),
            6 => self.sum_steps::<6>(aligned),
            7 => self.sum_steps::<7>(aligned),
            8 => self.sum_steps::<8>(aligned),
            _ => self.sum_steps::<0>(aligned),
        }
        // x̂_{T_k} of the longest trajectories (the pass above stops at t = max T − 1).
        let t = self.max_steps;
        if aligned && t >= 1 {
            for k in 0..b {
                if t < self.len[k] && t < self.state_count[k] {
                    let at = t * b * n..(t + 1) * b * n;
                    let (x, xh) = (&self.truth[at.clone()], &self.states[at]);
                    self.aligned_sums[k] += (0..n).fold(0.0, |s, i| {
                        let e = x[i * b + k] - xh[i * b + k];
                        s + e * e
                    });
                }
            }
        }
    }

    /// The time-major pass of [`Rollouts::sum_errors`] over t = 0..max T − 1 for n = N
    /// (each distance unrolled), or any n for N = 0: each step's distances for every
    /// trajectory at once, across lanes, then kept where the trajectory has that term.
    #[inline(always)]
    fn sum_steps<const N: usize>(&mut self, aligned: bool) {
        let (n, b) = (self.n, self.count);
        // Up to `whole`, every trajectory has both terms at every step: each row is summed
        // across lanes with no test per trajectory.
        let whole = (0..b)
            .map(|k| self.len[k].min(self.steps[k]).min(self.state_count[k]))
            .min()
            .unwrap_or(0);
        let (len, steps, state_count) = (&self.len[..], &self.steps[..], &self.state_count[..]);
        let (offset_sums, aligned_sums) = (&mut self.offset_sums[..], &mut self.aligned_sums[..]);
        self.step_offsets.resize(b, 0.0);
        self.step_aligned.resize(b, 0.0);
        let (step_offsets, step_aligned) = (&mut self.step_offsets[..], &mut self.step_aligned[..]);
        for t in 0..self.max_steps {
            let states = &self.states[t * b * n..(t + 1) * b * n];
            let truth = &self.truth[t * b * n..(t + 1) * b * n];
            let next = &self.truth[(t + 1) * b * n..(t + 2) * b * n];
            let row = &mut self.offsets[t * b..(t + 1) * b];
            let aligned = aligned && t >= 1;
            if aligned {
                lane_distances::<N>(truth, states, n, step_aligned);
            }
            if t < whole {
                lane_distances::<N>(next, states, n, row);
                add_lanes(offset_sums, row);
                if aligned {
                    add_lanes(aligned_sums, step_aligned);
                }
                continue;
            }
            lane_distances::<N>(next, states, n, step_offsets);
            for k in 0..b {
                if t >= len[k] {
                    continue;
                }
                if t < steps[k] {
                    let d = step_offsets[k];
                    row[k] = d;
                    offset_sums[k] += d;
                }
                if aligned && t < state_count[k] {
                    aligned_sums[k] += step_aligned[k];
                }
            }
        }
    }
}

/// ‖a_k − b_k‖² of every trajectory k of one step (`a`, `b`: n rows of B entries, `out`:
/// B), each summed in coordinate order as [`squared_distance`] sums it, the B sums side by
/// side across lanes; n = N, or any n for N = 0.
#[inline(always)]
fn lane_distances<const N: usize>(a: &[f64], b: &[f64], n: usize, out: &mut [f64]) {
    const W: usize = 8;
    let n = if N == 0 { n } else { N };
    let count = out.len();
    let whole = count - count % W;
    // Eight trajectories at a time with their sums in registers, then the rest one by one.
    for k in (0..whole).step_by(W) {
        let mut s = [0.0; W];
        for i in 0..n {
            let (ai, bi) = (&a[i * count + k..][..W], &b[i * count + k..][..W]);
            for l in 0..W {
                s[l] += (ai[l] - bi[l]) * (ai[l] - bi[l]);
            }
        }
        out[k..k + W].copy_from_slice(&s);
    }
    for (k, o) in out.iter_mut().enumerate().skip(whole) {
        *o = (0..n).fold(0.0, |s, i| {
            let e = a[i * count + k] - b[i * count + k];
            s + e * e
        });
    }
}

/// sums_k += terms_k for every k, across lanes.
#[inline(always)]
fn add_lanes(sums: &mut [f64], terms: &[f64]) {
    for (s, t) in sums.iter_mut().zip(terms) {
        *s += t;
    }
}
