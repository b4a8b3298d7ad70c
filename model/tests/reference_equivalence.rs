//! The optimised evaluations agree with straightforward ones to rounding (relative 1e-12 unless
//! a linear solve amplifies rounding by its condition number): the plant's terms, eq. (19), one
//! plant step of each integrator with its outputs and energies, `check_pose` /
//! `pose_clearances` and `motor_force_needed_n`, at many random states. The references are the
//! formulas as first written (each `/l` a division, M assembled as `TᵀM_νT` entry by entry,
//! `JᵀJ` as a matrix product, every joint angle an `acos`, all 15 segment distances, the motor
//! force from the full terms), with nalgebra's 6×6 products and LU solve.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{flatten, max_rel_diff, reachable, Random};
use nalgebra::{Matrix6, Vector6};
use stewart_model::{
    check_pose, euler_rate_matrix, motor_force_needed_n, pose_clearances, rotation_matrix,
    Geometry, Integrator, MechanismLimits, Model, Params, Plant, PoseViolation,
};

type V3 = [f64; 3];
type M6 = [[f64; 6]; 6];

fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn scale(s: f64, a: V3) -> V3 {
    [s * a[0], s * a[1], s * a[2]]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn mat3_vec(m: &[[f64; 3]; 3], v: V3) -> V3 {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}
fn mat3_t_vec(m: &[[f64; 3]; 3], v: V3) -> V3 {
    std::array::from_fn(|j| (0..3).map(|i| m[i][j] * v[i]).sum())
}
fn matrix6(m: &M6) -> Matrix6<f64> {
    Matrix6::from_fn(|i, j| m[i][j])
}
fn mat6_vec(m: &M6, v: &[f64; 6]) -> [f64; 6] {
    (matrix6(m) * Vector6::from(*v)).into()
}
fn mat6_t_vec(m: &M6, v: &[f64; 6]) -> [f64; 6] {
    matrix6(m).tr_mul(&Vector6::from(*v)).into()
}

/// nalgebra's LU with partial pivoting; `None` when a pivot vanishes.
fn solve(a: &M6, b: &[f64; 6]) -> Option<[f64; 6]> {
    matrix6(a).lu().solve(&Vector6::from(*b)).map(Into::into)
}

impl Random {
    fn pose(&mut self, params: &Params) -> [f64; 6] {
        loop {
            let pose = self.six(
                [0.04, 0.04, 0.045, 0.15, 0.15, 0.15],
                [0.0, 0.0, 0.255, 0.0, 0.0, 0.0],
            );
            if reachable(params, &pose) {
                return pose;
            }
        }
    }

    fn rate(&mut self) -> [f64; 6] {
        self.six([0.5, 0.5, 0.5, 2.0, 2.0, 2.0], [0.0; 6])
    }
}

/// M, V·Ẋ, G, J, JᵀJ, J̇Ẋ, L, L̇ as first written.
struct Terms {
    length: [f64; 6],
    jacobian: M6,
    gram: M6,
    leg_rate: [f64; 6],
    jdot_rate: [f64; 6],
    mass: M6,
    bias: [f64; 6],
    gravity: [f64; 6],
}

fn reference_terms(params: &Params, pose: &[f64; 6], rate: &[f64; 6]) -> Terms {
    let geometry = Geometry::from_params(params);
    let leg = &params.leg;
    let g = params.gravity_m_s2;
    let r = rotation_matrix(pose[3], pose[4], pose[5]);
    let e = euler_rate_matrix(pose[4], pose[5]);
    let (sp, cp) = pose[4].sin_cos();
    let (sy, cy) = pose[5].sin_cos();
    let e_dot = [
        [-cy * sp * rate[4] - sy * cp * rate[5], -cy * rate[5], 0.0],
        [-sy * sp * rate[4] + cy * cp * rate[5], -sy * rate[5], 0.0],
        [-cp * rate[4], 0.0, 0.0],
    ];
    let theta_dot = [rate[3], rate[4], rate[5]];
    let e_dot_rate = mat3_vec(&e_dot, theta_dot);
    let omega = mat3_vec(&e, theta_dot);
    let position = [pose[0], pose[1], pose[2]];
    let velocity = [rate[0], rate[1], rate[2]];
    let inertia = [
        params.platform.inertia_xx_kg_m2,
        params.platform.inertia_yy_kg_m2,
        params.platform.inertia_zz_kg_m2,
    ];
    let m_p = params.platform.mass_kg;
    // Twist-space M_ν, b_ν, G_ν as 6×6 / 6-vectors, leg by leg.
    let mut m_nu = [[0.0; 6]; 6];
    let mut b_nu = [0.0; 6];
    let mut g_nu = [0.0; 6];
    let mut i_w = [[0.0; 3]; 3];
    for i in 0..3 {
        m_nu[i][i] = m_p;
        for j in 0..3 {
            i_w[i][j] = (0..3).map(|k| r[i][k] * inertia[k] * r[j][k]).sum();
            m_nu[3 + i][3 + j] = i_w[i][j];
        }
    }
    let gyro = cross(omega, mat3_vec(&i_w, omega));
    b_nu[3..].copy_from_slice(&gyro);
    g_nu[2] = m_p * g;
    let (m1, d1, i1) = (
        leg.lower_mass_kg,
        leg.lower_com_from_base_joint_m,
        leg.lower_transverse_inertia_kg_m2,
    );
    let (m2, d2, i2) = (
        leg.upper_mass_kg,
        leg.upper_com_from_platform_joint_m,
        leg.upper_transverse_inertia_kg_m2,
    );
    let mut out = Terms {
        length: [0.0; 6],
        jacobian: [[0.0; 6]; 6],
        gram: [[0.0; 6]; 6],
        leg_rate: [0.0; 6],
        jdot_rate: [0.0; 6],
        mass: [[0.0; 6]; 6],
        bias: [0.0; 6],
        gravity: [0.0; 6],
    };
    for idx in 0..6 {
        let arm = mat3_vec(&r, geometry.platform_joints_m[idx]);
        let lv = sub(add(arm, position), geometry.base_joints_m[idx]);
        let l = dot(lv, lv).sqrt();
        let n = scale(1.0 / l, lv);
        let v = add(velocity, cross(omega, arm));
        let l_dot = dot(n, v);
        let n_dot = scale(1.0 / l, sub(v, scale(l_dot, n)));
        let a_joint = cross(omega, cross(omega, arm));
        let l_ddot = (dot(v, v) - l_dot * l_dot) / l + dot(n, a_joint);
        let n_ddot = scale(
            1.0 / l,
            sub(sub(a_joint, scale(2.0 * l_dot, n_dot)), scale(l_ddot, n)),
        );
        let upper_arm = l - d2;
        let k = m1 * d1 * d1 + i1 + i2 + m2 * upper_arm * upper_arm;
        let beta = k / (l * l);
        // A = [I, −[r]×], S = m₂nnᵀ + β(I − nnᵀ): M_ν += AᵀSA.
        let skew = [
            [0.0, -arm[2], arm[1]],
            [arm[2], 0.0, -arm[0]],
            [-arm[1], arm[0], 0.0],
        ];
        let mut a = [[0.0; 6]; 3];
        for i in 0..3 {
            a[i][i] = 1.0;
            for j in 0..3 {
                a[i][3 + j] = -skew[i][j];
            }
        }
        let s: [[f64; 3]; 3] = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let delta = if i == j { 1.0 } else { 0.0 };
                m2 * n[i] * n[j] + beta * (delta - n[i] * n[j])
            })
        });
        for p in 0..6 {
            for q in 0..6 {
                let mut sum = 0.0;
                for i in 0..3 {
                    for j in 0..3 {
                        sum += a[i][p] * s[i][j] * a[j][q];
                    }
                }
                m_nu[p][q] += sum;
            }
        }
        let nn = dot(n, n_ddot);
        let perp = sub(n_ddot, scale(nn, n));
        let f = add(
            scale(k / l, perp),
            scale(
                m2,
                add(
                    scale(l_ddot + upper_arm * nn, n),
                    scale(2.0 * upper_arm * l_dot / l, n_dot),
                ),
            ),
        );
        let perp_z = sub([0.0, 0.0, 1.0], scale(n[2], n));
        let gf = scale(
            g,
            add(
                scale((m1 * d1 + m2 * upper_arm) / l, perp_z),
                scale(m2 * n[2], n),
            ),
        );
        let (tf, tg) = (cross(arm, f), cross(arm, gf));
        for i in 0..3 {
            b_nu[i] += f[i];
            b_nu[3 + i] += tf[i];
            g_nu[i] += gf[i];
            g_nu[3 + i] += tg[i];
        }
        let u = cross(arm, n);
        let u_e = mat3_t_vec(&e, u);
        out.length[idx] = l;
        out.jacobian[idx] = [n[0], n[1], n[2], u_e[0], u_e[1], u_e[2]];
        out.leg_rate[idx] = l_dot;
        out.jdot_rate[idx] = l_ddot + dot(u, e_dot_rate);
    }
    // T = diag(I, E): M = TᵀM_νT, V·Ẋ = Tᵀ(M_ν·ṪẊ + b_ν), G = TᵀG_ν.
    let mut t = [[0.0; 6]; 6];
    for i in 0..3 {
        t[i][i] = 1.0;
        for j in 0..3 {
            t[3 + i][3 + j] = e[i][j];
        }
    }
    for p in 0..6 {
        for q in 0..6 {
            out.mass[p][q] = (0..6)
                .map(|a| t[a][p] * (0..6).map(|b| m_nu[a][b] * t[b][q]).sum::<f64>())
                .sum();
            out.gram[p][q] = (0..6)
                .map(|k| out.jacobian[k][p] * out.jacobian[k][q])
                .sum();
        }
    }
    let t_dot_rate = [0.0, 0.0, 0.0, e_dot_rate[0], e_dot_rate[1], e_dot_rate[2]];
    let m_tdot = mat6_vec(&m_nu, &t_dot_rate);
    let inner: [f64; 6] = std::array::from_fn(|i| m_tdot[i] + b_nu[i]);
    out.bias = mat6_t_vec(&t, &inner);
    out.gravity = mat6_t_vec(&t, &g_nu);
    out
}

/// `(M + Jᵀ·diag(leg_mass)·J)·Ẍ = Jᵀ·leg_force − V·Ẋ − G`.
fn reference_acceleration(t: &Terms, leg_force: &[f64; 6], leg_mass: &[f64; 6]) -> [f64; 6] {
    let mut a = t.mass;
    for p in 0..6 {
        for q in 0..6 {
            a[p][q] += (0..6)
                .map(|k| leg_mass[k] * t.jacobian[k][p] * t.jacobian[k][q])
                .sum::<f64>();
        }
    }
    let jf = mat6_t_vec(&t.jacobian, leg_force);
    let rhs: [f64; 6] = std::array::from_fn(|i| jf[i] - t.bias[i] - t.gravity[i]);
    solve(&a, &rhs).expect("M + JᵀDJ is positive definite")
}

/// Φ of eq. (19) and eq. (19) itself, then eq. (14).
fn reference_eq19(model: &Model, t: &Terms, current: &[f64; 6]) -> ([f64; 6], [f64; 6]) {
    let legs = model.leg_actuators();
    let phi: [f64; 6] = std::array::from_fn(|i| {
        legs[i].force_per_current_n_per_a * current[i]
            - legs[i].reflected_mass_kg * t.jdot_rate[i]
            - legs[i].reflected_damping_n_s_per_m * t.leg_rate[i]
    });
    let m = model.actuator().reflected_mass_kg;
    let acc = reference_acceleration(t, &phi, &[m; 6]);
    let j_acc = mat6_vec(&t.jacobian, &acc);
    (acc, std::array::from_fn(|i| phi[i] - m * j_acc[i]))
}

#[derive(Clone, Copy)]
struct State {
    pose: [f64; 6],
    rate: [f64; 6],
    current: [f64; 6],
}

/// `(Ẋ, Ẍ, İ)` (eqs. 2, 10, 19).
fn reference_derivative(model: &Model, s: &State, volts: &[f64; 6]) -> State {
    let params = model.params();
    let t = reference_terms(params, &s.pose, &s.rate);
    let (acc, _) = reference_eq19(model, &t, &s.current);
    let legs = model.leg_actuators();
    State {
        pose: s.rate,
        rate: acc,
        current: std::array::from_fn(|i| {
            (volts[i]
                - legs[i].resistance_ohm * s.current[i]
                - legs[i].back_emf_v_s_per_m * t.leg_rate[i])
                / legs[i].inductance_h
        }),
    }
}

fn axpy(s: &State, d: &State, h: f64) -> State {
    State {
        pose: std::array::from_fn(|i| s.pose[i] + h * d.pose[i]),
        rate: std::array::from_fn(|i| s.rate[i] + h * d.rate[i]),
        current: std::array::from_fn(|i| s.current[i] + h * d.current[i]),
    }
}

/// One plant step of `integrator` as documented in `Plant` (eqs. 16–20, RK4, exponential).
fn reference_step(
    model: &Model,
    integrator: Integrator,
    s: &State,
    volts: &[f64; 6],
    h: f64,
) -> State {
    match integrator {
        Integrator::Euler => axpy(s, &reference_derivative(model, s, volts), h),
        Integrator::Rk4 => {
            let k1 = reference_derivative(model, s, volts);
            let k2 = reference_derivative(model, &axpy(s, &k1, 0.5 * h), volts);
            let k3 = reference_derivative(model, &axpy(s, &k2, 0.5 * h), volts);
            let k4 = reference_derivative(model, &axpy(s, &k3, h), volts);
            let mut next = axpy(s, &k1, h / 6.0);
            next = axpy(&next, &k2, h / 3.0);
            next = axpy(&next, &k3, h / 3.0);
            axpy(&next, &k4, h / 6.0)
        }
        Integrator::Exponential => {
            let t = reference_terms(model.params(), &s.pose, &s.rate);
            let legs = model.leg_actuators();
            let a = h * legs[0].resistance_ohm / legs[0].inductance_h;
            let (decay, phi) = ((-a).exp(), (1.0 - (-a).exp()) / a);
            let mut force = [0.0; 6];
            let mut mass = [0.0; 6];
            for i in 0..6 {
                let c = &legs[i];
                let k = c.force_per_current_n_per_a;
                force[i] = k
                    * ((1.0 - phi) * (volts[i] - c.back_emf_v_s_per_m * t.leg_rate[i])
                        / c.resistance_ohm
                        + phi * s.current[i])
                    - c.reflected_mass_kg * t.jdot_rate[i]
                    - c.reflected_damping_n_s_per_m * t.leg_rate[i];
                mass[i] = c.reflected_mass_kg
                    + h * ((1.0 - phi) * k * c.back_emf_v_s_per_m / c.resistance_ohm
                        + c.reflected_damping_n_s_per_m);
            }
            let acc = reference_acceleration(&t, &force, &mass);
            let rate: [f64; 6] = std::array::from_fn(|i| s.rate[i] + h * acc[i]);
            let pose: [f64; 6] = std::array::from_fn(|i| s.pose[i] + h * rate[i]);
            let leg_rate = mat6_vec(&t.jacobian, &rate);
            let current = std::array::from_fn(|i| {
                let c = &legs[i];
                let steady = (volts[i] - c.back_emf_v_s_per_m * leg_rate[i]) / c.resistance_ohm;
                steady + (s.current[i] - steady) * decay
            });
            State {
                pose,
                rate,
                current,
            }
        }
    }
}

fn assert_close(what: &str, value: &[f64], reference: &[f64], tolerance: f64) {
    let d = max_rel_diff(value, reference);
    assert!(
        d <= tolerance,
        "{what}: relative difference {d:e} > {tolerance:e}\n  value     {value:?}\n  reference {reference:?}"
    );
}

/// A parameter set whose legs have different motors (the non-uniform JᵀDJ path).
fn params_with_leg_faults() -> Params {
    let mut params = Params::default();
    params.leg_motors.torque_constant_scale[2] = 0.7;
    params.leg_motors.extra_viscous_friction_nm_s_per_rad[4] = 3e-6;
    params
}

#[test]
fn terms_and_eq19_match_the_reference() {
    let params = Params::default();
    let model = Model::new(&params).unwrap();
    let mut random = Random(1);
    for _ in 0..500 {
        let pose = random.pose(&params);
        let rate = random.rate();
        let current = random.six([3.0; 6], [0.0; 6]);
        let t = model.terms(&pose, &rate);
        let r = reference_terms(&params, &pose, &rate);
        assert_close("L", &t.leg_length_m, &r.length, 1e-14);
        assert_close("L̇", &t.leg_rate_m_s, &r.leg_rate, 1e-13);
        assert_close("J̇Ẋ", &t.jacobian_dot_times_rate, &r.jdot_rate, 1e-12);
        assert_close("J", &flatten(&t.jacobian), &flatten(&r.jacobian), 1e-14);
        assert_close("JᵀJ", &flatten(&t.jacobian_gram), &flatten(&r.gram), 1e-14);
        assert_close("M", &flatten(&t.mass), &flatten(&r.mass), 1e-13);
        assert_close("V·Ẋ", &t.bias, &r.bias, 1e-12);
        assert_close("G", &t.gravity, &r.gravity, 1e-13);
        // Eq. (19): a 6×6 solve, so rounding grows with the condition number (about 1e3).
        let (acc, _) = reference_eq19(&model, &r, &current);
        let fast = model.pose_acceleration(&t, &current).unwrap();
        assert_close("Ẍ (eq. 19)", &fast, &acc, 1e-11);
    }
}

#[test]
fn plant_steps_and_outputs_match_the_reference() {
    for (params, integrator, h) in [
        (Params::default(), Integrator::Exponential, 1e-3),
        (params_with_leg_faults(), Integrator::Exponential, 1e-3),
        (Params::default(), Integrator::Euler, 1e-4),
        (Params::default(), Integrator::Rk4, 1e-4),
    ] {
        let model = Model::new(&params).unwrap();
        let mut random = Random(2);
        for _ in 0..150 {
            let pose = random.pose(&params);
            let rate = random.six([0.05, 0.05, 0.05, 0.2, 0.2, 0.2], [0.0; 6]);
            let mut plant = Plant::new(&params, integrator, h, pose, rate).unwrap();
            // One step to reach a state with currents, then the step that is compared.
            plant.step(&random.six([6.0; 6], [0.0; 6]), h).unwrap();
            let ps = plant.state().clone();
            let s = State {
                pose: ps.pose,
                rate: ps.pose_rate,
                current: ps.current_a,
            };
            let volts = random.six([6.0; 6], [0.0; 6]);
            let expected = reference_step(&model, integrator, &s, &volts, h);
            plant.step(&volts, h).unwrap();
            let got = plant.state();
            let name = integrator.name();
            assert_close(&format!("{name} X"), &got.pose, &expected.pose, 1e-13);
            // Ẋ changes by h·Ẍ with Ẍ from a solve: compare the change.
            let d_rate: [f64; 6] = std::array::from_fn(|i| got.pose_rate[i] - s.rate[i]);
            let d_expected: [f64; 6] = std::array::from_fn(|i| expected.rate[i] - s.rate[i]);
            assert_close(&format!("{name} ΔẊ"), &d_rate, &d_expected, 1e-10);
            assert_close(
                &format!("{name} I"),
                &got.current_a,
                &expected.current,
                1e-11,
            );
            // Outputs and stored energies at the new state.
            let t = reference_terms(&params, &got.pose, &got.pose_rate);
            let (_, force) = reference_eq19(&model, &t, &got.current_a);
            let out = plant.outputs();
            assert_close("outputs L", &out.leg_length_m, &t.length, 1e-14);
            assert_close("outputs L̇", &out.leg_rate_m_s, &t.leg_rate, 1e-12);
            assert_close("outputs F (eq. 14)", &out.actuator_force_n, &force, 1e-11);
            let energy = plant.energy();
            let m_rate = mat6_vec(&t.mass, &got.pose_rate);
            let kinetic = 0.5 * (0..6).map(|i| got.pose_rate[i] * m_rate[i]).sum::<f64>()
                + 0.5
                    * model.actuator().reflected_mass_kg
                    * t.leg_rate.iter().map(|v| v * v).sum::<f64>();
            assert_close("kinetic energy", &[energy.kinetic_j], &[kinetic], 1e-12);
            assert_close(
                "potential energy",
                &[energy.potential_j],
                &[model.potential_energy_j(&got.pose)],
                1e-13,
            );
        }
    }
}

#[test]
fn motor_force_needed_matches_the_reference() {
    for params in [Params::default(), params_with_leg_faults()] {
        let model = Model::new(&params).unwrap();
        let legs = model.leg_actuators();
        let mut random = Random(3);
        for _ in 0..500 {
            let pose = random.pose(&params);
            let rate = random.rate();
            let acc = random.six([5.0, 5.0, 5.0, 20.0, 20.0, 20.0], [0.0; 6]);
            let t = reference_terms(&params, &pose, &rate);
            // F = J^{-T}(MẌ + VẊ + G) + (M_a/K_a)(J̇Ẋ + JẌ) + (N_a/K_a)L̇.
            let m_acc = mat6_vec(&t.mass, &acc);
            let wrench: [f64; 6] = std::array::from_fn(|i| m_acc[i] + t.bias[i] + t.gravity[i]);
            let jt: M6 = std::array::from_fn(|i| std::array::from_fn(|j| t.jacobian[j][i]));
            let platform = solve(&jt, &wrench).unwrap();
            let j_acc = mat6_vec(&t.jacobian, &acc);
            let expected: [f64; 6] = std::array::from_fn(|i| {
                platform[i]
                    + legs[i].reflected_mass_kg * (t.jdot_rate[i] + j_acc[i])
                    + legs[i].reflected_damping_n_s_per_m * t.leg_rate[i]
            });
            let got = motor_force_needed_n(&model, &pose, &rate, &acc).unwrap();
            assert_close("motor force", &got, &expected, 1e-12);
        }
    }
}

/// The closest distance of two segments as first written (closest points, then their distance).
fn reference_segment_distance(a0: V3, a1: V3, b0: V3, b1: V3) -> f64 {
    let (da, db, r) = (sub(a1, a0), sub(b1, b0), sub(a0, b0));
    let (aa, bb, ab, ra, rb) = (
        dot(da, da),
        dot(db, db),
        dot(da, db),
        dot(da, r),
        dot(db, r),
    );
    let den = aa * bb - ab * ab;
    let mut s = if den > 1e-18 * aa * bb {
        ((ab * rb - ra * bb) / den).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = (ab * s + rb) / bb;
    if t < 0.0 {
        t = 0.0;
        s = (-ra / aa).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((ab - ra) / aa).clamp(0.0, 1.0);
    }
    let d = sub(add(a0, scale(s, da)), add(b0, scale(t, db)));
    dot(d, d).sqrt()
}

#[test]
fn pose_clearances_and_check_pose_match_the_reference() {
    let params = Params::default();
    let geometry = Geometry::from_params(&params);
    let mut random = Random(4);
    let mut violations = [0usize; 5];
    for sample in 0..3000 {
        // Wide poses (many violate something), limits varied around the defaults.
        let pose = random.six(
            [0.05, 0.05, 0.06, 0.3, 0.3, 0.8],
            [0.0, 0.0, 0.265, 0.0, 0.0, 0.0],
        );
        let limits = MechanismLimits {
            min_leg_axis_distance_m: random.uniform(0.0, 0.08),
            max_base_joint_angle_rad: random.uniform(0.4, 1.0),
            max_platform_joint_angle_rad: random.uniform(0.4, 1.0),
        };
        let c = pose_clearances(&geometry, &pose);
        // Reference: IK, an acos per joint angle, all 15 segment distances.
        let r = rotation_matrix(pose[3], pose[4], pose[5]);
        let normal = [r[0][2], r[1][2], r[2][2]];
        let mut top = [[0.0; 3]; 6];
        let mut length = [0.0; 6];
        let mut base_angle = [0.0; 6];
        let mut platform_angle = [0.0; 6];
        for leg in 0..6 {
            let b = geometry.base_joints_m[leg];
            let v = sub(
                add(
                    mat3_vec(&r, geometry.platform_joints_m[leg]),
                    [pose[0], pose[1], pose[2]],
                ),
                b,
            );
            length[leg] = dot(v, v).sqrt();
            let n = scale(1.0 / length[leg], v);
            base_angle[leg] = n[2].clamp(-1.0, 1.0).acos();
            platform_angle[leg] = dot(n, normal).clamp(-1.0, 1.0).acos();
            top[leg] = add(b, v);
        }
        let mut distances = Vec::new();
        for i in 0..6 {
            for j in i + 1..6 {
                let (bi, bj) = (geometry.base_joints_m[i], geometry.base_joints_m[j]);
                distances.push(((i, j), reference_segment_distance(bi, top[i], bj, top[j])));
            }
        }
        let closest = distances.iter().map(|d| d.1).fold(f64::INFINITY, f64::min);
        assert_close("L", &c.leg_length_m, &length, 1e-14);
        assert_close("base angles", &c.base_joint_angle_rad(), &base_angle, 1e-12);
        assert_close(
            "platform angles",
            &c.platform_joint_angle_rad(),
            &platform_angle,
            1e-12,
        );
        assert!(
            (c.closest_leg_distance_m - closest).abs() <= 1e-12 * closest.max(1e-3),
            "sample {sample}: closest {} vs {closest}",
            c.closest_leg_distance_m
        );
        let pair = distances.iter().find(|d| d.0 == c.closest_legs).unwrap();
        assert!((pair.1 - closest).abs() <= 1e-12 * closest.max(1e-3));
        let lowest = (0..6).fold((0, f64::INFINITY), |m, leg| {
            if top[leg][2] < m.1 {
                (leg, top[leg][2])
            } else {
                m
            }
        });
        assert_eq!(c.lowest_platform_joint, lowest);

        // check_pose: the first limit broken, in the documented order, from the reference.
        let near = |value: f64, limit: f64| (value - limit).abs() <= 1e-12 * limit.abs().max(1.0);
        let mut ambiguous = false;
        let mut expected: Option<PoseViolation> = None;
        let (min_m, max_m) = (params.leg.stroke_min_m, params.leg.stroke_max_m);
        if lowest.1 <= 0.0 {
            expected = Some(PoseViolation::BelowBase {
                leg: lowest.0,
                height_m: lowest.1,
            });
        }
        for leg in 0..6 {
            if expected.is_none() && !(length[leg] >= min_m && length[leg] <= max_m) {
                expected = Some(PoseViolation::Stroke {
                    leg,
                    length_m: length[leg],
                    min_m,
                    max_m,
                });
            }
            ambiguous |= near(length[leg], min_m) || near(length[leg], max_m);
        }
        for leg in 0..6 {
            let (base_max, platform_max) = (
                limits.max_base_joint_angle_rad,
                limits.max_platform_joint_angle_rad,
            );
            ambiguous |= near(base_angle[leg], base_max) || near(platform_angle[leg], platform_max);
            if expected.is_none() && base_angle[leg] > base_max {
                expected = Some(PoseViolation::BaseJointAngle {
                    leg,
                    angle_rad: base_angle[leg],
                    max_rad: base_max,
                });
            }
            if expected.is_none() && platform_angle[leg] > platform_max {
                expected = Some(PoseViolation::PlatformJointAngle {
                    leg,
                    angle_rad: platform_angle[leg],
                    max_rad: platform_max,
                });
            }
        }
        ambiguous |= near(closest, limits.min_leg_axis_distance_m);
        if expected.is_none() && closest < limits.min_leg_axis_distance_m {
            expected = Some(PoseViolation::LegClearance {
                legs: c.closest_legs,
                distance_m: closest,
                min_m: limits.min_leg_axis_distance_m,
            });
        }
        if ambiguous {
            continue;
        }
        let got = check_pose(&params, &geometry, &limits, &pose);
        match (&got, &expected) {
            (Ok(_), None) => violations[4] += 1,
            (Err(g), Some(e)) => {
                assert_eq!(
                    std::mem::discriminant(g),
                    std::mem::discriminant(e),
                    "{g} vs {e}"
                );
                let index = match (g, e) {
                    (
                        PoseViolation::BelowBase { leg: a, .. },
                        PoseViolation::BelowBase { leg: b, .. },
                    )
                    | (
                        PoseViolation::Stroke { leg: a, .. },
                        PoseViolation::Stroke { leg: b, .. },
                    ) => {
                        assert_eq!(a, b);
                        0
                    }
                    (
                        PoseViolation::BaseJointAngle {
                            leg: a,
                            angle_rad: x,
                            ..
                        },
                        PoseViolation::BaseJointAngle {
                            leg: b,
                            angle_rad: y,
                            ..
                        },
                    )
                    | (
                        PoseViolation::PlatformJointAngle {
                            leg: a,
                            angle_rad: x,
                            ..
                        },
                        PoseViolation::PlatformJointAngle {
                            leg: b,
                            angle_rad: y,
                            ..
                        },
                    ) => {
                        assert_eq!(a, b);
                        assert_close("violating angle", &[*x], &[*y], 1e-12);
                        1 + usize::from(matches!(g, PoseViolation::PlatformJointAngle { .. }))
                    }
                    (
                        PoseViolation::LegClearance { distance_m: x, .. },
                        PoseViolation::LegClearance { distance_m: y, .. },
                    ) => {
                        assert!((x - y).abs() <= 1e-12 * y.max(1e-3));
                        3
                    }
                    _ => unreachable!(),
                };
                violations[index] += 1;
            }
            _ => panic!("sample {sample}: check_pose gave {got:?}, the reference {expected:?}"),
        }
    }
    // The samples reach every kind of violation, so each comparison above was exercised.
    assert!(violations.iter().all(|&n| n > 20), "{violations:?}");
}
