//! References are checked before anything runs: a reference beyond the stroke, faster than the
//! legs' no-load speed, or needing more force than the motors give is refused with exit 2 by
//! both the run and `validate`, naming the time, the leg and the limit; `reference_checks: warn`
//! runs it anyway. The times and limits asserted come from closed forms, not from the tool.

mod common;
use common::*;

const PID: &str =
    "controller: {kind: pid, period_s: 0.001, kp: 20000, ki: 200000, kd: 40, anti_windup: clamp}\n";

/// Horizontal offset of every leg between its joints at zero tilt (default layout), m.
fn horizontal_offset_m() -> f64 {
    let (b, p) = ((-10f64).to_radians(), (-50f64).to_radians());
    (0.12 * p.cos() - 0.2 * b.cos()).hypot(0.12 * p.sin() - 0.2 * b.sin())
}

fn scenario(dir: &std::path::Path, name: &str, body: &str) -> String {
    write_file(dir, &format!("{name}.yaml"), &format!("{PID}{body}"))
        .display()
        .to_string()
}

/// Runs the scenario and `validate` on it; both must refuse it with exit 2 and the message.
fn refused(file: &str, out: &std::path::Path, expected: &[&str]) {
    let ran = run(&["--quiet", "--out", out.to_str().unwrap(), file]);
    let validated = run(&["validate", file]);
    for (what, output) in [("run", &ran), ("validate", &validated)] {
        assert_eq!(output.status.code(), Some(2), "{what}: {}", stderr(output));
        for piece in expected {
            assert!(
                stderr(output).contains(piece),
                "{what}: `{piece}` missing from:\n{}",
                stderr(output)
            );
        }
    }
    assert!(
        !out.join("summary.json").exists(),
        "a refused scenario must not run"
    );
}

#[test]
fn a_ramp_past_the_stroke_is_refused_at_the_first_sample_outside() {
    let dir = scratch_dir("refcheck-stroke");
    // z = 0.25 + 0.05·t leaves the stroke when √(z² + d²) = 0.35 m.
    let z_max = (0.35f64.powi(2) - horizontal_offset_m().powi(2)).sqrt();
    let t_first = ((z_max - 0.25) / 0.05 * 1000.0).ceil() / 1000.0;
    let file = scenario(
        &dir,
        "ramp",
        "duration_s: 2.0\nreference:\n  add:\n    - ramp: {axis: z, rate: 0.05, end_s: 2.0}\n",
    );
    refused(
        &file,
        &dir.join("out"),
        &[
            &format!("reference at t = {t_first:.3} s: leg 1 would be"),
            "outside the stroke [230.0, 350.0] mm",
            "inspect --workspace",
            "reference_checks: warn",
        ],
    );
}

/// A 20 kg platform lowered by a minimum-jerk move from z = 0.25 m to 0.19 m in 1 s: the
/// legs pass their no-load speed on the way down while the weight still loads them (gravity
/// drives the descent), so the speed limit is what breaks. (With a light platform, friction
/// and the downward acceleration ask for a pull at that speed, and the torque–speed line's
/// force limit, zero at the no-load speed, breaks a sample earlier.)
const LOWERING: &str = "duration_s: 1.0\nmodel:\n  params: {platform.mass_kg: 20}\nreference:\n  waypoints:\n    points:\n      - {t_s: 0.0, pose: [0, 0, 0.25, 0, 0, 0]}\n      - {t_s: 1.0, pose: [0, 0, 0.19, 0, 0, 0]}\n";

/// The first sample `k·1 ms` where the lowering's leg speed `(z/L)·|ż|` (all legs alike at
/// zero tilt, `L = √(z² + d²)`) passes the no-load speed 12 V · 407 rpm/V / 60 / 5 · 4 mm.
fn lowering_first_too_fast_s() -> f64 {
    let no_load_m_s = 12.0 * 407.0 / 60.0 / 5.0 * 0.004;
    let (d, drop_m, move_s) = (horizontal_offset_m(), 0.06, 1.0);
    (0..1000)
        .map(|k| k as f64 * 1e-3)
        .find(|&t: &f64| {
            let s = t / move_s;
            let blend = s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
            let blend_rate = 30.0 * s * s * (1.0 - s) * (1.0 - s) / move_s;
            let z = 0.25 - drop_m * blend;
            z / z.hypot(d) * drop_m * blend_rate > no_load_m_s
        })
        .expect("the lowering passes the no-load speed")
}

#[test]
fn a_lowering_faster_than_the_no_load_speed_is_refused() {
    let dir = scratch_dir("refcheck-speed");
    let file = scenario(&dir, "lowering", LOWERING);
    let t = lowering_first_too_fast_s();
    refused(
        &file,
        &dir.join("out"),
        &[
            &format!("reference at t = {t:.3} s: leg 1 needs 65."),
            "mm/s, the actuator's no-load speed is 65.1 mm/s (V_supply = 12 V)",
            "slow the reference or raise drive.supply_voltage_v",
        ],
    );
}

#[test]
fn a_supply_too_low_to_hold_the_platform_is_a_force_violation() {
    let dir = scratch_dir("refcheck-force");
    // At 0.1 V the stall force is 1011.7 N · 0.1/12 = 8.4 N, below the 10.4 N hold force.
    let file = scenario(
        &dir,
        "weak",
        "duration_s: 0.1\nmodel:\n  params: {drive.supply_voltage_v: 0.1}\n",
    );
    refused(
        &file,
        &dir.join("out"),
        &[
            "reference at t = 0.000 s: leg 1 needs 10 N of motor force at 0.0 mm/s, the actuator gives -8 to 8 N there (stall 8 N at V_supply = 0.1 V)",
        ],
    );
}

#[test]
fn reference_checks_warn_runs_the_scenario_with_a_warning() {
    let dir = scratch_dir("refcheck-warn");
    let file = scenario(
        &dir,
        "lowering_warn",
        &format!("reference_checks: warn\n{LOWERING}"),
    );
    let out = dir.join("out");
    let output = run(&["--quiet", "--out", out.to_str().unwrap(), &file]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let t = lowering_first_too_fast_s();
    assert!(stderr(&output).contains(&format!("warning: reference at t = {t:.3} s: leg 1 needs")));
    assert!(stderr(&output).contains("running anyway"));
    assert!(out.join("lowering_warn.mcap").exists());
    let validated = run(&["validate", &file]);
    assert_eq!(validated.status.code(), Some(0), "{}", stderr(&validated));
}

#[test]
fn validate_reports_what_a_followable_reference_asks() {
    let dir = scratch_dir("refcheck-ok");
    // 2 mm at 1 Hz: peak ż = 12.6 mm/s, leg speed 0.883 × 12.6 = 11.1 mm/s.
    let file = scenario(
        &dir,
        "gentle",
        "duration_s: 1.0\nreference:\n  add:\n    - sine: {axis: z, amplitude: 0.002, frequency_hz: 1.0}\n",
    );
    let output = run(&["validate", &file]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let text = stdout(&output);
    let speed: f64 = text
        .split("peak leg speed ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no peak leg speed in {text}"));
    let expected = 0.25 / (0.25f64.hypot(horizontal_offset_m())) * std::f64::consts::TAU * 2.0;
    assert!((speed - expected).abs() < 0.1, "{speed} vs {expected} mm/s");
    assert!(text.contains("(no-load 65.1)") && text.contains("(stall 1012)"));
}

#[test]
fn the_peak_motor_force_matches_the_inverse_dynamics_with_exact_derivatives() {
    // A minimum-jerk heave of 20 mm in 1 s: z = 0.25 + Δ·b(s), s = t/T, with exact
    // ż = Δ·b'(s)/T and z̈ = Δ·b''(s)/T². The force the motors need, from the model's inverse
    // dynamics with these exact derivatives, must equal what `validate` reports from its
    // finite differences (printed to the newton).
    let dir = scratch_dir("refcheck-force-peak");
    let file = scenario(
        &dir,
        "heave",
        "duration_s: 1.1\nreference:\n  waypoints:\n    points:\n      - {t_s: 0.0, pose: [0, 0, 0.25, 0, 0, 0]}\n      - {t_s: 1.0, pose: [0, 0, 0.27, 0, 0, 0]}\n",
    );
    let output = run(&["validate", &file]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let text = stdout(&output);
    let printed: f64 = text
        .split("peak motor force ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no peak motor force in {text}"));
    let model = stewart_model::Model::new(&stewart_model::Params::default()).unwrap();
    let (delta, move_s) = (0.02, 1.0);
    let mut peak: f64 = 0.0;
    for k in 0..=1100 {
        let t = k as f64 * 1e-3;
        let s = (t / move_s).min(1.0);
        let b = s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
        let b1 = 30.0 * s * s * (1.0 - s) * (1.0 - s);
        let b2 = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s);
        let pose = [0.0, 0.0, 0.25 + delta * b, 0.0, 0.0, 0.0];
        let rate = [0.0, 0.0, delta * b1 / move_s, 0.0, 0.0, 0.0];
        let accel = [0.0, 0.0, delta * b2 / (move_s * move_s), 0.0, 0.0, 0.0];
        let force = stewart_model::motor_force_needed_n(&model, &pose, &rate, &accel).unwrap();
        peak = force.iter().fold(peak, |m, f| m.max(f.abs()));
    }
    assert!(
        peak > 15.0,
        "the move must ask for more than the hold force: {peak}"
    );
    assert!(
        (printed - peak).abs() <= 0.6,
        "printed {printed} N vs exact {peak} N"
    );
}
