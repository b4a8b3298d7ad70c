//! Screw–nut dry friction with stiction (`ScrewFriction`), against independent facts: the
//! breakaway voltage of the statics, the quasi-static slip speed of the Stribeck force balance,
//! the energy balance, and bit-identity when the levels are zero.
// Index loops over 6-element arrays mirror the formulas.
#![allow(clippy::needless_range_loop)]

mod common;

use common::effects::{
    plant_at_home, screw_friction_on_every_leg, COULOMB_N, STATIC_N, STRIBECK_M_S,
};
use stewart_model::{
    hold_voltages, ActuatorConstants, Integrator, ModelError, Params, Plant, PlantOptions,
    ScrewFriction,
};

const H: f64 = 1e-3;

fn plant_with(friction: ScrewFriction, h: f64) -> Plant {
    let options = PlantOptions {
        screw_friction: friction,
        ..PlantOptions::default()
    };
    plant_at_home(&Params::default(), h, options)
}

/// `R·F/(K_t/K_a)`: the steady voltage whose stall current pushes a leg with force F.
fn volts_for_force(force_n: f64) -> f64 {
    let a = ActuatorConstants::from_params(&Params::default());
    a.resistance_ohm * force_n / a.force_per_current_n_per_a
}

fn moved(plant: &Plant) -> bool {
    let home = Params::default().home.as_pose();
    plant.state().pose != home || plant.state().pose_rate != [0.0; 6]
}

/// Stiction holds the platform exactly (bit for bit) at rest with no voltage at all (the hold
/// force 10.4 N per leg is below F_s), and with the hold voltage; the friction force is the
/// statics' `J⁻ᵀG − (K_t/K_a)I` and does not chatter (the same bits every period).
#[test]
fn stiction_holds_the_platform_exactly_without_chattering() {
    let hold = hold_voltages(&Params::default(), &Params::default().home.as_pose()).unwrap();
    let hold_force_n = hold[0] / volts_for_force(1.0);
    for volts in [[0.0; 6], hold] {
        let mut plant = plant_with(screw_friction_on_every_leg(), H);
        plant.step(&volts, 0.1).unwrap();
        let settled = plant.screw_friction_force_n();
        for _ in 0..100 {
            plant.step(&volts, 0.01).unwrap();
            assert!(!moved(&plant));
            assert_eq!(plant.screw_friction_force_n(), settled);
        }
        let expected = hold_force_n - volts[0] / volts_for_force(1.0);
        for f in settled {
            assert!(
                (f - expected).abs() < 1e-9,
                "friction {f} N, statics {expected} N"
            );
        }
        assert_eq!(plant.energy().dry_friction_loss_j, 0.0);
    }
}

/// Held again after moving, the friction force is the statics of the new pose, not of the old
/// one: stuck at home (the statics solved there), pushed up past breakaway, then left at 0 V to
/// slide down until it sticks at another pose, where each leg's friction force is that pose's
/// `J⁻ᵀG` (its hold voltage's force) to 1e-9 N.
#[test]
fn stuck_again_elsewhere_the_friction_holds_the_new_poses_statics() {
    let params = Params::default();
    let mut plant = plant_with(screw_friction_on_every_leg(), H);
    plant.step(&[0.0; 6], 0.1).unwrap();
    assert!(!moved(&plant));
    let hold = hold_voltages(&params, &params.home.as_pose()).unwrap();
    let push = hold.map(|v| v + volts_for_force(STATIC_N + 5.0));
    plant.step(&push, 0.3).unwrap();
    let mut stuck_periods = 0;
    for _ in 0..2000 {
        plant.step(&[0.0; 6], H).unwrap();
        stuck_periods = if plant.state().pose_rate == [0.0; 6] {
            stuck_periods + 1
        } else {
            0
        };
        if stuck_periods == 20 {
            break;
        }
    }
    assert_eq!(stuck_periods, 20, "the platform did not stick again");
    let pose = plant.state().pose;
    let home = params.home.as_pose();
    assert!(
        (pose[2] - home[2]).abs() > 1e-4,
        "it did not move: {pose:?}"
    );
    let hold_there = hold_voltages(&params, &pose).unwrap();
    for (f, v) in plant.screw_friction_force_n().iter().zip(hold_there) {
        let statics = v / volts_for_force(1.0);
        assert!(
            (f - statics).abs() < 1e-9,
            "friction {f} N, statics there {statics} N"
        );
    }
}

/// One leg's breakaway voltage (the other legs stuck) is `V_hold + R·F_s/(K_t/K_a)` upwards
/// and `V_hold − R·F_s/(K_t/K_a)` downwards: a millivolt inside, the platform stays exactly at
/// rest for 1 s; a millivolt outside, it moves within 0.1 s.
#[test]
fn breakaway_voltage_equals_the_closed_form() {
    let hold = hold_voltages(&Params::default(), &Params::default().home.as_pose()).unwrap();
    let margin_v = volts_for_force(STATIC_N);
    for leg in [0, 3] {
        for direction in [1.0, -1.0] {
            let breakaway_v = hold[leg] + direction * margin_v;
            for (offset_v, should_move) in [(-1e-3, false), (1e-3, true)] {
                let mut volts = hold;
                volts[leg] = breakaway_v + direction * offset_v;
                let mut plant = plant_with(screw_friction_on_every_leg(), H);
                let periods = if should_move { 10 } else { 100 };
                for _ in 0..periods {
                    plant.step(&volts, 0.01).unwrap();
                }
                assert_eq!(
                    moved(&plant),
                    should_move,
                    "leg {} at {} V (breakaway {breakaway_v} V)",
                    leg + 1,
                    volts[leg]
                );
                if should_move {
                    // Only that leg slips; the others stay stuck: `J·Ẋ⁺ = 0` with the step's
                    // J, so at the new pose their rate is J's change times Ẋ⁺ (~5e-14 m/s).
                    let rates = plant.outputs().leg_rate_m_s;
                    for (i, r) in rates.iter().enumerate() {
                        if i == leg {
                            assert!(r * direction > 1e-6, "leg {} slips at {r} m/s", i + 1);
                        } else {
                            assert!(r.abs() < 1e-12, "leg {} moves at {r} m/s", i + 1);
                        }
                    }
                }
            }
        }
    }
}

/// The steady slip speed `v` of every leg under `volts` at home: the force balance
/// `(K_t/K_a)(V − K_b'v)/R = F_hold + F_c + (F_s − F_c)e^{−(v/v_s)²} + (N_a/K_a)v`, by bisection.
fn quasi_static_slip_speed(volts: f64, hold_force_n: f64) -> f64 {
    let a = ActuatorConstants::from_params(&Params::default());
    let excess = |v: f64| {
        a.force_per_current_n_per_a * (volts - a.back_emf_v_s_per_m * v) / a.resistance_ohm
            - hold_force_n
            - COULOMB_N
            - (STATIC_N - COULOMB_N) * (-(v / STRIBECK_M_S).powi(2)).exp()
            - a.reflected_damping_n_s_per_m * v
    };
    let (mut lo, mut hi) = (0.0, 0.1);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if excess(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// A slow ramp of every leg's voltage (0.2 V/s) from the hold voltage: the platform stays
/// exactly at rest until the drive exceeds the hold force by F_s (stick), then slips; held at
/// the top, it slips at the speed of the Stribeck force balance; ramped back down, it sticks
/// again when the drive falls back to `F_hold + F_s` (the balance's speed reaches zero there)
/// and stays stuck down to `F_hold − F_s`, where it slips downwards.
#[test]
fn slow_ramp_sticks_and_slips_at_the_predicted_forces() {
    let params = Params::default();
    let hold = hold_voltages(&params, &params.home.as_pose()).unwrap();
    let per_newton_v = volts_for_force(1.0);
    let mut plant = plant_with(screw_friction_on_every_leg(), H);
    let period = 0.001;
    let step_v = 0.2 * period;
    let up_v = hold[0] + per_newton_v * STATIC_N;
    let down_v = hold[0] - per_newton_v * STATIC_N;
    let top_v = up_v + 0.1;
    let mut volts = hold[0];
    let mut first_slip_v = None;
    while volts < top_v {
        volts += step_v;
        plant.step(&[volts; 6], period).unwrap();
        if first_slip_v.is_none() && plant.outputs().leg_rate_m_s[0] != 0.0 {
            first_slip_v = Some(volts);
        }
    }
    let first_slip_v = first_slip_v.unwrap();
    assert!(
        (first_slip_v - up_v).abs() <= 2.0 * step_v,
        "slipped at {first_slip_v} V, predicted {up_v} V"
    );
    for _ in 0..300 {
        plant.step(&[volts; 6], period).unwrap();
    }
    let rate = plant.outputs().leg_rate_m_s[0];
    let hold_force_n = hold_voltages(&params, &plant.state().pose).unwrap()[0] / per_newton_v;
    let expected = quasi_static_slip_speed(volts, hold_force_n);
    assert!(
        (rate - expected).abs() < 1e-3 * expected,
        "{volts} V: leg rate {rate} m/s, force balance {expected} m/s"
    );
    let mut restick_v = None;
    let down_slip_v = loop {
        volts -= step_v;
        assert!(volts > down_v - 0.1, "never slipped down");
        plant.step(&[volts; 6], period).unwrap();
        let rate = plant.outputs().leg_rate_m_s[0];
        if restick_v.is_none() && rate == 0.0 {
            restick_v = Some(volts);
        }
        if restick_v.is_some() && rate < 0.0 {
            break volts;
        }
    };
    let restick_v = restick_v.unwrap();
    assert!(
        (restick_v - up_v).abs() < 5e-3,
        "stuck again at {restick_v} V, predicted {up_v} V"
    );
    assert!(
        (down_slip_v - down_v).abs() <= 2.0 * step_v,
        "slipped down at {down_slip_v} V, predicted {down_v} V"
    );
}

/// The energy dry friction dissipates (booked as `−Σλ·L̇⁺·h`) equals the deficit of the energy
/// balance without it (electrical in − Δstored − copper − viscous − emf mismatch), to 1e-6 J,
/// over a lift that sticks, breaks away, slips (five legs, then one) and stops. The plant step
/// is 1 µs: the exponential scheme's own energy error is first order in h (about 1e-5 J at
/// h = 10 µs on this run, with or without friction).
#[test]
fn dry_friction_loss_closes_the_energy_balance() {
    let mut plant = plant_with(screw_friction_on_every_leg(), 1e-6);
    let hold = hold_voltages(&Params::default(), &Params::default().home.as_pose()).unwrap();
    for k in 0..60 {
        let (volts, sixth) = if k < 40 {
            (1.0, 0.9)
        } else {
            (hold[0], hold[0])
        };
        plant
            .step(&[volts, volts, volts, volts, volts, sixth], 0.001)
            .unwrap();
    }
    // It stopped again: every leg stuck.
    assert_eq!(plant.state().pose_rate, [0.0; 6]);
    let e = plant.energy();
    let deficit = e.balance_residual_j() + e.dry_friction_loss_j;
    assert!(e.dry_friction_loss_j > 1e-3, "{} J", e.dry_friction_loss_j);
    assert!(
        (deficit - e.dry_friction_loss_j).abs() < 1e-6,
        "deficit {deficit} J, dry friction {} J",
        e.dry_friction_loss_j
    );
}

/// Zero levels are no friction: a closed-loop run is the same bit for bit; friction on a leg
/// subset leaves the others free.
#[test]
fn zero_friction_is_bit_identical_and_legs_are_independent() {
    let run = |friction: ScrewFriction| {
        let mut plant = plant_with(friction, H);
        let target = 0.29;
        let mut trace = Vec::new();
        for _ in 0..300 {
            let out = plant.outputs();
            let volts: [f64; 6] =
                std::array::from_fn(|i| 400.0 * (target - out.measured_leg_length_m[i]));
            plant.step(&volts, 0.001).unwrap();
            trace.push((plant.state().clone(), plant.energy()));
        }
        trace
    };
    let reference = run(ScrewFriction::default());
    assert_eq!(run(ScrewFriction::default()), reference);
    let mut zero = screw_friction_on_every_leg();
    zero.coulomb_n = [0.0; 6];
    zero.static_n = [0.0; 6];
    assert_eq!(run(zero), reference);
    let mut one_leg = ScrewFriction::default();
    one_leg.static_n[2] = STATIC_N;
    one_leg.coulomb_n[2] = COULOMB_N;
    one_leg.stribeck_velocity_m_s[2] = STRIBECK_M_S;
    let with = run(one_leg);
    assert_ne!(with, reference);
    assert!(with.last().unwrap().1.dry_friction_loss_j > 0.0);
}

#[test]
fn friction_is_refused_for_other_integrators_and_bad_levels() {
    let params = Params::default();
    let options = PlantOptions {
        screw_friction: screw_friction_on_every_leg(),
        ..PlantOptions::default()
    };
    let home = params.home.as_pose();
    let err =
        Plant::with_options(&params, Integrator::Rk4, 1e-4, home, [0.0; 6], options).unwrap_err();
    assert!(matches!(
        err,
        ModelError::ScrewFrictionNeedsExponential { .. }
    ));
    assert!(err.to_string().contains("use integrator exponential"));
    let mut bad = options;
    bad.screw_friction.static_n[4] = 5.0;
    let err =
        Plant::with_options(&params, Integrator::Exponential, H, home, [0.0; 6], bad).unwrap_err();
    assert!(err.to_string().contains("leg 5"), "{err}");
}
