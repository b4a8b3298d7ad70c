//! End-to-end: fault injection shows its effect in a bound, seeds make runs byte-identical,
//! sweeps expand deterministically, shards merged equal the unsharded run, and `--shard auto`
//! reads the GitHub/generic, Slurm and Kubernetes conventions.

mod common;

use common::{scratch_dir, stderr, stewart_run, write_file};
use serde_json::Value;
use std::path::Path;

const PID: &str = "controller: {kind: pid, period_s: 0.001, kp: 20000, ki: 0, kd: 40}\n";

fn run_in(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> std::process::Output {
    let mut command = stewart_run();
    command.args(args).current_dir(dir);
    for var in [
        "STEWART_SHARD",
        "STEWART_SHARD_COUNT",
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_MAX",
        "JOB_COMPLETION_INDEX",
    ] {
        command.env_remove(var);
    }
    command.envs(env.iter().copied());
    command.output().expect("run stewart-run")
}

/// Runs one scenario text (no recording) and returns its summary entry.
fn run_one(dir: &Path, name: &str, text: &str) -> Value {
    let file = write_file(dir, &format!("{name}.yaml"), text);
    let out = dir.join(format!("out-{name}"));
    let output = run_in(
        dir,
        &[
            "-q",
            "--no-record",
            "--out",
            out.to_str().unwrap(),
            file.to_str().unwrap(),
        ],
        &[],
    );
    // Exit 2 is a run's target error (verdict `error`), still with a summary.
    assert!(out.join("summary.json").exists(), "{}", stderr(&output));
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    summary["scenarios"][0].clone()
}

fn metric(entry: &Value, field: &str, index: usize) -> f64 {
    entry["metrics"][field][index].as_f64().unwrap()
}

#[test]
fn sensor_noise_raises_the_rms_error() {
    let dir = scratch_dir("noise");
    let base = format!("duration_s: 0.3\nseed: 3\n{PID}");
    let quiet = run_one(&dir, "quiet", &base);
    let noisy = run_one(
        &dir,
        "noisy",
        &format!("{base}faults: {{sensor: {{noise_leg_length_m: 2.0e-4}}}}\n"),
    );
    let (q, n) = (
        metric(&quiet, "rms_error_pose", 2),
        metric(&noisy, "rms_error_pose", 2),
    );
    assert!(
        n > 3.0 * q.max(1e-9),
        "rms heave error quiet {q}, noisy {n}"
    );
    assert_eq!(noisy["faults"]["noisy_samples"], 301);
    assert!(quiet.get("faults").is_none());
}

#[test]
fn dropped_and_corrupted_frames_are_counted_and_recovered() {
    let dir = scratch_dir("link");
    let base = format!("duration_s: 0.1\n{PID}");
    let clean = run_one(&dir, "clean", &base);
    let faulty = run_one(
        &dir,
        "faulty",
        &format!("{base}faults:\n  link:\n    drop: {{at_samples: [10, 20], direction: to_controller}}\n    corrupt: {{at_samples: [30], bits: 2, direction: to_plant}}\n"),
    );
    let counts = &faulty["faults"];
    assert_eq!(counts["dropped_frames"], 2);
    assert_eq!(counts["corrupted_frames"], 1);
    assert_eq!(counts["retransmissions"], 3);
    // … and in the timing record: the cumulative count reaches 3.
    assert_eq!(
        faulty["timing"]["retransmissions"], 3,
        "{}",
        faulty["timing"]
    );
    // The retransmitted samples are answered with the stored commands: the run is unchanged.
    assert_eq!(clean["metrics"], faulty["metrics"]);
    assert_eq!(faulty["verdict"], "pass");
}

#[test]
fn a_frame_lost_four_times_fails_the_run_as_a_target_error() {
    let dir = scratch_dir("lost");
    let entry = run_one(
        &dir,
        "lost",
        &format!("duration_s: 0.05\n{PID}faults: {{link: {{drop: {{probability: 1.0}}}}}}\n"),
    );
    assert_eq!(entry["verdict"], "error");
    assert!(
        entry["error"]
            .as_str()
            .unwrap()
            .contains("3 retransmissions"),
        "{}",
        entry["error"]
    );
}

#[test]
fn a_weakened_actuator_lowers_the_reachable_heave() {
    let dir = scratch_dir("weak");
    let base = "duration_s: 0.5\ncontroller: {kind: open_loop, period_s: 0.001, source: constant, voltage_v: 1.0}\n";
    let nominal = run_one(&dir, "nominal", base);
    let weak = run_one(
        &dir,
        "weak",
        &format!("{base}faults: {{actuator: [{{legs: [1, 2, 3, 4, 5, 6], drive_gain: 0.6}}]}}\n"),
    );
    let rise = |e: &Value| metric(e, "final_pose", 2) - 0.25;
    assert!(rise(&nominal) > 0.0);
    assert!(
        rise(&weak) < 0.7 * rise(&nominal),
        "nominal {} m, weak {} m",
        rise(&nominal),
        rise(&weak)
    );
    // K_t·0.1 needs ten times the hold voltage (≈ 1.2 V > 1 V): the platform sinks.
    let weaker_motor = run_one(
        &dir,
        "kt",
        &format!("{base}faults: {{actuator: [{{torque_constant_scale: 0.1}}]}}\n"),
    );
    assert!(
        rise(&weaker_motor) < 0.0,
        "K_t scaled: {} m",
        rise(&weaker_motor)
    );
    let stuck = run_one(
        &dir,
        "stuck",
        &format!("{base}faults: {{actuator: [{{legs: [1, 2, 3, 4, 5, 6], stuck_v: 0.0}}]}}\n"),
    );
    assert!(rise(&stuck) < 0.0, "0 V lets the platform sink");
}

#[test]
fn a_motor_fault_on_some_legs_tilts_the_platform_towards_them() {
    // Legs 1 and 2 meet the base at ∓10° and the platform at ∓50°: the pair on the +x side,
    // mirror images about the x axis; leg 1 on the −y side. With R = Rz·Ry·Rx a point at +x
    // goes down for pitch > 0 and a point at −y for roll > 0.
    let dir = scratch_dir("perleg");
    let roll = |e: &Value| metric(e, "final_pose", 3);
    let pitch = |e: &Value| metric(e, "final_pose", 4);
    let run = |name: &str, base: &str, fault: Option<&str>| {
        let text = match fault {
            Some(fault) => format!("{base}faults: {{actuator: [{{{fault}}}]}}\n"),
            None => base.to_string(),
        };
        let entry = run_one(&dir, name, &text);
        if fault.is_some() {
            assert_eq!(entry["faults"]["plant_changes"], 1, "{}", entry["faults"]);
        }
        entry
    };
    // Held by a PD (ki = 0): a leg's steady error is V/kp, and a motor with K_t·0.5 needs twice
    // the hold current, so legs 1 and 2 sag twice as far: the +x side drops.
    let hold =
        "duration_s: 0.6\ncontroller: {kind: pid, period_s: 0.001, kp: 2000, ki: 0, kd: 20}\n";
    let nominal = run("hold", hold, None);
    assert!(pitch(&nominal).abs() < 1e-9 && roll(&nominal).abs() < 1e-9);
    let weak_pair = run(
        "hold_pair",
        hold,
        Some("legs: [1, 2], torque_constant_scale: 0.5"),
    );
    assert!(pitch(&weak_pair) > 1e-4, "pitch {} rad", pitch(&weak_pair));
    assert!(roll(&weak_pair).abs() < 1e-3 * pitch(&weak_pair));
    let leg_1 = run(
        "hold_leg1",
        hold,
        Some("legs: [1], torque_constant_scale: 0.5"),
    );
    let leg_2 = run(
        "hold_leg2",
        hold,
        Some("legs: [2], torque_constant_scale: 0.5"),
    );
    assert!(roll(&leg_1) > 1e-4, "leg 1: roll {} rad", roll(&leg_1));
    assert!(
        (roll(&leg_1) + roll(&leg_2)).abs() < 1e-6 * roll(&leg_1),
        "mirror images: {} vs {}",
        roll(&leg_1),
        roll(&leg_2)
    );
    // Without `legs` the fault hits all six: no tilt, a deeper sag.
    let all = run("hold_all", hold, Some("torque_constant_scale: 0.5"));
    assert!(pitch(&all).abs() < 1e-9 && roll(&all).abs() < 1e-9);
    assert!(metric(&all, "final_pose", 2) < metric(&nominal, "final_pose", 2));

    // Lifting at 1 V open loop: extra friction slows legs 1 and 2 (+x side lower) …
    let lift = "duration_s: 0.3\ncontroller: {kind: open_loop, period_s: 0.001, source: constant, voltage_v: 1.0}\n";
    let stiff = run(
        "lift_stiff",
        lift,
        Some("legs: [1, 2], extra_friction_nm_s_per_rad: 2.0e-5"),
    );
    assert!(pitch(&stiff) > 1e-4, "pitch {} rad", pitch(&stiff));
    // … while a demagnetised motor runs faster at this light load (half the back-EMF per
    // speed: (1 − 2·0.123)/0.5 > 1 − 0.123), so legs 1 and 2 get ahead: the +x side rises.
    let weak_lift = run(
        "lift_weak",
        lift,
        Some("legs: [1, 2], torque_constant_scale: 0.5"),
    );
    assert!(pitch(&weak_lift) < -1e-4, "pitch {} rad", pitch(&weak_lift));
}

#[test]
fn a_payload_moves_the_hold_equilibrium() {
    let dir = scratch_dir("payload");
    // PD only (ki = 0), soft gain: the steady-state error kp·e = V_hold grows with the load.
    let base =
        "duration_s: 0.6\ncontroller: {kind: pid, period_s: 0.001, kp: 2000, ki: 0, kd: 20}\n";
    let light = run_one(&dir, "light", base);
    let heavy = run_one(
        &dir,
        "heavy",
        &format!("{base}faults: {{payload: [{{at_s: 0.1, mass_kg: 1.0}}]}}\n"),
    );
    let sag = metric(&light, "final_pose", 2) - metric(&heavy, "final_pose", 2);
    assert!(sag > 5e-6, "payload sag {sag} m");
    // A supply sagging to 0.5 V clips the 1 V command: the platform rises more slowly.
    let open_loop = "duration_s: 0.3\ncontroller: {kind: open_loop, period_s: 0.001, source: constant, voltage_v: 1.0}\n";
    let full_supply = run_one(&dir, "full", open_loop);
    let sagged = run_one(
        &dir,
        "sag",
        &format!("{open_loop}faults: {{supply: [{{at_s: 0.0, voltage_v: 0.5}}]}}\n"),
    );
    let rise = |e: &Value| metric(e, "final_pose", 2) - 0.25;
    assert!(
        rise(&sagged) > 0.0 && rise(&sagged) < 0.7 * rise(&full_supply),
        "{} vs {}",
        rise(&sagged),
        rise(&full_supply)
    );
}

#[test]
fn the_same_seed_gives_byte_identical_sweeps_and_shards_merge_to_the_unsharded_run() {
    let dir = scratch_dir("shards");
    let text = format!(
        "name: sw\nduration_s: 0.05\nseed: 9\n{PID}faults: {{sensor: {{noise_leg_length_m: 1.0e-5}}, link: {{drop: {{probability: 0.05}}}}}}\n\
         bounds:\n  - max_abs: {{signal: error.z, value: 1.0e-4}}\n\
         sweep:\n  grid: {{controller.kp: [5000, 20000]}}\n  random: {{count: 3, seed: 4, params: {{controller.kd: {{uniform: [10, 60]}}}}}}\n"
    );
    let file = write_file(&dir, "sw.yaml", &text);
    let f = file.to_str().unwrap();
    let full = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let a = run_in(&dir, &["-q", "--no-record", "--out", &full("a"), f], &[]);
    let b = run_in(
        &dir,
        &[
            "-q",
            "--no-record",
            "--jobs",
            "1",
            "--stream-summary",
            "--out",
            &full("b"),
            f,
        ],
        &[],
    );
    let read = |d: &str, f: &str| std::fs::read_to_string(dir.join(d).join(f)).unwrap();
    assert_eq!(a.status.code(), b.status.code());
    // One job with the streaming writer, two without: the same bytes.
    assert_eq!(read("a", "summary.json"), read("b", "summary.json"));
    assert_eq!(read("a", "junit.xml"), read("b", "junit.xml"));
    let summary: Value = serde_json::from_str(&read("a", "summary.json")).unwrap();
    let names: Vec<&str> = summary["scenarios"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    // Run order: the grid odometer (kp as listed), the draws fastest.
    assert_eq!(
        names,
        [
            "sw__kp=5000__0000",
            "sw__kp=5000__0001",
            "sw__kp=5000__0002",
            "sw__kp=20000__0000",
            "sw__kp=20000__0001",
            "sw__kp=20000__0002"
        ]
    );
    assert_eq!(summary["sweeps"][0]["variants"], 6);

    // Shards by the three conventions, then merged.
    let shard_envs: [&[(&str, &str)]; 3] = [
        &[("STEWART_SHARD", "1/3")],
        &[
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "2"),
        ],
        &[("JOB_COMPLETION_INDEX", "2")],
    ];
    for (i, env) in shard_envs.iter().enumerate() {
        let out = full(&format!("shard{i}"));
        let output = run_in(
            &dir,
            &[
                "-q",
                "--no-record",
                "--shard",
                "auto",
                "--shard-count",
                "3",
                "--out",
                &out,
                f,
            ],
            env,
        );
        assert!(
            output.status.code().is_some_and(|c| c < 2),
            "{}",
            stderr(&output)
        );
        let part: Value =
            serde_json::from_str(&read(&format!("shard{i}"), "summary.json")).unwrap();
        assert_eq!(part["totals"]["scenarios"], 2, "shard {} of 3", i + 1);
    }
    let merged = run_in(
        &dir,
        &[
            "merge",
            &full("shard2"),
            &full("shard0"),
            &full("shard1"),
            "--out",
            &full("merged"),
        ],
        &[],
    );
    assert_eq!(merged.status.code(), a.status.code(), "{}", stderr(&merged));
    assert_eq!(read("merged", "summary.json"), read("a", "summary.json"));
    assert_eq!(read("merged", "junit.xml"), read("a", "junit.xml"));
    assert_eq!(read("merged", "sweeps.md"), read("a", "sweeps.md"));
    // Merging a shard twice is refused.
    let twice = run_in(
        &dir,
        &[
            "merge",
            &full("shard0"),
            &full("shard0"),
            "--out",
            &full("bad"),
        ],
        &[],
    );
    assert_eq!(twice.status.code(), Some(2));
    assert!(stderr(&twice).contains("more than one shard"));
}

#[test]
fn shard_auto_without_an_index_is_a_clear_error() {
    let dir = scratch_dir("auto");
    let file = write_file(&dir, "s.yaml", &format!("duration_s: 0.01\n{PID}"));
    let output = run_in(
        &dir,
        &[
            "-q",
            "--no-record",
            "--shard",
            "auto",
            file.to_str().unwrap(),
        ],
        &[],
    );
    assert_eq!(output.status.code(), Some(2));
    for hint in [
        "STEWART_SHARD",
        "SLURM_ARRAY_TASK_ID",
        "JOB_COMPLETION_INDEX",
    ] {
        assert!(stderr(&output).contains(hint), "{}", stderr(&output));
    }
    let k8s = run_in(
        &dir,
        &[
            "-q",
            "--no-record",
            "--shard",
            "auto",
            file.to_str().unwrap(),
        ],
        &[("JOB_COMPLETION_INDEX", "0")],
    );
    assert_eq!(k8s.status.code(), Some(2));
    assert!(stderr(&k8s).contains("--shard-count"));
}

#[test]
fn fault_and_sweep_mistakes_name_the_file_and_line() {
    let dir = scratch_dir("badfaults");
    let cases = [
        (
            format!("duration_s: 0.1\n{PID}faults:\n  sensor:\n    noise_m: 1.0\n"),
            ":5:",
            "unknown field",
        ),
        (
            format!("duration_s: 0.1\n{PID}faults:\n  link:\n    drop: {{probability: 1.5}}\n"),
            ":5:",
            "not in [0, 1]",
        ),
        (
            format!(
                "duration_s: 0.1\n{PID}faults:\n  actuator:\n    - {{legs: [7], stuck_v: 0}}\n"
            ),
            ":5:",
            "legs",
        ),
        (
            format!(
                "duration_s: 0.1\n{PID}faults:\n  actuator:\n    - torque_constant_scale: 0.5\n      legs: [3, 9]\n"
            ),
            ":6:",
            "leg 9 does not exist",
        ),
        (
            format!(
                "duration_s: 0.1\n{PID}faults:\n  actuator:\n    - extra_friction_nm_s_per_rad: 1.0e-5\n      legs: [2, 2]\n"
            ),
            ":6:",
            "leg 2 is listed twice",
        ),
        (
            format!("duration_s: 0.1\n{PID}sweep:\n  grid: {{controller.kp: []}}\n"),
            ":4:",
            "no values",
        ),
        (
            format!("duration_s: 0.1\n{PID}sweep:\n  grid: {{controller.kq: [1]}}\n"),
            ":4:",
            "sweep variant",
        ),
        (
            format!(
                "duration_s: 0.1\n{PID}sweep:\n  metric: speed\n  grid: {{controller.kp: [1]}}\n"
            ),
            ":4:",
            "unknown sweep metric",
        ),
    ];
    for (i, (text, line, words)) in cases.iter().enumerate() {
        let file = write_file(&dir, &format!("bad{i}.yaml"), text);
        let output = run_in(&dir, &["validate", file.to_str().unwrap()], &[]);
        let err = stderr(&output);
        assert_eq!(output.status.code(), Some(2), "case {i}: {err}");
        assert!(
            err.contains(&format!("bad{i}.yaml{line}")) && err.contains(words),
            "case {i}: {err}"
        );
        assert!(err.contains("help:"), "case {i}: {err}");
    }
}

#[test]
fn a_measurement_delay_makes_the_step_response_overshoot_more() {
    let dir = scratch_dir("delay");
    let base = "duration_s: 0.4\ncontroller: {kind: pid, period_s: 0.001, kp: 20000, ki: 200000, kd: 40, anti_windup: clamp}\n\
                reference: {add: [{step: {axis: z, amplitude: 0.005, at_s: 0.05}}]}\n";
    let prompt = run_one(&dir, "prompt", base);
    let late = run_one(
        &dir,
        "late",
        &format!("{base}faults: {{sensor: {{delay_s: 0.003}}}}\n"),
    );
    let overshoot = |e: &Value| e["metrics"]["overshoot_percent"]["z"].as_f64().unwrap();
    // Phase lag of 3 ms in a loop crossing over at tens of Hz: less damping.
    assert!(
        overshoot(&late) > overshoot(&prompt) + 1.0,
        "prompt {} %, late {} %",
        overshoot(&prompt),
        overshoot(&late)
    );
    assert_eq!(late["faults"]["delayed_measurements"], 401);
}

#[test]
fn injected_faults_are_events_on_the_faults_channel() {
    let dir = scratch_dir("channel");
    let file = write_file(
        &dir,
        "ev.yaml",
        &format!("duration_s: 0.05\n{PID}faults: {{link: {{drop: {{at_samples: [5, 9]}}}}, payload: [{{at_s: 0.02, mass_kg: 0.2}}]}}\n"),
    );
    let out = dir.join("out");
    let output = run_in(
        &dir,
        &["-q", "--out", out.to_str().unwrap(), file.to_str().unwrap()],
        &[],
    );
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let bytes = std::fs::read(out.join("ev.mcap")).unwrap();
    let mut kinds = Vec::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        if message.channel.topic == "/faults" {
            assert_eq!(
                message.channel.schema.as_ref().unwrap().name,
                "stewart.FaultEvent"
            );
            // Field 2 (`kind`): tag 0x12, then a length byte, after the 9-byte double of field 1.
            let data = &message.data;
            assert_eq!(data[9], 0x12);
            let len = data[10] as usize;
            kinds.push((
                message.log_time,
                String::from_utf8(data[11..11 + len].to_vec()).unwrap(),
            ));
        }
    }
    let names: Vec<&str> = kinds.iter().map(|(_, k)| k.as_str()).collect();
    assert_eq!(
        names,
        [
            "drop",
            "retransmission",
            "drop",
            "retransmission",
            "payload"
        ]
    );
    assert_eq!(kinds[0].0, 5_000_000, "at sample 5 = 5 ms");
    assert_eq!(kinds[4].0, 20_000_000);
}

#[test]
fn the_shard_examples_use_shard_auto_with_matching_counts() {
    let root = common::repo_root().join("ci/shard-examples");
    let read = |f: &str| std::fs::read_to_string(root.join(f)).unwrap();
    let github = read("github-matrix.yml");
    assert!(
        github.contains("shard: [1, 2, 3, 4]")
            && github.contains("STEWART_SHARD: ${{ matrix.shard }}/4")
    );
    let slurm = read("slurm-array.sh");
    assert!(slurm.contains("#SBATCH --array=0-7"));
    let k8s = read("k8s-indexed-job.yaml");
    assert!(
        k8s.contains("completionMode: Indexed")
            && k8s.contains("completions: 6")
            && k8s.contains("--shard-count 6")
    );
    for text in [&github, &slurm, &k8s] {
        assert!(text.contains("--shard auto") && text.contains("merge"));
    }
    // What each scheduler sets, run for every task of a small batch: every run exactly once.
    let dir = scratch_dir("examples");
    let text = format!("name: ex\nduration_s: 0.01\n{PID}sweep: {{grid: {{controller.kp: [1000, 2000, 3000, 4000, 5000, 6000, 7000, 8000, 9000]}}}}\n");
    let file = write_file(&dir, "ex.yaml", &text);
    let mut seen = Vec::new();
    let tasks: Vec<Vec<(String, String)>> = (0..4)
        .map(|k| vec![("STEWART_SHARD".to_string(), format!("{}/4", k + 1))])
        .chain((0..8).map(|id| {
            vec![
                ("SLURM_ARRAY_TASK_ID".to_string(), id.to_string()),
                ("SLURM_ARRAY_TASK_MIN".to_string(), "0".to_string()),
                ("SLURM_ARRAY_TASK_MAX".to_string(), "7".to_string()),
            ]
        }))
        .chain((0..6).map(|i| vec![("JOB_COMPLETION_INDEX".to_string(), i.to_string())]))
        .collect();
    for (t, env) in tasks.iter().enumerate() {
        let env: Vec<(&str, &str)> = env.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
        let out = dir.join(format!("t{t}"));
        let mut args = vec![
            "-q",
            "--no-record",
            "--shard",
            "auto",
            "--out",
            out.to_str().unwrap(),
            file.to_str().unwrap(),
        ];
        if env[0].0 == "JOB_COMPLETION_INDEX" {
            args.extend(["--shard-count", "6"]);
        }
        let output = run_in(&dir, &args, &env);
        assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
        let summary: Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        for s in summary["scenarios"].as_array().unwrap() {
            seen.push(s["name"].as_str().unwrap().to_string());
        }
    }
    seen.sort();
    let mut expected: Vec<String> = (1..=9).map(|k| format!("ex__kp={k}000")).collect();
    expected.sort();
    // Three schedulers, each covering the batch once.
    let thrice: Vec<String> = expected
        .iter()
        .flat_map(|n| [n.clone(), n.clone(), n.clone()])
        .collect();
    assert_eq!(seen, thrice);
}

#[test]
fn three_shards_merged_give_the_reports_of_the_unsharded_run() {
    // The paper's scenarios (for the paper section), a PID step and a sweep, recorded, against
    // the committed baseline; run from the repository root as CI does.
    let root = common::repo_root();
    let dir = scratch_dir("merge-reports");
    let out = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let scenarios = [
        "scenarios/fig4_constant_voltage.yaml",
        "scenarios/fig5_zero_voltage_continuous.yaml",
        "scenarios/fig6_zero_voltage_discrete.yaml",
        "scenarios/pid_step_heave.yaml",
        "scenarios/sweeps/kp_grid_with_noise.yaml",
    ];
    let run = |extra: &[&str]| {
        let mut args = vec!["-q", "--baseline", "reports/baseline.json"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&scenarios);
        run_in(&root, &args, &[])
    };
    let whole = run(&["--out", &out("whole")]);
    assert!(
        whole.status.code().is_some_and(|c| c < 2),
        "{}",
        stderr(&whole)
    );
    for k in 1..=3 {
        let shard = format!("{k}/3");
        let output = run(&["--shard", &shard, "--out", &out(&format!("s{k}"))]);
        assert!(
            output.status.code().is_some_and(|c| c < 2),
            "{}",
            stderr(&output)
        );
    }
    let merged = run_in(
        &root,
        &[
            "merge",
            &out("s3"),
            &out("s1"),
            &out("s2"),
            "--baseline",
            "reports/baseline.json",
            "--out",
            &out("merged"),
        ],
        &[],
    );
    assert_eq!(
        merged.status.code(),
        whole.status.code(),
        "{}",
        stderr(&merged)
    );
    let read = |d: &str, f: &str| std::fs::read_to_string(dir.join(d).join(f)).unwrap();
    for file in [
        "summary.json",
        "junit.xml",
        "report.md",
        "report.html",
        "sweeps.md",
    ] {
        assert!(
            read("merged", file) == read("whole", file),
            "{file} differs between the merged shards and the unsharded run"
        );
    }
    // The sections that need every shard's runs are there.
    let report = read("merged", "report.md");
    for section in [
        "Fig. 4",
        "Baseline",
        "pid_step_heave",
        "kp_grid_noise__kp=40000__0002",
    ] {
        assert!(report.contains(section), "report.md lacks {section}");
    }
    let plots = |d: &str| {
        let mut names: Vec<String> = std::fs::read_dir(dir.join(d).join("plots"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    };
    assert_eq!(plots("merged"), plots("whole"));
}
