//! Ridge predictions of many pairs at once, one pair per vector lane
//! ([`crate::learn::Model::predict_lanes`]): the pairs stored component-major, so input j
//! of a register's worth of pairs is one load and every multiply and add serves them all.
//! Each lane does [`RidgeModel::predict_to`]'s operations in its order (the intercept, then
//! input j = 0..d, then the state added; never fused), so each prediction has the bits of a
//! single call on every instruction set.

use super::RidgeModel;
use crate::simd::lanes::Lanes;
use crate::simd::Isa;

impl RidgeModel {
    /// [`crate::learn::Model::predict_lanes`] for states of 1 to 8 entries (`x`, `out`: n
    /// rows of `b` pairs; `u`: m rows), on the widest instruction set the processor has
    /// (and `DAD_SIMD` allows); false, nothing written, for other state sizes.
    pub fn predict_lanes(&self, b: usize, x: &[f64], u: &[f64], out: &mut [f64]) -> bool {
        predict_lanes_on(crate::simd::isa(), self, b, x, u, out)
    }

    /// [`crate::learn::Model::rollout_lanes`] for states of 1 to 8 entries, on the widest
    /// instruction set the processor has (and `DAD_SIMD` allows); false, nothing written,
    /// for other state sizes.
    pub fn rollout_lanes(
        &self,
        b: usize,
        steps: usize,
        states: &mut [f64],
        controls: &[f64],
        scratch: &mut Vec<f64>,
    ) -> bool {
        rollout_lanes_on(
            crate::simd::isa(),
            self,
            b,
            steps,
            states,
            controls,
            scratch,
        )
    }
}

/// [`RidgeModel::predict_lanes`] on `isa`'s lanes (the same bits on every `isa`).
pub(super) fn predict_lanes_on(
    isa: Isa,
    model: &RidgeModel,
    b: usize,
    x: &[f64],
    u: &[f64],
    out: &mut [f64],
) -> bool {
    if !(1..=8).contains(&model.n_x) {
        return false;
    }
    lanes(isa, model, b, x, u, out);
    true
}

crate::simd::lane_dispatch! {
    /// [`lanes_kernel`] compiled for `isa`.
    fn lanes(model: &RidgeModel, b: usize, x: &[f64], u: &[f64], out: &mut [f64]) => lanes_kernel
}

/// [`block`] for n = 1..=8 on V's lanes: the whole registers, then the last pairs in one
/// zero-padded register.
#[inline(always)]
fn lanes_kernel<V: Lanes>(model: &RidgeModel, b: usize, x: &[f64], u: &[f64], out: &mut [f64]) {
    fn sized<V: Lanes, const N: usize>(
        r: &RidgeModel,
        b: usize,
        x: &[f64],
        u: &[f64],
        o: &mut [f64],
    ) {
        let w = Weights::<N>::of(r);
        let k0 = b - b % V::LANES;
        for k in (0..k0).step_by(V::LANES) {
            let y = block::<V, N>(
                &w,
                |j| V::load(&x[j * b + k..]),
                |j| V::load(&u[j * b + k..]),
            );
            for (i, yi) in y.into_iter().enumerate() {
                yi.store(&mut o[i * b + k..]);
            }
        }
        let rest = b - k0;
        if rest == 0 {
            return;
        }
        let pad = |src: &[f64], j: usize| {
            let mut v = [0.0; PAD_LANES];
            v[..rest].copy_from_slice(&src[j * b + k0..(j + 1) * b]);
            v
        };
        // The states are read twice per entry, so padded once; each control once, so
        // padded as it is read.
        let xs: [[f64; PAD_LANES]; N] = std::array::from_fn(|j| pad(x, j));
        let y = block::<V, N>(&w, |j| V::load(&xs[j]), |j| V::load(&pad(u, j)));
        for (i, yi) in y.into_iter().enumerate() {
            let mut v = [0.0; PAD_LANES];
            yi.store(&mut v);
            o[i * b + k0..(i + 1) * b].copy_from_slice(&v[..rest]);
        }
    }
    match model.n_x {
        1 => sized::<V, 1>(model, b, x, u, out),
        2 => sized::<V, 2>(model, b, x, u, out),
        3 => sized::<V, 3>(model, b, x, u, out),
        4 => sized::<V, 4>(model, b, x, u, out),
        5 => sized::<V, 5>(model, b, x, u, out),
        6 => sized::<V, 6>(model, b, x, u, out),
        7 => sized::<V, 7>(model, b, x, u, out),
        _ => sized::<V, 8>(model, b, x, u, out),
    }
}

/// [`crate::learn::Model::rollout_lanes`] on `isa`'s lanes (the same bits on every `isa`);
/// false for states of more than 8 entries.
pub(super) fn rollout_lanes_on(
    isa: Isa,
    model: &RidgeModel,
    b: usize,
    steps: usize,
    states: &mut [f64],
    controls: &[f64],
    scratch: &mut Vec<f64>,
) -> bool {
    if !(1..=8).contains(&model.n_x) {
        return false;
    }
    horizon(isa, model, b, steps, states, controls, scratch);
    true
}

crate::simd::lane_dispatch! {
    /// [`horizon_kernel`] compiled for `isa`.
    fn horizon(
        model: &RidgeModel,
        b: usize,
        steps: usize,
        states: &mut [f64],
        controls: &[f64],
        scratch: &mut Vec<f64>,
    ) => horizon_kernel
}

/// The roll-outs of [`rollout_lanes_on`]: two registers of trajectories at a time (two
/// independent chains, so one's latency hides behind the other's work), each state held in
/// registers from step to step, then the last trajectories in one zero-padded register
/// (copied through `scratch` as a set of `V::LANES`).
#[inline(always)]
fn horizon_kernel<V: Lanes>(
    model: &RidgeModel,
    b: usize,
    steps: usize,
    states: &mut [f64],
    controls: &[f64],
    scratch: &mut Vec<f64>,
) {
    fn sized<V: Lanes, const N: usize>(
        r: &RidgeModel,
        b: usize,
        steps: usize,
        states: &mut [f64],
        controls: &[f64],
        scratch: &mut Vec<f64>,
    ) {
        let l = V::LANES;
        let whole = b - b % l;
        let mut k = 0;
        while k + 2 * l <= whole {
            roll_blocks::<V, N, 2>(r, [k, k + l], b, steps, states, controls);
            k += 2 * l;
        }
        if k < whole {
            roll_blocks::<V, N, 1>(r, [k], b, steps, states, controls);
        }
        let rest = b - whole;
        if rest == 0 {
            return;
        }
        let m = r.n_u;
        let (sn, sm) = (N * l, m * l);
        // Only x_0 and the controls are written here (their padding lanes as zeros); the
        // roll-out writes every lane of steps 1..=steps.
        let need = (steps + 1) * sn + steps * sm;
        if scratch.len() < need {
            scratch.resize(need, 0.0);
        }
        let (ps, pc) = scratch[..need].split_at_mut((steps + 1) * sn);
        for i in 0..N {
            pad_lanes(
                &mut ps[i * l..(i + 1) * l],
                &states[i * b + whole..(i + 1) * b],
            );
        }
        for t in 0..steps {
            for j in 0..m {
                let from = &controls[(t * m + j) * b + whole..(t * m + j + 1) * b];
                pad_lanes(&mut pc[t * sm + j * l..][..l], from);
            }
        }
        roll_blocks::<V, N, 1>(r, [0], l, steps, ps, pc);
        for t in 1..=steps {
            for i in 0..N {
                let to = &mut states[(t * N + i) * b + whole..(t * N + i + 1) * b];
                short_copy(to, &ps[t * sn + i * l..][..rest]);
            }
        }
    }
    match model.n_x {
        1 => sized::<V, 1>(model, b, steps, states, controls, scratch),
        2 => sized::<V, 2>(model, b, steps, states, controls, scratch),
        3 => sized::<V, 3>(model, b, steps, states, controls, scratch),
        4 => sized::<V, 4>(model, b, steps, states, controls, scratch),
        5 => sized::<V, 5>(model, b, steps, states, controls, scratch),
        6 => sized::<V, 6>(model, b, steps, states, controls, scratch),
        7 => sized::<V, 7>(model, b, steps, states, controls, scratch),
        _ => sized::<V, 8>(model, b, steps, states, controls, scratch),
    }
}

/// One register's lanes (`to`, at most [`PAD_LANES`]): `from`'s entries, then zeros.
#[inline(always)]
fn pad_lanes(to: &mut [f64], from: &[f64]) {
    for (l, v) in to.iter_mut().enumerate().take(PAD_LANES) {
        *v = from.get(l).copied().unwrap_or(0.0);
    }
}

/// `to` = `from` for the few entries (fewer than [`PAD_LANES`]) of a padded register's real
/// lanes, as moves of a known bound instead of a call to `memcpy` per row.
#[inline(always)]
fn short_copy(to: &mut [f64], from: &[f64]) {
    for l in 0..PAD_LANES {
        if let (Some(t), Some(f)) = (to.get_mut(l), from.get(l)) {
            *t = *f;
        }
    }
}

/// Steps 1..=`steps` of the G registers of trajectories starting at `ks` (of `b`, in the
/// layout of [`rollout_lanes_on`]): each step is [`block`] on the previous one, kept in
/// registers.
#[inline(always)]
fn roll_blocks<V: Lanes, const N: usize, const G: usize>(
    r: &RidgeModel,
    ks: [usize; G],
    b: usize,
    steps: usize,
    states: &mut [f64],
    controls: &[f64],
) {
    let (sn, sm) = (N * b, r.n_u * b);
    let w = Weights::<N>::of(r);
    let mut x: [[V; N]; G] =
        std::array::from_fn(|g| std::array::from_fn(|i| V::load(&states[i * b + ks[g]..])));
    for t in 0..steps {
        let u = &controls[t * sm..(t + 1) * sm];
        let next = &mut states[(t + 1) * sn..(t + 2) * sn];
        for (xg, k) in x.iter_mut().zip(ks) {
            let now = *xg;
            let y = block::<V, N>(&w, |j| now[j], |j| V::load(&u[j * b + k..]));
            for (i, yi) in y.iter().enumerate() {
                yi.store(&mut next[i * b + k..]);
            }
            *xg = y;
        }
    }
}

/// Lanes of the padded last register (the widest: AVX-512's eight).
const PAD_LANES: usize = 8;

/// A ridge model's parameters as the lane kernels read them, for n = N (sliced once per
/// call, not per register): the raw-unit weights of each state and control input (a row of
/// N outputs each), the inputs' means and the intercept.
struct Weights<'a, const N: usize> {
    state: &'a [[f64; N]],
    control: &'a [[f64; N]],
    state_mean: &'a [f64],
    control_mean: &'a [f64],
    intercept: &'a [f64],
}

impl<'a, const N: usize> Weights<'a, N> {
    fn of(r: &'a RidgeModel) -> Self {
        let d = N + r.n_u;
        let (body, intercept) = r.rows[..(d + 1) * N].split_at(d * N);
        let (wx, wu) = body.split_at(N * N);
        let (state_mean, control_mean) = r.scaler.mean[..d].split_at(N);
        Weights {
            state: wx.as_chunks::<N>().0,
            control: wu.as_chunks::<N>().0,
            state_mean,
            control_mean,
            intercept,
        }
    }
}

/// x_i + (W_di + Σ_j (W_ji / σ_j)(v_j − μ_j)), i = 0..N, for one register of pairs whose
/// state entry j `x(j)` and control entry j `u(j)` load (the N sums held while the inputs
/// pass once).
#[inline(always)]
fn block<V: Lanes, const N: usize>(
    w: &Weights<'_, N>,
    x: impl Fn(usize) -> V,
    u: impl Fn(usize) -> V,
) -> [V; N] {
    let mut acc: [V; N] = std::array::from_fn(|i| V::splat(w.intercept[i]));
    for (j, (wj, mj)) in w.state.iter().zip(w.state_mean).enumerate() {
        let c = x(j).sub(V::splat(*mj));
        for (a, wi) in acc.iter_mut().zip(wj) {
            *a = a.add(V::splat(*wi).mul(c));
        }
    }
    for (j, (wj, mj)) in w.control.iter().zip(w.control_mean).enumerate() {
        let c = u(j).sub(V::splat(*mj));
        for (a, wi) in acc.iter_mut().zip(wj) {
            *a = a.add(V::splat(*wi).mul(c));
        }
    }
    std::array::from_fn(|i| x(i).add(acc[i]))
}

#[cfg(test)]
mod tests {
    use faer::{ColMut, ColRef};

    use super::*;
    use crate::data::PairSet;
    use crate::learn::ridge::Ridge;
    use crate::learn::{Learned, Learner};

    /// A ridge model of n states and m controls fitted to a scrambled affine map.
    fn model(n: usize, m: usize) -> RidgeModel {
        let mut pairs = PairSet::new(n, m);
        for r in 0..40 {
            let v = |i: usize| ((r * 7 + i * 13) % 17) as f64 * 0.37 - 2.0 + 0.01 * i as f64;
            let input: Vec<f64> = (0..n + m).map(v).collect();
            let next: Vec<f64> = (0..n).map(|i| 0.9 * v(i) + 0.1 * v(i + 3)).collect();
            pairs.push_values(&input[..n], &input[n..], &next);
        }
        match Ridge::default().start(&pairs, 0).and_then(|f| f.solve()) {
            Ok(Learned::Ridge(r)) => r,
            _ => panic!("ridge fit"),
        }
    }

    #[test]
    fn lanes_give_each_pair_the_bits_of_a_single_prediction_on_every_instruction_set() {
        for (n, m) in [(1, 1), (2, 0), (4, 1), (5, 3), (8, 2), (3, 9)] {
            let r = model(n, m);
            for b in [0, 1, 3, 4, 7, 8, 9, 16, 25] {
                let entry = |k: usize, i: usize| (k as f64 * 0.61 + i as f64 * 1.3).sin() * 3.0;
                let x: Vec<f64> = (0..n * b)
                    .map(|e| entry(e % b.max(1), e / b.max(1)))
                    .collect();
                let u: Vec<f64> = (0..m * b)
                    .map(|e| entry(e % b.max(1), 9 + e / b.max(1)))
                    .collect();
                let mut want = vec![0.0; n * b];
                for k in 0..b {
                    let xk: Vec<f64> = (0..n).map(|i| x[i * b + k]).collect();
                    let uk: Vec<f64> = (0..m).map(|j| u[j * b + k]).collect();
                    let mut o = vec![0.0; n];
                    r.predict_to(
                        ColRef::from_slice(&xk),
                        ColRef::from_slice(&uk),
                        ColMut::from_slice_mut(&mut o),
                    );
                    for i in 0..n {
                        want[i * b + k] = o[i];
                    }
                }
                for isa in Isa::supported() {
                    let mut got = vec![f64::NAN; n * b];
                    assert!(predict_lanes_on(isa, &r, b, &x, &u, &mut got));
                    let same = got
                        .iter()
                        .zip(&want)
                        .all(|(g, w)| g.to_bits() == w.to_bits());
                    assert!(
                        same,
                        "n = {n}, m = {m}, b = {b}, {isa:?}: {got:?} vs {want:?}"
                    );
                }
            }
        }
    }

    /// A ridge model x' = x + Wᵀ[(v − μ)/σ; 1] with weights ±`gain`, positive on the
    /// state inputs (a map that overflows within a few steps for gain ≥ 1e6).
    fn growing(n: usize, m: usize, gain: f64) -> RidgeModel {
        let d = n + m;
        let w = faer::Mat::from_fn(d + 1, n, |j, i| {
            let sign = if j < n || (i + j) % 2 == 0 { 1.0 } else { -1.0 };
            if j < d {
                sign * gain
            } else {
                0.01 * i as f64
            }
        });
        let scaler = crate::learn::Standardizer {
            mean: (0..d).map(|j| 0.1 * j as f64).collect(),
            std: (0..d).map(|j| 1.0 + 0.5 * j as f64).collect(),
        };
        RidgeModel::new(w, scaler, n, m)
    }

    #[test]
    fn whole_horizon_rollouts_have_the_bits_of_step_by_step_predictions() {
        // Gains that stay bounded and ones that overflow part-way (∞, then NaN), set sizes
        // with and without a padded last register, on every instruction set.
        for (n, m, gain) in [
            (4, 1, 0.05),
            (4, 1, 1e9),
            (2, 0, 1e7),
            (5, 3, 0.01),
            (8, 2, 1e6),
            (3, 9, 1e8),
        ] {
            let r = growing(n, m, gain);
            for b in [1, 4, 7, 8, 13, 16, 25] {
                let steps = 60;
                let entry = |e: usize| ((e * 37 % 101) as f64 * 0.173).sin() * 2.0;
                let controls: Vec<f64> = (0..steps * m * b).map(entry).collect();
                let mut want = vec![0.0; (steps + 1) * n * b];
                for (e, v) in want[..n * b].iter_mut().enumerate() {
                    *v = entry(e + 5) * (1.0 + (e % b) as f64);
                }
                let start = want.clone();
                for t in 0..steps {
                    let (done, rest) = want.split_at_mut((t + 1) * n * b);
                    let u = &controls[t * m * b..(t + 1) * m * b];
                    assert!(predict_lanes_on(
                        Isa::Portable,
                        &r,
                        b,
                        &done[t * n * b..],
                        u,
                        &mut rest[..n * b]
                    ));
                }
                assert!(
                    gain < 1.0 || want.iter().any(|v| !v.is_finite()),
                    "gain {gain} overflows"
                );
                for isa in Isa::supported() {
                    let mut got = start.clone();
                    // A scratch left over from a larger set (NaN where a padded register
                    // reads what it did not write).
                    let mut scratch = vec![f64::NAN; 8 * (steps + 1) * (n + m)];
                    assert!(rollout_lanes_on(
                        isa,
                        &r,
                        b,
                        steps,
                        &mut got,
                        &controls,
                        &mut scratch
                    ));
                    let same = got
                        .iter()
                        .zip(&want)
                        .all(|(g, w)| g.to_bits() == w.to_bits() || (g.is_nan() && w.is_nan()));
                    assert!(same, "n = {n}, m = {m}, gain {gain}, b = {b}, {isa:?}");
                }
            }
        }
    }

    #[test]
    fn states_beyond_eight_entries_are_left_to_the_batch_path() {
        let r = model(9, 1);
        let mut out = vec![0.0; 9];
        assert!(!predict_lanes_on(
            Isa::Portable,
            &r,
            1,
            &[0.0; 9],
            &[0.0],
            &mut out
        ));
    }
}
