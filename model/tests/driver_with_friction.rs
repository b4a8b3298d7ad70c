//! The driver's current limit together with screw friction: the limit still holds exactly
//! (eq. 8's closed form, `|I| ≤ I_max`, `= I_max` while limiting), the friction still sticks
//! and slips by its rules, and a limit below the breakaway current keeps a stuck leg stuck
//! whatever the voltage asks (the closed-form breakaway current `I_hold + F_s/(K_t/K_a)`).
// Index loops over 6-element arrays mirror the formulas.
#![allow(clippy::needless_range_loop)]

mod common;

use common::effects::{plant_at_home, screw_friction_on_every_leg, CurrentLimitCheck, STATIC_N};
use stewart_model::{hold_voltages, ActuatorConstants, Driver, Params, Plant, PlantOptions};

const H: f64 = 1e-3;
fn plant(limit_a: f64) -> Plant {
    let options = PlantOptions {
        screw_friction: screw_friction_on_every_leg(),
        driver: Driver {
            current_limit_a: [limit_a; 6],
            ..Driver::default()
        },
        ..PlantOptions::default()
    };
    plant_at_home(&Params::default(), H, options)
}

/// Full-supply commands on every leg (two of them braking): every plant step's current is
/// eq. 8's closed form for the recorded applied voltage, within `I_max`, and at it where the
/// driver reports limiting; every slipping leg's friction is its Stribeck level at the step's
/// starting rate, against the motion; legs at rest hold within `F_s`.
#[test]
fn the_limit_holds_and_the_friction_sticks_and_slips_by_its_rules() {
    let params = Params::default();
    let a = ActuatorConstants::from_params(&params);
    let supply = params.drive.supply_voltage_v;
    let limit_a = 0.1 * supply / a.resistance_ohm;
    let mut plant = plant(limit_a);
    let model = plant.model().clone();
    let levels = screw_friction_on_every_leg();
    let eq8 = CurrentLimitCheck::new(&params, H, limit_a);
    let command = [supply, supply, -supply, supply, supply, 0.5 * supply];
    let (mut limiting_steps, mut slipping_steps) = (0, 0);
    for _ in 0..300 {
        let before = plant.state().clone();
        let rate_before = plant.outputs().leg_rate_m_s;
        plant.step(&command, H).unwrap();
        let after = plant.state().clone();
        let leg_rate_next = model.terms(&before.pose, &after.pose_rate).leg_rate_m_s;
        let applied = plant.applied_voltages_v();
        let limiting = plant.current_limiting();
        let lambda = plant.screw_friction_force_n();
        for i in 0..6 {
            let currents = (before.current_a[i], after.current_a[i]);
            if eq8.assert_step(i, currents, applied[i], leg_rate_next[i], limiting[i]) {
                limiting_steps += 1;
            }
            let level = levels.level_n(i, rate_before[i]);
            assert!(lambda[i].abs() <= level * (1.0 + 1e-12));
            if leg_rate_next[i].abs() > 1e-9 {
                slipping_steps += 1;
                assert!((lambda[i].abs() - level).abs() < 1e-9 * level, "leg {i}");
                assert!(
                    lambda[i] * leg_rate_next[i] < 0.0,
                    "leg {i}: friction with the motion"
                );
            }
        }
    }
    assert!(
        limiting_steps > 100 && slipping_steps > 1000,
        "{limiting_steps} limited, {slipping_steps} slipping"
    );
}

/// From rest, leg 1 commanded at the full supply (the others at their hold voltages): with the
/// limit 0.1 % below the breakaway current `I_hold + F_s/(K_t/K_a)` the platform stays exactly
/// at rest for 0.5 s while leg 1's current sits at the limit; 0.1 % above it, the leg slips.
#[test]
fn a_limit_below_the_breakaway_current_keeps_the_leg_stuck() {
    let params = Params::default();
    let a = ActuatorConstants::from_params(&params);
    let home = params.home.as_pose();
    let hold = hold_voltages(&params, &home).unwrap();
    let breakaway_a = hold[0] / a.resistance_ohm + STATIC_N / a.force_per_current_n_per_a;
    for (scale, should_move) in [(1.0 - 1e-3, false), (1.0 + 1e-3, true)] {
        let limit_a = breakaway_a * scale;
        let mut p = plant(limit_a);
        let mut volts = hold;
        volts[0] = params.drive.supply_voltage_v;
        for _ in 0..500 {
            p.step(&volts, H).unwrap();
        }
        let moved = p.state().pose != home;
        assert_eq!(
            moved, should_move,
            "limit {limit_a} A, breakaway {breakaway_a} A"
        );
        if !should_move {
            assert_eq!(p.state().pose_rate, [0.0; 6]);
            assert!((p.state().current_a[0] - limit_a).abs() < 1e-12 * limit_a);
            assert!(p.current_limiting()[0]);
        }
    }
}

/// Dead time: with every leg held by stiction (at rest, no back-EMF), each leg's current
/// settles at `(V − sign(I)·2·t_d·f_pwm·V_supply)/R`, the closed form, and the applied voltage
/// is that voltage; 1 µs at 20 kHz on the 12 V supply is 0.48 V. A command within the loss
/// applies 0 V.
#[test]
fn dead_time_reduces_the_voltage_by_its_closed_form() {
    let params = Params::default();
    let a = ActuatorConstants::from_params(&params);
    let supply = params.drive.supply_voltage_v;
    let home = params.home.as_pose();
    let (dead_time_s, frequency_hz) = (1e-6, 20e3);
    let options = PlantOptions {
        screw_friction: screw_friction_on_every_leg(),
        driver: Driver {
            dead_time_s: [dead_time_s; 6],
            pwm_frequency_hz: [frequency_hz; 6],
            ..Driver::default()
        },
        ..PlantOptions::default()
    };
    let mut p = plant_at_home(&params, H, options);
    let hold = hold_voltages(&params, &home).unwrap();
    let loss_v = 2.0 * dead_time_s * frequency_hz * supply;
    assert!((loss_v - 0.48).abs() < 1e-12);
    // The first period starts at I = 0 (no loss): the hold voltages. Then commands that the
    // dead time brings back within the friction band (±0.24 V around the hold voltage with
    // F_s = 20 N), so the legs stay stuck.
    p.step(&hold, H).unwrap();
    let offset_v = [0.2, -0.05, 0.1, 0.0, 0.15, 0.05];
    let mut command: [f64; 6] = std::array::from_fn(|i| hold[i] + loss_v + offset_v[i]);
    // Leg 5 within the dead zone (|V| ≤ the loss): 0 V, its current decays to zero (the hold
    // force it loses, 10.4 N, is within F_s).
    command[4] = 0.3;
    for _ in 0..50 {
        p.step(&command, H).unwrap();
    }
    assert_eq!(p.state().pose_rate, [0.0; 6], "the legs must stay stuck");
    for i in 0..6 {
        let applied = if i == 4 { 0.0 } else { command[i] - loss_v };
        assert!(
            (p.applied_voltages_v()[i] - applied).abs() < 1e-15,
            "leg {i}"
        );
        let steady_a = applied / a.resistance_ohm;
        assert!(
            (p.state().current_a[i] - steady_a).abs() < 1e-12,
            "leg {i}: {} A, closed form {steady_a} A",
            p.state().current_a[i]
        );
    }
}
