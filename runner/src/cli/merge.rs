//! `stewart-run merge <DIR>... --out <DIR>`: joins the outputs of shards (`--shard K/N`) into
//! what one unsharded run writes: summary.json (scenario entries byte for byte, in run order;
//! totals, `sweeps` and `law_comparison` recomputed), junit.xml (test cases in run order), sweeps.md, and
//! report.md / report.html with the paper and baseline sections (from the entries read back,
//! the shards' recordings and the scenario files). The exit code is that of the merged
//! verdicts and the baseline (0 all passed, 1 a failure, 2 an error or bad input). Before
//! reading anything it checks the shards' shard.json files (`shard_manifest`): one batch, every
//! shard 1..N once, each finished and holding the runs it says; otherwise it names the missing,
//! unfinished or foreign shard and exits 2. At most [`MAX_SHARDS`] directories, each summary.json
//! at most [`MAX_SUMMARY_BYTES`], and `--out` apart from every shard directory (exit 2 otherwise,
//! before anything is written).

use crate::cli::exit::{CliError, Outcome};
use crate::cli::output_error::OutputError;
use crate::shard::MAX_SHARDS;
use rayon::prelude::*;
use serde::Deserialize;
use serde_json::value::RawValue;
use std::path::{Path, PathBuf};
use stewart_exec::run_report::{ScenarioReport, Totals};
use stewart_report::junit::{self, JunitCounts};
use stewart_report::summary::{self, Head, Tail};

#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Output directories of the shards (each with shard.json, summary.json and junit.xml):
    /// every shard 1..N of one batch, each once and finished, or merge names the one that is
    /// missing, unfinished or foreign and exits 2.
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Where to write the merged summary.json, junit.xml, report.md, report.html, plots and
    /// sweeps.md (the shards' recordings are linked in, as one unsharded run has them).
    #[arg(long, default_value = "runs", value_name = "DIR")]
    pub out: PathBuf,
    /// Compare the merged batch with a regression baseline, as `stewart-run --baseline` does.
    #[arg(long, value_name = "FILE")]
    pub baseline: Option<PathBuf>,
    /// Paper claims to check (default: reports/paper_claims.yaml when it exists).
    #[arg(long, value_name = "FILE")]
    pub paper_claims: Option<PathBuf>,
}

#[derive(Deserialize)]
struct ShardSummary {
    tool_version: String,
    git_revision: String,
    scenarios: Vec<Box<RawValue>>,
}

/// One scenario entry: its raw text and the fields merging needs.
struct Entry<'a> {
    raw: &'a RawValue,
    /// Position in the run order (`sweep::run_order_key`).
    order: (String, u64),
    value: serde_json::Value,
    name: String,
}

/// The largest summary.json of one shard, bytes (1 GiB): merge holds every shard's in memory.
pub const MAX_SUMMARY_BYTES: u64 = 1 << 30;

/// Why `merge` stopped: the shards do not make one batch, or a file cannot be read or written.
/// Each message names the file or shard and, where there is one, what to do.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// More shard directories than a batch can have.
    #[error("error: {count} shard directories, more than the limit of {limit} (scenarios/README.md, \"Limits\")\n  help: shard the batch into at most {limit} parts (--shard K/N, N ≤ {limit})")]
    TooManyShards { count: usize, limit: usize },
    /// `--out` is, is inside or contains a shard directory; `apart` is a directory to suggest.
    #[error("{}: error: --out {relation} the shard directory {}: the merged files would replace or mix with the shard's own\n  help: give --out a directory apart from every shard directory{}", out.display(), dir.display(), example(apart.as_deref()))]
    OutOverlapsShard {
        out: PathBuf,
        relation: &'static str,
        dir: PathBuf,
        apart: Option<PathBuf>,
    },
    /// A shard's shard.json cannot be read.
    #[error(transparent)]
    Manifest(#[from] crate::shard_manifest::ManifestError),
    /// The shards are not every shard of one batch, each once and finished.
    #[error(transparent)]
    Batch(#[from] crate::shard_manifest::BatchError),
    /// A shard's summary.json cannot be read.
    #[error("{}: error: cannot read: {source}\n  help: give the --out directories of finished shards", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A shard's summary.json does not parse.
    #[error("{}: error: not a stewart-run summary.json: {source}", path.display())]
    NotASummary {
        path: PathBuf,
        source: serde_json::Error,
    },
    /// A summary.json holds another number of scenarios than its shard ran.
    #[error("{}: error: {found} scenarios, but its shard.json says shard {k}/{n} has {runs}\n  help: the directory was changed after its shard finished; rerun that shard", path.display())]
    RunsChanged {
        path: PathBuf,
        found: usize,
        k: usize,
        n: usize,
        runs: u64,
    },
    /// A scenario entry of a summary.json is not a JSON value.
    #[error("{0}")]
    EntryJson(#[source] serde_json::Error),
    /// One scenario is in two shards.
    #[error("error: scenario `{name}` is in more than one shard\n  help: merge the outputs of one sharded batch (--shard 1/N … N/N), each once")]
    DuplicateScenario { name: String },
    /// A scenario entry is not a report.
    #[error("error: scenario `{name}`: unreadable summary entry: {source}")]
    UnreadableEntry {
        name: String,
        source: serde_json::Error,
    },
    /// A scenario entry's `variant` is not a sweep variant.
    #[error("error: scenario `{name}`: unreadable `variant`: {source}")]
    UnreadableVariant {
        name: String,
        source: serde_json::Error,
    },
    /// `--out` cannot be created.
    #[error("{}: error: cannot create: {source}", out.display())]
    CreateOut {
        out: PathBuf,
        source: std::io::Error,
    },
    /// `--out` is locked by another run.
    #[error(transparent)]
    Lock(#[from] crate::out_lock::LockError),
    /// summary.json, junit.xml or the sweep section cannot be written.
    #[error(transparent)]
    Output(#[from] super::output_error::OutputError),
    /// A shard's recording cannot be linked or copied into `--out`.
    #[error("{}: error: cannot copy to {}: {source}", from.display(), to.display())]
    CopyRecording {
        from: PathBuf,
        to: PathBuf,
        source: std::io::Error,
    },
    /// The baseline or the paper claims cannot be loaded.
    #[error(transparent)]
    ReportInputs(#[from] stewart_report::error::InputsError),
    /// A report file cannot be written.
    #[error(transparent)]
    Report(#[from] stewart_report::error::ReportError),
}

/// `, e.g. --out DIR` for a suggested directory, else nothing.
fn example(apart: Option<&Path>) -> String {
    apart.map_or(String::new(), |dir| {
        format!(", e.g. --out {}", dir.display())
    })
}

fn read(path: &Path) -> Result<String, MergeError> {
    stewart_scenario::input_file::read_text(path, MAX_SUMMARY_BYTES, "a shard's summary.json")
        .map_err(|source| MergeError::Read {
            path: path.to_path_buf(),
            source,
        })
}

/// A merged batch with errors among its runs fails with them (counted in the line it prints).
pub fn execute(args: &MergeArgs) -> Result<Outcome, CliError> {
    let (totals, baseline_failed) = merge(args)?;
    if totals.errors > 0 {
        Err(CliError::Reported {
            count: totals.errors,
        })
    } else if totals.failed > 0 || baseline_failed {
        Ok(Outcome::Failed)
    } else {
        Ok(Outcome::Passed)
    }
}

/// The merged totals and whether the baseline comparison failed.
fn merge(args: &MergeArgs) -> Result<(Totals, bool), MergeError> {
    if args.dirs.len() > MAX_SHARDS {
        return Err(MergeError::TooManyShards {
            count: args.dirs.len(),
            limit: MAX_SHARDS,
        });
    }
    out_apart_from_shards(&args.out, &args.dirs)?;
    // Every shard of one batch, each once and finished (shard.json), before any file is read.
    let mut manifests = Vec::new();
    for dir in &args.dirs {
        manifests.push((dir.clone(), crate::shard_manifest::read(dir)?));
    }
    for note in crate::shard_manifest::check_batch(&manifests)? {
        eprintln!("{note}");
    }
    let mut texts = Vec::new();
    for dir in &args.dirs {
        texts.push((dir.join("summary.json"), read(&dir.join("summary.json"))?));
    }
    let mut summaries = Vec::new();
    for (path, text) in &texts {
        let summary: ShardSummary =
            serde_json::from_str(text).map_err(|source| MergeError::NotASummary {
                path: path.clone(),
                source,
            })?;
        let manifest = &manifests[summaries.len()].1;
        if summary.scenarios.len() as u64 != manifest.runs {
            return Err(MergeError::RunsChanged {
                path: path.clone(),
                found: summary.scenarios.len(),
                k: manifest.k,
                n: manifest.n,
                runs: manifest.runs,
            });
        }
        summaries.push(summary);
    }
    let mut entries = Vec::new();
    for summary in &summaries {
        for raw in &summary.scenarios {
            let value: serde_json::Value =
                serde_json::from_str(raw.get()).map_err(MergeError::EntryJson)?;
            let field = |k: &str| {
                value
                    .get(k)
                    .and_then(|v| v.as_str())
                    .unwrap_or_default()
                    .to_string()
            };
            entries.push(Entry {
                raw,
                order: (String::new(), 0),
                name: field("name"),
                value,
            });
        }
    }
    // Run order: by scenario (or sweep) name, a sweep's variants by index.
    for e in &mut entries {
        let variant = e.value.get("variant").and_then(|v| {
            serde_json::from_value::<stewart_scenario::sweep::VariantInfo>(v.clone()).ok()
        });
        e.order = stewart_scenario::sweep::run_order_key(&e.name, variant.as_ref());
    }
    entries.sort_by(|a, b| a.order.cmp(&b.order));
    if let Some(pair) = entries.windows(2).find(|p| p[0].order == p[1].order) {
        return Err(MergeError::DuplicateScenario {
            name: pair[0].name.clone(),
        });
    }
    let first = &summaries[0];
    if let Some(other) = summaries
        .iter()
        .find(|s| s.tool_version != first.tool_version || s.git_revision != first.git_revision)
    {
        eprintln!(
            "warning: shards come from different builds ({} {} and {} {})",
            first.tool_version, first.git_revision, other.tool_version, other.git_revision
        );
    }
    let mut reports = Vec::with_capacity(entries.len());
    for e in &entries {
        let report: ScenarioReport =
            serde_json::from_str(e.raw.get()).map_err(|source| MergeError::UnreadableEntry {
                name: e.name.clone(),
                source,
            })?;
        reports.push(report);
    }
    let totals = Totals::of(reports.iter().map(|r| r.verdict));
    let mut variants = Vec::new();
    for e in &entries {
        if let Some(v) = e.value.get("variant") {
            let info: stewart_scenario::sweep::VariantInfo = serde_json::from_value(v.clone())
                .map_err(|source| MergeError::UnreadableVariant {
                    name: e.name.clone(),
                    source,
                })?;
            let value = e
                .value
                .get("metrics")
                .and_then(|m| stewart_scenario::sweep::metric::metric_value(m, &info.metric));
            variants.push((e, info, value));
        }
    }
    let sweeps =
        stewart_report::sweep_aggregate::aggregate(variants.iter().map(|(e, info, value)| {
            stewart_report::sweep_aggregate::VariantResult {
                name: &e.name,
                passed: matches!(
                    e.value.get("verdict").and_then(|v| v.as_str()),
                    Some("pass" | "expected_fail")
                ),
                variant: info,
                value: *value,
            }
        }));
    let law_comparison =
        stewart_report::law_comparison::from_summary_entries(entries.iter().map(|e| &e.value));
    let mut summary = Vec::new();
    let head = Head {
        tool_version: &first.tool_version,
        git_revision: &first.git_revision,
        totals,
    };
    let tail = Tail {
        sweeps: &sweeps,
        law_comparison: &law_comparison,
        ..Tail::default()
    };
    summary::write_head(&mut summary, &head)
        .and_then(|()| {
            entries.iter().zip(0..).try_for_each(|(e, position)| {
                summary::write_entry(&mut summary, position, &summary::raw_entry(e.raw))
            })
        })
        .and_then(|()| summary::write_tail(&mut summary, entries.len() as u64, &tail))
        .expect("writing to memory does not fail");
    // The test cases in run order, from the entries read back.
    let cases: Vec<_> = reports.iter().map(|r| junit::testcase(r, None)).collect();
    let mut counts = JunitCounts::default();
    cases.iter().for_each(|case| counts.add(case));
    let mut junit = counts.head();
    cases.iter().for_each(|case| junit.push_str(&case.xml));
    junit.push_str(junit::TAIL);

    std::fs::create_dir_all(&args.out).map_err(|source| MergeError::CreateOut {
        out: args.out.clone(),
        source,
    })?;
    let _lock = crate::out_lock::lock(&args.out)?;
    for (name, text) in [
        ("summary.json", &summary[..]),
        ("junit.xml", junit.as_bytes()),
    ] {
        let path = args.out.join(name);
        stewart_scenario::atomic_file::write(&path, text)
            .map_err(|source| OutputError::Write { path, source })?;
    }
    let baseline_failed = write_reports(args, reports)?;
    stewart_report::sweep_aggregate::write_report_section(&args.out, &sweeps).map_err(
        |source| OutputError::SweepSection {
            out: args.out.clone(),
            source,
        },
    )?;
    outln!(
        "merged {} shard(s): {} scenarios, {} passed, {} failed, {} errors → {}",
        args.dirs.len(),
        totals.scenarios,
        totals.passed,
        totals.failed,
        totals.errors,
        args.out.display()
    );
    Ok((totals, baseline_failed))
}

/// `path` absolute with its symbolic links resolved, also when its last components do not exist
/// yet (they are kept as written).
fn resolved(path: &Path) -> PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut existing = absolute.as_path();
    let mut missing = Vec::new();
    loop {
        if let Ok(real) = std::fs::canonicalize(existing) {
            return missing
                .iter()
                .rev()
                .fold(real, |path, name| path.join(name));
        }
        match (existing.parent(), existing.file_name()) {
            (Some(parent), Some(name)) => {
                missing.push(name.to_os_string());
                existing = parent;
            }
            _ => return absolute,
        }
    }
}

/// Refuses an `--out` that is a shard directory, inside one or around one: the merged files
/// would replace the shard's own (its summary.json, junit.xml, reports) or mix with them.
fn out_apart_from_shards(out: &Path, dirs: &[PathBuf]) -> Result<(), MergeError> {
    let out_real = resolved(out);
    let real_dirs: Vec<PathBuf> = dirs.iter().map(|d| resolved(d)).collect();
    let overlaps = |candidate: &Path| {
        real_dirs
            .iter()
            .any(|d| candidate.starts_with(d) || d.starts_with(candidate))
    };
    for (dir, dir_real) in dirs.iter().zip(&real_dirs) {
        let relation = if out_real == *dir_real {
            "is"
        } else if out_real.starts_with(dir_real) {
            "is inside"
        } else if dir_real.starts_with(&out_real) {
            "contains"
        } else {
            continue;
        };
        return Err(MergeError::OutOverlapsShard {
            out: out.to_path_buf(),
            relation,
            dir: dir.clone(),
            apart: dir_real
                .parent()
                .map(|parent| parent.join("merged"))
                .filter(|merged| !overlaps(merged)),
        });
    }
    Ok(())
}

/// Puts each shard's recording of `name` into `out` (a hard link, or a copy across file
/// systems, replacing the file there atomically); returns whether one was found.
fn link_recording(dirs: &[PathBuf], out: &Path, name: &str) -> Result<bool, MergeError> {
    let file = format!("{name}.mcap");
    let Some(source) = dirs.iter().map(|d| d.join(&file)).find(|p| p.exists()) else {
        return Ok(false);
    };
    let target = out.join(&file);
    if target.exists() && std::fs::canonicalize(&target).ok() == std::fs::canonicalize(&source).ok()
    {
        return Ok(true);
    }
    stewart_scenario::atomic_file::link_or_copy(&source, &target).map_err(|e| {
        MergeError::CopyRecording {
            from: source,
            to: target,
            source: e,
        }
    })?;
    Ok(true)
}

/// Builds report.md, report.html and the plots (and rewrites summary.json and junit.xml with
/// the paper and baseline sections) from the merged entries, exactly as the unsharded run
/// would: the reports are read back from the entries, the recordings linked from the shards,
/// the scenarios planned again from their files. Returns whether the baseline comparison
/// failed. Without the scenario files (merge run elsewhere) the reports are skipped with a
/// warning.
fn write_reports(args: &MergeArgs, reports: Vec<ScenarioReport>) -> Result<bool, MergeError> {
    let mut files: Vec<PathBuf> = reports.iter().map(|r| PathBuf::from(&r.file)).collect();
    files.sort();
    files.dedup();
    let skip = |why: String| {
        eprintln!("warning: no report.md / report.html: {why}");
        Ok(false)
    };
    if files.iter().any(|f| !f.is_file()) {
        return skip(
            "the scenario files are not here; run merge from the directory the shards ran in"
                .to_string(),
        );
    }
    let plan = match stewart_scenario::sweep::plan(&files) {
        Ok(plan) => plan,
        Err(errors) => return skip(errors[0].to_string()),
    };
    let items: Vec<stewart_scenario::sweep::RunItem> =
        (0..plan.len()).map(|i| plan.item(i)).collect();
    if items.len() != reports.len() || items.iter().zip(&reports).any(|(i, r)| i.name != r.name) {
        return skip(
            "the shards merged are not the whole batch of their scenario files".to_string(),
        );
    }
    // Resolved in parallel; the first failure in run order is the one named.
    let scenarios: Vec<_> = items
        .par_iter()
        .map(stewart_scenario::sweep::RunItem::materialize)
        .collect();
    let scenarios: Result<Vec<_>, _> = scenarios.into_iter().collect();
    let scenarios = match scenarios {
        Ok(s) => s,
        Err(e) => return skip(e.to_string()),
    };
    for r in &reports {
        link_recording(&args.dirs, &args.out, &r.name)?;
    }
    let target = reports
        .first()
        .map_or("sim".to_string(), |r| r.target.clone());
    let inputs = stewart_report::batch::load_inputs(
        &args.out,
        &target,
        args.baseline.as_deref(),
        false,
        args.paper_claims.as_deref(),
    )?;
    // Each run's share of the report (readback, plots, trace checks, claim data) in parallel.
    let shares: Vec<_> = scenarios
        .par_iter()
        .zip(&reports)
        .map(|(scenario, report)| {
            stewart_report::batch::RunShare::of(report, Some(scenario), &inputs)
        })
        .collect();
    Ok(stewart_report::batch::report_batch(
        &reports, shares, &inputs,
    )?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merge_errors_name_the_shard_and_what_to_do() {
        assert_eq!(
            MergeError::TooManyShards {
                count: 10_001,
                limit: 10_000
            }
            .to_string(),
            "error: 10001 shard directories, more than the limit of 10000 (scenarios/README.md, \"Limits\")\n  help: shard the batch into at most 10000 parts (--shard K/N, N ≤ 10000)"
        );
        let overlap = |apart: Option<PathBuf>| {
            MergeError::OutOverlapsShard {
                out: PathBuf::from("runs/s1/m"),
                relation: "is inside",
                dir: PathBuf::from("runs/s1"),
                apart,
            }
            .to_string()
        };
        let said = "runs/s1/m: error: --out is inside the shard directory runs/s1: the merged files would replace or mix with the shard's own\n  help: give --out a directory apart from every shard directory";
        assert_eq!(overlap(None), said);
        assert_eq!(
            overlap(Some(PathBuf::from("/w/runs/merged"))),
            format!("{said}, e.g. --out /w/runs/merged")
        );
        assert_eq!(
            MergeError::RunsChanged {
                path: PathBuf::from("s3/summary.json"),
                found: 1,
                k: 3,
                n: 3,
                runs: 2
            }
            .to_string(),
            "s3/summary.json: error: 1 scenarios, but its shard.json says shard 3/3 has 2\n  help: the directory was changed after its shard finished; rerun that shard"
        );
        assert_eq!(
            MergeError::DuplicateScenario {
                name: "step".to_string()
            }
            .to_string(),
            "error: scenario `step` is in more than one shard\n  help: merge the outputs of one sharded batch (--shard 1/N … N/N), each once"
        );
        assert_eq!(
            MergeError::CopyRecording {
                from: PathBuf::from("s1/step.mcap"),
                to: PathBuf::from("m/step.mcap"),
                source: std::io::Error::other("disk full"),
            }
            .to_string(),
            "s1/step.mcap: error: cannot copy to m/step.mcap: disk full"
        );
        assert_eq!(
            MergeError::Read {
                path: PathBuf::from("s1/summary.json"),
                source: std::io::Error::other("gone"),
            }
            .to_string(),
            "s1/summary.json: error: cannot read: gone\n  help: give the --out directories of finished shards"
        );
    }
}
