//! End-to-end, without a scheduler: what a batch cluster does to a sharded batch — a task that
//! fails or is cancelled, one that is requeued and runs again, one whose two attempts overlap,
//! shards of two batches or of two counts mixed, a shard left out — each ends in a `merge`
//! error naming the shard (exit 2), never a smaller result; and bad `--shard` values say what
//! to set. (ci/slurm-test.sh does the same on a real Slurm cluster.)

mod common;

use common::{scratch_dir, stderr, stewart_run, write_file};
use std::path::{Path, PathBuf};
use std::process::{Child, Output, Stdio};

const SCHEDULER_VARS: [&str; 12] = [
    "STEWART_SHARD",
    "STEWART_SHARD_COUNT",
    "SLURM_ARRAY_JOB_ID",
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_COUNT",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_MAX",
    "SLURM_JOB_ID",
    "SLURM_RESTART_COUNT",
    "JOB_COMPLETION_INDEX",
    "GITHUB_RUN_ID",
    "GITHUB_RUN_ATTEMPT",
];

fn command(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> std::process::Command {
    let mut command = stewart_run();
    command.args(args).current_dir(dir);
    for var in SCHEDULER_VARS {
        command.env_remove(var);
    }
    command.envs(env.iter().copied());
    command
}

fn run_in(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Output {
    command(dir, args, env).output().expect("run stewart-run")
}

/// `stewart-run -q --no-record --jobs 1 --out <out> <files>` with `extra` options.
fn shard_args<'a>(out: &'a str, files: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["-q", "--no-record", "--jobs", "1", "--out", out];
    args.extend_from_slice(extra);
    args.extend_from_slice(files);
    args
}

fn ran(output: &Output) {
    assert!(
        output.status.code().is_some_and(|c| c < 2),
        "{}",
        stderr(output)
    );
}

fn merge(dir: &Path, shards: &[&PathBuf], out: &Path) -> Output {
    let mut args = vec!["merge".to_string()];
    args.extend(shards.iter().map(|d| d.display().to_string()));
    args.extend(["--out".to_string(), out.display().to_string()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    run_in(dir, &args, &[])
}

fn refused(output: &Output, says: &[&str]) {
    assert_eq!(output.status.code(), Some(2), "{}", stderr(output));
    for text in says {
        assert!(
            stderr(output).contains(text),
            "merge should say `{text}`:\n{}",
            stderr(output)
        );
    }
}

/// A sweep of `variants` runs of `duration_s` each.
fn sweep(dir: &Path, name: &str, variants: usize, duration_s: f64, seed: u32) -> PathBuf {
    write_file(
        dir,
        &format!("{name}.yaml"),
        &format!(
            "name: {name}\nduration_s: {duration_s}\nseed: {seed}\n\
             controller: {{kind: pid, period_s: 0.001, kp: 20000, ki: 0, kd: 40}}\n\
             faults: {{sensor: {{noise_leg_length_m: 1.0e-5}}}}\n\
             bounds:\n  - max_abs: {{signal: error.z, value: 1.0e-3}}\n\
             sweep:\n  random: {{count: {variants}, seed: 4, params: {{controller.kd: {{uniform: [10, 60]}}}}}}\n"
        ),
    )
}

/// Starts a shard and waits until it has written its shard.json (it is then running).
fn start_shard(dir: &Path, args: &[&str], env: &[(&str, &str)], out: &Path) -> Child {
    let mut child = command(dir, args, env)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start stewart-run");
    let manifest = out.join("shard.json");
    for _ in 0..20_000 {
        if manifest.exists() {
            return child;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!(
                "the shard ended ({status}) before writing {}",
                manifest.display()
            );
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    panic!("no {} after 20 s", manifest.display());
}

/// Polls `condition` every millisecond for up to 20 s.
fn wait_until(condition: impl Fn() -> bool, what: &str) {
    for _ in 0..20_000 {
        if condition() {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    panic!("not within 20 s: {what}");
}

#[test]
fn a_missing_shard_a_foreign_one_and_a_different_count_are_named() {
    let dir = scratch_dir("shard-merge-mixed");
    let file = sweep(&dir, "sw", 6, 0.05, 9);
    let f = file.to_str().unwrap();
    let out = |name: &str| dir.join(name);
    let s = |name: &str| out(name).display().to_string();
    for k in 1..=3 {
        let shard = format!("{k}/3");
        ran(&run_in(
            &dir,
            &shard_args(&s(&format!("a{k}")), &[f], &["--shard", &shard]),
            &[],
        ));
    }
    ran(&run_in(&dir, &shard_args(&s("whole"), &[f], &[]), &[]));
    let merged = merge(&dir, &[&out("a3"), &out("a1"), &out("a2")], &out("merged"));
    assert!(
        merged.status.code().is_some_and(|c| c < 2),
        "{}",
        stderr(&merged)
    );
    let read = |d: &str| std::fs::read_to_string(out(d).join("summary.json")).unwrap();
    assert_eq!(read("merged"), read("whole"));

    // A shard left out (a task that never ran): named, with what to run.
    let missing = merge(&dir, &[&out("a1"), &out("a3")], &out("m-missing"));
    refused(
        &missing,
        &["shard 2/3 missing", "--shard 2/3 --out DIR FILES"],
    );
    assert!(!out("m-missing").join("summary.json").exists());

    // The same files sharded in two, mixed with the three-way shards.
    ran(&run_in(
        &dir,
        &shard_args(&s("b2"), &[f], &["--shard", "2/2"]),
        &[],
    ));
    let counts = merge(&dir, &[&out("a1"), &out("b2"), &out("a3")], &out("m-count"));
    refused(
        &counts,
        &["disagree on the count", "shard 2/2", "--shard-count"],
    );

    // The scenario file changed between two tasks: the shard of the other batch is named.
    std::fs::write(
        &file,
        std::fs::read_to_string(&file)
            .unwrap()
            .replace("seed: 9", "seed: 10"),
    )
    .unwrap();
    ran(&run_in(
        &dir,
        &shard_args(&s("c2"), &[f], &["--shard", "2/3"]),
        &[],
    ));
    let foreign = merge(
        &dir,
        &[&out("a1"), &out("c2"), &out("a3")],
        &out("m-foreign"),
    );
    refused(
        &foreign,
        &[
            &format!("{} (shard 2/3", out("c2").display()),
            "another batch",
            &format!("files changed: {f}"),
        ],
    );
    // A shard's summary.json that lost an entry after the shard finished.
    let cut = out("a3").join("summary.json");
    let mut summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cut).unwrap()).unwrap();
    summary["scenarios"].as_array_mut().unwrap().pop();
    std::fs::write(&cut, summary.to_string()).unwrap();
    let changed = merge(&dir, &[&out("a1"), &out("a2"), &out("a3")], &out("m-cut"));
    refused(
        &changed,
        &["1 scenarios, but its shard.json says shard 3/3 has 2"],
    );
    // Old output without a shard.json is not taken for a shard.
    let unsharded = merge(&dir, &[&out("a1"), &out("whole")], &out("m-unsharded"));
    refused(&unsharded, &["shard.json", "--shard"]);
}

#[test]
fn an_interrupted_shard_is_refused_and_its_requeued_rerun_merges() {
    let dir = scratch_dir("shard-merge-requeue");
    let file = sweep(&dir, "long", 4, 300.0, 3);
    let f = file.to_str().unwrap();
    let out = |name: &str| dir.join(name);
    let s = |name: &str| out(name).display().to_string();
    let task = |id: &'static str, restarts: &'static str| {
        vec![
            ("SLURM_ARRAY_JOB_ID", "41"),
            ("SLURM_ARRAY_TASK_ID", id),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
            ("SLURM_RESTART_COUNT", restarts),
        ]
    };
    let (s1, s2) = (s("s1"), s("s2"));
    ran(&run_in(
        &dir,
        &shard_args(&s1, &[f], &["--shard", "auto"]),
        &task("0", "0"),
    ));
    // Task 1 dies in the middle (a node crash, `scancel`).
    let mut killed = start_shard(
        &dir,
        &shard_args(&s2, &[f], &["--shard", "auto"]),
        &task("1", "0"),
        &out("s2"),
    );
    killed.kill().unwrap();
    killed.wait().unwrap();
    let interrupted = merge(&dir, &[&out("s1"), &out("s2")], &out("m1"));
    refused(
        &interrupted,
        &[
            "shard 2/2 (attempt 1, job 41_1) did not finish",
            &format!("stewart-run --shard 2/2 --out {s2} FILES"),
        ],
    );
    assert!(!out("m1").join("summary.json").exists());

    // Requeued, it runs again to the end: merged, with a note, equal to the unsharded run.
    ran(&run_in(
        &dir,
        &shard_args(&s2, &[f], &["--shard", "auto"]),
        &task("1", "1"),
    ));
    ran(&run_in(&dir, &shard_args(&s("whole"), &[f], &[]), &[]));
    let merged = merge(&dir, &[&out("s1"), &out("s2")], &out("m2"));
    assert!(
        merged.status.code().is_some_and(|c| c < 2),
        "{}",
        stderr(&merged)
    );
    assert!(
        stderr(&merged).contains("shard 2/2 ran 2 times"),
        "{}",
        stderr(&merged)
    );
    let read = |d: &str| std::fs::read_to_string(out(d).join("summary.json")).unwrap();
    assert_eq!(read("m2"), read("whole"));

    // Requeued again and stopped in its second run: the first run's complete files are still
    // there, but the directory is not taken for finished.
    let mut again = start_shard(
        &dir,
        &shard_args(&s2, &[f], &["--shard", "auto"]),
        &task("1", "2"),
        &out("s2"),
    );
    // start_shard returns once shard.json exists, which the rerun rewrites first: wait for it.
    let says_attempt_3 = || {
        std::fs::read_to_string(out("s2").join("shard.json"))
            .is_ok_and(|t| t.contains("\"attempt\": 3"))
    };
    wait_until(says_attempt_3, "the third attempt's shard.json");
    again.kill().unwrap();
    again.wait().unwrap();
    refused(
        &merge(&dir, &[&out("s1"), &out("s2")], &out("m3")),
        &["shard 2/2 (attempt 3, job 41_1) did not finish"],
    );
}

#[test]
fn a_shard_stopped_by_sigterm_is_refused_though_it_wrote_its_summary() {
    // `scancel` sends SIGTERM: the shard stops its runs, writes a summary that marks them as
    // interrupted and exits 143. That summary is not the shard's result.
    let dir = scratch_dir("shard-merge-sigterm");
    let file = sweep(&dir, "long", 4, 300.0, 3);
    let f = file.to_str().unwrap();
    let out = |name: &str| dir.join(name);
    let s = |name: &str| out(name).display().to_string();
    let (s1, s2) = (s("s1"), s("s2"));
    ran(&run_in(
        &dir,
        &shard_args(&s1, &[f], &["--shard", "1/2"]),
        &[],
    ));
    // Recorded, so that the test can wait until a run is under way (a signal before the first
    // run starts stops the batch before it writes anything).
    let stopped = start_shard(
        &dir,
        &["-q", "--jobs", "1", "--out", &s2, "--shard", "2/2", f],
        &[],
        &out("s2"),
    );
    let recording_started = || {
        std::fs::read_dir(out("s2")).is_ok_and(|entries| {
            entries
                .flatten()
                .any(|e| e.path().extension().is_some_and(|x| x == "mcap"))
        })
    };
    wait_until(recording_started, "the shard's first recording");
    // SAFETY: kill(2) on our own child's PID.
    assert_eq!(
        unsafe { libc::kill(stopped.id() as libc::pid_t, libc::SIGTERM) },
        0
    );
    let status = stopped.wait_with_output().unwrap().status;
    assert_eq!(status.code(), Some(143), "{status}");
    assert!(out("s2").join("summary.json").exists());
    refused(
        &merge(&dir, &[&out("s1"), &out("s2")], &out("m")),
        &["shard 2/2", "did not finish"],
    );
    assert!(!out("m").join("summary.json").exists());
}

#[test]
fn a_second_attempt_of_a_running_shard_is_refused_by_the_lock_and_the_first_merges() {
    // A node lost from the controller's view keeps running its task while the requeued task
    // starts on the same shared directory: the output directory's lock refuses the second
    // attempt at once, naming the first's PID, and the first attempt's result is whole.
    let dir = scratch_dir("shard-merge-overlap");
    let file = sweep(&dir, "long", 8, 300.0, 5);
    let f = file.to_str().unwrap();
    let out = |name: &str| dir.join(name);
    let (s1, s2) = (
        out("s1").display().to_string(),
        out("s2").display().to_string(),
    );
    let attempt = |restarts: &'static str| {
        vec![
            ("SLURM_ARRAY_JOB_ID", "52"),
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
            ("SLURM_RESTART_COUNT", restarts),
        ]
    };
    ran(&run_in(
        &dir,
        &shard_args(&s2, &[f], &["--shard", "2/2"]),
        &[],
    ));
    let args = shard_args(&s1, &[f], &["--shard", "auto"]);
    let first = start_shard(&dir, &args, &attempt("0"), &out("s1"));
    let second = run_in(&dir, &args, &attempt("1"));
    assert_eq!(second.status.code(), Some(2), "{}", stderr(&second));
    assert!(
        stderr(&second).contains(&format!("another stewart-run (PID {})", first.id())),
        "{}",
        stderr(&second)
    );
    let first = first.wait_with_output().unwrap();
    ran(&first);
    let merged = merge(&dir, &[&out("s1"), &out("s2")], &out("m"));
    assert!(
        merged.status.code().is_some_and(|c| c < 2),
        "{}",
        stderr(&merged)
    );
    ran(&run_in(
        &dir,
        &shard_args(&out("whole").display().to_string(), &[f], &[]),
        &[],
    ));
    let read = |d: &str| std::fs::read_to_string(out(d).join("summary.json")).unwrap();
    assert_eq!(read("m"), read("whole"));
}

#[test]
fn bad_shard_values_say_what_to_set() {
    let dir = scratch_dir("shard-bad-values");
    let file = sweep(&dir, "sw", 2, 0.01, 1);
    let f = file.to_str().unwrap();
    let o = dir.join("o").display().to_string();
    for (shard, says) in [
        ("5/4", "--shard 1/4 … 4/4"),
        ("0/4", "--shard 1/4 … 4/4"),
        ("1/0", "N is at least 1"),
        ("2", "K/N"),
    ] {
        let output = run_in(&dir, &shard_args(&o, &[f], &["--shard", shard]), &[]);
        assert_eq!(
            output.status.code(),
            Some(2),
            "{shard}: {}",
            stderr(&output)
        );
        assert!(
            stderr(&output).contains(says),
            "{shard}: {}",
            stderr(&output)
        );
    }
    let auto = shard_args(&o, &[f], &["--shard", "auto"]);
    let slurm = |env: &[(&str, &str)]| run_in(&dir, &auto, env);
    // A Slurm task id without the array's size.
    let no_count = slurm(&[("SLURM_ARRAY_TASK_ID", "3")]);
    assert_eq!(no_count.status.code(), Some(2));
    for says in ["SLURM_ARRAY_TASK_COUNT", "--shard-count N"] {
        assert!(stderr(&no_count).contains(says), "{}", stderr(&no_count));
    }
    // A task id beyond the array.
    let beyond = slurm(&[
        ("SLURM_ARRAY_TASK_ID", "4"),
        ("SLURM_ARRAY_TASK_COUNT", "4"),
    ]);
    assert_eq!(beyond.status.code(), Some(2));
    assert!(
        stderr(&beyond).contains("--array=0-3"),
        "{}",
        stderr(&beyond)
    );
    assert!(!dir.join("o").join("shard.json").exists());
}

/// A scratch directory `name` with a sweep of two runs sharded in two, into `s1` and `s2`;
/// returns the directory and the sweep's file.
fn two_shards(name: &str) -> (PathBuf, PathBuf) {
    let dir = scratch_dir(name);
    let file = sweep(&dir, "sw", 2, 0.02, 3);
    for k in 1..=2 {
        let shard = format!("{k}/2");
        let out = dir.join(format!("s{k}")).display().to_string();
        let args = shard_args(&out, &[file.to_str().unwrap()], &["--shard", &shard]);
        ran(&run_in(&dir, &args, &[]));
    }
    (dir, file)
}

/// Makes `path` `len` bytes long (sparse: nothing is written).
fn grow(path: &Path, len: u64) {
    std::fs::File::options()
        .write(true)
        .open(path)
        .unwrap()
        .set_len(len)
        .unwrap();
}

/// The files of `dir` (names and bytes), to see that a refused merge wrote nothing there.
fn contents(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| {
            let bytes = std::fs::read(&p).unwrap();
            (p, bytes)
        })
        .collect();
    files.sort();
    files
}

#[test]
fn an_out_among_the_shards_is_refused_before_anything_is_written() {
    let (dir, _) = two_shards("shard-merge-out");
    let out = |name: &str| dir.join(name);
    let before = contents(&out("s1"));
    let shards = [&out("s1"), &out("s2")];
    // --out a shard directory, one inside it, and one around both.
    for (target, relation) in [
        (out("s1"), "is the shard directory"),
        (out("s1").join("merged"), "is inside the shard directory"),
        (dir.clone(), "contains the shard directory"),
    ] {
        let merged = merge(&dir, &shards, &target);
        refused(
            &merged,
            &[
                &format!("{}: error: --out {relation}", target.display()),
                "help: give --out a directory apart from every shard directory",
                &format!("--out {}", out("merged").display()),
            ],
        );
        assert_eq!(contents(&out("s1")), before, "{relation}: s1 untouched");
    }
    assert!(!out("s1").join("merged").exists(), "nothing created");
    assert!(!dir.join("summary.json").exists(), "nothing written");
    // Through a symbolic link to the shard directory: the same directory.
    std::os::unix::fs::symlink(out("s2"), out("s2-link")).unwrap();
    refused(
        &merge(&dir, &shards, &out("s2-link")),
        &["--out is the shard directory"],
    );
    // Apart from the shards it merges.
    ran(&merge(&dir, &shards, &out("merged")));
    assert!(out("merged").join("summary.json").is_file());
}

#[test]
fn oversized_shard_files_and_too_many_shards_are_refused() {
    let (dir, file) = two_shards("shard-merge-limits");
    let f = file.to_str().unwrap();
    let out = |name: &str| dir.join(name);
    let shards = [&out("s1"), &out("s2")];
    // A summary.json over 1 GiB, then also a shard.json over 256 MiB (read first): each grown
    // sparse, so refused by its size, not read.
    for (path, len, limit, what) in [
        (
            out("s2").join("summary.json"),
            (1 << 30) + 1,
            "1024 MiB",
            "a shard's summary.json",
        ),
        (
            out("s1").join("shard.json"),
            (256 << 20) + 1,
            "256 MiB",
            "a shard.json",
        ),
    ] {
        grow(&path, len);
        let said = format!(
            "{}: error: cannot read: the file is larger than {limit}, the most {what} may be",
            path.display()
        );
        refused(&merge(&dir, &shards, &out("m")), &[&said]);
        assert!(!out("m").exists(), "nothing written");
    }
    // More directories than a batch may have shards, and a --shard count above it.
    let many: Vec<PathBuf> = (0..=10_000).map(|i| out(&format!("x{i}"))).collect();
    let many: Vec<&PathBuf> = many.iter().collect();
    refused(
        &merge(&dir, &many, &out("m3")),
        &[
            "10001 shard directories, more than the limit of 10000",
            "help:",
        ],
    );
    let too_many = run_in(
        &dir,
        &shard_args(
            &out("t").display().to_string(),
            &[f],
            &["--shard", "1/10001"],
        ),
        &[],
    );
    refused(
        &too_many,
        &["the shard count 10001 is more than the limit of 10000"],
    );
}
