//! `Plant::set_params` mid-run: a payload changes the static equilibrium exactly as the
//! closed-form statics say, the energy ledger stays balanced across the change, and the
//! geometry cannot change under a running state.

use stewart_model::{hold_voltages, Integrator, ModelError, Params, Plant};

const PERIOD_S: f64 = 1e-3;

fn plant_at_home(params: &Params) -> Plant {
    let home = params.home.as_pose();
    Plant::new(params, Integrator::Exponential, 0.25e-3, home, [0.0; 6]).unwrap()
}

/// Heave change after holding `voltages_v` for `duration_s`.
fn heave_drift_m(plant: &mut Plant, voltages_v: &[f64; 6], duration_s: f64) -> f64 {
    let z0 = plant.state().pose[2];
    for _ in 0..(duration_s / PERIOD_S).round() as usize {
        plant.step(voltages_v, PERIOD_S).unwrap();
    }
    plant.state().pose[2] - z0
}

#[test]
fn a_payload_moves_the_hold_equilibrium_to_the_heavier_statics() {
    let params = Params::default();
    let mut heavier = params.clone();
    heavier.platform.mass_kg += 1.0;
    let home = params.home.as_pose();
    let light_hold = hold_voltages(&params, &home).unwrap();
    let heavy_hold = hold_voltages(&heavier, &home).unwrap();
    assert!(heavy_hold[0] > light_hold[0]);

    // Before the change the light hold voltage keeps the platform still.
    let mut plant = plant_at_home(&params);
    let still = heave_drift_m(&mut plant, &light_hold, 0.2).abs();
    // After the payload the same voltage lets it sink …
    plant.set_params(&heavier).unwrap();
    let sink = heave_drift_m(&mut plant, &light_hold, 0.2);
    assert!(
        sink < -20.0 * still.max(1e-9),
        "sink {sink} m vs still {still} m"
    );
    // … while the heavier statics hold a fresh heavier plant just as still as before.
    let mut fresh = plant_at_home(&params);
    fresh.set_params(&heavier).unwrap();
    let held = heave_drift_m(&mut fresh, &heavy_hold, 0.2).abs();
    assert!(held < sink.abs() / 20.0, "held {held} m, sink {sink} m");
}

#[test]
fn the_energy_ledger_balances_across_a_payload_change() {
    let params = Params::default();
    let mut heavier = params.clone();
    heavier.platform.mass_kg += 0.5;
    let mut plant = plant_at_home(&params);
    heave_drift_m(&mut plant, &[1.0; 6], 0.05);
    plant.set_params(&heavier).unwrap();
    heave_drift_m(&mut plant, &[1.0; 6], 0.05);
    let ledger = plant.energy();
    let scale = ledger.electrical_in_j.abs().max(1e-6);
    // Without booking the payload's potential energy Δm·g·z the ledger would be off by it.
    let payload_potential_j = 0.5 * params.gravity_m_s2 * plant.state().pose[2];
    assert!(ledger.balance_residual_j().abs() < payload_potential_j / 100.0);
    // Left over: the integrator's own error over 0.1 s (as without any change).
    assert!(
        ledger.balance_residual_j().abs() < 1e-2 * scale,
        "residual {} J of {} J in",
        ledger.balance_residual_j(),
        ledger.electrical_in_j
    );
}

#[test]
fn the_geometry_cannot_change_mid_run() {
    let params = Params::default();
    let mut wider = params.clone();
    wider.geometry.base_radius_m *= 1.1;
    let mut plant = plant_at_home(&params);
    assert!(matches!(
        plant.set_params(&wider),
        Err(ModelError::GeometryChangedMidRun)
    ));
    // An invalid set is refused and the plant keeps running on the old one.
    let mut broken = params.clone();
    broken.motor.resistance_ohm = -1.0;
    assert!(plant.set_params(&broken).is_err());
    assert_eq!(plant.params(), &params);
}
