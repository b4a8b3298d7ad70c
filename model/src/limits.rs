//! What a pose and a motion ask of the hardware, against what it can give: leg strokes, joint
//! angles, the clearance between legs, and the speed and force the DC-motor legs can deliver
//! from the supply (eqs. 8–14). Pure functions; the runner checks references with them and
//! `workspace` maps the reachable region with them.

// `!(x <= limit)` on purpose: a NaN must count as a violation, not pass.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::dynamics::{ActuatorConstants, Model};
use crate::kinematics::{inverse_kinematics, rotation_matrix, Geometry};
use crate::linalg::{dot3, lu_solve6, sub3, Vec3};
use crate::params::Params;

/// Limits of the mechanism that the parameter set does not hold (they belong to the joints and
/// the leg housings, not to the dynamics).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MechanismLimits {
    /// Smallest allowed distance between two leg axes (segment–segment), m.
    pub min_leg_axis_distance_m: f64,
    /// Largest angle between a leg and the base normal at its base joint, rad.
    pub max_base_joint_angle_rad: f64,
    /// Largest angle between a leg and the platform normal at its platform joint, rad.
    pub max_platform_joint_angle_rad: f64,
}

impl Default for MechanismLimits {
    /// - `min_leg_axis_distance_m` = 0.025: two legs touch when their axes are one tube diameter
    ///   apart; the upper (piston) tube around the SFU1204 screw (Ø12 mm) is Ø20 mm, plus 5 mm
    ///   margin. The upper tubes are the parts that come close, near the platform joints.
    /// - joint angles 40°: design choice for ball joints (catalogue spherical joints allow
    ///   30–45° of tilt from their axis). The default legs lean 28.0° at home.
    fn default() -> Self {
        MechanismLimits {
            min_leg_axis_distance_m: 0.025,
            max_base_joint_angle_rad: 40f64.to_radians(),
            max_platform_joint_angle_rad: 40f64.to_radians(),
        }
    }
}

/// One limit a pose breaks.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum PoseViolation {
    /// A leg length outside `[min_m, max_m]`.
    #[error("leg {} would be {:.1} mm long, outside the stroke [{:.1}, {:.1}] mm", .leg + 1, .length_m * 1e3, .min_m * 1e3, .max_m * 1e3)]
    Stroke {
        leg: usize,
        length_m: f64,
        min_m: f64,
        max_m: f64,
    },
    /// A leg leaning too far from the base normal at its base joint.
    #[error("leg {} leans {:.1}° from the base normal at its base joint, the joint allows {:.1}°", .leg + 1, .angle_rad.to_degrees(), .max_rad.to_degrees())]
    BaseJointAngle {
        leg: usize,
        angle_rad: f64,
        max_rad: f64,
    },
    /// A leg leaning too far from the platform normal at its platform joint.
    #[error("leg {} leans {:.1}° from the platform normal at its platform joint, the joint allows {:.1}°", .leg + 1, .angle_rad.to_degrees(), .max_rad.to_degrees())]
    PlatformJointAngle {
        leg: usize,
        angle_rad: f64,
        max_rad: f64,
    },
    /// Two leg axes closer than the minimum distance.
    #[error("legs {} and {} come within {:.1} mm of each other, the minimum is {:.1} mm", .legs.0 + 1, .legs.1 + 1, .distance_m * 1e3, .min_m * 1e3)]
    LegClearance {
        legs: (usize, usize),
        distance_m: f64,
        min_m: f64,
    },
    /// The platform joints are not above the base plane (IK has no physical solution).
    #[error("platform joint of leg {} is {:.1} mm above the base plane; it must be above it", .leg + 1, .height_m * 1e3)]
    BelowBase { leg: usize, height_m: f64 },
}

/// The smallest distance between segments `[a0, a1]` and `[b0, b1]`, m, and the parameters
/// `(s, t) ∈ [0, 1]²` of the closest points `a0 + s(a1 − a0)`, `b0 + t(b1 − b0)`.
///
/// Minimises `|a(s) − b(t)|²` over the unit square: the unconstrained minimum of the
/// quadratic, clamped to an edge when it lies outside, with the other parameter re-solved
/// on that edge (degenerate segments and parallel segments handled separately).
pub fn segment_distance_m(a0: Vec3, a1: Vec3, b0: Vec3, b1: Vec3) -> (f64, f64, f64) {
    let da = sub3(a1, a0);
    let db = sub3(b1, b0);
    let (squared, s, t) =
        segment_distance_squared(da, dot3(da, da), db, dot3(db, db), sub3(a0, b0));
    (squared.sqrt(), s, t)
}

/// [`segment_distance_m`]'s minimisation for segments `a0 + s·da`, `b0 + t·db` given
/// `aa = |da|²`, `bb = |db|²` and `r = a0 − b0`: the squared distance, `s`, `t`.
fn segment_distance_squared(da: Vec3, aa: f64, db: Vec3, bb: f64, r: Vec3) -> (f64, f64, f64) {
    const TINY: f64 = 1e-18;
    let rb = dot3(db, r);
    let (s, t) = if aa <= TINY && bb <= TINY {
        (0.0, 0.0)
    } else if aa <= TINY {
        (0.0, (rb / bb).clamp(0.0, 1.0))
    } else {
        let ra = dot3(da, r);
        if bb <= TINY {
            ((-ra / aa).clamp(0.0, 1.0), 0.0)
        } else {
            let ab = dot3(da, db);
            let denominator = aa * bb - ab * ab;
            // Parallel segments: any s gives a closest pair; start from s = 0.
            let mut s = if denominator > TINY * aa * bb {
                ((ab * rb - ra * bb) / denominator).clamp(0.0, 1.0)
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
            (s, t)
        }
    };
    // a(s) − b(t) = r + s·da − t·db.
    let d = [
        r[0] + s * da[0] - t * db[0],
        r[1] + s * da[1] - t * db[1],
        r[2] + s * da[2] - t * db[2],
    ];
    (dot3(d, d), s, t)
}

/// Geometric quantities of a pose that the mechanism limits apply to.
///
/// The joint angles are kept as their cosines (what the limits are compared with); the
/// angles themselves are [`PoseClearances::base_joint_angle_rad`] and
/// [`PoseClearances::platform_joint_angle_rad`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseClearances {
    /// Leg lengths (eq. 7), m.
    pub leg_length_m: [f64; 6],
    /// Cosine of the angle between each leg and the base normal, `n_i·e_z`.
    pub base_joint_angle_cos: [f64; 6],
    /// Cosine of the angle between each leg and the platform normal, `n_i·(R·e_z)`.
    pub platform_joint_angle_cos: [f64; 6],
    /// The closest pair of leg axes and their distance, m.
    pub closest_legs: (usize, usize),
    pub closest_leg_distance_m: f64,
    /// Height of the lowest platform joint above the base plane, and its leg.
    pub lowest_platform_joint: (usize, f64),
}

/// `acos` of a cosine that rounding may have pushed just beyond ±1, rad.
fn angle_from_cos_rad(cos: f64) -> f64 {
    cos.clamp(-1.0, 1.0).acos()
}

impl PoseClearances {
    /// Angle between each leg and the base normal, rad.
    pub fn base_joint_angle_rad(&self) -> [f64; 6] {
        self.base_joint_angle_cos.map(angle_from_cos_rad)
    }

    /// Angle between each leg and the platform normal `R·e_z`, rad.
    pub fn platform_joint_angle_rad(&self) -> [f64; 6] {
        self.platform_joint_angle_cos.map(angle_from_cos_rad)
    }
}

/// The 15 pairs of legs, neighbours (sharing a base or a platform joint pair) first.
const LEG_PAIRS_NEIGHBOURS_FIRST: [(usize, usize); 15] = [
    (0, 1),
    (1, 2),
    (2, 3),
    (3, 4),
    (4, 5),
    (0, 5),
    (0, 2),
    (0, 3),
    (0, 4),
    (1, 3),
    (1, 4),
    (1, 5),
    (2, 4),
    (2, 5),
    (3, 5),
];

/// Leg lengths, joint angles (as cosines) and the closest pair of leg axes at `pose`.
pub fn pose_clearances(geometry: &Geometry, pose: &[f64; 6]) -> PoseClearances {
    let legs = inverse_kinematics(geometry, pose);
    let r = rotation_matrix(pose[3], pose[4], pose[5]);
    let platform_normal = [r[0][2], r[1][2], r[2][2]];
    let leg_vector = legs.vector_m;
    let length_squared = leg_vector.map(|v| dot3(v, v));
    let base_cos = legs.unit.map(|n| n[2]);
    let platform_cos = legs.unit.map(|n| dot3(n, platform_normal));
    // The platform joint is `b + L`.
    let mut lowest = (0, f64::INFINITY);
    for (leg, (b, v)) in geometry.base_joints_m.iter().zip(&leg_vector).enumerate() {
        let top_z = b[2] + v[2];
        if top_z < lowest.1 {
            lowest = (leg, top_z);
        }
    }
    // The closest pair of leg axes, by squared distance (one square root, for the closest).
    // Neighbouring legs (the likely closest) come first; a pair whose bounding boxes are
    // already farther apart than the closest pair so far cannot be closer and is skipped
    // (the box distance is a lower bound of the segment distance). Equal distances keep the
    // first pair in (i, j) order, as a scan in that order would.
    let mut box_low = [[0.0; 3]; 6];
    let mut box_high = [[0.0; 3]; 6];
    for leg in 0..6 {
        let b = geometry.base_joints_m[leg];
        for c in 0..3 {
            let top = b[c] + leg_vector[leg][c];
            box_low[leg][c] = b[c].min(top);
            box_high[leg][c] = b[c].max(top);
        }
    }
    let mut closest = ((0, 1), f64::INFINITY);
    for (i, j) in LEG_PAIRS_NEIGHBOURS_FIRST {
        let mut box_gap_squared = 0.0;
        for c in 0..3 {
            let gap = (box_low[j][c] - box_high[i][c]).max(box_low[i][c] - box_high[j][c]);
            if gap > 0.0 {
                box_gap_squared += gap * gap;
            }
        }
        if box_gap_squared > closest.1 {
            continue;
        }
        let (squared, _, _) = segment_distance_squared(
            leg_vector[i],
            length_squared[i],
            leg_vector[j],
            length_squared[j],
            sub3(geometry.base_joints_m[i], geometry.base_joints_m[j]),
        );
        if squared < closest.1 || (squared == closest.1 && (i, j) < closest.0) {
            closest = ((i, j), squared);
        }
    }
    PoseClearances {
        leg_length_m: legs.length_m,
        base_joint_angle_cos: base_cos,
        platform_joint_angle_cos: platform_cos,
        closest_legs: closest.0,
        closest_leg_distance_m: closest.1.sqrt(),
        lowest_platform_joint: lowest,
    }
}

/// The smallest cosine of a joint angle within `max_rad`: `angle ≤ max` ⇔ `cos ≥ this` for
/// angles in `[0, π]`. A NaN limit rejects every angle, as `angle <= NaN` would.
fn min_cos_for_max_angle(max_rad: f64) -> f64 {
    if max_rad >= std::f64::consts::PI {
        f64::NEG_INFINITY
    } else if max_rad < 0.0 {
        f64::INFINITY
    } else {
        max_rad.cos()
    }
}

/// Checks a pose against the stroke (`params.leg`), the joint angles and the leg clearance.
/// Returns the first limit broken, in that order. Joint angles are compared as cosines
/// (`cos θ ≥ cos θ_max`); the angle is taken only for the violation reported.
pub fn check_pose(
    params: &Params,
    geometry: &Geometry,
    limits: &MechanismLimits,
    pose: &[f64; 6],
) -> Result<PoseClearances, PoseViolation> {
    let c = pose_clearances(geometry, pose);
    let (leg, height_m) = c.lowest_platform_joint;
    if !(height_m > 0.0) {
        return Err(PoseViolation::BelowBase { leg, height_m });
    }
    let (min_m, max_m) = (params.leg.stroke_min_m, params.leg.stroke_max_m);
    for (leg, &length_m) in c.leg_length_m.iter().enumerate() {
        if !(length_m >= min_m && length_m <= max_m) {
            return Err(PoseViolation::Stroke {
                leg,
                length_m,
                min_m,
                max_m,
            });
        }
    }
    let base_min_cos = min_cos_for_max_angle(limits.max_base_joint_angle_rad);
    let platform_min_cos = min_cos_for_max_angle(limits.max_platform_joint_angle_rad);
    for leg in 0..6 {
        // A NaN cosine or a NaN limit (NaN threshold) fails `>=`, so it is a violation.
        if !(c.base_joint_angle_cos[leg] >= base_min_cos) {
            return Err(PoseViolation::BaseJointAngle {
                leg,
                angle_rad: angle_from_cos_rad(c.base_joint_angle_cos[leg]),
                max_rad: limits.max_base_joint_angle_rad,
            });
        }
        if !(c.platform_joint_angle_cos[leg] >= platform_min_cos) {
            return Err(PoseViolation::PlatformJointAngle {
                leg,
                angle_rad: angle_from_cos_rad(c.platform_joint_angle_cos[leg]),
                max_rad: limits.max_platform_joint_angle_rad,
            });
        }
    }
    if !(c.closest_leg_distance_m >= limits.min_leg_axis_distance_m) {
        return Err(PoseViolation::LegClearance {
            legs: c.closest_legs,
            distance_m: c.closest_leg_distance_m,
            min_m: limits.min_leg_axis_distance_m,
        });
    }
    Ok(c)
}

/// What one DC-motor ball-screw leg can deliver from the supply voltage (eqs. 8–14 in steady
/// state, `İ = 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorCapability {
    /// Supply voltage, V.
    pub supply_v: f64,
    /// No-load leg speed `(V_supply/K_b)·p/(2πn)`, m/s: the back-EMF equals the supply.
    pub no_load_speed_m_s: f64,
    /// Stall force `(K_t·V_supply/R)·2πn/p`, N: the leg at rest with the full supply applied.
    pub stall_force_n: f64,
    /// `K_t/K_a`, N/A, and `K_b·2πn/p`, V·s/m, and R, Ω: the torque–speed line's constants.
    force_per_current_n_per_a: f64,
    back_emf_v_s_per_m: f64,
    resistance_ohm: f64,
}

impl ActuatorCapability {
    /// The capability of the parameter set's legs at its supply voltage.
    pub fn from_params(params: &Params) -> ActuatorCapability {
        Self::at_supply(
            &ActuatorConstants::from_params(params),
            params.drive.supply_voltage_v,
        )
    }

    /// The capability at `supply_v`.
    pub fn at_supply(actuator: &ActuatorConstants, supply_v: f64) -> ActuatorCapability {
        ActuatorCapability {
            supply_v,
            no_load_speed_m_s: supply_v / actuator.back_emf_v_s_per_m,
            stall_force_n: actuator.force_per_current_n_per_a * supply_v / actuator.resistance_ohm,
            force_per_current_n_per_a: actuator.force_per_current_n_per_a,
            back_emf_v_s_per_m: actuator.back_emf_v_s_per_m,
            resistance_ohm: actuator.resistance_ohm,
        }
    }

    /// The motor force range `[min, max]`, N, available at leg speed `v`: the torque–speed line
    /// `(K_t/K_a)·(±V_supply − K_b·(2πn/p)·v)/R` (eq. 8 with `İ = 0`, eq. 14). At `v = 0` it is
    /// `±stall`; the upper end falls to zero at the no-load speed.
    pub fn force_range_at_speed_n(&self, leg_speed_m_s: f64) -> (f64, f64) {
        let emf_v = self.back_emf_v_s_per_m * leg_speed_m_s;
        let k = self.force_per_current_n_per_a / self.resistance_ohm;
        (k * (-self.supply_v - emf_v), k * (self.supply_v - emf_v))
    }
}

/// A motion the legs cannot deliver.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum MotionViolation {
    /// `|L̇|` above the no-load speed.
    #[error("leg {} needs {:.1} mm/s, the actuator's no-load speed is {:.1} mm/s (V_supply = {} V)", .leg + 1, .speed_m_s.abs() * 1e3, .no_load_m_s * 1e3, .supply_v)]
    Speed {
        leg: usize,
        speed_m_s: f64,
        no_load_m_s: f64,
        supply_v: f64,
    },
    /// The motor force needed lies outside the torque–speed line's range at that speed.
    #[error("leg {} needs {:.0} N of motor force at {:.1} mm/s, the actuator gives {:.0} to {:.0} N there (stall {:.0} N at V_supply = {} V)", .leg + 1, .force_n, .speed_m_s * 1e3, .available_n.0, .available_n.1, .stall_n, .supply_v)]
    Force {
        leg: usize,
        force_n: f64,
        speed_m_s: f64,
        available_n: (f64, f64),
        stall_n: f64,
        supply_v: f64,
    },
}

/// Checks leg speeds and motor forces against the capability: first `|L̇_i| ≤ v_no_load`,
/// then `F_i` within [`ActuatorCapability::force_range_at_speed_n`] at `L̇_i`.
pub fn check_motion(
    capability: &ActuatorCapability,
    leg_speed_m_s: &[f64; 6],
    motor_force_n: &[f64; 6],
) -> Result<(), MotionViolation> {
    for leg in 0..6 {
        let v = leg_speed_m_s[leg];
        if !(v.abs() <= capability.no_load_speed_m_s) {
            return Err(MotionViolation::Speed {
                leg,
                speed_m_s: v,
                no_load_m_s: capability.no_load_speed_m_s,
                supply_v: capability.supply_v,
            });
        }
    }
    for leg in 0..6 {
        let v = leg_speed_m_s[leg];
        let (low, high) = capability.force_range_at_speed_n(v);
        let f = motor_force_n[leg];
        if !(f >= low && f <= high) {
            return Err(MotionViolation::Force {
                leg,
                force_n: f,
                speed_m_s: v,
                available_n: (low, high),
                stall_n: capability.stall_force_n,
                supply_v: capability.supply_v,
            });
        }
    }
    Ok(())
}

/// The Jacobian is singular at this pose: the leg forces are not determined.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("the Jacobian is singular at pose {pose:?}")]
pub struct SingularPose {
    pub pose: [f64; 6],
}

/// The motor force `(K_t/K_a)·I` each leg must produce for the platform to follow
/// `(X, Ẋ, Ẍ)` exactly, N: eq. (1) solved for the leg force, `F = J^{-T}(MẌ + VẊ + G)`, plus
/// the actuator's own inertia and friction (eq. 12): `F_motor = F + (M_a/K_a)·L̈ + (N_a/K_a)·L̇`
/// with `L̇ = JẊ` (eq. 5) and `L̈ = J̇Ẋ + JẌ` (eq. 6). Steady current (`İ = 0`): the
/// electrical transient (`L/R` ≈ 0.1 ms) is not included.
pub fn motor_force_needed_n(
    model: &Model,
    pose: &[f64; 6],
    pose_rate: &[f64; 6],
    pose_acceleration: &[f64; 6],
) -> Result<[f64; 6], SingularPose> {
    let dynamics = model.inverse_dynamics(pose, pose_rate, pose_acceleration);
    // Jᵀ·F = M·Ẍ + V·Ẋ + G, with Jᵀ written directly (no copy-transpose).
    let mut jacobian_t = [[0.0; 6]; 6];
    for (leg, row) in dynamics.jacobian.iter().enumerate() {
        for (column, &v) in row.iter().enumerate() {
            jacobian_t[column][leg] = v;
        }
    }
    let platform_force = lu_solve6(&jacobian_t, &dynamics.generalized_force)
        .map_err(|_| SingularPose { pose: *pose })?;
    let mut force = [0.0; 6];
    for (i, a) in model.leg_actuators().iter().enumerate() {
        force[i] = platform_force[i]
            + a.reflected_mass_kg * dynamics.leg_acceleration_m_s2[i]
            + a.reflected_damping_n_s_per_m * dynamics.leg_rate_m_s[i];
    }
    Ok(force)
}
