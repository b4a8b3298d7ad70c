//! Backlash (`stewart_model::Backlash`) against independent facts: the dead travel a leg's
//! motor makes when it reverses equals the band's width `b`, the energy balance holds with the
//! inelastic impacts' Carnot loss booked, and a zero width is the rigid plant bit for bit.

mod common;

use common::effects::{plant_at_home, reverse_leg_1};
use stewart_model::{Backlash, BacklashSensor, Integrator, Params, Plant, PlantOptions};

fn plant(params: &Params, h: f64, width_m: [f64; 6]) -> Plant {
    let options = PlantOptions {
        backlash: Backlash {
            width_m,
            ..Backlash::default()
        },
        ..PlantOptions::default()
    };
    plant_at_home(params, h, options)
}

/// [`reverse_leg_1`] at −0.5 V; a width of 0 is the rigid plant.
fn reverse_leg_1_at(h: f64, width_m: f64) -> (Plant, f64) {
    let params = Params {
        gravity_m_s2: 0.0,
        ..Params::default()
    };
    let p = plant(&params, h, [width_m, 0.0, 0.0, 0.0, 0.0, 0.0]);
    reverse_leg_1(p, h, -0.5, width_m)
}

#[test]
fn the_dead_travel_on_reversal_equals_the_band_width() {
    let d = Params::default();
    let encoder_count =
        d.screw.lead_m / (d.drive.gear_ratio * f64::from(d.drive.encoder_counts_per_motor_rev));
    for (h, b, counts) in [(1e-4, 1e-4, 2.0), (1e-5, 1e-4, 1.0), (1e-4, 2e-4, 2.0)] {
        let (_, travel) = reverse_leg_1_at(h, b);
        // Within an encoder count and the motor's travel in one plant step (< 0.3 µm here).
        assert!(
            (travel - b).abs() <= counts * encoder_count,
            "h {h}: dead travel {travel} m for b = {b} m"
        );
    }
}

/// The impacts' Carnot loss `½·m_eff·(L̇ − u)²` closes the energy balance: the residual with
/// backlash equals the scheme's own residual (the same run with a rigid contact) to 1e-3 of the
/// loss booked (measured 1e-4 at h = 10 µs), while leaving the loss out would miss it by all of
/// it.
#[test]
fn the_energy_balance_holds_with_the_impact_loss() {
    let h = 1e-5;
    let (backlash, _) = reverse_leg_1_at(h, 1e-4);
    let (rigid, _) = reverse_leg_1_at(h, 0.0);
    let with = backlash.energy();
    let scheme = rigid.energy().balance_residual_j();
    assert!(with.backlash_impact_loss_j > 1e-5, "{with:?}");
    let deficit = with.balance_residual_j() - scheme;
    assert!(
        deficit.abs() <= 1e-3 * with.backlash_impact_loss_j,
        "residual {} against the scheme's {scheme}, impact loss {}",
        with.balance_residual_j(),
        with.backlash_impact_loss_j
    );
    // The scheme's own residual is first order: 0.6 µJ here of 0.6 mJ in.
    assert!(scheme.abs() < 2e-3 * with.electrical_in_j);
}

/// A width of zero is no backlash: the plant runs the rigid code bit for bit.
#[test]
fn zero_width_is_bit_identical() {
    let params = Params::default();
    let mut a = plant(&params, 1e-3, [0.0; 6]);
    let mut b = Plant::new(
        &params,
        Integrator::Exponential,
        1e-3,
        params.home.as_pose(),
        [0.0; 6],
    )
    .unwrap();
    for k in 0..300 {
        let v = [0.4 * (k as f64 * 0.05).sin(), 0.2, 0.3, -0.1, 0.2, 0.5];
        a.step(&v, 1e-3).unwrap();
        b.step(&v, 1e-3).unwrap();
        assert_eq!(a.outputs(), b.outputs());
        assert_eq!(a.energy(), b.energy());
    }
}

/// Under gravity the legs carry the platform in compression, so held at home every nut stays
/// on its lower flank: the platform holds exactly as the rigid plant does, to rounding.
#[test]
fn gravity_keeps_the_nuts_on_their_lower_flank() {
    let params = Params::default();
    let home = params.home.as_pose();
    let volts = stewart_model::hold_voltages(&params, &home).unwrap();
    let mut p = plant(&params, 1e-3, [2e-4; 6]);
    for _ in 0..500 {
        p.step(&volts, 1e-3).unwrap();
        assert!(p.backlash_gap_m().iter().all(|&g| g == -1e-4));
    }
    assert!((p.state().pose[2] - home[2]).abs() < 1e-6);
}

#[test]
fn backlash_is_refused_where_it_is_not_modelled() {
    let params = Params::default();
    let home = params.home.as_pose();
    let options = |backlash| PlantOptions {
        backlash: Backlash {
            width_m: backlash,
            ..Backlash::default()
        },
        ..PlantOptions::default()
    };
    let e = Plant::with_options(
        &params,
        Integrator::Rk4,
        1e-4,
        home,
        [0.0; 6],
        options([1e-4; 6]),
    )
    .unwrap_err();
    assert!(e.to_string().contains("exponential"), "{e}");
    let mut bad = [0.0; 6];
    bad[2] = f64::NAN;
    let e = Plant::with_options(
        &params,
        Integrator::Exponential,
        1e-3,
        home,
        [0.0; 6],
        options(bad),
    )
    .unwrap_err();
    assert!(e.to_string().contains("leg 3"), "{e}");
}

/// A linear scale on the leg (`BacklashSensor::Leg`) reads the leg side: during leg 1's
/// reversal it reads the quantised leg length `L` itself (the motor's dead travel across the
/// band is invisible to it), while the motor encoder reads `L − (d + b/2)`; the sensor does
/// not change the dynamics (states and energies bit-identical).
#[test]
fn a_leg_side_sensor_reads_the_leg_and_changes_nothing_else() {
    let params = Params {
        gravity_m_s2: 0.0,
        ..Params::default()
    };
    let (h, b) = (1e-4, 2e-4);
    let with_sensor = |sensor| {
        let options = PlantOptions {
            backlash: Backlash {
                width_m: [b, 0.0, 0.0, 0.0, 0.0, 0.0],
                sensor,
            },
            ..PlantOptions::default()
        };
        let home = params.home.as_pose();
        Plant::with_options(&params, Integrator::Exponential, h, home, [0.0; 6], options).unwrap()
    };
    let mut motor = with_sensor(BacklashSensor::Motor);
    let mut leg = with_sensor(BacklashSensor::Leg);
    assert_eq!(Backlash::default().sensor, BacklashSensor::Motor);
    let count = motor.model().encoder_resolution_m();
    let mut largest_difference: f64 = 0.0;
    for k in 0..3000 {
        let v = if k < 1000 { -0.5 } else { 0.0 };
        motor.step(&[v, 0.0, 0.0, 0.0, 0.0, 0.0], h).unwrap();
        leg.step(&[v, 0.0, 0.0, 0.0, 0.0, 0.0], h).unwrap();
        assert_eq!(motor.state(), leg.state(), "step {k}");
        assert_eq!(motor.energy(), leg.energy(), "step {k}");
        assert_eq!(motor.backlash_gap_m(), leg.backlash_gap_m(), "step {k}");
        let (om, ol) = (motor.outputs(), leg.outputs());
        let l = ol.leg_length_m[0];
        assert_eq!(
            ol.measured_leg_length_m[0],
            leg.model().measured_leg_length_m(l)
        );
        assert!(l - ol.measured_leg_length_m[0] < count * (1.0 + 1e-9) + 1e-15);
        let s = l - (motor.backlash_gap_m()[0] + 0.5 * b);
        assert_eq!(
            om.measured_leg_length_m[0],
            motor.model().measured_leg_length_m(s)
        );
        assert_eq!(om.measured_leg_length_m[1..], ol.measured_leg_length_m[1..]);
        largest_difference = largest_difference
            .max((om.measured_leg_length_m[0] - ol.measured_leg_length_m[0]).abs());
    }
    // The encoder crossed the whole band while the scale did not move: they differ by ≈ b.
    assert!(
        (largest_difference - b).abs() <= 2.0 * count,
        "largest difference {largest_difference} m for b = {b} m"
    );
}
