//! End-to-end tests of the batch reports: report.md (insta snapshot), the baseline gate (a
//! deliberate drift is caught and named, exit 1), junit.xml parsed back against summary.json,
//! the SVG plots as XML, and report.html rendered in headless Chromium.

mod common;

use common::{repo_root, run, scratch_dir, stdout, write_file};
use std::path::Path;

/// The fixed scenario set of the snapshot: the three paper figures, the closed-loop step the
/// HIL claim replays, and an expected failure.
const SNAPSHOT_SET: [&str; 5] = [
    "scenarios/fig4_constant_voltage.yaml",
    "scenarios/fig5_zero_voltage_continuous.yaml",
    "scenarios/fig6_zero_voltage_discrete.yaml",
    "scenarios/pid_step_heave.yaml",
    "scenarios/fail_tight_settling.yaml",
];

fn run_set(out: &Path, extra: &[&str]) -> std::process::Output {
    let out = out.to_str().unwrap();
    let mut args: Vec<&str> = vec!["--quiet", "--out", out];
    args.extend_from_slice(extra);
    args.extend_from_slice(&SNAPSHOT_SET);
    run(&args)
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn report_md_is_deterministic_and_matches_the_snapshot() {
    let out = scratch_dir("report-snapshot");
    let output = run_set(&out, &["--baseline", "reports/baseline.json"]);
    assert_eq!(output.status.code(), Some(0), "{}", stdout(&output));
    let md = read(&out.join("report.md"));
    // No absolute paths and no wall times in the report.
    assert!(
        !md.contains(out.to_str().unwrap()),
        "absolute output path in report.md"
    );
    assert!(
        !md.contains(repo_root().to_str().unwrap()),
        "absolute repo path in report.md"
    );
    assert!(!md.contains("wall"), "wall time in report.md");
    insta::assert_snapshot!("report_md", md);

    // The set covers every scenario the paper claims name, and on the sim target the model's
    // claims hold (Fig. 4 rises, Figs. 5/6 sink alike at the closed-form speed); the HIL claim
    // is about the board: on sim (where the replay differs by 0 by construction) it is not
    // checked, whatever its measurement says.
    let summary: serde_json::Value =
        serde_json::from_str(&read(&out.join("summary.json"))).unwrap();
    let claims = summary["paper"]
        .as_array()
        .expect("paper claims in summary.json");
    assert_eq!(claims.len(), 3);
    for claim in &claims[..2] {
        assert_eq!(claim["verdict"], "holds", "{claim}");
    }
    assert_eq!(claims[2]["verdict"], "not_checked_on_target");
    assert!(claims[2]["targets"].get("sim").is_none(), "{}", claims[2]);
    assert_eq!(claims[2]["targets"]["qemu"], "not_run");
    assert!(md.contains("| not checked on a controller target |"));

    // report.html shows code spans as <code>, never as literal backticks.
    let html = read(&out.join("report.html"));
    assert!(
        html.contains("<code>sim</code>"),
        "no code span in report.html"
    );
    assert!(!html.contains('`'), "a literal backtick in report.html");

    // Every plot the report links exists and is well-formed SVG with axes labels and a legend.
    let mut linked = 0;
    for line in md.lines().filter(|l| l.starts_with("![")) {
        let file = line
            .split("](")
            .nth(1)
            .and_then(|rest| rest.strip_suffix(')'))
            .expect("image link");
        let svg = read(&out.join(file));
        let doc = roxmltree::Document::parse(&svg)
            .unwrap_or_else(|e| panic!("{file} is not well-formed XML: {e}"));
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "svg");
        let texts: Vec<&str> = root
            .descendants()
            .filter(|n| n.has_tag_name("text"))
            .filter_map(|n| n.text())
            .collect();
        assert!(texts.contains(&"t [s]"), "{file}: no time axis label");
        assert!(
            texts.iter().any(|t| t.contains('[') && *t != "t [s]"),
            "{file}: no y axis label with unit"
        );
        let polylines = root
            .descendants()
            .filter(|n| n.has_tag_name("polyline"))
            .count();
        assert!(polylines >= 1, "{file}: no data line");
        // Every y tick has its own label (a signal moving microns around 0.25 m included).
        let y_labels: Vec<&str> = root
            .descendants()
            .filter(|n| n.has_tag_name("text") && n.attribute("text-anchor") == Some("end"))
            .filter_map(|n| n.text())
            .collect();
        let distinct: std::collections::BTreeSet<&&str> = y_labels.iter().collect();
        assert_eq!(
            distinct.len(),
            y_labels.len(),
            "{file}: y ticks {y_labels:?}"
        );
        for p in root.descendants().filter(|n| n.has_tag_name("polyline")) {
            let points = p.attribute("points").unwrap_or("").split(' ').count();
            assert!(points <= 2000, "{file}: {points} points, not decimated");
        }
        linked += 1;
    }
    assert!(linked >= 20, "only {linked} plots linked");
}

#[test]
fn a_deliberate_drift_is_caught_and_named_with_exit_1() {
    let dir = scratch_dir("report-drift");
    let original = read(&repo_root().join("scenarios/pid_step_heave.yaml"));
    // Same scenario (same name), motor resistance +20 %.
    let drifted = original.replacen(
        "duration_s: 1.0\n",
        &format!(
            "duration_s: 1.0\nmodel:\n  params:\n    motor.resistance_ohm: {}\n",
            stewart_model::Params::default().motor.resistance_ohm * 1.2
        ),
        1,
    );
    assert_ne!(drifted, original, "the override was not inserted");
    let scenario = write_file(&dir, "pid_step_heave.yaml", &drifted);
    let baseline_path = repo_root().join("reports/baseline.json");
    let out = dir.join("out");
    let output = run(&[
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--baseline",
        baseline_path.to_str().unwrap(),
        scenario.to_str().unwrap(),
    ]);
    let text = stdout(&output);
    assert_eq!(output.status.code(), Some(1), "{text}");

    // The message names the metric, the baseline value, the actual value and the tolerance.
    let baseline: serde_json::Value = serde_json::from_str(&read(&baseline_path)).unwrap();
    let expected_peak = baseline["scenarios"]["pid_step_heave"]["metrics"]["peak_current_a"]
        .as_f64()
        .unwrap();
    let line = text
        .lines()
        .find(|l| l.contains("pid_step_heave: peak_current_a drifted"))
        .unwrap_or_else(|| panic!("no peak_current_a drift line in:\n{text}"));
    assert!(
        line.contains(&format!("baseline {expected_peak:?},")),
        "{line}"
    );
    assert!(
        line.contains("actual ") && line.contains("tolerance "),
        "{line}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&read(&out.join("summary.json"))).unwrap();
    let actual_peak = summary["scenarios"][0]["metrics"]["peak_current_a"]
        .as_f64()
        .unwrap();
    assert!(line.contains(&format!("actual {actual_peak:?},")), "{line}");
    // A larger resistance limits the current: the drift goes the physical way.
    assert!(
        actual_peak < expected_peak,
        "{actual_peak} vs {expected_peak}"
    );
    let failures = summary["baseline"]["findings"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f["severity"] == "failure")
        .count();
    assert!(failures >= 3, "{failures}");
    let junit = read(&out.join("junit.xml"));
    assert!(junit.contains(r#"type="baseline""#));

    // Control: the unchanged scenario passes against the same baseline.
    let output = run(&[
        "--quiet",
        "--out",
        dir.join("control").to_str().unwrap(),
        "--baseline",
        "reports/baseline.json",
        "scenarios/pid_step_heave.yaml",
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stdout(&output));
}

#[test]
fn update_baseline_writes_sorted_deterministic_json() {
    let dir = scratch_dir("report-update");
    let baseline = dir.join("baseline.json");
    for out in ["a", "b"] {
        let output = run(&[
            "--quiet",
            "--out",
            dir.join(out).to_str().unwrap(),
            "--baseline",
            baseline.to_str().unwrap(),
            "--update-baseline",
            "scenarios/fail_tight_settling.yaml",
        ]);
        assert_eq!(output.status.code(), Some(0), "{}", stdout(&output));
    }
    let text = read(&baseline);
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    let metrics = value["scenarios"]["fail_tight_settling"]["metrics"]
        .as_object()
        .unwrap();
    let keys: Vec<&String> = metrics.keys().collect();
    let mut sorted = keys.clone();
    sorted.sort();
    assert_eq!(keys, sorted);
    assert!(metrics.contains_key("settling_time_s.z"));
    // Comparing the same scenario with the baseline it just wrote passes.
    let output = run(&[
        "--quiet",
        "--out",
        dir.join("c").to_str().unwrap(),
        "--baseline",
        baseline.to_str().unwrap(),
        "scenarios/fail_tight_settling.yaml",
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stdout(&output));
}

#[test]
fn junit_xml_matches_summary_json() {
    let dir = scratch_dir("report-junit");
    // One scenario that fails two bounds (expected to pass), next to an expected failure.
    let failing = write_file(
        &dir,
        "impossible_rise.yaml",
        "name: impossible_rise\nduration_s: 0.2\nmodel: {integrator: exponential}\ncontroller:\n  kind: open_loop\n  period_s: 0.001\n  source: constant\n  voltage_v: 1.0\nbounds:\n  - min: {signal: pose.z, value: 0.3, at_end: true}\n  - max: {signal: pose.z, value: 0.2}\n  - leg_stroke: {}\n",
    );
    let out = dir.join("out");
    let output = run(&[
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        failing.to_str().unwrap(),
        "scenarios/fail_tight_settling.yaml",
    ]);
    assert_eq!(output.status.code(), Some(1), "{}", stdout(&output));
    let summary: serde_json::Value =
        serde_json::from_str(&read(&out.join("summary.json"))).unwrap();
    let xml = read(&out.join("junit.xml"));
    let doc = roxmltree::Document::parse(&xml).expect("junit.xml is well-formed XML");
    let suites = doc.root_element();
    assert_eq!(suites.tag_name().name(), "testsuites");
    let suite = suites
        .children()
        .find(|n| n.has_tag_name("testsuite"))
        .expect("a testsuite");
    let cases: Vec<_> = suite
        .children()
        .filter(|n| n.has_tag_name("testcase"))
        .collect();
    let scenarios = summary["scenarios"].as_array().unwrap();
    assert_eq!(cases.len(), scenarios.len());
    assert_eq!(
        suite.attribute("tests"),
        Some(scenarios.len().to_string().as_str())
    );
    let mut failed_cases = 0;
    for scenario in scenarios {
        let name = scenario["name"].as_str().unwrap();
        let case = cases
            .iter()
            .find(|c| c.attribute("name") == Some(name))
            .unwrap_or_else(|| panic!("no testcase {name}"));
        assert_eq!(case.attribute("classname"), scenario["target"].as_str());
        let time: f64 = case.attribute("time").unwrap().parse().unwrap();
        assert!((time - scenario["simulated_s"].as_f64().unwrap()).abs() < 1e-6);
        let violated: Vec<&serde_json::Value> = scenario["bounds"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|b| b["pass"] == false)
            .collect();
        let failures: Vec<_> = case
            .children()
            .filter(|n| n.has_tag_name("failure"))
            .collect();
        match scenario["verdict"].as_str().unwrap() {
            "fail" => {
                failed_cases += 1;
                assert_eq!(failures.len(), violated.len(), "{name}");
                for (failure, bound) in failures.iter().zip(&violated) {
                    assert_eq!(failure.attribute("message"), bound["message"].as_str());
                    assert_eq!(failure.attribute("type"), Some("bound"));
                    let detail = failure.text().unwrap_or("");
                    assert!(
                        detail.contains("actual") && detail.contains("expected"),
                        "{detail}"
                    );
                }
            }
            "expected_fail" => {
                assert!(failures.is_empty(), "{name}: an expected failure passes");
                let out = case
                    .children()
                    .find(|n| n.has_tag_name("system-out"))
                    .and_then(|n| n.text())
                    .unwrap_or("");
                assert!(out.contains("expected failure"), "{out}");
                for bound in &violated {
                    assert!(out.contains(bound["message"].as_str().unwrap()));
                }
            }
            other => panic!("{name}: unexpected verdict {other}"),
        }
    }
    assert_eq!(failed_cases, 1);
    assert_eq!(suite.attribute("failures"), Some("1"));
    assert_eq!(suite.attribute("errors"), Some("0"));
}

const CHROMIUM: &str = "/usr/bin/chromium";

#[test]
fn report_html_renders_in_headless_chromium_without_console_errors() {
    let out = scratch_dir("report-html");
    let output = run(&[
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "scenarios/fig5_zero_voltage_continuous.yaml",
        "scenarios/fig6_zero_voltage_discrete.yaml",
        "scenarios/fail_tight_settling.yaml",
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stdout(&output));
    let html = read(&out.join("report.html"));
    // Self-contained: nothing to fetch.
    for external in [
        "<script",
        "<link",
        "src=\"http",
        "href=\"http",
        "@import",
        "url(http",
    ] {
        assert!(!html.contains(external), "report.html contains {external}");
    }
    assert!(
        Path::new(CHROMIUM).exists(),
        "{CHROMIUM} is needed for this test: install Debian's `chromium` (ci/install-system-packages.sh)"
    );
    let profile = out.join("chromium-profile");
    let rendered = std::process::Command::new(CHROMIUM)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(format!("file://{}", out.join("report.html").display()))
        .output()
        .expect("run chromium");
    let dom = String::from_utf8_lossy(&rendered.stdout);
    let log = String::from_utf8_lossy(&rendered.stderr);
    assert!(rendered.status.success(), "chromium failed:\n{log}");
    assert!(
        dom.contains("id=\"summary-table\""),
        "no summary table in the DOM"
    );
    assert!(dom.contains("fig5_zero_voltage_continuous"));
    assert!(
        dom.contains("id=\"paper-table\""),
        "no paper table in the DOM"
    );
    assert!(
        dom.matches("<svg").count() >= 10,
        "plots missing from the DOM"
    );
    for line in log.lines() {
        assert!(
            !(line.contains("Uncaught")
                || line.contains("CONSOLE")
                || line.contains(":ERROR:CONSOLE")),
            "console error: {line}"
        );
    }
}

#[test]
fn bad_baseline_and_claims_files_are_named_with_exit_2() {
    let dir = scratch_dir("report-bad-input");
    let baseline = write_file(
        &dir,
        "baseline.json",
        "{\n  \"scenarios\": {},\n  \"tolerances\": {\"default\": {\"abs\": 1e-9}}\n}\n",
    );
    let output = run(&[
        "--out",
        dir.join("out").to_str().unwrap(),
        "--baseline",
        baseline.to_str().unwrap(),
        "scenarios/fail_tight_settling.yaml",
    ]);
    let err = common::stderr(&output);
    assert_eq!(output.status.code(), Some(2), "{err}");
    assert!(err.contains("baseline.json:3:"), "{err}");
    assert!(err.contains("missing field `rel`"), "{err}");

    let claims = write_file(
        &dir,
        "claims.yaml",
        "claims:\n  - id: x\n    title: t\n    paper: p\n    checks:\n      - criterion: c\n        change: {scenario: s, signal: pose.q}\n",
    );
    let output = run(&[
        "--out",
        dir.join("out").to_str().unwrap(),
        "--paper-claims",
        claims.to_str().unwrap(),
        "scenarios/fail_tight_settling.yaml",
    ]);
    let err = common::stderr(&output);
    assert_eq!(output.status.code(), Some(2), "{err}");
    assert!(
        err.contains("claims.yaml") && err.contains("unknown signal `pose.q`"),
        "{err}"
    );

    // --update-baseline needs the file it rewrites.
    let output = run(&["--update-baseline", "scenarios/fail_tight_settling.yaml"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(common::stderr(&output).contains("--baseline"));
}

#[test]
fn outputs_are_byte_identical_across_runs() {
    let dir = scratch_dir("report-determinism");
    let outputs: Vec<_> = ["a", "b"]
        .iter()
        .map(|name| {
            let out = dir.join(name);
            let output = run(&[
                "--quiet",
                "--jobs",
                if *name == "a" { "1" } else { "2" },
                "--out",
                out.to_str().unwrap(),
                "--baseline",
                "reports/baseline.json",
                "scenarios/fail_tight_settling.yaml",
                "scenarios/pid_step_heave.yaml",
            ]);
            assert_eq!(output.status.code(), Some(0), "{}", stdout(&output));
            out
        })
        .collect();
    let mut compared = 0;
    for file in ["report.md", "report.html", "junit.xml", "summary.json"]
        .into_iter()
        .map(String::from)
        .chain(
            std::fs::read_dir(outputs[0].join("plots"))
                .unwrap()
                .map(|e| format!("plots/{}", e.unwrap().file_name().to_string_lossy())),
        )
    {
        assert_eq!(
            read(&outputs[0].join(&file)),
            read(&outputs[1].join(&file)),
            "{file} differs between two runs"
        );
        compared += 1;
    }
    assert!(compared > 8, "{compared}");
}

#[test]
fn a_run_without_recording_never_reports_an_earlier_batch_s_recording() {
    let out = scratch_dir("report-stale-recording");
    let out_arg = out.to_str().unwrap();
    let fig4 = "scenarios/fig4_constant_voltage.yaml";
    let recorded = run(&["--quiet", "--out", out_arg, fig4]);
    assert_eq!(recorded.status.code(), Some(0), "{}", stdout(&recorded));
    assert!(read(&out.join("report.md")).contains("](plots/fig4_constant_voltage_pose_z.svg)"));
    // The recording of the first batch stays in the directory; this batch does not record.
    let unrecorded = run(&["--quiet", "--no-record", "--out", out_arg, fig4]);
    assert_eq!(unrecorded.status.code(), Some(0), "{}", stdout(&unrecorded));
    assert!(out.join("fig4_constant_voltage.mcap").exists());
    let md = read(&out.join("report.md"));
    assert!(!md.contains("](plots/fig4_constant_voltage_"), "{md}");
    assert!(
        md.contains("_no recording (run without --no-record"),
        "{md}"
    );
    // The paper's Fig. 4 claim needs this batch's recording: not run.
    let summary: serde_json::Value =
        serde_json::from_str(&read(&out.join("summary.json"))).unwrap();
    let fig4_claim = summary["paper"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == "fig4")
        .expect("the fig4 claim");
    assert_eq!(fig4_claim["verdict"], "not_run", "{fig4_claim}");
}

/// hold_voltage barely moves (z drifts 4 µm around 0.25 m): its plots label every y tick
/// apart, as offsets from a base ("0.25 m +", "+5 µm"), on an axis of the minimum span, and
/// say that the signal is flat; the six equal leg lengths are drawn with six dash patterns,
/// so that every leg's colour shows where they overlap.
#[test]
fn flat_signals_get_offset_axes_and_overlapping_legs_stay_visible() {
    let out = scratch_dir("report-flat");
    let output = run(&[
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "scenarios/hold_voltage.yaml",
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stdout(&output));
    for plot in ["hold_voltage_pose_z", "hold_voltage_leg_lengths"] {
        let svg = read(&out.join(format!("plots/{plot}.svg")));
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let texts = |anchor: &str| -> Vec<String> {
            doc.descendants()
                .filter(|n| n.has_tag_name("text") && n.attribute("text-anchor") == Some(anchor))
                .filter_map(|n| n.text().map(str::to_string))
                .collect()
        };
        let y_labels = texts("end");
        let distinct: std::collections::BTreeSet<&String> = y_labels.iter().collect();
        assert!(y_labels.len() >= 3, "{plot}: {y_labels:?}");
        assert_eq!(distinct.len(), y_labels.len(), "{plot}: {y_labels:?}");
        assert!(
            y_labels.iter().all(|l| l.ends_with(" µm")),
            "{plot}: {y_labels:?}"
        );
        assert!(
            texts("start").iter().any(|t| t.ends_with(" m +")),
            "{plot}: no offset base"
        );
        assert!(svg.contains(">flat: varies by "), "{plot}: no flat note");
    }
    let svg = read(&out.join("plots/hold_voltage_leg_lengths.svg"));
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let strokes: std::collections::BTreeSet<(String, String)> = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .map(|n| {
            (
                n.attribute("stroke").unwrap_or("").to_string(),
                n.attribute("stroke-dasharray")
                    .unwrap_or("solid")
                    .to_string(),
            )
        })
        .collect();
    let dashes: std::collections::BTreeSet<&String> = strokes.iter().map(|s| &s.1).collect();
    assert_eq!(strokes.len(), 6, "{strokes:?}");
    assert_eq!(dashes.len(), 6, "six dash patterns: {strokes:?}");
}
