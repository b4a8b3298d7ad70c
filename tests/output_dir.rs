//! The output directory is never corrupted: one process at a time (a lock), batch files
//! replaced atomically (never rewritten in place, never written through a planted link),
//! SIGINT/SIGTERM handled (finished recordings, a summary that marks the stopped runs), and a
//! closed stdout is not a panic.

mod common;
use common::*;
use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

/// A scenario named `name` that runs for `duration_s` holding home with the suite's PID.
fn holding(name: &str, duration_s: f64) -> String {
    format!(
        "name: {name}\nduration_s: {duration_s}\ncontroller: {{kind: pid, period_s: 0.001, kp: 20000, ki: 200000, kd: 40, anti_windup: clamp}}\nbounds:\n  - final: {{signal: pose.z, value: 0.25, tolerance: 0.001}}\n"
    )
}

/// Starts `stewart-run --quiet --out <out> <files>` without waiting for it.
fn spawn_run(out: &Path, files: &[&Path], extra: &[&str]) -> Child {
    stewart_run()
        .args(["--quiet", "--out", out.to_str().unwrap()])
        .args(extra)
        .args(files)
        .current_dir(repo_root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start stewart-run")
}

/// Waits until `path` exists with at least `bytes` bytes (at most two minutes).
fn wait_for_file(path: &Path, bytes: u64) {
    let start = Instant::now();
    while std::fs::metadata(path).map_or(true, |m| m.len() < bytes) {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "{} never reached {bytes} bytes",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn signal(child: &Child, signal: libc::c_int) {
    // SAFETY: kill(2) on our own child's PID.
    assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, signal) }, 0);
}

/// Checks that `bytes` is a sequence of whole MCAP records after the magic (what a reader can
/// stream), and returns whether it ends with a footer and the closing magic (a finished file).
fn whole_records(bytes: &[u8]) -> bool {
    const MAGIC: &[u8] = b"\x89MCAP0\r\n";
    assert_eq!(&bytes[..8], MAGIC, "starts with the MCAP magic");
    let mut at = 8;
    let mut last_opcode = 0;
    while at < bytes.len() {
        if last_opcode == 0x02 {
            assert_eq!(
                &bytes[at..],
                MAGIC,
                "the footer is followed by the magic only"
            );
            return true;
        }
        assert!(bytes.len() - at >= 9, "a record header is cut at byte {at}");
        let length = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        assert!(
            bytes.len() - at - 9 >= length,
            "record 0x{:02x} at byte {at} is cut: {length} bytes announced, {} there",
            bytes[at],
            bytes.len() - at - 9
        );
        last_opcode = bytes[at];
        at += 9 + length;
    }
    false
}

#[test]
fn a_second_process_on_the_same_output_directory_fails_at_once_naming_the_holder() {
    let dir = scratch_dir("lock");
    let long = write_file(&dir, "long.yaml", &holding("long", 600.0));
    let short = write_file(&dir, "short.yaml", &holding("short", 0.05));
    let out = dir.join("runs");
    let mut first = spawn_run(&out, &[&long], &[]);
    wait_for_file(&out.join("long.mcap"), 1);
    let started = Instant::now();
    let second = run(&[
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        short.to_str().unwrap(),
    ]);
    let waited = started.elapsed();
    first.kill().unwrap();
    first.wait().unwrap();
    let err = stderr(&second);
    assert_eq!(second.status.code(), Some(2), "{err}");
    assert!(err.contains(&format!("PID {}", first.id())), "{err}");
    assert!(
        err.contains(out.to_str().unwrap()) && err.contains("help:"),
        "{err}"
    );
    assert!(
        !out.join("short.mcap").exists(),
        "the second batch wrote nothing"
    );
    // It fails at once rather than waiting for the first batch (10 minutes of simulated time).
    assert!(waited < Duration::from_secs(60), "{waited:?}");
}

/// A two-variant sweep (so sweeps.md and its plot are written too) that runs `duration_s`.
fn small_sweep(duration_s: f64) -> String {
    format!(
        "name: swept\nduration_s: {duration_s}\ncontroller: {{kind: open_loop, period_s: 0.001, source: constant, voltage_v: 0}}\nsweep:\n  grid:\n    controller.voltage_v: [0, 0.5]\n  metric: max_error_pose.z\n"
    )
}

/// The batch files of a run in `out` (summary, JUnit, reports, sweep section, plots).
fn batch_files(out: &Path) -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = [
        "summary.json",
        "junit.xml",
        "report.md",
        "report.html",
        "sweeps.md",
    ]
    .iter()
    .map(|f| out.join(f))
    .collect();
    for entry in std::fs::read_dir(out.join("plots")).unwrap() {
        files.push(entry.unwrap().path());
    }
    files.extend(
        std::fs::read_dir(out)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "svg")),
    );
    files
}

#[test]
fn batch_files_are_replaced_not_rewritten_in_place() {
    let dir = scratch_dir("atomic");
    let out = dir.join("runs");
    let file = write_file(&dir, "swept.yaml", &small_sweep(0.05));
    run_passing(&out, &file);
    // A hard link to each file keeps what the first batch wrote, unless the second batch
    // writes into the same file instead of replacing it.
    let kept = dir.join("kept");
    std::fs::create_dir_all(&kept).unwrap();
    let mut first = Vec::new();
    for (i, path) in batch_files(&out).iter().enumerate() {
        let link = kept.join(i.to_string());
        std::fs::hard_link(path, &link).unwrap();
        first.push((path.clone(), link, std::fs::read(path).unwrap()));
    }
    assert!(first.len() >= 8, "{first:?}");
    let file = write_file(&dir, "swept.yaml", &small_sweep(0.06));
    run_passing(&out, &file);
    let mut changed = 0;
    for (path, link, bytes) in &first {
        assert!(
            &std::fs::read(link).unwrap() == bytes,
            "{} was rewritten in place",
            path.display()
        );
        if let Ok(now) = std::fs::read(path) {
            changed += usize::from(&now != bytes);
        }
    }
    assert!(changed >= 5, "the second batch wrote other results");
    // No temporary file is left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp") || n.ends_with(".spool"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn links_planted_in_the_output_directory_are_replaced_not_followed() {
    let dir = scratch_dir("links");
    let outside = dir.join("outside");
    let outside_plots = dir.join("outside-plots");
    std::fs::create_dir_all(&outside).unwrap();
    std::fs::create_dir_all(&outside_plots).unwrap();
    let common = [
        "summary.json",
        "junit.xml",
        "swept__voltage_v=0.mcap",
        ".lock",
    ];
    let reports = ["report.md", "report.html", "sweeps.md"];
    let spools = [".summary.json.spool", ".junit.xml.spool"];
    let batch: Vec<&str> = common.iter().chain(&reports).copied().collect();
    let streamed: Vec<&str> = common.iter().chain(&spools).copied().collect();
    for (stream, planted) in [(false, batch), (true, streamed)] {
        let out = dir.join(format!("runs-{stream}"));
        std::fs::create_dir_all(&out).unwrap();
        for name in &planted {
            let target = outside.join(name);
            std::fs::write(&target, "precious").unwrap();
            std::os::unix::fs::symlink(&target, out.join(name)).unwrap();
        }
        std::os::unix::fs::symlink(&outside_plots, out.join("plots")).unwrap();
        let file = write_file(&dir, "swept.yaml", &small_sweep(0.05));
        let mut args = vec!["--quiet", "--out", out.to_str().unwrap()];
        if stream {
            args.push("--stream-summary");
        }
        args.push(file.to_str().unwrap());
        let output = run(&args);
        assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
        for name in &planted {
            assert_eq!(
                std::fs::read_to_string(outside.join(name)).unwrap(),
                "precious",
                "{name} was written through its link"
            );
        }
        for name in &planted {
            let kept = std::fs::symlink_metadata(out.join(name));
            assert!(
                kept.is_err() || !kept.unwrap().is_symlink(),
                "{name} is still a link"
            );
        }
        assert_eq!(
            std::fs::read_dir(&outside_plots).unwrap().count(),
            0,
            "plots were written through the planted plots/ link"
        );
    }
}

/// A long batch of three runs on one job: `first` runs, the others wait.
fn three_long(dir: &Path) -> Vec<std::path::PathBuf> {
    ["a", "b", "c"]
        .iter()
        .map(|n| write_file(dir, &format!("{n}.yaml"), &holding(n, 600.0)))
        .collect()
}

#[test]
fn sigint_finishes_the_running_recording_and_writes_the_summary_marking_the_stopped_runs() {
    let dir = scratch_dir("sigint");
    let out = dir.join("runs");
    // A stale summary of an earlier batch must not survive the interrupted one.
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("summary.json"), "stale").unwrap();
    let files = three_long(&dir);
    let paths: Vec<&Path> = files.iter().map(|p| p.as_path()).collect();
    for stream in [false, true] {
        let extra: &[&str] = if stream {
            &["--jobs", "1", "--stream-summary"]
        } else {
            &["--jobs", "1"]
        };
        let child = spawn_run(&out, &paths, extra);
        let running = out.join("a.mcap");
        let _ = std::fs::remove_file(&running);
        wait_for_file(&running, 300_000);
        signal(&child, libc::SIGINT);
        let output = child.wait_with_output().unwrap();
        let err = stderr(&output);
        assert_eq!(output.status.code(), Some(130), "{err}");
        assert!(err.contains("interrupted by SIGINT"), "{err}");
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        let scenarios = summary["scenarios"].as_array().unwrap();
        assert_eq!(scenarios.len(), 3, "{summary}");
        let error = |i: usize| {
            scenarios[i]["error"]
                .as_str()
                .unwrap_or_default()
                .to_string()
        };
        assert!(
            error(0).contains("interrupted by SIGINT at t = "),
            "{}",
            error(0)
        );
        for i in [1, 2] {
            assert!(error(i).contains("not run: the batch was interrupted by SIGINT"));
        }
        let junit = std::fs::read_to_string(out.join("junit.xml")).unwrap();
        assert!(junit.contains("interrupted by SIGINT"), "{junit}");
        if !stream {
            let report = std::fs::read_to_string(out.join("report.md")).unwrap();
            assert!(report.contains("interrupted by SIGINT"));
        }
        // The stopped run's recording is finished (summary, footer) and says where it stopped.
        let bytes = std::fs::read(&running).unwrap();
        assert!(whole_records(&bytes), "a.mcap has no footer");
        assert!(
            bytes
                .windows(b"stewart-run.interrupted".len())
                .any(|w| w == b"stewart-run.interrupted"),
            "a.mcap is not marked as interrupted"
        );
        assert!(!out.join("b.mcap").exists() && !out.join("c.mcap").exists());
        for spool in [".summary.json.spool", ".junit.xml.spool"] {
            assert!(!out.join(spool).exists(), "{spool} left behind");
        }
    }
}

#[test]
fn a_second_signal_exits_at_once_leaving_only_whole_records() {
    let dir = scratch_dir("second-signal");
    let out = dir.join("runs");
    let file = write_file(&dir, "a.yaml", &holding("a", 600.0));
    let mut child = spawn_run(&out, &[&file], &[]);
    let recording = out.join("a.mcap");
    wait_for_file(&recording, 20_000_000);
    // SIGINT asks the batch to stop; SIGTERM right after it ends the process at once (exit
    // 128 + the number of whichever of the two its handler saw second), before the clean stop
    // (which takes a second or more here to read the recording back) writes the summary.
    signal(&child, libc::SIGINT);
    signal(&child, libc::SIGTERM);
    let status = child.wait().unwrap();
    assert!(matches!(status.code(), Some(130 | 143)), "{status:?}");
    assert!(
        !out.join("summary.json").exists(),
        "the clean stop ran to its end"
    );
    // Whatever was written is whole records (whole chunks) that a reader can stream.
    whole_records(&std::fs::read(&recording).unwrap());
}

#[test]
fn stdout_closed_early_ends_the_output_quietly() {
    let mut child = stewart_run()
        .args(["validate", "scenarios/*.yaml", "scenarios/laws/*.yaml"])
        .current_dir(repo_root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // `| head -0`: the reader is gone before the first line.
    drop(child.stdout.take());
    let output = child.wait_with_output().unwrap();
    let err = stderr(&output);
    assert_eq!(output.status.code(), Some(0), "{err}");
    assert!(
        !err.contains("panicked") && !err.contains("Broken pipe"),
        "{err}"
    );
}

#[test]
fn a_full_disk_keeps_the_previous_batch_files_and_names_the_one_it_could_not_write() {
    use std::os::unix::process::CommandExt;
    let dir = scratch_dir("full-disk");
    let out = dir.join("runs");
    let file = write_file(&dir, "swept.yaml", &small_sweep(0.05));
    let first = run(&[
        "--quiet",
        "--no-record",
        "--out",
        out.to_str().unwrap(),
        file.to_str().unwrap(),
    ]);
    assert_eq!(first.status.code(), Some(0), "{}", stderr(&first));
    let summary = out.join("summary.json");
    let kept = std::fs::read(&summary).unwrap();
    assert!(
        kept.len() > 4096,
        "the summary is larger than the limit below"
    );
    // The second batch may write files of at most 4 KiB (EFBIG past that, as on a full disk).
    let file = write_file(&dir, "swept.yaml", &small_sweep(0.06));
    let mut command = stewart_run();
    command
        .args([
            "--quiet",
            "--no-record",
            "--out",
            out.to_str().unwrap(),
            file.to_str().unwrap(),
        ])
        .current_dir(repo_root());
    // SAFETY: setrlimit and signal are async-signal-safe; the child runs nothing else first.
    unsafe {
        command.pre_exec(|| {
            let limit = libc::rlimit {
                rlim_cur: 4096,
                rlim_max: 4096,
            };
            libc::setrlimit(libc::RLIMIT_FSIZE, &limit);
            libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
            Ok(())
        });
    }
    let second = command.output().unwrap();
    let err = stderr(&second);
    assert_eq!(second.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("{}: cannot write", summary.display())),
        "{err}"
    );
    assert!(
        std::fs::read(&summary).unwrap() == kept,
        "summary.json was cut"
    );
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}
