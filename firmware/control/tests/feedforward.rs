//! Feed-forward terms against hand-computed values (paper eqs. 8–14) and against the plant
//! model's statics (`stewart-model`'s hold voltages).

#![allow(clippy::needless_range_loop)]

use stewart_control::actuator::ActuatorModel;
use stewart_control::computed_torque::{ComputedTorqueConfig, ComputedTorqueController};
use stewart_control::kinematics::{legs_and_jacobian, Geometry};
use stewart_control::leg_pid_ff::LegPidFfConfig;
use stewart_control::open_loop::LegValues;
use stewart_control::pid::PidConfig;
use stewart_control::reference_rate::ReferenceRate;
use stewart_control::{AnyController, ControlInput, Controller, ControllerConfig};
use stewart_model::{hold_voltages, Params};

fn close(actual: f32, expected: f64, relative: f64, what: &str) {
    let error = (f64::from(actual) - expected).abs();
    assert!(
        error <= relative * expected.abs().max(1e-12),
        "{what}: {actual} vs {expected} (relative error {:.2e})",
        error / expected.abs()
    );
}

fn input(t_s: f32, measured_leg_m: [f32; 6], reference_leg_m: [f32; 6]) -> ControlInput {
    ControlInput {
        t_s,
        measured_leg_m,
        reference_leg_m,
        measured_pose: None,
    }
}

#[test]
fn actuator_defaults_are_the_models_and_reflect_as_eq_12_says() {
    let ours = ActuatorModel::default();
    let p = Params::default();
    let pairs = [
        (ours.resistance_ohm, p.motor.resistance_ohm),
        (
            ours.torque_constant_nm_per_a,
            p.motor.torque_constant_nm_per_a,
        ),
        (
            ours.back_emf_constant_v_s_per_rad,
            p.motor.back_emf_constant_v_s_per_rad,
        ),
        (ours.gear_ratio, p.drive.gear_ratio),
        (ours.screw_lead_m, p.screw.lead_m),
        (ours.rotor_inertia_kg_m2, p.motor.rotor_inertia_kg_m2),
        (ours.screw_inertia_kg_m2, p.screw.inertia_kg_m2),
        (
            ours.motor_viscous_friction_nm_s_per_rad,
            p.motor.viscous_friction_nm_s_per_rad,
        ),
        (
            ours.screw_viscous_friction_nm_s_per_rad,
            p.screw.viscous_friction_nm_s_per_rad,
        ),
    ];
    for (index, (ours, model)) in pairs.into_iter().enumerate() {
        close(ours, model, 1e-7, &format!("actuator field {index}"));
    }
    // By hand with the datasheet numbers: 2πn/p = 2π·5/0.004 = 7853.98 rad/m.
    close(ours.motor_rad_per_leg_m(), 7_853.981_634, 1e-6, "2πn/p");
    close(
        ours.back_emf_v_s_per_m(),
        0.023_462_645 * 7_853.981_634,
        1e-6,
        "K_b·2πn/p",
    );
    // (2π/p)² = 2.4674e6; J_s + n²J_m = 2.4e-6 + 25·1.03e-6 = 2.815e-5 kg·m².
    close(
        ours.reflected_mass_kg(),
        2.467_401_1e6 * 2.815e-5,
        1e-6,
        "M_a/K_a",
    );
    // b_s + n²b_m = 1e-5 + 25e-6 = 3.5e-5 N·m·s/rad.
    close(
        ours.reflected_damping_n_s_per_m(),
        2.467_401_1e6 * 3.5e-5,
        1e-6,
        "N_a/K_a",
    );
    close(
        ours.force_per_current_n_per_a(),
        0.0234 * 7_853.981_634,
        1e-6,
        "K_t/K_a",
    );
    // Eq. 12 for F = 10 N, L̇ = 0.02 m/s, L̈ = 0.5 m/s², then eq. 8 without L·İ.
    let current = (10.0 + 69.457_34 * 0.5 + 86.359 * 0.02) / 183.783_17;
    close(ours.current_for_a(10.0, 0.02, 0.5), current, 1e-5, "I");
    close(
        ours.voltage_for_v(current as f32, 0.02),
        2.18 * current + 184.276 * 0.02,
        1e-5,
        "V",
    );
}

#[test]
fn leg_pid_ff_adds_back_emf_times_the_reference_rate_and_the_hold_term() {
    let config = LegPidFfConfig {
        hold_v: LegValues([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]),
        ..LegPidFfConfig::from_pid(&PidConfig::new(0.0, 0.0, 0.0, 0.001))
    };
    let mut controller = AnyController::new(&ControllerConfig::LegPidFf(config)).unwrap();
    let r0 = [0.28f32; 6];
    // First sample: no history, only the hold term.
    let v0 = controller.update(&input(0.0, r0, r0));
    for leg in 0..6 {
        close(v0[leg], [0.1, 0.2, 0.3, 0.4, 0.5, 0.6][leg], 1e-6, "hold");
    }
    // Leg i moves by (i+1)·10 µm in 1 ms: ṙ = (i+1)·0.01 m/s.
    let r1: [f32; 6] = std::array::from_fn(|i| 0.28 + (i as f32 + 1.0) * 1e-5);
    let v1 = controller.update(&input(0.001, r1, r1));
    for leg in 0..6 {
        let rate = f64::from(r1[leg] - r0[leg]) / 0.001;
        let expected = 184.276 * rate + [0.1, 0.2, 0.3, 0.4, 0.5, 0.6][leg];
        close(v1[leg], expected, 1e-4, "back-EMF feed-forward");
    }
}

#[test]
fn the_rate_filter_follows_a_ramp_with_a_lag_of_two_over_omega() {
    let period_s = 0.001;
    let cutoff_hz = 20.0;
    let mut filter = ReferenceRate::new(period_s, cutoff_hz);
    let slope = 0.05;
    // First step from rest, by hand: a = ω²·Δ, v = T·a.
    filter.update(&[0.0; 6]);
    let omega = 2.0 * std::f64::consts::PI * f64::from(cutoff_hz);
    let (rate, acceleration) = filter.update(&[slope * period_s; 6]);
    close(
        acceleration[0],
        omega * omega * 0.05 * 0.001,
        1e-5,
        "first acceleration",
    );
    close(
        rate[0],
        0.001 * omega * omega * 0.05 * 0.001,
        1e-5,
        "first rate",
    );
    let mut last = (rate, acceleration);
    for k in 2..2000 {
        last = filter.update(&[slope * (k as f32) * period_s; 6]);
    }
    close(last.0[0], f64::from(slope), 1e-3, "steady rate");
    assert!(last.1[0].abs() < 1e-3, "steady acceleration {}", last.1[0]);
}

/// At rest the computed-torque feed-forward is the static hold voltage: by hand at home (all
/// legs alike by symmetry, `F = m·g/(6·n_z)`), and against the plant model's hold voltages (which
/// include the legs' own weight) at home and tilted.
#[test]
fn computed_torque_at_rest_is_the_hold_voltage() {
    let config = ComputedTorqueConfig::from_pid(&PidConfig::new(0.0, 0.0, 0.0, 0.001));
    let geometry = Geometry::default();
    let params = Params::default();
    for pose in [
        [0.0, 0.0, 0.25, 0.0, 0.0, 0.0],
        [0.01, -0.01, 0.27, 0.05, -0.03, 0.08],
    ] {
        let pose_f32 = pose.map(|v| v as f32);
        let (legs, _) = legs_and_jacobian(&geometry, &pose_f32);
        let mut controller = AnyController::new(&ControllerConfig::ComputedTorque(config)).unwrap();
        let mut voltages = [0.0; 6];
        for k in 0..3 {
            voltages = controller.update(&input(k as f32 * 0.001, legs.length_m, legs.length_m));
        }
        let model = hold_voltages(&params, &pose).unwrap();
        for leg in 0..6 {
            close(
                voltages[leg],
                model[leg],
                0.03,
                "hold voltage vs stewart-model",
            );
        }
        if pose[3] == 0.0 {
            let n_z = 0.25 / f64::from(legs.length_m[0]);
            let force = 5.6 * 9.80665 / (6.0 * n_z);
            let expected = 2.18 * force / (0.0234 * 7_853.981_634);
            for leg in 0..6 {
                close(voltages[leg], expected, 1e-4, "hold voltage by hand");
            }
        }
    }
}

/// The dynamic terms: a pure heave acceleration `a` needs `F = m(a + g)/(6 n_z)` per leg, then
/// eq. 12 adds the reflected mass and damping.
#[test]
fn computed_torque_inverse_dynamics_by_hand() {
    let config = ComputedTorqueConfig::from_pid(&PidConfig::new(0.0, 0.0, 0.0, 0.001));
    let (legs, jacobian) =
        legs_and_jacobian(&Geometry::default(), &[0.0, 0.0, 0.25, 0.0, 0.0, 0.0]);
    let n_z = f64::from(legs.unit[0][2]);
    let heave_acceleration = 2.0;
    let leg_rate = heave_acceleration as f32 * 0.01;
    let leg_acceleration = n_z as f32 * heave_acceleration as f32;
    let feedforward = ComputedTorqueController::inverse_dynamics(
        &config,
        &jacobian,
        &[leg_rate; 6],
        &[leg_acceleration; 6],
        &[0.0, 0.0, heave_acceleration as f32, 0.0, 0.0, 0.0],
    )
    .unwrap();
    let force = 5.6 * (heave_acceleration + 9.80665) / (6.0 * n_z);
    let current = (force + 69.457_34 * f64::from(leg_acceleration) + 86.359 * f64::from(leg_rate))
        / 183.783_17;
    let voltage = 2.18 * current + 184.276 * f64::from(leg_rate);
    for leg in 0..6 {
        close(feedforward.force_n[leg], force, 1e-4, "F");
        close(feedforward.current_a[leg], current, 1e-4, "I_ff");
        close(feedforward.voltage_v[leg], voltage, 1e-4, "V_ff");
    }
    // A roll acceleration needs a torque I_xx·φ̈ and no net vertical force.
    let roll = ComputedTorqueController::inverse_dynamics(
        &ComputedTorqueConfig {
            payload_mass_kg: 0.0,
            ..config
        },
        &jacobian,
        &[0.0; 6],
        &[0.0; 6],
        &[0.0, 0.0, 0.0, 3.0, 0.0, 0.0],
    )
    .unwrap();
    let vertical: f32 = (0..6)
        .map(|leg| roll.force_n[leg] * legs.unit[leg][2])
        .sum();
    let torque_x: f32 = (0..6)
        .map(|leg| {
            let arm = legs.arm_m[leg];
            let n = legs.unit[leg];
            (arm[1] * n[2] - arm[2] * n[1]) * roll.force_n[leg]
        })
        .sum();
    assert!(vertical.abs() < 1e-4, "net vertical force {vertical}");
    close(torque_x, 0.0225 * 3.0, 1e-4, "roll torque");
}
