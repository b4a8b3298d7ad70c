//! The reachable heave interval against closed-form values.

use stewart_model::{
    check_pose, heave_interval, Geometry, HeaveSearch, MechanismLimits, Params, PoseViolation,
};

/// Horizontal joint offset of every leg at zero tilt, m (all legs alike by symmetry).
fn horizontal_offset_m(params: &Params) -> f64 {
    let g = &params.geometry;
    let (b, p) = (
        (-g.base_pair_separation_deg / 2.0).to_radians(),
        (-60.0 + g.platform_pair_separation_deg / 2.0).to_radians(),
    );
    (g.platform_radius_m * p.cos() - g.base_radius_m * b.cos())
        .hypot(g.platform_radius_m * p.sin() - g.base_radius_m * b.sin())
}

#[test]
fn level_heave_interval_is_the_stroke_through_pythagoras() {
    // Level and centred, every leg has length √(z² + d²): z runs from √(L_min² − d²) to
    // √(L_max² − d²) when the stroke is what binds.
    let params = Params::default();
    let geometry = Geometry::from_params(&params);
    let d = horizontal_offset_m(&params);
    let expected_min = (params.leg.stroke_min_m.powi(2) - d * d).sqrt();
    let expected_max = (params.leg.stroke_max_m.powi(2) - d * d).sqrt();
    let interval = heave_interval(
        &params,
        &geometry,
        &MechanismLimits::default(),
        &[0.0; 6],
        &HeaveSearch::default(),
    )
    .expect("the level pose is reachable");
    assert!(
        (interval.min_m - expected_min).abs() < 2e-6,
        "{interval:?} vs {expected_min}"
    );
    assert!(
        (interval.max_m - expected_max).abs() < 2e-6,
        "{interval:?} vs {expected_max}"
    );
    assert!(interval.contains(params.home.z_m));
    // 187.8 mm to 323.8 mm with the default set.
    assert!((interval.min_m - 0.18781).abs() < 1e-4 && (interval.max_m - 0.32377).abs() < 1e-4);
}

#[test]
fn joint_angle_limit_cuts_the_low_end_at_its_closed_form_height() {
    // With joints limited to 35° and a stroke long enough not to bind, the low end is where
    // the legs lean 35°: z = d / tan 35°.
    let mut params = Params::default();
    params.leg.stroke_min_m = 0.05;
    let geometry = Geometry::from_params(&params);
    let limits = MechanismLimits {
        max_base_joint_angle_rad: 35f64.to_radians(),
        max_platform_joint_angle_rad: 35f64.to_radians(),
        ..MechanismLimits::default()
    };
    let d = horizontal_offset_m(&params);
    let expected_min = d / 35f64.to_radians().tan();
    let interval = heave_interval(
        &params,
        &geometry,
        &limits,
        &[0.0; 6],
        &HeaveSearch::default(),
    )
    .unwrap();
    assert!(
        (interval.min_m - expected_min).abs() < 2e-6,
        "{interval:?} vs {expected_min}"
    );
    let below = [0.0, 0.0, interval.min_m - 1e-5, 0.0, 0.0, 0.0];
    assert!(matches!(
        check_pose(&params, &geometry, &limits, &below),
        Err(PoseViolation::BaseJointAngle { .. })
    ));
}

#[test]
fn far_off_centre_poses_are_unreachable_at_every_height() {
    // Shifted 0.3 m along −x, leg 1's platform joint is 0.424 m from its base joint
    // horizontally (base joint at r = 0.2 m, −10°; platform joint at r = 0.12 m, −50°, moved),
    // more than the 0.35 m stroke: no height reaches it.
    let params = Params::default();
    let geometry = Geometry::from_params(&params);
    let pose = [-0.3, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(
        heave_interval(
            &params,
            &geometry,
            &MechanismLimits::default(),
            &pose,
            &HeaveSearch::default()
        ),
        None
    );
}
