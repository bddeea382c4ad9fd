//! Helicopter hover (the paper's second experiment, "the simulator from \[16\]"): the
//! Abbeel–Coates 21-D control-increment model with the "tic toc + sweeps data model
//! (20070927)" coefficients, explicit Euler at dt = 0.05 s, additive white force and torque
//! noise. The full specification is docs/systems.md, "Helicopter"; §2 … §9 below are its
//! subsections, numbered there.
//!
//! State (§2, 0-based): `0..4` u_prev (aileron, elevator, rudder, collective), `4..8`
//! u_delta_prev, `8..11` NED velocity, `11..14` NED position, `14..17` body rates,
//! `17..21` the body→NED quaternion (q_x, q_y, q_z, q_w), scalar last. The control is the
//! increment Δu (4); the new absolute control u_prev + Δu acts in the same step (§3).
//!
//! The cost's state error is the §6 error-state δ(x; x̄) (21-D: 17 differences, the vector
//! part of q̄* ⊗ q, and a constant 1 at index 20), so LQR about the hover trim x* is affine.

use std::sync::Arc;

use faer::{Col, ColRef};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use super::plant::{StateErrorFn, System};
use crate::check::Invalid;
use crate::rng::TrialRng;
use crate::task::Task;
use quat::{axis_angle, conj, normalized, qmul, rotate, Quat};

mod quat;

/// Mass m, kg (§4).
pub const MASS: f64 = 5.0;
/// Principal moments of inertia (Ixx, Iyy, Izz), kg·m² (§4).
pub const INERTIA: [f64; 3] = [0.3, 0.3, 0.3];
/// Gravity g, m/s².
pub const GRAVITY: f64 = 9.81;
/// Roll torque (Tx₀, Tx₁, Tx₂) = (−0.086, −3.47, 13.20)·Ixx: offset, rate damping, aileron gain.
pub const TX: [f64; 3] = [-0.086 * INERTIA[0], -3.47 * INERTIA[0], 13.20 * INERTIA[0]];
/// Pitch torque (Ty₀, Ty₁, Ty₂) = (0.015, −3.06, −9.21)·Iyy.
pub const TY: [f64; 3] = [0.015 * INERTIA[1], -3.06 * INERTIA[1], -9.21 * INERTIA[1]];
/// Yaw torque (Tz₀, Tz₁, Tz₂) = (−0.139, −2.58, 14.84)·Izz.
pub const TZ: [f64; 3] = [-0.139 * INERTIA[2], -2.58 * INERTIA[2], 14.84 * INERTIA[2]];
/// Body-x drag Fx = −0.048·m.
pub const FX: f64 = -0.048 * MASS;
/// Body-y force (Fy₀, Fy₁) = (−0.57, −0.12)·m: tail-rotor side force, drag.
pub const FY: [f64; 2] = [-0.57 * MASS, -0.12 * MASS];
/// Body-z force (Fz₀, Fz₁, Fz₂) = (1.21, −0.0005, −27.5)·m: offset, drag, collective gain.
pub const FZ: [f64; 3] = [1.21 * MASS, -0.0005 * MASS, -27.5 * MASS];

/// Index of the first quaternion coordinate; the quaternion is last (§2).
pub const Q0: usize = 17;
/// Index of the position (north, east, down).
pub const P0: usize = 11;

/// §6 cost weights w per error coordinate (Q = dt·diag(w)): u_prev 0, u_delta_prev 1000,
/// velocity, position, rates and quaternion vector 1, constant 0.
pub const HOVER_WEIGHTS: [f64; 21] = [
    0.0, 0.0, 0.0, 0.0, 1000.0, 1000.0, 1000.0, 1000.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0,
    1.0, 1.0, 1.0, 1.0, 0.0,
];

/// Helicopter parameters (the §4 aerodynamic coefficients are the constants above).
///
#[doc = include_str!("../../keys/system.helicopter.md")]
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Helicopter {
    /// Std of the NED force noise, N.
    pub force_noise_std: f64,
    /// Std of the body torque noise, N·m.
    pub torque_noise_std: f64,
    /// Control period, s.
    pub dt: f64,
    /// Radius of the initial-position ball, m.
    pub start_radius: f64,
    /// Position norm beyond which the helicopter counts as crashed, m.
    pub crash_radius: f64,
}

crate::kind::keys!(Helicopter, "../../keys/system.helicopter.md");

impl Default for Helicopter {
    fn default() -> Self {
        Self {
            force_noise_std: 1.0,
            torque_noise_std: 1.0,
            dt: 0.05,
            start_radius: 10.0,
            crash_radius: 100.0,
        }
    }
}

fn quat_of(x: ColRef<'_, f64>) -> Quat {
    [x[Q0], x[Q0 + 1], x[Q0 + 2], x[Q0 + 3]]
}

/// The §6 error-state δ(x; x̄) ∈ ℝ²¹: x − x̄ on 0..17, the vector part of q̄* ⊗ q on 17..20
/// (q̄ normalised; the product negated first if its scalar part is negative), and δ₂₀ = 1.
pub fn error_state(x: ColRef<'_, f64>, x_ref: ColRef<'_, f64>) -> Col<f64> {
    let mut qe = qmul(conj(normalized(quat_of(x_ref))), quat_of(x));
    if qe[3] < 0.0 {
        qe = [-qe[0], -qe[1], -qe[2], -qe[3]];
    }
    Col::from_fn(21, |i| match i {
        0..Q0 => x[i] - x_ref[i],
        20 => 1.0,
        _ => qe[i - Q0],
    })
}

/// The inverse of [`error_state`] (compose_dx, §6): x̄ + δ on 0..17 and
/// q = (q̄/‖q̄‖) ⊗ (δ₁₇..₂₀, √(1 − ‖δ₁₇..₂₀‖²)); δ₂₀ is ignored. A vector part longer than 1
/// is scaled to unit length (a half-turn).
pub fn compose_state(x_ref: ColRef<'_, f64>, err: ColRef<'_, f64>) -> Col<f64> {
    let mut v = [err[Q0], err[Q0 + 1], err[Q0 + 2]];
    let s = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    let w = if s > 1.0 {
        v = [v[0] / s.sqrt(), v[1] / s.sqrt(), v[2] / s.sqrt()];
        0.0
    } else {
        (1.0 - s).sqrt()
    };
    let q = qmul(normalized(quat_of(x_ref)), [v[0], v[1], v[2], w]);
    Col::from_fn(21, |i| if i < Q0 { x_ref[i] + err[i] } else { q[i - Q0] })
}

impl Helicopter {
    /// Checks ranges.
    ///
    /// # Errors
    /// `(key, reason)` for the first invalid parameter.
    pub fn validate(&self) -> Result<(), Invalid> {
        use crate::check::*;
        non_negative("force_noise_std", self.force_noise_std)?;
        non_negative("torque_noise_std", self.torque_noise_std)?;
        positive("dt", self.dt)?;
        non_negative("start_radius", self.start_radius)?;
        positive("crash_radius", self.crash_radius)?;
        if self.crash_radius <= self.start_radius {
            return Err(Invalid::new(
                "crash_radius".into(),
                format!(
                    "must exceed start_radius = {} (got {})",
                    self.start_radius, self.crash_radius
                ),
            ));
        }
        Ok(())
    }

    /// Hover trim controls u* = (aileron, elevator, rudder, collective) (§6).
    pub fn trim_controls() -> [f64; 4] {
        let phi = Self::trim_roll();
        [
            -TX[0] / TX[2],
            -TY[0] / TY[2],
            -TZ[0] / TZ[2],
            (-MASS * GRAVITY * phi.cos() - FZ[0]) / FZ[2],
        ]
    }

    /// Hover roll φ* = −asin(Fy₀ / (m g)), rad: the roll that cancels the tail-rotor thrust.
    pub fn trim_roll() -> f64 {
        -(FY[0] / (MASS * GRAVITY)).asin()
    }

    /// The hover trim x* at the origin: u_prev = u*, q = q* = (sin(φ*/2), 0, 0, cos(φ*/2)),
    /// everything else 0. With Δu = 0 and no noise it is a fixed point.
    pub fn trim_state(&self) -> Col<f64> {
        self.hover_at([0.0; 3])
    }

    /// The trim state x* moved to position `p` (NED, m).
    pub fn hover_at(&self, p: [f64; 3]) -> Col<f64> {
        let u = Self::trim_controls();
        let half = Self::trim_roll() / 2.0;
        let mut x = Col::zeros(21);
        for i in 0..4 {
            x[i] = u[i];
        }
        for i in 0..3 {
            x[P0 + i] = p[i];
        }
        x[Q0] = half.sin();
        x[Q0 + 3] = half.cos();
        x
    }

    /// One Euler step (§3) from `x` under the increment `du` with the given noise
    /// w = (w_F NED force, N; w_T body torque, N·m). The quaternion is renormalised.
    pub fn step_with_noise(
        &self,
        x: ColRef<'_, f64>,
        du: ColRef<'_, f64>,
        w: [f64; 6],
    ) -> Col<f64> {
        let dt = self.dt;
        let u: [f64; 4] = std::array::from_fn(|i| x[i] + du[i]);
        let v = [x[8], x[9], x[10]];
        let om = [x[14], x[15], x[16]];
        let q = quat_of(x);
        let q_next = normalized(qmul(q, axis_angle([om[0] * dt, om[1] * dt, om[2] * dt])));
        let vb = rotate(conj(q), v);
        let fb = [
            FX * vb[0],
            FY[0] + FY[1] * vb[1],
            FZ[0] + FZ[1] * vb[2] + FZ[2] * u[3],
        ];
        let f = rotate(q, fb);
        let f = [f[0] + w[0], f[1] + w[1], f[2] + MASS * GRAVITY + w[2]];
        let tau = [
            TX[0] + TX[1] * om[0] + TX[2] * u[0] + w[3],
            TY[0] + TY[1] * om[1] + TY[2] * u[1] + w[4],
            TZ[0] + TZ[1] * om[2] + TZ[2] * u[2] + w[5],
        ];
        Col::from_fn(21, |i| match i {
            0..4 => u[i],
            4..8 => du[i - 4],
            8..11 => v[i - 8] + dt * f[i - 8] / MASS,
            11..14 => x[i] + dt * v[i - 11],
            14..17 => om[i - 14] + dt * tau[i - 14] / INERTIA[i - 14],
            _ => q_next[i - Q0],
        })
    }

    /// The hover task of §6–§7: horizon `horizon`, Q = Q_f = dt·diag([`HOVER_WEIGHTS`]),
    /// R = dt·0₄, reference x* at every step, failed or capped roll-outs charged 1e6.
    pub fn hover_task(&self, horizon: usize) -> Task {
        let q: Vec<f64> = HOVER_WEIGHTS.iter().map(|w| self.dt * w).collect();
        Task {
            horizon,
            qf: q.clone(),
            q,
            r: vec![0.0; 4],
            reference: vec![self.trim_state(); horizon + 1],
            cost_cap: 1e6,
        }
    }
}

impl System for Helicopter {
    fn name(&self) -> &'static str {
        "helicopter"
    }
    fn state_dim(&self) -> usize {
        21
    }
    fn control_dim(&self) -> usize {
        4
    }
    fn dt(&self) -> f64 {
        self.dt
    }
    /// x* with p₀ = r·U^{1/3}·d, d uniform on the unit sphere, U ~ 𝒰(0, 1) (§7).
    fn sample_initial_state(&self, rng: &mut TrialRng) -> Col<f64> {
        let d = loop {
            let d: [f64; 3] = std::array::from_fn(|_| StandardNormal.sample(rng));
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if n > 1e-12 {
                break [d[0] / n, d[1] / n, d[2] / n];
            }
        };
        let r = self.start_radius * rng.random::<f64>().cbrt();
        self.hover_at([r * d[0], r * d[1], r * d[2]])
    }
    /// The mean of the initial distribution: the hover trim x* itself.
    fn nominal_initial_state(&self) -> Col<f64> {
        self.trim_state()
    }
    /// With `rng`, draws w_F ~ 𝒩(0, σ_F² I₃) then w_T ~ 𝒩(0, σ_T² I₃) (always six draws).
    fn step(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>, rng: Option<&mut TrialRng>) -> Col<f64> {
        let w = match rng {
            None => [0.0; 6],
            Some(rng) => std::array::from_fn(|i| {
                let z: f64 = StandardNormal.sample(rng);
                z * if i < 3 {
                    self.force_noise_std
                } else {
                    self.torque_noise_std
                }
            }),
        };
        self.step_with_noise(x, u, w)
    }
    /// Δu = 0: keeps the previous absolute controls, so it holds hover only from the trim.
    fn explore_base(&self, x: ColRef<'_, f64>) -> Col<f64> {
        let trim = Self::trim_controls();
        Col::from_fn(4, |i| trim[i] - x[i])
    }
    fn zero_control(&self, _x: ColRef<'_, f64>) -> Col<f64> {
        Col::zeros(4)
    }
    fn state_error(&self, x: ColRef<'_, f64>, x_ref: ColRef<'_, f64>) -> Col<f64> {
        error_state(x, x_ref)
    }
    fn compose(&self, x_ref: ColRef<'_, f64>, err: ColRef<'_, f64>) -> Col<f64> {
        compose_state(x_ref, err)
    }
    fn state_error_constant(&self) -> Option<usize> {
        Some(20)
    }
    fn state_error_fn(&self) -> StateErrorFn {
        Arc::new(error_state)
    }
    /// Any non-finite entry, or ‖p‖ > `crash_radius`.
    fn is_failed(&self, x: ColRef<'_, f64>) -> bool {
        let p2 = x[P0] * x[P0] + x[P0 + 1] * x[P0 + 1] + x[P0 + 2] * x[P0 + 2];
        !x.iter().all(|v| v.is_finite()) || p2 > self.crash_radius * self.crash_radius
    }
    /// Renormalises the quaternion (left as is when its norm is 0 or not finite).
    fn project(&self, x: &mut [f64]) {
        let n = (0..4).map(|i| x[Q0 + i] * x[Q0 + i]).sum::<f64>().sqrt();
        if n.is_finite() && n > 0.0 {
            (0..4).for_each(|i| x[Q0 + i] /= n);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, Purpose};

    fn heli() -> Helicopter {
        Helicopter::default()
    }
    fn zero4() -> Col<f64> {
        Col::zeros(4)
    }
    /// (Δv/dt, Δp) of one noise-free step.
    fn accel(h: &Helicopter, x: &Col<f64>, du: &Col<f64>) -> ([f64; 3], [f64; 3]) {
        let y = h.step(x.as_ref(), du.as_ref(), None);
        (
            std::array::from_fn(|i| (y[8 + i] - x[8 + i]) / h.dt),
            std::array::from_fn(|i| y[P0 + i] - x[P0 + i]),
        )
    }
    fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
        a.iter().zip(b).all(|(a, b)| (a - b).abs() <= tol)
    }

    #[test]
    fn trims_match_the_spec_and_error_state_of_trim_is_the_constant() {
        let u = Helicopter::trim_controls();
        assert!(close(
            &u,
            &[0.0065152, 0.0016287, 0.0093666, 0.4001246],
            1e-6
        ));
        assert!((Helicopter::trim_roll() - 0.0581367).abs() < 1e-6);
        // The source's alternative collective formula agrees.
        let phi = Helicopter::trim_roll();
        let alt = (phi.cos() * FY[0] - phi.sin() * FZ[0]) / (phi.sin() * FZ[2]);
        assert!((alt - u[3]).abs() < 1e-12);
        let xs = heli().trim_state();
        assert!(close(
            &[xs[17], xs[18], xs[19], xs[20]],
            &[0.0290643, 0.0, 0.0, 0.9995775],
            1e-6
        ));
        let d = error_state(xs.as_ref(), xs.as_ref());
        assert!((0..20).all(|i| d[i].abs() < 1e-15) && d[20] == 1.0);
    }

    #[test]
    fn compose_inverts_the_error_state() {
        let h = heli();
        let xb = h.hover_at([1.0, -2.0, 0.5]);
        let mut rng = stream(7, 0, Purpose::Test, 0);
        for _ in 0..20 {
            let mut y = Col::from_fn(21, |i| {
                let z: f64 = StandardNormal.sample(&mut rng);
                xb[i] + 0.3 * z
            });
            h.project(crate::data::values_mut(&mut y));
            let d = h.state_error(y.as_ref(), xb.as_ref());
            let back = h.compose(xb.as_ref(), d.as_ref());
            // q and −q are the same attitude; the error-state picks the sign with w ≥ 0.
            let s = if (0..4).map(|i| back[Q0 + i] * y[Q0 + i]).sum::<f64>() < 0.0 {
                -1.0
            } else {
                1.0
            };
            let err = (0..21)
                .map(|i| (if i >= Q0 { s * back[i] } else { back[i] } - y[i]).abs())
                .fold(0.0, f64::max);
            assert!(err < 1e-12, "compose(δ(y)) - y = {err}");
            assert_eq!(h.state_error_fn()(y.as_ref(), xb.as_ref()), d);
        }
    }

    #[test]
    fn hover_trim_is_a_fixed_point() {
        let h = heli();
        let xs = h.trim_state();
        let y = h.step(xs.as_ref(), zero4().as_ref(), None);
        assert!((&y - &xs).norm_max() <= 1e-12);
        let mut x = xs.clone();
        for _ in 0..2000 {
            x = h.step(x.as_ref(), zero4().as_ref(), None);
        }
        assert!((&x - &xs).norm_max() <= 1e-9);
    }

    #[test]
    fn roll_trim_matters_and_free_fall_accelerates_at_g() {
        let h = heli();
        let level = |ucol: f64| {
            let mut x = h.trim_state();
            x[3] = ucol;
            (x[17], x[20]) = (0.0, 1.0);
            x
        };
        let (a, _) = accel(&h, &level(Helicopter::trim_controls()[3]), &zero4());
        assert!(close(&a, &[0.0, -0.57, 0.016574], 1e-6), "{a:?}");
        let zero_lift = -FZ[0] / FZ[2];
        assert!((zero_lift - 0.044).abs() < 1e-12);
        let (a, _) = accel(&h, &level(zero_lift), &zero4());
        assert!(close(&a, &[0.0, -0.57, 9.81], 1e-12), "{a:?}");
        let du = Col::from_fn(4, |i| {
            if i == 3 {
                zero_lift - Helicopter::trim_controls()[3]
            } else {
                0.0
            }
        });
        assert!((du[3] + 0.3561246).abs() < 1e-6);
        let (a, dp) = accel(&h, &h.trim_state(), &du);
        assert!(close(&a, &[0.0, -0.569037, 9.776881], 1e-6), "{a:?}");
        assert_eq!(dp, [0.0; 3]);
    }

    #[test]
    fn noise_without_control_drifts_tens_of_metres() {
        let h = heli();
        let mut ends: Vec<f64> = (0..20)
            .map(|s| {
                let mut rng = stream(s, 0, Purpose::Test, 1);
                let mut x = h.trim_state();
                for _ in 0..100 {
                    x = h.step(x.as_ref(), zero4().as_ref(), Some(&mut rng));
                }
                (0..3).map(|i| x[P0 + i] * x[P0 + i]).sum::<f64>().sqrt()
            })
            .collect();
        ends.sort_by(f64::total_cmp);
        let median = 0.5 * (ends[9] + ends[10]);
        assert!((15.0..35.0).contains(&median), "median |p| = {median}");
    }

    #[test]
    fn initial_states_are_trim_inside_the_ball_and_fill_it() {
        let h = heli();
        let mut rng = stream(3, 1, Purpose::InitialData, 0);
        let xs = h.trim_state();
        let n = 2000;
        let mut mean_r3 = 0.0;
        for _ in 0..n {
            let x = h.sample_initial_state(&mut rng);
            let r = (0..3).map(|i| x[P0 + i] * x[P0 + i]).sum::<f64>().sqrt();
            assert!(r <= h.start_radius);
            assert!((0..21)
                .filter(|i| !(P0..P0 + 3).contains(i))
                .all(|i| x[i] == xs[i]));
            mean_r3 += (r / h.start_radius).powi(3) / n as f64;
        }
        // Uniform in the ball: (r/R)³ ~ U(0, 1).
        assert!((mean_r3 - 0.5).abs() < 0.03, "mean (r/R)^3 = {mean_r3}");
        assert_eq!(h.nominal_initial_state(), xs);
    }

    #[test]
    fn crash_bound_and_projection() {
        let h = heli();
        assert!(!h.is_failed(h.hover_at([60.0, 0.0, 0.0]).as_ref()));
        assert!(h.is_failed(h.hover_at([60.0, 60.0, 60.0]).as_ref()));
        let mut x = h.trim_state();
        x[9] = f64::NAN;
        assert!(h.is_failed(x.as_ref()));
        let mut x = h.trim_state();
        (0..4).for_each(|i| x[Q0 + i] *= 3.0);
        h.project(crate::data::values_mut(&mut x));
        assert!((&x - &h.trim_state()).norm_max() < 1e-15);
        assert_eq!(h.zero_control(x.as_ref()), zero4());
    }

    #[test]
    fn hover_task_has_the_spec_weights() {
        let h = heli();
        let t = h.hover_task(100);
        assert_eq!((t.horizon, t.reference.len()), (100, 101));
        assert_eq!(t.q[4], 50.0);
        assert_eq!(t.q[11], 0.05);
        assert_eq!((t.q[0], t.q[20]), (0.0, 0.0));
        assert_eq!(t.r, vec![0.0; 4]);
        assert_eq!(t.reference_at(100), &h.trim_state());
    }

    #[test]
    fn defaults_validate_and_each_bad_key_is_named() {
        assert_eq!(heli().validate(), Ok(()));
        let bad = [
            (
                "force_noise_std",
                Helicopter {
                    force_noise_std: -1.0,
                    ..heli()
                },
            ),
            (
                "torque_noise_std",
                Helicopter {
                    torque_noise_std: f64::NAN,
                    ..heli()
                },
            ),
            ("dt", Helicopter { dt: 0.0, ..heli() }),
            (
                "start_radius",
                Helicopter {
                    start_radius: -1.0,
                    ..heli()
                },
            ),
            (
                "crash_radius",
                Helicopter {
                    crash_radius: 0.0,
                    ..heli()
                },
            ),
            (
                "crash_radius",
                Helicopter {
                    crash_radius: 5.0,
                    ..heli()
                },
            ),
        ];
        for (key, h) in bad {
            assert_eq!(h.validate().unwrap_err().field, key);
        }
    }

    #[test]
    fn toml_fills_defaults_and_rejects_unknown_keys() {
        let h: Helicopter = toml::from_str("dt = 0.02").unwrap();
        assert_eq!(h, Helicopter { dt: 0.02, ..heli() });
        assert!(toml::from_str::<Helicopter>("noise = 1.0").is_err());
    }
}
