//! Rigid-body dynamics of the platform and the two-part legs (eqs. 1–2) and the actuator model
//! (eqs. 8–14), combined as in eq. (19).
//!
//! Formulation: projected Newton–Euler in twist coordinates `ν = [Ṗ; ω] = T·Ẋ`,
//! `T = diag(I₃, E)`, then projected onto the pose rates: `M = TᵀM_νT`,
//! `V·Ẋ = Tᵀ(M_ν·ṪẊ + b_ν)`, `G = TᵀG_ν`.
//!
//! Each leg i has a platform-joint point `q_i = P + r_i` (`r_i = R p_i`) with velocity
//! `v_i = A_i ν`, `A_i = [I₃, −[r_i]×]`. The lower part's COM is `b_i + d₁n_i`, the upper part's
//! `b_i + (l_i − d₂)n_i`; both turn with `ω_leg = n_i × ṅ_i` and have only transverse inertia, so a
//! leg adds `A_iᵀ S_i A_i` to `M_ν` with
//! `S_i = m₂ n nᵀ + (K_i/l_i²)(I₃ − n nᵀ)`, `K_i = m₁d₁² + I₁ + I₂ + m₂(l_i − d₂)²`.

use crate::kinematics::{inverse_kinematics, orientation_terms, Geometry};
use crate::linalg::{
    add3, cholesky_solve6, cross3, dot3, mat3_t_vec, mat3_vec, mat6_t_diag_mat, mat6_t_mat,
    mat6_t_vec, mat6_vec, norm3, scale3, sub3, zero6, Mat3, Mat6, SingularMatrix, Vec3,
};
use crate::params::{ParamError, Params};

/// Constants of the actuator model (eqs. 9, 12, 14), derived from the parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorConstants {
    /// `K_a = p/(2πn)`, m/rad (eq. 12).
    pub k_a_m_per_rad: f64,
    /// `M_a = (2π/(n p))·(J_screw + n²J_motor)`, kg·m (eq. 12).
    pub m_a_kg_m: f64,
    /// `N_a = (2π/(n p))·(b_screw + n²b_motor)`, N·s (eq. 12).
    pub n_a_n_s: f64,
    /// `M_a/K_a`: rotor and screw inertia reflected onto the leg, kg.
    pub reflected_mass_kg: f64,
    /// `N_a/K_a`: motor and screw friction reflected onto the leg, N·s/m.
    pub reflected_damping_n_s_per_m: f64,
    /// `K_t/K_a`: leg force per ampere, N/A (eq. 14).
    pub force_per_current_n_per_a: f64,
    /// `2πn/p`: motor angle per leg length, rad/m (eq. 9).
    pub motor_rad_per_m: f64,
    /// `K_b·2πn/p`: back-EMF per leg speed, V·s/m (eq. 10).
    pub back_emf_v_s_per_m: f64,
    /// `(K_b − K_t)·2πn/p`, V·s/m: the datasheet mismatch of K_b and K_t (energy ledger).
    pub emf_mismatch_v_s_per_m: f64,
    /// Terminal resistance R, Ω.
    pub resistance_ohm: f64,
    /// Terminal inductance L, H.
    pub inductance_h: f64,
}

impl ActuatorConstants {
    /// Derive the constants of the nominal motor (`params.motor`, without the per-leg
    /// deviations of `params.leg_motors`).
    pub fn from_params(params: &Params) -> ActuatorConstants {
        ActuatorConstants::derive(params, 1.0, 0.0)
    }

    /// Derive the constants of leg `leg` (0..6): the nominal motor with that leg's
    /// `leg_motors` deviations (K_t and K_b scaled together, extra motor friction).
    pub fn for_leg(params: &Params, leg: usize) -> ActuatorConstants {
        let deviations = &params.leg_motors;
        ActuatorConstants::derive(
            params,
            deviations.torque_constant_scale[leg],
            deviations.extra_viscous_friction_nm_s_per_rad[leg],
        )
    }

    fn derive(
        params: &Params,
        torque_constant_scale: f64,
        extra_motor_friction_nm_s_per_rad: f64,
    ) -> ActuatorConstants {
        let two_pi = 2.0 * std::f64::consts::PI;
        let n = params.drive.gear_ratio;
        let p = params.screw.lead_m;
        let k_a = p / (two_pi * n);
        let m_a = two_pi / (n * p)
            * (params.screw.inertia_kg_m2 + n * n * params.motor.rotor_inertia_kg_m2);
        let motor_friction =
            params.motor.viscous_friction_nm_s_per_rad + extra_motor_friction_nm_s_per_rad;
        let n_a = two_pi / (n * p)
            * (params.screw.viscous_friction_nm_s_per_rad + n * n * motor_friction);
        let k_t = torque_constant_scale * params.motor.torque_constant_nm_per_a;
        let k_b = torque_constant_scale * params.motor.back_emf_constant_v_s_per_rad;
        ActuatorConstants {
            k_a_m_per_rad: k_a,
            m_a_kg_m: m_a,
            n_a_n_s: n_a,
            reflected_mass_kg: m_a / k_a,
            reflected_damping_n_s_per_m: n_a / k_a,
            force_per_current_n_per_a: k_t / k_a,
            motor_rad_per_m: two_pi * n / p,
            back_emf_v_s_per_m: k_b * two_pi * n / p,
            emf_mismatch_v_s_per_m: (k_b - k_t) * (two_pi * n / p),
            resistance_ohm: params.motor.resistance_ohm,
            inductance_h: params.motor.inductance_h,
        }
    }

    /// Electrical time constant `L/R`, s.
    pub fn electrical_time_constant_s(&self) -> f64 {
        self.inductance_h / self.resistance_ohm
    }

    /// Damping of a leg whose motor terminals are shorted (0 V) in steady state, N·s/m:
    /// `(K_t K_b/R)·(2πn/p)² + N_a/K_a`.
    pub fn short_circuit_damping_n_s_per_m(&self) -> f64 {
        self.force_per_current_n_per_a * self.back_emf_v_s_per_m / self.resistance_ohm
            + self.reflected_damping_n_s_per_m
    }
}

/// Everything the equations of motion need at one `(X, Ẋ)`, in pose coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicsTerms {
    /// Leg lengths `|L_i|`, m (eq. 7).
    pub leg_length_m: [f64; 6],
    /// Leg unit vectors `n_i = L_i/|L_i|`, base frame.
    pub leg_unit: [Vec3; 6],
    /// `J`, eq. (5).
    pub jacobian: Mat6,
    /// `JᵀJ` (the reflected actuator inertia and damping act through it in eq. 19).
    pub jacobian_gram: Mat6,
    /// `L̇ = J·Ẋ`, m/s (eq. 5, 20).
    pub leg_rate_m_s: [f64; 6],
    /// `J̇·Ẋ`, m/s² (eq. 6).
    pub jacobian_dot_times_rate: [f64; 6],
    /// `M(X)` of the platform and the legs (without the reflected rotor inertia), eq. (1).
    pub mass: Mat6,
    /// `V(X,Ẋ)·Ẋ`, eq. (1).
    pub bias: [f64; 6],
    /// `G(X)`, eq. (1).
    pub gravity: [f64; 6],
}

/// The plant's immutable description: parameters plus derived geometry and constants.
///
/// Each leg has its own actuator constants (`params.leg_motors` may weaken one motor); they
/// differ only in `K_t`, `K_b` and the friction, so the reflected inertia `M_a/K_a`, `R` and
/// `L` are the same on every leg.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    params: Params,
    geometry: Geometry,
    actuator: ActuatorConstants,
    leg_actuators: [ActuatorConstants; 6],
}

impl Model {
    /// Validate `params` and derive the geometry and the actuator constants.
    pub fn new(params: &Params) -> Result<Model, ParamError> {
        params.validate()?;
        Ok(Model::new_unvalidated(params))
    }

    pub(crate) fn new_unvalidated(params: &Params) -> Model {
        Model {
            params: params.clone(),
            geometry: Geometry::from_params(params),
            actuator: ActuatorConstants::from_params(params),
            leg_actuators: std::array::from_fn(|leg| ActuatorConstants::for_leg(params, leg)),
        }
    }

    /// The parameter set.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The joint layout.
    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// The constants of the nominal actuator (`params.motor`, no per-leg deviations). Its
    /// `M_a/K_a`, `R`, `L` and `2πn/p` hold for every leg.
    pub fn actuator(&self) -> &ActuatorConstants {
        &self.actuator
    }

    /// The constants of each leg's actuator, with `params.leg_motors` applied (index 0..6).
    pub fn leg_actuators(&self) -> &[ActuatorConstants; 6] {
        &self.leg_actuators
    }

    /// Leg-length resolution of the encoders, `lead/(n·counts)`, m.
    pub fn encoder_resolution_m(&self) -> f64 {
        self.params.screw.lead_m
            / (self.params.drive.gear_ratio
                * f64::from(self.params.drive.encoder_counts_per_motor_rev))
    }

    /// What an incremental encoder homed at the retracted end (`stroke_min_m`) reports: the
    /// length rounded down to a whole count.
    pub fn measured_leg_length_m(&self, length_m: f64) -> f64 {
        let resolution = self.encoder_resolution_m();
        let zero = self.params.leg.stroke_min_m;
        zero + ((length_m - zero) / resolution).floor() * resolution
    }

    /// `M(X)`, eq. (1): platform and two-part legs, without the reflected rotor inertia.
    pub fn mass_matrix(&self, pose: &[f64; 6]) -> Mat6 {
        self.terms(pose, &[0.0; 6]).mass
    }

    /// `V(X,Ẋ)·Ẋ`, eq. (1): Coriolis and centrifugal generalized forces.
    pub fn bias_vector(&self, pose: &[f64; 6], pose_rate: &[f64; 6]) -> [f64; 6] {
        self.terms(pose, pose_rate).bias
    }

    /// `G(X) = ∂U/∂X`, eq. (1).
    pub fn gravity_vector(&self, pose: &[f64; 6]) -> [f64; 6] {
        self.terms(pose, &[0.0; 6]).gravity
    }

    /// Gravitational potential energy of the platform and the legs (zero at the base plane), J.
    pub fn potential_energy_j(&self, pose: &[f64; 6]) -> f64 {
        let legs = inverse_kinematics(&self.geometry, pose);
        self.potential_energy_from_legs_j(pose[2], &legs.length_m, &legs.unit)
    }

    /// [`Model::potential_energy_j`] from the platform height and the legs' lengths and unit
    /// vectors (eq. 7) when they are already known, J.
    pub fn potential_energy_from_legs_j(
        &self,
        platform_z_m: f64,
        leg_length_m: &[f64; 6],
        leg_unit: &[Vec3; 6],
    ) -> f64 {
        let leg = &self.params.leg;
        let mut height_mass = self.params.platform.mass_kg * platform_z_m;
        for i in 0..6 {
            let n_z = leg_unit[i][2];
            let base_z = self.geometry.base_joints_m[i][2];
            height_mass += leg.lower_mass_kg * (base_z + leg.lower_com_from_base_joint_m * n_z);
            height_mass += leg.upper_mass_kg
                * (base_z + (leg_length_m[i] - leg.upper_com_from_platform_joint_m) * n_z);
        }
        self.params.gravity_m_s2 * height_mass
    }

    /// Kinetic energy `½ẊᵀMẊ` of the platform and the legs (no rotors), J.
    pub fn rigid_body_kinetic_energy_j(&self, pose: &[f64; 6], pose_rate: &[f64; 6]) -> f64 {
        let m = self.mass_matrix(pose);
        0.5 * crate::linalg::dot6(pose_rate, &mat6_vec(&m, pose_rate))
    }

    /// Kinetic energy of the rotors and screws, `½(M_a/K_a)·Σ L̇_i²`, J.
    pub fn rotor_kinetic_energy_j(&self, leg_rate_m_s: &[f64; 6]) -> f64 {
        0.5 * self.actuator.reflected_mass_kg * leg_rate_m_s.iter().map(|v| v * v).sum::<f64>()
    }

    /// `M`, `V·Ẋ`, `G`, `J`, `JᵀJ`, `J̇·Ẋ`, `L`, `L̇` at one state. Allocates nothing.
    pub fn terms(&self, pose: &[f64; 6], pose_rate: &[f64; 6]) -> DynamicsTerms {
        let mut out = DynamicsTerms {
            leg_length_m: [0.0; 6],
            leg_unit: [[0.0; 3]; 6],
            jacobian: zero6(),
            jacobian_gram: zero6(),
            leg_rate_m_s: [0.0; 6],
            jacobian_dot_times_rate: [0.0; 6],
            mass: zero6(),
            bias: [0.0; 6],
            gravity: [0.0; 6],
        };
        self.terms_into(pose, pose_rate, &mut out);
        out
    }

    /// [`Model::terms`] written into `out` (every field), so that a caller that keeps the terms
    /// of its state does not copy them around.
    pub fn terms_into(&self, pose: &[f64; 6], pose_rate: &[f64; 6], out: &mut DynamicsTerms) {
        let params = &self.params;
        let leg = &params.leg;
        let g = params.gravity_m_s2;
        // Ṫ·Ẋ = [0; Ė·Θ̇]: angular acceleration at zero Euler-angle acceleration.
        let (rotation, e, e_dot_rate) = orientation_terms(pose, pose_rate);
        let omega = mat3_vec(&e, [pose_rate[3], pose_rate[4], pose_rate[5]]);
        let position = [pose[0], pose[1], pose[2]];
        let velocity = [pose_rate[0], pose_rate[1], pose_rate[2]];

        // Twist-space blocks: m_tw = [[tl, tr], [trᵀ, br]], b_tw = [b_lin; b_ang], g_tw likewise.
        let mut tl: Mat3 = [[0.0; 3]; 3];
        let mut tr: Mat3 = [[0.0; 3]; 3];
        // Starts as the platform's world inertia; the legs' share is added after their loop.
        let mut br: Mat3 = [[0.0; 3]; 3];
        let mut b_lin = [0.0; 3];
        let mut b_ang = [0.0; 3];
        let mut g_lin = [0.0; 3];
        let mut g_ang = [0.0; 3];

        // Platform: mass at the origin, inertia R·diag(I)·Rᵀ, gyroscopic term ω × I_w ω.
        let m_p = params.platform.mass_kg;
        let inertia = [
            params.platform.inertia_xx_kg_m2,
            params.platform.inertia_yy_kg_m2,
            params.platform.inertia_zz_kg_m2,
        ];
        for i in 0..3 {
            for j in 0..3 {
                br[i][j] = (0..3)
                    .map(|k| rotation[i][k] * inertia[k] * rotation[j][k])
                    .sum();
            }
        }
        b_ang = add3(b_ang, cross3(omega, mat3_vec(&br, omega)));
        g_lin[2] += m_p * g;

        // Leg contributions to the mass blocks (upper triangles of the symmetric sums).
        let mut sum_beta = 0.0;
        let mut sum_beta_arm = [0.0; 3];
        let mut sum_beta_arm_sq = 0.0;
        let mut sum_beta_arm_arm: Mat3 = [[0.0; 3]; 3];
        let mut sum_nn: Mat3 = [[0.0; 3]; 3];
        let mut sum_nu: Mat3 = [[0.0; 3]; 3];
        let mut sum_uu: Mat3 = [[0.0; 3]; 3];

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
        for idx in 0..6 {
            let arm = mat3_vec(&rotation, self.geometry.platform_joints_m[idx]);
            let leg_vector = sub3(add3(arm, position), self.geometry.base_joints_m[idx]);
            let l = norm3(leg_vector);
            let n = scale3(1.0 / l, leg_vector);
            // Velocity of the platform joint and the leg's length rate, axis rate (eq. 5).
            let v = add3(velocity, cross3(omega, arm));
            let l_dot = dot3(n, v);
            let n_dot = scale3(1.0 / l, sub3(v, scale3(l_dot, n)));
            // Accelerations at ν̇ = 0 (the velocity-product part).
            let a_joint = cross3(omega, cross3(omega, arm));
            let l_ddot = (dot3(v, v) - l_dot * l_dot) / l + dot3(n, a_joint);
            let n_ddot = scale3(
                1.0 / l,
                sub3(sub3(a_joint, scale3(2.0 * l_dot, n_dot)), scale3(l_ddot, n)),
            );
            let upper_arm = l - d2;
            let k = m1 * d1 * d1 + i1 + i2 + m2 * upper_arm * upper_arm;
            let beta = k / (l * l);
            let along = m2 - beta;
            let u = cross3(arm, n);
            // M_ν += β·AᵀA + (m₂ − β)·j jᵀ with j = [n; r × n],
            // AᵀA = [[I, −[r]×], [[r]×, |r|²I − r rᵀ]]; accumulated as sums, assembled below.
            let along_n = scale3(along, n);
            let along_u = scale3(along, u);
            let beta_arm = scale3(beta, arm);
            sum_beta += beta;
            sum_beta_arm = add3(sum_beta_arm, beta_arm);
            sum_beta_arm_sq += beta * dot3(arm, arm);
            for i in 0..3 {
                for j in i..3 {
                    sum_nn[i][j] += along_n[i] * n[j];
                    sum_uu[i][j] += along_u[i] * u[j];
                    sum_beta_arm_arm[i][j] += beta_arm[i] * arm[j];
                }
                for j in 0..3 {
                    sum_nu[i][j] += along_n[i] * u[j];
                }
            }
            // Velocity-product force at the joint (see module docs).
            let n_dot_n_ddot = dot3(n, n_ddot);
            let perp_n_ddot = sub3(n_ddot, scale3(n_dot_n_ddot, n));
            let f = add3(
                scale3(k / l, perp_n_ddot),
                scale3(
                    m2,
                    add3(
                        scale3(l_ddot + upper_arm * n_dot_n_ddot, n),
                        scale3(2.0 * upper_arm * l_dot / l, n_dot),
                    ),
                ),
            );
            b_lin = add3(b_lin, f);
            b_ang = add3(b_ang, cross3(arm, f));
            // Gravity force at the joint: ∂U_leg/∂q.
            let perp_z = sub3([0.0, 0.0, 1.0], scale3(n[2], n));
            let gf = scale3(
                g,
                add3(
                    scale3((m1 * d1 + m2 * upper_arm) / l, perp_z),
                    scale3(m2 * n[2], n),
                ),
            );
            g_lin = add3(g_lin, gf);
            g_ang = add3(g_ang, cross3(arm, gf));

            let u_e = mat3_t_vec(&e, u);
            out.leg_length_m[idx] = l;
            out.leg_unit[idx] = n;
            out.jacobian[idx] = [n[0], n[1], n[2], u_e[0], u_e[1], u_e[2]];
            out.leg_rate_m_s[idx] = l_dot;
            // J̇Ẋ = J̇_ν ν + J_ν ṪẊ, and J_ν ṪẊ = u·(Ė Θ̇).
            out.jacobian_dot_times_rate[idx] = l_ddot + dot3(u, e_dot_rate);
        }

        // Twist-space mass blocks: tl = (m_p + Σβ)I + Σ(m₂−β)nnᵀ,
        // tr = −[Σβr]× + Σ(m₂−β)n uᵀ, br = I_w + Σβ|r|²I − Σβ r rᵀ + Σ(m₂−β)u uᵀ.
        let c = sum_beta_arm;
        let neg_skew = [[0.0, c[2], -c[1]], [-c[2], 0.0, c[0]], [c[1], -c[0], 0.0]];
        for i in 0..3 {
            for j in 0..3 {
                let (a, b) = if j >= i { (i, j) } else { (j, i) };
                let delta = if i == j { 1.0 } else { 0.0 };
                tl[i][j] = delta * (m_p + sum_beta) + sum_nn[a][b];
                tr[i][j] = neg_skew[i][j] + sum_nu[i][j];
                br[i][j] += delta * sum_beta_arm_sq - sum_beta_arm_arm[a][b] + sum_uu[a][b];
            }
        }

        // Pose coordinates: M = TᵀM_νT, V·Ẋ = Tᵀ(M_ν ṪẊ + b_ν), G = TᵀG_ν.
        for i in 0..3 {
            for j in 0..3 {
                let tr_e: f64 = (0..3).map(|k| tr[i][k] * e[k][j]).sum();
                out.mass[i][j] = tl[i][j];
                out.mass[i][3 + j] = tr_e;
                out.mass[3 + j][i] = tr_e;
                out.mass[3 + i][3 + j] = (0..3)
                    .map(|a| e[a][i] * (0..3).map(|b| br[a][b] * e[b][j]).sum::<f64>())
                    .sum();
            }
        }
        let bias_lin = add3(b_lin, mat3_vec(&tr, e_dot_rate));
        let bias_ang = mat3_t_vec(&e, add3(b_ang, mat3_vec(&br, e_dot_rate)));
        let grav_ang = mat3_t_vec(&e, g_ang);
        out.bias[..3].copy_from_slice(&bias_lin);
        out.bias[3..].copy_from_slice(&bias_ang);
        out.gravity[..3].copy_from_slice(&g_lin);
        out.gravity[3..].copy_from_slice(&grav_ang);
        out.jacobian_gram = mat6_t_mat(&out.jacobian);
    }

    /// Solve `(M + Jᵀ·diag(m_leg)·J)·Ẍ = Jᵀ·leg_force − V·Ẋ − G` for Ẍ (`m_leg`: the mass
    /// each leg adds along its axis).
    pub(crate) fn solve_acceleration(
        &self,
        terms: &DynamicsTerms,
        leg_force_n: &[f64; 6],
        leg_mass_kg: &[f64; 6],
    ) -> Result<[f64; 6], SingularMatrix> {
        let mut a = terms.mass;
        // Equal legs (the usual case): the JᵀJ the terms already hold, scaled.
        let uniform = leg_mass_kg.iter().all(|&m| m == leg_mass_kg[0]);
        let jtdj = if uniform {
            terms
                .jacobian_gram
                .map(|row| row.map(|v| leg_mass_kg[0] * v))
        } else {
            mat6_t_diag_mat(&terms.jacobian, leg_mass_kg)
        };
        for (row, jrow) in a.iter_mut().zip(jtdj.iter()) {
            for (v, w) in row.iter_mut().zip(jrow.iter()) {
                *v += w;
            }
        }
        let generalized = mat6_t_vec(&terms.jacobian, leg_force_n);
        let mut rhs = [0.0; 6];
        for i in 0..6 {
            rhs[i] = generalized[i] - terms.bias[i] - terms.gravity[i];
        }
        cholesky_solve6(&a, &rhs)
    }

    /// The part of the leg force that does not depend on Ẍ (Φ of eq. 19):
    /// `Φ = (K_t/K_a)·I − (M_a/K_a)·J̇Ẋ − (N_a/K_a)·L̇`.
    ///
    /// The paper prints the middle term of Φ as `(M_a/K_a)·J_k·Ẋ_k`; it must read
    /// `(M_a/K_a)·J̇_k·Ẋ_k`: with `L̈ = J̇Ẋ + JẌ` (eq. 6), the `J·Ẍ` part of `L̈` is what Ψ
    /// carries (`Ψ = I + M⁻¹(M_a/K_a)JᵀJ`), so only `J̇·Ẋ` is left for Φ.
    pub fn leg_force_without_acceleration(
        &self,
        terms: &DynamicsTerms,
        current_a: &[f64; 6],
    ) -> [f64; 6] {
        let mut phi = [0.0; 6];
        for (i, a) in self.leg_actuators.iter().enumerate() {
            phi[i] = a.force_per_current_n_per_a * current_a[i]
                - a.reflected_mass_kg * terms.jacobian_dot_times_rate[i]
                - a.reflected_damping_n_s_per_m * terms.leg_rate_m_s[i];
        }
        phi
    }

    /// Eq. (19): `Ẍ = Ψ⁻¹M⁻¹(JᵀΦ − V·Ẋ − G)`, computed as the equivalent SPD solve
    /// `(M + (M_a/K_a)·JᵀJ)·Ẍ = JᵀΦ − V·Ẋ − G` (since `M·Ψ = M + (M_a/K_a)JᵀJ`).
    pub fn pose_acceleration(
        &self,
        terms: &DynamicsTerms,
        current_a: &[f64; 6],
    ) -> Result<[f64; 6], SingularMatrix> {
        let phi = self.leg_force_without_acceleration(terms, current_a);
        self.solve_acceleration(terms, &phi, &[self.actuator.reflected_mass_kg; 6])
    }

    /// Eq. (14): `F = (K_t/K_a)·I − (M_a/K_a)·L̈ − (N_a/K_a)·L̇` with `L̈ = J̇Ẋ + JẌ` (eq. 6).
    pub fn actuator_force_n(
        &self,
        terms: &DynamicsTerms,
        current_a: &[f64; 6],
        pose_acceleration: &[f64; 6],
    ) -> [f64; 6] {
        let phi = self.leg_force_without_acceleration(terms, current_a);
        let j_xddot = mat6_vec(&terms.jacobian, pose_acceleration);
        let mut force = [0.0; 6];
        for i in 0..6 {
            force[i] = phi[i] - self.actuator.reflected_mass_kg * j_xddot[i];
        }
        force
    }

    /// Eq. (10) for leg `leg` (0..6): `İ = V/L − (R/L)·I − (K_b·2πn/(L p))·L̇`.
    pub fn current_rate_a_s(
        &self,
        leg: usize,
        voltage_v: f64,
        current_a: f64,
        leg_rate_m_s: f64,
    ) -> f64 {
        let a = &self.leg_actuators[leg];
        (voltage_v - a.resistance_ohm * current_a - a.back_emf_v_s_per_m * leg_rate_m_s)
            / a.inductance_h
    }
}
