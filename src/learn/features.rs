//! Helpers shared by feature-based learners (ridge on [z, 1], random Fourier features).
//!
//! faer's sequential matrix products leave the upper halves of the AVX registers dirty, after
//! which every libm call (`cos`, `sin`, `exp`) on that thread runs ~28× slower until a
//! `vzeroupper` (docs/method.md, "Numerics: AVX state after faer calls"). [`clear_avx_upper`] issues it; call it after a faer
//! product and before transcendental functions on the same thread.

/// Clears the upper halves of the AVX registers (`vzeroupper`) when the CPU has AVX; a no-op
/// elsewhere. Costs a few cycles, so calling it defensively is fine.
#[inline]
pub fn clear_avx_upper() {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: AVX support was just checked at run time; `vzeroupper` only zeroes the
        // upper 128 bits of the ymm registers, which no live Rust value occupies here.
        unsafe { core::arch::x86_64::_mm256_zeroupper() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clear_avx_upper_leaves_values_unchanged() {
        let x = [0.5f64, 1.0, 2.0];
        let before: Vec<f64> = x.iter().map(|v| v.cos()).collect();
        clear_avx_upper();
        let after: Vec<f64> = x.iter().map(|v| v.cos()).collect();
        assert_eq!(before, after);
    }
}
