//! Mechanism and actuator limits against closed-form values.

use stewart_model::{
    check_motion, check_pose, hold_voltages, inverse_kinematics, motor_force_needed_n,
    pose_clearances, segment_distance_m, ActuatorCapability, Geometry, MechanismLimits, Model,
    MotionViolation, Params, PoseViolation,
};

/// Horizontal distance between base and platform joint of every leg at zero tilt, m (the same
/// for all six legs by symmetry), from the layout in model/README.md.
fn horizontal_offset_m(params: &Params) -> f64 {
    let g = &params.geometry;
    let base_deg = -g.base_pair_separation_deg / 2.0;
    let platform_deg = -60.0 + g.platform_pair_separation_deg / 2.0;
    let dx = g.platform_radius_m * platform_deg.to_radians().cos()
        - g.base_radius_m * base_deg.to_radians().cos();
    let dy = g.platform_radius_m * platform_deg.to_radians().sin()
        - g.base_radius_m * base_deg.to_radians().sin();
    dx.hypot(dy)
}

#[test]
fn no_load_speed_and_stall_force_match_the_datasheet_arithmetic() {
    let params = Params::default();
    let cap = ActuatorCapability::from_params(&params);
    // 12 V × 407 rpm/V = 4884 rpm at the motor, / 5 at the screw, × 4 mm per turn.
    let no_load_m_s = 12.0 * 407.0 / 60.0 / 5.0 * 0.004;
    assert!((cap.no_load_speed_m_s - no_load_m_s).abs() < 1e-9 * no_load_m_s);
    assert!((cap.no_load_speed_m_s - 0.065120).abs() < 1e-6);
    // Stall torque K_t·V/R at the motor, × 5 at the screw, F = 2π·τ_screw/p.
    let stall_torque_nm = 0.0234 * 12.0 / 2.18;
    let stall_n = 2.0 * std::f64::consts::PI * stall_torque_nm * 5.0 / 0.004;
    assert!((cap.stall_force_n - stall_n).abs() < 1e-9 * stall_n);
    assert!((cap.stall_force_n - 1011.7).abs() < 0.1);
    // Halving the supply halves both.
    let mut half = params.clone();
    half.drive.supply_voltage_v = 6.0;
    let cap6 = ActuatorCapability::from_params(&half);
    assert!((cap6.no_load_speed_m_s - no_load_m_s / 2.0).abs() < 1e-12);
    assert!((cap6.stall_force_n - stall_n / 2.0).abs() < 1e-9);
}

#[test]
fn torque_speed_line_runs_from_stall_to_no_load() {
    let cap = ActuatorCapability::from_params(&Params::default());
    let (low, high) = cap.force_range_at_speed_n(0.0);
    assert!((high - cap.stall_force_n).abs() < 1e-9 && (low + cap.stall_force_n).abs() < 1e-9);
    let (_, high) = cap.force_range_at_speed_n(cap.no_load_speed_m_s);
    assert!(high.abs() < 1e-9);
    let (low, _) = cap.force_range_at_speed_n(-cap.no_load_speed_m_s);
    assert!(low.abs() < 1e-9);
    let (low, high) = cap.force_range_at_speed_n(0.5 * cap.no_load_speed_m_s);
    assert!((high - 0.5 * cap.stall_force_n).abs() < 1e-9);
    assert!((low + 1.5 * cap.stall_force_n).abs() < 1e-9);
}

#[test]
fn check_motion_names_the_leg_and_the_limit() {
    let cap = ActuatorCapability::from_params(&Params::default());
    let mut speeds = [0.0; 6];
    speeds[3] = 1.01 * cap.no_load_speed_m_s;
    match check_motion(&cap, &speeds, &[0.0; 6]) {
        Err(MotionViolation::Speed { leg: 3, .. }) => {}
        other => panic!("expected a speed violation on leg index 3, got {other:?}"),
    }
    let message = check_motion(&cap, &speeds, &[0.0; 6])
        .unwrap_err()
        .to_string();
    assert!(message.contains("leg 4 needs 65.8 mm/s"), "{message}");
    assert!(
        message.contains("no-load speed is 65.1 mm/s (V_supply = 12 V)"),
        "{message}"
    );
    // At half the no-load speed the actuator gives at most half the stall force.
    let speeds = [0.5 * cap.no_load_speed_m_s; 6];
    let mut forces = [0.49 * cap.stall_force_n; 6];
    assert!(check_motion(&cap, &speeds, &forces).is_ok());
    forces[5] = 0.51 * cap.stall_force_n;
    assert!(matches!(
        check_motion(&cap, &speeds, &forces),
        Err(MotionViolation::Force { leg: 5, .. })
    ));
}

#[test]
fn segment_distance_closed_forms() {
    // Two segments crossing as an X, 7 mm apart along z.
    let (d, s, t) = segment_distance_m(
        [-1.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, -1.0, 0.007],
        [0.0, 1.0, 0.007],
    );
    assert!((d - 0.007).abs() < 1e-15 && (s - 0.5).abs() < 1e-15 && (t - 0.5).abs() < 1e-15);
    // Intersecting: distance zero.
    let (d, _, _) = segment_distance_m(
        [0.0, 0.0, 0.0],
        [2.0, 2.0, 0.0],
        [0.0, 2.0, 0.0],
        [2.0, 0.0, 0.0],
    );
    assert!(d < 1e-15);
    // Parallel, offset along their axis: the nearest endpoints, distance √2.
    let (d, _, _) = segment_distance_m(
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [2.0, 1.0, 0.0],
        [3.0, 1.0, 0.0],
    );
    assert!((d - 2f64.sqrt()).abs() < 1e-15);
    // Lines cross outside the segments: endpoint to segment, (1,0,0) to the line x = 3 → 2.
    let (d, _, _) = segment_distance_m(
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [3.0, -1.0, 0.0],
        [3.0, 1.0, 0.0],
    );
    assert!((d - 2.0).abs() < 1e-15);
    // A point (degenerate segment) to a segment.
    let (d, _, _) = segment_distance_m(
        [0.5, 3.0, 4.0],
        [0.5, 3.0, 4.0],
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
    );
    assert!((d - 5.0).abs() < 1e-15);
}

#[test]
fn segment_distance_is_the_minimum_over_a_dense_sampling() {
    // Deterministic pseudo-random segments; brute force over a 400 × 400 grid of (s, t).
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for _ in 0..30 {
        let p: Vec<[f64; 3]> = (0..4).map(|_| [next(), next(), next()]).collect();
        let (d, _, _) = segment_distance_m(p[0], p[1], p[2], p[3]);
        let mut brute = f64::INFINITY;
        for i in 0..=200 {
            for j in 0..=200 {
                let (s, t) = (i as f64 / 200.0, j as f64 / 200.0);
                let a: Vec<f64> = (0..3).map(|k| p[0][k] + s * (p[1][k] - p[0][k])).collect();
                let b: Vec<f64> = (0..3).map(|k| p[2][k] + t * (p[3][k] - p[2][k])).collect();
                let e =
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
                brute = brute.min(e);
            }
        }
        assert!(d <= brute + 1e-12, "closed form {d} above sampled {brute}");
        assert!(
            brute - d < 1e-2,
            "closed form {d} far below sampled {brute}"
        );
    }
}

#[test]
fn a_pose_just_outside_the_stroke_is_refused_and_just_inside_accepted() {
    let params = Params::default();
    let geometry = Geometry::from_params(&params);
    let limits = MechanismLimits::default();
    let d = horizontal_offset_m(&params);
    for (length_m, outside) in [
        (params.leg.stroke_max_m + 1e-4, true),
        (params.leg.stroke_max_m - 1e-4, false),
        (params.leg.stroke_min_m - 1e-4, true),
        (params.leg.stroke_min_m + 1e-4, false),
    ] {
        let z = (length_m * length_m - d * d).sqrt();
        let pose = [0.0, 0.0, z, 0.0, 0.0, 0.0];
        let legs = inverse_kinematics(&geometry, &pose);
        assert!(legs.length_m.iter().all(|l| (l - length_m).abs() < 1e-12));
        match check_pose(&params, &geometry, &limits, &pose) {
            Err(PoseViolation::Stroke {
                leg: 0,
                length_m: l,
                ..
            }) if outside => {
                assert!((l - length_m).abs() < 1e-12)
            }
            Ok(_) if !outside => {}
            other => panic!("length {length_m}: unexpected {other:?}"),
        }
    }
}

#[test]
fn joint_angles_at_home_are_the_closed_form_lean() {
    let params = Params::default();
    let geometry = Geometry::from_params(&params);
    let c = pose_clearances(&geometry, &params.home.as_pose());
    let lean = horizontal_offset_m(&params).atan2(params.home.z_m);
    assert!((lean.to_degrees() - 27.97).abs() < 0.01);
    for leg in 0..6 {
        assert!((c.base_joint_angle_rad()[leg] - lean).abs() < 1e-12);
        assert!((c.platform_joint_angle_rad()[leg] - lean).abs() < 1e-12);
    }
    // Tighter joints than the home lean refuse the home pose at the first leg.
    let limits = MechanismLimits {
        max_base_joint_angle_rad: lean - 1e-6,
        ..MechanismLimits::default()
    };
    assert!(matches!(
        check_pose(&params, &geometry, &limits, &params.home.as_pose()),
        Err(PoseViolation::BaseJointAngle { leg: 0, .. })
    ));
    // Rolling the platform tilts its normal: the platform-joint angles change, the base ones
    // follow the legs only.
    let rolled = pose_clearances(&geometry, &[0.0, 0.0, 0.25, 0.2, 0.0, 0.0]);
    assert!(rolled
        .platform_joint_angle_rad()
        .iter()
        .zip(rolled.base_joint_angle_rad().iter())
        .any(|(p, b)| (p - b).abs() > 0.05));
}

#[test]
fn crossing_legs_are_refused_by_the_clearance() {
    let params = Params::default();
    let geometry = Geometry::from_params(&params);
    let home = params.home.as_pose();
    let at_home = pose_clearances(&geometry, &home);
    // At home the closest legs are the neighbours meeting at a platform joint pair, closer
    // than the distance of their platform joints (2·r_p·sin(sep_p/2) = 41.7 mm).
    let joint_gap_m = 2.0 * params.geometry.platform_radius_m * 10f64.to_radians().sin();
    assert!(at_home.closest_leg_distance_m <= joint_gap_m + 1e-12);
    assert!(at_home.closest_leg_distance_m > MechanismLimits::default().min_leg_axis_distance_m);
    // Swap the platform joints of legs 1 and 2 (indices 0, 1): each leg and its mirror image
    // about the x–z plane then form an X and meet in the plane y = 0 (distance 0), at the
    // leg fraction where the leg's y crosses 0.
    let mut crossed = geometry.clone();
    crossed.platform_joints_m.swap(0, 1);
    let relaxed = MechanismLimits {
        max_base_joint_angle_rad: std::f64::consts::FRAC_PI_2,
        max_platform_joint_angle_rad: std::f64::consts::FRAC_PI_2,
        ..MechanismLimits::default()
    };
    let mut wide_stroke = params.clone();
    wide_stroke.leg.stroke_min_m = 0.01;
    wide_stroke.leg.stroke_max_m = 1.0;
    let b = crossed.base_joints_m[0];
    let top_y = crossed.platform_joints_m[0][1];
    let crossing_fraction = -b[1] / (top_y - b[1]);
    let c = pose_clearances(&crossed, &home);
    assert_eq!(c.closest_legs, (0, 1));
    assert!(c.closest_leg_distance_m < 1e-12);
    let legs = inverse_kinematics(&crossed, &home);
    let top = |i: usize| {
        let b = crossed.base_joints_m[i];
        [
            b[0] + legs.vector_m[i][0],
            b[1] + legs.vector_m[i][1],
            b[2] + legs.vector_m[i][2],
        ]
    };
    let (_, s, t) = segment_distance_m(
        crossed.base_joints_m[0],
        top(0),
        crossed.base_joints_m[1],
        top(1),
    );
    assert!((s - crossing_fraction).abs() < 1e-9 && (t - crossing_fraction).abs() < 1e-9);
    match check_pose(&wide_stroke, &crossed, &relaxed, &home) {
        Err(PoseViolation::LegClearance {
            legs: (0, 1),
            distance_m,
            min_m,
        }) => {
            assert!(distance_m < 1e-12 && min_m == 0.025)
        }
        other => panic!("expected a clearance violation of legs 1 and 2, got {other:?}"),
    }
    // The uncrossed layout passes the same check.
    assert!(check_pose(&wide_stroke, &geometry, &relaxed, &home).is_ok());
}

#[test]
fn motor_force_at_rest_is_the_hold_force() {
    let params = Params::default();
    let model = Model::new(&params).unwrap();
    let pose = [0.01, -0.005, 0.26, 0.03, -0.02, 0.1];
    let force = motor_force_needed_n(&model, &pose, &[0.0; 6], &[0.0; 6]).unwrap();
    let volts = hold_voltages(&params, &pose).unwrap();
    let a = model.actuator();
    for leg in 0..6 {
        let hold_force = volts[leg] / a.resistance_ohm * a.force_per_current_n_per_a;
        assert!((force[leg] - hold_force).abs() < 1e-9, "{leg}: {force:?}");
    }
    // The platform (4 kg) plus the upper leg parts: about 10.4 N per leg at home.
    let home = motor_force_needed_n(&model, &params.home.as_pose(), &[0.0; 6], &[0.0; 6]).unwrap();
    assert!(home.iter().all(|f| (f - 10.4).abs() < 0.1), "{home:?}");
}

#[test]
fn motor_force_inverts_the_plant_dynamics() {
    // Eq. 19 gives the acceleration a set of currents produces; the force the motors need for
    // that acceleration must be (K_t/K_a)·I, the force those currents give (eq. 12).
    let params = Params::default();
    let model = Model::new(&params).unwrap();
    let pose = [0.005, 0.01, 0.255, -0.04, 0.05, 0.2];
    let rate = [0.01, -0.02, 0.015, 0.3, -0.2, 0.4];
    let current = [0.3, -0.1, 0.5, 0.05, -0.4, 0.2];
    let terms = model.terms(&pose, &rate);
    let acceleration = model.pose_acceleration(&terms, &current).unwrap();
    let force = motor_force_needed_n(&model, &pose, &rate, &acceleration).unwrap();
    let k = model.actuator().force_per_current_n_per_a;
    for leg in 0..6 {
        assert!(
            (force[leg] - k * current[leg]).abs() < 1e-8 * k,
            "leg {leg}: {} vs {}",
            force[leg],
            k * current[leg]
        );
    }
}
