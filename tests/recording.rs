//! The MCAP recording: read back with the `mcap` crate, its telemetry equals an independent
//! simulation of the same plant; runs are byte-identical; a killed run stays readable.

mod common;
use common::*;
use std::collections::BTreeMap;
use std::path::Path;
use stewart_model::{Integrator, Params, Plant};

/// Open loop, 0.6 V on every leg, rk4: the voltage is known exactly (0.6 V is a whole number of
/// mV, so the wire quantisation is exact), so the test can run the same plant by itself.
const OPEN_LOOP_RK4: &str = "name: open_loop_rk4\nduration_s: 0.3\nmodel:\n  integrator: rk4\n  plant_step_s: 0.0001\ncontroller: {kind: open_loop, period_s: 0.002, source: constant, voltage_v: 0.6}\n";

fn read_mcap(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Telemetry messages as maps field name → value, with their log times.
fn telemetry(
    bytes: &[u8],
    options: enumset::EnumSet<mcap::read::Options>,
) -> Vec<(u64, BTreeMap<String, f64>)> {
    let mut names: Option<BTreeMap<u32, String>> = None;
    let mut out = Vec::new();
    for message in mcap::MessageStream::new_with_options(bytes, options).unwrap() {
        let Ok(message) = message else { break };
        if message.channel.topic != "/telemetry" {
            continue;
        }
        let names = names.get_or_insert_with(|| {
            let schema = message
                .channel
                .schema
                .as_ref()
                .expect("telemetry has a schema");
            assert_eq!(schema.name, "stewart.Telemetry");
            assert_eq!(schema.encoding, "protobuf");
            telemetry_field_names(&schema.data).into_iter().collect()
        });
        let fields = decode_doubles(&message.data)
            .into_iter()
            .map(|(n, v)| (names[&n].clone(), v))
            .collect();
        out.push((message.log_time, fields));
    }
    out
}

#[test]
fn telemetry_equals_an_independent_simulation_of_the_plant() {
    let dir = scratch_dir("telemetry");
    let file = write_file(&dir, "open_loop.yaml", OPEN_LOOP_RK4);
    let out = dir.join("runs");
    run_passing(&out, &file);
    let bytes = read_mcap(&out.join("open_loop_rk4.mcap"));

    // Channels and metadata.
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a finished file has a summary");
    let mut topics: Vec<(String, String)> = summary
        .channels
        .values()
        .map(|c| (c.topic.clone(), c.schema.as_ref().unwrap().name.clone()))
        .collect();
    topics.sort();
    assert_eq!(
        topics,
        [
            ("/legs", "sensor_msgs/msg/JointState"),
            ("/motors", "sensor_msgs/msg/JointState"),
            ("/pose", "sensor_msgs/msg/JointState"),
            ("/robot_description", "std_msgs/msg/String"),
            ("/scene", "foxglove.SceneUpdate"),
            ("/telemetry", "stewart.Telemetry"),
            ("/tf", "foxglove.FrameTransforms"),
        ]
        .map(|(topic, schema)| (topic.to_string(), schema.to_string()))
    );
    let metadata_index = summary.metadata_indexes.first().expect("a metadata record");
    let metadata = mcap::read::metadata(&bytes, metadata_index).unwrap();
    assert_eq!(metadata.name, "stewart-run");
    assert_eq!(metadata.metadata["scenario_yaml"], OPEN_LOOP_RK4);
    assert_eq!(metadata.metadata["integrator"], "rk4");
    assert_eq!(metadata.metadata["target"], "sim");
    for key in ["params_json", "tool_version", "git_revision"] {
        assert!(!metadata.metadata[key].is_empty(), "{key}");
    }
    let params: Params = serde_json::from_str(&metadata.metadata["params_json"]).unwrap();
    assert_eq!(params, Params::default());

    // The same plant, stepped here with the same voltages.
    let home = params.home.as_pose();
    let mut plant = Plant::new(&params, Integrator::Rk4, 0.0001, home, [0.0; 6]).unwrap();
    let samples = telemetry(&bytes, enumset::EnumSet::empty());
    assert_eq!(samples.len(), 151, "0.3 s at 2 ms: samples 0..=150");
    for (k, (log_time, fields)) in samples.iter().enumerate() {
        let outputs = plant.outputs();
        let t_s = k as f64 * 0.002;
        assert_eq!(
            *log_time,
            (t_s * 1e9).round() as u64,
            "log time = simulation time"
        );
        assert_eq!(fields["t"], t_s);
        for (i, axis) in ["x", "y", "z", "roll", "pitch", "yaw"].iter().enumerate() {
            assert_eq!(
                fields[&format!("pose_{axis}")],
                outputs.pose[i],
                "pose_{axis} at sample {k}"
            );
            assert_eq!(fields[&format!("pose_rate_{axis}")], outputs.pose_rate[i]);
        }
        for leg in 0..6 {
            let n = leg + 1;
            assert_eq!(
                fields[&format!("leg_length_{n}")],
                outputs.leg_length_m[leg]
            );
            assert_eq!(fields[&format!("current_{n}")], outputs.current_a[leg]);
            assert_eq!(fields[&format!("voltage_{n}")], 0.6);
            assert_eq!(fields[&format!("force_{n}")], outputs.actuator_force_n[leg]);
        }
        assert_eq!(
            fields["energy_electrical_in"],
            plant.energy().electrical_in_j
        );
        assert_eq!(fields["timing_period"], 0.002);
        assert_eq!(fields["timing_latency"], 0.0);
        plant.step(&[0.6; 6], 0.002).unwrap();
    }
    // The platform moved (0.6 V is above the 0.12 V hold voltage), so the comparison is not
    // between two constant streams.
    assert!(samples.last().unwrap().1["pose_z"] > 0.2505);
}

#[test]
fn transforms_follow_the_pose() {
    let dir = scratch_dir("tf");
    let file = write_file(&dir, "open_loop.yaml", OPEN_LOOP_RK4);
    let out = dir.join("runs");
    assert_eq!(
        run(&[
            "--quiet",
            "--out",
            out.to_str().unwrap(),
            file.to_str().unwrap()
        ])
        .status
        .code(),
        Some(0)
    );
    let bytes = read_mcap(&out.join("open_loop_rk4.mcap"));
    let pose_z: BTreeMap<u64, f64> = telemetry(&bytes, enumset::EnumSet::empty())
        .into_iter()
        .map(|(log_time, fields)| (log_time, fields["pose_z"]))
        .collect();
    let mut transform_times = Vec::new();
    let mut scene_times = Vec::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        assert_eq!(message.log_time, message.publish_time);
        match message.channel.topic.as_str() {
            "/tf" => {
                use prost::Message as _;
                let tf = foxglove::messages::FrameTransforms::decode(&message.data[..]).unwrap();
                assert_eq!(tf.transforms.len(), 13, "the platform and 12 leg parts");
                let platform = &tf.transforms[0];
                assert_eq!(
                    (
                        platform.parent_frame_id.as_str(),
                        platform.child_frame_id.as_str()
                    ),
                    ("base", "platform")
                );
                let z = platform.translation.unwrap().z;
                assert_eq!(z, pose_z[&message.log_time], "at {} ns", message.log_time);
                transform_times.push(message.log_time);
            }
            "/scene" => {
                use prost::Message as _;
                let scene = foxglove::messages::SceneUpdate::decode(&message.data[..]).unwrap();
                let legs = scene.entities.iter().find(|e| e.id == "legs").unwrap();
                assert_eq!(legs.lines[0].points.len(), 12, "six legs, two ends each");
                scene_times.push(message.log_time);
            }
            _ => {}
        }
    }
    // The 3D view at 25 Hz of simulation time: t = 0, 0.04, ..., 0.28 s, both topics together.
    let display_times: Vec<u64> = (0..=7).map(|i| i * 40_000_000).collect();
    assert_eq!(transform_times, display_times);
    assert_eq!(scene_times, display_times);
}

#[test]
fn two_runs_are_byte_identical() {
    let dir = scratch_dir("determinism");
    let a = dir.join("a");
    let b = dir.join("b");
    let scenarios = [
        "scenarios/pid_step_heave.yaml",
        "scenarios/hold_voltage.yaml",
        "scenarios/fail_tight_settling.yaml",
    ];
    let mut args_a = vec!["--quiet", "--jobs", "2", "--out", a.to_str().unwrap()];
    args_a.extend(scenarios);
    let mut args_b = vec!["--quiet", "--jobs", "1", "--out", b.to_str().unwrap()];
    args_b.extend(scenarios);
    assert_eq!(run(&args_a).status.code(), Some(0));
    assert_eq!(run(&args_b).status.code(), Some(0));
    for file in [
        "pid_step_heave.mcap",
        "hold_voltage.mcap",
        "fail_tight_settling.mcap",
        "summary.json",
        "junit.xml",
    ] {
        let x = std::fs::read(a.join(file)).unwrap();
        let y = std::fs::read(b.join(file)).unwrap();
        assert!(x == y, "{file} differs between runs");
    }
}

#[test]
fn a_killed_run_leaves_a_readable_recording() {
    let dir = scratch_dir("killed");
    let file = write_file(
        &dir,
        "long.yaml",
        "name: long\nduration_s: 120\ncontroller: {kind: open_loop, period_s: 0.001, source: constant, voltage_v: 0.1233}\n",
    );
    let out = dir.join("runs");
    let mut child = stewart_run()
        .args([
            "--quiet",
            "--out",
            out.to_str().unwrap(),
            file.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let path = out.join("long.mcap");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    // 1 MiB holds at least three complete 256 KiB chunks (≈ 280 samples each).
    while std::fs::metadata(&path).map_or(0, |m| m.len()) < 1024 * 1024 {
        assert!(
            std::time::Instant::now() < deadline,
            "the run never wrote 1 MiB"
        );
        assert!(child.try_wait().unwrap().is_none(), "the run ended early");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let bytes = read_mcap(&path);
    assert!(mcap::Summary::read(&bytes).is_err() || mcap::Summary::read(&bytes).unwrap().is_none());
    let samples = telemetry(&bytes, mcap::read::Options::IgnoreEndMagic.into());
    assert!(
        samples.len() > 800,
        "complete chunks are readable: {} samples",
        samples.len()
    );
    for (k, (_, fields)) in samples.iter().enumerate() {
        assert_eq!(fields["t"], k as f64 * 0.001);
    }
}

#[test]
fn no_record_writes_the_summary_but_no_recording() {
    let out = scratch_dir("no-record");
    let output = run(&[
        "--quiet",
        "--no-record",
        "--out",
        out.to_str().unwrap(),
        "scenarios/hold_voltage.yaml",
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(!out.join("hold_voltage.mcap").exists());
    assert!(out.join("summary.json").is_file() && out.join("junit.xml").is_file());
    let table = stdout(&output);
    assert!(
        table.contains("hold_voltage") && table.contains("real-time factor"),
        "{table}"
    );
}

/// What Foxglove's indexed reader does: the summary's chunk indexes, then each chunk's message
/// indexes, then a seek to each message. Every message is found, on its channel at its time, and
/// the indexes hold exactly the messages a linear read finds. No CRCs are written (0 is "not
/// computed" in the MCAP spec), so readers that check them skip the check.
#[test]
fn an_indexed_reader_finds_every_message() {
    let dir = scratch_dir("indexed");
    let file = write_file(
        &dir,
        "indexed.yaml",
        "name: indexed\nduration_s: 2.0\ncontroller: {kind: open_loop, period_s: 0.001, source: constant, voltage_v: 0.6}\n",
    );
    let out = dir.join("runs");
    run_passing(&out, &file);
    let bytes = read_mcap(&out.join("indexed.mcap"));
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert!(summary.chunk_indexes.len() > 2, "a 2 s run spans chunks");

    let mut indexed: Vec<(String, u64)> = Vec::new();
    for chunk in &summary.chunk_indexes {
        for (channel, entries) in summary.read_message_indexes(&bytes, chunk).unwrap() {
            for entry in entries {
                let message = summary.seek_message(&bytes, chunk, &entry).unwrap();
                assert_eq!(message.channel.topic, channel.topic);
                assert_eq!(message.log_time, entry.log_time);
                indexed.push((channel.topic.clone(), entry.log_time));
            }
        }
    }
    let mut linear: Vec<(String, u64)> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            (m.channel.topic.clone(), m.log_time)
        })
        .collect();
    indexed.sort();
    linear.sort();
    assert_eq!(indexed, linear);
    assert_eq!(
        linear
            .iter()
            .filter(|(topic, _)| topic == "/telemetry")
            .count(),
        2001
    );
    assert_eq!(
        summary.stats.unwrap().message_count,
        linear.len() as u64,
        "the statistics count every message"
    );

    for record in mcap::read::LinearReader::new(&bytes).unwrap() {
        match record.unwrap() {
            mcap::records::Record::Chunk { header, .. } => assert_eq!(header.uncompressed_crc, 0),
            mcap::records::Record::DataEnd(end) => assert_eq!(end.data_section_crc, 0),
            _ => {}
        }
    }
}

/// A run that fails before it records (here: a serial port that is not a tty) must not leave
/// the recording of an earlier batch under its name, for the report to read as this run's.
#[test]
fn a_run_failing_before_it_records_removes_an_earlier_recording() {
    let out = scratch_dir("stale-recording");
    let out_arg = out.to_str().unwrap();
    let first = run(&["--quiet", "--out", out_arg, "scenarios/hold_voltage.yaml"]);
    assert_eq!(first.status.code(), Some(0), "{}", stderr(&first));
    assert!(out.join("hold_voltage.mcap").exists());
    let failed = run(&[
        "--quiet",
        "--target",
        "serial:/dev/null",
        "--out",
        out_arg,
        "scenarios/hold_voltage.yaml",
    ]);
    assert_eq!(failed.status.code(), Some(2), "{}", stdout(&failed));
    assert!(stdout(&failed).contains("cannot open the serial port"));
    assert!(
        !out.join("hold_voltage.mcap").exists(),
        "the earlier batch's recording is still there"
    );
}
