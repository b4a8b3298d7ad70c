//! `stewart-run replay`: the README's command (`stewart-run replay runs/<x>.mcap --save x.rrd`)
//! writes an .rrd that Rerun's own decoder (re_log_encoding) reads back with the expected
//! entities, one temporal row per recorded sample on the `sim_time` timeline, and the layout
//! (a blueprint store) inside. Files that are missing, not MCAP, or not ours are refused with
//! exit code 2 and a message that says why; a missing viewer says which one to install.

mod common;
use common::*;
use re_log_encoding::DecoderApp;
use std::collections::{BTreeMap, BTreeSet};
use std::io::{BufRead, BufReader};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};
use stewart_viz::rerun::log::{Chunk, LogMsg};
use stewart_viz::rerun::StoreKind;

const SCENARIO: &str = "name: replay_check\nduration_s: 0.1\nmodel:\n  integrator: rk4\n  plant_step_s: 0.0001\ncontroller: {kind: open_loop, period_s: 0.002, source: constant, voltage_v: 1.0}\n";
/// 0.1 s at 2 ms: samples k = 0..=50.
const SAMPLES: usize = 51;
const PERIOD_NS: i64 = 2_000_000;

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
                        .find(|(name, _)| **name == "sim_time")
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
    run_passing(&out, &file);
    out.join(format!("{name}.mcap"))
}

fn record(dir: &Path) -> std::path::PathBuf {
    record_scenario(dir, "replay_check", SCENARIO)
}

/// Checks that `contents` holds a whole run of `samples` samples `period_ns` apart: every
/// entity of the 3D view and the plots, one temporal row per sample at its `sim_time`, the
/// static parts, and the layout.
fn assert_holds_the_whole_run(contents: &RrdContents, samples: usize, period_ns: i64) {
    let expected_sim_time_ns: Vec<i64> = (0..samples as i64).map(|k| k * period_ns).collect();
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
        "the layout travels with the recording: {:?}",
        contents.blueprint_entities
    );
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
    assert_holds_the_whole_run(&read_rrd(&rrd), SAMPLES, PERIOD_NS);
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

/// The Rerun viewer the README installs (`pip install rerun-sdk==0.36.3`), run headless with
/// `--save`: it listens for SDKs like the interactive viewer and writes what it receives to an
/// .rrd, which the test then reads back.
struct Viewer {
    child: Child,
    port: u16,
    rrd: PathBuf,
}

/// The longest any single step may take (the viewer starting or stopping).
const STEP_TIMEOUT: Duration = Duration::from_secs(60);

impl Viewer {
    /// Starts a viewer on 127.0.0.1:`port` (0: a free one) saving to `dir/viewer.rrd`.
    fn start(dir: &Path, port: u16) -> Viewer {
        // The viewer logs the port it was given, not the one 0 picked: pick it here.
        let port = match port {
            0 => std::net::TcpListener::bind("127.0.0.1:0")
                .and_then(|listener| listener.local_addr())
                .unwrap()
                .port(),
            port => port,
        };
        let rrd = dir.join("viewer.rrd");
        let version = Command::new("rerun").arg("--version").output();
        let version = version.map(|o| stdout(&o)).unwrap_or_default();
        assert!(
            version.contains(" 0.36.3 "),
            "these tests need the Rerun viewer 0.36.3 on PATH (pip install rerun-sdk==0.36.3); found: {version:?}"
        );
        let mut command = Command::new("rerun");
        command
            .args(["--bind", "127.0.0.1", "--port", &port.to_string(), "--save"])
            .arg(&rrd)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            // pip's `rerun` is a launcher that runs the viewer as its child: a group of its own,
            // signalled as a whole, as a terminal's Ctrl-C signals its foreground group.
            .process_group(0);
        // `stop` ends the viewer with SIGINT, as Ctrl-C does. A test run started in the
        // background of a non-interactive shell (`cmd &`, nohup) inherits SIGINT ignored, and
        // the viewer would keep it ignored: give it the default disposition.
        // SAFETY: signal(2) is async-signal-safe; nothing else runs between fork and exec.
        unsafe {
            command.pre_exec(|| {
                libc::signal(libc::SIGINT, libc::SIG_DFL);
                Ok(())
            });
        }
        let mut child = command.spawn().unwrap();
        // The viewer logs when it listens; the rest of its log is echoed.
        let log = BufReader::new(child.stderr.take().unwrap());
        let (listening_tx, listening_rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in log.lines().map_while(Result::ok) {
                eprintln!("rerun: {line}");
                if line.contains("Listening for gRPC connections on") {
                    let _ = listening_tx.send(());
                }
            }
        });
        listening_rx
            .recv_timeout(STEP_TIMEOUT)
            .expect("the viewer logs that it listens");
        Viewer { child, port, rrd }
    }

    fn address(&self) -> String {
        format!("127.0.0.1:{}", self.port)
    }

    /// Stops the viewer as Ctrl-C does (it finishes the file) and reads what it received.
    fn stop(&mut self) -> RrdContents {
        // The sender has finished, but the viewer may still be taking in what it sent: wait
        // until its file has not grown for a second, so that Ctrl-C cuts nothing.
        let size = |path: &Path| std::fs::metadata(path).map_or(0, |m| m.len());
        let deadline = Instant::now() + STEP_TIMEOUT;
        let (mut last, mut since) = (size(&self.rrd), Instant::now());
        while since.elapsed() < Duration::from_secs(1) && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(100));
            let now = size(&self.rrd);
            if now != last {
                (last, since) = (now, Instant::now());
            }
        }
        assert_eq!(self.signal(libc::SIGINT), 0, "SIGINT to the viewer");
        let deadline = Instant::now() + STEP_TIMEOUT;
        while self.child.try_wait().unwrap().is_none() {
            if Instant::now() > deadline {
                self.signal(libc::SIGKILL);
                panic!("the viewer did not stop on SIGINT");
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        read_rrd(&self.rrd)
    }

    /// Sends `signal` to the viewer's process group (the launcher and the viewer it runs).
    fn signal(&self, signal: libc::c_int) -> libc::c_int {
        // SAFETY: killpg(2) on the group our own child leads; no memory is involved.
        unsafe { libc::killpg(self.child.id() as libc::pid_t, signal) }
    }
}

/// A failed test leaves neither the launcher nor the viewer running.
impl Drop for Viewer {
    fn drop(&mut self) {
        self.signal(libc::SIGKILL);
        let _ = self.child.wait();
    }
}

#[test]
fn readme_replay_connect_streams_the_run_to_a_running_viewer() {
    let dir = scratch_dir("replay-connect");
    let mcap = record(&dir);
    let mut viewer = Viewer::start(&dir, 0);
    let output = run(&[
        "replay",
        mcap.to_str().unwrap(),
        "--connect",
        &viewer.address(),
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(
        stdout(&output).contains(&format!("sent {SAMPLES} samples")),
        "{}",
        stdout(&output)
    );
    assert_holds_the_whole_run(&viewer.stop(), SAMPLES, PERIOD_NS);
}

/// `--rerun-live=ADDR` on `target`: the viewer receives the whole run while it runs.
fn check_rerun_live_to_a_viewer(test_name: &str, target: &str) {
    let dir = scratch_dir(test_name);
    let file = write_file(&dir, "live.yaml", SCENARIO);
    let mut viewer = Viewer::start(&dir, 0);
    let output = run(&[
        "--quiet",
        "--target",
        target,
        &format!("--rerun-live={}", viewer.address()),
        "--out",
        dir.join("runs").to_str().unwrap(),
        file.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert_holds_the_whole_run(&viewer.stop(), SAMPLES, PERIOD_NS);
}

#[test]
fn rerun_live_streams_the_run_to_a_running_viewer() {
    check_rerun_live_to_a_viewer("rerun-live-sim", "sim");
}

/// The board case: the firmware in QEMU (needs `bash ci/build-firmware.sh qemu-an505` and
/// qemu-system-arm, like tests/hil.rs; `cargo test --test replay -- --include-ignored`).
#[test]
#[ignore = "needs the QEMU firmware build (ci/build-firmware.sh qemu-an505)"]
fn rerun_live_streams_the_firmware_in_qemu_to_a_running_viewer() {
    check_rerun_live_to_a_viewer("rerun-live-qemu", "qemu");
}

/// `--rerun-live` without an address (the README's command) spawns `rerun`, or, as here, uses
/// the viewer already listening on Rerun's default port 9876.
#[test]
fn readme_rerun_live_uses_the_viewer_on_the_default_port() {
    let dir = scratch_dir("rerun-live-spawn");
    let file = write_file(&dir, "live.yaml", SCENARIO);
    let mut viewer = Viewer::start(&dir, 9876);
    let output = run(&[
        "--quiet",
        "--rerun-live",
        "--out",
        dir.join("runs").to_str().unwrap(),
        file.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert_holds_the_whole_run(&viewer.stop(), SAMPLES, PERIOD_NS);
}
