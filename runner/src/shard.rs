//! `--shard K/N` and `--shard auto`: which part of the sorted run list this process runs.
//! Run i (0-based, in run order: files by scenario name, a sweep's variants in expansion
//! order) belongs to shard `i mod N + 1`, so
//! shards are balanced and stable. `auto` reads the index from the scheduler's environment:
//!
//! | scheduler | index | count |
//! |---|---|---|
//! | any (GitHub Actions matrix, scripts) | `STEWART_SHARD=K/N` | in it |
//! | Slurm job array | `SLURM_ARRAY_TASK_ID` − `SLURM_ARRAY_TASK_MIN` | `SLURM_ARRAY_TASK_COUNT`, or `MAX − MIN + 1` |
//! | Kubernetes Indexed Job | `JOB_COMPLETION_INDEX` (0-based) | `--shard-count`, or `STEWART_SHARD_COUNT` |

/// A shard as given on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShardArg {
    /// Shard K of N, 1-based.
    Fixed { k: usize, n: usize },
    /// From the environment.
    Auto,
}

/// A `--shard` that names no shard, or an environment that does not say which.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    #[error("`{text}` is not K/N with 1 ≤ K ≤ N (e.g. 1/4), nor `auto`")]
    NotKn { text: String },
    #[error("`{text}`: the shard count N is at least 1 (e.g. 1/4)")]
    NoShards { text: String },
    #[error("`{text}`: there is no shard {k} of {n}; K runs from 1 to N: --shard 1/{n} … {n}/{n}")]
    NoSuchShard { text: String, k: usize, n: usize },
    #[error("STEWART_SHARD: {0}")]
    StewartShard(Box<ShardError>),
    #[error("{name}={value} is not a whole number")]
    NotANumber { name: String, value: String },
    #[error("SLURM_ARRAY_TASK_ID is set but neither SLURM_ARRAY_TASK_COUNT nor SLURM_ARRAY_TASK_MAX is; give --shard-count N")]
    SlurmCount,
    #[error("SLURM_ARRAY_TASK_ID={id} is outside the array ({n} tasks from {min}); use a contiguous array such as --array=0-{}", n.saturating_sub(1))]
    SlurmOutside { id: usize, n: usize, min: usize },
    #[error("JOB_COMPLETION_INDEX is set but the shard count is not: give --shard-count N (the Job's `completions`) or set STEWART_SHARD_COUNT")]
    JobCount,
    #[error("the shard count {n} is more than the limit of {MAX_SHARDS} (scenarios/README.md, \"Limits\"): `stewart-run merge` takes at most {MAX_SHARDS} shard directories; shard the batch into fewer parts")]
    TooMany { n: usize },
    #[error("JOB_COMPLETION_INDEX={index} is not below the shard count {n}")]
    JobIndex { index: usize, n: usize },
    #[error("--shard auto: no shard index in the environment; set STEWART_SHARD=K/N (e.g. in a GitHub Actions matrix), or run as a Slurm job array (SLURM_ARRAY_TASK_ID) or a Kubernetes Indexed Job (JOB_COMPLETION_INDEX with --shard-count N); or give --shard K/N")]
    NoIndex,
}

/// Parses `K/N` (1 ≤ K ≤ N) or `auto`.
pub fn parse_shard_arg(text: &str) -> Result<ShardArg, ShardError> {
    if text == "auto" {
        return Ok(ShardArg::Auto);
    }
    parse_fixed(text).map(|(k, n)| ShardArg::Fixed { k, n })
}

fn parse_fixed(text: &str) -> Result<(usize, usize), ShardError> {
    let usage = || ShardError::NotKn {
        text: text.to_string(),
    };
    let (k, n) = text.split_once('/').ok_or_else(usage)?;
    let k: usize = k.trim().parse().map_err(|_| usage())?;
    let n: usize = n.trim().parse().map_err(|_| usage())?;
    if n == 0 {
        return Err(ShardError::NoShards {
            text: text.to_string(),
        });
    }
    if k == 0 || k > n {
        return Err(ShardError::NoSuchShard {
            text: text.to_string(),
            k,
            n,
        });
    }
    Ok((k, n))
}

/// The most shards one batch may be cut into: `merge` reads every shard's directory.
pub const MAX_SHARDS: usize = 10_000;

/// Resolves `auto` with `env` (a lookup such as `std::env::var`); `count` is `--shard-count`.
/// Returns `(K, N)`, 1-based, N at most [`MAX_SHARDS`].
pub fn resolve(
    arg: ShardArg,
    count: Option<usize>,
    env: impl Fn(&str) -> Option<String>,
) -> Result<(usize, usize), ShardError> {
    let (k, n) = resolve_index(arg, count, env)?;
    if n > MAX_SHARDS {
        return Err(ShardError::TooMany { n });
    }
    Ok((k, n))
}

/// [`resolve`] before the count limit.
fn resolve_index(
    arg: ShardArg,
    count: Option<usize>,
    env: impl Fn(&str) -> Option<String>,
) -> Result<(usize, usize), ShardError> {
    if let ShardArg::Fixed { k, n } = arg {
        return Ok((k, n));
    }
    let number = |name: &str| -> Result<Option<usize>, ShardError> {
        match env(name) {
            None => Ok(None),
            Some(v) => v
                .trim()
                .parse()
                .map(Some)
                .map_err(|_| ShardError::NotANumber {
                    name: name.to_string(),
                    value: v,
                }),
        }
    };
    if let Some(text) = env("STEWART_SHARD") {
        return parse_fixed(&text).map_err(|e| ShardError::StewartShard(Box::new(e)));
    }
    if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
        let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let n = match (
            count,
            number("SLURM_ARRAY_TASK_COUNT")?,
            number("SLURM_ARRAY_TASK_MAX")?,
        ) {
            (Some(n), _, _) | (None, Some(n), _) => n,
            (None, None, Some(max)) if max >= min => max - min + 1,
            _ => return Err(ShardError::SlurmCount),
        };
        if id < min || id - min >= n {
            return Err(ShardError::SlurmOutside { id, n, min });
        }
        return Ok((id - min + 1, n));
    }
    if let Some(index) = number("JOB_COMPLETION_INDEX")? {
        let n = match count.or(number("STEWART_SHARD_COUNT")?) {
            Some(n) if n > 0 => n,
            _ => return Err(ShardError::JobCount),
        };
        if index >= n {
            return Err(ShardError::JobIndex { index, n });
        }
        return Ok((index + 1, n));
    }
    Err(ShardError::NoIndex)
}

/// Whether run `index` (0-based, in run order) belongs to shard `k` of `n`.
pub fn owns(index: u64, k: usize, n: usize) -> bool {
    index % n as u64 == k as u64 - 1
}

/// The runs of shard `k` of `n` of a plan, made on demand: position `j` is run `k − 1 + j·n`.
pub struct ShardRuns<'a> {
    plan: &'a stewart_scenario::sweep::Plan,
    first: u64,
    step: u64,
    len: u64,
}

impl<'a> ShardRuns<'a> {
    pub fn new(plan: &'a stewart_scenario::sweep::Plan, k: usize, n: usize) -> ShardRuns<'a> {
        let (first, step) = (k as u64 - 1, n as u64);
        let len = plan.len().saturating_sub(first).div_ceil(step);
        ShardRuns {
            plan,
            first,
            step,
            len,
        }
    }

    /// Number of runs in the shard.
    pub fn len(&self) -> u64 {
        self.len
    }

    /// The shard's run at `position` (`< len()`).
    pub fn item(&self, position: u64) -> stewart_scenario::sweep::RunItem {
        let index = self.first + position * self.step;
        debug_assert!(owns(index, self.first as usize + 1, self.step as usize));
        self.plan.item(index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(pairs: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |name| {
            pairs
                .iter()
                .find(|(k, _)| *k == name)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn fixed_shards_parse_and_partition() {
        assert_eq!(parse_shard_arg("2/4"), Ok(ShardArg::Fixed { k: 2, n: 4 }));
        assert_eq!(parse_shard_arg("auto"), Ok(ShardArg::Auto));
        for bad in ["0/4", "5/4", "4", "a/b", "1/0"] {
            assert!(parse_shard_arg(bad).is_err(), "{bad}");
        }
        // Every run in exactly one shard.
        for i in 0..20 {
            assert_eq!((1..=3).filter(|&k| owns(i, k, 3)).count(), 1);
        }
    }

    #[test]
    fn auto_reads_each_scheduler_convention() {
        let auto = |pairs: &[(&str, &str)], count| resolve(ShardArg::Auto, count, env(pairs));
        assert_eq!(auto(&[("STEWART_SHARD", "3/5")], None), Ok((3, 5)));
        assert_eq!(
            auto(
                &[
                    ("SLURM_ARRAY_TASK_ID", "2"),
                    ("SLURM_ARRAY_TASK_COUNT", "4")
                ],
                None
            ),
            Ok((3, 4))
        );
        assert_eq!(
            auto(
                &[
                    ("SLURM_ARRAY_TASK_ID", "7"),
                    ("SLURM_ARRAY_TASK_MIN", "5"),
                    ("SLURM_ARRAY_TASK_MAX", "8")
                ],
                None
            ),
            Ok((3, 4))
        );
        assert_eq!(auto(&[("JOB_COMPLETION_INDEX", "0")], Some(3)), Ok((1, 3)));
        assert_eq!(
            auto(
                &[("JOB_COMPLETION_INDEX", "2"), ("STEWART_SHARD_COUNT", "3")],
                None
            ),
            Ok((3, 3))
        );
        assert!(auto(&[("JOB_COMPLETION_INDEX", "3")], Some(3))
            .unwrap_err()
            .to_string()
            .contains("not below"));
        assert!(auto(&[("JOB_COMPLETION_INDEX", "0")], None)
            .unwrap_err()
            .to_string()
            .contains("--shard-count"));
        assert!(auto(&[("SLURM_ARRAY_TASK_ID", "1")], None)
            .unwrap_err()
            .to_string()
            .contains("SLURM_ARRAY_TASK_COUNT"));
        assert!(auto(&[], None)
            .unwrap_err()
            .to_string()
            .contains("no shard index"));
        assert!(auto(&[("SLURM_ARRAY_TASK_ID", "x")], None)
            .unwrap_err()
            .to_string()
            .contains("whole number"));
    }
}
