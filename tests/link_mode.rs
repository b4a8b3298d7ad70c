//! The scenario key `link.mode` (scenarios/README.md, "Top level"; PROTOCOL.md §13): a scenario
//! that declares the pipelined mode runs in it on every target, `--pacing pipelined*` forces it
//! for a batch and refuses a scenario that declares lockstep v1, and the serial wire limit is the
//! declared mode's.

mod common;
use common::*;
use std::path::Path;

fn summary_entry(out: &Path, name: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    let summary: serde_json::Value = serde_json::from_str(&text).unwrap();
    summary["scenarios"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["name"] == name)
        .unwrap_or_else(|| panic!("{name} not in {summary}"))
        .clone()
}

/// Runs `stewart-run --quiet --out <out> <extra…> <file>`; returns the exit code and stderr.
fn run_with(out: &Path, extra: &[&str], file: &str) -> (Option<i32>, String) {
    let mut args = vec!["--quiet", "--out", out.to_str().unwrap()];
    args.extend(extra);
    args.push(file);
    let output = run(&args);
    (output.status.code(), stderr(&output))
}

/// The signals of two recordings of one length that differ bit for bit: (sample, field, a, b),
/// the first ten.
fn differences(a: &Path, b: &Path) -> Vec<(usize, String, f64, f64)> {
    let (a, b) = (telemetry_rows(a), telemetry_rows(b));
    assert_eq!(a.len(), b.len());
    let mut found = Vec::new();
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!(x.keys().collect::<Vec<_>>(), y.keys().collect::<Vec<_>>());
        for (field, value) in x {
            if value.to_bits() != y[field].to_bits() && found.len() < 10 {
                found.push((k, field.clone(), *value, y[field]));
            }
        }
    }
    found
}

/// On sim, `pid_step_heave_pipelined` (which declares the mode) is `pid_step_heave` run with
/// `--pacing pipelined-lockstep`: every recorded signal bit for bit, the metrics and the timing
/// summary; and not the lockstep v1 run (the delay shows at the step's sample).
#[test]
fn a_declared_pipelined_scenario_runs_as_pipelined_lockstep_does() {
    let dir = scratch_dir("link-mode-declared");
    let (declared, forced, v1) = (dir.join("declared"), dir.join("forced"), dir.join("v1"));
    let (code, err) = run_with(&declared, &[], "scenarios/pid_step_heave_pipelined.yaml");
    assert_eq!(code, Some(0), "{err}");
    let (code, err) = run_with(
        &forced,
        &["--pacing", "pipelined-lockstep"],
        "scenarios/pid_step_heave.yaml",
    );
    assert_eq!(code, Some(0), "{err}");
    let (code, err) = run_with(&v1, &[], "scenarios/pid_step_heave.yaml");
    assert_eq!(code, Some(0), "{err}");

    let declared_mcap = declared.join("pid_step_heave_pipelined.mcap");
    let found = differences(&declared_mcap, &forced.join("pid_step_heave.mcap"));
    assert!(found.is_empty(), "declared vs forced: {found:?}");
    // At the step's sample (100) lockstep v1 saturates at once; the pipelined mode still
    // applies the command of sample 99.
    let at_step = |path: &Path| telemetry_rows(path)[100]["voltage_1"];
    assert_eq!(at_step(&v1.join("pid_step_heave.mcap")), 12.0);
    assert!(at_step(&declared_mcap) < 1.0);

    let d = summary_entry(&declared, "pid_step_heave_pipelined");
    let f = summary_entry(&forced, "pid_step_heave");
    assert_eq!(d["metrics"], f["metrics"]);
    assert_eq!(d["timing"], f["timing"]);
    assert_eq!(d["timing"]["pacing"], "pipelined-lockstep");
    assert_eq!(d["timing"]["wire_bytes_per_round_trip"], 21);
    assert_ne!(
        d["metrics"],
        summary_entry(&v1, "pid_step_heave")["metrics"]
    );
    let metadata = run_metadata(&declared_mcap);
    assert_eq!(metadata["pacing"], "pipelined-lockstep");
    // Lockstep pacing asks for no scheduling: no key.
    assert!(!metadata.contains_key("scheduling"), "{metadata:?}");
    // The report names a pacing other than lockstep v1's lockstep.
    let report = std::fs::read_to_string(declared.join("report.md")).unwrap();
    assert!(
        report.contains("target sim · pacing pipelined-lockstep · integrator"),
        "{report}"
    );
    let report = std::fs::read_to_string(v1.join("report.md")).unwrap();
    assert!(report.contains("target sim · integrator"), "{report}");

    // `--pacing realtime` chooses the pacing within the declared mode.
    let realtime = dir.join("realtime");
    let (code, err) = run_with(
        &realtime,
        &["--pacing", "realtime"],
        "scenarios/pid_step_heave_pipelined.yaml",
    );
    assert_eq!(code, Some(0), "{err}");
    let r = summary_entry(&realtime, "pid_step_heave_pipelined");
    assert_eq!(r["timing"]["pacing"], "pipelined");
    assert_eq!(
        r["metrics"], d["metrics"],
        "sim is paced by simulation time"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

const PID: &str = "controller: {kind: pid, period_s: 0.001, kp: 20000, ki: 200000, kd: 40}\n";

/// `--pacing pipelined*` puts the whole batch in the pipelined mode: a scenario that declares
/// lockstep v1 is refused before anything runs, at its `link.mode`, with what to do; the same
/// file runs in lockstep v1 with `--pacing lockstep`.
#[test]
fn forcing_pipelined_refuses_a_scenario_that_declares_lockstep_v1() {
    let dir = scratch_dir("link-mode-conflict");
    let file = write_file(
        &dir,
        "v1_only.yaml",
        &format!("duration_s: 0.01\n{PID}link:\n  mode: lockstep_v1\n"),
    );
    let other = write_file(&dir, "other.yaml", &format!("duration_s: 0.01\n{PID}"));
    let out = dir.join("out");
    for pacing in ["pipelined", "pipelined-lockstep"] {
        let output = run(&[
            "--quiet",
            "--pacing",
            pacing,
            "--out",
            out.to_str().unwrap(),
            other.to_str().unwrap(),
            file.to_str().unwrap(),
        ]);
        let err = stderr(&output);
        assert_eq!(output.status.code(), Some(2), "{err}");
        assert!(
            err.contains(&format!("{}:4:", file.display())),
            "at link.mode: {err}"
        );
        assert!(
            err.contains("`link.mode: lockstep_v1`")
                && err.contains(&format!("`--pacing {pacing}`")),
            "{err}"
        );
        assert!(
            err.contains("help:") && err.contains("--pacing lockstep"),
            "{err}"
        );
        assert!(
            !err.contains("other.yaml"),
            "only the conflicting file: {err}"
        );
        assert!(!out.join("summary.json").exists(), "nothing ran");
    }
    let (code, err) = run_with(&out, &["--pacing", "lockstep"], file.to_str().unwrap());
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(
        summary_entry(&out, "v1_only")["timing"]["pacing"],
        "lockstep"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A sweep may vary the mode: each variant runs in its own (and a forced batch refuses the
/// sweep at its `sweep:` mapping, line 8, naming the lockstep v1 variant).
#[test]
fn a_sweep_over_link_mode_runs_each_variant_in_its_mode() {
    let dir = scratch_dir("link-mode-sweep");
    let file = write_file(
        &dir,
        "modes.yaml",
        &format!(
            "name: modes\nduration_s: 0.2\n{PID}reference:\n  add:\n    - step: {{axis: z, \
             amplitude: 0.005, at_s: 0.05}}\nsweep:\n  grid:\n    link.mode: [lockstep_v1, \
             pipelined]\n"
        ),
    );
    let out = dir.join("out");
    let (code, err) = run_with(&out, &[], file.to_str().unwrap());
    assert_eq!(code, Some(0), "{err}");
    for (variant, pacing) in [
        ("modes__mode=lockstep_v1", "lockstep"),
        ("modes__mode=pipelined", "pipelined-lockstep"),
    ] {
        let entry = summary_entry(&out, variant);
        assert_eq!(entry["timing"]["pacing"], pacing, "{variant}");
        assert_eq!(
            run_metadata(&out.join(format!("{variant}.mcap")))["pacing"],
            pacing
        );
    }
    let (code, err) = run_with(
        &dir.join("forced"),
        &["--pacing", "pipelined-lockstep"],
        file.to_str().unwrap(),
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains(&format!("{}:8:", file.display()))
            && err.contains("sweep variant `modes__mode=lockstep_v1`"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// On serial, the wire limit of a real-time run is its mode's: a scenario that declares the
/// pipelined mode fits at 2 ms (lockstep v1 needs 5903 µs) and is refused at 1.5 ms with the
/// pipelined limit, 1823 µs; the port is never opened (it does not exist).
#[test]
fn the_wire_limit_is_the_declared_modes() {
    let dir = scratch_dir("link-mode-wire");
    let scenario = |name: &str, period_s: f64, mode: &str| {
        let text = format!(
            "name: {name}\nduration_s: 0.03\ncontroller: {{kind: open_loop, period_s: \
             {period_s}, source: constant, voltage_v: 0}}\n{mode}"
        );
        write_file(&dir, &format!("{name}.yaml"), &text)
    };
    let declared = "link: {mode: pipelined}\n";
    let out = dir.join("out");
    let refused = |file: &Path| {
        let (code, err) = run_with(
            &out,
            &["--target", "serial:/dev/ttyNOPE9", "--pacing", "realtime"],
            file.to_str().unwrap(),
        );
        assert_eq!(code, Some(2), "{err}");
        err
    };
    let err = refused(&scenario("pipelined_2ms", 0.002, declared));
    assert!(!err.contains("on the wire"), "fits: {err}");
    assert!(err.contains("no such serial port"), "{err}");
    let err = refused(&scenario("v1_2ms", 0.002, ""));
    assert!(
        err.contains("v1_2ms (2 ms)") && err.contains("5903 µs"),
        "{err}"
    );
    let err = refused(&scenario("pipelined_1500us", 0.0015, declared));
    assert!(
        err.contains("pipelined_1500us (1.5 ms)")
            && err.contains("one pipelined frame")
            && err.contains("1823 µs"),
        "{err}"
    );
    assert!(
        !err.contains("no such serial port"),
        "before the port: {err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
