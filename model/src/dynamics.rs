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
    add3, cross3, dot3, mat3_vec, mat6_t_vec, mat6_vec, norm3, scale3, sub3, zero6, Ldlt6, Mat3,
    Mat6, SingularMatrix, Vec3,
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

/// [`Model`]'s inverse dynamics at one `(X, Ẋ, Ẍ)` (eqs. 1, 5, 6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct InverseDynamics {
    /// `M·Ẍ + V·Ẋ + G`, eq. (1).
    pub generalized_force: [f64; 6],
    /// `J`, eq. (5).
    pub jacobian: Mat6,
    /// `L̇ = J·Ẋ`, m/s.
    pub leg_rate_m_s: [f64; 6],
    /// `L̈ = J̇·Ẋ + J·Ẍ`, m/s² (eq. 6).
    pub leg_acceleration_m_s2: [f64; 6],
}

/// The leg constants [`LegTerms::new`] needs.
struct LegInertia {
    upper_mass_kg: f64,
    upper_com_from_platform_joint_m: f64,
    /// `m₁d₁² + I₁ + I₂`, the part of `K_i` that does not depend on the length, kg·m².
    fixed_inertia_kg_m2: f64,
    /// `m₁d₁`, kg·m.
    lower_moment_kg_m: f64,
    gravity_m_s2: f64,
}

/// Eq. (7) for all six legs: `r_i = R·p_i`, `L_i = r_i + P − b_i`, `l_i`, `1/l_i`. The six
/// square roots and divisions are done together so that they overlap instead of each
/// leg waiting for its own (they are the longest latencies of a leg's terms).
struct LegVectors {
    arm: [Vec3; 6],
    leg_vector: [Vec3; 6],
    length: [f64; 6],
    inverse_length: [f64; 6],
}

impl LegVectors {
    #[inline(always)]
    fn new(geometry: &Geometry, rotation: &Mat3, position: Vec3) -> LegVectors {
        let mut out = LegVectors {
            arm: [[0.0; 3]; 6],
            leg_vector: [[0.0; 3]; 6],
            length: [0.0; 6],
            inverse_length: [0.0; 6],
        };
        for leg in 0..6 {
            let arm = mat3_vec(rotation, geometry.platform_joints_m[leg]);
            out.arm[leg] = arm;
            out.leg_vector[leg] = sub3(add3(arm, position), geometry.base_joints_m[leg]);
        }
        for leg in 0..6 {
            out.length[leg] = norm3(out.leg_vector[leg]);
        }
        for leg in 0..6 {
            out.inverse_length[leg] = 1.0 / out.length[leg];
        }
        out
    }
}

/// One leg at one `(X, Ẋ)`: eq. (7), its rates (eq. 5), and the forces it puts on its platform
/// joint at zero twist acceleration (see the module docs).
struct LegTerms {
    /// `r_i = R·p_i`, m.
    arm: Vec3,
    /// `l_i`, m.
    length_m: f64,
    /// `n_i`.
    unit: Vec3,
    /// `u_i = r_i × n_i`, m.
    moment_arm: Vec3,
    /// `l̇_i = n_i·v_i`, m/s.
    length_rate_m_s: f64,
    /// `l̈_i` at `ν̇ = 0`, m/s².
    velocity_acceleration_m_s2: f64,
    /// `β_i = K_i/l_i²`, kg.
    beta: f64,
    /// Velocity-product force at the joint, N.
    velocity_force_n: Vec3,
    /// `∂U_leg/∂q_i`, N.
    gravity_force_n: Vec3,
}

impl LegTerms {
    #[inline(always)]
    fn new(
        inertia: &LegInertia,
        vectors: &LegVectors,
        leg: usize,
        velocity: Vec3,
        omega: Vec3,
    ) -> LegTerms {
        let (m2, d2) = (
            inertia.upper_mass_kg,
            inertia.upper_com_from_platform_joint_m,
        );
        let (arm, l, inv_l) = (
            vectors.arm[leg],
            vectors.length[leg],
            vectors.inverse_length[leg],
        );
        let n = scale3(inv_l, vectors.leg_vector[leg]);
        // Velocity of the platform joint and the leg's length rate, axis rate (eq. 5).
        let arm_rate = cross3(omega, arm);
        let v = add3(velocity, arm_rate);
        let l_dot = dot3(n, v);
        let n_dot = scale3(inv_l, sub3(v, scale3(l_dot, n)));
        // Accelerations at ν̇ = 0 (the velocity-product part).
        let a_joint = cross3(omega, arm_rate);
        let l_ddot = (dot3(v, v) - l_dot * l_dot) * inv_l + dot3(n, a_joint);
        let n_ddot = scale3(
            inv_l,
            sub3(sub3(a_joint, scale3(2.0 * l_dot, n_dot)), scale3(l_ddot, n)),
        );
        let upper_arm = l - d2;
        let k = inertia.fixed_inertia_kg_m2 + m2 * upper_arm * upper_arm;
        let k_over_l = k * inv_l;
        let beta = k_over_l * inv_l;
        // f = (K/l)(n̈ − (n·n̈)n) + m₂((l̈ + (l − d₂)(n·n̈))n + 2(l − d₂)(l̇/l)ṅ).
        let n_dot_n_ddot = dot3(n, n_ddot);
        let velocity_force_n = add3(
            scale3(k_over_l, n_ddot),
            add3(
                scale3(
                    m2 * (l_ddot + upper_arm * n_dot_n_ddot) - k_over_l * n_dot_n_ddot,
                    n,
                ),
                scale3(2.0 * m2 * upper_arm * l_dot * inv_l, n_dot),
            ),
        );
        // Gravity: g·((m₁d₁ + m₂(l − d₂))/l·(e_z − n_z n) + m₂n_z n).
        let g = inertia.gravity_m_s2;
        let lever = (inertia.lower_moment_kg_m + m2 * upper_arm) * inv_l;
        let gravity_force_n = add3([0.0, 0.0, g * lever], scale3(g * n[2] * (m2 - lever), n));
        LegTerms {
            arm,
            length_m: l,
            unit: n,
            moment_arm: cross3(arm, n),
            length_rate_m_s: l_dot,
            velocity_acceleration_m_s2: l_ddot,
            beta,
            velocity_force_n,
            gravity_force_n,
        }
    }
}

/// `M + Jᵀ·diag(m_leg)·J`, the matrix of eq. (19) and of the exponential integrator (`m_leg`:
/// the mass each leg adds along its axis), entry by entry.
struct LoadedMass<'a> {
    terms: &'a DynamicsTerms,
    leg_mass_kg: &'a [f64; 6],
    equal_legs: bool,
}

impl<'a> LoadedMass<'a> {
    #[inline(always)]
    fn new(terms: &'a DynamicsTerms, leg_mass_kg: &'a [f64; 6]) -> Self {
        LoadedMass {
            terms,
            leg_mass_kg,
            equal_legs: leg_mass_kg.iter().all(|&m| m == leg_mass_kg[0]),
        }
    }

    #[inline(always)]
    fn entry(&self, i: usize, j: usize) -> f64 {
        let (terms, leg_mass_kg) = (self.terms, self.leg_mass_kg);
        if self.equal_legs {
            // Equal legs (the usual case): the JᵀJ the terms already hold, scaled.
            terms.mass[i][j] + leg_mass_kg[0] * terms.jacobian_gram[i][j]
        } else {
            let jacobian = &terms.jacobian;
            let jtdj: f64 = (0..6)
                .map(|k| leg_mass_kg[k] * jacobian[k][i] * jacobian[k][j])
                .sum();
            terms.mass[i][j] + jtdj
        }
    }
}

/// `Jᵀ·leg_force − V·Ẋ − G`, the right-hand side of [`Model::solve_acceleration`].
#[inline(always)]
fn acceleration_rhs(terms: &DynamicsTerms, leg_force_n: &[f64; 6]) -> [f64; 6] {
    let generalized = mat6_t_vec(&terms.jacobian, leg_force_n);
    let mut rhs = [0.0; 6];
    for i in 0..6 {
        rhs[i] = generalized[i] - terms.bias[i] - terms.gravity[i];
    }
    rhs
}

/// `x.floor()`, bit for bit (signed zeros included), without the libm call baseline x86-64
/// makes for it: below 2⁵² in magnitude, truncation through `i64` is exact.
#[inline]
fn floor(x: f64) -> f64 {
    const EXACT_BELOW: f64 = 4_503_599_627_370_496.0; // 2^52
    if x.abs() < EXACT_BELOW {
        let truncated = (x as i64 as f64).copysign(x);
        if truncated > x {
            truncated - 1.0
        } else {
            truncated
        }
    } else {
        // Whole already, infinite or NaN.
        x.floor()
    }
}

/// `Eᵀ·v` for `E = [[e00, e01, 0], [e10, e11, 0], [e20, 0, 1]]` ([`euler_rate_matrix`]'s
/// structure; the zeros are skipped).
///
/// [`euler_rate_matrix`]: crate::kinematics::euler_rate_matrix
fn euler_rate_t_vec(e: &Mat3, v: Vec3) -> Vec3 {
    [
        e[0][0] * v[0] + e[1][0] * v[1] + e[2][0] * v[2],
        e[0][1] * v[0] + e[1][1] * v[1],
        v[2],
    ]
}

/// `m·E` for `E` of [`euler_rate_t_vec`]'s structure.
fn mat3_euler_rate(m: &Mat3, e: &Mat3) -> Mat3 {
    m.map(|row| {
        [
            row[0] * e[0][0] + row[1] * e[1][0] + row[2] * e[2][0],
            row[0] * e[0][1] + row[1] * e[1][1],
            row[2],
        ]
    })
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
    /// [`Model::encoder_resolution_m`], computed once (the encoders are read every period).
    encoder_resolution_m: f64,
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
            encoder_resolution_m: params.screw.lead_m
                / (params.drive.gear_ratio * f64::from(params.drive.encoder_counts_per_motor_rev)),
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
        self.encoder_resolution_m
    }

    /// What an incremental encoder homed at the retracted end (`stroke_min_m`) reports: the
    /// length rounded down to a whole count.
    pub fn measured_leg_length_m(&self, length_m: f64) -> f64 {
        let resolution = self.encoder_resolution_m();
        let zero = self.params.leg.stroke_min_m;
        zero + floor((length_m - zero) / resolution) * resolution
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

    /// The leg masses and inertias as [`LegTerms::new`] uses them.
    fn leg_inertia(&self) -> LegInertia {
        let leg = &self.params.leg;
        let (m1, d1) = (leg.lower_mass_kg, leg.lower_com_from_base_joint_m);
        LegInertia {
            upper_mass_kg: leg.upper_mass_kg,
            upper_com_from_platform_joint_m: leg.upper_com_from_platform_joint_m,
            fixed_inertia_kg_m2: m1 * d1 * d1
                + leg.lower_transverse_inertia_kg_m2
                + leg.upper_transverse_inertia_kg_m2,
            lower_moment_kg_m: m1 * d1,
            gravity_m_s2: self.params.gravity_m_s2,
        }
    }

    /// [`Model::terms`] written into `out` (every field), so that a caller that keeps the terms
    /// of its state does not copy them around.
    pub fn terms_into(&self, pose: &[f64; 6], pose_rate: &[f64; 6], out: &mut DynamicsTerms) {
        let params = &self.params;
        let inertia_params = self.leg_inertia();
        // Ṫ·Ẋ = [0; Ė·Θ̇]: angular acceleration at zero Euler-angle acceleration.
        let (rotation, e, e_dot_rate) = orientation_terms(pose, pose_rate);
        let omega = mat3_vec(&e, [pose_rate[3], pose_rate[4], pose_rate[5]]);
        let position = [pose[0], pose[1], pose[2]];
        let velocity = [pose_rate[0], pose_rate[1], pose_rate[2]];

        // Twist-space blocks: m_tw = [[tl, tr], [trᵀ, br]], b_tw = [b_lin; b_ang], g_tw likewise.
        let mut tl: Mat3 = [[0.0; 3]; 3];
        let mut tr: Mat3 = [[0.0; 3]; 3];
        // Platform: mass at the origin, inertia I_w = R·diag(I)·Rᵀ, gyroscopic term ω × I_w ω.
        // `br` starts as I_w; the legs' share is added after their loop.
        let m_p = params.platform.mass_kg;
        let mut br = self.platform_world_inertia(&rotation);
        let mut b_lin = [0.0; 3];
        let mut b_ang = cross3(omega, mat3_vec(&br, omega));
        let mut g_lin = [0.0, 0.0, m_p * inertia_params.gravity_m_s2];
        let mut g_ang = [0.0; 3];

        // Leg contributions to the mass blocks (upper triangles of the symmetric sums), and
        // JᵀJ as the sum of the rows' outer products (upper triangle).
        let mut sum_beta = 0.0;
        let mut sum_beta_arm = [0.0; 3];
        let mut sum_beta_arm_sq = 0.0;
        let mut sum_beta_arm_arm: Mat3 = [[0.0; 3]; 3];
        let mut sum_nn: Mat3 = [[0.0; 3]; 3];
        let mut sum_nu: Mat3 = [[0.0; 3]; 3];
        let mut sum_uu: Mat3 = [[0.0; 3]; 3];
        let mut gram = zero6();

        let vectors = LegVectors::new(&self.geometry, &rotation, position);
        for idx in 0..6 {
            let leg = LegTerms::new(&inertia_params, &vectors, idx, velocity, omega);
            let (arm, n, u, beta) = (leg.arm, leg.unit, leg.moment_arm, leg.beta);
            // M_ν += β·AᵀA + (m₂ − β)·j jᵀ with j = [n; r × n],
            // AᵀA = [[I, −[r]×], [[r]×, |r|²I − r rᵀ]]; accumulated as sums, assembled below.
            let along = inertia_params.upper_mass_kg - beta;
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
            b_lin = add3(b_lin, leg.velocity_force_n);
            b_ang = add3(b_ang, cross3(arm, leg.velocity_force_n));
            g_lin = add3(g_lin, leg.gravity_force_n);
            g_ang = add3(g_ang, cross3(arm, leg.gravity_force_n));

            let u_e = euler_rate_t_vec(&e, u);
            let row = [n[0], n[1], n[2], u_e[0], u_e[1], u_e[2]];
            for i in 0..6 {
                for j in i..6 {
                    gram[i][j] += row[i] * row[j];
                }
            }
            out.leg_length_m[idx] = leg.length_m;
            out.leg_unit[idx] = n;
            out.jacobian[idx] = row;
            out.leg_rate_m_s[idx] = leg.length_rate_m_s;
            // J̇Ẋ = J̇_ν ν + J_ν ṪẊ, and J_ν ṪẊ = u·(Ė Θ̇).
            out.jacobian_dot_times_rate[idx] = leg.velocity_acceleration_m_s2 + dot3(u, e_dot_rate);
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
        let tr_e = mat3_euler_rate(&tr, &e);
        let br_e = mat3_euler_rate(&br, &e);
        for i in 0..3 {
            for j in 0..3 {
                out.mass[i][j] = tl[i][j];
                out.mass[i][3 + j] = tr_e[i][j];
                out.mass[3 + j][i] = tr_e[i][j];
            }
            // Eᵀ·(br·E), lower triangle mirrored (M is symmetric).
            let column = euler_rate_t_vec(&e, [br_e[0][i], br_e[1][i], br_e[2][i]]);
            for j in i..3 {
                out.mass[3 + j][3 + i] = column[j];
                out.mass[3 + i][3 + j] = column[j];
            }
        }
        let bias_lin = add3(b_lin, mat3_vec(&tr, e_dot_rate));
        let bias_ang = euler_rate_t_vec(&e, add3(b_ang, mat3_vec(&br, e_dot_rate)));
        let grav_ang = euler_rate_t_vec(&e, g_ang);
        out.bias[..3].copy_from_slice(&bias_lin);
        out.bias[3..].copy_from_slice(&bias_ang);
        out.gravity[..3].copy_from_slice(&g_lin);
        out.gravity[3..].copy_from_slice(&grav_ang);
        for i in 0..6 {
            for j in i..6 {
                out.jacobian_gram[i][j] = gram[i][j];
                out.jacobian_gram[j][i] = gram[i][j];
            }
        }
    }

    /// The platform's inertia in the base frame, `R·diag(I)·Rᵀ`, kg·m².
    fn platform_world_inertia(&self, rotation: &Mat3) -> Mat3 {
        let p = &self.params.platform;
        let inertia = [p.inertia_xx_kg_m2, p.inertia_yy_kg_m2, p.inertia_zz_kg_m2];
        let mut world = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                world[i][j] = (0..3)
                    .map(|k| rotation[i][k] * inertia[k] * rotation[j][k])
                    .sum();
            }
        }
        world
    }

    /// Inverse dynamics, eqs. (1), (5), (6): the generalized force `M·Ẍ + V·Ẋ + G` that makes
    /// the platform follow `(X, Ẋ, Ẍ)`, with `J`, `L̇ = J·Ẋ` and `L̈ = J̇·Ẋ + J·Ẍ` — without
    /// assembling M: with the twist acceleration `ν̇ = T·Ẍ + Ṫ·Ẋ` (`α = E·Θ̈ + Ė·Θ̇`), each
    /// leg's joint force is `S_i·(P̈ + α × r_i)` plus its velocity-product and gravity forces,
    /// and `M·Ẍ + V·Ẋ + G = Tᵀ·(M_ν·ν̇ + b_ν + G_ν)`.
    pub(crate) fn inverse_dynamics(
        &self,
        pose: &[f64; 6],
        pose_rate: &[f64; 6],
        pose_acceleration: &[f64; 6],
    ) -> InverseDynamics {
        let inertia_params = self.leg_inertia();
        let (rotation, e, e_dot_rate) = orientation_terms(pose, pose_rate);
        let omega = mat3_vec(&e, [pose_rate[3], pose_rate[4], pose_rate[5]]);
        let position = [pose[0], pose[1], pose[2]];
        let velocity = [pose_rate[0], pose_rate[1], pose_rate[2]];
        let linear_acceleration = [
            pose_acceleration[0],
            pose_acceleration[1],
            pose_acceleration[2],
        ];
        let angular_acceleration = add3(
            mat3_vec(
                &e,
                [
                    pose_acceleration[3],
                    pose_acceleration[4],
                    pose_acceleration[5],
                ],
            ),
            e_dot_rate,
        );
        let m_p = self.params.platform.mass_kg;
        let platform_inertia = self.platform_world_inertia(&rotation);
        let mut force = scale3(m_p, linear_acceleration);
        force[2] += m_p * inertia_params.gravity_m_s2;
        let mut torque = add3(
            mat3_vec(&platform_inertia, angular_acceleration),
            cross3(omega, mat3_vec(&platform_inertia, omega)),
        );
        let mut out = InverseDynamics {
            generalized_force: [0.0; 6],
            jacobian: zero6(),
            leg_rate_m_s: [0.0; 6],
            leg_acceleration_m_s2: [0.0; 6],
        };
        let vectors = LegVectors::new(&self.geometry, &rotation, position);
        for idx in 0..6 {
            let leg = LegTerms::new(&inertia_params, &vectors, idx, velocity, omega);
            let (n, beta) = (leg.unit, leg.beta);
            // Joint acceleration at zero velocity, and S_i times it: S = βI + (m₂ − β)nnᵀ.
            let joint_acceleration =
                add3(linear_acceleration, cross3(angular_acceleration, leg.arm));
            let axial = dot3(n, joint_acceleration);
            let inertial = add3(
                scale3(beta, joint_acceleration),
                scale3((inertia_params.upper_mass_kg - beta) * axial, n),
            );
            let joint_force = add3(add3(inertial, leg.velocity_force_n), leg.gravity_force_n);
            force = add3(force, joint_force);
            torque = add3(torque, cross3(leg.arm, joint_force));
            let u_e = euler_rate_t_vec(&e, leg.moment_arm);
            out.jacobian[idx] = [n[0], n[1], n[2], u_e[0], u_e[1], u_e[2]];
            out.leg_rate_m_s[idx] = leg.length_rate_m_s;
            // L̈ = J̇_ν ν + J_ν ν̇, and J_ν ν̇ = n·(P̈ + α × r).
            out.leg_acceleration_m_s2[idx] = leg.velocity_acceleration_m_s2 + axial;
        }
        let torque_pose = euler_rate_t_vec(&e, torque);
        out.generalized_force[..3].copy_from_slice(&force);
        out.generalized_force[3..].copy_from_slice(&torque_pose);
        out
    }

    /// Solve `(M + Jᵀ·diag(m_leg)·J)·Ẍ = Jᵀ·leg_force − V·Ẋ − G` for Ẍ (`m_leg`: the mass
    /// each leg adds along its axis).
    pub(crate) fn solve_acceleration(
        &self,
        terms: &DynamicsTerms,
        leg_force_n: &[f64; 6],
        leg_mass_kg: &[f64; 6],
    ) -> Result<[f64; 6], SingularMatrix> {
        let mut factor = Ldlt6::ZERO;
        let [positive_definite] = self.factor_loaded_mass(terms, [leg_mass_kg], [&mut factor]);
        if !positive_definite {
            return Err(SingularMatrix);
        }
        Ok(factor.solve(&acceleration_rhs(terms, leg_force_n)))
    }

    /// `M + Jᵀ·diag(m_leg)·J` factorised for `N` sets of leg masses at once (see
    /// [`Ldlt6::factor_n`]) into `out`, for [`Model::solve_factored`]; whether each matrix is
    /// positive definite.
    pub(crate) fn factor_loaded_mass<const N: usize>(
        &self,
        terms: &DynamicsTerms,
        leg_mass_kg: [&[f64; 6]; N],
        out: [&mut Ldlt6; N],
    ) -> [bool; N] {
        let matrices = leg_mass_kg.map(|m| LoadedMass::new(terms, m));
        Ldlt6::factor_n(|m, i, j| matrices[m].entry(i, j), out)
    }

    /// [`Model::solve_acceleration`] with the matrix factorised already (by
    /// [`Model::factor_loaded_mass`] for the same terms and leg masses): the same result.
    pub(crate) fn solve_factored(
        &self,
        terms: &DynamicsTerms,
        factor: &Ldlt6,
        leg_force_n: &[f64; 6],
    ) -> [f64; 6] {
        factor.solve(&acceleration_rhs(terms, leg_force_n))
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
        self.pose_acceleration_and_phi(terms, current_a)
            .map(|(acceleration, _)| acceleration)
    }

    /// [`Model::pose_acceleration`] and the Φ of eq. (19) it was solved with (which eq. 14's
    /// force at the same state needs again).
    pub(crate) fn pose_acceleration_and_phi(
        &self,
        terms: &DynamicsTerms,
        current_a: &[f64; 6],
    ) -> Result<([f64; 6], [f64; 6]), SingularMatrix> {
        let phi = self.leg_force_without_acceleration(terms, current_a);
        let acceleration =
            self.solve_acceleration(terms, &phi, &[self.actuator.reflected_mass_kg; 6])?;
        Ok((acceleration, phi))
    }

    /// Eq. (14): `F = (K_t/K_a)·I − (M_a/K_a)·L̈ − (N_a/K_a)·L̇` with `L̈ = J̇Ẋ + JẌ` (eq. 6).
    pub fn actuator_force_n(
        &self,
        terms: &DynamicsTerms,
        current_a: &[f64; 6],
        pose_acceleration: &[f64; 6],
    ) -> [f64; 6] {
        let phi = self.leg_force_without_acceleration(terms, current_a);
        self.actuator_force_from_phi_n(terms, &phi, pose_acceleration)
    }

    /// Eq. (14) as `F = Φ − (M_a/K_a)·J·Ẍ`, with Φ of [`Model::leg_force_without_acceleration`].
    pub(crate) fn actuator_force_from_phi_n(
        &self,
        terms: &DynamicsTerms,
        phi: &[f64; 6],
        pose_acceleration: &[f64; 6],
    ) -> [f64; 6] {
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

#[cfg(test)]
mod tests {
    use super::floor;

    /// The libm-free floor is `f64::floor` bit for bit: signed zeros, halves, values next to
    /// whole numbers, the 2⁵² boundary, subnormals, infinities and NaN.
    #[test]
    fn floor_is_the_floor_of_std() {
        let two_52 = 4_503_599_627_370_496.0_f64;
        let mut values = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            two_52,
            -two_52,
            two_52 - 0.5,
            -(two_52 - 0.5),
            two_52 * 2.0 + 2.0,
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for k in -3000..3000 {
            let x = f64::from(k) * 0.25;
            let bits = x.to_bits();
            values.extend([
                x,
                f64::from_bits(bits.wrapping_add(1)),
                f64::from_bits(bits.wrapping_sub(1)),
            ]);
            values.push(1e6 * f64::from(k) + 0.123_456_789);
        }
        for x in values {
            assert_eq!(floor(x).to_bits(), x.floor().to_bits(), "floor({x:e})");
        }
    }
}
