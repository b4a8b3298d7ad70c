//! Parameter sets: YAML round trip, located YAML errors, dotted-path overrides, and every
//! validation error.

use stewart_model::{ModelError, ParamError, Params};

#[test]
fn yaml_round_trips_the_default_set() {
    let params = Params::default();
    params.validate().unwrap();
    let text = params.to_yaml_string();
    assert!(text.contains("resistance_ohm"));
    assert_eq!(Params::from_yaml_str(&text).unwrap(), params);
}

#[test]
fn yaml_errors_carry_line_and_column() {
    let text = Params::default().to_yaml_string();
    // An unknown field on a known line.
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let line = lines
        .iter()
        .position(|l| l.contains("inductance_h"))
        .unwrap();
    lines[line] = lines[line].replace("inductance_h", "inductance_mh");
    match Params::from_yaml_str(&lines.join("\n")) {
        Err(ParamError::Yaml {
            line: l,
            column,
            message,
        }) => {
            assert_eq!(l as usize, line + 1, "{message}");
            assert!(column >= 1);
            assert!(message.contains("inductance_mh"), "{message}");
        }
        other => panic!("expected a located YAML error, got {other:?}"),
    }
    // A value of the wrong type.
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let line = lines.iter().position(|l| l.contains("gear_ratio")).unwrap();
    lines[line] = "  gear_ratio: five".to_string();
    let err = Params::from_yaml_str(&lines.join("\n")).unwrap_err();
    assert!(
        matches!(err, ParamError::Yaml { line: l, .. } if l as usize == line + 1),
        "{err}"
    );
    assert!(err.to_string().contains(&format!("line {}", line + 1)));
}

#[test]
fn set_path_overrides_one_leaf() {
    let mut params = Params::default();
    params.set_path("motor.resistance_ohm", 2.5).unwrap();
    assert_eq!(params.motor.resistance_ohm, 2.5);
    params
        .set_path("drive.encoder_counts_per_motor_rev", 4096.0)
        .unwrap();
    assert_eq!(params.drive.encoder_counts_per_motor_rev, 4096);
    params.set_path("gravity_m_s2", 1.62).unwrap();
    assert_eq!(params.gravity_m_s2, 1.62);
    let mut expected = Params::default();
    expected.motor.resistance_ohm = 2.5;
    expected.drive.encoder_counts_per_motor_rev = 4096;
    expected.gravity_m_s2 = 1.62;
    assert_eq!(params, expected);
}

#[test]
fn set_path_on_a_bad_path_lists_the_valid_keys() {
    let mut params = Params::default();
    for bad in [
        "motor.resistance",
        "motor",
        "nonsense",
        "motor.resistance_ohm.x",
        "",
    ] {
        match params.set_path(bad, 1.0) {
            Err(err @ ParamError::UnknownPath { .. }) => {
                let message = err.to_string();
                assert!(message.contains(&format!("`{bad}`")), "{message}");
                assert!(message.contains("motor.resistance_ohm"), "{message}");
                assert!(message.contains("leg.stroke_max_m"), "{message}");
            }
            other => panic!("{bad}: expected UnknownPath, got {other:?}"),
        }
    }
    assert_eq!(params, Params::default());
    let keys = Params::keys();
    // 4 geometry + 6 home + 4 platform + 8 leg + 6 motor + 3 screw + 3 drive + gravity
    // + 2 × 6 per-leg motor deviations.
    assert_eq!(keys.len(), 47);
    for key in &keys {
        let mut p = Params::default();
        p.set_path(key, 1.0).unwrap();
    }
    let err = params
        .set_path("drive.encoder_counts_per_motor_rev", 2.5)
        .unwrap_err();
    assert!(matches!(err, ParamError::WrongValueType { .. }), "{err}");
    let err = params
        .set_path("motor.resistance_ohm", f64::NAN)
        .unwrap_err();
    assert!(matches!(err, ParamError::WrongValueType { .. }), "{err}");
}

/// Validate the default set with one override and return the error.
fn invalid(path: &str, value: f64) -> ParamError {
    let mut params = Params::default();
    params.set_path(path, value).unwrap();
    params.validate().expect_err(path)
}

#[test]
fn non_positive_physical_constants_are_rejected() {
    for path in [
        "platform.mass_kg",
        "leg.lower_mass_kg",
        "leg.upper_mass_kg",
        "motor.inductance_h",
        "motor.resistance_ohm",
        "motor.torque_constant_nm_per_a",
        "motor.back_emf_constant_v_s_per_rad",
        "screw.lead_m",
        "drive.gear_ratio",
        "geometry.base_radius_m",
        "geometry.platform_radius_m",
        "platform.inertia_zz_kg_m2",
    ] {
        for value in [0.0, -1.0] {
            let err = invalid(path, value);
            assert!(
                matches!(err, ParamError::NonPositive { path: p, .. } if p == path),
                "{path}: {err:?}"
            );
            assert!(err.to_string().contains(path));
        }
    }
    let err = invalid("drive.encoder_counts_per_motor_rev", 0.0);
    assert!(matches!(err, ParamError::NonPositive { .. }), "{err:?}");
}

#[test]
fn negative_frictions_and_non_finite_values_are_rejected() {
    for path in [
        "motor.viscous_friction_nm_s_per_rad",
        "screw.viscous_friction_nm_s_per_rad",
        "leg.lower_transverse_inertia_kg_m2",
        "gravity_m_s2",
    ] {
        assert!(matches!(invalid(path, -1e-6), ParamError::Negative { path: p, .. } if p == path));
    }
    let mut params = Params::default();
    params.motor.inductance_h = f64::INFINITY;
    assert!(matches!(
        params.validate(),
        Err(ParamError::NonFinite {
            path: "motor.inductance_h",
            ..
        })
    ));
    let mut params = Params::default();
    params.home.yaw_rad = f64::NAN;
    assert!(matches!(
        params.validate(),
        Err(ParamError::NonFinite {
            path: "home.yaw_rad",
            ..
        })
    ));
}

#[test]
fn inconsistent_joint_layouts_are_rejected() {
    for (path, frame) in [
        ("geometry.base_pair_separation_deg", "base"),
        ("geometry.platform_pair_separation_deg", "platform"),
    ] {
        for separation in [0.0, 120.0] {
            let err = invalid(path, separation);
            assert!(
                matches!(err, ParamError::CoincidentJoints { frame: f, .. } if f == frame),
                "{path} = {separation}: {err:?}"
            );
        }
    }
    // Vertical legs: J is singular at home.
    let mut params = Params::default();
    params.geometry.platform_radius_m = params.geometry.base_radius_m;
    params.geometry.base_pair_separation_deg = 60.0;
    params.geometry.platform_pair_separation_deg = 60.0;
    assert_eq!(params.validate(), Err(ParamError::SingularHome));
}

#[test]
fn strokes_must_contain_the_home_lengths() {
    assert!(matches!(
        invalid("home.z_m", 0.40),
        ParamError::LegCannotReachHome { .. }
    ));
    assert!(matches!(
        invalid("home.z_m", 0.12),
        ParamError::HomeBelowStrokeMin { .. }
    ));
    assert!(matches!(
        invalid("leg.stroke_max_m", 0.27),
        ParamError::LegCannotReachHome { .. }
    ));
    assert!(matches!(
        invalid("leg.stroke_min_m", 0.29),
        ParamError::HomeBelowStrokeMin { .. }
    ));
    assert!(matches!(
        invalid("leg.stroke_min_m", 0.36),
        ParamError::StrokeOrder { .. }
    ));
    assert!(matches!(
        invalid("home.z_m", -0.25),
        ParamError::NonPositive {
            path: "home.z_m",
            ..
        }
    ));
    let err = invalid("leg.lower_com_from_base_joint_m", 0.3);
    assert!(matches!(err, ParamError::ComBeyondLeg { .. }), "{err:?}");
    let message = invalid("home.z_m", 0.40).to_string();
    assert!(
        message.contains("leg.stroke_max_m") && message.contains("home.z_m"),
        "{message}"
    );
}

#[test]
fn the_plant_and_hold_voltages_refuse_invalid_parameters() {
    let mut params = Params::default();
    params.motor.resistance_ohm = -2.0;
    let home = params.home.as_pose();
    let err = stewart_model::hold_voltages(&params, &home).unwrap_err();
    assert!(matches!(
        err,
        ModelError::Params(ParamError::NonPositive { .. })
    ));
    let err = stewart_model::Plant::new(
        &params,
        stewart_model::Integrator::Rk4,
        1e-5,
        home,
        [0.0; 6],
    )
    .unwrap_err();
    assert!(err.to_string().contains("motor.resistance_ohm"));
    // A pose outside the stroke.
    let params = Params::default();
    let mut high = home;
    high[2] = 0.33;
    let err = stewart_model::Plant::new(
        &params,
        stewart_model::Integrator::Rk4,
        1e-5,
        high,
        [0.0; 6],
    )
    .unwrap_err();
    assert!(
        matches!(err, ModelError::InitialPoseOutsideStroke(_)),
        "{err:?}"
    );
}

#[test]
fn the_shipped_default_yaml_is_the_default_set() {
    let text = include_str!("../params/default.yaml");
    assert_eq!(Params::from_yaml_str(text).unwrap(), Params::default());
}

mod never_panics {
    use proptest::prelude::*;
    use stewart_model::{Integrator, ParamError, Params, Plant};

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// Any text parses into a set that round-trips, or gives an error that says where.
        #[test]
        fn arbitrary_text_is_parsed_or_rejected(text in "\\PC{0,200}") {
            match Params::from_yaml_str(&text) {
                Ok(params) => prop_assert_eq!(Params::from_yaml_str(&params.to_yaml_string()).unwrap(), params),
                Err(ParamError::Yaml { line, column, message }) => {
                    prop_assert!(line >= 1 && column >= 1 && !message.is_empty());
                }
                Err(ParamError::YamlWithoutLocation { message }) => prop_assert!(!message.is_empty()),
                Err(other) => prop_assert!(false, "unexpected {other:?}"),
            }
        }

        /// Any override either is refused by `set_path`/`validate` or gives a plant that steps
        /// (or reports a typed error) without panicking.
        #[test]
        fn arbitrary_overrides_validate_or_are_rejected(key in 0usize..47, value in prop::num::f64::ANY) {
            let mut params = Params::default();
            let path = Params::keys()[key].clone();
            if params.set_path(&path, value).is_ok() && params.validate().is_ok() {
                let home = params.home.as_pose();
                if let Ok(mut plant) = Plant::new(&params, Integrator::Exponential, 1e-3, home, [0.0; 6]) {
                    if plant.step(&[1.0; 6], 1e-2).is_ok() {
                        prop_assert!(plant.state().pose.iter().all(|x| x.is_finite()));
                    }
                }
            }
        }
    }
}
