//! Geometry, inverse kinematics (eq. 7), Jacobian (eq. 5), its time derivative (eq. 6) and
//! forward kinematics by Newton–Raphson.
//!
//! Pose `X = [x, y, z, roll, pitch, yaw]`, `R = Rz(yaw)·Ry(pitch)·Rx(roll)`; the angular velocity
//! of the platform in the base frame is `ω = E(pitch, yaw)·[roll̇, pitcḣ, yaẇ]` (see [`euler_rate_matrix`]).

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::linalg::{lu_solve6, Mat3, Mat6, Vec3};

/// Joint positions: base joints in the base frame, platform joints in the platform frame, m.
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    /// `b_i`, base frame (z = 0).
    pub base_joints_m: [Vec3; 6],
    /// `p_i` (the paper's `GT_i`), platform frame (z = 0).
    pub platform_joints_m: [Vec3; 6],
}

/// `R = Rz(yaw)·Ry(pitch)·Rx(roll)`: platform frame → base frame.
pub fn rotation_matrix(roll_rad: f64, pitch_rad: f64, yaw_rad: f64) -> Mat3 {
    rows(Rotation3::from_euler_angles(roll_rad, pitch_rad, yaw_rad).matrix())
}

/// The unit quaternion `[w, x, y, z]` of `R = Rz(yaw)·Ry(pitch)·Rx(roll)`, i.e.
/// `q = q_z(yaw)·q_y(pitch)·q_x(roll)` (for MCAP / Foxglove transforms, which take x, y, z, w).
pub fn orientation_quaternion(roll_rad: f64, pitch_rad: f64, yaw_rad: f64) -> [f64; 4] {
    let q = UnitQuaternion::from_euler_angles(roll_rad, pitch_rad, yaw_rad);
    [q.w, q.i, q.j, q.k]
}

/// A 3×3 matrix as row-major arrays.
fn rows(m: &Matrix3<f64>) -> Mat3 {
    m.transpose().into()
}

/// Row-major arrays as a 3×3 matrix.
fn matrix3(m: &Mat3) -> Matrix3<f64> {
    Matrix3::from(*m).transpose()
}

/// `E` with `ω = E·[roll̇, pitcḣ, yaẇ]` (ω in the base frame). For `R = Rz(ψ)Ry(θ)Rx(φ)`,
/// `ω = ψ̇·ẑ + θ̇·Rz(ψ)ŷ + φ̇·Rz(ψ)Ry(θ)x̂`, so the columns are `Rz Ry x̂`, `Rz ŷ`, `ẑ`:
/// `E = [[cψcθ, −sψ, 0], [sψcθ, cψ, 0], [−sθ, 0, 1]]`. It depends on pitch and yaw only and is
/// singular at pitch = ±90°.
pub fn euler_rate_matrix(pitch_rad: f64, yaw_rad: f64) -> Mat3 {
    let (sp, cp) = pitch_rad.sin_cos();
    let (sy, cy) = yaw_rad.sin_cos();
    [[cy * cp, -sy, 0.0], [sy * cp, cy, 0.0], [-sp, 0.0, 1.0]]
}

/// `Ė = ∂E/∂pitch·pitcḣ + ∂E/∂yaw·yaẇ`.
pub fn euler_rate_matrix_dot(pitch_rad: f64, yaw_rad: f64, pitch_rate: f64, yaw_rate: f64) -> Mat3 {
    let (sp, cp) = pitch_rad.sin_cos();
    let (sy, cy) = yaw_rad.sin_cos();
    [
        [
            -cy * sp * pitch_rate - sy * cp * yaw_rate,
            -cy * yaw_rate,
            0.0,
        ],
        [
            -sy * sp * pitch_rate + cy * cp * yaw_rate,
            -sy * yaw_rate,
            0.0,
        ],
        [-cp * pitch_rate, 0.0, 0.0],
    ]
}

/// `R`, `E` and `Ė·Θ̇` from one evaluation of the three sines and cosines (the dynamics need all
/// three at every evaluation).
pub(crate) fn orientation_terms(pose: &[f64; 6], pose_rate: &[f64; 6]) -> (Mat3, Mat3, Vec3) {
    let (sr, cr) = pose[3].sin_cos();
    let (sp, cp) = pose[4].sin_cos();
    let (sy, cy) = pose[5].sin_cos();
    let rotation = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ];
    let e = [[cy * cp, -sy, 0.0], [sy * cp, cy, 0.0], [-sp, 0.0, 1.0]];
    let (roll_rate, pitch_rate, yaw_rate) = (pose_rate[3], pose_rate[4], pose_rate[5]);
    // Ė·Θ̇ with Ė = ∂E/∂pitch·pitcḣ + ∂E/∂yaw·yaẇ (see `euler_rate_matrix_dot`).
    let e_dot_rate = [
        (-cy * sp * pitch_rate - sy * cp * yaw_rate) * roll_rate - cy * yaw_rate * pitch_rate,
        (-sy * sp * pitch_rate + cy * cp * yaw_rate) * roll_rate - sy * yaw_rate * pitch_rate,
        -cp * pitch_rate * roll_rate,
    ];
    (rotation, e, e_dot_rate)
}

/// Leg vectors, lengths and unit vectors at a pose (eq. 7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegKinematics {
    /// `L_i = R·p_i + P − b_i`, base frame, m.
    pub vector_m: [Vec3; 6],
    /// `|L_i|`, m.
    pub length_m: [f64; 6],
    /// `n_i = L_i/|L_i|`.
    pub unit: [Vec3; 6],
    /// `R·p_i`: the platform joint relative to the platform origin, base frame, m.
    pub arm_m: [Vec3; 6],
}

/// Inverse kinematics, eq. (7): leg vectors and lengths at `pose`.
pub fn inverse_kinematics(geometry: &Geometry, pose: &[f64; 6]) -> LegKinematics {
    let r = Rotation3::from_euler_angles(pose[3], pose[4], pose[5]);
    let p = Vector3::new(pose[0], pose[1], pose[2]);
    let mut out = LegKinematics {
        vector_m: [[0.0; 3]; 6],
        length_m: [0.0; 6],
        unit: [[0.0; 3]; 6],
        arm_m: [[0.0; 3]; 6],
    };
    for leg in 0..6 {
        let arm = r * Vector3::from(geometry.platform_joints_m[leg]);
        let v = arm + p - Vector3::from(geometry.base_joints_m[leg]);
        let l = v.norm();
        out.arm_m[leg] = arm.into();
        out.vector_m[leg] = v.into();
        out.length_m[leg] = l;
        out.unit[leg] = (v * (1.0 / l)).into();
    }
    out
}

/// Jacobian `J = ∂L/∂X`, eq. (5): row i is `[n_iᵀ, ((R p_i) × n_i)ᵀ·E]`.
pub fn jacobian(geometry: &Geometry, pose: &[f64; 6]) -> Mat6 {
    let legs = inverse_kinematics(geometry, pose);
    let e = matrix3(&euler_rate_matrix(pose[4], pose[5]));
    let mut j = [[0.0; 6]; 6];
    for (leg, row) in j.iter_mut().enumerate() {
        let n = Vector3::from(legs.unit[leg]);
        let u = e.tr_mul(&Vector3::from(legs.arm_m[leg]).cross(&n));
        *row = [n[0], n[1], n[2], u[0], u[1], u[2]];
    }
    j
}

/// `J̇ = dJ/dt` along `pose_rate`, eq. (6). With `r_i = R p_i`, `v_i = Ṗ + ω × r_i`,
/// `ṅ_i = (v_i − n_i(n_i·v_i))/l_i`, `ṙ_i = ω × r_i`, row i is
/// `[ṅ_iᵀ, (ṙ_i × n_i + r_i × ṅ_i)ᵀ·E + (r_i × n_i)ᵀ·Ė]`.
pub fn jacobian_dot(geometry: &Geometry, pose: &[f64; 6], pose_rate: &[f64; 6]) -> Mat6 {
    let legs = inverse_kinematics(geometry, pose);
    let e = matrix3(&euler_rate_matrix(pose[4], pose[5]));
    let e_dot = matrix3(&euler_rate_matrix_dot(
        pose[4],
        pose[5],
        pose_rate[4],
        pose_rate[5],
    ));
    let omega = e * Vector3::new(pose_rate[3], pose_rate[4], pose_rate[5]);
    let p_dot = Vector3::new(pose_rate[0], pose_rate[1], pose_rate[2]);
    let mut jd = [[0.0; 6]; 6];
    for (leg, row) in jd.iter_mut().enumerate() {
        let n = Vector3::from(legs.unit[leg]);
        let r = Vector3::from(legs.arm_m[leg]);
        let l = legs.length_m[leg];
        let r_dot = omega.cross(&r);
        let v = p_dot + r_dot;
        let n_dot = (v - n * n.dot(&v)) * (1.0 / l);
        let u = r.cross(&n);
        let u_dot = r_dot.cross(&n) + r.cross(&n_dot);
        let angular = e.tr_mul(&u_dot) + e_dot.tr_mul(&u);
        *row = [
            n_dot[0], n_dot[1], n_dot[2], angular[0], angular[1], angular[2],
        ];
    }
    jd
}

/// Forward kinematics failed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum FkError {
    /// Newton–Raphson hit its iteration cap (or produced a non-finite pose).
    #[error(
        "forward kinematics did not converge in {iterations} iterations (largest leg-length \
         residual {residual_m:e} m); the lengths may belong to no pose, or the guess is too far"
    )]
    NotConverged {
        /// Iterations done.
        iterations: usize,
        /// Largest |length − target| at the last iterate, m.
        residual_m: f64,
    },
    /// The Jacobian became singular at an iterate.
    #[error("forward kinematics hit a singular Jacobian; start from another guess")]
    Singular,
}

/// Newton–Raphson settings of [`forward_kinematics`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkOptions {
    /// Converged when every |length − target| is below this, m.
    pub tolerance_m: f64,
    /// Iteration cap.
    pub max_iterations: usize,
}

impl Default for FkOptions {
    fn default() -> Self {
        FkOptions {
            tolerance_m: 1e-12,
            max_iterations: 50,
        }
    }
}

/// Forward kinematics: the pose whose leg lengths are `lengths_m`, by Newton–Raphson on
/// `L(X) − lengths = 0` (step `J·ΔX = −residual`), warm-started from `guess`.
pub fn forward_kinematics(
    geometry: &Geometry,
    lengths_m: &[f64; 6],
    guess: &[f64; 6],
    options: &FkOptions,
) -> Result<[f64; 6], FkError> {
    let mut pose = *guess;
    let mut residual_m = f64::INFINITY;
    for iteration in 0..=options.max_iterations {
        let legs = inverse_kinematics(geometry, &pose);
        let mut residual = [0.0; 6];
        for (r, (l, target)) in residual
            .iter_mut()
            .zip(legs.length_m.iter().zip(lengths_m.iter()))
        {
            *r = target - l;
        }
        residual_m = residual.iter().fold(0.0_f64, |m, r| m.max(r.abs()));
        if !residual_m.is_finite() {
            return Err(FkError::NotConverged {
                iterations: iteration,
                residual_m,
            });
        }
        if residual_m < options.tolerance_m {
            return Ok(pose);
        }
        if iteration == options.max_iterations {
            break;
        }
        let step =
            lu_solve6(&jacobian(geometry, &pose), &residual).map_err(|_| FkError::Singular)?;
        for (x, dx) in pose.iter_mut().zip(step.iter()) {
            *x += dx;
        }
    }
    Err(FkError::NotConverged {
        iterations: options.max_iterations,
        residual_m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The quaternion is `q_z(yaw)·q_y(pitch)·q_x(roll)` composed of the axis rotations, and
    /// turns vectors as `rotation_matrix` does.
    #[test]
    fn quaternion_rotates_like_the_rotation_matrix() {
        let (roll, pitch, yaw) = (0.3, -0.7, 1.9);
        let [w, x, y, z] = orientation_quaternion(roll, pitch, yaw);
        assert!((w * w + x * x + y * y + z * z - 1.0).abs() < 1e-15);
        let composed = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), roll);
        let reference = [composed.w, composed.i, composed.j, composed.k];
        for (mine, reference) in [w, x, y, z].iter().zip(reference) {
            assert!((mine - reference).abs() < 1e-15, "{mine} vs {reference}");
        }
        let from_q = composed.to_rotation_matrix();
        let r = rotation_matrix(roll, pitch, yaw);
        for i in 0..3 {
            for j in 0..3 {
                assert!((from_q[(i, j)] - r[i][j]).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn orientation_terms_agree_with_the_separate_functions() {
        let pose = [0.0, 0.0, 0.25, 0.3, -0.7, 1.9];
        let rate = [0.0, 0.0, 0.0, 0.4, -1.1, 0.6];
        let (r, e, e_dot_rate) = orientation_terms(&pose, &rate);
        assert_eq!(r, rotation_matrix(pose[3], pose[4], pose[5]));
        assert_eq!(e, euler_rate_matrix(pose[4], pose[5]));
        let e_dot = euler_rate_matrix_dot(pose[4], pose[5], rate[4], rate[5]);
        let expected = matrix3(&e_dot) * Vector3::new(rate[3], rate[4], rate[5]);
        for i in 0..3 {
            assert!((e_dot_rate[i] - expected[i]).abs() < 1e-15);
        }
    }
}
