//! The discrete PID against sequences computed by hand from Algorithm 1 and eq. (21)/(22).

use stewart_control::pid::{AntiWindup, DerivativeSource, PidConfig, PidController, PidForm};
use stewart_control::{ControlInput, ControlLaw, Controller, LEG_COUNT};

fn input(measured_m: f32, reference_m: f32) -> ControlInput {
    ControlInput {
        t_s: 0.0,
        measured_leg_m: [measured_m; LEG_COUNT],
        reference_leg_m: [reference_m; LEG_COUNT],
        measured_pose: None,
    }
}

fn assert_close(actual: f32, expected: f64, what: &str) {
    assert!(
        (f64::from(actual) - expected).abs() <= 1e-5 * (1.0 + expected.abs()),
        "{what}: got {actual}, expected {expected}"
    );
}

fn run(config: PidConfig, measured_m: &[f32], reference_m: f32) -> Vec<f32> {
    let mut pid = PidController::new(&config).unwrap();
    measured_m
        .iter()
        .map(|&y| {
            let u = pid.update(&input(y, reference_m));
            assert!(u.iter().all(|&v| v == u[0]), "legs with equal inputs agree");
            u[0]
        })
        .collect()
}

fn unsaturated(kp: f32, ki: f32, kd: f32, period_s: f32, form: PidForm) -> PidConfig {
    PidConfig {
        form,
        output_limit_v: 1000.0,
        ..PidConfig::new(kp, ki, kd, period_s)
    }
}

/// r = 1, y = 0, 0.5, 0.8, 1.1 → e = 1, 0.5, 0.2, −0.1; Kp = 2, Ki = 10, Kd = 0.5, T = 0.1.
const MEASURED: [f32; 4] = [0.0, 0.5, 0.8, 1.1];

#[test]
fn eq21_integrates_the_current_error() {
    // u_k = Kp·e_k + (u_I,k−1 + Ki·T·e_k) + Kd·(e_k − e_k−1)/T, e_−1 = 0, u_I,−1 = 0.
    let expected = [
        2.0 * 1.0 + (0.0 + 1.0 * 1.0) + 0.5 * (1.0 - 0.0) / 0.1, // 2 + 1 + 5 = 8
        2.0 * 0.5 + (1.0 + 1.0 * 0.5) + 0.5 * (0.5 - 1.0) / 0.1, // 1 + 1.5 − 2.5 = 0
        2.0 * 0.2 + (1.5 + 1.0 * 0.2) + 0.5 * (0.2 - 0.5) / 0.1, // 0.4 + 1.7 − 1.5 = 0.6
        2.0 * -0.1 + (1.7 + 1.0 * -0.1) + 0.5 * (-0.1 - 0.2) / 0.1, // −0.2 + 1.6 − 1.5 = −0.1
    ];
    let outputs = run(
        unsaturated(2.0, 10.0, 0.5, 0.1, PidForm::Eq21),
        &MEASURED,
        1.0,
    );
    for (k, (&u, e)) in outputs.iter().zip(expected).enumerate() {
        assert_close(u, e, &format!("eq21 step {k}"));
    }
}

#[test]
fn algorithm1_integrates_the_previous_error() {
    // u_I,k = Ki·T·e_k−1 + u_I,k−1 (Algorithm 1, line 9).
    let expected = [
        2.0 * 1.0 + (0.0 + 1.0 * 0.0) + 0.5 * (1.0 - 0.0) / 0.1, // 2 + 0 + 5 = 7
        2.0 * 0.5 + (0.0 + 1.0 * 1.0) + 0.5 * (0.5 - 1.0) / 0.1, // 1 + 1 − 2.5 = −0.5
        2.0 * 0.2 + (1.0 + 1.0 * 0.5) + 0.5 * (0.2 - 0.5) / 0.1, // 0.4 + 1.5 − 1.5 = 0.4
        2.0 * -0.1 + (1.5 + 1.0 * 0.2) + 0.5 * (-0.1 - 0.2) / 0.1, // −0.2 + 1.7 − 1.5 = 0
    ];
    let outputs = run(
        unsaturated(2.0, 10.0, 0.5, 0.1, PidForm::Algorithm1),
        &MEASURED,
        1.0,
    );
    for (k, (&u, e)) in outputs.iter().zip(expected).enumerate() {
        assert_close(u, e, &format!("algorithm1 step {k}"));
    }
}

/// Pure integral with other gains and a different error on every leg: each leg integrates its own
/// error, the two forms differ by exactly one sample.
#[test]
fn legs_are_independent_and_forms_differ_by_one_sample() {
    let (ki, period_s) = (4.0f32, 0.25f32);
    for form in [PidForm::Eq21, PidForm::Algorithm1] {
        let mut pid = PidController::new(&unsaturated(0.0, ki, 0.0, period_s, form)).unwrap();
        let measured = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5];
        let step = ControlInput {
            t_s: 0.0,
            measured_leg_m: measured,
            reference_leg_m: [0.5; LEG_COUNT],
            measured_pose: None,
        };
        for k in 0..5 {
            let u = pid.update(&step);
            // Eq21: u_k = Ki·T·e·(k+1); Algorithm 1: u_k = Ki·T·e·k (constant error e).
            let samples = match form {
                PidForm::Eq21 => k + 1,
                PidForm::Algorithm1 => k,
            } as f64;
            for leg in 0..LEG_COUNT {
                let error = 0.5 - f64::from(measured[leg]);
                let expected = 4.0 * 0.25 * error * samples;
                assert_close(u[leg], expected, &format!("{form:?} k={k} leg {leg}"));
            }
        }
    }
}

#[test]
fn output_saturates_at_the_supply_voltage() {
    let config = PidConfig::new(1000.0, 0.0, 0.0, 0.01);
    assert_eq!(config.output_limit_v, 12.0);
    assert_eq!(run(config, &[0.0], 1.0), [12.0]);
    assert_eq!(run(config, &[0.0], -1.0), [-12.0]);
    assert_eq!(run(config, &[0.0], 0.001), [1.0]);
}

/// Saturated for 1 s by a large error, then a small error of the other sign: count the samples
/// until the output leaves positive saturation.
fn samples_to_recover(anti_windup: AntiWindup) -> usize {
    let config = PidConfig {
        anti_windup,
        output_limit_v: 1.0,
        ..PidConfig::new(10.0, 100.0, 0.0, 0.01)
    };
    let mut pid = PidController::new(&config).unwrap();
    for _ in 0..100 {
        assert_eq!(
            pid.update(&input(0.0, 1.0))[0],
            1.0,
            "saturated while the error is large"
        );
    }
    (1..=10_000)
        .find(|_| pid.update(&input(0.0, -0.05))[0] < 1.0)
        .expect("recovers eventually")
}

#[test]
fn anti_windup_recovers_from_saturation_faster_than_off() {
    let off = samples_to_recover(AntiWindup::Off);
    let clamp = samples_to_recover(AntiWindup::Clamp);
    let back = samples_to_recover(AntiWindup::BackCalculation { gain: 100.0 });
    // Off: the integral wound up to Ki·T·1·100 = 100 V and unwinds by Ki·T·0.05 = 0.05 V per
    // sample; the output u = −0.5 + u_I drops below 1 V once u_I < 1.5 V: 1970 samples.
    assert!((1969..=1972).contains(&off), "off recovered after {off}");
    // Clamp: the proportional term alone saturated, so the integral never grew: at once.
    assert_eq!(clamp, 1);
    assert_eq!(back, 1);
}

#[test]
fn clamp_is_transparent_while_unsaturated() {
    let base = unsaturated(2.0, 10.0, 0.5, 0.1, PidForm::Eq21);
    let clamped = PidConfig {
        anti_windup: AntiWindup::Clamp,
        ..base
    };
    assert_eq!(run(base, &MEASURED, 1.0), run(clamped, &MEASURED, 1.0));
}

/// Back-calculation with gain·T = 1 sets the integral to u_sat − u_P − u_D after a saturated step.
#[test]
fn back_calculation_tracks_the_saturated_output() {
    let config = PidConfig {
        anti_windup: AntiWindup::BackCalculation { gain: 100.0 },
        output_limit_v: 1.0,
        ..PidConfig::new(10.0, 100.0, 0.0, 0.01)
    };
    let mut pid = PidController::new(&config).unwrap();
    pid.update(&input(0.0, 1.0));
    // u_I = (0 + 100·0.01·1) + 100·0.01·(1 − (10 + 1)) = 1 − 10 = −9.
    assert_close(
        pid.integral_v()[0],
        -9.0,
        "integral after one saturated step",
    );
}

#[test]
fn derivative_filter_step_response_matches_the_discretised_closed_form() {
    let (tau_s, period_s, kd) = (0.05f32, 0.01f32, 2.0f32);
    let config = PidConfig {
        derivative_filter_tau_s: tau_s,
        output_limit_v: 1000.0,
        ..PidConfig::new(0.0, 0.0, kd, period_s)
    };
    let mut pid = PidController::new(&config).unwrap();
    // Unit error step at k = 0 (e_−1 = 0): d_k = a^k/(τ + T), a = τ/(τ + T).
    let (tau, t) = (f64::from(tau_s), f64::from(period_s));
    let a = tau / (tau + t);
    for k in 0..30 {
        let u = pid.update(&input(0.0, 1.0))[0];
        let expected = f64::from(kd) * a.powi(k) / (tau + t);
        assert_close(u, expected, &format!("filtered derivative k={k}"));
    }
}

#[test]
fn unfiltered_derivative_is_the_papers_difference() {
    let config = unsaturated(0.0, 0.0, 2.0, 0.01, PidForm::Eq21);
    // Kd·(e_k − e_k−1)/T with e = 1, 1, 0.5: 200, 0, −100.
    let outputs = run(config, &[0.0, 0.0, 0.5], 1.0);
    for (u, e) in outputs.iter().zip([200.0, 0.0, -100.0]) {
        assert_close(*u, e, "unfiltered derivative");
    }
}

#[test]
fn derivative_on_measurement_ignores_reference_steps() {
    let config = PidConfig {
        derivative: DerivativeSource::Measurement,
        ..unsaturated(0.0, 0.0, 2.0, 0.01, PidForm::Eq21)
    };
    let mut pid = PidController::new(&config).unwrap();
    // Reference steps 0 → 1 while y stays 0: no kick (on error it would be 2·1/0.01 = 200).
    assert_eq!(pid.update(&input(0.0, 0.0))[0], 0.0);
    assert_eq!(pid.update(&input(0.0, 1.0))[0], 0.0);
    // y moves 0 → 0.1 → 0.3: u_D = −Kd·Δy/T = −20, −40.
    assert_close(pid.update(&input(0.1, 1.0))[0], -20.0, "first move");
    assert_close(pid.update(&input(0.3, 1.0))[0], -40.0, "second move");
}

#[test]
fn reset_restores_the_initial_state() {
    let config = unsaturated(2.0, 10.0, 0.5, 0.1, PidForm::Eq21);
    let mut pid = PidController::new(&config).unwrap();
    let first: Vec<f32> = MEASURED
        .iter()
        .map(|&y| pid.update(&input(y, 1.0))[0])
        .collect();
    pid.reset();
    let again: Vec<f32> = MEASURED
        .iter()
        .map(|&y| pid.update(&input(y, 1.0))[0])
        .collect();
    assert_eq!(first, again);
}

#[test]
fn invalid_configurations_name_the_field() {
    let good = PidConfig::new(1.0, 1.0, 1.0, 0.01);
    let cases = [
        (
            PidConfig {
                period_s: 0.0,
                ..good
            },
            "period_s",
        ),
        (
            PidConfig {
                kp: f32::NAN,
                ..good
            },
            "kp",
        ),
        (
            PidConfig {
                ki: f32::INFINITY,
                ..good
            },
            "ki",
        ),
        (
            PidConfig {
                output_limit_v: -1.0,
                ..good
            },
            "output_limit_v",
        ),
        (
            PidConfig {
                derivative_filter_tau_s: -0.1,
                ..good
            },
            "derivative_filter_tau_s",
        ),
        (
            PidConfig {
                anti_windup: AntiWindup::BackCalculation { gain: 101.0 },
                ..good
            },
            "anti_windup.back_calculation.gain",
        ),
    ];
    for (config, field) in cases {
        let error = PidController::new(&config).unwrap_err();
        assert_eq!(error.field, field);
        assert!(error.to_string().contains(field));
    }
    assert!(PidController::new(&good).is_ok());
}
