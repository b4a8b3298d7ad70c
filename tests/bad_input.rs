//! Bad input never panics: every case exits with code 2 and a message naming the file and the
//! line (and, where it applies, the valid choices).

mod common;
use common::*;

const OPEN_LOOP: &str =
    "controller: {kind: open_loop, period_s: 0.001, source: constant, voltage_v: 0}\n";

/// Runs `stewart-run <file>` and `stewart-run validate <file>`; both must exit 2 and name
/// `file:line:`. Returns stderr of the run.
fn rejected(name: &str, text: &str, line: u32) -> String {
    let dir = scratch_dir(&format!("bad-{name}"));
    let file = write_file(&dir, &format!("{name}.yaml"), text);
    let out = dir.join("runs");
    let run_output = run(&[
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        file.to_str().unwrap(),
    ]);
    let validate_output = run(&["validate", file.to_str().unwrap()]);
    for output in [&run_output, &validate_output] {
        assert_eq!(output.status.code(), Some(2), "{name}: {}", stderr(output));
        let err = stderr(output);
        let location = format!("{}:{line}:", file.display());
        assert!(
            err.contains(&location),
            "{name}: expected `{location}` in:\n{err}"
        );
        assert!(err.contains("help:"), "{name}: says what to do:\n{err}");
        assert!(!err.contains("panicked"), "{name}: no panic:\n{err}");
    }
    assert!(
        !out.join("summary.json").exists(),
        "{name}: nothing runs on bad input"
    );
    stderr(&run_output)
}

#[test]
fn malformed_yaml() {
    let err = rejected(
        "malformed",
        "duration_s: 1.0\ncontroller:\n  kind: pid\n  period_s: 0.001\n   kp: [1\n",
        5,
    );
    assert!(err.contains("error:"), "{err}");
}

#[test]
fn unknown_key_lists_the_valid_keys() {
    let text = format!(
        "duration_s: 1.0\n{OPEN_LOOP}bounds:\n  - final: {{signal: pose.z, value: 0.25, tolerance: 0.001, tolerence: 2}}\n"
    );
    let err = rejected("unknown_key", &text, 4);
    assert!(err.contains("unknown field `tolerence`"), "{err}");
    assert!(err.contains("`signal`, `value`, `tolerance`"), "{err}");
}

#[test]
fn unknown_link_mode_lists_the_modes() {
    let text = format!("duration_s: 1.0\n{OPEN_LOOP}link:\n  mode: pipelind\n");
    let err = rejected("link_mode", &text, 4);
    assert!(
        err.contains("`pipelind`") && err.contains("`lockstep_v1`") && err.contains("`pipelined`"),
        "{err}"
    );
}

#[test]
fn unknown_key_under_link_lists_mode() {
    let text = format!("duration_s: 1.0\n{OPEN_LOOP}link: {{mode: pipelined, baud: 9600}}\n");
    let err = rejected("link_key", &text, 3);
    assert!(
        err.contains("unknown field `baud`") && err.contains("`mode`"),
        "{err}"
    );
}

#[test]
fn unknown_top_level_key() {
    let text = format!("duration_s: 1.0\n{OPEN_LOOP}durations: 2\n");
    let err = rejected("unknown_top", &text, 3);
    assert!(
        err.contains("`duration_s`") && err.contains("`bounds`"),
        "{err}"
    );
}

#[test]
fn wrong_type() {
    let err = rejected(
        "wrong_type",
        &format!("{OPEN_LOOP}duration_s: one second\n"),
        2,
    );
    assert!(
        err.contains("floating point") || err.contains("invalid type"),
        "{err}"
    );
}

#[test]
fn nan_in_the_initial_pose() {
    let text = format!("duration_s: 1.0\n{OPEN_LOOP}initial:\n  pose: [0, 0, .nan, 0, 0, 0]\n");
    let err = rejected("nan", &text, 4);
    assert!(err.contains("NaN") && err.contains("(z)"), "{err}");
}

#[test]
fn unreachable_initial_pose() {
    let text = format!("duration_s: 1.0\n{OPEN_LOOP}initial:\n  pose: [0, 0, 0.5, 0, 0, 0]\n");
    let err = rejected("unreachable", &text, 4);
    assert!(
        err.contains("unreachable") && err.contains("stroke"),
        "{err}"
    );
}

#[test]
fn unstable_integrator_step() {
    // Forward Euler on the current needs h < 2L/R = 2 · 0.238 mH / 2.18 Ω = 0.218 ms.
    let text = format!(
        "duration_s: 1.0\nmodel:\n  integrator: euler\n  plant_step_s: 0.0005\n{OPEN_LOOP}"
    );
    let err = rejected("unstable", &text, 4);
    assert!(err.contains("euler") && err.contains("2·L/R"), "{err}");
}

#[test]
fn unknown_signal_lists_valid_signals() {
    let text = format!(
        "duration_s: 1.0\n{OPEN_LOOP}bounds:\n  - max: {{signal: pose.height, value: 1}}\n"
    );
    let err = rejected("signal", &text, 4);
    assert!(
        err.contains("unknown signal `pose.height`") && err.contains("leg_length.{1,2,3,4,5,6}"),
        "{err}"
    );
}

#[test]
fn unknown_parameter_lists_valid_paths() {
    let text =
        format!("duration_s: 1.0\nmodel:\n  params:\n    motor.resistance: 2.0\n{OPEN_LOOP}");
    let err = rejected("param", &text, 4);
    assert!(err.contains("motor.resistance_ohm"), "{err}");
}

#[test]
fn unknown_controller_key() {
    let text = "duration_s: 1.0\ncontroller:\n  kind: pid\n  period_s: 0.001\n  kp: 1\n  ki: 0\n  kd: 0\n  kq: 3\n";
    let err = rejected("controller", text, 8);
    assert!(err.contains("unknown field `kq`"), "{err}");
}

#[test]
fn missing_reference_csv() {
    let text = format!("duration_s: 1.0\n{OPEN_LOOP}reference:\n  csv: no_such_file.csv\n");
    let err = rejected("csv", &text, 4);
    assert!(err.contains("no_such_file.csv"), "{err}");
}

#[test]
fn one_bad_file_stops_the_batch_before_anything_runs() {
    let dir = scratch_dir("bad-batch");
    let bad = write_file(&dir, "bad.yaml", "duration_s: [\n");
    let out = dir.join("runs");
    let output = run(&[
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "scenarios/hold_voltage.yaml",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(2));
    assert!(!out.join("hold_voltage.mcap").exists());
}

#[test]
fn missing_file_and_unknown_target() {
    let output = run(&["no/such/scenario.yaml"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("no/such/scenario.yaml"));
    let output = run(&["--target", "board", "scenarios/hold_voltage.yaml"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("serial:<path>"),
        "{}",
        stderr(&output)
    );
    let output = run(&[
        "--target",
        "serial:/dev/ttyNOPE9",
        "--quiet",
        "scenarios/hold_voltage.yaml",
    ]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("no such serial port"),
        "{}",
        stderr(&output)
    );
}

/// A lean build (without the `rerun` feature) says how to get `replay`, with exit code 2.
#[cfg(not(feature = "rerun"))]
#[test]
fn replay_without_the_rerun_feature_says_how_to_enable_it() {
    let out = run(&["replay", "runs/anything.mcap"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let message = stderr(&out);
    assert!(message.contains("--features rerun"), "{message}");
    assert!(
        message.contains("pip install rerun-sdk==0.36.3"),
        "{message}"
    );
}
