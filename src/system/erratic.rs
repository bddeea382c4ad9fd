//! Videre Erratic differential-drive base (Fig. 4, §3.2): pose (x, y, θ) in the start
//! frame, velocity commands u = (v, ω), 10 Hz. The paper drove the real robot; this
//! simulator adds the effects a kinematic (unicycle) model leaves out, each a key and
//! each switchable off:
//!
//! - first-order tracking of the commanded velocities (time constants τ_v, τ_ω),
//! - acceleration and velocity limits of the drive,
//! - wheel slip: each wheel's ground speed is its commanded speed times (1 + σ z), so the
//!   pose noise grows with speed (and driving straight drifts in heading),
//! - small additive pose noise each step.
//!
//! The actual velocities (v_a, ω_a) are the drive's internal state. [`System::step`] holds
//! no state, so the simulator state is s = (x, y, θ, v_a, ω_a) (`state_dim` 5), while the
//! learner, the cost and the controller see the paper's (x, y, θ) (`observed_dim` 3, see
//! [`super`]'s "Simulator state and observation"): to them the lag is unmodelled, as on the
//! robot. θ is not wrapped in the state, which keeps the learned map smooth; the cost's
//! [`System::state_error`] wraps the heading error.
//!
//! Each control period is split into `substeps` equal sub-steps. In each, the actual
//! velocities move toward the clipped command (exact exponential step, then the
//! acceleration clamp, then the speed clamp), and the pose follows the exact circular arc
//! of the sub-step's mean velocities. With every effect off the velocities equal the
//! command for the whole period and the sub-step arcs compose into the exact unicycle
//! motion.

use faer::{Col, ColRef};
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use super::plant::System;
use crate::check::Invalid;
use crate::planar::{unicycle_arc, wrap_angle};
use crate::rng::TrialRng;

/// Erratic base parameters. Two-entry keys are (forward, turning).
///
#[doc = include_str!("../keys/system.erratic.md")]
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Erratic {
    /// Control period, s.
    pub dt: f64,
    /// Sub-steps per control period.
    pub substeps: usize,
    /// Command bounds (|v| m/s, |ω| rad/s).
    pub command_limit: Vec<f64>,
    /// Velocity tracking time constants (v, ω), s; 0 tracks instantly.
    pub time_constant: Vec<f64>,
    /// Acceleration limits (v̇, ω̇); `inf` for none.
    pub accel_limit: Vec<f64>,
    /// Speed limits of the drive (v, ω); `inf` for none.
    pub speed_limit: Vec<f64>,
    /// Wheel separation, m.
    pub track_width: f64,
    /// Relative std of each wheel's ground speed, drawn once per control period.
    pub slip_std: f64,
    /// Std of the additive pose noise (x, y, θ) per step.
    pub pose_noise_std: Vec<f64>,
    /// Goal position (x, y) in the robot's start frame, m.
    pub goal: Vec<f64>,
    /// Std of the Gaussian initial pose about the origin.
    pub initial_std: Vec<f64>,
}

crate::kind::keys!(Erratic, "../keys/system.erratic.md");

impl Default for Erratic {
    fn default() -> Self {
        Self {
            dt: 0.1,
            substeps: 10,
            command_limit: vec![0.5, 1.0],
            time_constant: vec![0.25, 0.2],
            accel_limit: vec![1.0, 3.0],
            speed_limit: vec![0.45, 0.9],
            track_width: 0.38,
            slip_std: 0.05,
            pose_noise_std: vec![0.002, 0.002, 0.005],
            goal: vec![1.5, 1.0],
            initial_std: vec![0.005, 0.005, 0.01],
        }
    }
}

/// `v` > 0, where +∞ is allowed (it switches the limit off).
fn positive_or_inf(key: &str, v: &[f64], n: usize) -> Result<(), Invalid> {
    crate::check::length(key, v, n)?;
    match v.iter().find(|x| x.is_nan() || **x <= 0.0) {
        Some(x) => Err(Invalid::new(
            key.into(),
            format!("must be > 0 or inf (got {x})"),
        )),
        None => Ok(()),
    }
}

impl Erratic {
    /// Checks ranges; returns the offending key (relative to the section) and why.
    ///
    /// # Errors
    /// `(key, message)` for the first invalid parameter.
    pub fn validate(&self) -> Result<(), Invalid> {
        use crate::check::*;
        positive("dt", self.dt)?;
        if !(1..=10_000).contains(&self.substeps) {
            return Err(Invalid::new(
                "substeps".into(),
                format!("must be in 1..=10000 (got {})", self.substeps),
            ));
        }
        length("command_limit", &self.command_limit, 2)?;
        self.command_limit
            .iter()
            .try_for_each(|v| positive("command_limit", *v))?;
        non_negative_vec("time_constant", &self.time_constant, 2)?;
        positive_or_inf("accel_limit", &self.accel_limit, 2)?;
        positive_or_inf("speed_limit", &self.speed_limit, 2)?;
        positive("track_width", self.track_width)?;
        non_negative("slip_std", self.slip_std)?;
        non_negative_vec("pose_noise_std", &self.pose_noise_std, 3)?;
        finite_vec("goal", &self.goal, 2)?;
        non_negative_vec("initial_std", &self.initial_std, 3)?;
        Ok(())
    }

    /// The goal as an observation (x, y, θ): the goal position and the heading of the
    /// straight line to it from the start.
    pub fn goal_state(&self) -> Col<f64> {
        let (gx, gy) = (self.goal[0], self.goal[1]);
        Col::from_fn(3, |i| [gx, gy, gy.atan2(gx)][i])
    }

    /// The default task (Eq. 6): the cost is quadratic in the distance to the goal position
    /// at every step, Q = diag(1, 1, 0) (the heading is free), plus control effort
    /// R = diag(0.1, 0.1) on (v, ω), and Q_f = diag(10, 10, 0) on the final position; the
    /// reference is [`Erratic::goal_state`] throughout. The open-loop plan never sees these
    /// weights: they only score it.
    pub fn goal_task(&self, horizon: usize) -> crate::task::Task {
        crate::task::Task {
            horizon,
            q: vec![1.0, 1.0, 0.0],
            r: vec![0.1, 0.1],
            qf: vec![10.0, 10.0, 0.0],
            reference: vec![self.goal_state(); horizon + 1],
            cost_cap: 1e6,
        }
    }

    /// One sub-step of velocity tracking for coordinate `k` (0 = v, 1 = ω): from `actual`
    /// toward `command` over `h` seconds, then the acceleration and speed clamps.
    fn track(&self, k: usize, actual: f64, command: f64, h: f64) -> f64 {
        let tau = self.time_constant[k];
        let wanted = if tau > 0.0 {
            (command - actual) * (1.0 - (-h / tau).exp())
        } else {
            command - actual
        };
        let max_dv = self.accel_limit[k] * h;
        let lim = self.speed_limit[k];
        (actual + wanted.clamp(-max_dv, max_dv)).clamp(-lim, lim)
    }

    /// Ground velocities (v, ω) when the wheels' speeds are scaled by (1 + slip_l) and
    /// (1 + slip_r).
    fn slipped(&self, v: f64, w: f64, slip: [f64; 2]) -> (f64, f64) {
        let b = self.track_width;
        let left = (v - 0.5 * w * b) * (1.0 + slip[0]);
        let right = (v + 0.5 * w * b) * (1.0 + slip[1]);
        (0.5 * (left + right), (right - left) / b)
    }
}

impl System for Erratic {
    fn name(&self) -> &'static str {
        "erratic"
    }
    fn state_dim(&self) -> usize {
        5
    }
    fn control_dim(&self) -> usize {
        2
    }
    fn dt(&self) -> f64 {
        self.dt
    }
    fn observed_dim(&self) -> usize {
        3
    }
    fn observe(&self, x: ColRef<'_, f64>) -> Col<f64> {
        x.subrows(0, 3).to_owned()
    }
    fn sample_initial_state(&self, rng: &mut TrialRng) -> Col<f64> {
        Col::from_fn(5, |i| {
            if i < 3 {
                let z: f64 = StandardNormal.sample(rng);
                self.initial_std[i] * z
            } else {
                0.0
            }
        })
    }
    fn nominal_initial_state(&self) -> Col<f64> {
        Col::zeros(5)
    }
    fn step(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>, rng: Option<&mut TrialRng>) -> Col<f64> {
        let cmd = [
            u[0].clamp(-self.command_limit[0], self.command_limit[0]),
            u[1].clamp(-self.command_limit[1], self.command_limit[1]),
        ];
        let mut rng = rng;
        let mut slip = [0.0; 2];
        if let Some(r) = rng.as_deref_mut() {
            if self.slip_std > 0.0 {
                for s in &mut slip {
                    let z: f64 = StandardNormal.sample(r);
                    *s = self.slip_std * z;
                }
            }
        }
        let h = self.dt / self.substeps as f64;
        let mut pose = [x[0], x[1], x[2]];
        let mut vel = [x[3], x[4]];
        for _ in 0..self.substeps {
            let new: [f64; 2] = std::array::from_fn(|k| self.track(k, vel[k], cmd[k], h));
            // With a lag the velocity moves during the sub-step: use its mean; an instant
            // drive holds the new value for the whole sub-step.
            let mid: [f64; 2] = std::array::from_fn(|k| {
                if self.time_constant[k] > 0.0 {
                    0.5 * (vel[k] + new[k])
                } else {
                    new[k]
                }
            });
            let (v, w) = self.slipped(mid[0], mid[1], slip);
            pose = unicycle_arc(pose, v, w, h);
            vel = new;
        }
        if let Some(r) = rng {
            for (p, sd) in pose.iter_mut().zip(&self.pose_noise_std) {
                let z: f64 = StandardNormal.sample(r);
                *p += sd * z;
            }
        }
        Col::from_fn(5, |i| if i < 3 { pose[i] } else { vel[i - 3] })
    }
    fn control_bounds(&self) -> Option<(Col<f64>, Col<f64>)> {
        Some((
            Col::from_fn(2, |i| -self.command_limit[i]),
            Col::from_fn(2, |i| self.command_limit[i]),
        ))
    }
    fn zero_control(&self, _x: ColRef<'_, f64>) -> Col<f64> {
        Col::zeros(2)
    }
    fn state_error(&self, x: ColRef<'_, f64>, x_ref: ColRef<'_, f64>) -> Col<f64> {
        Col::from_fn(x.nrows(), |i| {
            let d = x[i] - x_ref[i];
            if i == 2 {
                wrap_angle(d)
            } else {
                d
            }
        })
    }
    fn is_failed(&self, x: ColRef<'_, f64>) -> bool {
        !x.iter().all(|v| v.is_finite()) || x[0].abs() > 1e3 || x[1].abs() > 1e3
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Every unmodelled effect off.
    fn ideal() -> Erratic {
        Erratic {
            time_constant: vec![0.0, 0.0],
            accel_limit: vec![f64::INFINITY; 2],
            speed_limit: vec![f64::INFINITY; 2],
            slip_std: 0.0,
            pose_noise_std: vec![0.0; 3],
            ..Erratic::default()
        }
    }

    fn col(v: &[f64]) -> Col<f64> {
        Col::from_fn(v.len(), |i| v[i])
    }

    #[test]
    fn ideal_drive_follows_the_closed_form_unicycle() {
        let e = ideal();
        let (x0, y0, th0) = (0.3, -0.2, 0.7);
        for &(v, w) in &[(0.4, 0.0), (0.4, 0.8), (-0.3, -0.5), (0.0, 1.0)] {
            let mut s = col(&[x0, y0, th0, 0.0, 0.0]);
            let steps = 7;
            for _ in 0..steps {
                s = e.step(s.as_ref(), col(&[v, w]).as_ref(), None);
            }
            let t = steps as f64 * e.dt;
            let (x, y) = if w == 0.0 {
                (x0 + v * t * th0.cos(), y0 + v * t * th0.sin())
            } else {
                (
                    x0 + v / w * ((th0 + w * t).sin() - th0.sin()),
                    y0 - v / w * ((th0 + w * t).cos() - th0.cos()),
                )
            };
            // 70 composed sub-step arcs; measured error ≤ 1.6e-15.
            assert!(
                (s[0] - x).abs() < 1e-13 && (s[1] - y).abs() < 1e-13,
                "{v} {w}"
            );
            assert!((s[2] - (th0 + w * t)).abs() < 1e-13);
            assert_eq!((s[3], s[4]), (v, w));
        }
    }

    #[test]
    fn observation_is_the_pose_and_the_velocities_are_hidden() {
        let e = Erratic::default();
        let s = col(&[1.0, 2.0, 3.0, 0.4, 0.5]);
        assert_eq!(e.observe(s.as_ref()), col(&[1.0, 2.0, 3.0]));
        assert_eq!(
            (e.state_dim(), e.observed_dim(), e.control_dim()),
            (5, 3, 2)
        );
        assert_eq!(e.nominal_initial_state(), Col::<f64>::zeros(5));
    }

    #[test]
    fn lag_reaches_the_command_exponentially() {
        let e = Erratic {
            time_constant: vec![0.25, 0.2],
            ..ideal()
        };
        let mut s = Col::<f64>::zeros(5);
        for _ in 0..3 {
            s = e.step(s.as_ref(), col(&[0.4, 0.6]).as_ref(), None);
        }
        let t = 3.0 * e.dt;
        assert!((s[3] - 0.4 * (1.0 - (-t / 0.25).exp())).abs() < 1e-12);
        assert!((s[4] - 0.6 * (1.0 - (-t / 0.2).exp())).abs() < 1e-12);
        // The lagging robot falls short of the ideal one.
        let mut r = Col::<f64>::zeros(5);
        for _ in 0..3 {
            r = ideal().step(r.as_ref(), col(&[0.4, 0.6]).as_ref(), None);
        }
        assert!(s[0] < r[0]);
    }

    #[test]
    fn accel_speed_and_command_limits_hold() {
        let e = Erratic {
            accel_limit: vec![1.0, 3.0],
            speed_limit: vec![0.45, 0.9],
            ..ideal()
        };
        let s = e.step(
            Col::<f64>::zeros(5).as_ref(),
            col(&[0.5, 1.0]).as_ref(),
            None,
        );
        assert!((s[3] - 0.1).abs() < 1e-12 && (s[4] - 0.3).abs() < 1e-12);
        let mut s = s;
        for _ in 0..20 {
            s = e.step(s.as_ref(), col(&[5.0, -5.0]).as_ref(), None);
        }
        assert_eq!((s[3], s[4]), (0.45, -0.9));
        let unlimited = ideal().step(
            Col::<f64>::zeros(5).as_ref(),
            col(&[5.0, 0.0]).as_ref(),
            None,
        );
        assert_eq!(unlimited[3], 0.5);
    }

    #[test]
    fn slip_noise_grows_with_speed() {
        let e = Erratic {
            pose_noise_std: vec![0.0; 3],
            ..ideal()
        };
        let e = Erratic {
            slip_std: 0.05,
            ..e
        };
        let spread = |v: f64| {
            let mut rng = TrialRng::seed_from_u64(9);
            let n = 2000;
            let hs: Vec<f64> = (0..n)
                .map(|_| {
                    let s = col(&[0.0, 0.0, 0.0, v, 0.0]);
                    e.step(s.as_ref(), col(&[v, 0.0]).as_ref(), Some(&mut rng))[2]
                })
                .collect();
            let m = hs.iter().sum::<f64>() / n as f64;
            (hs.iter().map(|h| (h - m) * (h - m)).sum::<f64>() / n as f64).sqrt()
        };
        // Heading drift std = σ v dt √2 / b for straight driving.
        let (slow, fast) = (spread(0.1), spread(0.4));
        let want = 0.05 * 0.4 * 0.1 * 2f64.sqrt() / 0.38;
        assert!((fast / want - 1.0).abs() < 0.1, "{fast} vs {want}");
        assert!((fast / slow - 4.0).abs() < 1e-9, "{fast} / {slow}");
        assert_eq!(spread(0.0), 0.0);
    }

    #[test]
    fn heading_error_is_wrapped_and_goal_faces_the_goal() {
        let e = Erratic::default();
        let d = e.state_error(
            col(&[0.0, 0.0, 3.0]).as_ref(),
            col(&[0.0, 0.0, -3.0]).as_ref(),
        );
        assert!((d[2] - (6.0 - std::f64::consts::TAU)).abs() < 1e-12);
        let g = e.goal_state();
        assert!((g[2] - 1.0f64.atan2(1.5)).abs() < 1e-15);
    }

    #[test]
    fn same_seed_gives_the_same_noisy_step() {
        let e = Erratic::default();
        let s = col(&[0.0, 0.0, 0.0, 0.2, 0.1]);
        let u = col(&[0.4, 0.3]);
        let a = e.step(
            s.as_ref(),
            u.as_ref(),
            Some(&mut TrialRng::seed_from_u64(3)),
        );
        let b = e.step(
            s.as_ref(),
            u.as_ref(),
            Some(&mut TrialRng::seed_from_u64(3)),
        );
        assert_eq!(a, b);
        assert_ne!(a, e.step(s.as_ref(), u.as_ref(), None));
    }

    #[test]
    fn every_parameter_row_is_validated() {
        assert_eq!(Erratic::default().validate(), Ok(()));
        assert_eq!(ideal().validate(), Ok(()));
        type Bad = fn(&mut Erratic);
        let cases: [(&str, Bad); 11] = [
            ("dt", |e| e.dt = 0.0),
            ("substeps", |e| e.substeps = 0),
            ("command_limit", |e| e.command_limit = vec![0.5, -1.0]),
            ("time_constant", |e| e.time_constant = vec![-0.1, 0.1]),
            ("accel_limit", |e| e.accel_limit = vec![0.0, 1.0]),
            ("speed_limit", |e| e.speed_limit = vec![f64::NAN, 1.0]),
            ("track_width", |e| e.track_width = 0.0),
            ("slip_std", |e| e.slip_std = -0.1),
            ("pose_noise_std", |e| e.pose_noise_std = vec![0.0; 2]),
            ("goal", |e| e.goal = vec![f64::INFINITY, 0.0]),
            ("initial_std", |e| e.initial_std = vec![-1.0, 0.0, 0.0]),
        ];
        for (key, bad) in cases {
            let mut e = Erratic::default();
            bad(&mut e);
            assert_eq!(e.validate().map_err(|e| e.field), Err(key.to_string()));
        }
    }

    #[test]
    fn toml_keys_parse_including_inf() {
        fn send_sync<T: Send + Sync>() {}
        send_sync::<Erratic>();
        let e: Erratic = toml::from_str("accel_limit = [inf, inf]\nslip_std = 0.0").unwrap();
        assert!(e.accel_limit[0].is_infinite() && e.validate().is_ok());
        assert!(toml::from_str::<Erratic>("slip = 0.0").is_err());
    }
}
