//! Kinematics against independent facts: J and J̇ against central finite differences of the leg
//! lengths, E against the finite-difference angular velocity of R, FK∘IK = identity.
// Index loops over 6-element arrays mirror the matrix formulas.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use proptest::prelude::*;
use stewart_model::{
    euler_rate_matrix, forward_kinematics, inverse_kinematics, jacobian, jacobian_dot,
    rotation_matrix, FkError, FkOptions, Geometry, Model, Params,
};

fn geometry() -> Geometry {
    Geometry::from_params(&Params::default())
}

fn lengths(g: &Geometry, pose: &[f64; 6]) -> [f64; 6] {
    inverse_kinematics(g, pose).length_m
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn jacobian_matches_central_differences(pose in pose_strategy()) {
        let params = Params::default();
        prop_assume!(reachable(&params, &pose));
        let g = geometry();
        let j = jacobian(&g, &pose);
        let step = 1e-6;
        let mut j_fd = [[0.0; 6]; 6];
        for k in 0..6 {
            let plus = lengths(&g, &offset(&pose, &unit(k), step));
            let minus = lengths(&g, &offset(&pose, &unit(k), -step));
            for i in 0..6 {
                j_fd[i][k] = (plus[i] - minus[i]) / (2.0 * step);
            }
        }
        let err = max_rel_diff(&flatten(&j), &flatten(&j_fd));
        prop_assert!(err < 1e-6, "relative error {err:e}");
    }

    #[test]
    fn jacobian_dot_matches_central_differences(pose in pose_strategy(), rate in rate_strategy()) {
        let params = Params::default();
        prop_assume!(reachable(&params, &pose));
        let g = geometry();
        let jd = jacobian_dot(&g, &pose, &rate);
        let step = 1e-6;
        let plus = jacobian(&g, &offset(&pose, &rate, step));
        let minus = jacobian(&g, &offset(&pose, &rate, -step));
        let mut jd_fd = [[0.0; 6]; 6];
        for i in 0..6 {
            for k in 0..6 {
                jd_fd[i][k] = (plus[i][k] - minus[i][k]) / (2.0 * step);
            }
        }
        let err = max_rel_diff(&flatten(&jd), &flatten(&jd_fd));
        prop_assert!(err < 1e-6, "relative error {err:e}");

        // The dynamics evaluate J̇·Ẋ and L̇ on their own path; they must agree with J̇·Ẋ, J·Ẋ.
        let terms = Model::new(&params).unwrap().terms(&pose, &rate);
        let j = jacobian(&g, &pose);
        for i in 0..6 {
            let jd_x: f64 = (0..6).map(|k| jd[i][k] * rate[k]).sum();
            let j_x: f64 = (0..6).map(|k| j[i][k] * rate[k]).sum();
            prop_assert!((terms.jacobian_dot_times_rate[i] - jd_x).abs() < 1e-9 * (1.0 + jd_x.abs()));
            prop_assert!((terms.leg_rate_m_s[i] - j_x).abs() < 1e-12);
            prop_assert_eq!(terms.jacobian[i], j[i]);
        }
    }

    #[test]
    fn euler_rate_matrix_gives_the_angular_velocity_of_r(pose in pose_strategy(), rate in rate_strategy()) {
        // ω× = Ṙ·Rᵀ with Ṙ by central differences along the Euler-angle rates.
        let step = 1e-6;
        let at = |s: f64| rotation_matrix(pose[3] + s * rate[3], pose[4] + s * rate[4], pose[5] + s * rate[5]);
        let (plus, minus, r) = (at(step), at(-step), at(0.0));
        let mut w = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                w[i][j] = (0..3).map(|k| (plus[i][k] - minus[i][k]) / (2.0 * step) * r[j][k]).sum();
            }
        }
        let omega_fd = [w[2][1], w[0][2], w[1][0]];
        let e = euler_rate_matrix(pose[4], pose[5]);
        for i in 0..3 {
            let omega: f64 = (0..3).map(|k| e[i][k] * rate[3 + k]).sum();
            prop_assert!((omega - omega_fd[i]).abs() < 1e-8, "{omega} vs {}", omega_fd[i]);
        }
    }

    #[test]
    fn forward_kinematics_inverts_inverse_kinematics(pose in pose_strategy()) {
        let params = Params::default();
        prop_assume!(reachable(&params, &pose));
        let g = geometry();
        let target = lengths(&g, &pose);
        let found = forward_kinematics(&g, &target, &params.home.as_pose(), &FkOptions::default()).unwrap();
        for k in 0..6 {
            prop_assert!((found[k] - pose[k]).abs() < 1e-9, "coordinate {k}: {} vs {}", found[k], pose[k]);
        }
    }
}

#[test]
fn rotation_convention_is_rz_ry_rx() {
    // R·x̂ for roll only stays x̂; pitch tips x̂ towards −z; yaw turns x̂ towards +y.
    let r = rotation_matrix(0.0, 0.3, 0.0);
    assert!((r[2][0] + 0.3_f64.sin()).abs() < 1e-15);
    let r = rotation_matrix(0.0, 0.0, 0.3);
    assert!((r[1][0] - 0.3_f64.sin()).abs() < 1e-15);
    // Composition order: Rz(yaw)·Ry(pitch)·Rx(roll) applied to ŷ.
    let (roll, pitch, yaw) = (0.2_f64, -0.4_f64, 0.7_f64);
    let r = rotation_matrix(roll, pitch, yaw);
    let rx_y = [0.0, roll.cos(), roll.sin()];
    let ry = [
        rx_y[0] * pitch.cos() + rx_y[2] * pitch.sin(),
        rx_y[1],
        -rx_y[0] * pitch.sin() + rx_y[2] * pitch.cos(),
    ];
    let rz = [
        ry[0] * yaw.cos() - ry[1] * yaw.sin(),
        ry[0] * yaw.sin() + ry[1] * yaw.cos(),
        ry[2],
    ];
    for i in 0..3 {
        assert!((r[i][1] - rz[i]).abs() < 1e-15);
    }
}

#[test]
fn forward_kinematics_reports_lengths_no_pose_has() {
    // Every platform joint within 1 mm of its base joint is impossible: the base joint circle
    // (0.2 m) is larger than the platform's (0.12 m).
    let g = geometry();
    let home = Params::default().home.as_pose();
    let options = FkOptions::default();
    match forward_kinematics(&g, &[0.001; 6], &home, &options) {
        Err(FkError::NotConverged {
            iterations,
            residual_m,
        }) => {
            assert_eq!(iterations, options.max_iterations);
            assert!(residual_m > 1e-4, "residual {residual_m}");
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
}

#[test]
fn forward_kinematics_reports_a_singular_start() {
    // Vertical legs (equal radii, separations summing to 120°) make J singular at home.
    let mut params = Params::default();
    params.geometry.platform_radius_m = params.geometry.base_radius_m;
    params.geometry.base_pair_separation_deg = 60.0;
    params.geometry.platform_pair_separation_deg = 60.0;
    let g = Geometry::from_params(&params);
    let home = params.home.as_pose();
    let result = forward_kinematics(&g, &[0.26; 6], &home, &FkOptions::default());
    assert_eq!(result, Err(FkError::Singular));
}

#[test]
fn stroke_check_names_the_leg() {
    let params = Params::default();
    let mut lengths = [0.3; 6];
    assert!(stewart_model::check_stroke(&params, &lengths).is_ok());
    lengths[4] = params.leg.stroke_max_m + 1e-6;
    let err = stewart_model::check_stroke(&params, &lengths).unwrap_err();
    assert_eq!(err.leg, 4);
    assert!(
        err.to_string().contains("leg 5"),
        "legs are numbered 1..6 in messages"
    );
}
