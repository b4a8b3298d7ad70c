//! The H-bridge driver (`Driver`): its current limit against eq. 8's closed form recomputed
//! from the recorded applied voltage and against the energy balance, its PWM grid, and
//! bit-identity when it is off or never reached.
// Index loops over 6-element arrays mirror the formulas.
#![allow(clippy::needless_range_loop)]

mod common;

use common::effects::CurrentLimitCheck;
use stewart_model::{
    ActuatorConstants, Driver, Integrator, ModelError, Params, Plant, PlantOptions,
};

const H: f64 = 1e-3;
/// A plant step within `euler`'s and `rk4`'s stability limit.
const H_SMALL: f64 = 1e-4;

fn plant_with(driver: Driver, integrator: Integrator) -> Result<Plant, ModelError> {
    let params = Params::default();
    Plant::with_options(
        &params,
        integrator,
        if integrator == Integrator::Exponential {
            H
        } else {
            H_SMALL
        },
        params.home.as_pose(),
        [0.0; 6],
        PlantOptions {
            driver,
            ..PlantOptions::default()
        },
    )
}

fn limited(limit_a: f64) -> Driver {
    Driver {
        current_limit_a: [limit_a; 6],
        ..Driver::default()
    }
}

/// A heave step at full supply (legs 1–6 alternate ± on two of them so that some legs brake
/// and some drive): every plant step's current stays within I_max, equals it (to 1e-12
/// relative) where the driver reports limiting, and is what eq. 8's closed form gives for the
/// recorded applied voltage, `I⁺ = I_ss + (I − I_ss)e^{−hR/L}`, `I_ss = (V − K_b(2πn/p)L̇⁺)/R`
/// with `L̇⁺ = J(X)·Ẋ⁺`.
#[test]
fn current_never_exceeds_the_limit_and_equals_it_while_limiting() {
    let params = Params::default();
    let a = ActuatorConstants::from_params(&params);
    let supply = params.drive.supply_voltage_v;
    let stall_a = supply / a.resistance_ohm;
    let limit_a = 0.1 * stall_a;
    let mut plant = plant_with(limited(limit_a), Integrator::Exponential).unwrap();
    let model = plant.model().clone();
    let eq8 = CurrentLimitCheck::new(&params, H, limit_a);
    let command = [supply, supply, -supply, supply, supply, 0.5 * supply];
    let (mut limiting_steps, mut free_steps) = (0, 0);
    for _ in 0..300 {
        let before = plant.state().clone();
        plant.step(&command, H).unwrap();
        let after = plant.state().clone();
        let leg_rate_next = model.terms(&before.pose, &after.pose_rate).leg_rate_m_s;
        let applied = plant.applied_voltages_v();
        let limiting = plant.current_limiting();
        for i in 0..6 {
            let currents = (before.current_a[i], after.current_a[i]);
            if eq8.assert_step(i, currents, applied[i], leg_rate_next[i], limiting[i]) {
                limiting_steps += 1;
                assert!(applied[i].abs() < command[i].abs());
            } else {
                free_steps += 1;
                assert_eq!(applied[i], command[i]);
            }
        }
    }
    assert!(
        limiting_steps > 100 && free_steps > 10,
        "{limiting_steps} limited, {free_steps} free"
    );
}

/// The energy balance of a current-limited run closes to first order in the plant step, like
/// the unlimited exponential integrator's (`tests/energy.rs`): the residual is below 1 % of
/// the energy in and falls at least 1.8× when the plant step halves (a limiter whose voltage
/// and current disagreed would leave a residual that does not vanish).
#[test]
fn limited_energy_balance_closes_to_first_order() {
    let params = Params::default();
    let a = ActuatorConstants::from_params(&params);
    let supply = params.drive.supply_voltage_v;
    let limit_a = 0.1 * supply / a.resistance_ohm;
    let command = [supply, supply, -supply, supply, supply, 0.5 * supply];
    let residual = |h: f64| {
        let mut plant = Plant::with_options(
            &params,
            Integrator::Exponential,
            h,
            params.home.as_pose(),
            [0.0; 6],
            PlantOptions {
                driver: limited(limit_a),
                ..PlantOptions::default()
            },
        )
        .unwrap();
        for _ in 0..150 {
            plant.step(&command, 2e-3).unwrap();
        }
        let e = plant.energy();
        (e.balance_residual_j().abs(), e.electrical_in_j.abs())
    };
    let (coarse, scale) = residual(1e-3);
    let (fine, _) = residual(5e-4);
    assert!(coarse < 1e-2 * scale, "residual {coarse} J of {scale} J");
    assert!(
        coarse > 1.8 * fine,
        "residual {coarse} J at h, {fine} J at h/2"
    );
}

/// A limit never reached leaves every state bit-identical to the ideal bridge.
#[test]
fn a_limit_never_reached_is_bit_identical_to_none() {
    let mut ideal = plant_with(Driver::default(), Integrator::Exponential).unwrap();
    let mut high = plant_with(limited(1e6), Integrator::Exponential).unwrap();
    for k in 0..200 {
        let v = 10.0 * (k as f64 * 0.05).sin();
        let volts = [v, -v, 0.5 * v, v, 2.0, -1.0];
        ideal.step(&volts, 4.0 * H).unwrap();
        high.step(&volts, 4.0 * H).unwrap();
        assert_eq!(ideal.state(), high.state());
        assert_eq!(ideal.applied_voltages_v(), high.applied_voltages_v());
        assert_eq!(high.current_limiting(), [false; 6]);
    }
    assert_eq!(ideal.energy(), high.energy());
}

/// PWM of N bits: every applied voltage is a whole number of `V_supply/2^N` steps, the one
/// nearest the command (within half a step), on every integrator.
#[test]
fn applied_voltages_are_on_the_pwm_grid() {
    let supply = Params::default().drive.supply_voltage_v;
    for bits in [4u32, 10] {
        let lsb = supply / f64::from(1u32 << bits);
        let driver = Driver {
            pwm_bits: [bits; 6],
            ..Driver::default()
        };
        for integrator in [Integrator::Exponential, Integrator::Rk4] {
            let mut plant = plant_with(driver, integrator).unwrap();
            for k in 0..100 {
                let v = 0.9 * supply * (k as f64 * 0.37).sin();
                let volts = [v, -v, 0.3 * v, 0.01 * v, v + 0.123, -supply * 2.0];
                plant.step(&volts, H).unwrap();
                for (i, applied) in plant.applied_voltages_v().into_iter().enumerate() {
                    let counts = applied / lsb;
                    assert_eq!(
                        counts,
                        counts.round(),
                        "{bits} bits: {applied} V off the grid"
                    );
                    let wanted = volts[i].clamp(-supply, supply);
                    assert!((applied - wanted).abs() <= 0.5 * lsb * (1.0 + 1e-12));
                }
            }
        }
    }
}

/// The current limit is refused for `euler` and `rk4`, and bad values are refused by leg.
#[test]
fn limit_needs_the_exponential_integrator_and_valid_values() {
    for integrator in [Integrator::Euler, Integrator::Rk4] {
        let e = plant_with(limited(1.0), integrator).unwrap_err();
        assert!(
            matches!(e, ModelError::CurrentLimitNeedsExponential { .. }),
            "{e}"
        );
    }
    let mut bad = limited(1.0);
    bad.current_limit_a[3] = f64::NAN;
    let e = plant_with(bad, Integrator::Exponential).unwrap_err();
    assert!(e.to_string().contains("leg 4"), "{e}");
}
