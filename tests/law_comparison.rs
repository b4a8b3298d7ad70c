//! The report's cross-law comparison (`compare: <task>`): its numbers are the metrics of
//! summary.json, a clearly worse law ranks worse, `--stream-summary` and `merge` compute the
//! same table, and a task whose scenarios differ in more than the controller is refused before
//! anything runs.

mod common;
use common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn law_file(name: &str) -> String {
    repo_root()
        .join("scenarios/laws")
        .join(name)
        .display()
        .to_string()
}

/// The heave-step PID of scenarios/laws/ with a tenth of its gains: the same task, clearly
/// worse tracking (a sluggish, overshooting step that fails the file's bounds).
fn sluggish_pid(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(law_file("heave_step_pid.yaml")).unwrap();
    let text = text
        .replace(
            "name: laws_heave_step_pid",
            "name: laws_heave_step_pid_sluggish\nexpect: fail",
        )
        .replace("kp: 20000", "kp: 2000")
        .replace("ki: 200000", "ki: 20000")
        .replace("kd: 40", "kd: 4");
    assert!(text.contains("kp: 2000\n"), "{text}");
    write_file(dir, "heave_step_pid_sluggish.yaml", &text)
}

fn run_ok(args: &[&str]) {
    let output = run(args);
    assert_eq!(
        output.status.code(),
        Some(0),
        "{args:?}\n{}\n{}",
        stdout(&output),
        stderr(&output)
    );
}

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn max_of(values: &Value) -> f64 {
    values
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The heave-step task: the four laws of scenarios/laws/ plus the sluggish PID.
fn heave_task_files(dir: &Path) -> Vec<String> {
    let mut files: Vec<String> = ["pid", "leg_pid_ff", "pose_pid", "computed_torque"]
        .iter()
        .map(|law| law_file(&format!("heave_step_{law}.yaml")))
        .collect();
    files.push(sluggish_pid(dir).display().to_string());
    files
}

/// A report.md cell as a number.
fn number(cell: &str) -> f64 {
    cell.trim()
        .parse()
        .unwrap_or_else(|_| panic!("`{cell}` is not a number"))
}

#[test]
fn the_tables_numbers_are_the_metrics_of_summary_json_and_a_worse_law_ranks_worse() {
    let out = scratch_dir("laws-heave");
    let files = heave_task_files(&out);
    let mut args = vec!["--quiet", "--out", out.to_str().unwrap()];
    args.extend(files.iter().map(String::as_str));
    run_ok(&args);
    let summary = summary(&out);
    let tasks = summary["law_comparison"].as_array().unwrap();
    assert_eq!(tasks.len(), 1, "{tasks:?}");
    let task = &tasks[0];
    assert_eq!(task["task"], "heave_step");
    assert_eq!(task["target"], "sim");
    let rows = task["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 5);
    let scenarios = summary["scenarios"].as_array().unwrap();
    let report_md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row["rank"].as_u64(), Some(i as u64 + 1));
        let entry = scenarios
            .iter()
            .find(|s| s["name"] == row["scenario"])
            .unwrap_or_else(|| panic!("{} not in scenarios", row["scenario"]));
        assert_eq!(entry["compare"]["task"], "heave_step");
        assert_eq!(row["law"], entry["compare"]["law"]);
        let metrics = &entry["metrics"];
        let rms = max_of(&metrics["rms_error_leg_m"]);
        let max = max_of(&metrics["max_error_leg_m"]);
        assert_eq!(row["rms_error_leg_m"].as_f64(), Some(rms));
        assert_eq!(row["max_error_leg_m"].as_f64(), Some(max));
        let pose = metrics["rms_error_pose"].as_array().unwrap();
        let position = pose[..3]
            .iter()
            .map(|v| v.as_f64().unwrap())
            .fold(0.0, f64::max);
        let orientation = pose[3..]
            .iter()
            .map(|v| v.as_f64().unwrap())
            .fold(0.0, f64::max);
        assert_eq!(row["rms_error_position_m"].as_f64(), Some(position));
        assert_eq!(row["rms_error_orientation_rad"].as_f64(), Some(orientation));
        // A heave step: z is the one stepped axis.
        let settling = metrics["settling_time_s"]["z"].as_f64().unwrap();
        assert_eq!(row["stepped_axes"], serde_json::json!(["z"]));
        assert_eq!(row["settling_time_s"].as_f64(), Some(settling));
        assert_eq!(row["peak_current_a"], metrics["peak_current_a"]);
        assert_eq!(row["energy_in_j"], metrics["energy_in_j"]);
        // sim: the controller clock reads 0 by design, so no compute time.
        assert!(row["compute_time_s"].is_null());
        assert_eq!(entry["timing"]["compute_s"]["max"].as_f64(), Some(0.0));

        // report.md shows the same numbers (µm, ms; four significant digits).
        let scenario = row["scenario"].as_str().unwrap();
        let line = report_md
            .lines()
            .find(|l| l.starts_with(&format!("| {} | ", i + 1)) && l.contains(scenario))
            .unwrap_or_else(|| panic!("no table row for {scenario} in report.md"));
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        let close = |cell: &str, value: f64| {
            let shown = number(cell);
            assert!(
                (shown - value).abs() <= 5e-4 * value.abs(),
                "{scenario}: {cell} against {value}"
            );
        };
        close(cells[4], rms * 1e6);
        close(cells[5], max * 1e6);
        close(cells[6], position * 1e6);
        close(cells[7], orientation * 1e6);
        close(cells[8].split(' ').next().unwrap(), settling * 1e3);
        close(cells[9], metrics["peak_current_a"].as_f64().unwrap());
        close(cells[10], metrics["energy_in_j"].as_f64().unwrap());
        assert_eq!((cells[11], cells[12]), ("—, sim", "—, sim"));
    }
    // Ranked by RMS leg error; the sluggish gains (a tenth of the suite's) come last, and take
    // longer to settle than every law with the suite's gains.
    let rms: Vec<f64> = rows
        .iter()
        .map(|r| r["rms_error_leg_m"].as_f64().unwrap())
        .collect();
    assert!(rms.windows(2).all(|w| w[0] <= w[1]), "{rms:?}");
    let last = rows.last().unwrap();
    assert_eq!(last["scenario"], "laws_heave_step_pid_sluggish");
    // (The 12 V supply saturates every law during the 10 mm step, which bounds the difference.)
    assert!(rms[4] > 1.05 * rms[3], "{rms:?}");
    let settling = |r: &Value| r["settling_time_s"].as_f64().unwrap_or(f64::INFINITY);
    assert!(rows[..4].iter().all(|r| settling(r) < settling(last)));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("<h3 id=\"law-comparison-heave_step\">"));
    assert!(html.contains("laws_heave_step_pid_sluggish"));
}

#[test]
fn feedforward_laws_rank_above_the_pid_on_the_six_dof_trajectory_and_a_broken_one_last() {
    let out = scratch_dir("laws-six-dof");
    let files: Vec<String> = [
        "six_dof_pid.yaml",
        "six_dof_leg_pid_ff.yaml",
        "six_dof_computed_torque.yaml",
        "fail_pose_pid_yaw_sign.yaml",
    ]
    .iter()
    .map(|f| law_file(f))
    .collect();
    let mut args = vec!["--quiet", "--no-record", "--out", out.to_str().unwrap()];
    args.extend(files.iter().map(String::as_str));
    run_ok(&args);
    let summary = summary(&out);
    let rows = summary["law_comparison"][0]["rows"].as_array().unwrap();
    let order: Vec<&str> = rows.iter().map(|r| r["law"].as_str().unwrap()).collect();
    // The IK / inverse-dynamics feed-forward removes most of the PID's lag on a trajectory;
    // the pose PID with a wrong-signed yaw gain runs away.
    assert_eq!(order[2..], ["pid", "pose_pid"], "{order:?}");
    assert!(order[..2].contains(&"leg_pid_ff") && order[..2].contains(&"computed_torque"));
    assert_eq!(rows[3]["verdict"], "expected_fail");
    // No step in a trajectory that ends where it started: no settling time.
    assert_eq!(rows[0]["stepped_axes"], serde_json::json!([]));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("— (no step)"), "{md}");
}

#[test]
fn streamed_and_merged_summaries_carry_the_same_table() {
    let dir = scratch_dir("laws-shards");
    let files = heave_task_files(&dir);
    let whole = dir.join("whole");
    let streamed = dir.join("streamed");
    let shards = [dir.join("shard1"), dir.join("shard2")];
    let merged = dir.join("merged");
    let with_files = |mut args: Vec<String>| {
        args.extend(files.iter().cloned());
        args
    };
    let as_args = |v: &[String]| v.iter().map(String::clone).collect::<Vec<_>>();
    let base = |out: &Path| {
        vec![
            "--quiet".to_string(),
            "--no-record".to_string(),
            "--out".to_string(),
            out.display().to_string(),
        ]
    };
    let mut runs = vec![with_files(base(&whole))];
    let mut stream = base(&streamed);
    stream.push("--stream-summary".to_string());
    runs.push(with_files(stream));
    for (k, shard) in shards.iter().enumerate() {
        let mut args = base(shard);
        args.extend(["--shard".to_string(), format!("{}/2", k + 1)]);
        runs.push(with_files(args));
    }
    for args in &runs {
        let args = as_args(args);
        run_ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
    }
    run_ok(&[
        "merge",
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    // (The paper claims' verdicts are only in the in-memory report's summary.json.)
    let table = |d: &Path| summary(d)["law_comparison"].clone();
    assert_eq!(table(&whole)[0]["rows"].as_array().map(Vec::len), Some(5));
    assert_eq!(table(&streamed), table(&whole));
    assert_eq!(table(&merged), table(&whole));
    assert_eq!(summary(&merged)["scenarios"], summary(&whole)["scenarios"]);
}

#[test]
fn a_task_whose_scenarios_differ_beyond_the_controller_is_refused_before_running() {
    let dir = scratch_dir("laws-mismatch");
    let text = std::fs::read_to_string(law_file("heave_step_leg_pid_ff.yaml")).unwrap();
    let longer = write_file(
        &dir,
        "longer.yaml",
        &text
            .replace("name: laws_heave_step_leg_pid_ff", "name: longer")
            .replace("duration_s: 1.0", "duration_s: 1.5"),
    );
    let pid = law_file("heave_step_pid.yaml");
    let longer = longer.display().to_string();
    let out = dir.join("out");
    for args in [
        vec!["validate", pid.as_str(), longer.as_str()],
        vec!["--quiet", "--out", out.to_str().unwrap(), &pid, &longer],
    ] {
        let output = run(&args);
        assert_eq!(
            output.status.code(),
            Some(2),
            "{args:?}: {}",
            stderr(&output)
        );
        let message = stderr(&output);
        let line = text
            .lines()
            .position(|l| l.starts_with("compare:"))
            .unwrap()
            + 1;
        assert!(
            message.contains(&format!("longer.yaml:{line}:10: error: `compare: heave_step`: `duration_s` (1.5 s against 1 s) differs from"))
                && message.contains("heave_step_pid.yaml (laws_heave_step_pid)"),
            "{message}"
        );
    }
    assert!(!out.join("longer.mcap").exists(), "ran despite the error");

    let moved = write_file(
        &dir,
        "moved.yaml",
        &text
            .replace("name: laws_heave_step_leg_pid_ff", "name: moved")
            .replace("at_s: 0.1}", "at_s: 0.2}"),
    );
    let output = run(&["validate", &pid, moved.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("the reference (at t = 0.1000 s) differs"),
        "{}",
        stderr(&output)
    );

    let bad_name = write_file(
        &dir,
        "bad_name.yaml",
        &text.replace("compare: heave_step", "compare: heave step"),
    );
    let output = run(&["validate", bad_name.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("error: `compare: heave step` is not a valid task name"),
        "{}",
        stderr(&output)
    );
}

/// `<dir>/sim` and `<dir>/qemu` of `ci/qemu-laws.sh` (`STEWART_QEMU_LAWS_RUNS`), or both run
/// here on `files` (the firmware must be built: `bash ci/build-firmware.sh qemu-an505`).
fn sim_and_qemu_runs(group: &str, files: &[String]) -> (PathBuf, PathBuf) {
    if let Some(dir) = std::env::var_os("STEWART_QEMU_LAWS_RUNS") {
        let dir = Path::new(&dir).join(group);
        return (dir.join("sim"), dir.join("qemu"));
    }
    let dir = scratch_dir(&format!("qemu-{group}"));
    for target in ["sim", "qemu"] {
        let out = dir.join(target);
        let mut args = vec![
            "--quiet",
            "--no-record",
            "--target",
            target,
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(files.iter().map(String::as_str));
        let output = run(&args);
        // Exit 1 is a failed bound: the tests compare the verdicts themselves.
        assert!(
            matches!(output.status.code(), Some(0 | 1)),
            "{target}: {}",
            stderr(&output)
        );
    }
    (dir.join("sim"), dir.join("qemu"))
}

/// On `--target qemu` the compute column holds the firmware's own SysTick measurement. QEMU's
/// SysTick follows host time (no `-icount`), so the figure is emulation time, not M33 cycles;
/// it must still order the laws as their instruction counts do (firmware/control/m33-count:
/// pid 527, leg_pid_ff 636, computed_torque 9 715, pose_pid 13 788 per update): the two
/// kinematics-free laws below either law that solves forward kinematics. Host time under
/// emulation carries QEMU's own per-update cost and the machine's load, so the ratio is not
/// that of the counts (a fresh-clone CI run measured 17 against 32 µs). (pid and
/// leg_pid_ff differ by 109 instructions, about 0.3 µs of emulation: below the 1 µs
/// resolution of `compute_time_us`, so their order is not checked.) Every other column equals
/// sim's: in lockstep the firmware computes the very voltages of sim.
#[test]
#[ignore = "boots the QEMU firmware: run by ci/qemu-laws.sh (or build it and use --ignored)"]
fn qemu_law_tables_carry_compute_times_ordered_like_the_instruction_counts() {
    let files: Vec<String> = ["heave_step", "roll_step"]
        .iter()
        .flat_map(|task| {
            ["pid", "leg_pid_ff", "pose_pid", "computed_torque"]
                .map(|law| law_file(&format!("{task}_{law}.yaml")))
        })
        .collect();
    let (sim, qemu) = sim_and_qemu_runs("laws", &files);
    let (sim, qemu) = (summary(&sim), summary(&qemu));
    let (sim_tasks, qemu_tasks) = (
        sim["law_comparison"].as_array().unwrap(),
        qemu["law_comparison"].as_array().unwrap(),
    );
    assert_eq!(qemu_tasks.len(), 2, "{qemu_tasks:?}");
    for (s, q) in sim_tasks.iter().zip(qemu_tasks) {
        assert_eq!(q["target"], "qemu");
        let task = q["task"].as_str().unwrap();
        let median = |law: &str| {
            let row = q["rows"]
                .as_array()
                .unwrap()
                .iter()
                .find(|r| r["law"] == law)
                .unwrap_or_else(|| panic!("{task}: no {law} row"));
            let compute = &row["compute_time_s"];
            let (median, max) = (compute["median"].as_f64(), compute["max"].as_f64());
            assert!(
                median.is_some_and(|m| m > 0.0) && max >= median,
                "{task} {law}: {compute}"
            );
            median.unwrap()
        };
        let light = median("pid").max(median("leg_pid_ff"));
        let heavy = median("pose_pid").min(median("computed_torque"));
        assert!(
            light < heavy,
            "{task}: pid/leg_pid_ff {light:e} s against pose_pid/computed_torque {heavy:e} s"
        );
        let without_timing = |t: &Value| {
            let mut rows = t["rows"].as_array().unwrap().clone();
            for r in &mut rows {
                r.as_object_mut().unwrap().remove("compute_time_s");
            }
            rows
        };
        assert_eq!(without_timing(s), without_timing(q), "{task}");
    }
}
