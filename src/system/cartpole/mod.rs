//! Cartpole swing-up (Fig. 2 of the paper), the equations of the authors' control_simulators:
//! state [x, ẋ, θ, θ̇] with θ = 0 upright and θ = π hanging, control the force on the cart.
//! With d = M + (1 − cos²θ)·m:
//!
//! ẍ = (−m g sinθ cosθ + m l θ̇² sinθ + f m θ̇ cosθ + u) / d,
//! θ̈ = ((M + m)(g sinθ − f θ̇) − (l m θ̇² sinθ + u) cosθ) / (l d).
//!
//! Integrated by classic RK4 with ⌈dt / 1e-4⌉ fixed sub-steps per control period, as the
//! authors' simulator. Additive Gaussian transition noise on the state after each step and
//! optional Gaussian actuation noise on the commanded force (Fig. 2b), after saturation.
//! The Jacobians of the noise-free control-period map, which the expert's iLQR needs, are
//! exact: one RK4 pass on forward-mode dual numbers ([`super::dual`]) instead of ten
//! central-difference passes.

use faer::{Col, ColRef, Mat};
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use super::dual::Dual;
use super::plant::System;
use crate::check::Invalid;
use crate::rng::TrialRng;
use crate::simd::lanes::Lanes;
use crate::simd::Real;

/// Cartpole parameters.
///
#[doc = include_str!("../../keys/system.cartpole.md")]
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Cartpole {
    /// M, kg.
    pub cart_mass: f64,
    /// m, kg.
    pub pole_mass: f64,
    /// l, m.
    pub pole_length: f64,
    /// Friction coefficient f.
    pub friction: f64,
    /// g, m/s².
    pub gravity: f64,
    /// Control period, s.
    pub dt: f64,
    /// Upper bound on the RK4 sub-step, s.
    pub max_substep: f64,
    /// Force limit, N.
    pub force_limit: f64,
    /// Std of the additive Gaussian transition noise, per state coordinate.
    pub transition_noise_std: Vec<f64>,
    /// Std of the Gaussian actuation noise on the force, N.
    pub actuation_noise_std: f64,
    /// Mean initial state.
    pub initial_state: Vec<f64>,
    /// Std of the Gaussian initial state, per coordinate.
    pub initial_std: Vec<f64>,
}

crate::kind::keys!(Cartpole, "../../keys/system.cartpole.md");

impl Default for Cartpole {
    fn default() -> Self {
        Self {
            cart_mass: 1.0,
            pole_mass: 0.1,
            pole_length: 0.5,
            friction: 0.01,
            gravity: 9.81,
            dt: 0.05,
            max_substep: 1e-4,
            force_limit: 10.0,
            transition_noise_std: vec![0.001, 0.01, 0.001, 0.01],
            actuation_noise_std: 0.0,
            initial_state: vec![0.0, 0.0, std::f64::consts::PI, 0.0],
            initial_std: vec![0.05, 0.05, 0.05, 0.05],
        }
    }
}

impl Cartpole {
    /// Checks ranges; returns the offending key (relative to the section) and why.
    ///
    /// # Errors
    /// `(key, message)` for the first invalid parameter.
    pub fn validate(&self) -> Result<(), Invalid> {
        use crate::check::*;
        positive("cart_mass", self.cart_mass)?;
        positive("pole_mass", self.pole_mass)?;
        positive("pole_length", self.pole_length)?;
        non_negative("friction", self.friction)?;
        non_negative("gravity", self.gravity)?;
        positive("dt", self.dt)?;
        positive("max_substep", self.max_substep)?;
        positive("force_limit", self.force_limit)?;
        non_negative_vec("transition_noise_std", &self.transition_noise_std, 4)?;
        non_negative("actuation_noise_std", self.actuation_noise_std)?;
        finite_vec("initial_state", &self.initial_state, 4)?;
        non_negative_vec("initial_std", &self.initial_std, 4)?;
        if (self.dt / self.max_substep).ceil() > 1e7 {
            return Err(Invalid::new(
                "max_substep".into(),
                "more than 1e7 sub-steps per control period".into(),
            ));
        }
        Ok(())
    }

    /// Continuous-time derivative [ẋ, ẍ, θ̇, θ̈] at state `s` under force `u`, on `f64` or
    /// on [`Dual`] numbers. The parameter products are formed first and every product and
    /// sum is written so that the `f64` instance rounds exactly as the formula in the module
    /// docs read left to right (IEEE `+` and `×` commute exactly).
    #[inline(always)]
    pub fn derivative<T: Real>(&self, s: [T; 4], u: T) -> [T; 4] {
        let (big_m, m, l, f, g) = (
            self.cart_mass,
            self.pole_mass,
            self.pole_length,
            self.friction,
            self.gravity,
        );
        let (xd, th, thd) = (s[1], s[2], s[3]);
        let (sin, cos) = th.sin_cos();
        let (c_mg, c_ml, c_fm, c_mass, c_lm) = (-m * g, m * l, f * m, big_m + m, l * m);
        // d = M + (1 − cos²θ)·m
        let d = (-(cos * cos) + 1.0) * m + big_m;
        let xdd = (sin * c_mg * cos + thd * c_ml * thd * sin + thd * c_fm * cos + u) / d;
        let thdd = ((sin * g - thd * f) * c_mass - (thd * c_lm * thd * sin + u) * cos) / (d * l);
        [xd, xdd, thd, thdd]
    }

    /// Noise-free RK4 integration of one control period with force `u` (not clipped here),
    /// on `f64` or on [`Dual`] numbers.
    #[inline(always)]
    pub fn integrate<T: Real>(&self, s: [T; 4], u: T) -> [T; 4] {
        let n = (self.dt / self.max_substep).ceil().max(1.0) as usize;
        let h = self.dt / n as f64;
        let mut s = s;
        #[inline(always)]
        fn add<T: Real>(a: [T; 4], b: [T; 4], k: f64) -> [T; 4] {
            [
                a[0] + b[0] * k,
                a[1] + b[1] * k,
                a[2] + b[2] * k,
                a[3] + b[3] * k,
            ]
        }
        for _ in 0..n {
            let k1 = self.derivative(s, u);
            let k2 = self.derivative(add(s, k1, h / 2.0), u);
            let k3 = self.derivative(add(s, k2, h / 2.0), u);
            let k4 = self.derivative(add(s, k3, h), u);
            for i in 0..4 {
                s[i] = s[i] + (k1[i] + k2[i] * 2.0 + k3[i] * 2.0 + k4[i]) * (h / 6.0);
            }
        }
        s
    }

    /// The noise-free control-period map s' = Φ(s, clip(u)) of [`System::step`] and its exact
    /// Jacobians (∂s'/∂s (4 × 4), ∂s'/∂u (4 × 1)), by one RK4 pass on [`Dual`] numbers
    /// seeded with (s, u). Inside the force limits (the limits included) the clip passes
    /// the derivative through; beyond them ∂s'/∂u = 0. The value equals `step(s, u, None)`
    /// bit for bit.
    pub fn step_with_jacobians(&self, s: [f64; 4], u: f64) -> ([f64; 4], Mat<f64>, Mat<f64>) {
        let mut out = [0.0; JACOBIAN_WIDTH];
        jacobians_batch(crate::simd::isa(), self, &s, &[u], &mut out);
        unpack_jacobians(&out)
    }

    /// [`Cartpole::integrate`] of one state under the force `u` on one lane, compiled with
    /// FMA where the processor has it (so `mul_add` and rounding are instructions, not
    /// library calls); the bits of any lane of [`integrate_batch`]. A single trajectory
    /// (the expert's forward pass) is a chain of dependent operations: scalar instructions
    /// have the shortest latencies.
    fn integrate_one(&self, s: [f64; 4], u: f64) -> [f64; 4] {
        #[cfg(target_arch = "x86_64")]
        {
            #[target_feature(enable = "avx2,fma")]
            unsafe fn with_fma(c: &Cartpole, s: [f64; 4], u: f64) -> [f64; 4] {
                c.integrate(s, u)
            }
            if crate::simd::isa() >= crate::simd::Isa::Avx2 {
                // SAFETY: `isa()` only returns instruction sets the processor supports.
                return unsafe { with_fma(self, s, u) };
            }
        }
        self.integrate(s, u)
    }
}

/// Numbers per state of [`jacobians_batch`]: s' (4), ∂s'/∂s (16, row-major), ∂s'/∂u (4).
pub const JACOBIAN_WIDTH: usize = 24;

/// (s', A, B) from one state's [`JACOBIAN_WIDTH`] numbers.
#[allow(non_snake_case)]
fn unpack_jacobians(o: &[f64]) -> ([f64; 4], Mat<f64>, Mat<f64>) {
    let A = Mat::from_fn(4, 4, |i, j| o[4 + i * 4 + j]);
    let B = Mat::from_fn(4, 1, |i, _| o[20 + i]);
    ([o[0], o[1], o[2], o[3]], A, B)
}

/// [`Cartpole::step_with_jacobians`] of every state of `s` (B × 4) under its command `u` (B,
/// not clipped) on lanes of dual numbers: lane k's gradient seed of u is 1 inside the force
/// limits and 0 beyond them (the scalar version's variable or constant).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lanes gathered and scattered by index
fn jacobians_kernel<V: Lanes + Real>(c: &Cartpole, s: &[f64], u: &[f64], out: &mut [f64]) {
    let b = u.len().min(s.len() / 4);
    let w = V::LANES;
    let limit = c.force_limit;
    let mut lane = [[0.0; 8]; 6];
    let mut k0 = 0;
    while k0 < b {
        let k = (b - k0).min(w);
        for l in 0..w {
            let src = k0 + l.min(k - 1);
            for i in 0..4 {
                lane[i][l] = s[src * 4 + i];
            }
            let uk = u[src];
            lane[4][l] = uk.clamp(-limit, limit);
            lane[5][l] = if (-limit..=limit).contains(&uk) {
                1.0
            } else {
                0.0
            };
        }
        let x: [Dual<5, V>; 4] =
            std::array::from_fn(|i| Dual::<5, V>::variable(V::load(&lane[i]), i));
        let mut uf = Dual::<5, V>::constant(V::load(&lane[4]));
        uf.g[4] = V::load(&lane[5]);
        let r = c.integrate(x, uf);
        let mut put = |at: usize, v: V| {
            let mut tmp = [0.0; 8];
            v.store(&mut tmp);
            for l in 0..k {
                out[(k0 + l) * JACOBIAN_WIDTH + at] = tmp[l];
            }
        };
        for i in 0..4 {
            put(i, r[i].v);
            for j in 0..4 {
                put(4 + i * 4 + j, r[i].g[j]);
            }
            put(20 + i, r[i].g[4]);
        }
        k0 += k;
    }
}

crate::simd::lane_dispatch! {
    /// [`Cartpole::step_with_jacobians`] of B states at once: `s` (B × 4) under `u` (B), into
    /// `out` (B × [`JACOBIAN_WIDTH`]), each with the bits of a single call whatever `isa`.
    pub fn jacobians_batch(c: &Cartpole, s: &[f64], u: &[f64], out: &mut [f64]) => jacobians_kernel
}

/// [`Cartpole::integrate`] of every state of `s` (B × 4, back to back, advanced in place)
/// under its force `u` (B), on lanes of `V`: groups of `V::LANES` states in lockstep, the
/// last group padded with its last state.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lanes gathered and scattered by index
fn integrate_kernel<V: Lanes + Real>(c: &Cartpole, s: &mut [f64], u: &[f64]) {
    let b = u.len().min(s.len() / 4);
    let w = V::LANES;
    let mut lane = [[0.0; 8]; 5];
    let mut k0 = 0;
    while k0 < b {
        let k = (b - k0).min(w);
        for l in 0..w {
            let src = k0 + l.min(k - 1);
            for i in 0..4 {
                lane[i][l] = s[src * 4 + i];
            }
            lane[4][l] = u[src];
        }
        let x: [V; 4] = std::array::from_fn(|i| V::load(&lane[i]));
        let out = c.integrate(x, V::load(&lane[4]));
        for (i, o) in out.iter().enumerate() {
            o.store(&mut lane[i]);
        }
        for l in 0..k {
            for i in 0..4 {
                s[(k0 + l) * 4 + i] = lane[i][l];
            }
        }
        k0 += k;
    }
}

crate::simd::lane_dispatch! {
    /// The noise-free control period of B states at once (`s`: B × 4 in place, `u`: B
    /// clipped forces), each with the bits of [`Cartpole::integrate`] on `f64` whatever `isa`.
    pub fn integrate_batch(c: &Cartpole, s: &mut [f64], u: &[f64]) => integrate_kernel
}

/// Shape of the nominal swing-up trajectory θ̄_t from π to 0 (x̄ = 0, velocities 0).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum NominalShape {
    /// θ̄ falls linearly.
    Linear,
    /// θ̄ follows the smoothstep 3s² − 2s³ (zero slope at both ends).
    #[default]
    Smoothstep,
}

/// The nominal swing-up trajectory: the reference of the iLQR cost.
///
#[doc = include_str!("../../keys/task.nominal.md")]
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Nominal {
    /// Shape of θ̄_t.
    pub shape: NominalShape,
    /// Steps from hanging to upright.
    pub swing_steps: usize,
}

crate::kind::keys!(Nominal, "../../keys/task.nominal.md");

impl Default for Nominal {
    fn default() -> Self {
        Self {
            shape: NominalShape::Smoothstep,
            swing_steps: 60,
        }
    }
}

impl Cartpole {
    /// The nominal swing-up reference x̄_0..x̄_T.
    pub fn nominal_trajectory(&self, horizon: usize, nominal: &Nominal) -> Vec<Col<f64>> {
        let th0 = self.initial_state[2];
        (0..=horizon)
            .map(|t| {
                let s = (t as f64 / nominal.swing_steps.max(1) as f64).min(1.0);
                let shape = match nominal.shape {
                    NominalShape::Linear => s,
                    NominalShape::Smoothstep => s * s * (3.0 - 2.0 * s),
                };
                Col::from_fn(4, |i| if i == 2 { th0 * (1.0 - shape) } else { 0.0 })
            })
            .collect()
    }

    /// The swing-up task with the default weights: Q = diag(1, 0.1, 1, 0.1), R = 0.01,
    /// Q_f = 10·Q, about the nominal trajectory.
    pub fn swing_up_task(&self, horizon: usize, nominal: &Nominal) -> crate::task::Task {
        crate::task::Task {
            horizon,
            q: vec![1.0, 0.1, 1.0, 0.1],
            r: vec![0.01],
            qf: vec![10.0, 1.0, 10.0, 1.0],
            reference: self.nominal_trajectory(horizon, nominal),
            cost_cap: 1e6,
        }
    }
}

impl System for Cartpole {
    fn name(&self) -> &'static str {
        "cartpole"
    }
    fn state_dim(&self) -> usize {
        4
    }
    fn control_dim(&self) -> usize {
        1
    }
    fn dt(&self) -> f64 {
        self.dt
    }
    fn sample_initial_state(&self, rng: &mut TrialRng) -> Col<f64> {
        Col::from_fn(4, |i| {
            let z: f64 = StandardNormal.sample(rng);
            self.initial_state[i] + self.initial_std[i] * z
        })
    }
    fn nominal_initial_state(&self) -> Col<f64> {
        Col::from_fn(4, |i| self.initial_state[i])
    }
    fn step(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>, rng: Option<&mut TrialRng>) -> Col<f64> {
        let mut force = u[0].clamp(-self.force_limit, self.force_limit);
        let s = [x[0], x[1], x[2], x[3]];
        match rng {
            None => {
                let s = self.integrate_one(s, force);
                Col::from_fn(4, |i| s[i])
            }
            Some(rng) => {
                if self.actuation_noise_std > 0.0 {
                    let z: f64 = StandardNormal.sample(rng);
                    force += self.actuation_noise_std * z;
                }
                let s = self.integrate_one(s, force);
                Col::from_fn(4, |i| {
                    let z: f64 = StandardNormal.sample(rng);
                    s[i] + self.transition_noise_std[i] * z
                })
            }
        }
    }
    /// 4: [`System::step_batch`] runs on lanes, and iLQR's line search on the cartpole
    /// expert was fastest with 2–4 candidates at once (measured with 1, 2, 4 and 8 on
    /// AVX-512: 8 is no faster than 1).
    fn batch_width(&self) -> usize {
        4
    }
    /// Lanes = states: the noise of lane k drawn from `rngs[k]` in [`System::step`]'s order
    /// (the actuation noise, then the transition noise), the integration on lanes.
    fn step_batch(&self, x: &mut [f64], u: &[f64], mut rngs: Option<&mut [&mut TrialRng]>) {
        let b = x.len() / 4;
        let mut force: Vec<f64> = (0..b)
            .map(|k| u[k].clamp(-self.force_limit, self.force_limit))
            .collect();
        if let Some(rngs) = rngs.as_deref_mut() {
            if self.actuation_noise_std > 0.0 {
                for (f, rng) in force.iter_mut().zip(rngs.iter_mut()) {
                    let z: f64 = StandardNormal.sample(*rng);
                    *f += self.actuation_noise_std * z;
                }
            }
        }
        let isa = crate::simd::isa();
        let (first, rest) = crate::simd::split_lanes(isa, b);
        let (x_first, x_rest) = x.split_at_mut(first * 4);
        integrate_batch(isa, self, x_first, &force[..first]);
        integrate_batch(rest, self, x_rest, &force[first..]);
        if let Some(rngs) = rngs {
            for (s, rng) in x.chunks_exact_mut(4).zip(rngs.iter_mut()) {
                for (v, sd) in s.iter_mut().zip(&self.transition_noise_std) {
                    let z: f64 = StandardNormal.sample(*rng);
                    *v += sd * z;
                }
            }
        }
    }
    fn control_bounds(&self) -> Option<(Col<f64>, Col<f64>)> {
        Some((
            Col::from_fn(1, |_| -self.force_limit),
            Col::from_fn(1, |_| self.force_limit),
        ))
    }
    fn is_failed(&self, x: ColRef<'_, f64>) -> bool {
        !x.iter().all(|v| v.is_finite() && v.abs() < 1e6)
    }
    /// Exact, by dual numbers ([`Cartpole::step_with_jacobians`]).
    fn step_jacobians(
        &self,
        x: ColRef<'_, f64>,
        u: ColRef<'_, f64>,
    ) -> Option<(Mat<f64>, Mat<f64>)> {
        let (_, a, b) = self.step_with_jacobians([x[0], x[1], x[2], x[3]], u[0]);
        Some((a, b))
    }
    /// On lanes of dual numbers (lanes = time steps), groups of 16 steps shared with the
    /// workers that lend themselves ([`crate::pool::share`]).
    fn step_jacobians_along(
        &self,
        xs: &[Col<f64>],
        us: &[Col<f64>],
    ) -> Option<Vec<(Mat<f64>, Mat<f64>)>> {
        let s: Vec<f64> = xs.iter().flat_map(|x| (0..4).map(move |i| x[i])).collect();
        let u: Vec<f64> = us.iter().map(|u| u[0]).collect();
        // 16 steps a task (two groups of 8 lanes), offered to the workers that lend
        // themselves (`crate::pool`): the expert's serial chain waits for these.
        const STEPS: usize = 16;
        let (c, steps) = (self.clone(), u.len());
        let chunks = crate::pool::share(steps.div_ceil(STEPS), move |k| {
            let (s, u) = (&s[k * STEPS * 4..], &u[k * STEPS..]);
            let (s, u) = (&s[..s.len().min(STEPS * 4)], &u[..u.len().min(STEPS)]);
            let mut o = vec![0.0; u.len() * JACOBIAN_WIDTH];
            // The horizon's last few steps on AVX2 (simd::split_lanes): 4 states took
            // 116 µs there against 205 µs on AVX-512's 8 lanes.
            let isa = crate::simd::isa();
            let (first, rest) = crate::simd::split_lanes(isa, u.len());
            let (o1, o2) = o.split_at_mut(first * JACOBIAN_WIDTH);
            jacobians_batch(isa, &c, &s[..first * 4], &u[..first], o1);
            jacobians_batch(rest, &c, &s[first * 4..], &u[first..], o2);
            o
        });
        let out: Vec<f64> = chunks.concat();
        Some(
            out.chunks_exact(JACOBIAN_WIDTH)
                .map(|o| {
                    let (_, a, b) = unpack_jacobians(o);
                    (a, b)
                })
                .collect(),
        )
    }
}

#[cfg(test)]
pub(crate) mod tests;
