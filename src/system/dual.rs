//! Forward-mode dual numbers for exact Jacobians of a simulator's control-period map.
//!
//! A [`Dual<N>`] carries a value v and its gradient ∂v/∂z with respect to N seeded inputs z;
//! every arithmetic operation applies the chain rule to the gradient, so evaluating a map
//! once on seeded duals gives its value and all N columns of its Jacobian, exact up to
//! round-off (no step size, no truncation error). Simulators write their dynamics once,
//! generic over [`Real`] (`simd::real`), and run it on `f64` (the simulation) or on duals (the Jacobians
//! that iLQR needs about the true dynamics).
//!
//! The value part performs exactly the `f64` operations of the generic code, so the value of
//! a dual evaluation equals the `f64` evaluation bit for bit. The same generic code runs on
//! lanes of f64 (`simd::lanes`: several trajectories advanced in lockstep), again
//! with the bits of `f64` in every lane. `sin_cos` is [`crate::simd::trig::sin_cos`] for all
//! of them (not libm's, which has no lane version), so the three agree.

use std::ops::{Add, Div, Mul, Neg, Sub};

use crate::simd::Real;

/// A value and its gradient with respect to N inputs, on `f64` or on lanes of f64 (T).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dual<const N: usize, T = f64> {
    /// The value.
    pub v: T,
    /// ∂v/∂z_j, j < N.
    pub g: [T; N],
}

impl<const N: usize, T: Real> Dual<N, T> {
    /// A constant: zero gradient.
    #[inline(always)]
    pub fn constant(v: T) -> Self {
        Self {
            v,
            g: [T::from_f64(0.0); N],
        }
    }
    /// Input number `j` with value `v`: gradient e_j.
    #[inline(always)]
    pub fn variable(v: T, j: usize) -> Self {
        let mut g = [T::from_f64(0.0); N];
        g[j] = T::from_f64(1.0);
        Self { v, g }
    }
    /// An index loop, not `array::map`: `map` goes through `try_map`, which the compiler
    /// leaves out of line, and the lane intrinsics inside it with it (measured: a quarter
    /// of a cartpole run's time in the expert's Jacobians, half of it in those calls).
    #[inline(always)]
    fn map(self, v: T, f: impl Fn(T) -> T) -> Self {
        let mut g = self.g;
        for x in &mut g {
            *x = f(*x);
        }
        Self { v, g }
    }
    #[inline(always)]
    fn zip(v: T, a: [T; N], b: [T; N], f: impl Fn(T, T) -> T) -> Self {
        let mut g = a;
        for j in 0..N {
            g[j] = f(a[j], b[j]);
        }
        Self { v, g }
    }
}

impl<const N: usize, T: Real> Add for Dual<N, T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        Self::zip(self.v + b.v, self.g, b.g, |x, y| x + y)
    }
}

impl<const N: usize, T: Real> Sub for Dual<N, T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        Self::zip(self.v - b.v, self.g, b.g, |x, y| x - y)
    }
}

impl<const N: usize, T: Real> Mul for Dual<N, T> {
    type Output = Self;
    /// (ab)' = a'b + ab'.
    #[inline(always)]
    #[allow(clippy::suspicious_arithmetic_impl)] // the product rule
    fn mul(self, b: Self) -> Self {
        let (av, bv) = (self.v, b.v);
        Self::zip(av * bv, self.g, b.g, |x, y| x * bv + av * y)
    }
}

impl<const N: usize, T: Real> Div for Dual<N, T> {
    type Output = Self;
    /// (a/b)' = (a' − (a/b)·b') / b.
    #[inline(always)]
    #[allow(clippy::suspicious_arithmetic_impl)] // the quotient rule
    fn div(self, b: Self) -> Self {
        let q = self.v / b.v;
        let bv = b.v;
        Self::zip(q, self.g, b.g, |x, y| (x - q * y) / bv)
    }
}

impl<const N: usize, T: Real> Neg for Dual<N, T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(-self.v, |x| -x)
    }
}

impl<const N: usize, T: Real> Add<f64> for Dual<N, T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, c: f64) -> Self {
        Self {
            v: self.v + c,
            g: self.g,
        }
    }
}

impl<const N: usize, T: Real> Mul<f64> for Dual<N, T> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, c: f64) -> Self {
        self.map(self.v * c, |x| x * c)
    }
}

impl<const N: usize, T: Real> Real for Dual<N, T> {
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.v.sin_cos();
        (self.map(s, |x| x * c), self.map(c, |x| -x * s))
    }
    #[inline(always)]
    fn from_f64(c: f64) -> Self {
        Self::constant(T::from_f64(c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// f(a, b) = sin(a)·b / (1 + a²) − cos(b)·3 + a, its gradient by hand.
    fn f<T: Real>(a: T, b: T) -> T {
        let (sa, _) = a.sin_cos();
        let (_, cb) = b.sin_cos();
        sa * b / (a * a + 1.0) - cb * 3.0 + a
    }

    #[test]
    fn gradient_matches_the_hand_derivative_and_the_value_the_f64_evaluation() {
        for &(a, b) in &[(0.3, -1.2), (2.0, 0.5), (-3.1, 4.0)] {
            let d = f(Dual::<2>::variable(a, 0), Dual::<2>::variable(b, 1));
            assert_eq!(d.v.to_bits(), f(a, b).to_bits());
            let den = 1.0 + a * a;
            let da = (a.cos() * b * den - a.sin() * b * 2.0 * a) / (den * den) + 1.0;
            let db = a.sin() / den + 3.0 * b.sin();
            assert!(
                (d.g[0] - da).abs() < 1e-14 * da.abs().max(1.0),
                "{d:?} {da}"
            );
            assert!(
                (d.g[1] - db).abs() < 1e-14 * db.abs().max(1.0),
                "{d:?} {db}"
            );
        }
    }

    #[test]
    fn constants_have_no_gradient_and_negation_flips_it() {
        let c = Dual::<3>::constant(2.5);
        let x = Dual::<3>::variable(1.5, 2);
        assert_eq!((c * x).g, [0.0, 0.0, 2.5]);
        assert_eq!((-x).g, [0.0, 0.0, -1.0]);
        assert_eq!((x + 4.0).g, x.g);
        assert!(((c / x).g[2] + 2.5 / (1.5 * 1.5)).abs() < 1e-15);
    }
}
