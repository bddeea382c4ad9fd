//! Small range checks shared by every parameter struct's `validate`. Each returns the key
//! and a one-line reason on failure.

/// A failed check: (key relative to its section, reason).
pub type Invalid = (String, String);

/// `v` for a message: plain (`-1`, `0.5`), or in exponent form when that is much shorter
/// (`1e308` rather than 309 digits).
pub fn show(v: f64) -> String {
    let plain = format!("{v}");
    let exp = format!("{v:e}");
    if plain.len() > exp.len() + 4 {
        exp
    } else {
        plain
    }
}

fn fail(key: &str, msg: String) -> Result<(), Invalid> {
    Err((key.to_string(), msg))
}

/// `v` is finite and > 0.
pub fn positive(key: &str, v: f64) -> Result<(), Invalid> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        fail(key, format!("must be > 0 (got {})", show(v)))
    }
}
/// `v` is finite and ≥ 0.
pub fn non_negative(key: &str, v: f64) -> Result<(), Invalid> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        fail(key, format!("must be >= 0 (got {})", show(v)))
    }
}
/// `v` is finite.
pub fn finite(key: &str, v: f64) -> Result<(), Invalid> {
    if v.is_finite() {
        Ok(())
    } else {
        fail(key, format!("must be finite (got {})", show(v)))
    }
}
/// `lo ≤ v ≤ hi`.
pub fn in_range(key: &str, v: f64, lo: f64, hi: f64) -> Result<(), Invalid> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        fail(
            key,
            format!("must be in [{}, {}] (got {})", show(lo), show(hi), show(v)),
        )
    }
}
/// `v.len() == n`.
pub fn length(key: &str, v: &[f64], n: usize) -> Result<(), Invalid> {
    if v.len() == n {
        Ok(())
    } else {
        fail(key, format!("has {} entries, expected {n}", v.len()))
    }
}
/// `n` finite entries.
pub fn finite_vec(key: &str, v: &[f64], n: usize) -> Result<(), Invalid> {
    length(key, v, n)?;
    v.iter().try_for_each(|x| finite(key, *x))
}
/// `n` finite entries, each ≥ 0.
pub fn non_negative_vec(key: &str, v: &[f64], n: usize) -> Result<(), Invalid> {
    length(key, v, n)?;
    v.iter().try_for_each(|x| non_negative(key, *x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_in_messages_stay_short() {
        assert_eq!(show(-1.0), "-1");
        assert_eq!(show(0.5), "0.5");
        assert_eq!(show(20000.0), "20000");
        assert_eq!(show(-1e308), "-1e308");
        assert_eq!(show(1e-320), "1e-320");
        assert_eq!(show(f64::NAN), "NaN");
        assert_eq!(show(f64::INFINITY), "inf");
    }
}
