//! Backlash together with screw friction and the driver's current limit, against independent
//! facts: the energy balance with the impacts' Carnot loss and the dry friction's loss booked
//! (the residual is the rigid scheme's own), the dead travel on reversal is still the band's
//! width `b` (the motor overcomes its friction), the current limit still holds exactly (eq. 8's
//! closed form with the motor side's back-EMF), stiction still holds the platform bit for bit,
//! and a leg still breaks away at the statics' voltage `V_hold ± R·F_s/(K_t/K_a)`.
// Index loops over 6-element arrays mirror the formulas.
#![allow(clippy::needless_range_loop)]

mod common;

use common::effects::{
    plant_at_home, reverse_leg_1, screw_friction_on_every_leg, CurrentLimitCheck, STATIC_N,
};
use stewart_model::{
    hold_voltages, ActuatorConstants, Backlash, Driver, Params, Plant, PlantOptions,
};

fn plant(params: &Params, h: f64, width_m: [f64; 6], limit_a: f64) -> Plant {
    let options = PlantOptions {
        screw_friction: screw_friction_on_every_leg(),
        driver: Driver {
            current_limit_a: [limit_a; 6],
            ..Driver::default()
        },
        backlash: Backlash {
            width_m,
            ..Backlash::default()
        },
        ..PlantOptions::default()
    };
    plant_at_home(params, h, options)
}

/// [`reverse_leg_1`] at −1 V with friction on every leg and a current limit `limit_a` (0 for
/// none): its motor crosses the band against its friction before the leg moves, then at 0 V
/// it sticks while the leg side coasts across the band.
fn reverse_leg_1_at(h: f64, width_m: f64, limit_a: f64) -> (Plant, f64) {
    let params = Params {
        gravity_m_s2: 0.0,
        ..Params::default()
    };
    let p = plant(&params, h, [width_m, 0.0, 0.0, 0.0, 0.0, 0.0], limit_a);
    reverse_leg_1(p, h, -1.0, width_m)
}

/// With friction the motor must overcome its Coulomb level to cross the band, and the leg
/// still moves only once the motor has travelled `b`: within an encoder count and the motor's
/// travel in one plant step, as without friction.
#[test]
fn the_dead_travel_is_the_band_width_with_friction() {
    let d = Params::default();
    let encoder_count =
        d.screw.lead_m / (d.drive.gear_ratio * f64::from(d.drive.encoder_counts_per_motor_rev));
    for (h, b, limit_a, counts) in [
        (1e-4, 1e-4, 0.0, 2.0),
        (1e-5, 1e-4, 0.0, 1.0),
        (1e-4, 2e-4, 0.0, 2.0),
        (1e-4, 2e-4, 0.15, 2.0),
    ] {
        let (p, travel) = reverse_leg_1_at(h, b, limit_a);
        assert!(
            (travel - b).abs() <= counts * encoder_count,
            "h {h}, limit {limit_a} A: dead travel {travel} m for b = {b} m"
        );
        assert!(p.energy().dry_friction_loss_j > 0.0);
    }
}

/// The energy balance closes with the impacts' Carnot loss and the dry friction's loss booked
/// on the motor side: the residual with backlash equals the rigid run's (the same friction and
/// limit, the scheme's own residual) to 1e-3 of the impact loss at h = 5 µs (measured 6.6e-4),
/// and the difference is the first-order scheme's: it halves with h (measured 1.3e-3 at
/// 10 µs), while the impact loss stays (7.7e-5 J; leaving it out would miss by all of it).
#[test]
fn the_energy_balance_holds_with_friction_and_the_current_limit() {
    for limit_a in [0.0, 0.15] {
        let deficit = |h: f64| {
            let (backlash, _) = reverse_leg_1_at(h, 1e-4, limit_a);
            let (rigid, _) = reverse_leg_1_at(h, 0.0, limit_a);
            let with = backlash.energy();
            let scheme = rigid.energy().balance_residual_j();
            assert!(with.backlash_impact_loss_j > 1e-5, "{with:?}");
            assert!(
                with.dry_friction_loss_j > 10.0 * with.backlash_impact_loss_j,
                "{with:?}"
            );
            assert!(scheme.abs() < 2e-3 * with.electrical_in_j);
            if limit_a > 0.0 {
                assert!(backlash.state().current_a[0].abs() <= limit_a * (1.0 + 1e-12));
            }
            (
                with.balance_residual_j() - scheme,
                with.backlash_impact_loss_j,
            )
        };
        let (coarse, _) = deficit(1e-5);
        let (fine, impact_j) = deficit(5e-6);
        assert!(
            fine.abs() <= 1e-3 * impact_j,
            "limit {limit_a} A: residual {fine} J beyond the scheme's, impact loss {impact_j} J"
        );
        let order = coarse / fine;
        assert!(
            (1.8..2.2).contains(&order),
            "limit {limit_a} A: the deficit went from {coarse} to {fine} J when h halved"
        );
    }
}

/// All three effects without gravity, full-supply commands that reverse every 50 ms (so that
/// the nuts cross their bands): every plant step's current is eq. 8's closed form for the
/// applied voltage with the back-EMF of the motor side's rate `u⁺`, within `I_max`, and at it
/// where the driver reports limiting; every gap stays in the band. (Under gravity the legs'
/// loads keep every nut on its lower flank at these currents: the motor side's 69 kg
/// decelerates slower than the platform falls.)
#[test]
fn the_current_limit_holds_with_backlash_and_friction() {
    let params = Params {
        gravity_m_s2: 0.0,
        ..Params::default()
    };
    let a = ActuatorConstants::from_params(&params);
    let supply = params.drive.supply_voltage_v;
    let h = 1e-3;
    let limit_a = 0.1 * supply / a.resistance_ohm;
    let b = 2e-4;
    let mut p = plant(&params, h, [b; 6], limit_a);
    let eq8 = CurrentLimitCheck::new(&params, h, limit_a);
    let pattern = [supply, supply, -supply, supply, supply, 0.5 * supply];
    let (mut limiting_steps, mut free_steps, mut crossings) = (0, 0, 0);
    let mut last_flank = p.backlash_gap_m();
    for k in 0..300 {
        let sign = if (k / 50) % 2 == 0 { 1.0 } else { -1.0 };
        let command: [f64; 6] = std::array::from_fn(|i| sign * pattern[i]);
        let before = p.state().clone();
        p.step(&command, h).unwrap();
        let after = p.state().clone();
        let applied = p.applied_voltages_v();
        let motor_rate = p.backlash_motor_rate_m_s();
        let gap = p.backlash_gap_m();
        let limiting = p.current_limiting();
        for i in 0..6 {
            let currents = (before.current_a[i], after.current_a[i]);
            if eq8.assert_step(i, currents, applied[i], motor_rate[i], limiting[i]) {
                limiting_steps += 1;
            }
            assert!(gap[i].abs() <= 0.5 * b);
            if gap[i].abs() < 0.5 * b {
                free_steps += 1;
            } else {
                if gap[i] == -last_flank[i] {
                    crossings += 1;
                }
                last_flank[i] = gap[i];
            }
        }
    }
    assert!(
        limiting_steps > 100 && free_steps > 0 && crossings >= 6,
        "{limiting_steps} limited, {free_steps} free, {crossings} crossings"
    );
}

/// Stiction holds the platform bit for bit with backlash on: at 0 V (the hold force 10.4 N per
/// leg is below F_s) and at the hold voltage, with and without a current limit, every nut stays
/// on its lower flank, the pose and rate do not change, and the friction does not chatter.
#[test]
fn stiction_holds_the_platform_bit_for_bit_with_backlash() {
    let params = Params::default();
    let home = params.home.as_pose();
    let hold = hold_voltages(&params, &home).unwrap();
    for limit_a in [0.0, 0.1] {
        for volts in [[0.0; 6], hold] {
            let mut p = plant(&params, 1e-3, [2e-4; 6], limit_a);
            p.step(&volts, 0.1).unwrap();
            let settled = p.screw_friction_force_n();
            for _ in 0..100 {
                p.step(&volts, 0.01).unwrap();
                assert_eq!(p.state().pose, home);
                assert_eq!(p.state().pose_rate, [0.0; 6]);
                assert_eq!(p.backlash_gap_m(), [-1e-4; 6]);
                assert_eq!(p.backlash_motor_rate_m_s(), [0.0; 6]);
                assert_eq!(p.screw_friction_force_n(), settled);
            }
            assert_eq!(p.energy().dry_friction_loss_j, 0.0);
        }
    }
}

/// Under gravity every nut rests on its lower flank, so one leg breaks away where the rigid
/// leg does: at `V_hold ± R·F_s/(K_t/K_a)` (the others stuck). A millivolt inside, the platform
/// stays exactly at rest for 1 s; a millivolt outside, it moves within 0.1 s.
#[test]
fn breakaway_voltage_equals_the_closed_form_with_backlash() {
    let params = Params::default();
    let a = ActuatorConstants::from_params(&params);
    let home = params.home.as_pose();
    let hold = hold_voltages(&params, &home).unwrap();
    let margin_v = a.resistance_ohm * STATIC_N / a.force_per_current_n_per_a;
    for leg in [0, 3] {
        for direction in [1.0, -1.0] {
            let breakaway_v = hold[leg] + direction * margin_v;
            for (offset_v, should_move) in [(-1e-3, false), (1e-3, true)] {
                let mut volts = hold;
                volts[leg] = breakaway_v + direction * offset_v;
                let mut p = plant(&params, 1e-3, [2e-4; 6], 0.0);
                let periods = if should_move { 10 } else { 100 };
                for _ in 0..periods {
                    p.step(&volts, 0.01).unwrap();
                }
                let moved = p.state().pose != home || p.state().pose_rate != [0.0; 6];
                assert_eq!(
                    moved,
                    should_move,
                    "leg {} at {} V (breakaway {breakaway_v} V)",
                    leg + 1,
                    volts[leg]
                );
            }
        }
    }
}
