//! The points of a sweep: `--seeds` × the product of the `--grid` axes, in one canonical
//! order, and each point's folder name.
//!
//! Canonical order, whatever the order of the arguments: axes sorted by key; each axis's
//! values sorted (numerically when all of them are numbers, else as strings); the first
//! axis varies slowest and the seed fastest. Shards, sweep.csv and summary.csv all follow it.

/// The most points one sweep may have.
pub const MAX_POINTS: usize = 100_000;

/// Why `--seeds` or a `--grid` axis was refused (bad input: one line naming the argument).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum GridError {
    /// A `--seeds` bound that is not a `u64`.
    #[error("--seeds {arg}: {value:?} is not a non-negative integer")]
    NotASeed {
        /// The whole `--seeds` argument.
        arg: String,
        /// The bound, trimmed.
        value: String,
    },
    /// A seed whose successor does not fit in a `u64`.
    #[error("--seeds {arg}: seed {seed} too large")]
    SeedTooLarge {
        /// The whole `--seeds` argument.
        arg: String,
        /// The seed.
        seed: u64,
    },
    /// A range `A..B` with A ≥ B.
    #[error("--seeds {arg}: {part:?} is empty (A..B runs A to B-1)")]
    EmptyRange {
        /// The whole `--seeds` argument.
        arg: String,
        /// The range, trimmed.
        part: String,
    },
    /// More than [`MAX_POINTS`] seeds.
    #[error("--seeds {arg}: more than {MAX_POINTS} seeds")]
    TooManySeeds {
        /// The whole `--seeds` argument.
        arg: String,
    },
    /// A seed given twice.
    #[error("--seeds {arg}: a seed is listed twice")]
    SeedTwice {
        /// The whole `--seeds` argument.
        arg: String,
    },
    /// A `--grid` without `=`.
    #[error("--grid {arg}: expected key.path=v1,v2,...")]
    NoValues {
        /// The `--grid` argument.
        arg: String,
    },
    /// A `--grid` key that is empty or has an empty part.
    #[error("--grid {arg}: empty key")]
    EmptyKey {
        /// The `--grid` argument.
        arg: String,
    },
    /// `--grid experiment.seed=…` (seeds are swept with `--seeds`).
    #[error("--grid {arg}: sweep seeds with --seeds")]
    SeedAxis {
        /// The `--grid` argument.
        arg: String,
    },
    /// An empty value in a `--grid` list.
    #[error("--grid {arg}: empty value")]
    EmptyValue {
        /// The `--grid` argument.
        arg: String,
    },
    /// A value given twice in one `--grid` list.
    #[error("--grid {arg}: a value is listed twice")]
    ValueTwice {
        /// The `--grid` argument.
        arg: String,
    },
    /// Two `--grid` arguments with the same key.
    #[error("--grid {key}: key given twice")]
    KeyTwice {
        /// The key.
        key: String,
    },
    /// Seeds × grid values make more than [`MAX_POINTS`] points.
    #[error("the sweep has more than {MAX_POINTS} points")]
    TooManyPoints,
}

/// One swept key and its values, as given (trimmed).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Axis {
    /// Dotted config key, e.g. `dad.iterations`.
    pub key: String,
    /// Values as TOML literals or bare strings (as `--set` takes them).
    pub values: Vec<String>,
}

/// One point: a seed and one value per axis (in axis order).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Point {
    /// `experiment.seed` of this point.
    pub seed: u64,
    /// The value of each axis.
    pub values: Vec<String>,
}

/// Parses `--seeds`: `A..B` (half-open, as a Rust range: `0..4` is 0, 1, 2, 3), `A..=B`
/// (inclusive), a single seed, or a comma-separated list of those. Sorted, no repeats.
///
/// # Errors
/// A [`GridError`] naming the argument: a bad number, an empty range, a repeat, too many.
pub fn parse_seeds(arg: &str) -> Result<Vec<u64>, GridError> {
    let num = |s: &str| {
        s.trim().parse::<u64>().map_err(|_| GridError::NotASeed {
            arg: arg.to_string(),
            value: s.trim().to_string(),
        })
    };
    let too_large = |seed: u64| GridError::SeedTooLarge {
        arg: arg.to_string(),
        seed,
    };
    let mut seeds = Vec::new();
    for part in arg.split(',') {
        let (lo, hi) = if let Some((a, b)) = part.split_once("..=") {
            let hi = num(b)?;
            let hi = hi.checked_add(1).ok_or_else(|| too_large(hi))?;
            (num(a)?, hi)
        } else if let Some((a, b)) = part.split_once("..") {
            (num(a)?, num(b)?)
        } else {
            let s = num(part)?;
            let next = s.checked_add(1).ok_or_else(|| too_large(s))?;
            (s, next)
        };
        if lo >= hi {
            return Err(GridError::EmptyRange {
                arg: arg.to_string(),
                part: part.trim().to_string(),
            });
        }
        if hi - lo > MAX_POINTS as u64 || seeds.len() + ((hi - lo) as usize) > MAX_POINTS {
            return Err(GridError::TooManySeeds {
                arg: arg.to_string(),
            });
        }
        seeds.extend(lo..hi);
    }
    seeds.sort_unstable();
    let n = seeds.len();
    seeds.dedup();
    if seeds.len() != n {
        return Err(GridError::SeedTwice {
            arg: arg.to_string(),
        });
    }
    Ok(seeds)
}

/// Splits `v1,v2,...` at commas outside brackets, braces and quotes, so array values
/// (`task.r=[0.01],[0.1]`) work.
fn split_values(s: &str) -> Vec<String> {
    let (mut out, mut cur, mut depth, mut quote) = (Vec::new(), String::new(), 0i32, None);
    for c in s.chars() {
        match (quote, c) {
            (Some(q), _) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => depth -= 1,
            (None, ',') if depth <= 0 => {
                out.push(std::mem::take(&mut cur).trim().to_string());
                continue;
            }
            _ => {}
        }
        cur.push(c);
    }
    out.push(cur.trim().to_string());
    out
}

/// Parses one `--grid key.path=v1,v2,...`.
///
/// # Errors
/// A [`GridError`] naming the argument: no `=`, an empty key or value, the seed key, a
/// repeated value.
pub fn parse_axis(arg: &str) -> Result<Axis, GridError> {
    let arg_ = || arg.to_string();
    let (key, values) = arg
        .split_once('=')
        .ok_or_else(|| GridError::NoValues { arg: arg_() })?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(|p| p.trim().is_empty()) {
        return Err(GridError::EmptyKey { arg: arg_() });
    }
    if key == "experiment.seed" {
        return Err(GridError::SeedAxis { arg: arg_() });
    }
    let values = split_values(values);
    if values.iter().any(String::is_empty) {
        return Err(GridError::EmptyValue { arg: arg_() });
    }
    let mut sorted = values.clone();
    sorted.sort();
    sorted.dedup();
    if sorted.len() != values.len() {
        return Err(GridError::ValueTwice { arg: arg_() });
    }
    Ok(Axis {
        key: key.to_string(),
        values,
    })
}

/// Puts `axes` in canonical order (module doc); refuses a key given twice.
///
/// # Errors
/// [`GridError::KeyTwice`].
pub fn canonical(mut axes: Vec<Axis>) -> Result<Vec<Axis>, GridError> {
    axes.sort_by(|a, b| a.key.cmp(&b.key));
    if let Some(w) = axes.windows(2).find(|w| w[0].key == w[1].key) {
        return Err(GridError::KeyTwice {
            key: w[0].key.clone(),
        });
    }
    for axis in &mut axes {
        let numbers: Option<Vec<f64>> = axis.values.iter().map(|v| v.parse().ok()).collect();
        match numbers {
            Some(_) => axis.values.sort_by(|a, b| {
                let (x, y): (f64, f64) = (a.parse().unwrap_or(0.0), b.parse().unwrap_or(0.0));
                x.total_cmp(&y).then_with(|| a.cmp(b))
            }),
            None => axis.values.sort(),
        }
    }
    Ok(axes)
}

/// Every point of `seeds` × `axes` in canonical order (axes already canonical).
///
/// # Errors
/// [`GridError::TooManyPoints`]: more than [`MAX_POINTS`] points.
pub fn points(seeds: &[u64], axes: &[Axis]) -> Result<Vec<Point>, GridError> {
    let total = axes
        .iter()
        .try_fold(seeds.len(), |n, a| n.checked_mul(a.values.len()))
        .filter(|&n| n <= MAX_POINTS)
        .ok_or(GridError::TooManyPoints)?;
    let mut out = Vec::with_capacity(total);
    let mut index = vec![0usize; axes.len()];
    loop {
        let values: Vec<String> = axes
            .iter()
            .zip(&index)
            .map(|(a, &i)| a.values[i].clone())
            .collect();
        for &seed in seeds {
            out.push(Point {
                seed,
                values: values.clone(),
            });
        }
        // Odometer over the axes, last axis fastest.
        let mut k = axes.len();
        loop {
            if k == 0 {
                return Ok(out);
            }
            k -= 1;
            index[k] += 1;
            if index[k] < axes[k].values.len() {
                break;
            }
            index[k] = 0;
        }
    }
}

/// Escapes a name part: letters, digits and `._+-` stay, anything else is `%XX`.
fn escape(s: &str) -> String {
    let mut out = String::new();
    for b in s.bytes() {
        if b.is_ascii_alphanumeric() || b"._+-".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

/// The point's folder name: `seed=0,dad.iterations=5` (keys and values escaped, so it is
/// one safe path component; names over 200 bytes are cut and end in a hash of the rest).
pub fn dir_name(point: &Point, axes: &[Axis]) -> String {
    let mut name = format!("seed={}", point.seed);
    for (axis, value) in axes.iter().zip(&point.values) {
        name.push_str(&format!(",{}={}", escape(&axis.key), escape(value)));
    }
    if name.len() > 200 {
        let hash = crate::config::validate::fnv1a(name.as_bytes());
        name.truncate(180);
        name.push_str(&format!("~{hash:016x}"));
    }
    name
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_range_is_half_open_like_rust() {
        assert_eq!(parse_seeds("0..4").unwrap(), vec![0, 1, 2, 3]);
        assert_eq!(parse_seeds("2..=3").unwrap(), vec![2, 3]);
        assert_eq!(parse_seeds("7").unwrap(), vec![7]);
        assert_eq!(parse_seeds("5,0..2").unwrap(), vec![0, 1, 5]);
        for bad in ["4..4", "3..1", "a..3", "0..2,1", "", "-1..3"] {
            let e = parse_seeds(bad).unwrap_err().to_string();
            assert!(e.starts_with("--seeds"), "{bad}: {e}");
        }
    }

    #[test]
    fn grid_errors_read_as_one_line_naming_the_argument() {
        for (arg, expected) in [
            ("0..x", "--seeds 0..x: \"x\" is not a non-negative integer"),
            (
                "18446744073709551615",
                "--seeds 18446744073709551615: seed 18446744073709551615 too large",
            ),
            (
                "3..1",
                "--seeds 3..1: \"3..1\" is empty (A..B runs A to B-1)",
            ),
            ("0..1000000", "--seeds 0..1000000: more than 100000 seeds"),
        ] {
            assert_eq!(parse_seeds(arg).unwrap_err().to_string(), expected);
        }
        assert_eq!(
            parse_axis("a.b=1,1").unwrap_err().to_string(),
            "--grid a.b=1,1: a value is listed twice"
        );
        assert_eq!(
            GridError::TooManyPoints.to_string(),
            "the sweep has more than 100000 points"
        );
    }

    #[test]
    fn grid_values_split_outside_brackets() {
        let a = parse_axis("task.r=[0.01],[0.1, 0.2]").unwrap();
        assert_eq!(a.values, ["[0.01]", "[0.1, 0.2]"]);
        assert!(parse_axis("dad.iterations=5,5").is_err());
        assert!(parse_axis("dad.iterations").is_err());
        assert!(parse_axis("=1,2").is_err());
        assert!(parse_axis("experiment.seed=1,2").is_err());
        assert!(parse_axis("dad.iterations=5,").is_err());
    }

    #[test]
    fn canonical_order_ignores_argument_order_and_sorts_numbers_numerically() {
        let a = vec![
            parse_axis("dad.iterations=10,5").unwrap(),
            parse_axis("dad.validation=train,holdout").unwrap(),
        ];
        let b = vec![
            parse_axis("dad.validation=holdout,train").unwrap(),
            parse_axis("dad.iterations=5,10").unwrap(),
        ];
        let (a, b) = (canonical(a).unwrap(), canonical(b).unwrap());
        assert_eq!(a, b);
        assert_eq!(a[0].values, ["5", "10"]);
        let p = points(&[0, 1], &a).unwrap();
        assert_eq!(p.len(), 8);
        assert_eq!(
            dir_name(&p[0], &a),
            "seed=0,dad.iterations=5,dad.validation=holdout"
        );
        assert_eq!(
            dir_name(&p[1], &a),
            "seed=1,dad.iterations=5,dad.validation=holdout"
        );
        assert_eq!(
            dir_name(&p[2], &a),
            "seed=0,dad.iterations=5,dad.validation=train"
        );
        assert_eq!(
            dir_name(&p[7], &a),
            "seed=1,dad.iterations=10,dad.validation=train"
        );
        assert!(canonical(vec![a[0].clone(), a[0].clone()]).is_err());
    }

    #[test]
    fn folder_names_are_one_safe_component_and_distinct() {
        let axes = vec![parse_axis("task.q=[1, 2],\"a/b\"").unwrap()];
        let names: Vec<String> = points(&[0], &axes)
            .unwrap()
            .iter()
            .map(|p| dir_name(p, &axes))
            .collect();
        for n in &names {
            assert!(
                !n.contains('/') && !n.contains(' ') && !n.contains('"'),
                "{n}"
            );
        }
        assert_ne!(names[0], names[1]);
        let long = vec![Axis {
            key: "k".into(),
            values: vec!["x".repeat(300), format!("{}y", "x".repeat(299))],
        }];
        let p = points(&[0], &long).unwrap();
        let (a, b) = (dir_name(&p[0], &long), dir_name(&p[1], &long));
        assert!(a.len() <= 200 && b.len() <= 200);
        assert_ne!(a, b);
    }

    #[test]
    fn too_many_points_is_an_error_not_an_allocation() {
        let axes: Vec<Axis> = (0..6)
            .map(|i| Axis {
                key: format!("k{i}"),
                values: (0..20).map(|v| v.to_string()).collect(),
            })
            .collect();
        assert!(points(&[0], &axes).is_err());
    }
}
