//! Hardware-in-the-loop: the controller firmware in QEMU (`--target qemu`) and behind a serial
//! port (`--target serial:<pty>`, a socat pseudo-terminal pair with a corrupting proxy in front
//! of QEMU) against the in-process `sim` target, and the target errors a user can meet.
//!
//! Tests that boot the firmware are `#[ignore]`d (they need `bash ci/build-firmware.sh
//! qemu-an505` and qemu-system-arm): run them with `cargo test --test hil -- --ignored`, as
//! `ci/hil-suite.sh` does. The error tests need only socat.

mod common;
use common::*;
use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The firmware `ci/build-firmware.sh` builds.
fn firmware() -> PathBuf {
    let elf = repo_root()
        .join("firmware/qemu-an505/target/thumbv8m.main-none-eabihf/release/stewart-fw-qemu-an505");
    assert!(
        elf.is_file(),
        "{}: missing; run `bash ci/build-firmware.sh qemu-an505` first",
        elf.display()
    );
    elf
}

fn summary(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).unwrap()
}

fn scenario<'a>(summary: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    summary["scenarios"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["name"] == name)
        .unwrap_or_else(|| panic!("{name} not in summary"))
}

/// The signals the controller and the plant produce: they must agree bit for bit between
/// targets in lockstep (timing.* are measurements and differ by nature).
fn is_compared(field: &str) -> bool {
    !field.starts_with("timing_")
}

/// Largest |difference| over every compared field and sample of two recordings, and the
/// number of samples compared; panics if the runs differ in length or fields.
fn max_difference(a: &Path, b: &Path) -> (f64, usize) {
    let (a_rows, b_rows) = (telemetry_rows(a), telemetry_rows(b));
    assert_eq!(
        a_rows.len(),
        b_rows.len(),
        "{} vs {}",
        a.display(),
        b.display()
    );
    let mut worst: f64 = 0.0;
    for (k, (x, y)) in a_rows.iter().zip(&b_rows).enumerate() {
        assert_eq!(x.keys().collect::<Vec<_>>(), y.keys().collect::<Vec<_>>());
        for (field, value) in x.iter().filter(|(f, _)| is_compared(f)) {
            let other = y[field];
            if value.to_bits() != other.to_bits() {
                let d = (value - other).abs();
                eprintln!("sample {k} {field}: {value:e} vs {other:e}");
                worst = worst.max(if d.is_nan() { f64::INFINITY } else { d });
            }
        }
    }
    (worst, a_rows.len())
}

/// The paper's figures and the PID scenarios (what `ci/hil-suite.sh` runs).
const HIL_SCENARIOS: [&str; 2] = ["scenarios/fig*.yaml", "scenarios/pid_*.yaml"];

fn run_suite(target: &str, out: &Path) {
    let mut args = vec![
        "--quiet",
        "--target",
        target,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(HIL_SCENARIOS);
    let output = run(&args);
    assert_eq!(
        output.status.code(),
        Some(0),
        "{target}: stdout:\n{}\nstderr:\n{}",
        stdout(&output),
        stderr(&output)
    );
}

/// Lockstep on QEMU runs the very control code of `sim` on the very quantised inputs
/// (PROTOCOL.md §4): every voltage, pose, current and energy must be bit-identical. The bound
/// is zero; a difference of f32 rounding (≈ 1e-7 relative) would already fail it.
/// `STEWART_HIL_RUNS=<dir>` compares `<dir>/sim` and `<dir>/qemu` from `ci/hil-suite.sh`
/// instead of running both here.
#[test]
#[ignore = "boots the QEMU firmware: bash ci/build-firmware.sh, then cargo test --test hil -- --ignored"]
fn qemu_lockstep_matches_sim_bit_for_bit() {
    let (sim, qemu) = match std::env::var_os("STEWART_HIL_RUNS") {
        Some(dir) => (Path::new(&dir).join("sim"), Path::new(&dir).join("qemu")),
        None => {
            firmware();
            let dir = scratch_dir("hil-compare");
            let (sim, qemu) = (dir.join("sim"), dir.join("qemu"));
            run_suite("sim", &sim);
            run_suite("qemu", &qemu);
            (sim, qemu)
        }
    };
    let (sim_summary, qemu_summary) = (summary(&sim), summary(&qemu));
    let names: Vec<String> = sim_summary["scenarios"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap().to_string())
        .collect();
    assert!(
        names.len() >= 8,
        "the paper's 3 figures, 4 PID steps and the pipelined heave step: {names:?}"
    );
    assert!(
        names.iter().any(|n| n == "pid_step_heave_pipelined"),
        "{names:?}"
    );
    let mut samples = 0;
    for name in &names {
        let (s, q) = (scenario(&sim_summary, name), scenario(&qemu_summary, name));
        assert_eq!(s["target"], "sim");
        assert_eq!(q["target"], "qemu");
        assert_eq!(s["verdict"], q["verdict"], "{name}");
        assert_eq!(s["metrics"], q["metrics"], "{name}: metrics differ");
        let file = format!("{name}.mcap");
        let (difference, n) = max_difference(&sim.join(&file), &qemu.join(&file));
        assert_eq!(
            difference, 0.0,
            "{name}: sim and qemu differ by up to {difference:e}"
        );
        samples += n;
        // sim's timing is deterministic zeros; QEMU's is measured.
        let timing = &q["timing"];
        assert!(
            timing["latency_s"]["median"].as_f64().unwrap() > 0.0,
            "{name}: {timing}"
        );
        assert!(timing["achieved_rate_hz"].as_f64().unwrap() > 0.0);
        // A scenario that declares the pipelined mode runs it on both targets (bit for bit
        // too); the others run lockstep v1.
        let text = std::fs::read_to_string(repo_root().join(s["file"].as_str().unwrap())).unwrap();
        let declared = text.lines().any(|l| l.trim() == "mode: pipelined");
        let pacing = if declared {
            "pipelined-lockstep"
        } else {
            "lockstep"
        };
        assert_eq!(timing["pacing"], pacing, "{name}");
        assert_eq!(s["timing"]["pacing"], pacing, "{name}");
        assert_eq!(s["timing"]["latency_s"]["max"], 0.0);
        assert!(s["timing"]["achieved_rate_hz"].is_null());
    }
    eprintln!(
        "sim vs qemu: {samples} samples in {} scenarios, largest difference 0",
        names.len()
    );
}

/// The pipelined mode (PROTOCOL.md §13) paced in lockstep: QEMU runs the compact frames, the
/// reference round robin and the one-period delay exactly as `sim` emulates them, so every
/// compared signal of the PID scenarios is bit-identical; and `pid_step_heave_pipelined`, which
/// declares the mode, is `pid_step_heave` under `--pacing pipelined-lockstep` on QEMU too.
#[test]
#[ignore = "boots the QEMU firmware: bash ci/build-firmware.sh, then cargo test --test hil -- --ignored"]
fn qemu_pipelined_matches_sim_bit_for_bit() {
    firmware();
    let dir = scratch_dir("hil-compare-pipelined");
    let (sim, qemu) = (dir.join("sim"), dir.join("qemu"));
    for (target, out) in [("sim", &sim), ("qemu", &qemu)] {
        let output = run(&[
            "--quiet",
            "--target",
            target,
            "--pacing",
            "pipelined-lockstep",
            "--out",
            out.to_str().unwrap(),
            "scenarios/pid_*.yaml",
        ]);
        // Verdicts may fail a bound (the delay costs tracking); the run itself must complete.
        assert!(
            matches!(output.status.code(), Some(0 | 1)),
            "{target}: {}",
            stderr(&output)
        );
    }
    let names: Vec<String> = summary(&sim)["scenarios"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap().to_string())
        .collect();
    assert!(names.len() >= 4, "{names:?}");
    for name in &names {
        let file = format!("{name}.mcap");
        let (difference, n) = max_difference(&sim.join(&file), &qemu.join(&file));
        assert_eq!(
            difference, 0.0,
            "{name}: sim and qemu differ by up to {difference:e}"
        );
        assert!(n > 100, "{name}");
        let (sim_summary, qemu_summary) = (summary(&sim), summary(&qemu));
        let (s, q) = (scenario(&sim_summary, name), scenario(&qemu_summary, name));
        assert_eq!(s["metrics"], q["metrics"], "{name}: metrics differ");
        assert_eq!(q["timing"]["pacing"], "pipelined-lockstep", "{name}");
    }
    let (difference, _) = max_difference(
        &qemu.join("pid_step_heave.mcap"),
        &qemu.join("pid_step_heave_pipelined.mcap"),
    );
    assert_eq!(difference, 0.0, "forced and declared pipelined on qemu");
}

/// A child process killed when the test ends (pass or panic).
struct KillOnDrop(Child);

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `socat` pseudo-terminal pair; returns the process and the two slave paths (symlinks).
fn pty_pair(dir: &Path) -> (KillOnDrop, PathBuf, PathBuf) {
    let (a, b) = (dir.join("pty-runner"), dir.join("pty-proxy"));
    let child = Command::new("socat")
        .arg("-d")
        .arg(format!("pty,raw,echo=0,link={}", a.display()))
        .arg(format!("pty,raw,echo=0,link={}", b.display()))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("socat (apt-get install socat, or bash ci/install-system-packages.sh)");
    let child = KillOnDrop(child);
    let started = Instant::now();
    while !(a.exists() && b.exists()) {
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "socat made no ptys"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    (child, a, b)
}

/// QEMU with the firmware, its UART on a Unix socket (as the runner starts it).
fn start_qemu(dir: &Path) -> (KillOnDrop, UnixStream) {
    let socket = dir.join("uart.sock");
    let child = Command::new("qemu-system-arm")
        .args([
            "-machine",
            "mps2-an505",
            "-cpu",
            "cortex-m33",
            "-display",
            "none",
        ])
        .args([
            "-monitor",
            "none",
            "-semihosting-config",
            "enable=on,target=native",
        ])
        .arg("-chardev")
        .arg(format!(
            "socket,id=plant,path={},server=on,wait=on",
            socket.display()
        ))
        .args(["-serial", "chardev:plant", "-kernel"])
        .arg(firmware())
        .stdin(Stdio::null())
        .stdout(File::create(dir.join("firmware.defmt")).unwrap())
        .stderr(Stdio::null())
        .spawn()
        .expect("qemu-system-arm");
    let child = KillOnDrop(child);
    let started = Instant::now();
    loop {
        if let Ok(stream) = UnixStream::connect(&socket) {
            return (child, stream);
        }
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "QEMU opened no socket"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// What the proxy between the runner's pty and QEMU does to the bytes.
#[derive(Clone)]
struct Faults {
    /// Flip a bit in frame n (counted per direction) when `n % corrupt_every == corrupt_every-1`.
    corrupt_every: usize,
    /// After this many plant → controller frames, drop every byte for `blackout`.
    blackout_after_frames: usize,
    blackout: Duration,
}

/// Counters the proxy shares with the test.
#[derive(Default)]
struct ProxyStats {
    corrupted: AtomicUsize,
    plant_frames: AtomicUsize,
    blacked_out: AtomicBool,
}

/// Copies `from` → `to` frame by frame, applying `faults`.
fn forward(
    mut from: impl Read,
    mut to: impl Write,
    faults: Faults,
    stats: Arc<ProxyStats>,
    plant_side: bool,
    blackout_end: Arc<std::sync::Mutex<Option<Instant>>>,
) {
    let mut buffer = [0u8; 256];
    let mut frame = 0usize;
    let mut index_in_frame = 0usize;
    loop {
        let n = match from.read(&mut buffer) {
            Ok(0) | Err(_) => return,
            Ok(n) => n,
        };
        let mut out = Vec::with_capacity(n);
        for &byte in &buffer[..n] {
            let dark = blackout_end
                .lock()
                .unwrap()
                .is_some_and(|end| Instant::now() < end);
            let mut byte = byte;
            if byte == 0 {
                frame += 1;
                index_in_frame = 0;
                if plant_side {
                    let seen = stats.plant_frames.fetch_add(1, Ordering::Relaxed) + 1;
                    if seen == faults.blackout_after_frames {
                        *blackout_end.lock().unwrap() = Some(Instant::now() + faults.blackout);
                        stats.blacked_out.store(true, Ordering::Relaxed);
                    }
                }
            } else {
                // Byte 3 of a frame is a field byte in every message (never the first COBS code).
                if index_in_frame == 3 && frame % faults.corrupt_every == faults.corrupt_every - 1 {
                    byte ^= 0x20;
                    if byte == 0 {
                        byte = 0x20;
                    }
                    stats.corrupted.fetch_add(1, Ordering::Relaxed);
                }
                index_in_frame += 1;
            }
            if !dark {
                out.push(byte);
            }
        }
        if to.write_all(&out).and_then(|_| to.flush()).is_err() {
            return;
        }
    }
}

/// Starts socat, QEMU and the proxy threads; returns the runner's pty path.
fn serial_rig(dir: &Path, faults: Faults) -> (Vec<KillOnDrop>, PathBuf, Arc<ProxyStats>) {
    let (socat, runner_pty, proxy_pty) = pty_pair(dir);
    let (qemu, socket) = start_qemu(dir);
    let pty = OpenOptions::new()
        .read(true)
        .write(true)
        .open(&proxy_pty)
        .unwrap();
    let stats = Arc::new(ProxyStats::default());
    let blackout_end = Arc::new(std::sync::Mutex::new(None));
    let (pty_in, socket_in) = (pty.try_clone().unwrap(), socket.try_clone().unwrap());
    let (plant_faults, plant_stats, plant_blackout) = (
        faults.clone(),
        Arc::clone(&stats),
        Arc::clone(&blackout_end),
    );
    std::thread::spawn(move || {
        forward(
            pty_in,
            socket,
            plant_faults,
            plant_stats,
            true,
            plant_blackout,
        )
    });
    let controller_stats = Arc::clone(&stats);
    std::thread::spawn(move || {
        forward(
            socket_in,
            pty,
            faults,
            controller_stats,
            false,
            blackout_end,
        )
    });
    (vec![qemu, socat], runner_pty, stats)
}

/// A short PID heave step at 1 kHz (the suite's PID gains) whose only bound is the stroke.
fn pid_scenario(dir: &Path, name: &str, duration_s: f64) -> PathBuf {
    let text = format!(
        "name: {name}\nduration_s: {duration_s}\ncontroller:\n  kind: pid\n  period_s: 0.001\n  \
         kp: 20000\n  ki: 200000\n  kd: 40\n  anti_windup: clamp\nreference:\n  add:\n    - \
         step: {{axis: z, amplitude: 0.01, at_s: 0.05}}\nbounds:\n  - leg_stroke: {{}}\n"
    );
    write_file(dir, &format!("{name}.yaml"), &text)
}

/// Corruption in both directions costs retransmissions, never exactness: the serial run over a
/// proxy that flips a bit in every 25th frame records the same voltages and poses as `sim`.
#[test]
#[ignore = "boots the QEMU firmware: bash ci/build-firmware.sh, then cargo test --test hil -- --ignored"]
fn serial_link_recovers_from_corrupted_frames_exactly() {
    let dir = scratch_dir("hil-serial-corrupt");
    let scenario = pid_scenario(&dir, "serial_corrupt", 0.6);
    let faults = Faults {
        corrupt_every: 25,
        blackout_after_frames: usize::MAX,
        blackout: Duration::ZERO,
    };
    let (_rig, pty, stats) = serial_rig(&dir, faults);
    let out = dir.join("serial");
    let target = format!("serial:{}", pty.display());
    let output = run(&[
        "--quiet",
        "--target",
        &target,
        "--out",
        out.to_str().unwrap(),
        scenario.to_str().unwrap(),
    ]);
    assert_eq!(
        output.status.code(),
        Some(0),
        "{}{}",
        stdout(&output),
        stderr(&output)
    );
    let sim = dir.join("sim");
    let output = run(&[
        "--quiet",
        "--out",
        sim.to_str().unwrap(),
        scenario.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));

    let corrupted = stats.corrupted.load(Ordering::Relaxed);
    assert!(
        corrupted >= 20,
        "the proxy corrupted only {corrupted} frames"
    );
    let timing = &scenario_of(&out, "serial_corrupt")["timing"];
    let retransmissions = timing["retransmissions"].as_u64().unwrap();
    assert!(retransmissions >= 10, "{timing}");
    let (difference, samples) = max_difference(
        &sim.join("serial_corrupt.mcap"),
        &out.join("serial_corrupt.mcap"),
    );
    assert_eq!(samples, 601);
    assert_eq!(difference, 0.0);
    // The telemetry counter ends at the summary's count.
    let rows = telemetry_rows(&out.join("serial_corrupt.mcap"));
    assert_eq!(
        rows.last().unwrap()["timing_retransmissions"],
        retransmissions as f64
    );
}

fn scenario_of(out: &Path, name: &str) -> serde_json::Value {
    scenario(&summary(out), name).clone()
}

/// A link that goes dark midway (a cable pulled for 1.5 s): that run is an error in the
/// summary and junit.xml, its MCAP is readable up to the cut, and the next scenario resyncs
/// (Reset + handshake retries) and runs clean.
#[test]
#[ignore = "boots the QEMU firmware: bash ci/build-firmware.sh, then cargo test --test hil -- --ignored"]
fn serial_disconnect_fails_one_run_and_the_next_runs_clean() {
    let dir = scratch_dir("hil-serial-cut");
    // Longest first: `serial_cut_first` (0.8 s) runs before `serial_after_cut` (0.3 s).
    let first = pid_scenario(&dir, "serial_cut_first", 0.8);
    let second = pid_scenario(&dir, "serial_after_cut", 0.3);
    let faults = Faults {
        corrupt_every: usize::MAX,
        // The proxy counts delimiters: 0x00 + Reset, 0x00 + Handshake, then 300 samples.
        blackout_after_frames: 304,
        blackout: Duration::from_millis(1500),
    };
    let (_rig, pty, stats) = serial_rig(&dir, faults);
    let out = dir.join("serial");
    let target = format!("serial:{}", pty.display());
    let output = run(&[
        "--quiet",
        "--target",
        &target,
        "--out",
        out.to_str().unwrap(),
        first.to_str().unwrap(),
        second.to_str().unwrap(),
    ]);
    assert!(stats.blacked_out.load(Ordering::Relaxed));
    assert_eq!(
        output.status.code(),
        Some(2),
        "a target error: {}",
        stdout(&output)
    );

    let cut = scenario_of(&out, "serial_cut_first");
    assert_eq!(cut["verdict"], "error");
    let error = cut["error"].as_str().unwrap();
    assert!(error.contains("after 3 retransmissions"), "{error}");
    assert!(error.contains("recording kept up to"), "{error}");
    let rows = telemetry_rows(&out.join("serial_cut_first.mcap"));
    assert!(
        (250..=300).contains(&rows.len()),
        "{} samples recorded before the cut",
        rows.len()
    );
    // Every recorded sample is complete and in order.
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row["t"], k as f64 * 0.001);
    }

    let next = scenario_of(&out, "serial_after_cut");
    assert_eq!(next["verdict"], "pass", "{next}");
    assert_eq!(
        telemetry_rows(&out.join("serial_after_cut.mcap")).len(),
        301
    );
    let junit = std::fs::read_to_string(out.join("junit.xml")).unwrap();
    assert!(junit.contains(r#"errors="1""#), "{junit}");
    assert!(junit.contains("serial_cut_first"));
}

/// A pty with nobody behind it: the handshake gives up after 11 × 500 ms with advice. Serial
/// runs one scenario at a time whatever --jobs says, and says so.
#[test]
fn a_board_that_does_not_answer_is_a_target_error() {
    let dir = scratch_dir("hil-silent");
    let (_socat, pty, _other) = pty_pair(&dir);
    let target = format!("serial:{}", pty.display());
    let output = run(&[
        "--jobs",
        "4",
        "--target",
        &target,
        "--out",
        dir.to_str().unwrap(),
        "scenarios/pid_step_heave.yaml",
    ]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("runs one scenario at a time"),
        "{}",
        stderr(&output)
    );
    assert!(
        stdout(&output).contains("with 1 job(s)"),
        "{}",
        stdout(&output)
    );
    let summary = summary(&dir);
    let error = scenario(&summary, "pid_step_heave")["error"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(
        error.contains("did not answer the handshake (11 attempts, 500 ms each"),
        "{error}"
    );
}

#[test]
fn a_missing_serial_port_is_bad_input() {
    let output = run(&[
        "--target",
        "serial:/dev/ttyNOPE9",
        "scenarios/pid_step_heave.yaml",
    ]);
    assert_eq!(output.status.code(), Some(2));
    let text = stderr(&output);
    assert!(
        text.contains("/dev/ttyNOPE9: no such serial port"),
        "{text}"
    );
    assert!(text.contains("ls /dev/ttyACM*"), "{text}");
}

/// A port another program holds, opened exclusively as stewart-run and serial monitors open it.
#[test]
fn a_busy_serial_port_is_a_target_error() {
    let dir = scratch_dir("hil-busy");
    let (_socat, pty, _other) = pty_pair(&dir);
    // Held as another serial program holds it (TIOCEXCL and an exclusive flock).
    let holder = serialport::new(pty.to_string_lossy(), 115_200)
        .open_native()
        .expect("open the pty");
    let target = format!("serial:{}", pty.display());
    let output = run(&[
        "--quiet",
        "--target",
        &target,
        "--out",
        dir.to_str().unwrap(),
        "scenarios/pid_step_heave.yaml",
    ]);
    assert_eq!(output.status.code(), Some(2));
    let error = scenario(&summary(&dir), "pid_step_heave")["error"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(error.contains("the serial port is busy"), "{error}");
    drop(holder);
}

#[test]
fn qemu_without_firmware_says_how_to_build_it() {
    let output = run(&[
        "--target",
        "qemu",
        "--firmware",
        "/nonexistent/fw.elf",
        "scenarios/pid_step_heave.yaml",
    ]);
    assert_eq!(output.status.code(), Some(2));
    let text = stderr(&output);
    if text.contains("not on PATH") {
        return; // No QEMU on this machine: the other message is checked below.
    }
    assert!(
        text.contains("/nonexistent/fw.elf: firmware ELF not found"),
        "{text}"
    );
    assert!(text.contains("bash ci/build-firmware.sh"), "{text}");
}

#[test]
fn qemu_missing_from_path_says_how_to_install_it() {
    let empty = scratch_dir("hil-empty-path");
    let output = stewart_run()
        .args(["--target", "qemu", "scenarios/pid_step_heave.yaml"])
        .current_dir(repo_root())
        .env("PATH", &empty)
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let text = stderr(&output);
    assert!(text.contains("`qemu-system-arm` is not on PATH"), "{text}");
    assert!(text.contains("apt-get install qemu-system-arm"), "{text}");
}

/// Processes whose command line mentions `needle` (QEMUs started with a socket under it).
fn processes_mentioning(needle: &str) -> Vec<u32> {
    std::fs::read_dir("/proc")
        .unwrap()
        .filter_map(|entry| entry.ok()?.file_name().to_str()?.parse::<u32>().ok())
        .filter(|pid| {
            std::fs::read(format!("/proc/{pid}/cmdline"))
                .is_ok_and(|cmdline| String::from_utf8_lossy(&cmdline).contains(needle))
        })
        .collect()
}

/// Waits up to `timeout` for `condition`.
fn eventually(timeout: Duration, mut condition: impl FnMut() -> bool) -> bool {
    let started = Instant::now();
    while started.elapsed() < timeout {
        if condition() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    condition()
}

/// stewart-run on qemu with its temporary directory (QEMU's socket) under `dir`.
fn spawn_qemu_run(dir: &Path, scenarios: &[&Path]) -> KillOnDrop {
    let tmp = dir.join("tmp");
    std::fs::create_dir_all(&tmp).unwrap();
    let mut command = stewart_run();
    command
        .args(["--quiet", "--jobs", "1", "--target", "qemu", "--out"])
        .arg(dir.join("out"))
        .args(scenarios)
        .current_dir(repo_root())
        .env("TMPDIR", &tmp)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    KillOnDrop(command.spawn().unwrap())
}

/// QEMU killed midway (as a firmware crash would end it): the run is an error that says how
/// QEMU ended, its MCAP is readable up to the cut, the next scenario gets a fresh QEMU and
/// passes, and no QEMU is left behind.
#[test]
#[ignore = "boots the QEMU firmware: bash ci/build-firmware.sh, then cargo test --test hil -- --ignored"]
fn qemu_killed_midway_is_an_error_and_the_next_scenario_runs() {
    firmware();
    let dir = scratch_dir("hil-qemu-kill");
    let first = pid_scenario(&dir, "qemu_killed", 30.0);
    let second = pid_scenario(&dir, "qemu_after_kill", 0.2);
    let needle = dir.join("tmp").display().to_string();
    let mut runner = spawn_qemu_run(&dir, &[&first, &second]);
    let mcap = dir.join("out/qemu_killed.mcap");
    // Let it record a few chunks (64 KiB each) first.
    assert!(eventually(Duration::from_secs(60), || {
        std::fs::metadata(&mcap).is_ok_and(|m| m.len() > 200_000)
    }));
    let qemus = processes_mentioning(&needle);
    assert_eq!(qemus.len(), 1, "one QEMU at a time with --jobs 1");
    Command::new("kill")
        .args(["-KILL", &qemus[0].to_string()])
        .status()
        .unwrap();
    let status = runner.0.wait().unwrap();
    assert_eq!(status.code(), Some(2));
    let killed = scenario_of(&dir.join("out"), "qemu_killed");
    assert_eq!(killed["verdict"], "error");
    let error = killed["error"].as_str().unwrap();
    assert!(error.contains("QEMU exited with signal: 9"), "{error}");
    assert!(error.contains("qemu_killed.firmware.defmt"), "{error}");
    // Every sample up to the cut is in the file, the last one where the error says.
    let rows = telemetry_rows(&mcap);
    assert!(rows.len() > 100, "{} samples before the cut", rows.len());
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row["t"], k as f64 * 0.001);
    }
    let kept_s: f64 = error
        .split("recording kept up to t = ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no cut time in: {error}"));
    // The message prints t in its shortest decimal (`seconds`): 0.237 for 237 · 0.001 =
    // 0.23700000000000002, so the last sample is the cut to well below a period.
    let last_t = rows.last().unwrap()["t"];
    assert!(
        (last_t - kept_s).abs() < 1e-9,
        "last sample at {last_t} s, cut at {kept_s} s"
    );
    assert_eq!(
        scenario_of(&dir.join("out"), "qemu_after_kill")["verdict"],
        "pass"
    );
    assert!(
        processes_mentioning(&needle).is_empty(),
        "a QEMU outlived its run"
    );
}

/// stewart-run killed by SIGKILL (no destructors run): its QEMU dies with it (PR_SET_PDEATHSIG).
#[test]
#[ignore = "boots the QEMU firmware: bash ci/build-firmware.sh, then cargo test --test hil -- --ignored"]
fn a_killed_runner_leaves_no_qemu_behind() {
    firmware();
    let dir = scratch_dir("hil-runner-kill");
    let scenario = pid_scenario(&dir, "runner_killed", 30.0);
    let needle = dir.join("tmp").display().to_string();
    let mut runner = spawn_qemu_run(&dir, &[&scenario]);
    assert!(eventually(Duration::from_secs(30), || {
        !processes_mentioning(&needle).is_empty()
    }));
    runner.0.kill().unwrap();
    runner.0.wait().unwrap();
    assert!(
        eventually(Duration::from_secs(5), || processes_mentioning(&needle)
            .is_empty()),
        "QEMU outlived the runner: {:?}",
        processes_mentioning(&needle)
    );
}

/// Real-time pacing on QEMU: a 50 Hz open loop at 1 V takes at least its simulated second of
/// wall time, records when each sample left against its schedule, and applies the newest
/// command: 0 V until the first command arrives, then 1 V. Every sample either has a measured
/// latency or is counted as a miss.
#[test]
#[ignore = "boots the QEMU firmware: bash ci/build-firmware.sh, then cargo test --test hil -- --ignored"]
fn qemu_real_time_pacing_keeps_the_schedule() {
    firmware();
    let dir = scratch_dir("hil-realtime");
    let scenario = write_file(
        &dir,
        "realtime.yaml",
        "name: realtime_open_loop\nduration_s: 1.0\ncontroller: {kind: open_loop, period_s: 0.02, source: constant, voltage_v: 1.0}\n",
    );
    let out = dir.join("out");
    let started = Instant::now();
    let output = run(&[
        "--quiet",
        "--target",
        "qemu",
        "--pacing",
        "realtime",
        "--out",
        out.to_str().unwrap(),
        scenario.to_str().unwrap(),
    ]);
    let wall = started.elapsed();
    assert_eq!(
        output.status.code(),
        Some(0),
        "{}{}",
        stdout(&output),
        stderr(&output)
    );
    assert!(
        wall >= Duration::from_secs(1),
        "real time took only {wall:?}"
    );
    let report = scenario_of(&out, "realtime_open_loop");
    let timing = &report["timing"];
    assert_eq!(timing["pacing"], "realtime");
    assert_eq!(timing["round_trips"], 51);
    let rows = telemetry_rows(&out.join("realtime_open_loop.mcap"));
    assert_eq!(rows.len(), 51);
    let misses = rows.iter().filter(|r| r["timing_latency"].is_nan()).count();
    assert_eq!(timing["misses"].as_u64().unwrap() as usize, misses);
    assert_eq!(rows.last().unwrap()["timing_misses"], misses as f64);
    let mut commanded = false;
    for row in &rows {
        assert!(row["timing_jitter"] >= 0.0 && row["timing_jitter"].is_finite());
        let v = row["voltage_1"];
        if v == 1.0 {
            commanded = true;
        } else {
            assert!(!commanded && v == 0.0, "voltage {v} after a 1 V command");
        }
    }
    assert!(commanded, "no command ever arrived");
    let metadata = run_metadata(&out.join("realtime_open_loop.mcap"));
    assert_eq!(
        metadata["pacing"], "realtime",
        "pacing in the MCAP metadata"
    );
    // The loop thread's scheduling, as summary.json says it.
    assert!(
        matches!(timing["scheduling"].as_str(), Some("fifo-50" | "normal")),
        "{timing}"
    );
    assert_eq!(
        metadata.get("scheduling").map(String::as_str),
        timing["scheduling"].as_str()
    );
}
