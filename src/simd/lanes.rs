//! The lane types kernels are written against: [`Lanes`] for one f64 (the scalar
//! reference), four in an array (portable), four in an AVX2 register and eight in an
//! AVX-512 register. Every operation is one correctly rounded IEEE operation per lane (or
//! an exact one: selects, comparisons, sign flips, rounding to an integer), so a kernel
//! gives each lane the bits of the scalar instance.

#[cfg(target_arch = "x86_64")]
use core::arch::x86_64::*;

/// W lanes of f64 and the operations kernels use, each lane by lane.
pub trait Lanes: Copy + Send + Sync + 'static {
    /// Lanes per value.
    const LANES: usize;
    /// Per-lane booleans of a comparison.
    type Mask: Copy;
    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// Lanes from `s[..LANES]` (panics when shorter).
    fn load(s: &[f64]) -> Self;
    /// Writes the lanes into `s[..LANES]` (panics when shorter).
    fn store(self, s: &mut [f64]);
    /// a + b.
    fn add(self, b: Self) -> Self;
    /// a − b.
    fn sub(self, b: Self) -> Self;
    /// a × b.
    fn mul(self, b: Self) -> Self;
    /// a ÷ b.
    fn div(self, b: Self) -> Self;
    /// a × b + c, rounded once.
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// −a (the sign bit flipped).
    fn neg(self) -> Self;
    /// |a|.
    fn abs(self) -> Self;
    /// The nearest integer, ties to even.
    fn round_even(self) -> Self;
    /// The largest integer ≤ a.
    fn floor(self) -> Self;
    /// √a, correctly rounded (NaN below zero).
    fn sqrt(self) -> Self;
    /// a == b (false with NaN).
    fn eq(self, b: Self) -> Self::Mask;
    /// a ≤ b (false with NaN).
    fn le(self, b: Self) -> Self::Mask;
    /// Lane-wise or.
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// `m ? a : b` lane by lane.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// True when every lane of `m` is set.
    fn all(m: Self::Mask) -> bool;
}

impl Lanes for f64 {
    const LANES: usize = 1;
    type Mask = bool;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn load(s: &[f64]) -> Self {
        s[0]
    }
    #[inline(always)]
    fn store(self, s: &mut [f64]) {
        s[0] = self;
    }
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        self + b
    }
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        self - b
    }
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        self * b
    }
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        self / b
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        f64::mul_add(self, b, c)
    }
    #[inline(always)]
    fn neg(self) -> Self {
        -self
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn round_even(self) -> Self {
        self.round_ties_even()
    }
    #[inline(always)]
    fn floor(self) -> Self {
        f64::floor(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn eq(self, b: Self) -> bool {
        self == b
    }
    #[inline(always)]
    fn le(self, b: Self) -> bool {
        self <= b
    }
    #[inline(always)]
    fn or(a: bool, b: bool) -> bool {
        a | b
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn all(m: bool) -> bool {
        m
    }
}

/// Four lanes in an array: the portable instance (whatever the compiler makes of it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Portable4(pub [f64; 4]);

impl Portable4 {
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Self(self.0.map(f))
    }
    #[inline(always)]
    fn zip(self, b: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Self(std::array::from_fn(|l| f(self.0[l], b.0[l])))
    }
}

impl Lanes for Portable4 {
    const LANES: usize = 4;
    type Mask = [bool; 4];
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Self([v; 4])
    }
    #[inline(always)]
    fn load(s: &[f64]) -> Self {
        Self(std::array::from_fn(|l| s[l]))
    }
    #[inline(always)]
    fn store(self, s: &mut [f64]) {
        s[..4].copy_from_slice(&self.0);
    }
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        self.zip(b, |x, y| x + y)
    }
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        self.zip(b, |x, y| x - y)
    }
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        self.zip(b, |x, y| x * y)
    }
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        self.zip(b, |x, y| x / y)
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        Self(std::array::from_fn(|l| self.0[l].mul_add(b.0[l], c.0[l])))
    }
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|x| -x)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(f64::abs)
    }
    #[inline(always)]
    fn round_even(self) -> Self {
        self.map(f64::round_ties_even)
    }
    #[inline(always)]
    fn floor(self) -> Self {
        self.map(f64::floor)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    #[inline(always)]
    fn eq(self, b: Self) -> [bool; 4] {
        std::array::from_fn(|l| self.0[l] == b.0[l])
    }
    #[inline(always)]
    fn le(self, b: Self) -> [bool; 4] {
        std::array::from_fn(|l| self.0[l] <= b.0[l])
    }
    #[inline(always)]
    fn or(a: [bool; 4], b: [bool; 4]) -> [bool; 4] {
        std::array::from_fn(|l| a[l] | b[l])
    }
    #[inline(always)]
    fn select(m: [bool; 4], a: Self, b: Self) -> Self {
        Self(std::array::from_fn(|l| if m[l] { a.0[l] } else { b.0[l] }))
    }
    #[inline(always)]
    fn all(m: [bool; 4]) -> bool {
        m.iter().all(|v| *v)
    }
}

/// Four lanes in an AVX2 register. Only kernels dispatched after checking AVX2 and FMA
/// (`lane_dispatch!`, [`crate::simd`]) create values of it, which every `unsafe` block below relies on.
#[cfg(target_arch = "x86_64")]
#[derive(Debug, Clone, Copy)]
pub struct Avx2x4(__m256d);

#[cfg(target_arch = "x86_64")]
impl Lanes for Avx2x4 {
    const LANES: usize = 4;
    type Mask = __m256d;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        // SAFETY (this and every block of the impl): AVX2 and FMA are available, see the type.
        Self(unsafe { _mm256_set1_pd(v) })
    }
    #[inline(always)]
    fn load(s: &[f64]) -> Self {
        let s = &s[..4];
        // SAFETY: `s` holds 4 readable f64; unaligned load.
        Self(unsafe { _mm256_loadu_pd(s.as_ptr()) })
    }
    #[inline(always)]
    fn store(self, s: &mut [f64]) {
        let s = &mut s[..4];
        // SAFETY: `s` holds 4 writable f64; unaligned store.
        unsafe { _mm256_storeu_pd(s.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        Self(unsafe { _mm256_add_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        Self(unsafe { _mm256_sub_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        Self(unsafe { _mm256_mul_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        Self(unsafe { _mm256_div_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        Self(unsafe { _mm256_fmadd_pd(self.0, b.0, c.0) })
    }
    #[inline(always)]
    fn neg(self) -> Self {
        Self(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Self(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
    }
    #[inline(always)]
    fn round_even(self) -> Self {
        Self(unsafe {
            _mm256_round_pd::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(self.0)
        })
    }
    #[inline(always)]
    fn floor(self) -> Self {
        Self(unsafe { _mm256_round_pd::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(self.0) })
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Self(unsafe { _mm256_sqrt_pd(self.0) })
    }
    #[inline(always)]
    fn eq(self, b: Self) -> __m256d {
        unsafe { _mm256_cmp_pd::<_CMP_EQ_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn le(self, b: Self) -> __m256d {
        unsafe { _mm256_cmp_pd::<_CMP_LE_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn or(a: __m256d, b: __m256d) -> __m256d {
        unsafe { _mm256_or_pd(a, b) }
    }
    #[inline(always)]
    fn select(m: __m256d, a: Self, b: Self) -> Self {
        Self(unsafe { _mm256_blendv_pd(b.0, a.0, m) })
    }
    #[inline(always)]
    fn all(m: __m256d) -> bool {
        unsafe { _mm256_movemask_pd(m) == 0b1111 }
    }
}

/// Eight lanes in an AVX-512 register. Only kernels dispatched after checking AVX-512 F/DQ
/// (`lane_dispatch!`, [`crate::simd`]) create values of it, which every `unsafe` block relies on.
#[cfg(target_arch = "x86_64")]
#[derive(Debug, Clone, Copy)]
pub struct Avx512x8(__m512d);

#[cfg(target_arch = "x86_64")]
impl Lanes for Avx512x8 {
    const LANES: usize = 8;
    type Mask = __mmask8;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        // SAFETY (this and every block of the impl): AVX-512 F/DQ are available, see the type.
        Self(unsafe { _mm512_set1_pd(v) })
    }
    #[inline(always)]
    fn load(s: &[f64]) -> Self {
        let s = &s[..8];
        // SAFETY: `s` holds 8 readable f64; unaligned load.
        Self(unsafe { _mm512_loadu_pd(s.as_ptr()) })
    }
    #[inline(always)]
    fn store(self, s: &mut [f64]) {
        let s = &mut s[..8];
        // SAFETY: `s` holds 8 writable f64; unaligned store.
        unsafe { _mm512_storeu_pd(s.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        Self(unsafe { _mm512_add_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        Self(unsafe { _mm512_sub_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        Self(unsafe { _mm512_mul_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        Self(unsafe { _mm512_div_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        Self(unsafe { _mm512_fmadd_pd(self.0, b.0, c.0) })
    }
    #[inline(always)]
    fn neg(self) -> Self {
        Self(unsafe { _mm512_xor_pd(self.0, _mm512_set1_pd(-0.0)) })
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Self(unsafe { _mm512_abs_pd(self.0) })
    }
    #[inline(always)]
    fn round_even(self) -> Self {
        Self(unsafe {
            _mm512_roundscale_pd::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(self.0)
        })
    }
    #[inline(always)]
    fn floor(self) -> Self {
        Self(unsafe {
            _mm512_roundscale_pd::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(self.0)
        })
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Self(unsafe { _mm512_sqrt_pd(self.0) })
    }
    #[inline(always)]
    fn eq(self, b: Self) -> __mmask8 {
        unsafe { _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn le(self, b: Self) -> __mmask8 {
        unsafe { _mm512_cmp_pd_mask::<_CMP_LE_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn or(a: __mmask8, b: __mmask8) -> __mmask8 {
        a | b
    }
    #[inline(always)]
    fn select(m: __mmask8, a: Self, b: Self) -> Self {
        // mask_blend takes the second operand where the mask is set.
        Self(unsafe { _mm512_mask_blend_pd(m, b.0, a.0) })
    }
    #[inline(always)]
    fn all(m: __mmask8) -> bool {
        m == 0xff
    }
}

/// `+ − × ÷` and negation as operators (and `+ f64`, `× f64` with the constant splatted), so
/// generic dynamics ([`crate::simd::real::Real`]) run on lanes unchanged.
macro_rules! lane_ops {
    ($t:ty) => {
        impl std::ops::Add for $t {
            type Output = $t;
            #[inline(always)]
            fn add(self, b: $t) -> $t {
                Lanes::add(self, b)
            }
        }
        impl std::ops::Sub for $t {
            type Output = $t;
            #[inline(always)]
            fn sub(self, b: $t) -> $t {
                Lanes::sub(self, b)
            }
        }
        impl std::ops::Mul for $t {
            type Output = $t;
            #[inline(always)]
            fn mul(self, b: $t) -> $t {
                Lanes::mul(self, b)
            }
        }
        impl std::ops::Div for $t {
            type Output = $t;
            #[inline(always)]
            fn div(self, b: $t) -> $t {
                Lanes::div(self, b)
            }
        }
        impl std::ops::Neg for $t {
            type Output = $t;
            #[inline(always)]
            fn neg(self) -> $t {
                Lanes::neg(self)
            }
        }
        impl std::ops::Add<f64> for $t {
            type Output = $t;
            #[inline(always)]
            fn add(self, c: f64) -> $t {
                Lanes::add(self, <$t as Lanes>::splat(c))
            }
        }
        impl std::ops::Mul<f64> for $t {
            type Output = $t;
            #[inline(always)]
            fn mul(self, c: f64) -> $t {
                Lanes::mul(self, <$t as Lanes>::splat(c))
            }
        }
    };
}

lane_ops!(Portable4);
#[cfg(target_arch = "x86_64")]
lane_ops!(Avx2x4);
#[cfg(target_arch = "x86_64")]
lane_ops!(Avx512x8);
