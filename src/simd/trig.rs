//! sin and cos on lanes, accurate to about one ulp, with the bits of the scalar code on
//! every vector width ([`super`]).
//!
//! x = q·π/2 + r with q = round(2x/π) and |r| ≤ π/4: r by three fused multiply-adds with
//! π/2 split in three doubles (p₁ + p₂ + p₃ = π/2 to ~160 bits), then the Taylor series of
//! sin r to r¹⁷ and of cos r to r¹⁶ (truncation below 1e-19 on |r| ≤ π/4) by Estrin's scheme,
//! and the quadrant q mod 4 picks and signs them. Arguments beyond ±[`REDUCED_LIMIT`], and
//! NaN or infinite ones, go to the standard library lane by lane, beyond ±[`HUGE`] to an
//! fmod reduction and beyond ±[`PHASELESS`] to (0, 1) (rare: a diverging model's features).

use super::lanes::Lanes;

/// Largest |x| reduced by the three-constant rule; beyond it the library functions run.
pub const REDUCED_LIMIT: f64 = 1e6;
/// Beyond 2²⁷ (where libm switches to its slow exact reduction) a finite argument is reduced
/// by fmod with the double nearest 2π instead: deterministic and bounded, but with an
/// absolute error up to |x|·4e-17. Only a diverging model's features get there.
pub const HUGE: f64 = 134_217_728.0;
/// From 2⁵³ on, neighbouring doubles are at least 2 apart (a third of a turn): the phase is
/// lost, and sin, cos are taken as 0, 1 (finite arguments; NaN and ∞ give NaN).
pub const PHASELESS: f64 = 9_007_199_254_740_992.0;

const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;
/// π/2 = P1 + P2 + P3: P1 is π/2 rounded, P2 the rounded remainder, P3 the next one.
const P1: f64 = std::f64::consts::FRAC_PI_2;
const P2: f64 = 6.123_233_995_736_766e-17;
const P3: f64 = -1.497_384_904_859_169_8e-33;

/// sin r = r + r·w·S(w), w = r², S's coefficients (−1)^k/(2k+1)! for k = 1..8.
const SIN: [f64; 8] = [
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
    1.0 / 355_687_428_096_000.0,
];
/// cos r = 1 + w·C(w), C's coefficients (−1)^k/(2k)! for k = 1..8.
const COS: [f64; 8] = [
    -1.0 / 2.0,
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
];

/// Σ c_k w^k, k < 8, by Estrin's scheme: pairs c_{2i} + c_{2i+1}·w, then pairs of pairs
/// in w², then the halves in w⁴ — a dependency chain of four multiply-adds instead of
/// Horner's seven (the dynamics call sin and cos inside a chain of dependent steps).
#[inline(always)]
fn poly8<V: Lanes>(w: V, c: &[f64; 8]) -> V {
    let w2 = w.mul(w);
    let w4 = w2.mul(w2);
    let p = |i: usize| V::splat(c[i + 1]).mul_add(w, V::splat(c[i]));
    let lo = p(2).mul_add(w2, p(0));
    let hi = p(6).mul_add(w2, p(4));
    hi.mul_add(w4, lo)
}

/// (sin x, cos x) lane by lane for |x| ≤ [`REDUCED_LIMIT`], branch-free (garbage beyond).
#[inline(always)]
pub fn sin_cos_reduced<V: Lanes>(x: V) -> (V, V) {
    let q = x.mul(V::splat(FRAC_2_PI)).round_even();
    let nq = q.neg();
    let r = nq.mul_add(V::splat(P1), x);
    let r = nq.mul_add(V::splat(P2), r);
    let r = nq.mul_add(V::splat(P3), r);
    let w = r.mul(r);
    let s = r.mul(w).mul_add(poly8(w, &SIN), r);
    let c = w.mul_add(poly8(w, &COS), V::splat(1.0));
    // The quadrant n = q mod 4 in {0, 1, 2, 3}, exact for |q| < 2⁵².
    let n = q.sub(V::splat(4.0).mul(q.mul(V::splat(0.25)).floor()));
    let (one, two, three) = (V::splat(1.0), V::splat(2.0), V::splat(3.0));
    let odd = V::or(n.eq(one), n.eq(three));
    let (sv, cv) = (V::select(odd, c, s), V::select(odd, s, c));
    let sv = V::select(two.le(n), sv.neg(), sv);
    let cv = V::select(V::or(n.eq(one), n.eq(two)), cv.neg(), cv);
    (sv, cv)
}

/// (sin x, cos x) of every lane, the library's value on lanes beyond ±[`REDUCED_LIMIT`] or
/// not finite. A lane kernel: inline it into a dispatched function.
#[inline(always)]
pub fn sin_cos<V: Lanes>(x: V) -> (V, V) {
    let (s, c) = sin_cos_reduced(x);
    if V::all(x.abs().le(V::splat(REDUCED_LIMIT))) {
        return (s, c);
    }
    wild_lanes(x, s, c)
}

/// [`sin_cos`]'s slow path (rare).
#[inline(always)]
fn wild_lanes<V: Lanes>(x: V, s: V, c: V) -> (V, V) {
    let (mut xs, mut ss, mut cs) = ([0.0; 8], [0.0; 8], [0.0; 8]);
    x.store(&mut xs);
    s.store(&mut ss);
    c.store(&mut cs);
    for l in 0..V::LANES {
        let x = xs[l];
        if x.is_finite() && x.abs() >= PHASELESS {
            // Neighbouring doubles are ≥ 2 apart: no phase is left to compute.
            (ss[l], cs[l]) = (0.0, 1.0);
        } else if x.is_finite() && x.abs() > HUGE {
            // fmod is exact; the remainder is of x modulo 2π as rounded, not of the true 2π.
            let (s, c) = sin_cos_reduced(fmod_tau(x));
            (ss[l], cs[l]) = (s, c);
        } else if x.is_nan() || x.abs() > REDUCED_LIMIT {
            (ss[l], cs[l]) = x.sin_cos();
        }
    }
    (V::load(&ss), V::load(&cs))
}

/// `x % τ` (fmod by the double nearest 2π) for finite 2²⁷ < |x| < 2⁵³, with the same bits
/// and a few operations instead of the library's bit-by-bit long division. The quotient
/// q = trunc(|x|/τ) is off by at most one (|x|/τ < 2⁵¹ rounds by ≤ 1/8); a − q·τ with the
/// product split exactly (q·τ = p + e, `mul_add`) is exact when it lies in [−τ, 2τ), since
/// the true remainder is a multiple of τ's ulp 2⁻⁵⁰ below 8; one step of q corrects it.
/// Inline, so a dispatched kernel's `mul_add` is one instruction.
#[inline(always)]
fn fmod_tau(x: f64) -> f64 {
    const TAU: f64 = std::f64::consts::TAU;
    let a = x.abs();
    let rem = |q: f64| {
        let p = q * TAU;
        (a - p) - q.mul_add(TAU, -p)
    };
    let q = (a / TAU).trunc();
    let mut r = rem(q);
    if r < 0.0 {
        r = rem(q - 1.0);
    } else if r >= TAU {
        r = rem(q + 1.0);
    }
    r.copysign(x)
}

/// cos of every lane (the cos half of [`sin_cos`], the same bits).
#[inline(always)]
pub fn cos<V: Lanes>(x: V) -> V {
    sin_cos(x).1
}

/// (sin, cos) of every element of `x` into `sin` and `cos` (the same lengths), on full
/// lanes: the tail is padded, not computed apart.
#[inline(always)]
fn sin_cos_slice_kernel<V: Lanes>(x: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    let n = x.len().min(sin.len()).min(cos.len());
    let w = V::LANES;
    let mut i = 0;
    while i < n {
        let k = (n - i).min(w);
        let mut lane = [0.0; 8];
        lane[..k].copy_from_slice(&x[i..i + k]);
        let (s, c) = sin_cos(V::load(&lane));
        let (mut so, mut co) = ([0.0; 8], [0.0; 8]);
        s.store(&mut so);
        c.store(&mut co);
        sin[i..i + k].copy_from_slice(&so[..k]);
        cos[i..i + k].copy_from_slice(&co[..k]);
        i += k;
    }
}

crate::simd::lane_dispatch! {
    /// (sin, cos) of every element of `x`, written into `sin` and `cos` (as many as the
    /// shortest of the three), with the bits of [`sin_cos`] on one `f64` element by element
    /// whatever `isa`.
    pub fn sin_cos_slice(x: &[f64], sin: &mut [f64], cos: &mut [f64]) => sin_cos_slice_kernel
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::Isa;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Arguments over the cartpole's and the features' ranges, edges included.
    fn arguments() -> Vec<f64> {
        let mut x: Vec<f64> = (0..20_001).map(|i| -40.0 + i as f64 * 0.004).collect();
        let quarter = std::f64::consts::FRAC_PI_4;
        for k in -50..=50 {
            let c = k as f64 * quarter;
            x.extend([c, c.next_up(), c.next_down()]);
        }
        x.extend([
            0.0,
            -0.0,
            1e-300,
            3e5,
            -7.7e5,
            1e7,
            1e300,
            f64::INFINITY,
            f64::NAN,
        ]);
        x
    }

    #[test]
    fn sin_cos_is_within_an_ulp_or_so_of_libm() {
        let mut worst = 0.0f64;
        for &x in &arguments() {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            if !x.is_finite() {
                assert!(s.is_nan() && c.is_nan());
                continue;
            }
            if x.abs() > HUGE {
                continue; // the fmod reduction: see `huge_arguments_give_bounded_...`
            }
            let d = (s - s0).abs().max((c - c0).abs());
            assert!(d <= 2.3e-16, "x = {x:e}: {s} {c} vs {s0} {c0}");
            worst = worst.max(d);
        }
        // libm is within 1 ulp; two results within 2.3e-16 of each other are within ~2 ulp
        // of 1 (results of smaller magnitude are closer still).
        assert!(worst <= 2.3e-16, "max |Δ| = {worst:e}");
    }

    #[test]
    fn huge_arguments_give_bounded_deterministic_values() {
        for x in [2e8, -3.3e12, 8e15] {
            let (s, c) = sin_cos(x);
            assert!(s.abs() <= 1.0 && c.abs() <= 1.0 && (s * s + c * c - 1.0).abs() < 1e-15);
            let (s0, _) = sin_cos_reduced(x % std::f64::consts::TAU);
            assert_eq!(s.to_bits(), s0.to_bits());
        }
        for x in [PHASELESS, -1e300, f64::MAX] {
            assert_eq!(sin_cos(x), (0.0, 1.0));
        }
        assert!(sin_cos(f64::INFINITY).0.is_nan());
    }

    #[test]
    fn the_quick_fmod_has_the_bits_of_fmod() {
        let tau = std::f64::consts::TAU;
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let mut xs: Vec<f64> = (0..200_000)
            .map(|_| {
                let e = rng.random_range(27.0..53.0);
                let x = 2f64.powf(e) * rng.random_range(1.0..2.0);
                if rng.random_bool(0.5) {
                    -x
                } else {
                    x
                }
            })
            .filter(|x| x.abs() > HUGE && x.abs() < PHASELESS)
            .collect();
        // Multiples of τ and their neighbours (remainders 0, just below τ, just above 0).
        for k in [2.2e7, 1e9, 3.3e12, 1.4e15] {
            let m = (k * tau).round();
            for x in [
                m,
                m.next_up(),
                m.next_down(),
                (k.round() * tau),
                -(k.round() * tau),
            ] {
                xs.push(x);
            }
        }
        xs.extend([
            HUGE.next_up(),
            PHASELESS.next_down(),
            -PHASELESS.next_down(),
        ]);
        for x in xs {
            assert_eq!(fmod_tau(x).to_bits(), (x % tau).to_bits(), "x = {x:e}");
        }
    }

    #[test]
    fn every_isa_gives_the_same_bits() {
        let x = arguments();
        let run = |isa| {
            let (mut s, mut c) = (vec![0.0; x.len()], vec![0.0; x.len()]);
            sin_cos_slice(isa, &x, &mut s, &mut c);
            let bits = |v: &[f64]| v.iter().map(|y| y.to_bits()).collect::<Vec<_>>();
            (bits(&s), bits(&c))
        };
        let want = run(Isa::Portable);
        for isa in Isa::supported() {
            assert_eq!(run(isa), want, "{isa:?}");
        }
        // And one lane at a time (the scalar code) agrees.
        let (s1, _) = sin_cos(x[123]);
        assert_eq!(s1.to_bits(), want.0[123]);
    }
}
