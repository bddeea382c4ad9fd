//! DaD's synthetic pairs from a set's last roll-out (Alg. 1 lines 5–7): ([x̂_t, u_t],
//! x_{t+1} − x̂_t) where the deviation passes both filters.

use super::Rollouts;
use crate::data::PairSet;

impl Rollouts {
    /// DaD's synthetic pairs from the last run (Alg. 1 lines 5–7), in place of `out`'s
    /// (whose memory is reused) by trajectory, then time: ([x̂_t, u_t], x_{t+1} − x̂_t) for t = `from`..min(len_k, T_k)
    /// when the deviation √offset is finite and below both `bounds`. Returns how many steps
    /// were considered (the pairs generated).
    pub(in crate::dad) fn set_pairs(
        &mut self,
        from: usize,
        bounds: (f64, f64),
        out: &mut PairSet,
    ) -> usize {
        match self.n {
            1 => self.set_pairs_n::<1>(from, bounds, out),
            2 => self.set_pairs_n::<2>(from, bounds, out),
            3 => self.set_pairs_n::<3>(from, bounds, out),
            4 => self.set_pairs_n::<4>(from, bounds, out),
            5 => self.set_pairs_n::<5>(from, bounds, out),
            6 => self.set_pairs_n::<6>(from, bounds, out),
            7 => self.set_pairs_n::<7>(from, bounds, out),
            8 => self.set_pairs_n::<8>(from, bounds, out),
            _ => self.set_pairs_n::<0>(from, bounds, out),
        }
    }

    /// [`Rollouts::set_pairs`] for n = N (fixed-size copies), or any n for N = 0.
    #[inline(always)]
    fn set_pairs_n<const N: usize>(
        &mut self,
        from: usize,
        bounds: (f64, f64),
        out: &mut PairSet,
    ) -> usize {
        let (n, m, b) = (self.n, self.m, self.count);
        let d = n + m;
        // √offset < c exactly when offset < below_root(c): no square root per pair.
        let (c0, c1) = (below_root(bounds.0), below_root(bounds.1));
        let generated: usize = (0..b)
            .map(|k| self.len[k].min(self.steps[k]).saturating_sub(from))
            .sum();
        // Room for every candidate, written in place, then cut to the pairs kept (only rows
        // past the last call's are zeroed first).
        out.inputs.resize(generated * d, 0.0);
        out.targets.resize(generated * n, 0.0);
        let (inputs, targets) = (&mut out.inputs[..], &mut out.targets[..]);
        let (states, truth, controls) = (&self.states[..], &self.truth[..], &self.controls[..]);
        let (sn, sm) = (n * b, m * b);
        let keep = |o: f64| o.is_finite() && o < c0 && o < c1;
        // Offsets past min(len_k, T_k) are NaN, so `keep` alone bounds t. The pairs go out by
        // trajectory, then time, but are read step by step (the memory order): a first pass
        // counts each trajectory's pairs, so each has its own write cursor.
        let rows = self.offsets.chunks_exact(b.max(1)).skip(from);
        self.cursor.clear();
        self.cursor.resize(b, 0);
        for row in rows.clone() {
            for (c, o) in self.cursor.iter_mut().zip(row) {
                *c += usize::from(keep(*o));
            }
        }
        let mut w = 0;
        for c in &mut self.cursor {
            (*c, w) = (w, w + *c);
        }
        let w_n = if N == 0 { n } else { N };
        for (t, row) in rows.enumerate().map(|(i, r)| (i + from, r)) {
            let (xh, x1) = (&states[t * sn..][..sn], &truth[(t + 1) * sn..][..sn]);
            let u = &controls[t * sm..][..sm];
            for (k, (o, c)) in row.iter().zip(&mut self.cursor).enumerate() {
                if !keep(*o) {
                    continue;
                }
                let at = *c;
                *c += 1;
                let (input, target) = (&mut inputs[at * d..][..d], &mut targets[at * n..][..n]);
                for i in 0..w_n {
                    let v = xh[i * b + k];
                    input[i] = v;
                    target[i] = x1[i * b + k] - v;
                }
                for j in 0..m {
                    input[n + j] = u[j * b + k];
                }
            }
        }
        out.inputs.truncate(w * d);
        out.targets.truncate(w * n);
        generated
    }
}

/// The bound on squared distances that matches `c` on distances: for every o ≥ 0 (NaN
/// excepted), `o.sqrt() < c` exactly when `o < below_root(c)`. The square root is correctly
/// rounded and non-decreasing, so the o it maps below c form an interval [0, T); T is found
/// from c² by stepping to neighbouring doubles. NaN when c is NaN (no o is below it).
pub(super) fn below_root(c: f64) -> f64 {
    if c.is_nan() {
        return f64::NAN;
    }
    if c <= 0.0 {
        return 0.0;
    }
    let mut t = c * c;
    while t.sqrt() < c {
        t = t.next_up();
    }
    while t > 0.0 && t.next_down().sqrt() >= c {
        t = t.next_down();
    }
    t
}
