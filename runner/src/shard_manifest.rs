//! shard.json: what a `--shard K/N` run leaves next to its summary.json so that `merge` can tell
//! a whole batch from a partial or mixed one. It names the batch (the scenario files, each with
//! its length and CRC-32, the target and the number of runs), the shard (K of N), the attempt
//! (a Slurm requeue or a GitHub re-run counts up) and whether the shard finished. The shard
//! writes it when it starts (`running`) and again once summary.json, junit.xml and sweeps.md are
//! written (`complete`); an attempt that finds another attempt's manifest at its end marks the
//! shard `overlapped` (two attempts wrote the directory at once: the output directory's lock
//! prevents that wherever `flock` is shared between the nodes, this catches it where not). [`check_batch`] is merge's
//! test of the manifests it is given.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub const FILE: &str = "shard.json";

/// One scenario file of the batch.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileId {
    pub path: String,
    pub bytes: u64,
    pub crc32: String,
}

/// What makes two shards parts of the same batch.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct BatchId {
    pub target: String,
    pub runs: u64,
    pub files: Vec<FileId>,
}

impl BatchId {
    /// Reads and checksums `files` (the expanded scenario arguments).
    pub fn of(files: &[PathBuf], target: &str, runs: u64) -> std::io::Result<BatchId> {
        let files = files
            .iter()
            .map(|path| {
                let bytes = std::fs::read(path)?;
                Ok(FileId {
                    path: path.display().to_string(),
                    bytes: bytes.len() as u64,
                    crc32: format!("{:08x}", crc32fast::hash(&bytes)),
                })
            })
            .collect::<std::io::Result<_>>()?;
        Ok(BatchId {
            target: target.to_string(),
            runs,
            files,
        })
    }

    /// A short name of the batch for messages: the CRC-32 of its description.
    pub fn fingerprint(&self) -> String {
        let text = serde_json::to_string(self).expect("plain data");
        format!("{:08x}", crc32fast::hash(text.as_bytes()))
    }

    /// How `other` differs from this batch, in words (`mine` and `theirs` name the two).
    fn difference(&self, other: &BatchId, mine_name: &str, theirs_name: &str) -> String {
        let mut parts = Vec::new();
        if self.target != other.target {
            parts.push(format!("target {} vs {}", self.target, other.target));
        }
        let paths = |b: &BatchId| -> BTreeMap<String, String> {
            b.files
                .iter()
                .map(|f| (f.path.clone(), f.crc32.clone()))
                .collect()
        };
        let (mine, theirs) = (paths(self), paths(other));
        let only = |a: &BTreeMap<String, String>, b: &BTreeMap<String, String>| {
            a.keys()
                .filter(|p| !b.contains_key(*p))
                .cloned()
                .collect::<Vec<_>>()
        };
        let changed: Vec<String> = mine
            .iter()
            .filter(|(p, crc)| theirs.get(*p).is_some_and(|c| c != *crc))
            .map(|(p, _)| p.clone())
            .collect();
        for (what, list) in [
            (format!("files only in {mine_name}"), only(&mine, &theirs)),
            (format!("files only in {theirs_name}"), only(&theirs, &mine)),
            ("files changed".to_string(), changed),
        ] {
            if !list.is_empty() {
                let shown = list.len().min(5);
                let more = match list.len() - shown {
                    0 => String::new(),
                    rest => format!(" and {rest} more"),
                };
                parts.push(format!("{what}: {}{more}", list[..shown].join(", ")));
            }
        }
        if parts.is_empty() {
            parts.push(format!("{} vs {} runs", self.runs, other.runs));
        }
        parts.join("; ")
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum State {
    Running,
    Complete,
    Overlapped,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Manifest {
    pub tool_version: String,
    pub git_revision: String,
    /// Shard K of N, 1-based.
    pub k: usize,
    pub n: usize,
    /// 1 for the first run of the shard, 2 after one Slurm requeue or GitHub re-run, …
    pub attempt: u32,
    /// The scheduler's name of the job (Slurm `JOBID_TASKID`, GitHub run id), when there is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub job: Option<String>,
    /// Unique to one process: tells two attempts with the same number apart.
    pub attempt_id: String,
    pub state: State,
    /// The attempts that wrote the directory at once (state `overlapped`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub overlapping: Vec<u32>,
    /// Runs in this shard.
    pub runs: u64,
    pub batch: BatchId,
}

/// The attempt number and job name from the scheduler's environment.
fn attempt_of(env: &impl Fn(&str) -> Option<String>) -> (u32, Option<String>) {
    let number = |name: &str| env(name).and_then(|v| v.trim().parse::<u32>().ok());
    if let Some(task) = env("SLURM_ARRAY_TASK_ID").or_else(|| env("SLURM_JOB_ID")) {
        let job = match env("SLURM_ARRAY_JOB_ID") {
            Some(array) => format!("{array}_{task}"),
            None => task,
        };
        let restarts = number("SLURM_RESTART_COUNT").unwrap_or(0);
        return (restarts.saturating_add(1), Some(job));
    }
    if let Some(run) = env("GITHUB_RUN_ID") {
        return (number("GITHUB_RUN_ATTEMPT").unwrap_or(1), Some(run));
    }
    (1, None)
}

fn write(dir: &Path, manifest: &Manifest) -> std::io::Result<()> {
    let mut text = serde_json::to_string_pretty(manifest).expect("plain data");
    text.push('\n');
    stewart_scenario::atomic_file::write(&dir.join(FILE), text)
}

/// A shard directory's manifest that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum ManifestError {
    #[error("{}: error: cannot read: {source}\n  help: {} is not the output of a `stewart-run --shard` run, or its shard never started; rerun that shard", dir.join(FILE).display(), dir.display())]
    Read {
        dir: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: error: not a stewart-run shard.json: {source}", dir.join(FILE).display())]
    Parse {
        dir: PathBuf,
        source: serde_json::Error,
    },
}

/// The largest shard.json, bytes (256 MiB: it lists the batch's scenario files, up to one per
/// run).
pub const MAX_MANIFEST_BYTES: u64 = 256 << 20;

/// Reads `dir/shard.json` (at most [`MAX_MANIFEST_BYTES`]).
pub fn read(dir: &Path) -> Result<Manifest, ManifestError> {
    let text = stewart_scenario::input_file::read_text(
        &dir.join(FILE),
        MAX_MANIFEST_BYTES,
        "a shard.json",
    )
    .map_err(|source| ManifestError::Read {
        dir: dir.to_path_buf(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|source| ManifestError::Parse {
        dir: dir.to_path_buf(),
        source,
    })
}

/// The manifest of the shard this process runs.
pub struct ShardManifest {
    dir: PathBuf,
    manifest: Manifest,
}

impl ShardManifest {
    /// Writes `dir/shard.json` as `running` (before anything else in `dir` is written).
    pub fn start(
        dir: &Path,
        batch: BatchId,
        (k, n): (usize, usize),
        runs: u64,
        env: impl Fn(&str) -> Option<String>,
    ) -> std::io::Result<ShardManifest> {
        let (attempt, job) = attempt_of(&env);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let manifest = Manifest {
            tool_version: env!("CARGO_PKG_VERSION").to_string(),
            git_revision: stewart_scenario::build_info::GIT_REVISION.to_string(),
            k,
            n,
            attempt,
            job,
            attempt_id: format!("{}-{nanos}", std::process::id()),
            state: State::Running,
            overlapping: Vec::new(),
            runs,
            batch,
        };
        write(dir, &manifest)?;
        Ok(ShardManifest {
            dir: dir.to_path_buf(),
            manifest,
        })
    }

    /// Marks the shard `complete`, or `overlapped` when another attempt has written the
    /// manifest since this one started.
    pub fn finish(mut self) -> std::io::Result<()> {
        match read(&self.dir) {
            Ok(on_disk) if on_disk.attempt_id == self.manifest.attempt_id => {
                self.manifest.state = State::Complete;
            }
            Ok(on_disk) => {
                let mut attempts = on_disk.overlapping;
                attempts.extend([on_disk.attempt, self.manifest.attempt]);
                attempts.sort_unstable();
                attempts.dedup();
                self.manifest.state = State::Overlapped;
                self.manifest.overlapping = attempts;
            }
            Err(e) => return Err(std::io::Error::other(e)),
        }
        write(&self.dir, &self.manifest)
    }
}

/// Why the shards given to `merge` are not every shard of one batch, each once and finished; the
/// message names the shard and what to do. A shard is described as `DIR (shard K/N of batch
/// FINGERPRINT)`; `rerun` is the command that reruns it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BatchError {
    #[error("error: no shard directories given")]
    NoShards,
    /// `which` says which shards differ, `difference` how their batches do.
    #[error("error: {which} ({difference})\n  help: merge the shards of one batch only: run every shard on the same scenario files and target")]
    MixedBatches { which: String, difference: String },
    #[error("error: the shards disagree on the count: {first} and {other}\n  help: run every shard of a batch with the same N: --shard K/N, the Slurm --array size (SLURM_ARRAY_TASK_COUNT), the matrix size in STEWART_SHARD=K/N, or --shard-count N; then merge the N directories")]
    CountDisagrees { first: String, other: String },
    #[error("error: more than one shard directory holds shard {k}/{n}: {} and {}\n  help: merge each shard once", first.display(), second.display())]
    DuplicateShard {
        k: usize,
        n: usize,
        first: PathBuf,
        second: PathBuf,
    },
    /// `job` is empty or `, job ID`.
    #[error("{}: error: shard {k}/{n} (attempt {attempt}{job}) did not finish: it failed, was cancelled or requeued and stopped, or is still running\n  help: {rerun}", dir.display())]
    NotFinished {
        dir: PathBuf,
        k: usize,
        n: usize,
        attempt: u32,
        job: String,
        rerun: String,
    },
    #[error("{}: error: shard {k}/{n} was written by two attempts at once (attempts {}{job}); its files may mix them\n  help: {rerun}", dir.display(), attempts.iter().map(u32::to_string).collect::<Vec<_>>().join(" and "))]
    Overlapped {
        dir: PathBuf,
        k: usize,
        n: usize,
        attempts: Vec<u32>,
        job: String,
        rerun: String,
    },
    /// `missing` lists the absent shards as `K/N`; `files` is the batch's number of scenario files.
    #[error("error: shard {} missing: the {given} directories given hold {given} of the {n} shards of batch {fingerprint}\n  help: a task that never ran leaves no directory; run each missing shard with the other shards' options, e.g. `stewart-run --shard {} --out DIR FILES` (FILES: the {files} scenario file(s) in any shard.json; on Slurm inside `sbatch --wrap`), and merge all {n} directories", missing.join(", "), missing.first().map_or("K/N", String::as_str))]
    Missing {
        missing: Vec<String>,
        given: usize,
        n: usize,
        fingerprint: String,
        files: usize,
    },
}

/// Checks that `shards` (directory, manifest) are every shard of one batch, each once and
/// finished. Returns notes (shards that ran more than once) or the first problem.
pub fn check_batch(shards: &[(PathBuf, Manifest)]) -> Result<Vec<String>, BatchError> {
    let Some(_) = shards.first() else {
        return Err(BatchError::NoShards);
    };
    let describe = |(dir, m): &(PathBuf, Manifest)| {
        format!(
            "{} (shard {}/{} of batch {})",
            dir.display(),
            m.k,
            m.n,
            m.batch.fingerprint()
        )
    };
    // The batch most directories belong to; the others are foreign.
    let mut batches: Vec<(&BatchId, Vec<&(PathBuf, Manifest)>)> = Vec::new();
    for shard in shards {
        match batches.iter_mut().find(|(b, _)| **b == shard.1.batch) {
            Some((_, members)) => members.push(shard),
            None => batches.push((&shard.1.batch, vec![shard])),
        }
    }
    batches.sort_by_key(|(_, members)| std::cmp::Reverse(members.len()));
    if batches.len() > 1 {
        let (batch, members) = &batches[0];
        let (other, foreign) = &batches[1];
        let which = if members.len() > foreign.len() {
            format!(
                "{} is from another batch than {}",
                foreign
                    .iter()
                    .map(|s| describe(s))
                    .collect::<Vec<_>>()
                    .join(", "),
                describe(members[0])
            )
        } else {
            format!(
                "the shards are from {} batches: {} and {}",
                batches.len(),
                describe(members[0]),
                describe(foreign[0])
            )
        };
        return Err(BatchError::MixedBatches {
            which,
            difference: batch.difference(
                other,
                &members[0].0.display().to_string(),
                &foreign[0].0.display().to_string(),
            ),
        });
    }
    let n = shards[0].1.n;
    if let Some(other) = shards.iter().find(|s| s.1.n != n) {
        return Err(BatchError::CountDisagrees {
            first: describe(&shards[0]),
            other: describe(other),
        });
    }
    let mut by_k: BTreeMap<usize, &(PathBuf, Manifest)> = BTreeMap::new();
    for shard in shards {
        if let Some(first) = by_k.insert(shard.1.k, shard) {
            return Err(BatchError::DuplicateShard {
                k: shard.1.k,
                n,
                first: first.0.clone(),
                second: shard.0.clone(),
            });
        }
    }
    let mut notes = Vec::new();
    for (dir, m) in shards {
        let job = m
            .job
            .as_ref()
            .map_or(String::new(), |j| format!(", job {j}"));
        let rerun = format!(
            "rerun it with the other shards' options, e.g. `stewart-run --shard {k}/{n} --out {dir} FILES` (FILES: the {files} scenario file(s) in its shard.json; on Slurm inside `sbatch --wrap`), then merge again",
            k = m.k,
            files = m.batch.files.len(),
            dir = dir.display()
        );
        match m.state {
            State::Running => {
                return Err(BatchError::NotFinished {
                    dir: dir.clone(),
                    k: m.k,
                    n,
                    attempt: m.attempt,
                    job,
                    rerun,
                })
            }
            State::Overlapped => {
                return Err(BatchError::Overlapped {
                    dir: dir.clone(),
                    k: m.k,
                    n,
                    attempts: m.overlapping.clone(),
                    job,
                    rerun,
                })
            }
            State::Complete if m.attempt > 1 => notes.push(format!(
                "note: {}: shard {}/{n} ran {} times (requeued or re-run{job}); its last attempt finished and is merged",
                dir.display(),
                m.k,
                m.attempt
            )),
            State::Complete => {}
        }
    }
    let missing: Vec<String> = (1..=n)
        .filter(|k| !by_k.contains_key(k))
        .map(|k| format!("{k}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(BatchError::Missing {
            missing,
            given: shards.len(),
            n,
            fingerprint: shards[0].1.batch.fingerprint(),
            files: shards[0].1.batch.files.len(),
        });
    }
    Ok(notes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn batch() -> BatchId {
        BatchId {
            target: "sim".to_string(),
            runs: 4,
            files: vec![FileId {
                path: "a.yaml".to_string(),
                bytes: 10,
                crc32: "00000007".to_string(),
            }],
        }
    }

    fn attempt(restarts: &'static str) -> impl Fn(&str) -> Option<String> {
        move |var| match var {
            "SLURM_ARRAY_JOB_ID" => Some("52".to_string()),
            "SLURM_ARRAY_TASK_ID" => Some("0".to_string()),
            "SLURM_RESTART_COUNT" => Some(restarts.to_string()),
            _ => None,
        }
    }

    fn shard(dir: &str, k: usize, n: usize) -> (PathBuf, Manifest) {
        let path = std::env::temp_dir().join(format!("check-batch-{}-{dir}", std::process::id()));
        std::fs::create_dir_all(&path).unwrap();
        ShardManifest::start(&path, batch(), (k, n), 2, attempt("0"))
            .unwrap()
            .finish()
            .unwrap();
        let manifest = read(&path).unwrap();
        let _ = std::fs::remove_dir_all(&path);
        (path, manifest)
    }

    #[test]
    fn check_batch_names_the_missing_and_the_duplicated_shards() {
        let (one, two, three) = (shard("a", 1, 3), shard("b", 2, 3), shard("c", 3, 3));
        assert_eq!(
            check_batch(&[one.clone(), two.clone(), three.clone()]),
            Ok(vec![])
        );
        match check_batch(&[one.clone(), three.clone()]) {
            Err(BatchError::Missing {
                missing, given, n, ..
            }) => {
                assert_eq!((missing, given, n), (vec!["2/3".to_string()], 2, 3));
            }
            other => panic!("not a missing shard: {other:?}"),
        }
        let again = (std::env::temp_dir().join("another-dir"), one.1.clone());
        match check_batch(&[one.clone(), two, again.clone(), three]) {
            Err(BatchError::DuplicateShard {
                k, first, second, ..
            }) => {
                assert_eq!((k, first, second), (1, one.0, again.0));
            }
            other => panic!("not a duplicated shard: {other:?}"),
        }
        assert_eq!(check_batch(&[]), Err(BatchError::NoShards));
    }

    #[test]
    fn an_attempt_that_finds_another_attempts_manifest_at_its_end_marks_the_shard_overlapped() {
        let dir = std::env::temp_dir().join(format!("shard-manifest-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let first = ShardManifest::start(&dir, batch(), (1, 2), 2, attempt("0")).unwrap();
        let second = ShardManifest::start(&dir, batch(), (1, 2), 2, attempt("1")).unwrap();
        second.finish().unwrap();
        assert_eq!(read(&dir).unwrap().state, State::Complete);
        first.finish().unwrap();
        let on_disk = read(&dir).unwrap();
        assert_eq!(on_disk.state, State::Overlapped);
        assert_eq!(on_disk.overlapping, vec![1, 2]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
