//! Baxter left arm under joint torque control (Fig. 5, §3.2): 7 revolute joints
//! (left_s0 … left_w2), state s = (q, q̇) (14), control τ (7), task: reach a target joint
//! configuration. As in the paper, Baxter's built-in gravity compensation is suppressed:
//! the commanded torques fight gravity themselves ([`Arm::trim_torque`] is the torque
//! that holds a configuration).
//!
//! The plant is the rigid-body model of [`dynamics`] built from the URDF numbers in
//! [`params`], with the URDF's viscous joint damping. The commanded torque is clipped to
//! the URDF effort limits, then corrupted by actuator noise drawn once per control period
//! (multiplicative and additive, Baxter's "chain of noisy actuators", §4) and held over
//! the period. The state is integrated by classic RK4 with ⌈dt / max_substep⌉ equal
//! sub-steps. RK4 rather than a semi-implicit scheme because it keeps energy to a
//! measured 1e-12 in free motion (tests) and the step is cheap; the sub-step must resolve the fastest
//! damping mode, rate max(d) / λ_min(M) (about 1200 s⁻¹ for the wrist), which `validate`
//! checks at the initial configuration (RK4 is stable up to h λ ≈ 2.79; we ask ≤ 2).
//! Joint position limits are not enforced (no hard stops are simulated).
//!
//! [`Arm::integrate`] is the scalar reference (one state, faer's Cholesky). The simulator
//! itself ([`System::step`], [`System::step_batch`]) advances all the states of a lockstep
//! roll-out batch together on lanes ([`lanes`], [`cholesky`]), with the reference's bits in
//! every lane on every instruction set.

pub mod cholesky;
pub mod dynamics;
pub mod lanes;
pub mod params;
pub mod spatial;

use std::sync::OnceLock;

use faer::{Col, ColRef, Side};
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use self::dynamics::{Chain, Joints, DOF};
use self::params::LEFT_ARM;
use super::plant::System;
use crate::check::Invalid;
use crate::rng::TrialRng;

/// The true kinematic and inertial model of the left arm, built once.
pub fn chain() -> &'static Chain {
    static CHAIN: OnceLock<Chain> = OnceLock::new();
    CHAIN.get_or_init(Chain::baxter_left)
}

/// Arm state (q, q̇).
type State = [f64; 2 * DOF];

/// Baxter left-arm parameters. Per-joint keys list left_s0, s1, e0, e1, w0, w1, w2.
///
#[doc = include_str!("../../keys/system.baxter.md")]
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Arm {
    /// Control period, s.
    pub dt: f64,
    /// Upper bound on the RK4 sub-step, s.
    pub max_substep: f64,
    /// Gravity, m/s², along the torso's −z.
    pub gravity: f64,
    /// Torque bounds per joint, N·m.
    pub torque_limit: Vec<f64>,
    /// Viscous damping per joint, N·m·s/rad.
    pub damping: Vec<f64>,
    /// Std of the multiplicative actuator noise (applied torque × (1 + σ z)).
    pub actuation_noise_rel: f64,
    /// Std of the additive actuator noise per joint, N·m.
    pub actuation_noise_abs: Vec<f64>,
    /// Mean initial joint angles, rad.
    pub initial_q: Vec<f64>,
    /// Std of the initial joint angles, rad.
    pub initial_std: Vec<f64>,
    /// Target joint angles, rad.
    pub target_q: Vec<f64>,
    /// Joint speed beyond which the simulation counts as failed, rad/s.
    pub failure_speed: f64,
}

crate::kind::keys!(Arm, "../../keys/system.baxter.md");

impl Default for Arm {
    fn default() -> Self {
        Self {
            dt: 0.05,
            max_substep: 1e-3,
            gravity: 9.81,
            torque_limit: LEFT_ARM.iter().map(|s| s.effort).collect(),
            damping: LEFT_ARM.iter().map(|s| s.damping).collect(),
            actuation_noise_rel: 0.05,
            actuation_noise_abs: LEFT_ARM.iter().map(|s| 0.01 * s.effort).collect(),
            initial_q: vec![0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0],
            initial_std: vec![0.02; DOF],
            target_q: vec![0.4, -0.3, -0.4, 1.1, 0.3, 0.6, 0.3],
            failure_speed: 20.0,
        }
    }
}

fn joints(v: &[f64]) -> Joints {
    std::array::from_fn(|i| v[i])
}

fn within_limits(key: &str, q: &[f64]) -> Result<(), Invalid> {
    crate::check::finite_vec(key, q, DOF)?;
    for (v, s) in q.iter().zip(LEFT_ARM.iter()) {
        if *v < s.lower || *v > s.upper {
            return Err(Invalid::new(
                key.into(),
                format!("{} = {v} is outside [{}, {}]", s.joint, s.lower, s.upper),
            ));
        }
    }
    Ok(())
}

impl Arm {
    /// Checks ranges; returns the offending key (relative to the section) and why.
    ///
    /// # Errors
    /// `(key, message)` for the first invalid parameter.
    pub fn validate(&self) -> Result<(), Invalid> {
        use crate::check::*;
        positive("dt", self.dt)?;
        positive("max_substep", self.max_substep)?;
        non_negative("gravity", self.gravity)?;
        length("torque_limit", &self.torque_limit, DOF)?;
        self.torque_limit
            .iter()
            .try_for_each(|v| positive("torque_limit", *v))?;
        non_negative_vec("damping", &self.damping, DOF)?;
        non_negative("actuation_noise_rel", self.actuation_noise_rel)?;
        non_negative_vec("actuation_noise_abs", &self.actuation_noise_abs, DOF)?;
        within_limits("initial_q", &self.initial_q)?;
        non_negative_vec("initial_std", &self.initial_std, DOF)?;
        within_limits("target_q", &self.target_q)?;
        positive("failure_speed", self.failure_speed)?;
        if (self.dt / self.max_substep).ceil() > 1e7 {
            return Err(Invalid::new(
                "max_substep".into(),
                "more than 1e7 sub-steps per control period".into(),
            ));
        }
        let rate = self.fastest_damping_rate();
        if self.substep() * rate > 2.0 {
            return Err(Invalid::new(
                "max_substep".into(),
                format!(
                    "sub-step {} s does not resolve the damping rate {rate:.0} 1/s (need h·rate <= 2)",
                    self.substep()
                ),
            ));
        }
        Ok(())
    }

    /// max(damping) / λ_min(M(initial_q)), an upper bound on the fastest damping mode, 1/s.
    pub fn fastest_damping_rate(&self) -> f64 {
        let d = self.damping.iter().cloned().fold(0.0, f64::max);
        let m = chain().mass_matrix(&joints(&self.initial_q));
        match m.self_adjoint_eigenvalues(Side::Lower) {
            Ok(ev) if ev[0] > 0.0 => d / ev[0],
            _ => f64::INFINITY,
        }
    }

    /// The RK4 sub-step actually used, dt / ⌈dt / max_substep⌉, s.
    pub fn substep(&self) -> f64 {
        self.dt / self.substeps() as f64
    }

    fn substeps(&self) -> usize {
        (self.dt / self.max_substep).ceil().max(1.0) as usize
    }

    fn gravity_vector(&self) -> [f64; 3] {
        [0.0, 0.0, -self.gravity]
    }

    /// The trim torque (7) of the configuration in the first 7 entries of `q` (a full
    /// 14-D state works too): the gravity torque of the true model, which holds the arm
    /// at rest there.
    pub fn trim_torque(&self, q: ColRef<'_, f64>) -> Col<f64> {
        let q: Joints = std::array::from_fn(|i| q[i]);
        let g = chain().gravity_torque(&q, self.gravity_vector());
        Col::from_fn(DOF, |i| g[i])
    }

    /// The target state (target_q, 0) (14).
    pub fn target_state(&self) -> Col<f64> {
        Col::from_fn(2 * DOF, |i| if i < DOF { self.target_q[i] } else { 0.0 })
    }

    /// The default task (Eq. 6): reach [`Arm::target_state`] (the target angles at rest),
    /// held as a constant reference; Q weighs each angle error 1 /rad² and each velocity
    /// 0.1 (s/rad)², Q_f = 10 Q, and R = 1e-4 /(N·m)² on the commanded torque. R is on the
    /// whole torque (Eq. 6's uᵀRu): holding the arm against gravity costs effort too.
    pub fn reach_task(&self, horizon: usize) -> crate::task::Task {
        let q: Vec<f64> = (0..2 * DOF)
            .map(|i| if i < DOF { 1.0 } else { 0.1 })
            .collect();
        crate::task::Task {
            horizon,
            qf: q.iter().map(|w| 10.0 * w).collect(),
            q,
            r: vec![1e-4; DOF],
            reference: vec![self.target_state(); horizon + 1],
            cost_cap: 1e6,
        }
    }

    /// ṡ = (q̇, q̈) under the torque `tau`; NaN when the dynamics cannot be evaluated.
    fn derivative(&self, s: &State, tau: &Joints) -> State {
        let q: Joints = std::array::from_fn(|i| s[i]);
        let qd: Joints = std::array::from_fn(|i| s[DOF + i]);
        let damping = joints(&self.damping);
        let qdd = chain()
            .forward_dynamics(&q, &qd, tau, &damping, self.gravity_vector())
            .unwrap_or([f64::NAN; DOF]);
        std::array::from_fn(|i| if i < DOF { qd[i] } else { qdd[i - DOF] })
    }

    /// What the lane kernel ([`lanes::integrate_batch`]) needs of the parameters.
    pub fn plant(&self) -> lanes::Plant<'static> {
        lanes::Plant {
            chain: chain(),
            damping: joints(&self.damping),
            gravity: self.gravity_vector(),
            substeps: self.substeps(),
            dt: self.dt,
        }
    }

    /// The torque applied over a period for the command `u` (7): clipped to the effort
    /// limits, then with the actuator noise drawn from `rng` (z₁, z₂ per joint, in order).
    fn applied_torque(&self, u: &[f64], rng: Option<&mut TrialRng>) -> Joints {
        let mut tau: Joints =
            std::array::from_fn(|i| u[i].clamp(-self.torque_limit[i], self.torque_limit[i]));
        if let Some(rng) = rng {
            for (i, t) in tau.iter_mut().enumerate() {
                let (z1, z2): (f64, f64) = (StandardNormal.sample(rng), StandardNormal.sample(rng));
                *t = *t * (1.0 + self.actuation_noise_rel * z1) + self.actuation_noise_abs[i] * z2;
            }
        }
        tau
    }

    /// Noise-free RK4 integration of one control period under the constant torque `tau`:
    /// the scalar reference, on [`dynamics::Chain::forward_dynamics`] (faer's `llt`). The
    /// simulator runs [`lanes::integrate_batch`], which has its bits.
    pub fn integrate(&self, s: &State, tau: &Joints) -> State {
        let n = self.substeps();
        let h = self.dt / n as f64;
        let add =
            |a: &State, b: &State, k: f64| -> State { std::array::from_fn(|i| a[i] + k * b[i]) };
        let mut s = *s;
        for _ in 0..n {
            let k1 = self.derivative(&s, tau);
            let k2 = self.derivative(&add(&s, &k1, h / 2.0), tau);
            let k3 = self.derivative(&add(&s, &k2, h / 2.0), tau);
            let k4 = self.derivative(&add(&s, &k3, h), tau);
            for i in 0..2 * DOF {
                s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        s
    }
}

impl System for Arm {
    fn name(&self) -> &'static str {
        "baxter"
    }
    fn state_dim(&self) -> usize {
        2 * DOF
    }
    fn control_dim(&self) -> usize {
        DOF
    }
    fn dt(&self) -> f64 {
        self.dt
    }
    fn sample_initial_state(&self, rng: &mut TrialRng) -> Col<f64> {
        Col::from_fn(2 * DOF, |i| {
            if i < DOF {
                let z: f64 = StandardNormal.sample(rng);
                self.initial_q[i] + self.initial_std[i] * z
            } else {
                0.0
            }
        })
    }
    fn nominal_initial_state(&self) -> Col<f64> {
        Col::from_fn(2 * DOF, |i| if i < DOF { self.initial_q[i] } else { 0.0 })
    }
    /// On one lane of [`lanes::integrate_batch`] (the bits of [`Arm::integrate`]).
    fn step(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>, rng: Option<&mut TrialRng>) -> Col<f64> {
        let u: Joints = std::array::from_fn(|i| u[i]);
        let tau = self.applied_torque(&u, rng);
        let mut s: State = std::array::from_fn(|i| x[i]);
        lanes::integrate_batch(crate::simd::isa(), &self.plant(), &mut s, &tau);
        Col::from_fn(2 * DOF, |i| s[i])
    }
    /// Lanes = states: each state's actuator noise drawn from its generator in
    /// [`System::step`]'s order, then every state advanced together on lanes.
    fn step_batch(&self, x: &mut [f64], u: &[f64], mut rngs: Option<&mut [&mut TrialRng]>) {
        let b = x.len() / (2 * DOF);
        let mut tau = Vec::with_capacity(b * DOF);
        for (k, uk) in u.chunks_exact(DOF).take(b).enumerate() {
            let rng = rngs.as_deref_mut().map(|r| &mut *r[k]);
            tau.extend_from_slice(&self.applied_torque(uk, rng));
        }
        lanes::integrate_batch(crate::simd::isa(), &self.plant(), x, &tau);
    }
    fn control_bounds(&self) -> Option<(Col<f64>, Col<f64>)> {
        Some((
            Col::from_fn(DOF, |i| -self.torque_limit[i]),
            Col::from_fn(DOF, |i| self.torque_limit[i]),
        ))
    }
    fn zero_control(&self, _x: ColRef<'_, f64>) -> Col<f64> {
        Col::zeros(DOF)
    }
    /// Random exploration perturbs the torque that holds the observed configuration (the
    /// URDF gravity model, which Baxter's own controller has), so random roll-outs explore
    /// about where they start instead of falling; the `zero` reference stays at zero torque
    /// and the learner still has to learn gravity from the commanded torques.
    fn explore_base(&self, x: ColRef<'_, f64>) -> Col<f64> {
        self.trim_torque(x)
    }
    fn is_failed(&self, x: ColRef<'_, f64>) -> bool {
        !x.iter().all(|v| v.is_finite())
            || x.subrows(DOF, DOF)
                .iter()
                .any(|v| v.abs() > self.failure_speed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn energy(arm: &Arm, s: &State) -> f64 {
        let q: Joints = std::array::from_fn(|i| s[i]);
        let qd: Joints = std::array::from_fn(|i| s[DOF + i]);
        chain().kinetic_energy(&q, &qd) + chain().potential_energy(&q, arm.gravity_vector())
    }

    fn random_state(rng: &mut TrialRng) -> State {
        std::array::from_fn(|i| {
            if i < DOF {
                let s = &LEFT_ARM[i];
                s.lower + (s.upper - s.lower) * rng.random::<f64>()
            } else {
                2.0 * rng.random::<f64>() - 1.0
            }
        })
    }

    #[test]
    fn free_motion_keeps_kinetic_energy() {
        let arm = Arm {
            gravity: 0.0,
            damping: vec![0.0; DOF],
            ..Arm::default()
        };
        let mut rng = TrialRng::seed_from_u64(5);
        let mut worst = 0.0f64;
        for _ in 0..3 {
            let mut s = random_state(&mut rng);
            let e0 = energy(&arm, &s);
            for _ in 0..40 {
                s = arm.integrate(&s, &[0.0; DOF]);
                worst = worst.max((energy(&arm, &s) - e0).abs() / e0);
            }
        }
        // 2 s of free motion at |q̇| ≤ 1 rad/s, h = 1 ms. Measured worst relative drift 1.0e-12.
        assert!(worst < 1e-9, "kinetic energy drift {worst}");
    }

    #[test]
    fn undamped_motion_under_gravity_keeps_total_energy_to_fourth_order() {
        // From rest: falling undamped, the light wrist spins up fast (~80 rad/s in 2 s), so
        // 0.5 s is simulated and the drift is compared between two sub-steps.
        let mut s0 = random_state(&mut TrialRng::seed_from_u64(6));
        s0[DOF..].fill(0.0);
        let drift = |h: f64| {
            let arm = Arm {
                damping: vec![0.0; DOF],
                max_substep: h,
                ..Arm::default()
            };
            let e0 = energy(&arm, &s0);
            let mut s = s0;
            let mut worst = 0.0f64;
            for _ in 0..10 {
                s = arm.integrate(&s, &[0.0; DOF]);
                worst = worst.max((energy(&arm, &s) - e0).abs());
            }
            worst / (19.7 * 9.81) // relative to m g × 1 m, the potential's scale
        };
        let (coarse, fine) = (drift(1e-3), drift(5e-4));
        // Measured 7.7e-9 at h = 1 ms, ratio 16.1 on halving h (RK4: 16).
        assert!(coarse < 5e-8, "energy drift {coarse}");
        assert!(
            (10.0..25.0).contains(&(coarse / fine)),
            "ratio {}",
            coarse / fine
        );
    }

    #[test]
    fn damping_only_removes_energy() {
        let arm = Arm::default();
        let mut s = random_state(&mut TrialRng::seed_from_u64(7));
        let mut e = energy(&arm, &s);
        for _ in 0..20 {
            s = arm.integrate(&s, &[0.0; DOF]);
            let next = energy(&arm, &s);
            assert!(next < e, "{next} >= {e}");
            e = next;
        }
    }

    #[test]
    fn trim_torque_holds_the_arm_and_zero_torque_lets_it_fall() {
        let arm = Arm::default();
        let x = arm.nominal_initial_state();
        let trim = arm.trim_torque(x.subrows(0, DOF));
        let held = arm.step(x.as_ref(), trim.as_ref(), None);
        assert!((&held - &x).norm_max() < 1e-12, "{:?}", &held - &x);
        let fallen = arm.step(x.as_ref(), arm.zero_control(x.as_ref()).as_ref(), None);
        assert!((&fallen - &x).norm_max() > 1e-3);
    }

    #[test]
    fn torques_are_clipped_to_the_effort_limits() {
        let arm = Arm::default();
        let x = arm.nominal_initial_state();
        let big = Col::from_fn(DOF, |i| if i % 2 == 0 { 1e4 } else { -1e4f64 });
        let lim = Col::from_fn(DOF, |i| big[i].signum() * arm.torque_limit[i]);
        assert_eq!(
            arm.step(x.as_ref(), big.as_ref(), None),
            arm.step(x.as_ref(), lim.as_ref(), None)
        );
    }

    #[test]
    fn actuation_noise_is_seeded_and_scales_with_its_std() {
        let arm = Arm::default();
        let x = arm.nominal_initial_state();
        let u = arm.trim_torque(x.subrows(0, DOF));
        let a = arm.step(
            x.as_ref(),
            u.as_ref(),
            Some(&mut TrialRng::seed_from_u64(1)),
        );
        let b = arm.step(
            x.as_ref(),
            u.as_ref(),
            Some(&mut TrialRng::seed_from_u64(1)),
        );
        assert_eq!(a, b);
        let quiet = Arm {
            actuation_noise_rel: 0.0,
            actuation_noise_abs: vec![0.0; DOF],
            ..Arm::default()
        };
        let c = quiet.step(
            x.as_ref(),
            u.as_ref(),
            Some(&mut TrialRng::seed_from_u64(1)),
        );
        assert!((&a - &x).norm_max() > 1e-4 && (&c - &x).norm_max() < 1e-12);
    }

    #[test]
    fn failure_is_flagged_on_speed_and_nan() {
        let arm = Arm::default();
        let mut x = arm.nominal_initial_state();
        assert!(!arm.is_failed(x.as_ref()));
        x[DOF + 3] = 25.0;
        assert!(arm.is_failed(x.as_ref()));
        x[DOF + 3] = f64::NAN;
        assert!(arm.is_failed(x.as_ref()));
    }

    #[test]
    fn parameters_parse_from_toml_and_types_are_send_sync() {
        fn send_sync<T: Send + Sync>() {}
        send_sync::<Arm>();
        let a: Arm = toml::from_str("gravity = 0.0\ndamping = [0, 0, 0, 0, 0, 0, 0.0]").unwrap();
        assert_eq!((a.gravity, a.dt), (0.0, 0.05));
        assert!(toml::from_str::<Arm>("gravity_on = true").is_err());
    }

    #[test]
    fn every_parameter_row_is_validated() {
        assert_eq!(Arm::default().validate(), Ok(()));
        type Bad = fn(&mut Arm);
        let cases: [(&str, Bad); 11] = [
            ("dt", |a| a.dt = -1.0),
            ("max_substep", |a| a.max_substep = 0.01),
            ("gravity", |a| a.gravity = -9.81),
            ("torque_limit", |a| a.torque_limit = vec![1.0; 6]),
            ("damping", |a| a.damping[2] = -0.1),
            ("actuation_noise_rel", |a| a.actuation_noise_rel = f64::NAN),
            ("actuation_noise_abs", |a| a.actuation_noise_abs[0] = -1.0),
            ("initial_q", |a| a.initial_q[3] = -0.5),
            ("initial_std", |a| a.initial_std = vec![0.0; 8]),
            ("target_q", |a| a.target_q[1] = 1.5),
            ("failure_speed", |a| a.failure_speed = 0.0),
        ];
        for (key, bad) in cases {
            let mut a = Arm::default();
            bad(&mut a);
            assert_eq!(
                a.validate().map_err(|e| e.field),
                Err(key.to_string()),
                "{key}"
            );
        }
        // No damping: any sub-step is stable.
        let free = Arm {
            damping: vec![0.0; DOF],
            max_substep: 0.05,
            ..Arm::default()
        };
        assert_eq!(free.validate(), Ok(()));
    }
}
