//! [`Real`]: the scalar operations that generic dynamics are written in, for `f64`, for lanes
//! of f64 (`simd::lanes`: several trajectories in lockstep) and for dual numbers
//! (`system::dual`: exact Jacobians). A simulator writes its equations once over `Real`; each
//! type performs the `f64` operations of that code in the same order, so the bits agree.

use std::ops::{Add, Div, Mul, Neg, Sub};

#[cfg(target_arch = "x86_64")]
use super::lanes::{Avx2x4, Avx512x8};
use super::lanes::{Lanes, Portable4};
use super::trig::sin_cos;

/// The scalar operations the generic dynamics use: `f64`, lanes of f64 and dual numbers.
/// Mixed operations take the `f64` on the right (IEEE `+` and `×` commute exactly, so
/// `x * c` rounds as `c * x`).
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Mul<f64, Output = Self>
{
    /// (sin x, cos x), by [`sin_cos`] (not libm's, which has no lane version).
    fn sin_cos(self) -> (Self, Self);
    /// The constant `c` (in every lane).
    fn from_f64(c: f64) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn sin_cos(self) -> (f64, f64) {
        sin_cos(self)
    }
    #[inline(always)]
    fn from_f64(c: f64) -> f64 {
        c
    }
}

/// `Real` for a lane type: the constant splatted, [`sin_cos`] lane by lane.
macro_rules! lane_real {
    ($t:ty) => {
        impl Real for $t {
            #[inline(always)]
            fn sin_cos(self) -> ($t, $t) {
                sin_cos(self)
            }
            #[inline(always)]
            fn from_f64(c: f64) -> $t {
                <$t as Lanes>::splat(c)
            }
        }
    };
}

lane_real!(Portable4);
#[cfg(target_arch = "x86_64")]
lane_real!(Avx2x4);
#[cfg(target_arch = "x86_64")]
lane_real!(Avx512x8);
