//! `f32` kinematics on the controller: inverse kinematics (eq. 7), the leg Jacobian (eq. 5) and
//! forward kinematics by Newton–Raphson, for the laws that work in pose space.
//!
//! Conventions are those of `stewart-model` (and PROTOCOL.md §3.4): pose
//! `X = [x, y, z, roll, pitch, yaw]` (m, rad) of the platform frame in the base frame,
//! `R = Rz(yaw)·Ry(pitch)·Rx(roll)`, leg `L_i = R·p_i + P − b_i` (eq. 7), and the rows of the
//! Jacobian `J_i = [n_iᵀ, ((R p_i) × n_i)ᵀ·E]` with `n_i = L_i/|L_i|` and
//! `E = [[cψcθ, −sψ, 0], [sψcθ, cψ, 0], [−sθ, 0, 1]]`, so that `L̇ = J·Ẋ` with Euler-angle rates.
//!
//! `sin`, `cos` and `sqrt` are [`sin_cos`] and [`sqrt`], made of `+ − × ÷` on f32 only, so the
//! host and the Cortex-M33 run the same arithmetic bit for bit (`core` has no `f32::sqrt` in
//! `no_std`; `libm`'s `sinf` computes in f64, soft-float on the M33's single-precision FPU, about
//! 500 instructions a call, and its `sqrtf` is a bitwise software loop there).

use crate::codec::{CodecError, ConfigReader, ConfigWriter};
use crate::ConfigError;

/// A pose `[x, y, z, roll, pitch, yaw]`, m and rad.
pub type Pose = [f32; 6];

/// A 6 × 6 matrix, row-major.
pub type Mat6 = [[f32; 6]; 6];

/// Newton–Raphson iterations of [`ForwardKinematics::solve`] before it gives up.
pub const FK_MAX_ITERATIONS: u32 = 8;

/// Leg-length residual below which forward kinematics has converged, m. About ten f32 rounding
/// steps of a 0.3 m leg; the protocol's leg lengths are quantised to 1 µm.
pub const FK_TOLERANCE_M: f32 = 2.0e-7;

/// Encoded size of a [`Geometry`], bytes: 12 joints × 3 coordinates × f32.
pub const GEOMETRY_BYTES: usize = 12 * 3 * 4;

/// `√x` in f32 within 2 ulps: a bit-level first guess (within 4 %) refined by three Newton steps
/// `y ← (y + x/y)/2` (the error squares each step). `sqrt(0) = 0`, `sqrt(∞) = ∞`, NaN for
/// negative or NaN `x`.
pub fn sqrt(x: f32) -> f32 {
    if !(x > 0.0 && x < f32::INFINITY) {
        return if x == 0.0 || x == f32::INFINITY {
            x
        } else {
            f32::NAN
        };
    }
    let mut y = f32::from_bits((x.to_bits() >> 1) + 0x1fbd_1df5);
    y = 0.5 * (y + x / y);
    y = 0.5 * (y + x / y);
    0.5 * (y + x / y)
}

/// `(sin x, cos x)` in f32 with `+ − ×` only: `x = k·π/2 + r` with `|r| ≤ π/4` (π/2 split in
/// two f32 parts so that `r` is exact to ~1e-7 for `|x| < 1000`), then the Taylor series of
/// `sin r` to `r⁹` and `cos r` to `r¹⁰` (truncation below 1e-9 on `|r| ≤ π/4`), and the quadrant
/// `k mod 4`. Absolute error about 1e-7 (a few f32 ulps of 1), checked against f64 in the tests.
pub fn sin_cos(x: f32) -> (f32, f32) {
    const FRAC_2_PI: f32 = core::f32::consts::FRAC_2_PI;
    const PIO2_HI: f32 = 1.570_796_4; // f32(π/2)
    const PIO2_LO: f32 = -4.371_139e-8; // π/2 − PIO2_HI
    let half = if x >= 0.0 { 0.5 } else { -0.5 };
    let k = (x * FRAC_2_PI + half) as i32;
    let kf = k as f32;
    let r = (x - kf * PIO2_HI) - kf * PIO2_LO;
    let r2 = r * r;
    let sin_r = r + r
        * r2
        * (-1.0 / 6.0 + r2 * (1.0 / 120.0 + r2 * (-1.0 / 5040.0 + r2 * (1.0 / 362_880.0))));
    let cos_r = 1.0
        + r2 * (-0.5
            + r2 * (1.0 / 24.0
                + r2 * (-1.0 / 720.0 + r2 * (1.0 / 40_320.0 + r2 * (-1.0 / 3_628_800.0)))));
    match k & 3 {
        0 => (sin_r, cos_r),
        1 => (cos_r, -sin_r),
        2 => (-sin_r, -cos_r),
        _ => (-cos_r, sin_r),
    }
}

/// Joint coordinates: base joints `b_i` in the base frame, platform joints `p_i` in the platform
/// frame, m, leg 1 first.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Geometry {
    /// `b_i`, base frame, m.
    pub base_joints_m: [[f32; 3]; 6],
    /// `p_i` (the paper's `GT_i`), platform frame, m.
    pub platform_joints_m: [[f32; 3]; 6],
}

impl Default for Geometry {
    /// The joint layout of `stewart-model`'s default parameter set: base radius 0.2 m, platform
    /// radius 0.12 m, both pairs split by 20°.
    fn default() -> Self {
        Geometry::circular(0.2, 0.12, 20.0, 20.0)
    }
}

impl Geometry {
    /// Joints on two circles in the z = 0 planes, in pairs: base pairs centred on 120°·k, platform
    /// pairs on 60° + 120°·k. Leg 2k runs from the base joint at 120°k − sep_b/2 to the platform
    /// joint at 120°k − 60° + sep_p/2; leg 2k+1 mirrors it about the pair's axis. The same layout
    /// as `stewart-model`'s `Geometry::from_params`.
    pub fn circular(
        base_radius_m: f32,
        platform_radius_m: f32,
        base_pair_separation_deg: f32,
        platform_pair_separation_deg: f32,
    ) -> Self {
        let mut geometry = Geometry {
            base_joints_m: [[0.0; 3]; 6],
            platform_joints_m: [[0.0; 3]; 6],
        };
        let to_rad = core::f32::consts::PI / 180.0;
        for leg in 0..6 {
            let centre_deg = 120.0 * (leg / 2) as f32;
            let (base_deg, platform_deg) = if leg % 2 == 0 {
                (
                    centre_deg - base_pair_separation_deg / 2.0,
                    centre_deg - 60.0 + platform_pair_separation_deg / 2.0,
                )
            } else {
                (
                    centre_deg + base_pair_separation_deg / 2.0,
                    centre_deg + 60.0 - platform_pair_separation_deg / 2.0,
                )
            };
            let (sin_b, cos_b) = sin_cos(base_deg * to_rad);
            let (sin_p, cos_p) = sin_cos(platform_deg * to_rad);
            geometry.base_joints_m[leg] = [base_radius_m * cos_b, base_radius_m * sin_b, 0.0];
            geometry.platform_joints_m[leg] =
                [platform_radius_m * cos_p, platform_radius_m * sin_p, 0.0];
        }
        geometry
    }

    /// Checks that every coordinate is finite and that no two joints of a plate coincide.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (field, joints) in [
            ("geometry.base_joints_m", &self.base_joints_m),
            ("geometry.platform_joints_m", &self.platform_joints_m),
        ] {
            for (leg, joint) in joints.iter().enumerate() {
                if joint.iter().any(|c| !c.is_finite()) {
                    return Err(ConfigError::at(
                        field,
                        leg,
                        "coordinates must be finite (m)",
                    ));
                }
                if joints[..leg].iter().any(|other| other == joint) {
                    return Err(ConfigError::at(field, leg, "coincides with another joint"));
                }
            }
        }
        Ok(())
    }

    /// Appends the 36 coordinates (base joints, then platform joints, each x, y, z), f32 LE.
    pub(crate) fn encode(&self, writer: &mut ConfigWriter<'_>) -> Result<(), CodecError> {
        for joint in self
            .base_joints_m
            .iter()
            .chain(self.platform_joints_m.iter())
        {
            joint.iter().try_for_each(|c| writer.f32(*c))?;
        }
        Ok(())
    }

    /// Reads what [`Geometry::encode`] wrote.
    pub(crate) fn decode(reader: &mut ConfigReader<'_>) -> Result<Self, CodecError> {
        let mut geometry = Geometry {
            base_joints_m: [[0.0; 3]; 6],
            platform_joints_m: [[0.0; 3]; 6],
        };
        for joint in geometry
            .base_joints_m
            .iter_mut()
            .chain(geometry.platform_joints_m.iter_mut())
        {
            for c in joint.iter_mut() {
                *c = reader.f32()?;
            }
        }
        Ok(geometry)
    }

    /// A starting pose for forward kinematics without history: level, centred, at the height
    /// where leg 1 has the mean measured length.
    pub fn level_pose_for(&self, lengths_m: &[f32; 6]) -> Pose {
        let mean_m = lengths_m.iter().sum::<f32>() / 6.0;
        let dx = self.platform_joints_m[0][0] - self.base_joints_m[0][0];
        let dy = self.platform_joints_m[0][1] - self.base_joints_m[0][1];
        let dz = self.platform_joints_m[0][2] - self.base_joints_m[0][2];
        let height_sq = mean_m * mean_m - dx * dx - dy * dy;
        let z = sqrt(height_sq.max(mean_m * mean_m * 0.01)) - dz;
        [0.0, 0.0, z, 0.0, 0.0, 0.0]
    }
}

/// Leg lengths, unit vectors and lever arms at a pose (eq. 7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Legs {
    /// `|L_i|`, m.
    pub length_m: [f32; 6],
    /// `n_i = L_i / |L_i|`.
    pub unit: [[f32; 3]; 6],
    /// `R·p_i`, base frame, m.
    pub arm_m: [[f32; 3]; 6],
}

/// Sines and cosines of the three angles, computed once per pose.
struct Orientation {
    rotation: [[f32; 3]; 3],
    /// `E` (ω = E·Θ̇).
    euler_rate: [[f32; 3]; 3],
}

impl Orientation {
    fn of(pose: &Pose) -> Self {
        let (sr, cr) = sin_cos(pose[3]);
        let (sp, cp) = sin_cos(pose[4]);
        let (sy, cy) = sin_cos(pose[5]);
        Orientation {
            rotation: [
                [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                [-sp, cp * sr, cp * cr],
            ],
            euler_rate: [[cy * cp, -sy, 0.0], [sy * cp, cy, 0.0], [-sp, 0.0, 1.0]],
        }
    }
}

fn mat3_vec(m: &[[f32; 3]; 3], v: &[f32; 3]) -> [f32; 3] {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

fn cross(a: &[f32; 3], b: &[f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Inverse kinematics (eq. 7) and the Jacobian (eq. 5) at `pose` from one trigonometric
/// evaluation.
pub fn legs_and_jacobian(geometry: &Geometry, pose: &Pose) -> (Legs, Mat6) {
    let orientation = Orientation::of(pose);
    let mut legs = Legs {
        length_m: [0.0; 6],
        unit: [[0.0; 3]; 6],
        arm_m: [[0.0; 3]; 6],
    };
    let mut jacobian = [[0.0; 6]; 6];
    for leg in 0..6 {
        let arm = mat3_vec(&orientation.rotation, &geometry.platform_joints_m[leg]);
        let b = &geometry.base_joints_m[leg];
        let vector = [
            arm[0] + pose[0] - b[0],
            arm[1] + pose[1] - b[1],
            arm[2] + pose[2] - b[2],
        ];
        let length = sqrt(vector[0] * vector[0] + vector[1] * vector[1] + vector[2] * vector[2]);
        let unit = [vector[0] / length, vector[1] / length, vector[2] / length];
        let moment = cross(&arm, &unit);
        let e = &orientation.euler_rate;
        jacobian[leg] = [
            unit[0],
            unit[1],
            unit[2],
            moment[0] * e[0][0] + moment[1] * e[1][0] + moment[2] * e[2][0],
            moment[0] * e[0][1] + moment[1] * e[1][1] + moment[2] * e[2][1],
            moment[0] * e[0][2] + moment[1] * e[1][2] + moment[2] * e[2][2],
        ];
        legs.length_m[leg] = length;
        legs.unit[leg] = unit;
        legs.arm_m[leg] = arm;
    }
    (legs, jacobian)
}

/// `J·v`.
pub fn mat6_vec(m: &Mat6, v: &[f32; 6]) -> [f32; 6] {
    let mut out = [0.0; 6];
    for (row, value) in m.iter().zip(out.iter_mut()) {
        *value = row[0] * v[0]
            + row[1] * v[1]
            + row[2] * v[2]
            + row[3] * v[3]
            + row[4] * v[4]
            + row[5] * v[5];
    }
    out
}

/// `Mᵀ`.
pub fn transpose6(m: &Mat6) -> Mat6 {
    let mut out = [[0.0; 6]; 6];
    for (i, row) in m.iter().enumerate() {
        for (j, value) in row.iter().enumerate() {
            out[j][i] = *value;
        }
    }
    out
}

/// Solves `A·x = b` by Gaussian elimination with partial pivoting; `None` when a pivot is below
/// `1e-6` of the largest entry of `A` (singular or nearly so in f32).
pub fn solve6(a: &Mat6, b: &[f32; 6]) -> Option<[f32; 6]> {
    let mut m = *a;
    let mut x = *b;
    let scale = m
        .iter()
        .flat_map(|row| row.iter())
        .fold(0.0f32, |acc, v| acc.max(v.abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    let threshold = 1.0e-6 * scale;
    for col in 0..6 {
        let mut pivot_row = col;
        for row in col + 1..6 {
            if m[row][col].abs() > m[pivot_row][col].abs() {
                pivot_row = row;
            }
        }
        let pivot = m[pivot_row][col].abs();
        if pivot.is_nan() || pivot <= threshold {
            return None;
        }
        m.swap(col, pivot_row);
        x.swap(col, pivot_row);
        for row in col + 1..6 {
            let factor = m[row][col] / m[col][col];
            for k in col..6 {
                m[row][k] -= factor * m[col][k];
            }
            x[row] -= factor * x[col];
        }
    }
    for col in (0..6).rev() {
        let mut sum = x[col];
        for k in col + 1..6 {
            sum -= m[col][k] * x[k];
        }
        x[col] = sum / m[col][col];
    }
    Some(x)
}

/// Why forward kinematics gave no pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FkError {
    /// The largest leg-length residual was still this large after [`FK_MAX_ITERATIONS`], m.
    NotConverged {
        /// `max_i |l_i(X) − l_i,measured|` at the last iterate, m.
        residual_m: f32,
    },
    /// The Jacobian is singular at an iterate (or an iterate is not finite).
    Singular,
}

/// Forward kinematics by Newton–Raphson, warm-started from the last solution:
/// `X ← X + J(X)⁻¹·(l_measured − l(X))` until `max |residual| ≤` [`FK_TOLERANCE_M`], at most
/// [`FK_MAX_ITERATIONS`] times. A failure leaves the warm start at the last good pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForwardKinematics {
    last_pose: Option<Pose>,
}

/// A converged forward-kinematics solution with the Jacobian at that pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkSolution {
    /// The pose, m and rad.
    pub pose: Pose,
    /// `J` at `pose` (eq. 5).
    pub jacobian: Mat6,
    /// Newton steps taken (0 when the warm start already fitted).
    pub iterations: u32,
}

impl Default for ForwardKinematics {
    fn default() -> Self {
        Self::new()
    }
}

impl ForwardKinematics {
    /// Without history: the first solve starts from [`Geometry::level_pose_for`].
    pub const fn new() -> Self {
        ForwardKinematics { last_pose: None }
    }

    /// The pose of the last successful solve.
    pub fn last_pose(&self) -> Option<Pose> {
        self.last_pose
    }

    /// The pose whose leg lengths are `lengths_m`.
    pub fn solve(
        &mut self,
        geometry: &Geometry,
        lengths_m: &[f32; 6],
    ) -> Result<FkSolution, FkError> {
        let mut pose = self
            .last_pose
            .unwrap_or_else(|| geometry.level_pose_for(lengths_m));
        let mut iterations = 0;
        loop {
            let (legs, jacobian) = legs_and_jacobian(geometry, &pose);
            let mut residual_m = [0.0f32; 6];
            let mut largest_m = 0.0f32;
            for leg in 0..6 {
                residual_m[leg] = lengths_m[leg] - legs.length_m[leg];
                largest_m = largest_m.max(residual_m[leg].abs());
            }
            if !largest_m.is_finite() {
                return Err(FkError::Singular);
            }
            if largest_m <= FK_TOLERANCE_M {
                self.last_pose = Some(pose);
                return Ok(FkSolution {
                    pose,
                    jacobian,
                    iterations,
                });
            }
            if iterations == FK_MAX_ITERATIONS {
                return Err(FkError::NotConverged {
                    residual_m: largest_m,
                });
            }
            let step = solve6(&jacobian, &residual_m).ok_or(FkError::Singular)?;
            for (value, delta) in pose.iter_mut().zip(step.iter()) {
                *value += delta;
            }
            iterations += 1;
        }
    }
}
