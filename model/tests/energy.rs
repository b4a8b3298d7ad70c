//! Conservation laws: lossless free motion conserves mechanical energy; with losses, electrical
//! energy in = Δ(kinetic + potential + magnetic) + copper + friction.
// Index loops over 6-element arrays mirror the matrix formulas.
#![allow(clippy::needless_range_loop)]

use stewart_model::{Integrator, MotorCircuit, Params, Plant, PlantOptions};

fn frictionless() -> Params {
    let mut params = Params::default();
    params
        .set_path("motor.viscous_friction_nm_s_per_rad", 0.0)
        .unwrap();
    params
        .set_path("screw.viscous_friction_nm_s_per_rad", 0.0)
        .unwrap();
    params
}

#[test]
fn lossless_free_motion_conserves_mechanical_energy() {
    // Motors open-circuit (no current path), no friction: only gravity, inertia and the
    // Coriolis terms act. A wrong V·Ẋ or G shows up as energy drift.
    let params = frictionless();
    let options = PlantOptions {
        motor_circuit: MotorCircuit::OpenCircuit,
        ..PlantOptions::default()
    };
    let rate = [0.02, -0.015, 0.05, 0.1, -0.08, 0.15];
    let mut plant = Plant::with_options(
        &params,
        Integrator::Rk4,
        1e-3,
        params.home.as_pose(),
        rate,
        options,
    )
    .unwrap();
    let start = plant.energy();
    let start_mechanical = start.kinetic_j + start.potential_j;
    let mut max_kinetic = start.kinetic_j;
    let mut max_drift = 0.0_f64;
    for _ in 0..100 {
        plant.step(&[5.0; 6], 0.01).unwrap();
        let e = plant.energy();
        assert_eq!(e.magnetic_j, 0.0);
        assert_eq!(e.electrical_in_j, 0.0);
        assert_eq!(e.friction_loss_j, 0.0);
        max_kinetic = max_kinetic.max(e.kinetic_j);
        max_drift = max_drift.max((e.kinetic_j + e.potential_j - start_mechanical).abs());
    }
    // The motion is real: the platform fell and turned, kinetic energy changed.
    let end = plant.energy();
    assert!((end.kinetic_j - start.kinetic_j).abs() > 0.1 * start.kinetic_j);
    assert!(
        max_drift < 1e-6 * max_kinetic,
        "drift {max_drift:e} J against kinetic energy {max_kinetic} J"
    );
}

fn run_with_losses(params: &Params, integrator: Integrator, h: f64) -> stewart_model::EnergyLedger {
    let mut plant = Plant::new(params, integrator, h, params.home.as_pose(), [0.0; 6]).unwrap();
    // A voltage pattern that lifts, tilts and brakes: different per leg and over time.
    for k in 0..40 {
        let phase = k as f64 * 0.3;
        let mut volts = [0.0; 6];
        for (i, v) in volts.iter_mut().enumerate() {
            *v = 0.12 + 1.5 * (phase + i as f64).sin();
        }
        plant.step(&volts, 0.01).unwrap();
    }
    plant.energy()
}

#[test]
fn electrical_energy_in_equals_stored_change_plus_losses() {
    // K_b = K_t (one SI constant; the datasheet's two roundings differ by 0.26 %), so the
    // balance has exactly the five terms of the power balance.
    let mut params = Params::default();
    params
        .set_path(
            "motor.back_emf_constant_v_s_per_rad",
            params.motor.torque_constant_nm_per_a,
        )
        .unwrap();
    let e = run_with_losses(&params, Integrator::Rk4, 2e-5);
    assert_eq!(e.emf_mismatch_j, 0.0);
    let delta_stored = e.kinetic_j + e.potential_j + e.magnetic_j - e.stored_at_start_j;
    let balance = e.electrical_in_j - delta_stored - e.copper_loss_j - e.friction_loss_j;
    let scale = e.electrical_in_j.abs() + e.copper_loss_j;
    assert!(e.copper_loss_j > 0.0 && e.friction_loss_j > 0.0 && delta_stored.abs() > 0.0);
    assert!(
        balance.abs() < 1e-4 * scale,
        "residual {balance:e} J of {scale} J"
    );
}

#[test]
fn the_ledger_closes_with_the_datasheet_constants() {
    // With K_b ≠ K_t the model books the difference; the balance still closes.
    let params = Params::default();
    let e = run_with_losses(&params, Integrator::Rk4, 2e-5);
    assert!(e.emf_mismatch_j != 0.0);
    let scale = e.electrical_in_j.abs() + e.copper_loss_j;
    assert!(
        e.balance_residual_j().abs() < 1e-4 * scale,
        "residual {:e} J of {scale} J",
        e.balance_residual_j()
    );
}

#[test]
fn exponential_and_euler_ledgers_close_to_first_order() {
    // Their quadratures are first order, so the residual is small, not round-off.
    let params = Params::default();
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
