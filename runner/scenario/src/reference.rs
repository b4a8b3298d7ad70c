//! The reference pose as a function of simulation time: an absolute source plus offsets.

use serde::Deserialize;
use std::f64::consts::TAU;

pub type Pose = [f64; 6];

/// How waypoints are joined.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    /// Minimum-jerk quintic per segment: zero velocity and acceleration at every waypoint.
    #[default]
    MinimumJerk,
    /// Cubic Hermite with Catmull–Rom tangents (zero at the ends): passes through waypoints
    /// without stopping.
    CubicHermite,
    /// Straight lines (velocity jumps at waypoints).
    Linear,
}

/// Pose axis names used by offsets and pose-shaped signals.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    X,
    Y,
    Z,
    Roll,
    Pitch,
    Yaw,
}

impl Axis {
    pub fn index(self) -> usize {
        self as usize
    }
}

/// A resolved reference trajectory, evaluated at controller sampling instants.
#[derive(Debug, Clone)]
pub struct ReferenceTrajectory {
    pub base: BaseReference,
    pub offsets: Vec<Offset>,
}

/// Where the reference comes from before offsets are added.
#[derive(Debug, Clone)]
pub enum BaseReference {
    Hold(Pose),
    /// Timed poses (strictly increasing times) joined by `interpolation`.
    Waypoints {
        interpolation: Interpolation,
        points: Vec<(f64, Pose)>,
    },
}

#[derive(Debug, Clone, Copy)]
pub enum Offset {
    Step {
        axis: Axis,
        amplitude: f64,
        at_s: f64,
    },
    Ramp {
        axis: Axis,
        rate: f64,
        start_s: f64,
        end_s: f64,
    },
    Sine {
        axis: Axis,
        amplitude: f64,
        frequency_hz: f64,
        phase_rad: f64,
        start_s: f64,
    },
    Circle {
        radius_m: f64,
        frequency_hz: f64,
        start_s: f64,
    },
}

impl ReferenceTrajectory {
    /// The reference pose at time `t_s`.
    pub fn pose_at(&self, t_s: f64) -> Pose {
        let mut pose = self.base.pose_at(t_s);
        for offset in &self.offsets {
            offset.add_to(&mut pose, t_s);
        }
        pose
    }
}

impl BaseReference {
    fn pose_at(&self, t_s: f64) -> Pose {
        match self {
            BaseReference::Hold(pose) => *pose,
            BaseReference::Waypoints {
                interpolation,
                points,
            } => interpolate(*interpolation, points, t_s),
        }
    }
}

impl Offset {
    fn add_to(&self, pose: &mut Pose, t_s: f64) {
        match *self {
            Offset::Step {
                axis,
                amplitude,
                at_s,
            } => {
                if t_s >= at_s {
                    add_on_axis(pose, axis.index(), amplitude);
                }
            }
            Offset::Ramp {
                axis,
                rate,
                start_s,
                end_s,
            } => {
                add_on_axis(
                    pose,
                    axis.index(),
                    rate * (t_s.min(end_s) - start_s).max(0.0),
                );
            }
            Offset::Sine {
                axis,
                amplitude,
                frequency_hz,
                phase_rad,
                start_s,
            } => {
                if t_s >= start_s {
                    let value =
                        amplitude * (TAU * frequency_hz * (t_s - start_s) + phase_rad).sin();
                    add_on_axis(pose, axis.index(), value);
                }
            }
            Offset::Circle {
                radius_m,
                frequency_hz,
                start_s,
            } => {
                if t_s >= start_s {
                    let angle_rad = TAU * frequency_hz * (t_s - start_s);
                    pose[0] += radius_m * (angle_rad.cos() - 1.0);
                    pose[1] += radius_m * angle_rad.sin();
                }
            }
        }
    }
}

/// `pose[axis] += value`, written as a choice on each of the six axes so that the pose stays
/// in registers: a store to one computed index of it, read back whole, stalls the CPU's store
/// forwarding (most of what `pose_at` cost).
#[inline(always)]
fn add_on_axis(pose: &mut Pose, axis: usize, value: f64) {
    for (i, coordinate) in pose.iter_mut().enumerate() {
        let sum = *coordinate + value;
        *coordinate = if i == axis { sum } else { *coordinate };
    }
}

/// Interpolates timed poses; before the first point the first pose, after the last the last.
fn interpolate(interpolation: Interpolation, points: &[(f64, Pose)], t_s: f64) -> Pose {
    let (first, last) = match (points.first(), points.last()) {
        (Some(first), Some(last)) => (first, last),
        _ => return [0.0; 6],
    };
    if t_s <= first.0 {
        return first.1;
    }
    if t_s >= last.0 {
        return last.1;
    }
    let segment = points.windows(2).position(|w| t_s < w[1].0).unwrap_or(0);
    let (t0, p0) = points[segment];
    let (t1, p1) = points[segment + 1];
    let duration_s = t1 - t0;
    let s = (t_s - t0) / duration_s;
    let mut pose = [0.0; 6];
    for axis in 0..6 {
        pose[axis] = match interpolation {
            Interpolation::Linear => p0[axis] + (p1[axis] - p0[axis]) * s,
            // Minimum jerk: 10 s³ − 15 s⁴ + 6 s⁵ (zero velocity and acceleration at both ends).
            Interpolation::MinimumJerk => {
                let blend = s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
                p0[axis] + (p1[axis] - p0[axis]) * blend
            }
            Interpolation::CubicHermite => {
                let m0 = catmull_rom_tangent(points, segment, axis) * duration_s;
                let m1 = catmull_rom_tangent(points, segment + 1, axis) * duration_s;
                let s2 = s * s;
                let s3 = s2 * s;
                (2.0 * s3 - 3.0 * s2 + 1.0) * p0[axis]
                    + (s3 - 2.0 * s2 + s) * m0
                    + (-2.0 * s3 + 3.0 * s2) * p1[axis]
                    + (s3 - s2) * m1
            }
        };
    }
    pose
}

/// Slope at waypoint `i` (per second): central difference inside, zero at the ends.
fn catmull_rom_tangent(points: &[(f64, Pose)], i: usize, axis: usize) -> f64 {
    if i == 0 || i + 1 >= points.len() {
        return 0.0;
    }
    let (ta, pa) = points[i - 1];
    let (tb, pb) = points[i + 1];
    (pb[axis] - pa[axis]) / (tb - ta)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn waypoints(interpolation: Interpolation) -> ReferenceTrajectory {
        let mut p1 = [0.0; 6];
        p1[2] = 1.0;
        let mut p2 = [0.0; 6];
        p2[2] = 3.0;
        ReferenceTrajectory {
            base: BaseReference::Waypoints {
                interpolation,
                points: vec![(0.0, [0.0; 6]), (1.0, p1), (3.0, p2)],
            },
            offsets: vec![],
        }
    }

    #[test]
    fn every_interpolation_passes_through_the_waypoints() {
        for kind in [
            Interpolation::Linear,
            Interpolation::MinimumJerk,
            Interpolation::CubicHermite,
        ] {
            let r = waypoints(kind);
            assert_eq!(r.pose_at(0.0)[2], 0.0);
            assert!((r.pose_at(1.0)[2] - 1.0).abs() < 1e-12);
            assert!((r.pose_at(3.0)[2] - 3.0).abs() < 1e-12);
            assert_eq!(r.pose_at(10.0)[2], 3.0);
        }
    }

    #[test]
    fn minimum_jerk_starts_and_stops_with_zero_velocity_and_is_symmetric() {
        let r = waypoints(Interpolation::MinimumJerk);
        let h = 1e-6;
        let v_start = (r.pose_at(h)[2] - r.pose_at(0.0)[2]) / h;
        let v_end = (r.pose_at(1.0)[2] - r.pose_at(1.0 - h)[2]) / h;
        assert!(
            v_start.abs() < 1e-6 && v_end.abs() < 1e-4,
            "{v_start} {v_end}"
        );
        assert!((r.pose_at(0.5)[2] - 0.5).abs() < 1e-12);
        // Peak velocity of a minimum-jerk move is 15/8 of the mean velocity.
        let v_mid = (r.pose_at(0.5 + h)[2] - r.pose_at(0.5 - h)[2]) / (2.0 * h);
        assert!((v_mid - 1.875).abs() < 1e-6, "{v_mid}");
    }

    #[test]
    fn cubic_hermite_has_continuous_velocity_at_inner_waypoints() {
        let r = waypoints(Interpolation::CubicHermite);
        let h = 1e-6;
        let before = (r.pose_at(1.0)[2] - r.pose_at(1.0 - h)[2]) / h;
        let after = (r.pose_at(1.0 + h)[2] - r.pose_at(1.0)[2]) / h;
        // Catmull–Rom slope at t = 1: (3 − 0) / (3 − 0) = 1 per second.
        assert!((before - 1.0).abs() < 1e-4 && (after - 1.0).abs() < 1e-4);
    }

    #[test]
    fn offsets_add_on_the_base() {
        let r = ReferenceTrajectory {
            base: BaseReference::Hold([0.0, 0.0, 0.25, 0.0, 0.0, 0.0]),
            offsets: vec![
                Offset::Step {
                    axis: Axis::Z,
                    amplitude: 0.01,
                    at_s: 0.5,
                },
                Offset::Ramp {
                    axis: Axis::Yaw,
                    rate: 0.1,
                    start_s: 1.0,
                    end_s: 2.0,
                },
                Offset::Circle {
                    radius_m: 0.02,
                    frequency_hz: 1.0,
                    start_s: 0.0,
                },
            ],
        };
        assert_eq!(r.pose_at(0.0), [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]);
        let late = r.pose_at(3.25);
        assert!((late[2] - 0.26).abs() < 1e-15);
        assert!((late[5] - 0.1).abs() < 1e-15);
        // A quarter turn: x = r (cos − 1) = −r, y = r.
        assert!((late[0] + 0.02).abs() < 1e-12 && (late[1] - 0.02).abs() < 1e-12);
    }
}
