//! `stewart-run replay`: the README's command (`stewart-run replay runs/<x>.mcap --save x.rrd`)
//! writes an .rrd that Rerun's own decoder (re_log_encoding) reads back with the expected
//! entities, one temporal row per recorded sample on the `sim_time` timeline, and the layout
//! (a blueprint store) inside. Files that are missing, not MCAP, or not ours are refused with
//! exit code 2 and a message that says why; a missing viewer says which one to install.

mod common;
use common::*;
use re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use rerun::StoreKind;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

const SCENARIO: &str = "name: replay_check\nduration_s: 0.1\nmodel:\n  integrator: rk4\n  plant_step_s: 0.0001\ncontroller: {kind: open_loop, period_s: 0.002, source: constant, voltage_v: 1.0}\n";
/// 0.1 s at 2 ms: samples k = 0..=50.
const SAMPLES: usize = 51;

/// What an .rrd holds, per store kind and entity: (static rows, sim_time values of temporal rows).
#[derive(Default)]
struct RrdContents {
    recording: BTreeMap<String, (usize, Vec<i64>)>,
    blueprint_entities: BTreeSet<String>,
}

fn read_rrd(path: &Path) -> RrdContents {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut contents = RrdContents::default();
    for msg in DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        let msg = msg.expect("the .rrd decodes");
        let LogMsg::ArrowMsg(store_id, arrow_msg) = msg else {
            continue;
        };
        let chunk = Chunk::from_arrow_msg(&arrow_msg).expect("an arrow message is a chunk");
        let entity = chunk.entity_path().to_string();
        match store_id.kind() {
            StoreKind::Blueprint => {
                contents.blueprint_entities.insert(entity);
            }
            StoreKind::Recording => {
                let entry = contents.recording.entry(entity).or_default();
                if chunk.is_static() {
                    entry.0 += chunk.num_rows();
                } else {
                    let (_, sim_time) = chunk
                        .timelines()
                        .iter()
                        .find(|(name, _)| name.to_string() == "sim_time")
                        .expect("temporal data is on the sim_time timeline");
                    entry.1.extend_from_slice(sim_time.times_raw());
                }
            }
        }
    }
    contents
}

/// Runs `scenario_yaml` (named `name`) and returns its recording.
fn record_scenario(dir: &Path, name: &str, scenario_yaml: &str) -> std::path::PathBuf {
    let file = write_file(dir, "replay.yaml", scenario_yaml);
    let out = dir.join("runs");
    let output = run(&[
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        file.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    out.join(format!("{name}.mcap"))
}

fn record(dir: &Path) -> std::path::PathBuf {
    record_scenario(dir, "replay_check", SCENARIO)
}

#[test]
fn readme_replay_save_writes_an_rrd_with_every_entity_and_sample() {
    let dir = scratch_dir("replay-save");
    let mcap = record(&dir);
    let rrd = dir.join("x.rrd");
    let output = run(&[
        "replay",
        mcap.to_str().unwrap(),
        "--save",
        rrd.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(
        stdout(&output).contains(&format!("{SAMPLES} samples")),
        "{}",
        stdout(&output)
    );

    let contents = read_rrd(&rrd);
    let expected_sim_time_ns: Vec<i64> = (0..SAMPLES as i64).map(|k| k * 2_000_000).collect();
    let temporal = [
        "/world/platform",
        "/world/reference",
        "/world/legs",
        "/world/reference_legs",
        "/plots/position",
        "/plots/attitude",
        "/plots/leg_length",
        "/plots/leg_length_error",
        "/plots/current",
        "/plots/voltage",
        "/plots/position_error",
        "/plots/attitude_error",
        "/plots/timing",
    ];
    for entity in temporal {
        let (_, times) = contents
            .recording
            .get(entity)
            .unwrap_or_else(|| panic!("{entity} missing; have {:?}", contents.recording.keys()));
        let mut times = times.clone();
        times.sort_unstable();
        assert_eq!(
            times, expected_sim_time_ns,
            "{entity}: one row per sample at its sim time"
        );
    }
    for entity in [
        "/world",
        "/world/base/plate",
        "/world/platform/plate",
        "/world/reference/plate",
        "/run/scenario",
        "/plots/current",
    ] {
        let (static_rows, _) = contents.recording[entity];
        assert!(static_rows >= 1, "{entity} has its static part");
    }
    assert!(
        contents
            .blueprint_entities
            .iter()
            .any(|e| e.starts_with("/view/")),
        "the layout travels in the file: {:?}",
        contents.blueprint_entities
    );
}

#[test]
fn a_truncated_recording_replays_its_complete_part_with_a_warning() {
    let dir = scratch_dir("replay-truncated");
    // Long enough to fill several 64 KiB chunks, so that a cut leaves complete ones.
    let long = SCENARIO.replace("duration_s: 0.1", "duration_s: 1.0");
    let mcap = record_scenario(&dir, "replay_check", &long);
    let bytes = std::fs::read(&mcap).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let rrd = dir.join("cut.rrd");
    let output = run(&[
        "replay",
        cut.to_str().unwrap(),
        "--save",
        rrd.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(
        stderr(&output).contains("ends early"),
        "{}",
        stderr(&output)
    );
    let contents = read_rrd(&rrd);
    let rows = contents.recording["/plots/position"].1.len();
    assert!(rows > 0 && rows < 501, "{rows} rows of 501");
}

#[test]
fn missing_foreign_and_non_mcap_files_are_refused_with_exit_2() {
    let dir = scratch_dir("replay-bad");
    let missing = dir.join("nope.mcap");
    let output = run(&["replay", missing.to_str().unwrap(), "--save", "/dev/null"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("nope.mcap: error: cannot read"),
        "{}",
        stderr(&output)
    );

    let text = write_file(&dir, "notes.mcap", "just text\n");
    let output = run(&["replay", text.to_str().unwrap(), "--save", "/dev/null"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("not an MCAP file"),
        "{}",
        stderr(&output)
    );

    // A valid MCAP from someone else: no stewart-run metadata.
    let foreign = dir.join("foreign.mcap");
    let mut writer = mcap::Writer::new(std::io::BufWriter::new(
        std::fs::File::create(&foreign).unwrap(),
    ))
    .unwrap();
    let channel = writer
        .add_channel(0, "/chatter", "json", &BTreeMap::new())
        .unwrap();
    writer
        .write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: channel,
                sequence: 1,
                log_time: 1,
                publish_time: 1,
            },
            b"{}",
        )
        .unwrap();
    writer.finish().unwrap();
    drop(writer);
    let output = run(&["replay", foreign.to_str().unwrap(), "--save", "/dev/null"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("not a stewart-run recording"),
        "{}",
        stderr(&output)
    );
}

#[test]
fn without_a_viewer_on_path_replay_says_which_one_to_install() {
    let dir = scratch_dir("replay-no-viewer");
    let mcap = record(&dir);
    let output = stewart_run()
        .args(["replay", mcap.to_str().unwrap()])
        .env("PATH", dir.join("empty-bin"))
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let message = stderr(&output);
    assert!(
        message.contains("pip install rerun-sdk==0.36.3"),
        "{message}"
    );
}
