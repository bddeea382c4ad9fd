//! Shards: `--shard K/N` (1-based) runs the points whose index in the canonical point list
//! is K−1 modulo N (round-robin, so shards get similar mixes of grid values). Without
//! `--shard`, a Slurm job array's `SLURM_ARRAY_TASK_ID` and `SLURM_ARRAY_TASK_COUNT` (and
//! `SLURM_ARRAY_TASK_MIN`, so `--array=1-4` works as well as `--array=0-3`) pick the shard;
//! otherwise the whole sweep runs.

/// Why the shard to run could not be worked out (bad input).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// `--shard` is not `K/N` with 1 ≤ K ≤ N.
    #[error("--shard {arg}: expected K/N with 1 <= K <= N (e.g. 1/4)")]
    Syntax {
        /// The `--shard` argument.
        arg: String,
    },
    /// A Slurm array variable that is not a non-negative integer.
    #[error("{name}={value}: not a non-negative integer")]
    NotAnInteger {
        /// The variable, e.g. `SLURM_ARRAY_TASK_ID`.
        name: &'static str,
        /// Its value.
        value: String,
    },
    /// The Slurm array variables describe no contiguous array (a stepped `--array`, an id
    /// outside it, or a count of 0).
    #[error(
        "SLURM_ARRAY_TASK_ID={id} with SLURM_ARRAY_TASK_MIN={min}, SLURM_ARRAY_TASK_COUNT={count}: \
         not a contiguous array; submit with --array=0-(N-1) or pass --shard K/N"
    )]
    NotContiguous {
        /// `SLURM_ARRAY_TASK_ID`.
        id: usize,
        /// `SLURM_ARRAY_TASK_MIN` (0 when unset).
        min: usize,
        /// `SLURM_ARRAY_TASK_COUNT`.
        count: usize,
    },
}

/// Shard `k` of `n` (1 ≤ k ≤ n).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 1-based shard number.
    pub k: usize,
    /// Number of shards.
    pub n: usize,
}

impl Shard {
    /// The whole sweep.
    pub const ALL: Shard = Shard { k: 1, n: 1 };

    /// Whether point `index` (0-based, canonical order) belongs to this shard.
    pub fn contains(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

/// Parses `K/N`.
///
/// # Errors
/// [`ShardError::Syntax`].
pub fn parse(arg: &str) -> Result<Shard, ShardError> {
    let bad = || ShardError::Syntax {
        arg: arg.to_string(),
    };
    let (k, n) = arg.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if k == 0 || k > n {
        return Err(bad());
    }
    Ok(Shard { k, n })
}

/// The shard to run: `--shard` if given, else the Slurm array variables read through
/// `env`, else [`Shard::ALL`]. The second value says where it came from.
///
/// # Errors
/// A [`ShardError`]: a malformed `--shard` or inconsistent Slurm variables.
pub fn resolve(
    arg: Option<&str>,
    env: impl Fn(&str) -> Option<String>,
) -> Result<(Shard, &'static str), ShardError> {
    if let Some(a) = arg {
        return Ok((parse(a)?, "--shard"));
    }
    let (Some(id), Some(count)) = (env("SLURM_ARRAY_TASK_ID"), env("SLURM_ARRAY_TASK_COUNT"))
    else {
        return Ok((Shard::ALL, "no shard"));
    };
    let int = |name: &'static str, v: &str| {
        v.trim()
            .parse::<usize>()
            .map_err(|_| ShardError::NotAnInteger {
                name,
                value: v.to_string(),
            })
    };
    let id = int("SLURM_ARRAY_TASK_ID", &id)?;
    let count = int("SLURM_ARRAY_TASK_COUNT", &count)?;
    let min = match env("SLURM_ARRAY_TASK_MIN") {
        Some(m) => int("SLURM_ARRAY_TASK_MIN", &m)?,
        None => 0,
    };
    if count == 0 || id < min || id - min >= count {
        return Err(ShardError::NotContiguous { id, min, count });
    }
    Ok((
        Shard {
            k: id - min + 1,
            n: count,
        },
        "SLURM_ARRAY_TASK_ID",
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_points_round_robin() {
        let n = 3;
        let mut owner = vec![0; 10];
        for k in 1..=n {
            let s = Shard { k, n };
            for (i, o) in owner.iter_mut().enumerate() {
                if s.contains(i) {
                    *o += k;
                }
            }
        }
        assert_eq!(owner, [1, 2, 3, 1, 2, 3, 1, 2, 3, 1]);
    }

    #[test]
    fn parse_accepts_one_based_k_of_n_only() {
        assert_eq!(parse("2/4").unwrap(), Shard { k: 2, n: 4 });
        for bad in ["0/4", "5/4", "1", "a/b", "1/0", "-1/2"] {
            assert!(parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn slurm_variables_pick_the_shard_unless_shard_is_given() {
        let env = |vars: &'static [(&'static str, &'static str)]| {
            move |k: &str| {
                vars.iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| v.to_string())
            }
        };
        let array = env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(resolve(None, array).unwrap().0, Shard { k: 4, n: 4 });
        assert_eq!(resolve(Some("1/2"), array).unwrap().0, Shard { k: 1, n: 2 });
        let from_one = env(&[
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ]);
        assert_eq!(resolve(None, from_one).unwrap().0, Shard { k: 1, n: 4 });
        assert_eq!(resolve(None, env(&[])).unwrap().0, Shard::ALL);
        let stepped = env(&[
            ("SLURM_ARRAY_TASK_ID", "6"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(
            resolve(None, stepped).unwrap_err().to_string(),
            "SLURM_ARRAY_TASK_ID=6 with SLURM_ARRAY_TASK_MIN=0, SLURM_ARRAY_TASK_COUNT=4: \
             not a contiguous array; submit with --array=0-(N-1) or pass --shard K/N"
        );
        let bad = env(&[
            ("SLURM_ARRAY_TASK_ID", "x"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(
            resolve(None, bad).unwrap_err().to_string(),
            "SLURM_ARRAY_TASK_ID=x: not a non-negative integer"
        );
        assert_eq!(
            parse("0/4").unwrap_err().to_string(),
            "--shard 0/4: expected K/N with 1 <= K <= N (e.g. 1/4)"
        );
    }
}
