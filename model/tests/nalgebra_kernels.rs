//! The hand-written kernels that `benches/linalg.rs` times against nalgebra give nalgebra's
//! numbers on the plant's data, at 500 random reachable states: the products and the cross
//! products bit for bit, the rotation bit for bit (nalgebra's `Rotation3::from_euler_angles` is
//! `rotation_matrix`'s formula, and both are the composition `Rz·Ry·Rx` of the axis rotations to
//! 1e-15), the quaternion to 2 ulp-scale (1e-15), the solves to a relative 1e-12 (the
//! two eliminations round differently; `M + (M_a/K_a)JᵀJ` and `J` are well conditioned there),
//! and the singularity test of `J` with the same verdict.

mod common;

use common::{max_rel_diff, reachable, Random};
use nalgebra::{Matrix6, Rotation3, UnitQuaternion, Vector3, Vector6};
use stewart_model::linalg::{
    cholesky_solve6, cross3, lu_singular6, lu_solve6, lu_solve6_transposed, mat3_vec, mat6_t_vec,
    mat6_vec, Mat6,
};
use stewart_model::{inverse_kinematics, orientation_quaternion, rotation_matrix, Model, Params};

fn matrix6(m: &Mat6) -> Matrix6<f64> {
    Matrix6::from_fn(|i, j| m[i][j])
}

fn bits<const N: usize>(v: [f64; N]) -> [u64; N] {
    v.map(f64::to_bits)
}

#[test]
fn hand_written_kernels_give_nalgebras_numbers_on_the_plants_data() {
    let params = Params::default();
    let model = Model::new(&params).unwrap();
    let reflected = model.actuator().reflected_mass_kg;
    let mut random = Random(17);
    let mut states = 0;
    while states < 500 {
        let pose = random.six(
            [0.04, 0.04, 0.045, 0.15, 0.15, 0.15],
            [0.0, 0.0, 0.255, 0.0, 0.0, 0.0],
        );
        if !reachable(&params, &pose) {
            continue;
        }
        states += 1;
        let rate = random.six([0.5, 0.5, 0.5, 2.0, 2.0, 2.0], [0.0; 6]);
        let rhs = random.six([50.0; 6], [0.0; 6]);
        let terms = model.terms(&pose, &rate);
        let loaded: Mat6 = std::array::from_fn(|i| {
            std::array::from_fn(|j| terms.mass[i][j] + reflected * terms.jacobian_gram[i][j])
        });
        let (a, j) = (matrix6(&loaded), matrix6(&terms.jacobian));
        let b = Vector6::from(rhs);

        // Eq. (19)'s SPD solve: LDLᵀ against nalgebra's Cholesky.
        let hand = cholesky_solve6(&loaded, &rhs).unwrap();
        let reference = a.cholesky().unwrap().solve(&b);
        assert!(
            max_rel_diff(&hand, reference.as_slice()) < 1e-12,
            "{pose:?}"
        );
        // J·ΔX = r (forward kinematics) and Jᵀ·F = G (statics).
        let hand = lu_solve6(&terms.jacobian, &rhs).unwrap();
        let reference = j.lu().solve(&b).unwrap();
        assert!(
            max_rel_diff(&hand, reference.as_slice()) < 1e-12,
            "{pose:?}"
        );
        let hand = lu_solve6_transposed(&terms.jacobian, &terms.gravity).unwrap();
        let reference = j
            .transpose()
            .lu()
            .solve(&Vector6::from(terms.gravity))
            .unwrap();
        assert!(
            max_rel_diff(&hand, reference.as_slice()) < 1e-12,
            "{pose:?}"
        );
        assert!(!lu_singular6(&terms.jacobian));
        assert!(j.lu().is_invertible());

        // M·Ẋ, J·Ẍ and Jᵀ·Φ: the same sums in the same order.
        let m = matrix6(&terms.mass);
        assert_eq!(
            bits(mat6_vec(&terms.mass, &rate)),
            bits((m * Vector6::from(rate)).into())
        );
        assert_eq!(bits(mat6_vec(&terms.jacobian, &rhs)), bits((j * b).into()));
        assert_eq!(
            bits(mat6_t_vec(&terms.jacobian, &rhs)),
            bits(j.tr_mul(&b).into())
        );

        // R, R·p_i, r_i × n_i, the quaternion.
        let [roll, pitch, yaw] = [pose[3], pose[4], pose[5]];
        let r = rotation_matrix(roll, pitch, yaw);
        let rotation = Rotation3::from_euler_angles(roll, pitch, yaw);
        let composed = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), pitch)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), roll);
        for row in 0..3 {
            for col in 0..3 {
                assert_eq!(r[row][col].to_bits(), rotation[(row, col)].to_bits());
                assert!((r[row][col] - composed[(row, col)]).abs() < 1e-15);
            }
        }
        let legs = inverse_kinematics(model.geometry(), &pose);
        for leg in 0..6 {
            let p = model.geometry().platform_joints_m[leg];
            let rotated: [f64; 3] = (rotation * Vector3::from(p)).into();
            assert_eq!(bits(mat3_vec(&r, p)), bits(rotated));
            let (arm, n) = (legs.arm_m[leg], legs.unit[leg]);
            let moment: [f64; 3] = Vector3::from(arm).cross(&Vector3::from(n)).into();
            assert_eq!(bits(cross3(arm, n)), bits(moment));
        }
        let [w, x, y, z] = orientation_quaternion(roll, pitch, yaw);
        let q = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
        for (hand, reference) in [w, x, y, z].iter().zip([q.w, q.i, q.j, q.k]) {
            assert!((hand - reference).abs() < 1e-15);
        }
    }
}

/// A Jacobian with two equal rows is singular to both tests.
#[test]
fn both_singularity_tests_refuse_a_rank_deficient_jacobian() {
    let params = Params::default();
    let model = Model::new(&params).unwrap();
    let mut jacobian = model.terms(&params.home.as_pose(), &[0.0; 6]).jacobian;
    jacobian[4] = jacobian[1];
    assert!(lu_singular6(&jacobian));
    assert!(lu_solve6(&jacobian, &[1.0; 6]).is_err());
    let lu = matrix6(&jacobian).lu();
    let scale = jacobian
        .iter()
        .flatten()
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    assert!(lu
        .u()
        .diagonal()
        .iter()
        .any(|pivot| pivot.abs() <= 1e-12 * scale));
}
