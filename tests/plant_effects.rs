//! Plant effects from a scenario file (`model.screw_friction`, `model.driver`, `model.backlash`): zero levels give the same
//! telemetry bit for bit as no friction at all; friction changes the run; the effects run
//! together; bad values, bad legs and a wrong integrator are refused with exit 2 at their line.

mod common;
use common::*;
use std::path::Path;

const PID_STEP: &str = "duration_s: 0.3
controller: {kind: pid, period_s: 0.001, kp: 20000, ki: 200000, kd: 40, anti_windup: clamp}
reference:
  add:
    - step: {axis: z, amplitude: 0.01, at_s: 0.05}
";

/// Every `/telemetry` message of a recording, as (log time, bytes).
fn telemetry(path: &Path) -> Vec<(u64, Vec<u8>)> {
    let bytes = std::fs::read(path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/telemetry")
        .map(|m| (m.log_time, m.data.to_vec()))
        .collect()
}

fn run_recorded(name: &str, model: &str) -> (Vec<(u64, Vec<u8>)>, serde_json::Value) {
    let dir = scratch_dir(&format!("effects-{name}"));
    let file = write_file(&dir, "run.yaml", &format!("{model}{PID_STEP}"));
    let out = dir.join("out");
    let output = run(&["-q", "--out", out.to_str().unwrap(), file.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let scenario = summary["scenarios"][0].clone();
    (telemetry(&out.join("run.mcap")), scenario)
}

#[test]
fn zero_screw_friction_is_bit_identical_and_friction_changes_the_run() {
    let (plain, plain_summary) = run_recorded("plain", "");
    assert_eq!(plain.len(), 301);
    let zero = "model:\n  screw_friction: {coulomb_n: 0, static_n: 0, stribeck_velocity_m_s: 0}\n";
    let (zeroed, zeroed_summary) = run_recorded("zero", zero);
    assert!(plain == zeroed, "zero friction changed the telemetry");
    assert_eq!(plain_summary["metrics"], zeroed_summary["metrics"]);
    assert_eq!(plain_summary["bounds"], zeroed_summary["bounds"]);
    let sticky = "model:\n  screw_friction: {legs: [2, 5], coulomb_n: 10, static_n: 40, stribeck_velocity_m_s: 0.0002}\n";
    let (with, with_summary) = run_recorded("sticky", sticky);
    assert_eq!(with.len(), plain.len());
    assert!(with != plain);
    assert_ne!(plain_summary["metrics"], with_summary["metrics"]);
}

/// `rejected` of bad_input.rs, for these cases: both the run and `validate` exit 2, naming
/// `file:line:` and saying what to do.
fn refused(name: &str, model: &str, line: u32, message: &str) {
    let dir = scratch_dir(&format!("effects-bad-{name}"));
    let file = write_file(&dir, "bad.yaml", &format!("{model}{PID_STEP}"));
    let out = dir.join("out");
    for args in [
        vec!["-q", "--out", out.to_str().unwrap(), file.to_str().unwrap()],
        vec!["validate", file.to_str().unwrap()],
    ] {
        let output = run(&args);
        let err = stderr(&output);
        assert_eq!(output.status.code(), Some(2), "{name}: {err}");
        assert!(
            err.contains(&format!("{}:{line}:", file.display())),
            "{name}: {err}"
        );
        assert!(err.contains(message), "{name}: {err}");
        assert!(
            err.contains("help:") && !err.contains("panicked"),
            "{name}: {err}"
        );
    }
    assert!(!out.join("summary.json").exists());
}

#[test]
fn bad_screw_friction_is_refused_at_its_line() {
    refused(
        "friction_static_below_coulomb",
        "model:\n  screw_friction:\n    coulomb_n: 20\n    static_n: 10\n    stribeck_velocity_m_s: 0.001\n",
        4,
        "`static_n` must be finite and ≥ coulomb_n, got 10",
    );
    refused(
        "friction_no_stribeck_velocity",
        "model:\n  screw_friction:\n    coulomb_n: 10\n    static_n: 20\n    stribeck_velocity_m_s: 0\n",
        5,
        "`stribeck_velocity_m_s` must be finite, and > 0 when static_n > coulomb_n",
    );
    refused(
        "friction_leg_seven",
        "model:\n  screw_friction:\n    legs: [1, 7]\n    coulomb_n: 10\n    static_n: 20\n    stribeck_velocity_m_s: 0.001\n",
        3,
        "leg 7 does not exist",
    );
    refused(
        "friction_euler",
        "model:\n  integrator: euler\n  screw_friction: {coulomb_n: 10, static_n: 20, stribeck_velocity_m_s: 0.001}\n",
        2,
        "model.screw_friction needs the exponential integrator, not euler",
    );
    refused(
        "friction_unknown_key",
        "model:\n  screw_friction: {coulomb_n: 10, static_n: 20, stribeck_velocity: 0.001}\n",
        2,
        "unknown field `stribeck_velocity`",
    );
}

/// `model.driver`: a current limit never reached gives the same telemetry bit for bit as no
/// driver; a 0.5 A limit holds every leg's current at exactly 0.5 A at its peak (the
/// summary's `max_abs current.*`) and reports limiting.
#[test]
fn driver_limit_is_exact_and_an_unreached_limit_is_bit_identical() {
    let (plain, plain_summary) = run_recorded("no-driver", "");
    let high = "model:\n  driver: {current_limit_a: 1000000}\n";
    let (unreached, unreached_summary) = run_recorded("unreached", high);
    assert!(
        plain == unreached,
        "an unreached limit changed the telemetry"
    );
    assert_eq!(plain_summary["metrics"], unreached_summary["metrics"]);
    let limited = "model:\n  driver: {current_limit_a: 0.5, pwm_bits: 10}\nbounds:\n  - max_abs: {signal: current.*, value: 1}\n  - max: {signal: driver_limiting.*, value: 1}\n";
    let (with, summary) = run_recorded("limited", limited);
    assert_eq!(with.len(), plain.len());
    let bounds = summary["bounds"].as_array().unwrap();
    let actual = |name: &str| {
        bounds
            .iter()
            .find(|b| b["name"] == name)
            .unwrap_or_else(|| panic!("no bound {name}: {bounds:?}"))["actual"]
            .as_f64()
            .unwrap()
    };
    for leg in 1..=6 {
        let peak = actual(&format!("max_abs current.{leg}"));
        assert!((peak - 0.5).abs() < 1e-12, "leg {leg}: peak {peak} A");
        assert_eq!(actual(&format!("max driver_limiting.{leg}")), 1.0);
    }
}

/// The current limit and screw friction together: the run passes a bound that the current
/// stays within the limit (the model's tests prove the rest).
#[test]
fn driver_limit_runs_with_screw_friction() {
    let both = "model:\n  screw_friction: {coulomb_n: 10, static_n: 20, stribeck_velocity_m_s: 0.001}\n  driver: {current_limit_a: 0.5}\nbounds:\n  - max_abs: {signal: current.*, value: 0.5}\n  - max: {signal: driver_limiting.*, value: 1}\n";
    let (_, summary) = run_recorded("driver-friction", both);
    let bounds = summary["bounds"].as_array().unwrap();
    for leg in 1..=6 {
        let peak = bounds
            .iter()
            .find(|b| b["name"] == format!("max_abs current.{leg}"))
            .unwrap()["actual"]
            .as_f64()
            .unwrap();
        assert!((peak - 0.5).abs() < 1e-12, "leg {leg}: peak {peak} A");
    }
}

#[test]
fn bad_driver_is_refused_at_its_line() {
    refused(
        "driver_pwm_bits_17",
        "model:\n  driver:\n    pwm_bits: 17\n",
        3,
        "model.driver.pwm_bits = 17 is not a whole number of bits from 1 to 16",
    );
    refused(
        "driver_pwm_bits_fraction",
        "model:\n  driver:\n    pwm_bits: 2.5\n",
        3,
        "model.driver.pwm_bits = 2.5 is not a whole number of bits",
    );
    refused(
        "driver_negative_limit",
        "model:\n  driver:\n    current_limit_a: -1\n",
        3,
        "model.driver.current_limit_a = -1 A is not positive",
    );
    refused(
        "driver_rk4",
        "model:\n  integrator: rk4\n  plant_step_s: 0.0001\n  driver: {current_limit_a: 1}\n",
        2,
        "model.driver.current_limit_a needs the exponential integrator, not rk4",
    );
    refused(
        "driver_dead_time_without_frequency",
        "model:\n  driver:\n    dead_time_s: 1.0e-6\n",
        3,
        "model.driver.dead_time_s needs model.driver.pwm_frequency_hz",
    );
    refused(
        "driver_dead_time_too_long",
        "model:\n  driver:\n    dead_time_s: 1.0e-4\n    pwm_frequency_hz: 20000\n",
        4,
        "model.driver.pwm_frequency_hz = 20000 Hz must be positive and below 1/(2·dead_time_s)",
    );
    refused(
        "driver_unknown_key",
        "model:\n  driver: {current_limit: 1}\n",
        2,
        "unknown field `current_limit`",
    );
}

/// `model.backlash`: a zero width gives the same telemetry bit for bit as none; a width
/// changes the run.
#[test]
fn zero_backlash_is_bit_identical_and_backlash_changes_the_run() {
    let (plain, plain_summary) = run_recorded("no-backlash", "");
    let (zero, zero_summary) = run_recorded("zero-backlash", "model:\n  backlash: {width_m: 0}\n");
    assert!(plain == zero, "zero backlash changed the telemetry");
    assert_eq!(plain_summary["metrics"], zero_summary["metrics"]);
    assert_eq!(plain_summary["bounds"], zero_summary["bounds"]);
    let (with, _) = run_recorded(
        "backlash",
        "model:\n  backlash: {legs: [1, 4], width_m: 0.0002}\n",
    );
    assert_eq!(with.len(), plain.len());
    assert!(with != plain);
}

/// Backlash together with screw friction and the current limit (the model's tests prove the
/// physics): the run passes a bound that the current stays within the limit, every leg's
/// current reaches it, and the backlash changes the run against the same friction and limit.
#[test]
fn backlash_runs_with_screw_friction_and_the_current_limit() {
    let effects = "  screw_friction: {coulomb_n: 10, static_n: 20, stribeck_velocity_m_s: 0.001}\n  driver: {current_limit_a: 0.5, pwm_bits: 10}\n";
    let bounds = "bounds:\n  - max_abs: {signal: current.*, value: 0.5}\n";
    let (rigid, _) = run_recorded("friction-driver", &format!("model:\n{effects}{bounds}"));
    let (with, summary) = run_recorded(
        "backlash-friction-driver",
        &format!("model:\n{effects}  backlash: {{width_m: 0.0002}}\n{bounds}"),
    );
    assert_eq!(with.len(), rigid.len());
    assert!(with != rigid, "backlash did not change the run");
    let bounds = summary["bounds"].as_array().unwrap();
    for leg in 1..=6 {
        let bound = bounds
            .iter()
            .find(|b| b["name"] == format!("max_abs current.{leg}"))
            .unwrap();
        let peak = bound["actual"].as_f64().unwrap();
        assert!(bound["pass"].as_bool().unwrap());
        assert!((peak - 0.5).abs() < 1e-12, "leg {leg}: peak {peak} A");
    }
}

#[test]
fn bad_backlash_is_refused_at_its_line() {
    refused(
        "backlash_negative",
        "model:\n  backlash:\n    width_m: -0.001\n",
        3,
        "model.backlash.width_m = -0.001 m is negative",
    );
    refused(
        "backlash_rk4",
        "model:\n  integrator: rk4\n  plant_step_s: 0.0001\n  backlash: {width_m: 0.0001}\n",
        2,
        "model.backlash needs the exponential integrator, not rk4",
    );
    refused(
        "backlash_unknown_key",
        "model:\n  backlash: {width: 0.0001}\n",
        2,
        "unknown field `width`",
    );
}
