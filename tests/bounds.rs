//! A bound violated on purpose fails the run (exit 1) with actual vs expected in the message,
//! in the verdict table, summary.json and junit.xml; an `expect: fail` that passes is a failure.

mod common;
use common::*;

/// The hold-voltage scenario holds z = 0.25 m; a bound asking for 0.26 m must fail.
const HOLD: &str = "duration_s: 0.2\nmodel:\n  integrator: rk4\ncontroller: {kind: open_loop, period_s: 0.001, source: constant, voltage_v: 0.1233}\n";

#[test]
fn violated_bound_reports_actual_and_expected() {
    let dir = scratch_dir("violated");
    let file = write_file(
        &dir,
        "too_high.yaml",
        &format!("{HOLD}bounds:\n  - final: {{signal: pose.z, value: 0.26, tolerance: 0.0001}}\n  - leg_stroke: {{}}\n"),
    );
    let out = dir.join("runs");
    let output = run(&[
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        file.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
    let message = "pose.z final = 0.2500 m, expected 0.2600 ± 1.000e-4 m";
    assert!(stdout(&output).contains(message), "{}", stdout(&output));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let scenario = &summary["scenarios"][0];
    assert_eq!(scenario["verdict"], "fail");
    let bound = scenario["bounds"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["name"] == "final pose.z")
        .unwrap();
    assert_eq!(bound["pass"], false);
    assert!((bound["actual"].as_f64().unwrap() - 0.25).abs() < 5e-5);
    assert_eq!(bound["expected"], "0.2600 ± 1.000e-4 m");
    assert_eq!(bound["message"], message);
    let junit = std::fs::read_to_string(out.join("junit.xml")).unwrap();
    assert_eq!(junit.matches("<failure ").count(), 1, "{junit}");
    assert!(junit.contains(message), "{junit}");
}

#[test]
fn expected_failure_that_passes_is_a_failure() {
    let dir = scratch_dir("unexpected-pass");
    let file = write_file(
        &dir,
        "lenient.yaml",
        &format!("expect: fail\n{HOLD}bounds:\n  - final: {{signal: pose.z, value: 0.25, tolerance: 0.001}}\n"),
    );
    let out = dir.join("runs");
    let output = run(&[
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        file.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(1));
    assert!(
        stdout(&output).contains("UNEXPECTED PASS"),
        "{}",
        stdout(&output)
    );
}

#[test]
fn divergence_fails_the_run_with_the_reason() {
    // A negative proportional gain drives the legs away from the reference until the plant
    // leaves its physical envelope: the integration stops and `no_divergence` fails.
    let dir = scratch_dir("diverge");
    let file = write_file(
        &dir,
        "runaway.yaml",
        "duration_s: 6.0\ncontroller: {kind: pid, period_s: 0.001, kp: -20000, ki: 0, kd: 0}\nreference:\n  add:\n    - step: {axis: z, amplitude: -0.001}\nbounds:\n  - leg_stroke: {}\n",
    );
    let out = dir.join("runs");
    // Run it together with a good scenario: the divergence must not disturb the other run.
    let output = run(&[
        "--quiet",
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
        file.to_str().unwrap(),
        "scenarios/hold_voltage.yaml",
    ]);
    assert_eq!(output.status.code(), Some(1), "{}", stdout(&output));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let scenarios = summary["scenarios"].as_array().unwrap();
    let hold = scenarios.iter().find(|s| s["name"] == "hold_voltage");
    assert_eq!(hold.expect("the other scenario ran")["verdict"], "pass");
    let runaway = scenarios
        .iter()
        .position(|s| s["name"] == "runaway")
        .unwrap();
    assert!(
        out.join("runaway.mcap").is_file(),
        "recorded up to the divergence"
    );
    let bounds = summary["scenarios"][runaway]["bounds"]
        .as_array()
        .unwrap()
        .clone();
    let divergence = bounds
        .iter()
        .find(|b| b["name"] == "no_divergence")
        .unwrap();
    assert_eq!(divergence["pass"], false);
    assert!(
        divergence["message"].as_str().unwrap().contains("diverged"),
        "{divergence}"
    );
    assert!(
        summary["scenarios"][runaway]["simulated_s"]
            .as_f64()
            .unwrap()
            < 6.0
    );
}
