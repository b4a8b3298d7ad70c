//! Per-leg motor deviations (`Params::leg_motors`): a weak or stiff motor on one leg, checked
//! against closed-form statics and the power balance.
// Index loops over 6-element arrays mirror the per-leg formulas.
#![allow(clippy::needless_range_loop)]

use stewart_model::{hold_voltages, Integrator, ParamError, Params, Plant};

/// Leg 3 (index 2) with its K_t and K_b at `scale` of the datasheet motor.
fn weak_leg_3(scale: f64) -> Params {
    let mut params = Params::default();
    params
        .set_path("leg_motors.torque_constant_scale.3", scale)
        .unwrap();
    params
}

#[test]
fn a_weak_leg_needs_one_over_scale_times_the_hold_current() {
    // Statics do not depend on the motor: JᵀF = G fixes the leg forces, and F = (K_t/K_a)·I,
    // so a motor with K_t·s needs I/s. The nominal hold currents come from the nominal set.
    // The plant starts with zero current, so the platform sags by a few 0.1 µm while the
    // currents rise (L/R ≈ 0.1 ms), as in the nominal hold test, and the back-EMF of what is
    // left of that motion keeps the currents within 1e-5 of the static value (1/s = 1.67).
    let scale = 0.6;
    let nominal = Params::default();
    let home = nominal.home.as_pose();
    let nominal_volts = hold_voltages(&nominal, &home).unwrap();
    let resistance = nominal.motor.resistance_ohm;
    let mut volts = nominal_volts;
    volts[2] /= scale;

    let params = weak_leg_3(scale);
    for integrator in [Integrator::Exponential, Integrator::Rk4, Integrator::Euler] {
        let h = if integrator == Integrator::Exponential {
            1e-3
        } else {
            1e-4
        };
        let mut plant = Plant::new(&params, integrator, h, home, [0.0; 6]).unwrap();
        for _ in 0..200 {
            plant.step(&volts, 0.01).unwrap();
        }
        let state = plant.state();
        for (axis, (x, x0)) in state.pose.iter().zip(home.iter()).enumerate() {
            assert!(
                (x - x0).abs() < 1e-6,
                "{integrator}: pose[{axis}] moved by {:e}",
                x - x0
            );
        }
        for leg in 0..6 {
            let nominal_current = nominal_volts[leg] / resistance;
            let expected = if leg == 2 {
                nominal_current / scale
            } else {
                nominal_current
            };
            let got = state.current_a[leg];
            assert!(
                (got - expected).abs() < 1e-5 * expected.abs(),
                "{integrator}: leg {} holds with {got} A, expected {expected} A",
                leg + 1
            );
        }
    }
    // hold_voltages knows the weak leg, and only that leg changes.
    let weak_volts = hold_voltages(&params, &home).unwrap();
    for leg in 0..6 {
        assert!(
            (weak_volts[leg] - volts[leg]).abs() < 1e-12,
            "leg {}",
            leg + 1
        );
    }
}

#[test]
fn the_nominal_hold_voltage_lets_the_weak_leg_sag() {
    // The other side of the same fact: with the voltages that hold the nominal platform, the
    // weak leg gives too little force and shortens while the others stay nearly put.
    let params = weak_leg_3(0.6);
    let home = params.home.as_pose();
    let volts = hold_voltages(&Params::default(), &home).unwrap();
    let mut plant = Plant::new(&params, Integrator::Exponential, 1e-3, home, [0.0; 6]).unwrap();
    let start = plant.outputs().leg_length_m;
    for _ in 0..100 {
        plant.step(&volts, 0.01).unwrap();
    }
    let end = plant.outputs().leg_length_m;
    let shortening: Vec<f64> = (0..6).map(|i| start[i] - end[i]).collect();
    assert!(shortening[2] > 1e-5, "leg 3 shortened by {}", shortening[2]);
    for (leg, s) in shortening.iter().enumerate() {
        if leg != 2 {
            assert!(s.abs() < shortening[2], "leg {} moved {s} m", leg + 1);
        }
    }
}

/// Voltages that lift, tilt and brake: different per leg and over time.
fn run_with_losses(params: &Params, integrator: Integrator, h: f64) -> stewart_model::EnergyLedger {
    let mut plant = Plant::new(params, integrator, h, params.home.as_pose(), [0.0; 6]).unwrap();
    for k in 0..40 {
        let phase = k as f64 * 0.3;
        let volts: [f64; 6] = std::array::from_fn(|i| 0.12 + 1.5 * (phase + i as f64).sin());
        plant.step(&volts, 0.01).unwrap();
    }
    plant.energy()
}

/// A weak leg 3 and a stiff (extra friction) leg 5.
fn unequal_legs(mut params: Params) -> Params {
    params
        .set_path("leg_motors.torque_constant_scale.3", 0.5)
        .unwrap();
    params
        .set_path("leg_motors.extra_viscous_friction_nm_s_per_rad.5", 2e-5)
        .unwrap();
    params
}

#[test]
fn the_power_balance_closes_with_unequal_legs() {
    // K_b = K_t so the balance has exactly five terms; a friction or K_t the dynamics use but
    // the ledger does not (or the other way round) leaves a residual.
    let mut equal = Params::default();
    equal.motor.back_emf_constant_v_s_per_rad = equal.motor.torque_constant_nm_per_a;
    let unequal = unequal_legs(equal.clone());
    let e = run_with_losses(&unequal, Integrator::Rk4, 2e-5);
    assert_eq!(e.emf_mismatch_j, 0.0);
    let scale = e.electrical_in_j.abs() + e.copper_loss_j;
    assert!(
        e.balance_residual_j().abs() < 1e-4 * scale,
        "rk4: residual {:e} J of {scale} J",
        e.balance_residual_j()
    );
    // The deviations matter: the extra friction on leg 5 shows in the friction loss.
    let reference = run_with_losses(&equal, Integrator::Rk4, 2e-5);
    assert!(
        e.friction_loss_j > 1.05 * reference.friction_loss_j,
        "friction {} J vs {} J with equal legs",
        e.friction_loss_j,
        reference.friction_loss_j
    );
    // The first-order integrators close to first order, with the datasheet constants too.
    for params in [unequal, unequal_legs(Params::default())] {
        for (integrator, h) in [(Integrator::Exponential, 1e-4), (Integrator::Euler, 2e-5)] {
            let e = run_with_losses(&params, integrator, h);
            let scale = e.electrical_in_j.abs() + e.copper_loss_j;
            assert!(
                e.balance_residual_j().abs() < 1e-2 * scale,
                "{integrator}: residual {:e} J of {scale} J",
                e.balance_residual_j()
            );
        }
    }
}

#[test]
fn leg_motor_paths_are_numbered_from_one_and_checked() {
    let mut params = Params::default();
    params
        .set_path("leg_motors.torque_constant_scale.6", 0.7)
        .unwrap();
    assert_eq!(params.leg_motors.torque_constant_scale[5], 0.7);
    for bad in [
        "leg_motors.torque_constant_scale.0",
        "leg_motors.torque_constant_scale.7",
        "leg_motors.torque_constant_scale",
        "leg_motors.torque_constant_scale.x",
    ] {
        assert!(
            matches!(
                Params::default().set_path(bad, 1.0),
                Err(ParamError::UnknownPath { .. })
            ),
            "{bad}"
        );
    }
    params
        .set_path("leg_motors.torque_constant_scale.2", 0.0)
        .unwrap();
    let err = params.validate().unwrap_err();
    assert_eq!(
        err.to_string(),
        "parameter `leg_motors.torque_constant_scale.2` must be a finite number > 0, got 0"
    );
    let mut params = Params::default();
    params
        .set_path("leg_motors.extra_viscous_friction_nm_s_per_rad.4", -1e-6)
        .unwrap();
    assert!(params.validate().unwrap_err().to_string().contains(
        "`leg_motors.extra_viscous_friction_nm_s_per_rad.4` must be a finite number >= 0"
    ));
}

#[test]
fn a_parameter_file_without_leg_motors_is_the_neutral_set() {
    let text = include_str!("../params/default.yaml");
    let start = text.find("leg_motors:").unwrap();
    let end = text.find("gravity_m_s2").unwrap();
    let without = format!("{}{}", &text[..start], &text[end..]);
    assert_eq!(Params::from_yaml_str(&without).unwrap(), Params::default());
}
