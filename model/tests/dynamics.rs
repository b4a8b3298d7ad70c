//! Dynamics against independent facts: M reproduces the kinetic energy computed from body-point
//! velocities (finite differences of positions), G is the gradient of the potential energy,
//! V·Ẋ equals the Lagrangian velocity terms `Ṁ·Ẋ − ∂T/∂X`, M is symmetric positive definite,
//! and eq. (1) holds with the actuator force of eq. (14).
// Index loops over 6-element arrays mirror the matrix formulas.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use proptest::prelude::*;
use stewart_model::{inverse_kinematics, rotation_matrix, Geometry, Model, Params};

/// Kinetic energy of platform and legs from scratch: body-point velocities and the platform's
/// angular velocity by central differences of positions and of R along Ẋ.
fn kinetic_energy_from_positions(params: &Params, pose: &[f64; 6], rate: &[f64; 6]) -> f64 {
    let g = Geometry::from_params(params);
    let step = 1e-6;
    let points = |s: f64| {
        let x = offset(pose, rate, s);
        let legs = inverse_kinematics(&g, &x);
        let mut pts = Vec::new();
        pts.push([x[0], x[1], x[2]]);
        for i in 0..6 {
            let b = g.base_joints_m[i];
            let n = legs.unit[i];
            let d1 = params.leg.lower_com_from_base_joint_m;
            let s2 = legs.length_m[i] - params.leg.upper_com_from_platform_joint_m;
            pts.push([b[0] + d1 * n[0], b[1] + d1 * n[1], b[2] + d1 * n[2]]);
            pts.push([b[0] + s2 * n[0], b[1] + s2 * n[1], b[2] + s2 * n[2]]);
            pts.push(n);
        }
        (pts, rotation_matrix(x[3], x[4], x[5]))
    };
    let (plus, r_plus) = points(step);
    let (minus, r_minus) = points(-step);
    let vel = |k: usize| -> [f64; 3] {
        let mut v = [0.0; 3];
        for j in 0..3 {
            v[j] = (plus[k][j] - minus[k][j]) / (2.0 * step);
        }
        v
    };
    let sq = |v: [f64; 3]| v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    let leg = &params.leg;
    let mut t = 0.5 * params.platform.mass_kg * sq(vel(0));
    for i in 0..6 {
        t += 0.5 * leg.lower_mass_kg * sq(vel(1 + 3 * i));
        t += 0.5 * leg.upper_mass_kg * sq(vel(2 + 3 * i));
        t += 0.5
            * (leg.lower_transverse_inertia_kg_m2 + leg.upper_transverse_inertia_kg_m2)
            * sq(vel(3 + 3 * i));
    }
    // Body-frame angular velocity: Rᵀ·Ṙ = [ω_body]×.
    let r = rotation_matrix(pose[3], pose[4], pose[5]);
    let mut w = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            w[i][j] = (0..3)
                .map(|k| r[k][i] * (r_plus[k][j] - r_minus[k][j]) / (2.0 * step))
                .sum();
        }
    }
    let omega_body = [w[2][1], w[0][2], w[1][0]];
    let p = &params.platform;
    t += 0.5
        * (p.inertia_xx_kg_m2 * omega_body[0].powi(2)
            + p.inertia_yy_kg_m2 * omega_body[1].powi(2)
            + p.inertia_zz_kg_m2 * omega_body[2].powi(2));
    t
}

/// Potential energy from scratch: Σ m·g·z of the platform and the leg parts.
fn potential_energy_from_positions(params: &Params, pose: &[f64; 6]) -> f64 {
    let g = Geometry::from_params(params);
    let legs = inverse_kinematics(&g, pose);
    let leg = &params.leg;
    let mut height_mass = params.platform.mass_kg * pose[2];
    for i in 0..6 {
        let n_z = legs.unit[i][2];
        height_mass += leg.lower_mass_kg * leg.lower_com_from_base_joint_m * n_z;
        height_mass +=
            leg.upper_mass_kg * (legs.length_m[i] - leg.upper_com_from_platform_joint_m) * n_z;
    }
    params.gravity_m_s2 * height_mass
}

fn quadratic_form(m: &[[f64; 6]; 6], x: &[f64; 6]) -> f64 {
    (0..6)
        .map(|i| (0..6).map(|j| x[i] * m[i][j] * x[j]).sum::<f64>())
        .sum()
}

/// Determinant of a square matrix (nalgebra's LU, independent of the model's code).
fn determinant(a: Vec<Vec<f64>>) -> f64 {
    let n = a.len();
    nalgebra::DMatrix::from_fn(n, n, |i, j| a[i][j]).determinant()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn mass_matrix_gives_the_kinetic_energy_of_the_bodies(pose in pose_strategy(), rate in rate_strategy()) {
        let params = Params::default();
        prop_assume!(reachable(&params, &pose));
        let model = Model::new(&params).unwrap();
        let from_m = 0.5 * quadratic_form(&model.mass_matrix(&pose), &rate);
        prop_assert!((model.rigid_body_kinetic_energy_j(&pose, &rate) - from_m).abs() <= 1e-12 * from_m);
        let from_positions = kinetic_energy_from_positions(&params, &pose, &rate);
        prop_assert!((from_m - from_positions).abs() < 1e-7 * from_positions,
            "½ẊᵀMẊ = {from_m}, from body velocities {from_positions}");
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite(pose in pose_strategy()) {
        let params = Params::default();
        prop_assume!(reachable(&params, &pose));
        let m = Model::new(&params).unwrap().mass_matrix(&pose);
        for i in 0..6 {
            for j in 0..6 {
                prop_assert!((m[i][j] - m[j][i]).abs() <= 1e-12 * m[i][i].abs().max(m[j][j].abs()));
            }
        }
        // Sylvester's criterion: every leading principal minor is positive.
        for k in 1..=6 {
            let minor: Vec<Vec<f64>> = (0..k).map(|i| m[i][..k].to_vec()).collect();
            prop_assert!(determinant(minor) > 0.0, "leading minor {k} not positive");
        }
    }

    #[test]
    fn gravity_vector_is_the_gradient_of_the_potential(pose in pose_strategy()) {
        let params = Params::default();
        prop_assume!(reachable(&params, &pose));
        let model = Model::new(&params).unwrap();
        let g = model.gravity_vector(&pose);
        let step = 1e-6;
        let mut g_fd = [0.0; 6];
        for k in 0..6 {
            g_fd[k] = (potential_energy_from_positions(&params, &offset(&pose, &unit(k), step))
                - potential_energy_from_positions(&params, &offset(&pose, &unit(k), -step)))
                / (2.0 * step);
        }
        let err = max_rel_diff(&g, &g_fd);
        prop_assert!(err < 1e-6, "relative error {err:e}: {g:?} vs {g_fd:?}");
        let u = model.potential_energy_j(&pose);
        prop_assert!((u - potential_energy_from_positions(&params, &pose)).abs() < 1e-12 * u.abs());
    }

    #[test]
    fn bias_vector_is_the_lagrangian_velocity_term(pose in pose_strategy(), rate in rate_strategy()) {
        // Lagrange with T = ½ẊᵀM(X)Ẋ: V·Ẋ = Ṁ·Ẋ − ∂T/∂X.
        let params = Params::default();
        prop_assume!(reachable(&params, &pose));
        let model = Model::new(&params).unwrap();
        let step = 1e-6;
        let m_plus = model.mass_matrix(&offset(&pose, &rate, step));
        let m_minus = model.mass_matrix(&offset(&pose, &rate, -step));
        let mut expected = [0.0; 6];
        for i in 0..6 {
            let m_dot_x: f64 = (0..6).map(|j| (m_plus[i][j] - m_minus[i][j]) / (2.0 * step) * rate[j]).sum();
            let t_plus = 0.5 * quadratic_form(&model.mass_matrix(&offset(&pose, &unit(i), step)), &rate);
            let t_minus = 0.5 * quadratic_form(&model.mass_matrix(&offset(&pose, &unit(i), -step)), &rate);
            expected[i] = m_dot_x - (t_plus - t_minus) / (2.0 * step);
        }
        let bias = model.bias_vector(&pose, &rate);
        let err = max_rel_diff(&bias, &expected);
        prop_assert!(err < 1e-6, "relative error {err:e}: {bias:?} vs {expected:?}");
    }

    #[test]
    fn equation_1_holds_with_the_actuator_force_of_equation_14(
        pose in pose_strategy(), rate in rate_strategy(),
        current in prop::array::uniform6(-2.0..2.0f64),
    ) {
        let params = Params::default();
        prop_assume!(reachable(&params, &pose));
        let model = Model::new(&params).unwrap();
        let terms = model.terms(&pose, &rate);
        let acc = model.pose_acceleration(&terms, &current).unwrap();
        let force = model.actuator_force_n(&terms, &current, &acc);
        // M·Ẍ + V·Ẋ + G = Jᵀ·F (eq. 1).
        let mut lhs = [0.0; 6];
        let mut rhs = [0.0; 6];
        for i in 0..6 {
            lhs[i] = (0..6).map(|j| terms.mass[i][j] * acc[j]).sum::<f64>() + terms.bias[i] + terms.gravity[i];
            rhs[i] = (0..6).map(|j| terms.jacobian[j][i] * force[j]).sum();
        }
        let err = max_rel_diff(&lhs, &rhs);
        prop_assert!(err < 1e-9, "relative error {err:e}");
        // Eq. (12) per leg: M_a·L̈ + N_a·L̇ + K_a·F = K_t·I, with L̈ = J̇Ẋ + JẌ (eq. 6).
        let a = model.actuator();
        for i in 0..6 {
            let l_ddot = terms.jacobian_dot_times_rate[i] + (0..6).map(|j| terms.jacobian[i][j] * acc[j]).sum::<f64>();
            let lhs = a.m_a_kg_m * l_ddot + a.n_a_n_s * terms.leg_rate_m_s[i] + a.k_a_m_per_rad * force[i];
            let rhs = params.motor.torque_constant_nm_per_a * current[i];
            prop_assert!((lhs - rhs).abs() < 1e-9 * (1.0 + rhs.abs()));
        }
    }
}

#[test]
fn actuator_constants_follow_equation_12() {
    let params = Params::default();
    let a = *Model::new(&params).unwrap().actuator();
    let two_pi = 2.0 * std::f64::consts::PI;
    let (n, p) = (params.drive.gear_ratio, params.screw.lead_m);
    assert!((a.k_a_m_per_rad - p / (two_pi * n)).abs() < 1e-18);
    // Reflected inertia from the kinetic energy of motor and screw at a leg speed of 1 m/s.
    let motor_speed = two_pi * n / p;
    let screw_speed = two_pi / p;
    let energy = 0.5 * params.motor.rotor_inertia_kg_m2 * motor_speed.powi(2)
        + 0.5 * params.screw.inertia_kg_m2 * screw_speed.powi(2);
    assert!((0.5 * a.reflected_mass_kg - energy).abs() < 1e-9 * energy);
    let friction_power = params.motor.viscous_friction_nm_s_per_rad * motor_speed.powi(2)
        + params.screw.viscous_friction_nm_s_per_rad * screw_speed.powi(2);
    assert!((a.reflected_damping_n_s_per_m - friction_power).abs() < 1e-9 * friction_power);
}
