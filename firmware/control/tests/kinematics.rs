//! The controller's f32 kinematics against the f64 plant model (`stewart-model`, an independent
//! implementation): geometry, inverse kinematics, Jacobian, and forward kinematics on random
//! poses.

#![allow(clippy::needless_range_loop)]

mod common;

use common::{random_pose, Rng};
use stewart_control::kinematics::{
    legs_and_jacobian, solve6, FkError, ForwardKinematics, Geometry,
};
use stewart_model::{inverse_kinematics, jacobian, Geometry as ModelGeometry, Params};

fn model_geometry() -> ModelGeometry {
    ModelGeometry::from_params(&Params::default())
}

fn lengths_f32(pose: &[f64; 6]) -> [f32; 6] {
    inverse_kinematics(&model_geometry(), pose)
        .length_m
        .map(|l| l as f32)
}

#[test]
fn default_geometry_is_the_models() {
    let ours = Geometry::default();
    let model = model_geometry();
    for leg in 0..6 {
        for axis in 0..3 {
            let base = f64::from(ours.base_joints_m[leg][axis]);
            let platform = f64::from(ours.platform_joints_m[leg][axis]);
            assert!(
                (base - model.base_joints_m[leg][axis]).abs() < 1e-7,
                "base {leg} {axis}"
            );
            assert!(
                (platform - model.platform_joints_m[leg][axis]).abs() < 1e-7,
                "platform {leg} {axis}"
            );
        }
    }
}

#[test]
fn inverse_kinematics_and_jacobian_match_the_model() {
    let mut rng = Rng::new(7);
    for _ in 0..200 {
        let pose = random_pose(&mut rng);
        let pose_f32 = pose.map(|v| v as f32);
        let (legs, j) = legs_and_jacobian(&Geometry::default(), &pose_f32);
        let model_lengths = inverse_kinematics(&model_geometry(), &pose).length_m;
        let model_j = jacobian(&model_geometry(), &pose);
        for leg in 0..6 {
            // f32 rounding of the pose itself moves a 0.3 m leg by a few 1e-8 m.
            assert!((f64::from(legs.length_m[leg]) - model_lengths[leg]).abs() < 2e-7);
            for col in 0..6 {
                assert!(
                    (f64::from(j[leg][col]) - model_j[leg][col]).abs() < 2e-6,
                    "J[{leg}][{col}] at {pose:?}"
                );
            }
        }
    }
}

/// FK of the model's IK recovers the pose: cold start (level guess) and warm start (the previous
/// sample of a 1 kHz trajectory), within 10 µm and 10 µrad.
#[test]
fn forward_kinematics_inverts_the_models_inverse_kinematics() {
    let mut rng = Rng::new(11);
    let mut worst = [0.0f64; 2];
    for _ in 0..500 {
        let pose = random_pose(&mut rng);
        let mut fk = ForwardKinematics::new();
        let solution = fk
            .solve(&Geometry::default(), &lengths_f32(&pose))
            .unwrap_or_else(|e| panic!("cold FK failed at {pose:?}: {e:?}"));
        for axis in 0..6 {
            let error = (f64::from(solution.pose[axis]) - pose[axis]).abs();
            let kind = usize::from(axis >= 3);
            worst[kind] = worst[kind].max(error);
        }
        // Warm start: the next sample 1 ms later on a 0.1 m/s, 1 rad/s motion.
        let next: [f64; 6] = std::array::from_fn(|i| pose[i] + 1e-4);
        let warm = fk.solve(&Geometry::default(), &lengths_f32(&next)).unwrap();
        assert!(
            warm.iterations <= 3,
            "warm start took {} steps",
            warm.iterations
        );
        for axis in 0..6 {
            let error = (f64::from(warm.pose[axis]) - next[axis]).abs();
            let kind = usize::from(axis >= 3);
            worst[kind] = worst[kind].max(error);
        }
    }
    eprintln!("worst FK error: {:.3e} m, {:.3e} rad", worst[0], worst[1]);
    assert!(worst[0] < 10e-6, "position error {} m", worst[0]);
    assert!(worst[1] < 10e-6, "orientation error {} rad", worst[1]);
}

#[test]
fn inconsistent_lengths_fail_with_a_typed_error_and_keep_the_warm_start() {
    let mut fk = ForwardKinematics::new();
    let home = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0];
    let good = fk.solve(&Geometry::default(), &lengths_f32(&home)).unwrap();
    // Legs 1 and 2 share nearly a base point: lengths 0.1 m and 0.5 m cannot both hold.
    let impossible = [0.1, 0.5, 0.28, 0.28, 0.28, 0.28];
    let error = fk.solve(&Geometry::default(), &impossible).unwrap_err();
    assert!(
        matches!(error, FkError::NotConverged { residual_m } if residual_m > 1e-3)
            || error == FkError::Singular,
        "{error:?}"
    );
    assert_eq!(fk.last_pose(), Some(good.pose));
}

#[test]
fn solve6_solves_and_detects_singular_matrices() {
    let (_, j) = legs_and_jacobian(&Geometry::default(), &[0.01, 0.0, 0.26, 0.02, 0.0, 0.1]);
    let x = [1.0, -2.0, 0.5, 0.1, -0.3, 2.0];
    let b: [f32; 6] = std::array::from_fn(|i| (0..6).map(|k| j[i][k] * x[k]).sum());
    let solved = solve6(&j, &b).unwrap();
    for i in 0..6 {
        assert!((solved[i] - x[i]).abs() < 1e-4, "{solved:?}");
    }
    let mut singular = j;
    singular[5] = singular[4];
    assert_eq!(solve6(&singular, &b), None);
}

#[test]
fn sin_cos_matches_f64_to_a_few_ulps() {
    use stewart_control::kinematics::sin_cos;
    let mut worst = 0.0f64;
    for i in -20_000..=20_000 {
        let x = i as f32 * 5e-4; // −10 … 10 rad, every quadrant
        let (s, c) = sin_cos(x);
        let x64 = f64::from(x);
        worst = worst
            .max((f64::from(s) - x64.sin()).abs())
            .max((f64::from(c) - x64.cos()).abs());
    }
    assert!(worst < 3e-7, "worst error {worst}");
    assert_eq!(sin_cos(0.0), (0.0, 1.0));
}

#[test]
fn sqrt_is_within_two_ulps_and_handles_the_edges() {
    use stewart_control::kinematics::sqrt;
    let mut rng = Rng::new(3);
    for _ in 0..100_000 {
        // 1e-9 … 1e3, spread over the exponents.
        let x = 10f64.powf(6.0 * rng.signed_unit() - 3.0) as f32;
        let exact = f64::from(x).sqrt();
        let ulp = f64::from(f32::EPSILON) * exact;
        assert!(
            (f64::from(sqrt(x)) - exact).abs() <= 2.0 * ulp,
            "sqrt({x}) = {}",
            sqrt(x)
        );
    }
    assert_eq!(sqrt(0.0), 0.0);
    assert_eq!(sqrt(4.0), 2.0);
    assert_eq!(sqrt(f32::INFINITY), f32::INFINITY);
    assert!(sqrt(-1.0).is_nan() && sqrt(f32::NAN).is_nan());
}
