//! Every size and count derived from input is bounded: fault delays, durations, sweep sizes,
//! `--jobs`, input file sizes and names are checked before anything runs (exit 2, the file,
//! the line, what to do), and the reference CSV is read by its header.

mod common;
use common::*;
use std::path::Path;
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

const PID: &str =
    "controller: {kind: pid, period_s: 0.001, kp: 20000, ki: 200000, kd: 40, anti_windup: clamp}\n";

/// Runs `stewart-run args…`, killed after `limit` (then the test fails: the input was not
/// refused promptly).
fn run_within(args: &[&str], limit: Duration) -> Output {
    let mut child = stewart_run()
        .args(args)
        .current_dir(repo_root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            child.kill().unwrap();
            child.wait().unwrap();
            panic!("stewart-run {args:?} still ran after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

/// `validate` and a run of `file` both exit 2 within a minute, naming `file:line:` and saying
/// what to do; returns the run's stderr.
fn refused(file: &Path, line: u32) -> String {
    let out = file.parent().unwrap().join("runs");
    let mut err = String::new();
    for args in [
        vec!["validate", file.to_str().unwrap()],
        vec![
            "--quiet",
            "--out",
            out.to_str().unwrap(),
            file.to_str().unwrap(),
        ],
    ] {
        let output = run_within(&args, Duration::from_secs(60));
        err = stderr(&output);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {err}");
        let location = format!("{}:{line}:", file.display());
        assert!(err.contains(&location), "expected `{location}` in:\n{err}");
        assert!(err.contains("help:"), "says what to do:\n{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    assert!(!out.join("summary.json").exists(), "nothing runs");
    err
}

#[test]
fn huge_sensor_delays_are_refused_at_validation() {
    let dir = scratch_dir("delay");
    let samples = write_file(
        &dir,
        "samples.yaml",
        &format!("duration_s: 0.1\n{PID}faults:\n  sensor:\n    delay_samples: 4294967295\n"),
    );
    let err = refused(&samples, 5);
    assert!(
        err.contains("delay_samples") && err.contains("100 controller periods"),
        "{err}"
    );
    let seconds = write_file(
        &dir,
        "seconds.yaml",
        &format!("duration_s: 0.1\n{PID}faults:\n  sensor:\n    delay_s: 1.0e12\n"),
    );
    let err = refused(&seconds, 5);
    assert!(err.contains("delay_s"), "{err}");
    // A delay as long as the run is still accepted.
    let whole = write_file(
        &dir,
        "whole.yaml",
        &format!("duration_s: 0.1\n{PID}faults:\n  sensor:\n    delay_samples: 100\n"),
    );
    let output = run(&["validate", whole.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
}

#[test]
fn durations_beyond_the_limit_or_between_periods_are_refused() {
    let dir = scratch_dir("durations");
    for (name, duration) in [
        ("long", "1.0e9"),
        ("overflow", "1.8e16"),
        ("huge", "1.0e308"),
    ] {
        let file = write_file(
            &dir,
            &format!("{name}.yaml"),
            &format!("duration_s: {duration}\n{PID}"),
        );
        let err = refused(&file, 1);
        assert!(err.contains("more than the limit of 3600000"), "{err}");
    }
    let file = write_file(&dir, "between.yaml", &format!("duration_s: 0.0001\n{PID}"));
    let err = refused(&file, 1);
    assert!(
        err.contains("not a whole number of controller periods"),
        "{err}"
    );
    assert!(
        err.contains("duration_s: 0.001"),
        "suggests the next whole duration: {err}"
    );
    // The longest accepted run: the limit itself.
    let file = write_file(&dir, "longest.yaml", &format!("duration_s: 3600\n{PID}"));
    let output = run_within(
        &["validate", file.to_str().unwrap()],
        Duration::from_secs(300),
    );
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
}

#[test]
fn a_sweep_beyond_the_limit_is_refused_before_any_variant_is_made() {
    let dir = scratch_dir("sweep-size");
    // 16 paths of 16 values: 2^64 variants, which a u64 product wraps to 0.
    let mut text = format!("name: big\nduration_s: 0.01\n{PID}sweep:\n  grid:\n");
    for path in 0..16 {
        let values: Vec<String> = (0..16).map(|v| v.to_string()).collect();
        text.push_str(&format!(
            "    model.params.p{path}: [{}]\n",
            values.join(", ")
        ));
    }
    let file = write_file(&dir, "big.yaml", &text);
    let err = refused(&file, 5);
    assert!(
        err.contains("variants, more than the limit of 1000000"),
        "{err}"
    );
}

#[test]
fn jobs_are_capped_at_the_work_and_absurd_values_refused() {
    let dir = scratch_dir("jobs");
    let file = write_file(
        &dir,
        "tiny.yaml",
        &format!("name: tiny\nduration_s: 0.003\n{PID}"),
    );
    let out = dir.join("runs");
    let output = run_within(
        &[
            "--quiet",
            "--jobs",
            "64",
            "--out",
            out.to_str().unwrap(),
            file.to_str().unwrap(),
        ],
        Duration::from_secs(60),
    );
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(
        stdout(&output).contains("with 1 job(s)"),
        "{}",
        stdout(&output)
    );
    let output = run(&[
        "--jobs",
        "5000",
        "--out",
        out.to_str().unwrap(),
        file.to_str().unwrap(),
    ]);
    let err = stderr(&output);
    assert_eq!(output.status.code(), Some(2), "{err}");
    assert!(err.contains("--jobs") && err.contains("1..=1024"), "{err}");
}

#[test]
fn oversized_input_files_are_refused() {
    let dir = scratch_dir("sizes");
    // A valid scenario padded with comments past 16 MiB.
    let padding = "# padding\n".repeat((16 << 20) / 10 + 1);
    let big = write_file(
        &dir,
        "big.yaml",
        &format!("duration_s: 0.01\n{PID}{padding}"),
    );
    let err = refused_without_line(&big);
    assert!(err.contains("larger than 16 MiB"), "{err}");
    // A parameter file past 1 MiB, and /dev/zero as the parameter file and as the CSV.
    let params = write_file(
        &dir,
        "params.yaml",
        &"# padding\n".repeat((1 << 20) / 10 + 1),
    );
    for (name, model) in [
        (
            "params_big",
            format!("model: {{params_file: {}}}\n", params.display()),
        ),
        (
            "params_zero",
            "model: {params_file: /dev/zero}\n".to_string(),
        ),
    ] {
        let file = write_file(
            &dir,
            &format!("{name}.yaml"),
            &format!("duration_s: 0.01\n{PID}{model}"),
        );
        let err = refused(&file, 3);
        assert!(err.contains("larger than 1 MiB"), "{err}");
    }
    let file = write_file(
        &dir,
        "csv_zero.yaml",
        &format!("duration_s: 0.01\n{PID}reference: {{csv: /dev/zero}}\n"),
    );
    let err = refused(&file, 3);
    assert!(err.contains("larger than 64 MiB"), "{err}");
    // The scenario file itself on /dev/zero.
    let err = refused_without_line(Path::new("/dev/zero"));
    assert!(err.contains("larger than 16 MiB"), "{err}");
    // The files of `--baseline` (a sparse file past 1 GiB, refused from its size), of
    // `--paper-claims`, `inspect --params` and `bench --scenario`.
    let baseline = dir.join("huge_baseline.json");
    std::fs::File::create(&baseline)
        .unwrap()
        .set_len((1 << 30) + 1)
        .unwrap();
    let baseline = baseline.to_str().unwrap();
    let out = dir.join("runs");
    let out = out.to_str().unwrap();
    let scenario = "scenarios/pid_step_heave.yaml";
    let params = [
        "inspect",
        "--pose",
        "0,0,0.25,0,0,0",
        "--params",
        "/dev/zero",
    ];
    for (args, file, limit) in [
        (
            &["--baseline", baseline, "--out", out, scenario][..],
            baseline,
            "larger than 1024 MiB",
        ),
        (
            &["--paper-claims", "/dev/zero", "--out", out, scenario],
            "/dev/zero",
            "larger than 16 MiB",
        ),
        (&params, "/dev/zero", "larger than 1 MiB"),
        (
            &["bench", "--runs", "1", "--scenario", "/dev/zero"],
            "/dev/zero",
            "larger than 16 MiB",
        ),
    ] {
        let output = run_within(args, Duration::from_secs(60));
        let err = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(file) && err.contains(limit), "{err}");
    }
}

/// `refused` for a file whose error has no line (the whole file is refused).
fn refused_without_line(file: &Path) -> String {
    let output = run_within(
        &["validate", file.to_str().unwrap()],
        Duration::from_secs(60),
    );
    let err = stderr(&output);
    assert_eq!(output.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("{}: error:", file.display())),
        "{err}"
    );
    err
}

#[test]
fn names_too_long_for_their_files_are_refused_at_validation() {
    let dir = scratch_dir("names");
    let name = "n".repeat(300);
    let file = write_file(
        &dir,
        "long_name.yaml",
        &format!("name: {name}\nduration_s: 0.01\n{PID}"),
    );
    let err = refused(&file, 1);
    assert!(
        err.contains("300 bytes long, more than the limit of 233"),
        "{err}"
    );
    // A sweep whose variant names grow past the limit.
    let base = "s".repeat(230);
    let file = write_file(
        &dir,
        "long_variants.yaml",
        &format!("name: {base}\nduration_s: 0.01\n{PID}sweep:\n  grid:\n    controller.kp: [20000, 30000]\n"),
    );
    let err = refused(&file, 5);
    assert!(err.contains("more than the limit of 233"), "{err}");
    // The longest name runs and writes every file named after it.
    let longest = "l".repeat(233);
    let file = write_file(
        &dir,
        "longest.yaml",
        &format!("name: {longest}\nduration_s: 0.02\n{PID}reference:\n  add:\n    - step: {{axis: roll, amplitude: 0.001, at_s: 0.01}}\n    - step: {{axis: z, amplitude: 0.001, at_s: 0.01}}\n"),
    );
    let out = dir.join("runs");
    run_passing(&out, &file);
    assert!(out.join(format!("{longest}.mcap")).exists());
    assert!(out
        .join("plots")
        .join(format!("{longest}_error_orientation.svg"))
        .exists());
}

/// The summary's metrics of `stewart-run --no-record` on a scenario following `csv_text`.
fn csv_metrics(dir: &Path, name: &str, csv_text: &str) -> Result<serde_json::Value, String> {
    write_file(dir, &format!("{name}.csv"), csv_text);
    let file = write_file(
        dir,
        &format!("{name}.yaml"),
        &format!("name: {name}\nduration_s: 0.2\n{PID}reference: {{csv: {name}.csv}}\n"),
    );
    let out = dir.join(format!("runs-{name}"));
    let output = run(&[
        "--quiet",
        "--no-record",
        "--out",
        out.to_str().unwrap(),
        file.to_str().unwrap(),
    ]);
    if output.status.code() != Some(0) {
        return Err(stderr(&output));
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    Ok(summary["scenarios"][0]["metrics"].clone())
}

#[test]
fn the_csv_header_names_the_columns() {
    let dir = scratch_dir("csv-header");
    let rows = [(0.0, 0.25), (0.1, 0.252), (0.2, 0.251)];
    let ordered: String = std::iter::once("t_s,x,y,z,roll,pitch,yaw\n".to_string())
        .chain(rows.iter().map(|(t, z)| format!("{t},0,0,{z},0,0.001,0\n")))
        .collect();
    let shuffled: String = std::iter::once("z, pitch ,t_s,yaw,x,roll,y\n".to_string())
        .chain(rows.iter().map(|(t, z)| format!("{z},0.001,{t},0,0,0,0\n")))
        .collect();
    let a = csv_metrics(&dir, "ordered", &ordered).unwrap();
    let b = csv_metrics(&dir, "shuffled", &shuffled).unwrap();
    assert_eq!(a, b, "the same trajectory whatever the column order");
    for (name, text, what) in [
        (
            "headerless",
            ordered
                .lines()
                .skip(1)
                .map(|l| format!("{l}\n"))
                .collect::<String>(),
            "no header line",
        ),
        (
            "unknown",
            ordered.replacen("pitch", "pich", 1),
            "unknown column `pich`",
        ),
        (
            "missing",
            ordered.replacen(",yaw", "", 1),
            "missing column(s) yaw",
        ),
        (
            "twice",
            ordered.replacen("yaw", "z", 1),
            "column `z` is named twice",
        ),
    ] {
        let err = csv_metrics(&dir, name, &text).unwrap_err();
        assert!(err.contains(&format!("{name}.csv:1:")), "{name}: {err}");
        assert!(err.contains(what) && err.contains("help:"), "{name}: {err}");
    }
}
