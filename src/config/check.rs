//! Small range checks shared by every parameter struct's `validate`. Each returns the key
//! and a one-line reason on failure.

/// A failed check: (key relative to its section, reason).
pub type Invalid = (String, String);

fn fail(key: &str, msg: String) -> Result<(), Invalid> {
    Err((key.to_string(), msg))
}

/// `v` is finite and > 0.
pub fn positive(key: &str, v: f64) -> Result<(), Invalid> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        fail(key, format!("must be > 0 (got {v})"))
    }
}
/// `v` is finite and ≥ 0.
pub fn non_negative(key: &str, v: f64) -> Result<(), Invalid> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        fail(key, format!("must be >= 0 (got {v})"))
    }
}
/// `v` is finite.
pub fn finite(key: &str, v: f64) -> Result<(), Invalid> {
    if v.is_finite() {
        Ok(())
    } else {
        fail(key, format!("must be finite (got {v})"))
    }
}
/// `lo ≤ v ≤ hi`.
pub fn in_range(key: &str, v: f64, lo: f64, hi: f64) -> Result<(), Invalid> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        fail(key, format!("must be in [{lo}, {hi}] (got {v})"))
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
