//! Shards: `--shard K/N` (1-based) runs the points whose index in the canonical point list
//! is K−1 modulo N (round-robin, so shards get similar mixes of grid values). Without
//! `--shard`, a Slurm job array's `SLURM_ARRAY_TASK_ID` and `SLURM_ARRAY_TASK_COUNT` (and
//! `SLURM_ARRAY_TASK_MIN`, so `--array=1-4` works as well as `--array=0-3`) pick the shard;
//! otherwise the whole sweep runs.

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
/// A one-line reason.
pub fn parse(arg: &str) -> Result<Shard, String> {
    let bad = || format!("--shard {arg}: expected K/N with 1 <= K <= N (e.g. 1/4)");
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
/// A malformed `--shard` or inconsistent Slurm variables.
pub fn resolve(
    arg: Option<&str>,
    env: impl Fn(&str) -> Option<String>,
) -> Result<(Shard, &'static str), String> {
    if let Some(a) = arg {
        return Ok((parse(a)?, "--shard"));
    }
    let (Some(id), Some(count)) = (env("SLURM_ARRAY_TASK_ID"), env("SLURM_ARRAY_TASK_COUNT"))
    else {
        return Ok((Shard::ALL, "no shard"));
    };
    let int = |name: &str, v: &str| {
        v.trim()
            .parse::<usize>()
            .map_err(|_| format!("{name}={v}: not a non-negative integer"))
    };
    let id = int("SLURM_ARRAY_TASK_ID", &id)?;
    let count = int("SLURM_ARRAY_TASK_COUNT", &count)?;
    let min = match env("SLURM_ARRAY_TASK_MIN") {
        Some(m) => int("SLURM_ARRAY_TASK_MIN", &m)?,
        None => 0,
    };
    if count == 0 || id < min || id - min >= count {
        return Err(format!(
            "SLURM_ARRAY_TASK_ID={id} with SLURM_ARRAY_TASK_MIN={min}, SLURM_ARRAY_TASK_COUNT={count}: \
             not a contiguous array; submit with --array=0-(N-1) or pass --shard K/N"
        ));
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
        assert!(resolve(None, stepped).is_err());
    }
}
