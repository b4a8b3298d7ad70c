//! Checks a scenario's reference trajectory against the mechanism and the actuators before
//! anything runs: every sample at the controller period must be reachable (IK, eq. 7) within
//! the strokes, joint angles and leg clearance, and the legs must be able to deliver its speed
//! and force from the supply (eqs. 8–14, via `stewart_model::limits`).
//!
//! Derivatives are finite differences of the reference itself: leg speed
//! `L̇(t) ≈ (L(t+T) − L(t−T))/2T` at the controller period T, and the pose rate likewise; the
//! pose acceleration `Ẍ(t) ≈ (X(t+w) − 2X(t) + X(t−w))/w²` over an averaging window
//! `w ≥ T` ([`ReferenceCheckSettings::acceleration_window_s`]), so that a corner in a linear
//! or CSV reference is spread over w instead of asking for an impulse. The motor force needed
//! is [`stewart_model::motor_force_needed_n`]: exact rigid-body and actuator inertia (eq. 1,
//! eq. 12) for a platform that follows the reference exactly, with the current in steady state
//! (the electrical transient, L/R ≈ 0.1 ms, is ignored). Before t = 0 the reference is
//! evaluated as written (offsets are zero before they start).
//!
//! A step (or a sine starting at a non-zero phase) is a deliberate jump: its two sides are both
//! checked for reachability, but no speed or force is asked across it (the controller's
//! saturation takes over); the report counts the samples so exempted.

use crate::reference::{Offset, ReferenceTrajectory};
use serde::Deserialize;
use std::fmt;
use std::path::Path;
use stewart_model::{
    check_motion, check_pose, inverse_kinematics, motor_force_needed_n, ActuatorCapability,
    Geometry, MechanismLimits, Model, MotionViolation, Params, PoseViolation,
};

/// `reference_checks:` in a scenario: what a reference the hardware cannot follow does.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceCheckMode {
    /// Refuse the scenario (exit 2), naming the time, the leg and the limit.
    #[default]
    Enforce,
    /// Print the violation as a warning and run anyway (for scenarios meant to saturate).
    Warn,
}

/// Limits the check applies beyond the parameter set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceCheckSettings {
    pub limits: MechanismLimits,
    /// Averaging window of the acceleration, s (default 10 ms: about the mechanical time
    /// constant of a leg, `(M_a/K_a + m)·R/(K_t K_b (2πn/p)²)`, here ≈ 5 ms).
    pub acceleration_window_s: f64,
}

impl Default for ReferenceCheckSettings {
    fn default() -> Self {
        ReferenceCheckSettings {
            limits: MechanismLimits::default(),
            acceleration_window_s: 0.01,
        }
    }
}

/// What limit the reference breaks.
#[derive(Debug, Clone, PartialEq)]
pub enum ViolationKind {
    Pose(PoseViolation),
    Motion(MotionViolation),
    /// The Jacobian is singular: the leg forces are undetermined.
    Singular,
}

/// A reference sample the hardware cannot follow.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceViolation {
    pub t_s: f64,
    pub kind: ViolationKind,
}

impl ReferenceViolation {
    /// What to change, for the `help:` line.
    pub fn advice(&self) -> &'static str {
        match &self.kind {
            ViolationKind::Pose(PoseViolation::Stroke { .. } | PoseViolation::BelowBase { .. }) => {
                "keep the reference inside the workspace (see `stewart-run inspect --workspace`) or widen leg.stroke_min_m / leg.stroke_max_m"
            }
            ViolationKind::Pose(
                PoseViolation::BaseJointAngle { .. } | PoseViolation::PlatformJointAngle { .. },
            ) => "reduce the tilt or the offset of the reference (see `stewart-run inspect --workspace`)",
            ViolationKind::Pose(PoseViolation::LegClearance { .. }) => {
                "reduce the yaw or tilt of the reference: two legs would collide"
            }
            ViolationKind::Motion(MotionViolation::Speed { .. }) => {
                "slow the reference or raise drive.supply_voltage_v"
            }
            ViolationKind::Motion(MotionViolation::Force { .. }) => {
                "lower the reference's acceleration (longer segments, lower frequency) or raise drive.supply_voltage_v"
            }
            ViolationKind::Singular => "move the reference away from the singular pose",
        }
    }
}

impl fmt::Display for ReferenceViolation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "reference at t = {:.3} s: ", self.t_s)?;
        match &self.kind {
            ViolationKind::Pose(v) => write!(f, "{v}"),
            ViolationKind::Motion(v) => write!(f, "{v}"),
            ViolationKind::Singular => write!(f, "the Jacobian is singular"),
        }
    }
}

/// What the reference asks of the hardware over the whole run.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceReport {
    pub samples: u64,
    /// Largest `|L̇|` over the checked samples, m/s, against the no-load speed.
    pub peak_leg_speed_m_s: f64,
    pub no_load_speed_m_s: f64,
    /// Largest `|F_motor|`, N, against the stall force.
    pub peak_motor_force_n: f64,
    pub stall_force_n: f64,
    /// Smallest distance between two leg axes, m.
    pub min_leg_distance_m: f64,
    /// Samples whose derivatives straddle a jump and were not speed/force checked.
    pub samples_across_jumps: u64,
    /// The first sample the hardware cannot follow.
    pub violation: Option<ReferenceViolation>,
}

impl fmt::Display for ReferenceReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} samples: peak leg speed {:.1} mm/s (no-load {:.1}), peak motor force {:.0} N (stall {:.0}), closest legs {:.1} mm",
            self.samples,
            self.peak_leg_speed_m_s * 1e3,
            self.no_load_speed_m_s * 1e3,
            self.peak_motor_force_n,
            self.stall_force_n,
            self.min_leg_distance_m * 1e3
        )?;
        if self.samples_across_jumps > 0 {
            write!(
                f,
                ", {} samples next to a step not speed/force checked",
                self.samples_across_jumps
            )?;
        }
        Ok(())
    }
}

/// Times at which the reference jumps (steps; sines that start at a non-zero value).
fn jump_times_s(reference: &ReferenceTrajectory) -> Vec<f64> {
    reference
        .offsets
        .iter()
        .filter_map(|offset| match *offset {
            Offset::Step {
                amplitude, at_s, ..
            } if amplitude != 0.0 => Some(at_s),
            Offset::Sine {
                amplitude,
                phase_rad,
                start_s,
                ..
            } if (amplitude * phase_rad.sin()).abs() > 1e-12 => Some(start_s),
            _ => None,
        })
        .collect()
}

/// Checks every sample `t = k·T`, `k = 0..=N`, of `reference` for the parameter set `params`
/// at the controller period `period_s` (T) over `periods` (N) periods.
pub fn check_reference(
    params: &Params,
    reference: &ReferenceTrajectory,
    period_s: f64,
    periods: u64,
    settings: &ReferenceCheckSettings,
) -> ReferenceReport {
    let geometry = Geometry::from_params(params);
    let capability = ActuatorCapability::from_params(params);
    let mut report = ReferenceReport {
        samples: periods + 1,
        peak_leg_speed_m_s: 0.0,
        no_load_speed_m_s: capability.no_load_speed_m_s,
        peak_motor_force_n: 0.0,
        stall_force_n: capability.stall_force_n,
        min_leg_distance_m: f64::INFINITY,
        samples_across_jumps: 0,
        violation: None,
    };
    // The parameter set was validated when the scenario was resolved.
    let Ok(model) = Model::new(params) else {
        return report;
    };
    let window_s = settings.acceleration_window_s.max(period_s);
    let jumps = jump_times_s(reference);
    let straddles = |t_s: f64, half_width_s: f64| {
        jumps
            .iter()
            .any(|&j| j > t_s - half_width_s - 1e-12 && j <= t_s + half_width_s + 1e-12)
    };
    let pose_at = |t_s: f64| reference.pose_at(t_s);
    let legs_at = |pose: &[f64; 6]| inverse_kinematics(&geometry, pose).length_m;
    let fail = |mut report: ReferenceReport, t_s, kind| {
        report.violation = Some(ReferenceViolation { t_s, kind });
        report
    };
    // The poses and legs at t − T and t, slid along one sample at a time (each pose at its
    // sample's time k·T, as the run evaluates it).
    let (mut behind, mut pose) = (pose_at(-period_s), pose_at(0.0));
    let (mut legs_behind, mut legs) = (legs_at(&behind), legs_at(&pose));
    // A sample is judged on its five poses (t − w, t − T, t, t + T, t + w) and on whether it
    // straddles a jump, nothing else: a sample with the same as the one before it (a reference
    // holding still) is judged the same, and is not evaluated again.
    let mut judged: Option<([[f64; 6]; 5], bool)> = None;
    for k in 0..report.samples {
        let t_s = k as f64 * period_s;
        let ahead = pose_at((k + 1) as f64 * period_s);
        // IK is a pure function of the pose: a reference holding still needs it once.
        let legs_ahead = if ahead == pose { legs } else { legs_at(&ahead) };
        let key = (
            [
                pose_at(t_s - window_s),
                behind,
                pose,
                ahead,
                pose_at(t_s + window_s),
            ],
            straddles(t_s, window_s),
        );
        if judged.as_ref() == Some(&key) {
            report.samples_across_jumps += u64::from(key.1);
        } else {
            let ([w_behind, x_behind, _, x_ahead, w_ahead], across_jump) = key;
            match check_pose(params, &geometry, &settings.limits, &pose) {
                Ok(c) => {
                    report.min_leg_distance_m =
                        report.min_leg_distance_m.min(c.closest_leg_distance_m)
                }
                Err(v) => return fail(report, t_s, ViolationKind::Pose(v)),
            }
            if across_jump {
                report.samples_across_jumps += 1;
            } else {
                let leg_speed: [f64; 6] =
                    std::array::from_fn(|i| (legs_ahead[i] - legs_behind[i]) / (2.0 * period_s));
                let pose_rate: [f64; 6] =
                    std::array::from_fn(|i| (x_ahead[i] - x_behind[i]) / (2.0 * period_s));
                let pose_acceleration: [f64; 6] = std::array::from_fn(|i| {
                    (w_ahead[i] - 2.0 * pose[i] + w_behind[i]) / (window_s * window_s)
                });
                let Ok(force) = motor_force_needed_n(&model, &pose, &pose_rate, &pose_acceleration)
                else {
                    return fail(report, t_s, ViolationKind::Singular);
                };
                for i in 0..6 {
                    report.peak_leg_speed_m_s = report.peak_leg_speed_m_s.max(leg_speed[i].abs());
                    report.peak_motor_force_n = report.peak_motor_force_n.max(force[i].abs());
                }
                if let Err(v) = check_motion(&capability, &leg_speed, &force) {
                    return fail(report, t_s, ViolationKind::Motion(v));
                }
            }
            judged = Some(key);
        }
        (behind, pose) = (pose, ahead);
        (legs_behind, legs) = (legs, legs_ahead);
    }
    report
}

/// `validate`'s line about the reference of the scenario `file` (and its warning, if any).
pub fn print_report(report: Option<&ReferenceReport>, file: &Path) {
    if let Some(report) = report {
        outln!("      reference: {report}");
    }
    print_warning(report, file);
}

/// The violation a `reference_checks: warn` scenario (`file`) runs with, on stderr.
pub fn print_warning(report: Option<&ReferenceReport>, file: &Path) {
    if let Some(v) = report.and_then(|r| r.violation.as_ref()) {
        eprintln!(
            "{}: warning: {v} (running anyway: `reference_checks: warn`)",
            file.display()
        );
    }
}
