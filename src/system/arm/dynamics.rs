//! Rigid-body dynamics of a serial chain of revolute joints (the Baxter left arm):
//! recursive Newton–Euler inverse dynamics (RNEA), the composite-rigid-body mass matrix
//! (CRBA) and forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q) − D q̇), with M factored
//! by Cholesky (faer `llt`).
//!
//! Conventions: link i's frame is joint i's frame (URDF: parent link frame → joint origin
//! → rotation by q_i about the joint axis). All recursions work in link coordinates; the
//! base is the fixed `torso` frame, in which gravity is the vector `g` (−9.81 e_z on Baxter).

use faer::prelude::Solve;
use faer::{Mat, Side};

use super::params::{Inertial, HAND, LEFT_ARM, MOUNT};
use super::spatial::{
    add, axis_angle, cross, dot, inertia_matrix, mm, mtv, mv, rpy, scale, Body, M3, V3,
};

/// Degrees of freedom of the chain.
pub const DOF: usize = 7;
/// One value per joint.
pub type Joints = [f64; DOF];

/// A revolute joint: fixed origin (orientation and position in the parent link frame)
/// followed by a rotation about a unit axis of the joint frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Joint {
    /// Orientation of the joint frame at q = 0 in the parent frame.
    pub origin_rot: M3,
    /// Position of the joint origin in the parent frame, m.
    pub origin_pos: V3,
    /// Rotation axis in the joint frame, unit.
    pub axis: V3,
}

impl Joint {
    /// Orientation of the child frame in the parent frame at angle `q`.
    pub fn rotation(&self, q: f64) -> M3 {
        mm(&self.origin_rot, &axis_angle(self.axis, q))
    }
}

/// A serial chain: joint i moves body i, expressed in its own link frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Joints, base to tip.
    pub joints: [Joint; DOF],
    /// Bodies, base to tip, each in its link frame.
    pub bodies: [Body; DOF],
}

fn body_of(l: &Inertial) -> Body {
    Body {
        mass: l.mass,
        com: l.com,
        inertia: inertia_matrix(l.inertia),
    }
}

impl Chain {
    /// The Baxter left arm from [`super::params`]: the torso → mount transform folded into
    /// the first joint's origin and the hand lumped into the wrist link.
    pub fn baxter_left() -> Chain {
        let joints = LEFT_ARM.map(|s| Joint {
            origin_rot: rpy(s.rpy[0], s.rpy[1], s.rpy[2]),
            origin_pos: s.xyz,
            axis: s.axis,
        });
        let mut chain = Chain {
            joints,
            bodies: LEFT_ARM.map(|s| body_of(&s.link)),
        };
        let mount = rpy(MOUNT.rpy[0], MOUNT.rpy[1], MOUNT.rpy[2]);
        let j0 = &mut chain.joints[0];
        j0.origin_pos = add(MOUNT.xyz, mv(&mount, j0.origin_pos));
        j0.origin_rot = mm(&mount, &j0.origin_rot);
        let (hj, hl) = HAND;
        let hand = body_of(&hl).transformed(&rpy(hj.rpy[0], hj.rpy[1], hj.rpy[2]), hj.xyz);
        chain.bodies[DOF - 1] = chain.bodies[DOF - 1].lumped(&hand);
        chain
    }

    /// Joint rotations R_i(q_i) (child in parent) for every joint.
    fn rotations(&self, q: &Joints) -> [M3; DOF] {
        std::array::from_fn(|i| self.joints[i].rotation(q[i]))
    }

    /// Orientation and origin of every link frame in the base frame (forward kinematics).
    pub fn link_frames(&self, q: &Joints) -> [(M3, V3); DOF] {
        let rots = self.rotations(q);
        let mut out = [(rots[0], self.joints[0].origin_pos); DOF];
        for i in 1..DOF {
            let (rp, pp) = out[i - 1];
            out[i] = (
                mm(&rp, &rots[i]),
                add(pp, mv(&rp, self.joints[i].origin_pos)),
            );
        }
        out
    }

    /// Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + g(q) by RNEA, with gravity `g` in the
    /// base frame (no damping). Gravity enters as an upward base acceleration −g.
    pub fn inverse_dynamics(&self, q: &Joints, qd: &Joints, qdd: &Joints, g: V3) -> Joints {
        let rots = self.rotations(q);
        let mut force = [[0.0; 3]; DOF];
        let mut moment = [[0.0; 3]; DOF];
        // Outward pass: velocities and accelerations in link coordinates.
        let (mut w, mut dw, mut a) = ([0.0; 3], [0.0; 3], scale(-1.0, g));
        for i in 0..DOF {
            let (r, p, z) = (&rots[i], self.joints[i].origin_pos, self.joints[i].axis);
            // Linear acceleration of the new origin, from the parent's motion.
            let a_origin = mtv(r, add(a, add(cross(dw, p), cross(w, cross(w, p)))));
            let w_in = mtv(r, w);
            w = add(w_in, scale(qd[i], z));
            dw = add(
                add(mtv(r, dw), scale(qdd[i], z)),
                cross(w_in, scale(qd[i], z)),
            );
            a = a_origin;
            let b = &self.bodies[i];
            let a_com = add(a, add(cross(dw, b.com), cross(w, cross(w, b.com))));
            force[i] = scale(b.mass, a_com);
            moment[i] = add(mv(&b.inertia, dw), cross(w, mv(&b.inertia, w)));
        }
        // Inward pass: the force and moment each joint transmits, projected on its axis.
        let mut tau = [0.0; DOF];
        let (mut f, mut n) = ([0.0; 3], [0.0; 3]);
        for i in (0..DOF).rev() {
            let (f_child, n_child) = if i + 1 < DOF {
                let r = &rots[i + 1];
                let fc = mv(r, f);
                (fc, add(mv(r, n), cross(self.joints[i + 1].origin_pos, fc)))
            } else {
                ([0.0; 3], [0.0; 3])
            };
            let b = &self.bodies[i];
            f = add(force[i], f_child);
            n = add(add(moment[i], n_child), cross(b.com, force[i]));
            tau[i] = dot(self.joints[i].axis, n);
        }
        tau
    }

    /// Gravity torques g(q) = RNEA(q, 0, 0): the torque that holds the arm still.
    pub fn gravity_torque(&self, q: &Joints, g: V3) -> Joints {
        self.inverse_dynamics(q, &[0.0; DOF], &[0.0; DOF], g)
    }

    /// Joint-space mass matrix M(q) (DOF × DOF, symmetric positive definite) by the
    /// composite-rigid-body algorithm: M_ij = a_jᵀ (moment that accelerating the subtree of
    /// joint i by a unit q̈_i needs, carried back to joint j), j ≤ i.
    pub fn mass_matrix(&self, q: &Joints) -> Mat<f64> {
        let rots = self.rotations(q);
        // Composite bodies of each subtree, in that subtree root's link frame.
        let mut comp = self.bodies;
        for i in (0..DOF - 1).rev() {
            let child = comp[i + 1].transformed(&rots[i + 1], self.joints[i + 1].origin_pos);
            comp[i] = self.bodies[i].lumped(&child);
        }
        let mut m = Mat::<f64>::zeros(DOF, DOF);
        for i in 0..DOF {
            let (c, z) = (&comp[i], self.joints[i].axis);
            // Spatial force of the composite body under a unit angular acceleration about z
            // through the origin (no velocity terms), as (force, moment about the origin).
            let mut f = scale(c.mass, cross(z, c.com));
            let mut n = add(mv(&c.inertia, z), cross(c.com, f));
            m[(i, i)] = dot(z, n);
            for j in (0..i).rev() {
                let r = &rots[j + 1];
                f = mv(r, f);
                n = add(mv(r, n), cross(self.joints[j + 1].origin_pos, f));
                let v = dot(self.joints[j].axis, n);
                m[(i, j)] = v;
                m[(j, i)] = v;
            }
        }
        m
    }

    /// Forward dynamics q̈ = M⁻¹ (τ − C q̇ − g − D q̇), with D = diag(`damping`). Returns
    /// `None` when M cannot be factored (non-finite input).
    pub fn forward_dynamics(
        &self,
        q: &Joints,
        qd: &Joints,
        tau: &Joints,
        damping: &Joints,
        g: V3,
    ) -> Option<Joints> {
        let bias = self.inverse_dynamics(q, qd, &[0.0; DOF], g);
        let rhs = Mat::<f64>::from_fn(DOF, 1, |i, _| tau[i] - bias[i] - damping[i] * qd[i]);
        let llt = self.mass_matrix(q).llt(Side::Lower).ok()?;
        let qdd = llt.solve(rhs);
        let out: Joints = std::array::from_fn(|i| qdd[(i, 0)]);
        out.iter().all(|v| v.is_finite()).then_some(out)
    }

    /// Kinetic energy Σ ½ (m |v_c|² + ωᵀ I ω), from the link velocities (not from M).
    pub fn kinetic_energy(&self, q: &Joints, qd: &Joints) -> f64 {
        let rots = self.rotations(q);
        let (mut w, mut v) = ([0.0; 3], [0.0; 3]);
        let mut e = 0.0;
        for i in 0..DOF {
            let (r, p, z) = (&rots[i], self.joints[i].origin_pos, self.joints[i].axis);
            v = mtv(r, add(v, cross(w, p)));
            w = add(mtv(r, w), scale(qd[i], z));
            let b = &self.bodies[i];
            let vc = add(v, cross(w, b.com));
            e += 0.5 * (b.mass * dot(vc, vc) + dot(w, mv(&b.inertia, w)));
        }
        e
    }

    /// Potential energy −Σ m_i gᵀ c_i(q), centres of mass in the base frame.
    pub fn potential_energy(&self, q: &Joints, g: V3) -> f64 {
        let frames = self.link_frames(q);
        let mut e = 0.0;
        for (b, (r, p)) in self.bodies.iter().zip(frames.iter()) {
            e -= b.mass * dot(g, add(*p, mv(r, b.com)));
        }
        e
    }

    /// Total mass of the chain's bodies, kg.
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    const G: V3 = [0.0, 0.0, -9.81];

    fn random_joints(rng: &mut ChaCha8Rng, scale: f64) -> Joints {
        std::array::from_fn(|_| scale * (2.0 * rng.random::<f64>() - 1.0))
    }

    /// Configurations inside the URDF joint limits.
    fn random_configuration(rng: &mut ChaCha8Rng) -> Joints {
        std::array::from_fn(|i| {
            let s = &LEFT_ARM[i];
            s.lower + (s.upper - s.lower) * rng.random::<f64>()
        })
    }

    #[test]
    fn static_rnea_equals_the_gradient_of_the_potential_energy() {
        let chain = Chain::baxter_left();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut worst = 0.0f64;
        for _ in 0..20 {
            let q = random_configuration(&mut rng);
            let tau = chain.gravity_torque(&q, G);
            for i in 0..DOF {
                let h = 1e-6;
                let (mut qp, mut qm) = (q, q);
                qp[i] += h;
                qm[i] -= h;
                let fd =
                    (chain.potential_energy(&qp, G) - chain.potential_energy(&qm, G)) / (2.0 * h);
                worst = worst.max((fd - tau[i]).abs());
            }
        }
        // Central differences of a ~100 J potential with h = 1e-6: round-off ~eps·V/h ≈ 2e-8.
        // Measured worst |error| 1.9e-8 N·m over 20 configurations.
        assert!(worst < 2e-7, "gravity torque vs dV/dq: {worst}");
    }

    #[test]
    fn forward_then_inverse_dynamics_returns_the_applied_torques() {
        let chain = Chain::baxter_left();
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let damping = [0.7; DOF];
        let mut worst = 0.0f64;
        for _ in 0..50 {
            let q = random_configuration(&mut rng);
            let qd = random_joints(&mut rng, 2.0);
            let tau = random_joints(&mut rng, 20.0);
            let qdd = chain.forward_dynamics(&q, &qd, &tau, &damping, G).unwrap();
            let back = chain.inverse_dynamics(&q, &qd, &qdd, G);
            for i in 0..DOF {
                worst = worst.max((back[i] + damping[i] * qd[i] - tau[i]).abs());
            }
        }
        // Measured worst 1.2e-13 N·m.
        assert!(worst < 1e-9, "round trip error {worst}");
    }

    #[test]
    fn mass_matrix_is_spd_and_matches_unit_acceleration_columns_of_rnea() {
        let chain = Chain::baxter_left();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut worst = 0.0f64;
        for _ in 0..50 {
            let q = random_joints(&mut rng, std::f64::consts::PI);
            let m = chain.mass_matrix(&q);
            for j in 0..DOF {
                let mut e = [0.0; DOF];
                e[j] = 1.0;
                let col = chain.inverse_dynamics(&q, &[0.0; DOF], &e, [0.0; 3]);
                for i in 0..DOF {
                    worst = worst.max((m[(i, j)] - col[i]).abs());
                    // RNEA columns are not symmetrised: symmetry is a real check here.
                    assert!((col[i] - m[(j, i)]).abs() < 1e-12);
                }
            }
            assert!(m.llt(Side::Lower).is_ok(), "mass matrix not SPD at {q:?}");
            let ev = m.self_adjoint_eigenvalues(Side::Lower).unwrap();
            assert!(ev[0] > 1e-5, "smallest eigenvalue {}", ev[0]);
        }
        // Measured worst 1.8e-15.
        assert!(worst < 1e-12, "CRBA vs RNEA {worst}");
    }

    #[test]
    fn kinetic_energy_from_link_velocities_is_half_qd_m_qd() {
        let chain = Chain::baxter_left();
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        for _ in 0..20 {
            let q = random_configuration(&mut rng);
            let qd = random_joints(&mut rng, 1.5);
            let m = chain.mass_matrix(&q);
            let mut quad = 0.0;
            for i in 0..DOF {
                for j in 0..DOF {
                    quad += 0.5 * qd[i] * m[(i, j)] * qd[j];
                }
            }
            let ke = chain.kinetic_energy(&q, &qd);
            assert!((ke - quad).abs() < 1e-12 * (1.0 + ke), "{ke} vs {quad}");
        }
    }

    // Reference numbers printed by `python3 scripts/baxter_reference.py
    // tests/fixtures/baxter/baxter.urdf`, which walks the URDF tree itself (every fixed joint
    // included, nothing folded) at q = 0 with its own rpy code:
    //   total arm mass (placeholders dropped) = 19.7108200000  (all 17 links: 19.71172)
    //   left_s0 origin in torso = [0.06402723984846331, 0.2590273845077734, 0.129626]
    //   left_w2 origin in torso = [0.717169967457875, 0.9121725112572979, 0.32097600000261045]
    //   |s0 - w2| at q = 0      = 0.943296772880
    //   arm COM in torso at q = 0 = [0.2960407303265138, 0.4903882338504522, 0.35283993322127705]
    #[test]
    fn derived_quantities_match_an_independent_walk_of_the_urdf() {
        let chain = Chain::baxter_left();
        assert!((chain.total_mass() - 19.71082).abs() < 1e-12);
        let frames = chain.link_frames(&[0.0; DOF]);
        let s0 = frames[0].1;
        let w2 = frames[DOF - 1].1;
        let want_s0 = [0.06402723984846331, 0.2590273845077734, 0.129626];
        let want_w2 = [0.717169967457875, 0.9121725112572979, 0.32097600000261045];
        for k in 0..3 {
            assert!((s0[k] - want_s0[k]).abs() < 1e-12);
            assert!((w2[k] - want_w2[k]).abs() < 1e-12);
        }
        let d = super::super::spatial::sub(w2, s0);
        assert!((dot(d, d).sqrt() - 0.943296772880).abs() < 1e-11);
        // Whole-arm centre of mass: the potential energy for unit g along −z is M z_com,
        // and for g along −x and −y gives the other coordinates.
        let want_com = [0.2960407303265138, 0.4903882338504522, 0.35283993322127705];
        for (k, want) in want_com.iter().enumerate() {
            let mut g = [0.0; 3];
            g[k] = -1.0;
            let com = chain.potential_energy(&[0.0; DOF], g) / chain.total_mass();
            assert!((com - want).abs() < 1e-12, "com[{k}] {com} vs {want}");
        }
    }
}
