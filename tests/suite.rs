//! The committed scenario suite gives its expected verdicts, and the outputs say so.

mod common;
use common::*;

#[test]
fn every_suite_scenario_gives_its_expected_verdict() {
    let out = scratch_dir("suite");
    let output = run(&[
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "scenarios/*.yaml",
    ]);
    assert_eq!(
        output.status.code(),
        Some(0),
        "stdout:\n{}\nstderr:\n{}",
        stdout(&output),
        stderr(&output)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let scenarios = summary["scenarios"].as_array().unwrap();
    let files: Vec<_> = std::fs::read_dir(repo_root().join("scenarios"))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().extension().is_some_and(|x| x == "yaml"))
        .collect();
    assert_eq!(scenarios.len(), files.len(), "one report per scenario file");
    let mut expected_failures = 0;
    for s in scenarios {
        let name = s["name"].as_str().unwrap();
        let text = std::fs::read_to_string(repo_root().join(s["file"].as_str().unwrap())).unwrap();
        let meant_to_fail = text.lines().any(|l| l.trim() == "expect: fail");
        let verdict = s["verdict"].as_str().unwrap();
        if meant_to_fail {
            expected_failures += 1;
            assert_eq!(verdict, "expected_fail", "{name}");
            assert!(
                s["bounds"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .any(|b| b["pass"] == false),
                "{name}: an expected failure violates a bound"
            );
        } else {
            assert_eq!(verdict, "pass", "{name}: {}", s["bounds"]);
        }
        assert!(
            out.join(format!("{name}.mcap")).is_file(),
            "{name}.mcap written"
        );
    }
    assert!(
        expected_failures >= 2,
        "the suite has at least two expected failures"
    );
    for figure in ["fig4", "fig5", "fig6"] {
        assert!(
            scenarios
                .iter()
                .any(|s| s["name"].as_str().unwrap().starts_with(figure)),
            "a scenario for paper {figure}"
        );
    }
    let junit = std::fs::read_to_string(out.join("junit.xml")).unwrap();
    assert_eq!(junit.matches("<testcase ").count(), scenarios.len());
    assert!(junit.contains(r#"failures="0" errors="0""#), "{junit}");
    let table = stdout(&output);
    assert!(
        table.contains("expected fail") && table.contains("real-time"),
        "{table}"
    );
}

#[test]
fn validate_accepts_the_whole_suite() {
    let output = run(&["validate", "scenarios/*.yaml"]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(stdout(&output).contains(" valid, 0 invalid"));
}

#[test]
fn progress_is_plain_lines_without_a_terminal_and_silent_with_quiet() {
    let out = scratch_dir("progress");
    let output = run(&[
        "--out",
        out.to_str().unwrap(),
        "scenarios/hold_voltage.yaml",
    ]);
    assert_eq!(output.status.code(), Some(0));
    assert!(
        stderr(&output).contains("[1/1] hold_voltage ... pass"),
        "{}",
        stderr(&output)
    );
    let quiet = run(&[
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "scenarios/hold_voltage.yaml",
    ]);
    assert_eq!(stderr(&quiet), "");
}
