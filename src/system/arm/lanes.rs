//! The arm's control period on lanes: lanes = states of a lockstep roll-out batch
//! ([`crate::simd`]), each advanced by RK4 over the forward dynamics of [`super::dynamics`]
//! — RNEA for the bias torques C q̇ + g, CRBA for M(q), and the Cholesky solve of
//! [`super::cholesky`] — with exactly the floating-point operations of the scalar reference
//! ([`super::Arm::integrate`] on [`Chain::forward_dynamics`]), in the same order and
//! without fusion where it has none. Every lane therefore has the bits of one scalar step,
//! whatever the vector width.
//!
//! Two things differ from the reference, neither in the result: the joint rotations are
//! computed once per dynamics evaluation and shared by RNEA and CRBA (the reference builds
//! them twice, identically), and sin and cos come from the standard library lane by lane
//! (the polynomial of [`crate::simd::trig`] is within an ulp of libm, not bit-equal to it;
//! they are a small share of the cost).

use super::cholesky;
use super::dynamics::{Chain, Joints, DOF};
use super::spatial::{self, Body, M3, V3};
use crate::simd::lanes::Lanes;

type L3<V> = [V; 3];
type LM3<V> = [[V; 3]; 3];

/// What one control period needs besides the state and torque.
pub struct Plant<'a> {
    /// The kinematic and inertial model.
    pub chain: &'a Chain,
    /// Viscous damping per joint, N·m·s/rad.
    pub damping: Joints,
    /// Gravity in the base frame, m/s².
    pub gravity: V3,
    /// RK4 sub-steps per control period.
    pub substeps: usize,
    /// Control period, s.
    pub dt: f64,
}

#[inline(always)]
fn c3<V: Lanes>(v: V3) -> L3<V> {
    [V::splat(v[0]), V::splat(v[1]), V::splat(v[2])]
}
#[inline(always)]
fn cm<V: Lanes>(m: &M3) -> LM3<V> {
    [c3(m[0]), c3(m[1]), c3(m[2])]
}
#[inline(always)]
fn add<V: Lanes>(a: L3<V>, b: L3<V>) -> L3<V> {
    [a[0].add(b[0]), a[1].add(b[1]), a[2].add(b[2])]
}
#[inline(always)]
fn sub<V: Lanes>(a: L3<V>, b: L3<V>) -> L3<V> {
    [a[0].sub(b[0]), a[1].sub(b[1]), a[2].sub(b[2])]
}
#[inline(always)]
fn scale<V: Lanes>(k: V, a: L3<V>) -> L3<V> {
    [k.mul(a[0]), k.mul(a[1]), k.mul(a[2])]
}
#[inline(always)]
fn dot<V: Lanes>(a: L3<V>, b: L3<V>) -> V {
    a[0].mul(b[0]).add(a[1].mul(b[1])).add(a[2].mul(b[2]))
}
#[inline(always)]
fn cross<V: Lanes>(a: L3<V>, b: L3<V>) -> L3<V> {
    [
        a[1].mul(b[2]).sub(a[2].mul(b[1])),
        a[2].mul(b[0]).sub(a[0].mul(b[2])),
        a[0].mul(b[1]).sub(a[1].mul(b[0])),
    ]
}
#[inline(always)]
fn mv<V: Lanes>(m: &LM3<V>, v: L3<V>) -> L3<V> {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}
#[inline(always)]
fn mtv<V: Lanes>(m: &LM3<V>, v: L3<V>) -> L3<V> {
    let mut out = v;
    for j in 0..3 {
        out[j] = m[0][j]
            .mul(v[0])
            .add(m[1][j].mul(v[1]))
            .add(m[2][j].mul(v[2]));
    }
    out
}
#[inline(always)]
fn mm<V: Lanes>(a: &LM3<V>, b: &LM3<V>) -> LM3<V> {
    let mut out = *b;
    for i in 0..3 {
        for j in 0..3 {
            out[i][j] = a[i][0]
                .mul(b[0][j])
                .add(a[i][1].mul(b[1][j]))
                .add(a[i][2].mul(b[2][j]));
        }
    }
    out
}
#[inline(always)]
fn transpose<V: Lanes>(a: &LM3<V>) -> LM3<V> {
    [
        [a[0][0], a[1][0], a[2][0]],
        [a[0][1], a[1][1], a[2][1]],
        [a[0][2], a[1][2], a[2][2]],
    ]
}
#[inline(always)]
fn madd<V: Lanes>(a: &LM3<V>, b: &LM3<V>) -> LM3<V> {
    let mut out = *a;
    for i in 0..3 {
        for j in 0..3 {
            out[i][j] = a[i][j].add(b[i][j]);
        }
    }
    out
}

/// A body on lanes (its mass is the same in every lane).
#[derive(Clone, Copy)]
struct LBody<V> {
    mass: f64,
    com: L3<V>,
    inertia: LM3<V>,
}

#[inline(always)]
fn splat_body<V: Lanes>(b: &Body) -> LBody<V> {
    LBody {
        mass: b.mass,
        com: c3(b.com),
        inertia: cm(&b.inertia),
    }
}

/// [`Body::transformed`]: c' = p + R c, I' = R I Rᵀ.
#[inline(always)]
fn transformed<V: Lanes>(b: &LBody<V>, r: &LM3<V>, p: V3) -> LBody<V> {
    LBody {
        mass: b.mass,
        com: add(c3(p), mv(r, b.com)),
        inertia: mm(&mm(r, &b.inertia), &transpose(r)),
    }
}

/// The parallel-axis term of [`Body::lumped`]: m (|d|² E − d dᵀ).
#[inline(always)]
fn point_inertia<V: Lanes>(m: f64, d: L3<V>) -> LM3<V> {
    let dd = dot(d, d);
    let zero = V::splat(0.0);
    let mut out = [[zero; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let e = if i == j { dd } else { zero };
            out[i][j] = V::splat(m).mul(e.sub(d[i].mul(d[j])));
        }
    }
    out
}

/// [`Body::lumped`] of the constant body `a` with `b`.
#[inline(always)]
fn lumped<V: Lanes>(a: &Body, b: &LBody<V>) -> LBody<V> {
    let mass = a.mass + b.mass;
    if mass <= 0.0 {
        return splat_body(a);
    }
    let own = [a.mass * a.com[0], a.mass * a.com[1], a.mass * a.com[2]];
    let com = scale(
        V::splat(1.0 / mass),
        add(c3(own), scale(V::splat(b.mass), b.com)),
    );
    let ia = madd(&cm(&a.inertia), &point_inertia(a.mass, sub(c3(a.com), com)));
    let ib = madd(&b.inertia, &point_inertia(b.mass, sub(b.com, com)));
    LBody {
        mass,
        com,
        inertia: madd(&ia, &ib),
    }
}

/// Joint rotations R_i(q_i) = O_i · Rodrigues(axis_i, q_i), sin and cos from libm for the
/// first `live` lanes (the others repeat the last live one).
#[inline(always)]
fn rotations<V: Lanes>(chain: &Chain, q: &[V; DOF], live: usize) -> [LM3<V>; DOF] {
    let mut out = [[[V::splat(0.0); 3]; 3]; DOF];
    for i in 0..DOF {
        let jt = &chain.joints[i];
        let (mut sb, mut cb, mut qb) = ([0.0; 8], [0.0; 8], [0.0; 8]);
        q[i].store(&mut qb);
        for l in 0..live {
            (sb[l], cb[l]) = qb[l].sin_cos();
        }
        for l in live..V::LANES {
            (sb[l], cb[l]) = (sb[live - 1], cb[live - 1]);
        }
        let (s, c) = (V::load(&sb), V::load(&cb));
        let [x, y, z] = jt.axis;
        let t = V::splat(1.0).sub(c);
        let rod = [
            [
                c.add(V::splat(x * x).mul(t)),
                V::splat(x * y).mul(t).sub(V::splat(z).mul(s)),
                V::splat(x * z).mul(t).add(V::splat(y).mul(s)),
            ],
            [
                V::splat(y * x).mul(t).add(V::splat(z).mul(s)),
                c.add(V::splat(y * y).mul(t)),
                V::splat(y * z).mul(t).sub(V::splat(x).mul(s)),
            ],
            [
                V::splat(z * x).mul(t).sub(V::splat(y).mul(s)),
                V::splat(z * y).mul(t).add(V::splat(x).mul(s)),
                c.add(V::splat(z * z).mul(t)),
            ],
        ];
        out[i] = mm(&cm(&jt.origin_rot), &rod);
    }
    out
}

/// C(q, q̇) q̇ + g(q): [`Chain::inverse_dynamics`] at q̈ = 0.
#[inline(always)]
fn bias<V: Lanes>(chain: &Chain, rots: &[LM3<V>; DOF], qd: &[V; DOF], g: V3) -> [V; DOF] {
    let zero = V::splat(0.0);
    let mut force = [[zero; 3]; DOF];
    let mut moment = [[zero; 3]; DOF];
    let (mut w, mut dw) = ([zero; 3], [zero; 3]);
    let mut a = c3(spatial::scale(-1.0, g));
    for i in 0..DOF {
        let (r, jt) = (&rots[i], &chain.joints[i]);
        let (p, z) = (c3(jt.origin_pos), c3(jt.axis));
        let a_origin = mtv(r, add(a, add(cross(dw, p), cross(w, cross(w, p)))));
        let w_in = mtv(r, w);
        let qz = scale(qd[i], z);
        w = add(w_in, qz);
        // q̈_i z with q̈ = 0: the reference's 0·z, signed zeros included.
        let zz = c3(spatial::scale(0.0, jt.axis));
        dw = add(add(mtv(r, dw), zz), cross(w_in, qz));
        a = a_origin;
        let b = &chain.bodies[i];
        let (com, inertia) = (c3(b.com), cm(&b.inertia));
        let a_com = add(a, add(cross(dw, com), cross(w, cross(w, com))));
        force[i] = scale(V::splat(b.mass), a_com);
        moment[i] = add(mv(&inertia, dw), cross(w, mv(&inertia, w)));
    }
    let mut tau = [zero; DOF];
    let (mut f, mut n) = ([zero; 3], [zero; 3]);
    for i in (0..DOF).rev() {
        let (f_child, n_child) = if i + 1 < DOF {
            let r = &rots[i + 1];
            let fc = mv(r, f);
            (
                fc,
                add(mv(r, n), cross(c3(chain.joints[i + 1].origin_pos), fc)),
            )
        } else {
            ([zero; 3], [zero; 3])
        };
        let com = c3(chain.bodies[i].com);
        f = add(force[i], f_child);
        n = add(add(moment[i], n_child), cross(com, force[i]));
        tau[i] = dot(c3(chain.joints[i].axis), n);
    }
    tau
}

/// The lower triangle of M(q) ([`Chain::mass_matrix`], CRBA); the upper is left zero.
#[inline(always)]
fn mass_matrix<V: Lanes>(chain: &Chain, rots: &[LM3<V>; DOF]) -> [[V; DOF]; DOF] {
    let zero = V::splat(0.0);
    let mut comp = [splat_body::<V>(&chain.bodies[DOF - 1]); DOF];
    for i in (0..DOF - 1).rev() {
        let child = transformed(&comp[i + 1], &rots[i + 1], chain.joints[i + 1].origin_pos);
        comp[i] = lumped(&chain.bodies[i], &child);
    }
    let mut m = [[zero; DOF]; DOF];
    for i in 0..DOF {
        let (c, z) = (&comp[i], c3(chain.joints[i].axis));
        let mut f = scale(V::splat(c.mass), cross(z, c.com));
        let mut n = add(mv(&c.inertia, z), cross(c.com, f));
        m[i][i] = dot(z, n);
        for j in (0..i).rev() {
            let r = &rots[j + 1];
            f = mv(r, f);
            n = add(mv(r, n), cross(c3(chain.joints[j + 1].origin_pos), f));
            m[i][j] = dot(c3(chain.joints[j].axis), n);
        }
    }
    m
}

/// ṡ = (q̇, q̈) under `tau` ([`Chain::forward_dynamics`]; NaN q̈ where it fails).
#[inline(always)]
fn derivative<V: Lanes>(p: &Plant, s: &[V; 2 * DOF], tau: &[V; DOF], live: usize) -> [V; 2 * DOF] {
    let mut q = [s[0]; DOF];
    let mut qd = q;
    q.copy_from_slice(&s[..DOF]);
    qd.copy_from_slice(&s[DOF..]);
    let rots = rotations(p.chain, &q, live);
    let b = bias(p.chain, &rots, &qd, p.gravity);
    let mut rhs = q;
    for i in 0..DOF {
        rhs[i] = tau[i].sub(b[i]).sub(V::splat(p.damping[i]).mul(qd[i]));
    }
    let qdd = cholesky::solve(&mass_matrix(p.chain, &rots), rhs);
    let mut out = *s;
    out[..DOF].copy_from_slice(&qd);
    out[DOF..].copy_from_slice(&qdd);
    out
}

/// [`super::Arm::integrate`] on lanes: RK4 with `p.substeps` equal sub-steps.
#[inline(always)]
fn integrate<V: Lanes>(p: &Plant, s: [V; 2 * DOF], tau: &[V; DOF], live: usize) -> [V; 2 * DOF] {
    let h = p.dt / p.substeps as f64;
    #[inline(always)]
    fn add<V: Lanes>(a: &[V; 2 * DOF], b: &[V; 2 * DOF], k: f64) -> [V; 2 * DOF] {
        let mut out = *a;
        for i in 0..2 * DOF {
            out[i] = a[i].add(V::splat(k).mul(b[i]));
        }
        out
    }
    let (two, h6) = (V::splat(2.0), V::splat(h / 6.0));
    // The four stages in a loop (one copy of the dynamics in the code, not four):
    // x_1 = s, x_2 = s + (h/2) k_1, x_3 = s + (h/2) k_2, x_4 = s + h k_3, and the weighted sum
    // ((k_1 + 2 k_2) + 2 k_3) + k_4 accumulated in the reference's order.
    let mut s = s;
    for _ in 0..p.substeps {
        let mut k = [V::splat(0.0); 2 * DOF];
        let mut sum = k;
        for stage in 0..4 {
            let x = match stage {
                0 => s,
                3 => add(&s, &k, h),
                _ => add(&s, &k, h / 2.0),
            };
            k = derivative(p, &x, tau, live);
            for i in 0..2 * DOF {
                sum[i] = match stage {
                    0 => k[i],
                    3 => sum[i].add(k[i]),
                    _ => sum[i].add(two.mul(k[i])),
                };
            }
        }
        for i in 0..2 * DOF {
            s[i] = s[i].add(h6.mul(sum[i]));
        }
    }
    s
}

/// Every state of `s` (B × 14, back to back, advanced in place) under its torque `tau`
/// (B × 7, already clipped and noisy), in groups of `V::LANES` in lockstep, the last group
/// padded with its last state.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lanes gathered and scattered by index
fn integrate_kernel<V: Lanes>(p: &Plant, s: &mut [f64], tau: &[f64]) {
    const NS: usize = 2 * DOF;
    let b = (s.len() / NS).min(tau.len() / DOF);
    let w = V::LANES;
    let mut sl = [[0.0; 8]; NS];
    let mut tl = [[0.0; 8]; DOF];
    let mut k0 = 0;
    while k0 < b {
        let live = (b - k0).min(w);
        for l in 0..w {
            let src = k0 + l.min(live - 1);
            for i in 0..NS {
                sl[i][l] = s[src * NS + i];
            }
            for i in 0..DOF {
                tl[i][l] = tau[src * DOF + i];
            }
        }
        let mut x = [V::splat(0.0); NS];
        for i in 0..NS {
            x[i] = V::load(&sl[i]);
        }
        let mut t = [V::splat(0.0); DOF];
        for i in 0..DOF {
            t[i] = V::load(&tl[i]);
        }
        let out = integrate(p, x, &t, live);
        for (i, o) in out.iter().enumerate() {
            o.store(&mut sl[i]);
        }
        for l in 0..live {
            for i in 0..NS {
                s[(k0 + l) * NS + i] = sl[i][l];
            }
        }
        k0 += live;
    }
}

crate::simd::lane_dispatch! {
    /// One noise-free control period of B arm states at once: `s` (B × 14, in place) under
    /// the torques `tau` (B × 7, applied as given), each with the bits of
    /// [`super::Arm::integrate`] whatever `isa`.
    pub fn integrate_batch(p: &Plant, s: &mut [f64], tau: &[f64]) => integrate_kernel
}

#[cfg(test)]
mod tests {
    use super::super::params::LEFT_ARM;
    use super::super::Arm;
    use super::*;
    use crate::rng::TrialRng;
    use crate::simd::Isa;
    use crate::system::System;
    use rand::{Rng, SeedableRng};

    /// 11 states (an odd count: the last group is padded on every width) and torques:
    /// configurations within the joint limits, velocities up to ±3 rad/s, one state at
    /// high speed and one NaN state (the reference's failed factorisation).
    fn cases() -> (Vec<f64>, Vec<f64>) {
        let mut rng = TrialRng::seed_from_u64(9);
        let (mut s, mut tau) = (Vec::new(), Vec::new());
        for k in 0..11 {
            for seg in LEFT_ARM.iter() {
                s.push(seg.lower + (seg.upper - seg.lower) * rng.random::<f64>());
            }
            let speed = if k == 4 { 15.0 } else { 3.0 };
            for _ in 0..DOF {
                s.push(speed * (2.0 * rng.random::<f64>() - 1.0));
            }
            for seg in LEFT_ARM.iter() {
                tau.push(seg.effort * (2.0 * rng.random::<f64>() - 1.0));
            }
        }
        s[7 * 2 * DOF + 3] = f64::NAN;
        (s, tau)
    }

    #[test]
    fn lanes_give_the_bits_of_the_scalar_reference_on_every_instruction_set() {
        let arm = Arm::default();
        let (s0, tau) = cases();
        let mut want = s0.clone();
        for (s, t) in want.chunks_exact_mut(2 * DOF).zip(tau.chunks_exact(DOF)) {
            let mut x: [f64; 2 * DOF] = std::array::from_fn(|i| s[i]);
            let t: Joints = std::array::from_fn(|i| t[i]);
            for _ in 0..2 {
                x = arm.integrate(&x, &t);
            }
            s.copy_from_slice(&x);
        }
        assert!(want[7 * 2 * DOF..8 * 2 * DOF].iter().all(|v| v.is_nan()));
        assert!(want[..7 * 2 * DOF].iter().all(|v| v.is_finite()));
        for isa in Isa::supported() {
            for b in [1, 3, 11] {
                let mut got = s0[..b * 2 * DOF].to_vec();
                for _ in 0..2 {
                    integrate_batch(isa, &arm.plant(), &mut got, &tau[..b * DOF]);
                }
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(
                    bits(&got),
                    bits(&want[..b * 2 * DOF]),
                    "{isa:?}, {b} states"
                );
            }
        }
    }

    #[test]
    fn noisy_batch_step_draws_each_states_noise_as_a_single_step() {
        let arm = Arm::default();
        let (s0, u) = cases();
        let u: Vec<f64> = u.iter().map(|v| 1.5 * v).collect(); // some beyond the limits
        let seeds = 0..11u64;
        let mut gens: Vec<TrialRng> = seeds.clone().map(TrialRng::seed_from_u64).collect();
        let mut refs: Vec<&mut TrialRng> = gens.iter_mut().collect();
        let mut got = s0.clone();
        arm.step_batch(&mut got, &u, Some(&mut refs));
        for (k, seed) in seeds.enumerate() {
            let x = faer::ColRef::from_slice(&s0[k * 2 * DOF..(k + 1) * 2 * DOF]);
            let uk = faer::ColRef::from_slice(&u[k * DOF..(k + 1) * DOF]);
            let mut rng = TrialRng::seed_from_u64(seed);
            let one = arm.step(x, uk, Some(&mut rng));
            let tau = arm.applied_torque(
                &u[k * DOF..(k + 1) * DOF],
                Some(&mut TrialRng::seed_from_u64(seed)),
            );
            let reference = arm.integrate(&std::array::from_fn(|i| x[i]), &tau);
            for i in 0..2 * DOF {
                let g = got[k * 2 * DOF + i];
                assert_eq!(g.to_bits(), one[i].to_bits(), "state {k}, entry {i}");
                assert_eq!(g.to_bits(), reference[i].to_bits(), "state {k}, entry {i}");
            }
        }
    }
}
