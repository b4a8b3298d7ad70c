//! Integrators: euler converges to rk4 at first order, euler and rk4 lose stability where the
//! theory of the electrical pole −R/L says, exponential stays stable at large steps, and bad
//! inputs give typed errors instead of NaNs.

use stewart_model::{
    hold_voltages, DivergenceReason, Integrator, ModelError, MotorCircuit, Params, Plant,
    PlantError, PlantOptions,
};

fn tau_s(params: &Params) -> f64 {
    params.motor.inductance_h / params.motor.resistance_ohm
}

/// State after 20 ms of 1 V from rest at home: (z, current of leg 0).
fn lift_20_ms(integrator: Integrator, h: f64) -> (f64, f64) {
    let params = Params::default();
    let mut plant = Plant::new(&params, integrator, h, params.home.as_pose(), [0.0; 6]).unwrap();
    for _ in 0..20 {
        plant.step(&[1.0; 6], 1e-3).unwrap();
    }
    (plant.state().pose[2], plant.state().current_a[0])
}

#[test]
fn euler_converges_to_rk4_at_first_order() {
    let (z_ref, i_ref) = lift_20_ms(Integrator::Rk4, 1e-6);
    let errors: Vec<(f64, f64)> = [8e-6, 4e-6, 2e-6]
        .iter()
        .map(|&h| {
            let (z, i) = lift_20_ms(Integrator::Euler, h);
            ((z - z_ref).abs(), (i - i_ref).abs())
        })
        .collect();
    for pair in errors.windows(2) {
        let order_z = (pair[0].0 / pair[1].0).log2();
        let order_i = (pair[0].1 / pair[1].1).log2();
        assert!(
            (order_z - 1.0).abs() < 0.15,
            "order in z: {order_z} ({errors:?})"
        );
        assert!(
            (order_i - 1.0).abs() < 0.15,
            "order in current: {order_i} ({errors:?})"
        );
    }
    // RK4 itself is far more accurate at the same step.
    let (z4, _) = lift_20_ms(Integrator::Rk4, 8e-6);
    assert!((z4 - z_ref).abs() < 1e-3 * errors[0].0);
}

/// Hold the home pose for `periods` controller periods of 10 plant steps each.
fn hold(integrator: Integrator, h: f64, periods: usize) -> Result<Plant, PlantError> {
    let params = Params::default();
    let home = params.home.as_pose();
    let options = PlantOptions {
        allow_unstable_step: true,
        ..PlantOptions::default()
    };
    let mut plant = Plant::with_options(&params, integrator, h, home, [0.0; 6], options).unwrap();
    let v = hold_voltages(&params, &home).unwrap();
    for _ in 0..periods {
        plant.step(&v, 10.0 * h)?;
    }
    Ok(plant)
}

#[test]
fn euler_is_stable_below_2l_over_r_and_diverges_above() {
    let params = Params::default();
    let limit = 2.0 * tau_s(&params);
    let plant = hold(Integrator::Euler, 0.9 * limit, 200).expect("stable at 0.9·2L/R");
    assert!((plant.state().pose[2] - params.home.z_m).abs() < 1e-5);
    match hold(Integrator::Euler, 1.1 * limit, 200) {
        Err(err @ PlantError::Diverged { .. }) => {
            let PlantError::Diverged {
                t_s,
                state,
                reason,
                integrator,
                ..
            } = &err
            else {
                unreachable!()
            };
            assert_eq!(*integrator, Integrator::Euler);
            assert!(
                matches!(reason, DivergenceReason::CurrentBeyondBound { .. }),
                "{reason:?}"
            );
            assert!(*t_s > 0.0 && *t_s < 0.1);
            assert_eq!(state.t_s, *t_s);
            let message = err.to_string();
            for needle in [
                "euler",
                "2L/R = 0.218 ms",
                "exponential",
                "plant_step",
                "t = ",
            ] {
                assert!(
                    message.contains(needle),
                    "`{needle}` missing from: {message}"
                );
            }
        }
        other => panic!(
            "expected divergence at 1.1·2L/R, got {:?}",
            other.map(|p| p.state().clone())
        ),
    }
}

#[test]
fn rk4_is_stable_below_its_limit_and_diverges_above() {
    let limit = 2.785 * tau_s(&Params::default());
    assert!(hold(Integrator::Rk4, 0.9 * limit, 200).is_ok());
    assert!(matches!(
        hold(Integrator::Rk4, 1.1 * limit, 200),
        Err(PlantError::Diverged {
            integrator: Integrator::Rk4,
            ..
        })
    ));
}

#[test]
fn the_plant_refuses_an_unstable_step_up_front() {
    let params = Params::default();
    let home = params.home.as_pose();
    let h = 1.1 * 2.0 * tau_s(&params);
    let err = Plant::new(&params, Integrator::Euler, h, home, [0.0; 6]).unwrap_err();
    assert!(matches!(
        err,
        ModelError::UnstablePlantStep {
            integrator: Integrator::Euler,
            ..
        }
    ));
    let message = err.to_string();
    assert!(
        message.contains("2·L/R = 0.2183 ms") && message.contains("exponential"),
        "{message}"
    );
    // The same step is fine for the exponential integrator, and for euler below the limit.
    assert!(Plant::new(&params, Integrator::Exponential, h, home, [0.0; 6]).is_ok());
    assert!(Plant::new(
        &params,
        Integrator::Euler,
        0.99 * 2.0 * tau_s(&params),
        home,
        [0.0; 6]
    )
    .is_ok());
}

#[test]
fn exponential_is_stable_at_steps_far_beyond_l_over_r() {
    let params = Params::default();
    let home = params.home.as_pose();
    for h in [1e-3, 5e-3, 2e-2] {
        let mut plant = Plant::new(&params, Integrator::Exponential, h, home, [0.0; 6]).unwrap();
        for _ in 0..25 {
            plant.step(&[1.0; 6], 2e-2).unwrap();
        }
        let s = plant.state();
        assert!(
            s.pose[2] > home[2] && s.pose_rate[2] > 0.0,
            "h = {h}: {s:?}"
        );
    }
}

#[test]
fn periods_must_be_whole_multiples_of_the_plant_step() {
    let params = Params::default();
    let mut plant = Plant::new(
        &params,
        Integrator::Exponential,
        1e-4,
        params.home.as_pose(),
        [0.0; 6],
    )
    .unwrap();
    for bad in [1.5e-4, 0.0, -1e-3, f64::NAN, 5e-5] {
        let err = plant.step(&[0.0; 6], bad).unwrap_err();
        assert!(
            matches!(err, PlantError::PeriodNotMultipleOfStep { .. }),
            "{bad}: {err:?}"
        );
    }
    // Rounding noise in the period is accepted: 0.01 s in 1e-4 s steps is 100 substeps.
    plant.step(&[0.0; 6], 0.1 - 0.09).unwrap();
    assert!((plant.state().t_s - 0.01).abs() < 1e-15);
}

#[test]
fn voltages_must_be_finite_and_are_clipped_to_the_supply() {
    let params = Params::default();
    let home = params.home.as_pose();
    let mut plant = Plant::new(&params, Integrator::Exponential, 1e-4, home, [0.0; 6]).unwrap();
    let err = plant
        .step(&[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0], 1e-3)
        .unwrap_err();
    assert!(matches!(err, PlantError::NonFiniteVoltage { leg: 2, .. }));
    let mut clipped = plant.clone();
    let supply = params.drive.supply_voltage_v;
    plant.step(&[supply; 6], 1e-3).unwrap();
    clipped.step(&[100.0; 6], 1e-3).unwrap();
    assert_eq!(plant.state(), clipped.state());
    assert_eq!(clipped.applied_voltages_v(), [supply; 6]);
}

/// Open-circuit motors, no current: throw the platform at `rate` and return the first error.
fn throw(rate: [f64; 6]) -> (Plant, Result<(), PlantError>) {
    let params = Params::default();
    let options = PlantOptions {
        motor_circuit: MotorCircuit::OpenCircuit,
        ..PlantOptions::default()
    };
    let mut plant = Plant::with_options(
        &params,
        Integrator::Exponential,
        1e-3,
        params.home.as_pose(),
        rate,
        options,
    )
    .unwrap();
    for _ in 0..100 {
        let before = plant.state().clone();
        let outcome = plant.step(&[0.0; 6], 1e-2);
        if outcome.is_err() {
            // A failed step leaves the plant unchanged.
            assert_eq!(plant.state(), &before);
            return (plant, outcome);
        }
    }
    (plant, Ok(()))
}

#[test]
fn leaving_the_workspace_is_reported_not_integrated() {
    // Thrown upwards at 2 m/s: the legs pass one stroke span beyond their maximum.
    let (plant, outcome) = throw([0.0, 0.0, 2.0, 0.0, 0.0, 0.0]);
    match outcome {
        Err(PlantError::Diverged {
            reason:
                DivergenceReason::LegOutsideEnvelope {
                    length_m, max_m, ..
                },
            ..
        }) => assert!(length_m > max_m),
        other => panic!("expected LegOutsideEnvelope, got {other:?}"),
    }
    assert!(plant.state().pose[2] > 0.25);
    // Thrown downwards: the platform would pass through the base.
    let (_, outcome) = throw([0.0, 0.0, -2.0, 0.0, 0.0, 0.0]);
    assert!(
        matches!(
            outcome,
            Err(PlantError::Diverged {
                reason: DivergenceReason::JointBelowBase { .. },
                ..
            })
        ),
        "{outcome:?}"
    );
}

mod never_panics {
    use super::*;
    use proptest::prelude::*;

    fn integrator() -> impl Strategy<Value = (Integrator, f64)> {
        prop_oneof![
            Just((Integrator::Euler, 1e-4)),
            Just((Integrator::Rk4, 1e-4)),
            Just((Integrator::Exponential, 1e-3)),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(16))]

        /// Any finite voltages: every step is Ok with a finite state, or a typed error.
        #[test]
        fn arbitrary_voltages_give_a_finite_state_or_a_typed_error(
            (integrator, h) in integrator(),
            volts in prop::collection::vec(prop::array::uniform6(-1e6..1e6f64), 1..20),
        ) {
            let params = Params::default();
            let mut plant = Plant::new(&params, integrator, h, params.home.as_pose(), [0.0; 6]).unwrap();
            for v in &volts {
                match plant.step(v, 1e-2) {
                    Ok(()) => {
                        let s = plant.state();
                        prop_assert!(s.pose.iter().chain(&s.pose_rate).chain(&s.current_a).all(|x| x.is_finite()));
                        prop_assert!(plant.outputs().actuator_force_n.iter().all(|x| x.is_finite()));
                    }
                    Err(PlantError::Diverged { .. }) => break,
                    Err(other) => prop_assert!(false, "unexpected {other:?}"),
                }
            }
        }
    }
}

/// `det J` (nalgebra's LU; the sign tells the two sides of a singularity apart).
fn jacobian_determinant(geometry: &stewart_model::Geometry, pose: &[f64; 6]) -> f64 {
    let j = stewart_model::jacobian(geometry, pose);
    nalgebra::Matrix6::from_fn(|r, c| j[r][c]).determinant()
}

#[test]
fn a_singular_jacobian_is_refused_by_the_plant() {
    // A level pose turned in yaw until det J changes sign (the rotational singularity of a
    // 6-6 platform), bisected to the last bit: the legs cannot hold the platform there, though
    // M + (M_a/K_a)JᵀJ stays positive definite, so only the Jacobian check can see it.
    let mut params = Params::default();
    params.leg.stroke_min_m = 0.15;
    params.leg.stroke_max_m = 0.45;
    let geometry = stewart_model::Geometry::from_params(&params);
    let pose_at = |yaw: f64| [0.0, 0.0, 0.25, 0.0, 0.0, yaw];
    let det_at = |yaw: f64| jacobian_determinant(&geometry, &pose_at(yaw));
    let steps = 200;
    let (mut low, mut high) = (1..=steps)
        .map(|k| (f64::from(k - 1) * 0.01, f64::from(k) * 0.01))
        .find(|&(a, b)| det_at(a).signum() != det_at(b).signum())
        .expect("det J changes sign for a yaw below 2 rad");
    while high - low > f64::EPSILON * high {
        let mid = 0.5 * (low + high);
        if det_at(mid).signum() == det_at(low).signum() {
            low = mid;
        } else {
            high = mid;
        }
    }
    let singular = pose_at(low);
    let result = Plant::new(&params, Integrator::Exponential, 1e-3, singular, [0.0; 6]);
    assert!(
        matches!(result, Err(ModelError::SingularPose { .. })),
        "yaw {low}: {result:?}"
    );
    assert!(matches!(
        hold_voltages(&params, &singular),
        Err(ModelError::SingularPose { .. })
    ));
    // 0.05 rad before it the plant is fine.
    assert!(Plant::new(
        &params,
        Integrator::Exponential,
        1e-3,
        pose_at(low - 0.05),
        [0.0; 6]
    )
    .is_ok());
}

/// A period that fails part-way leaves nothing behind: the plant then steps bit for bit like a
/// twin that never tried it (the terms and the factorisation it starts the next period from are
/// those of its own state, not of the states the failed period reached).
#[test]
fn a_period_that_fails_part_way_leaves_no_trace() {
    let params = Params::default();
    let home = params.home.as_pose();
    let open_circuit = PlantOptions {
        motor_circuit: MotorCircuit::OpenCircuit,
        ..PlantOptions::default()
    };
    let unstable = PlantOptions {
        allow_unstable_step: true,
        ..PlantOptions::default()
    };
    let mut kick = hold_voltages(&params, &home).unwrap();
    kick[0] += 1.0;
    let h = 1e-3;
    for (integrator, rate, options, command) in [
        // Thrown upwards: the legs leave the envelope within the second 100 ms period.
        (
            Integrator::Exponential,
            [0.0, 0.0, 2.0, 0.0, 0.0, 0.0],
            open_circuit,
            [0.0; 6],
        ),
        // h ≈ 9·L/R: the current error grows ~8× per plant step past the bound.
        (Integrator::Euler, [0.0; 6], unstable, kick),
    ] {
        let mut tried = Plant::with_options(&params, integrator, h, home, rate, options).unwrap();
        let mut twin = tried.clone();
        let mut plant_steps_before_failure = 0.0;
        for _ in 0..100 {
            match tried.step(&command, 100.0 * h) {
                Ok(()) => twin.step(&command, 100.0 * h).unwrap(),
                Err(PlantError::Diverged { t_s, .. }) => {
                    plant_steps_before_failure = (t_s - tried.state().t_s) / h;
                    break;
                }
                Err(error) => panic!("{integrator}: {error}"),
            }
        }
        assert!(plant_steps_before_failure > 1.5, "{integrator}");
        tried.step(&command, h).unwrap();
        twin.step(&command, h).unwrap();
        let bits = |plant: &Plant| {
            format!(
                "{:?} {:?} {:?}",
                plant.state(),
                plant.outputs(),
                plant.energy()
            )
        };
        assert_eq!(bits(&tried), bits(&twin), "{integrator}");
    }
}
