//! Range checks for every component's parameter struct (`validate`), with a typed failure:
//! the field, relative to the component's section, and the [`Reason`]. Components use these
//! without knowing the TOML schema; `config` turns an [`Invalid`] into
//! `file:line:col: key: reason`, locating the key.

use std::fmt;

/// A failed check: the field (relative to its section, e.g. `alpha` or `q_diag`) and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Invalid {
    /// The field, relative to the section being validated.
    pub field: String,
    /// What is wrong with its value.
    pub reason: Reason,
}

/// Why a value is invalid; displayed as the one-line message (`must be > 0 (got -1)`).
#[derive(Debug, Clone, PartialEq)]
pub enum Reason {
    /// Not finite and > 0.
    NotPositive(f64),
    /// Not finite and >= 0.
    Negative(f64),
    /// Not finite.
    NotFinite(f64),
    /// Outside `[lo, hi]`.
    OutOfRange {
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
        /// The value.
        got: f64,
    },
    /// A list of the wrong length.
    Length {
        /// Entries given.
        got: usize,
        /// Entries expected.
        expected: usize,
    },
    /// A component's own condition, as its message.
    Other(String),
}

impl fmt::Display for Reason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Reason::NotPositive(v) => write!(f, "must be > 0 (got {})", show(*v)),
            Reason::Negative(v) => write!(f, "must be >= 0 (got {})", show(*v)),
            Reason::NotFinite(v) => write!(f, "must be finite (got {})", show(*v)),
            Reason::OutOfRange { lo, hi, got } => write!(
                f,
                "must be in [{}, {}] (got {})",
                show(*lo),
                show(*hi),
                show(*got)
            ),
            Reason::Length { got, expected } => {
                write!(f, "has {got} entries, expected {expected}")
            }
            Reason::Other(msg) => f.write_str(msg),
        }
    }
}

impl fmt::Display for Invalid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.field, self.reason)
    }
}

impl std::error::Error for Invalid {}

impl Invalid {
    /// A failure of `field` with a component's own message.
    pub fn new(field: String, msg: String) -> Self {
        Invalid {
            field,
            reason: Reason::Other(msg),
        }
    }

    /// The same failure with `field` under `prefix` (`prefix.field`).
    pub fn within(self, prefix: &str) -> Self {
        Invalid {
            field: format!("{prefix}.{}", self.field),
            ..self
        }
    }
}

fn fail(key: &str, reason: Reason) -> Result<(), Invalid> {
    Err(Invalid {
        field: key.to_string(),
        reason,
    })
}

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

/// `v` is finite and > 0.
pub fn positive(key: &str, v: f64) -> Result<(), Invalid> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        fail(key, Reason::NotPositive(v))
    }
}
/// `v` is finite and ≥ 0.
pub fn non_negative(key: &str, v: f64) -> Result<(), Invalid> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        fail(key, Reason::Negative(v))
    }
}
/// `v` is finite.
pub fn finite(key: &str, v: f64) -> Result<(), Invalid> {
    if v.is_finite() {
        Ok(())
    } else {
        fail(key, Reason::NotFinite(v))
    }
}
/// `lo ≤ v ≤ hi`.
pub fn in_range(key: &str, v: f64, lo: f64, hi: f64) -> Result<(), Invalid> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        fail(key, Reason::OutOfRange { lo, hi, got: v })
    }
}
/// `v.len() == n`.
pub fn length(key: &str, v: &[f64], n: usize) -> Result<(), Invalid> {
    if v.len() == n {
        Ok(())
    } else {
        fail(
            key,
            Reason::Length {
                got: v.len(),
                expected: n,
            },
        )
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
