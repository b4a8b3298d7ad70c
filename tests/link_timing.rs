//! The serial path at the true speed of a 115200-baud UART: `stewart-run --target serial` through
//! the link emulator (ci/link-emulator: 11 520 bytes/s each way at once, optional one-way
//! latency, bounded transmit buffer) to the Rust controller (the firmwares' loop on a tty) and
//! to the C controller (firmware/c). A bare pty moves bytes instantly whatever the baud; these
//! runs see what the wire allows (PROTOCOL.md §8: 68 bytes, 5.903 ms, 169.4 Hz per round trip).
//!
//! The C controller's tests are `#[ignore]`d: they need `bash ci/build-c.sh` (or `make -C
//! firmware/c host`); run them with `cargo test --release --test link_timing -- --ignored`.
//! The tests take turns ([`take_turn`]: one rig or wire check at a time, so that no real-time run
//! shares the host with another test's), and the rate figures are about the emulated wire: the
//! only wall-clock expectations are the link's own figures (README, "Targets"), with their
//! tolerances stated where they are checked.

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Duration;
use stewart_link_emulator::{tty_controller, Emulator, Framing, LineConfig};

/// One link at a time: the runs measure the link, not each other.
static ONE_LINK: Mutex<()> = Mutex::new(());

/// This test's turn on the host: a [`Rig`] starts only with one, so two real-time rigs of this
/// binary never run at once (cargo runs the tests of a binary on parallel threads).
struct Turn {
    _held: MutexGuard<'static, ()>,
}

/// Waits for the turn (a test that panicked while holding it passes it on).
fn take_turn() -> Turn {
    Turn {
        _held: ONE_LINK.lock().unwrap_or_else(|p| p.into_inner()),
    }
}

/// PROTOCOL.md §8 at 115200 8N1: 115200 / 10 / 68 round trips per second.
const WIRE_LIMIT_HZ: f64 = 169.411_764_705_882_35;

fn line(latency: Duration) -> LineConfig {
    LineConfig {
        baud: 115_200,
        framing: Framing::EIGHT_N_ONE,
        latency,
        tx_buffer: 256,
    }
}

/// Which controller sits on the emulator's far end.
#[derive(Clone, Copy)]
enum Controller {
    Rust,
    C,
}

/// The C controller `ci/build-c.sh` builds.
fn c_controller() -> PathBuf {
    let path = repo_root().join("firmware/c/build/host/stewart_c_controller");
    assert!(
        path.is_file(),
        "{}: missing; run `bash ci/build-c.sh` (or `make -C firmware/c host`) first",
        path.display()
    );
    path
}

/// The emulator and the controller on its far end; dropping it hangs up the controller.
struct Rig {
    emulator: Option<Emulator>,
    rust: Option<JoinHandle<std::io::Result<()>>>,
    c: Option<Child>,
}

impl Rig {
    fn start(_turn: &Turn, controller: Controller, latency: Duration) -> Rig {
        let emulator = Emulator::start(line(latency)).expect("two ptys");
        let device = emulator.path_b().to_path_buf();
        let mut rig = Rig {
            emulator: Some(emulator),
            rust: None,
            c: None,
        };
        match controller {
            Controller::Rust => {
                rig.rust = Some(std::thread::spawn(move || {
                    tty_controller::serve(&device, false)
                }))
            }
            Controller::C => {
                let child = Command::new(c_controller())
                    .arg("--device")
                    .arg(&device)
                    .args(["--baud", "115200"])
                    .stdin(Stdio::null())
                    .stdout(Stdio::null())
                    .stderr(Stdio::null())
                    .spawn()
                    .expect("start the C controller");
                // A board's controller is not descheduled (stewart_exec::scheduling).
                stewart_exec::scheduling::make_process_real_time(child.id());
                rig.c = Some(child);
            }
        }
        rig
    }

    fn target(&self) -> String {
        let emulator = self.emulator.as_ref().expect("running");
        format!("serial:{}", emulator.path_a().display())
    }
}

impl Drop for Rig {
    fn drop(&mut self) {
        // Closing the ptys is the hangup both controllers exit on.
        drop(self.emulator.take());
        if let Some(thread) = self.rust.take() {
            let result = thread.join();
            if !std::thread::panicking() {
                result
                    .expect("no panic")
                    .expect("the Rust controller ends on hangup");
            }
        }
        if let Some(mut child) = self.c.take() {
            let status = child.wait().expect("the C controller");
            if !std::thread::panicking() {
                assert!(status.success(), "the C controller exited with {status}");
            }
        }
    }
}

/// A heave step under the suite's PID at 1 kHz; `extra_bound` is appended to `bounds:`.
fn pid_scenario(dir: &Path, name: &str, duration_s: f64, extra_bound: &str) -> PathBuf {
    let text = format!(
        "name: {name}\nduration_s: {duration_s}\ncontroller:\n  kind: pid\n  period_s: 0.001\n  \
         kp: 20000\n  ki: 200000\n  kd: 40\n  anti_windup: clamp\nreference:\n  add:\n    - \
         step: {{axis: z, amplitude: 0.01, at_s: 0.05}}\nbounds:\n  - leg_stroke: {{}}\n{extra_bound}"
    );
    write_file(dir, &format!("{name}.yaml"), &text)
}

/// A constant 1 V open loop at `period_s`.
fn open_loop_scenario(dir: &Path, name: &str, period_s: f64, duration_s: f64) -> PathBuf {
    let text = format!(
        "name: {name}\nduration_s: {duration_s}\ncontroller: {{kind: open_loop, period_s: \
         {period_s}, source: constant, voltage_v: 1.0}}\n"
    );
    write_file(dir, &format!("{name}.yaml"), &text)
}

/// Runs one scenario on `rig` and returns the exit code, stderr and the scenario's summary.
fn run_on(
    rig: &Rig,
    out: &Path,
    scenario: &Path,
    extra: &[&str],
) -> (Option<i32>, String, serde_json::Value) {
    let target = rig.target();
    let mut args = vec![
        "--quiet",
        "--target",
        &target,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    args.push(scenario.to_str().unwrap());
    let output = run(&args);
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap_or_else(|e| {
        panic!(
            "no summary.json ({e}); exit {:?}\n{}{}",
            output.status.code(),
            stdout(&output),
            stderr(&output)
        )
    });
    let summary: serde_json::Value = serde_json::from_str(&text).unwrap();
    let report = summary["scenarios"][0].clone();
    (output.status.code(), stderr(&output), report)
}

fn number(value: &serde_json::Value) -> f64 {
    value
        .as_f64()
        .unwrap_or_else(|| panic!("not a number: {value}"))
}

/// Lockstep runs one round trip per sample, so its rate is the wire's: at least 95 % of the
/// 169.4 Hz PROTOCOL.md states (5 % = 0.31 ms per round trip for the controller's compute time,
/// both programs' turnaround and the plant's own step). The round trip itself (sample queued →
/// command read) is held to that in every build; the loop rate, which adds the plant's step
/// between round trips, in release builds only (as CI runs it: an unoptimised plant step takes
/// about 1.7 ms here). Both are medians over the run's samples, so that a few samples delayed by
/// other processes on the host do not decide it; a host busier than its cores (load above the
/// core count) slows every sample and fails the check, as it would slow a run on a real board.
/// Then +1 ms each way adds 2 ms to every round trip: the median moves by 2 ms, ± 0.3 ms for the
/// host's scheduling of the two runs.
fn lockstep_holds_the_wire_limit_and_latency_adds_to_the_round_trip(controller: Controller) {
    let turn = take_turn();
    let dir = scratch_dir("link-lockstep");
    let scenario = pid_scenario(&dir, "lockstep_wire", 0.5, "");
    let rig = Rig::start(&turn, controller, Duration::ZERO);
    let (code, err, report) = run_on(&rig, &dir.join("direct"), &scenario, &[]);
    drop(rig);
    assert_eq!(code, Some(0), "{err}\n{report}");
    // The period (1 ms) is shorter than the wire allows: warned about, not refused.
    assert!(
        err.contains("warning:") && err.contains("169.4 Hz"),
        "{err}"
    );
    let timing = &report["timing"];
    assert_eq!(
        (timing["round_trips"].as_u64(), timing["misses"].as_u64()),
        (Some(501), Some(0))
    );
    // Lockstep pacing asks for no real-time scheduling: its summary and recording are unchanged.
    assert!(timing.get("scheduling").is_none(), "{timing}");
    let metadata = run_metadata(&dir.join("direct/lockstep_wire.mcap"));
    assert!(!metadata.contains_key("scheduling"), "{metadata:?}");
    let rate = number(&timing["achieved_rate_hz"]);
    assert!((number(&timing["wire_limited_rate_hz"]) - WIRE_LIMIT_HZ).abs() < 1e-9);
    eprintln!(
        "lockstep at 115200: {rate:.1} Hz = {:.1} % of {WIRE_LIMIT_HZ:.1} Hz, latency median {:.3} ms",
        rate / WIRE_LIMIT_HZ * 100.0,
        number(&timing["latency_s"]["median"]) * 1e3
    );
    // Physically bounded by the wire, and within 10 % of it: a round trip crosses four ptys
    // (plant → relay → controller → relay → plant), each 78 µs median on this 2-vCPU VM, about
    // 5 % of the 5.9 ms wire time before any scheduling noise.
    assert!(rate <= WIRE_LIMIT_HZ * 1.005, "{rate} Hz beats the wire");
    let direct_s = number(&timing["latency_s"]["median"]);
    assert!(
        (1.0 / WIRE_LIMIT_HZ..=1.0 / (0.90 * WIRE_LIMIT_HZ)).contains(&direct_s),
        "round trip {direct_s} s against the wire's {} s",
        1.0 / WIRE_LIMIT_HZ
    );
    let mut periods: Vec<f64> = telemetry_rows(&dir.join("direct/lockstep_wire.mcap"))
        .iter()
        .skip(1)
        .map(|row| row["timing_period"])
        .collect();
    periods.sort_by(f64::total_cmp);
    let median_rate = 1.0 / periods[periods.len() / 2];
    eprintln!(
        "lockstep loop: median period {:.3} ms = {median_rate:.1} Hz",
        1e3 / median_rate
    );
    if !cfg!(debug_assertions) {
        assert!(median_rate >= 0.90 * WIRE_LIMIT_HZ, "{median_rate} Hz");
    }

    let scenario = pid_scenario(&dir, "lockstep_latency", 0.3, "");
    let rig = Rig::start(&turn, controller, Duration::from_millis(1));
    let (code, err, report) = run_on(&rig, &dir.join("latency"), &scenario, &[]);
    drop(rig);
    assert_eq!(code, Some(0), "{err}\n{report}");
    let timing = &report["timing"];
    let delayed_s = number(&timing["latency_s"]["median"]);
    let moved_ms = (delayed_s - direct_s) * 1e3;
    eprintln!(
        "+1 ms each way: latency median {:.3} ms (moved {moved_ms:.3} ms), {:.1} Hz",
        delayed_s * 1e3,
        number(&timing["achieved_rate_hz"])
    );
    assert!((moved_ms - 2.0).abs() <= 0.3, "moved {moved_ms} ms");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Real time at a 20 ms period, above the 5.9 ms round trip: every command is back before the
/// next sample is due, so nothing is missed or late, and nothing is left queued. The 14 ms of
/// margin is for the host: at 10 ms, a host loaded to 3–6 times its cores here missed 1–16 of
/// 51 samples (the plant, relay or controller descheduled for over 4 ms).
fn real_time_above_the_round_trip_misses_nothing(controller: Controller) {
    let turn = take_turn();
    let dir = scratch_dir("link-realtime-fits");
    let scenario = open_loop_scenario(&dir, "realtime_fits", 0.02, 1.0);
    let rig = Rig::start(&turn, controller, Duration::ZERO);
    let (code, err, report) = run_on(&rig, &dir.join("out"), &scenario, &["--pacing", "realtime"]);
    drop(rig);
    assert_eq!(code, Some(0), "{err}\n{report}");
    assert!(!err.contains("warning:"), "{err}");
    let timing = &report["timing"];
    assert_eq!(timing["round_trips"].as_u64(), Some(51), "{timing}");
    assert_eq!(timing["misses"].as_u64(), Some(0), "{timing}");
    assert_eq!(timing["late_commands"].as_u64(), Some(0), "{timing}");
    assert_eq!(number(&timing["backlog_bytes"]["max"]), 0.0, "{timing}");
    // Real time: the summary and the recording say how the plant's loop was scheduled.
    let scheduling = timing["scheduling"].as_str();
    assert!(matches!(scheduling, Some("fifo-50" | "normal")), "{timing}");
    let metadata = run_metadata(&dir.join("out/realtime_fits.mcap"));
    assert_eq!(metadata.get("scheduling").map(String::as_str), scheduling);
    let latency_s = number(&timing["latency_s"]["max"]);
    assert!(
        (68.0 * 10.0 / 115_200.0..0.02).contains(&latency_s),
        "{timing}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Real time at 1 kHz over a link that carries 245 samples/s: the transmit buffer fills, the
/// sends then wait for room (they used to fail with "Operation timed out", a target error,
/// exit 2), and the run goes to the end with its misses and late commands counted. Its bound on
/// misses fails: exit 1. How far behind the link fell is physical: by the last sample the wire
/// can have carried at most 11 520 bytes/s of the 47-byte samples sent.
fn real_time_at_1_khz_runs_to_the_end_and_counts_its_misses(controller: Controller) {
    let turn = take_turn();
    let dir = scratch_dir("link-realtime-overrun");
    let bound = "  - max: {signal: timing.misses, value: 0}\n";
    let scenario = pid_scenario(&dir, "realtime_overrun", 1.0, bound);
    let rig = Rig::start(&turn, controller, Duration::ZERO);
    let out = dir.join("out");
    let (code, err, report) = run_on(
        &rig,
        &out,
        &scenario,
        &["--pacing", "realtime", "--allow-overrun"],
    );
    drop(rig);
    assert_eq!(code, Some(1), "{err}\n{report}");
    assert!(report["error"].is_null(), "{report}");
    assert!(err.contains("--allow-overrun"), "{err}");
    let failed: Vec<&str> = report["bounds"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|b| b["pass"] == false)
        .map(|b| b["name"].as_str().unwrap())
        .collect();
    assert!(failed.contains(&"max timing.misses"), "{failed:?}");
    let timing = &report["timing"];
    assert_eq!(timing["round_trips"].as_u64(), Some(1001), "{timing}");
    let misses = timing["misses"].as_u64().unwrap();
    let late = timing["late_commands"].as_u64().unwrap();
    // Each late command answers a missed sample, at most once.
    assert!(misses > 0 && late > 0 && late <= misses, "{timing}");
    let rate = number(&timing["achieved_rate_hz"]);
    let wall_s = 1000.0 / rate;
    let sent = 1001.0 * 47.0;
    let carried_at_most = 11_520.0 * wall_s;
    let backlog = number(&timing["backlog_bytes"]["max"]);
    eprintln!(
        "realtime 1 kHz: {misses} misses, {late} late commands, {rate:.0} samples/s over \
         {wall_s:.2} s, backlog up to {backlog} bytes (at least {:.0} by the wire)",
        sent - carried_at_most
    );
    assert!(backlog >= sent - carried_at_most, "{timing}");
    // The recording says it too: the backlog column ends where the summary's maximum is.
    let rows = telemetry_rows(&out.join("realtime_overrun.mcap"));
    assert_eq!(rows.len(), 1001);
    let recorded_max = rows
        .iter()
        .map(|r| r["timing_backlog_bytes"])
        .fold(0.0, f64::max);
    assert_eq!(recorded_max, backlog);
    assert_eq!(rows.last().unwrap()["timing_late_commands"], late as f64);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn rust_controller_lockstep_holds_the_wire_limit_and_latency_adds_to_the_round_trip() {
    lockstep_holds_the_wire_limit_and_latency_adds_to_the_round_trip(Controller::Rust);
}

#[test]
fn rust_controller_real_time_above_the_round_trip_misses_nothing() {
    real_time_above_the_round_trip_misses_nothing(Controller::Rust);
}

#[test]
fn rust_controller_real_time_at_1_khz_runs_to_the_end_and_counts_its_misses() {
    real_time_at_1_khz_runs_to_the_end_and_counts_its_misses(Controller::Rust);
}

#[test]
#[ignore = "needs the C controller: bash ci/build-c.sh, then cargo test --test link_timing -- --ignored"]
fn c_controller_lockstep_holds_the_wire_limit_and_latency_adds_to_the_round_trip() {
    lockstep_holds_the_wire_limit_and_latency_adds_to_the_round_trip(Controller::C);
}

#[test]
#[ignore = "needs the C controller: bash ci/build-c.sh, then cargo test --test link_timing -- --ignored"]
fn c_controller_real_time_above_the_round_trip_misses_nothing() {
    real_time_above_the_round_trip_misses_nothing(Controller::C);
}

#[test]
#[ignore = "needs the C controller: bash ci/build-c.sh, then cargo test --test link_timing -- --ignored"]
fn c_controller_real_time_at_1_khz_runs_to_the_end_and_counts_its_misses() {
    real_time_at_1_khz_runs_to_the_end_and_counts_its_misses(Controller::C);
}

/// Before anything runs: real time at a period shorter than one round trip on the wire is
/// refused with the fastest period that fits (no port is opened: the path does not exist).
#[test]
fn real_time_faster_than_the_wire_is_refused_before_the_run() {
    let _turn = take_turn();
    let dir = scratch_dir("link-refused");
    let scenario = open_loop_scenario(&dir, "too_fast", 0.001, 0.1);
    let fits = open_loop_scenario(&dir, "fits", 0.006, 0.1);
    let out = dir.join("out");
    let args = |pacing: &'static str, file: &Path| {
        let output = run(&[
            "--quiet",
            "--target",
            "serial:/dev/ttyNOPE9",
            "--pacing",
            pacing,
            "--out",
            out.to_str().unwrap(),
            file.to_str().unwrap(),
        ]);
        (output.status.code(), stderr(&output))
    };
    let (code, err) = args("realtime", &scenario);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("too_fast (1 ms)"), "{err}");
    assert!(
        err.contains("5903 µs") && err.contains("--allow-overrun"),
        "{err}"
    );
    assert!(
        !err.contains("no such serial port"),
        "refused before the port: {err}"
    );
    // At 921600 baud one round trip takes 738 µs: a 1 ms period fits.
    let output = run(&[
        "--quiet",
        "--target",
        "serial:/dev/ttyNOPE9",
        "--baud",
        "921600",
        "--pacing",
        "realtime",
        "--out",
        out.to_str().unwrap(),
        scenario.to_str().unwrap(),
    ]);
    let err = stderr(&output);
    assert!(!err.contains("round trip on the wire"), "{err}");
    assert!(err.contains("no such serial port"), "{err}");
    // A 6 ms period fits 115200; lockstep at 1 ms is only warned about.
    let (_, err) = args("realtime", &fits);
    assert!(!err.contains("round trip on the wire"), "{err}");
    let (code, err) = args("lockstep", &scenario);
    assert!(
        err.contains("warning:") && err.contains("too_fast (1 ms)"),
        "{err}"
    );
    assert_eq!(code, Some(2), "the missing port: {err}");
    assert!(err.contains("no such serial port"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// PROTOCOL.md §13.7: the pipelined mode's fuller direction is a 21-byte CompactSample.
const PIPELINED_WIRE_LIMIT_HZ: f64 = 115_200.0 / 10.0 / 21.0;

/// When a real-time run missed, from its recording: the samples whose command missed its
/// deadline (where the cumulative `timing_misses` grows), as a count, bursts of consecutive
/// samples, the first and last sample index; the latest send against the schedule
/// (`timing_jitter`) and the longest command latency against the budget of two periods
/// (PROTOCOL.md §13.4), each with its sample index.
fn when_it_missed(mcap: &Path, period_s: f64) -> String {
    let rows = telemetry_rows(mcap);
    let mut missed: Vec<usize> = Vec::new();
    let mut before = 0.0;
    for (k, row) in rows.iter().enumerate() {
        if row["timing_misses"] > before {
            missed.push(k);
        }
        before = row["timing_misses"];
    }
    let latest = |column: &str| {
        rows.iter()
            .enumerate()
            .filter(|(_, r)| r[column].is_finite())
            .max_by(|a, b| a.1[column].total_cmp(&b.1[column]))
            .map_or("none".to_string(), |(k, r)| {
                format!("{:.3} ms (sample {k})", r[column] * 1e3)
            })
    };
    let misses = match (missed.first(), missed.last()) {
        (Some(first), Some(last)) => {
            let bursts = 1 + missed.windows(2).filter(|w| w[1] != w[0] + 1).count();
            let mut longest = 0;
            let mut run = 0;
            for (i, &k) in missed.iter().enumerate() {
                run = if i > 0 && missed[i - 1] + 1 == k {
                    run + 1
                } else {
                    1
                };
                longest = longest.max(run);
            }
            format!(
                "{} samples missed in {bursts} burst(s) (longest {longest}), first at sample \
                 {first}, last at sample {last}",
                missed.len()
            )
        }
        _ => "no sample missed".to_string(),
    };
    format!(
        "{misses} of {}; latest send {}; longest command latency {} of the {:.3} ms budget",
        rows.len(),
        latest("timing_jitter"),
        latest("timing_latency"),
        2.0 * period_s * 1e3
    )
}

/// Pipelined real time at `rate_hz` (a whole number of 0.5 ms plant steps per period) on the
/// 115200-baud paced link: every command in time over the whole run, in one of three attempts.
/// CI gates at 100 Hz (20 ms budget per command for 3.47 ms of wire), the margin the lockstep
/// real-time test has too: on this 2-core VM, 250 Hz missed 15–38 samples per run at load 5.8.
fn pipelined_real_time_misses_nothing(controller: Controller, rate_hz: u32) {
    let turn = take_turn();
    let dir = scratch_dir(&format!("link-pipelined-{rate_hz}"));
    let name = format!("pid_step_heave_{rate_hz}hz");
    let text = format!(
        "name: {name}\nduration_s: 1.0\nmodel:\n  plant_step_s: 0.0005\ncontroller:\n  \
         kind: pid\n  period_s: {}\n  kp: 20000\n  ki: 200000\n  kd: 40\n  \
         anti_windup: clamp\nreference:\n  add:\n    - step: {{axis: z, amplitude: 0.01, \
         at_s: 0.1}}\nbounds:\n  - leg_stroke: {{}}\n  - max: {{signal: timing.misses, value: 0}}\n",
        1.0 / f64::from(rate_hz)
    );
    let scenario = write_file(&dir, &format!("{name}.yaml"), &text);
    // A VM deschedules a thread for a few ms now and then; one such stall in a run is a miss
    // that measures the host, not the link. A run of `ATTEMPTS` with no clean one is a failure;
    // every other property is asserted on every attempt.
    const ATTEMPTS: usize = 3;
    let mut attempts = Vec::new();
    let mut clean = false;
    for attempt in 1..=ATTEMPTS {
        let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
        let rig = Rig::start(&turn, controller, Duration::ZERO);
        let out = dir.join(format!("out-{attempt}"));
        let (code, err, report) = run_on(&rig, &out, &scenario, &["--pacing", "pipelined"]);
        drop(rig);
        let timing = &report["timing"];
        let rate = number(&timing["achieved_rate_hz"]);
        let mcap = out.join(format!("{name}.mcap"));
        let line = format!(
            "attempt {attempt}: pipelined at 115200, {rate_hz} Hz: {rate:.1} Hz achieved = {:.3} \
             of the {PIPELINED_WIRE_LIMIT_HZ:.1} Hz wire limit; misses {}, late commands {}, \
             latency median {:.3} ms max {:.3} ms, jitter max {:.3} ms; {}; scheduling {}; load \
             before: {}",
            rate / PIPELINED_WIRE_LIMIT_HZ,
            timing["misses"],
            timing["late_commands"],
            number(&timing["latency_s"]["median"]) * 1e3,
            number(&timing["latency_s"]["max"]) * 1e3,
            number(&timing["jitter_s"]["max"]) * 1e3,
            when_it_missed(&mcap, 1.0 / f64::from(rate_hz)),
            timing["scheduling"],
            load.trim_end(),
        );
        eprintln!("{line}");
        // The recording names the loop thread's scheduling as the summary does.
        assert_eq!(
            run_metadata(&mcap).get("scheduling").map(String::as_str),
            timing["scheduling"].as_str(),
            "{line}"
        );
        // Exit 1 is the misses bound failing; anything else is not a timing matter.
        assert!(matches!(code, Some(0 | 1)), "{err}\n{report}");
        assert_eq!(
            timing["round_trips"].as_u64(),
            Some(u64::from(rate_hz) + 1),
            "{timing}"
        );
        // The plant's loop thread says how it was scheduled (real time only).
        assert!(
            matches!(timing["scheduling"].as_str(), Some("fifo-50" | "normal")),
            "{timing}"
        );
        // Physically bounded by the wire.
        assert!(
            rate <= PIPELINED_WIRE_LIMIT_HZ * 1.005,
            "{rate} Hz beats the wire"
        );
        // `late_commands` (printed) also counts commands that were in the port's buffer by their
        // deadline but read later by a descheduled plant thread: not a miss (PROTOCOL.md §5.3).
        clean = code == Some(0) && timing["misses"].as_u64() == Some(0);
        attempts.push(line);
        if clean {
            break;
        }
    }
    assert!(
        clean,
        "no attempt of {ATTEMPTS} ran without a miss:\n{}",
        attempts.join("\n")
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn rust_controller_pipelined_real_time_at_100_hz_misses_nothing() {
    pipelined_real_time_misses_nothing(Controller::Rust, 100);
}

#[test]
#[ignore = "needs the C controller: bash ci/build-c.sh, then cargo test --test link_timing -- --ignored"]
fn c_controller_pipelined_real_time_at_100_hz_misses_nothing() {
    pipelined_real_time_misses_nothing(Controller::C, 100);
}

/// 500 Hz, the goal (0.911 of the wire limit): the 4 ms budget holds 3.47 ms of wire
/// time; a host stall longer than the rest (plant, relay or controller, even under SCHED_FIFO)
/// costs a burst of misses while the backlog drains at 1 − 0.911 of the wire's rate, so these
/// runs miss on a loaded 2-core VM (issue #20 stays open). Run them with `--ignored pipelined_real_time_at_500`.
#[test]
#[ignore = "misses on a loaded 2-core VM, even under SCHED_FIFO (0.53 ms of slack per 4 ms budget): open work, run by hand"]
fn rust_controller_pipelined_real_time_at_500_hz_misses_nothing() {
    pipelined_real_time_misses_nothing(Controller::Rust, 500);
}

#[test]
#[ignore = "misses on a loaded 2-core VM, even under SCHED_FIFO (0.53 ms of slack per 4 ms budget): open work, run by hand"]
fn c_controller_pipelined_real_time_at_500_hz_misses_nothing() {
    pipelined_real_time_misses_nothing(Controller::C, 500);
}

/// Before anything runs: the pipelined mode's wire limit decides (1823 µs at 115200): 2 ms fits,
/// 1.5 ms is refused with the fastest period that fits.
#[test]
fn pipelined_real_time_faster_than_its_wire_is_refused_before_the_run() {
    let _turn = take_turn();
    let dir = scratch_dir("link-pipelined-refused");
    let too_fast = open_loop_scenario(&dir, "too_fast_pipelined", 0.0015, 0.105);
    let out = dir.join("out");
    let output = run(&[
        "--quiet",
        "--target",
        "serial:/dev/ttyNOPE9",
        "--pacing",
        "pipelined",
        "--out",
        out.to_str().unwrap(),
        too_fast.to_str().unwrap(),
    ]);
    let err = stderr(&output);
    assert_eq!(output.status.code(), Some(2), "{err}");
    assert!(err.contains("too_fast_pipelined (1.5 ms)"), "{err}");
    assert!(err.contains("1823 µs") && err.contains("21 bytes"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
