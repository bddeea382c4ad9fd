//! Lane kernels: the same scalar arithmetic on W independent lanes (trajectories, states),
//! compiled for the widest vector unit the processor has and chosen at run time.
//!
//! A kernel is written once, generic over the lane count `W`, as loops over `[f64; W]`
//! arrays of straight-line IEEE operations (`+ − × ÷`, [`f64::mul_add`], rounding,
//! selects); the compiler turns each loop into vector instructions. Every lane performs
//! exactly the operations of the scalar code in the same order, and each of them is
//! correctly rounded whatever the instruction set (Rust never fuses or reorders floating
//! point operations by itself), so **the bits do not depend on the vector width**: AVX-512
//! (8 lanes), AVX2 + FMA (4 lanes) and the portable build give the same results. Tests check
//! it by running each available [`Isa`] on the same inputs; `DAD_SIMD=avx2` (or `portable`)
//! caps the dispatch of a whole run to force the narrower path.

pub(crate) mod lanes;
pub mod real;
pub mod trig;

pub use real::Real;

use std::sync::OnceLock;

/// The instruction sets lane kernels are compiled for, narrowest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Isa {
    /// No vector extension assumed (SSE2 on x86-64); `mul_add` may be a library call.
    Portable,
    /// AVX2 with FMA: 4 lanes of f64.
    Avx2,
    /// AVX-512 F/DQ with FMA: 8 lanes of f64.
    Avx512,
}

impl Isa {
    /// Lanes of f64 per vector register (the portable build works on 4-lane arrays).
    pub fn lanes(self) -> usize {
        match self {
            Isa::Avx512 => 8,
            Isa::Avx2 | Isa::Portable => 4,
        }
    }

    /// The name `DAD_SIMD` takes: `portable`, `avx2`, `avx512`.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Portable => "portable",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
        }
    }

    /// True when this processor can run kernels compiled for `self`.
    pub fn is_supported(self) -> bool {
        match self {
            Isa::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => {
                Isa::Avx2.is_supported()
                    && std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512dq")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// Every instruction set this processor supports, narrowest first.
    pub fn supported() -> Vec<Isa> {
        [Isa::Portable, Isa::Avx2, Isa::Avx512]
            .into_iter()
            .filter(|i| i.is_supported())
            .collect()
    }
}

/// The instruction set kernels dispatch to: the widest supported one, capped by the
/// environment variable `DAD_SIMD` (`portable`, `avx2`, `avx512`; another value is ignored)
/// read once per process. The choice changes the speed only, never the results.
pub fn isa() -> Isa {
    static CHOSEN: OnceLock<Isa> = OnceLock::new();
    *CHOSEN.get_or_init(|| {
        let widest = Isa::supported().into_iter().max().unwrap_or(Isa::Portable);
        let cap = std::env::var("DAD_SIMD").ok().and_then(|v| {
            [Isa::Portable, Isa::Avx2, Isa::Avx512]
                .into_iter()
                .find(|i| i.name() == v.trim())
        });
        cap.map_or(widest, |c| c.min(widest))
    })
}

/// How a batch of `b` items is split between vector widths: `(first, rest)` — the first
/// `first` items on `isa`, the others on `rest`. With AVX-512 a remainder of at most 4
/// items after the full 8-lane groups goes to AVX2's 4 lanes, which were faster for so few
/// (measured on this machine: the cartpole's control period of 1–4 states 38–41 µs on AVX2
/// against 49–53 µs on AVX-512, its dual-number Jacobians of 4 states 116 against 205 µs;
/// the kernels are throughput-bound: two interleaved chains per group took twice as long).
/// Kernels give the same bits on every width, so the split changes the speed only.
pub fn split_lanes(isa: Isa, b: usize) -> (usize, Isa) {
    let rest = b % 8;
    if isa == Isa::Avx512 && (1..=4).contains(&rest) && Isa::Avx2.is_supported() {
        (b - rest, Isa::Avx2)
    } else {
        (b, isa)
    }
}

/// Defines `$name(isa, args…)` that runs the lane kernel `$kernel::<V>(args…)` compiled for
/// `isa` (falling back to the portable build when the processor lacks it), with V the
/// instruction set's [`lanes::Lanes`] type. The only way into the AVX lane types.
macro_rules! lane_dispatch {
    ($(#[$doc:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? => $kernel:ident) => {
        $(#[$doc])*
        $vis fn $name(isa: $crate::simd::Isa, $($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2,fma,avx512f,avx512dq")]
                unsafe fn wide($($arg: $ty),*) $(-> $ret)? { $kernel::<$crate::simd::lanes::Avx512x8>($($arg),*) }
                #[target_feature(enable = "avx2,fma")]
                unsafe fn narrow($($arg: $ty),*) $(-> $ret)? { $kernel::<$crate::simd::lanes::Avx2x4>($($arg),*) }
                if isa == $crate::simd::Isa::Avx512 && isa.is_supported() {
                    // SAFETY: the processor supports AVX-512 F/DQ, AVX2 and FMA (checked).
                    return unsafe { wide($($arg),*) };
                }
                if isa >= $crate::simd::Isa::Avx2 && $crate::simd::Isa::Avx2.is_supported() {
                    // SAFETY: the processor supports AVX2 and FMA (checked).
                    return unsafe { narrow($($arg),*) };
                }
            }
            let _ = isa;
            $kernel::<$crate::simd::lanes::Portable4>($($arg),*)
        }
    };
}
pub(crate) use lane_dispatch;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chosen_isa_is_supported_and_lanes_match() {
        assert!(isa().is_supported());
        assert!(Isa::supported().contains(&Isa::Portable));
        assert_eq!(Isa::Avx512.lanes(), 8);
        assert_eq!(Isa::Avx2.lanes(), 4);
    }

    #[test]
    fn only_a_short_remainder_leaves_avx512() {
        let avx2 = if Isa::Avx2.is_supported() {
            Isa::Avx2
        } else {
            Isa::Avx512
        };
        let narrow = |b: usize| if avx2 == Isa::Avx2 { b / 8 * 8 } else { b };
        assert_eq!(split_lanes(Isa::Avx512, 4), (narrow(4), avx2));
        assert_eq!(split_lanes(Isa::Avx512, 12), (narrow(12), avx2));
        assert_eq!(split_lanes(Isa::Avx512, 7), (7, Isa::Avx512));
        assert_eq!(split_lanes(Isa::Avx512, 16), (16, Isa::Avx512));
        assert_eq!(split_lanes(Isa::Avx2, 3), (3, Isa::Avx2));
        assert_eq!(split_lanes(Isa::Portable, 3), (3, Isa::Portable));
    }
}
