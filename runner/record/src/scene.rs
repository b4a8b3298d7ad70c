//! The Foxglove `/scene` message, a 3D scene of the base plate, the platform plate and the six
//! legs, and the frame names and rotations it shares with `/tf` ([`super::robot`]).

use foxglove::messages::{
    line_primitive, Color, CylinderPrimitive, LinePrimitive, Point3, Pose, Quaternion, SceneEntity,
    SceneUpdate, Timestamp, Vector3,
};

/// Frame ids used in `/tf` and `/scene` (the URDF's link names).
pub const BASE_FRAME: &str = "base";
pub const PLATFORM_FRAME: &str = "platform";

/// Plate thickness drawn in the scene, metres.
const PLATE_THICKNESS_M: f64 = 0.006;
const LEG_THICKNESS_M: f64 = 0.012;

/// Geometry needed to draw the platform (from the parameter set).
#[derive(Debug, Clone)]
pub struct SceneGeometry {
    /// Base joint centres `b_i` in the base frame, metres.
    pub base_joints_m: [[f64; 3]; 6],
    /// Platform joint centres `p_i` in the platform frame, metres.
    pub platform_joints_m: [[f64; 3]; 6],
}

/// A protobuf timestamp for simulation time `t_ns`.
pub fn timestamp(t_ns: u64) -> Timestamp {
    Timestamp::new((t_ns / 1_000_000_000) as u32, (t_ns % 1_000_000_000) as u32)
}

/// Rotation `R = Rz(yaw)·Ry(pitch)·Rx(roll)` as a unit quaternion `[x, y, z, w]`.
pub fn quaternion_from_euler(roll_rad: f64, pitch_rad: f64, yaw_rad: f64) -> [f64; 4] {
    let (sr, cr) = (roll_rad / 2.0).sin_cos();
    let (sp, cp) = (pitch_rad / 2.0).sin_cos();
    let (sy, cy) = (yaw_rad / 2.0).sin_cos();
    [
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    ]
}

/// Rotates `v` by the unit quaternion `q = [x, y, z, w]`.
pub fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let [x, y, z, w] = q;
    // v' = v + 2w (u × v) + 2 u × (u × v), u = (x, y, z).
    let u = [x, y, z];
    let uv = cross(u, v);
    let uuv = cross(u, uv);
    [
        v[0] + 2.0 * (w * uv[0] + uuv[0]),
        v[1] + 2.0 * (w * uv[1] + uuv[1]),
        v[2] + 2.0 * (w * uv[2] + uuv[2]),
    ]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn plate(radius_m: f64, color: Color) -> CylinderPrimitive {
    CylinderPrimitive {
        pose: Some(Pose {
            position: Some(Vector3 {
                x: 0.0,
                y: 0.0,
                z: 0.0,
            }),
            orientation: Some(Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            }),
        }),
        size: Some(Vector3 {
            x: 2.0 * radius_m,
            y: 2.0 * radius_m,
            z: PLATE_THICKNESS_M,
        }),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: Some(color),
    }
}

fn radius(points: &[[f64; 3]; 6]) -> f64 {
    points
        .iter()
        .map(|p| (p[0] * p[0] + p[1] * p[1]).sqrt())
        .fold(0.0, f64::max)
}

fn entity(t_ns: u64, frame: &str, id: &str) -> SceneEntity {
    SceneEntity {
        timestamp: Some(timestamp(t_ns)),
        frame_id: frame.to_string(),
        id: id.to_string(),
        frame_locked: true,
        ..Default::default()
    }
}

/// The scene at `pose`: plates in their own frames, legs as lines in the base frame.
pub fn scene_update(t_ns: u64, geometry: &SceneGeometry, pose: &[f64; 6]) -> SceneUpdate {
    let mut base = entity(t_ns, BASE_FRAME, "base_plate");
    base.cylinders.push(plate(
        radius(&geometry.base_joints_m),
        Color {
            r: 0.35,
            g: 0.35,
            b: 0.4,
            a: 1.0,
        },
    ));
    let mut platform = entity(t_ns, PLATFORM_FRAME, "platform_plate");
    platform.cylinders.push(plate(
        radius(&geometry.platform_joints_m),
        Color {
            r: 0.2,
            g: 0.5,
            b: 0.8,
            a: 0.9,
        },
    ));
    let q = quaternion_from_euler(pose[3], pose[4], pose[5]);
    let mut points = Vec::with_capacity(12);
    for (b, p) in geometry
        .base_joints_m
        .iter()
        .zip(&geometry.platform_joints_m)
    {
        let rotated = rotate(q, *p);
        points.push(Point3 {
            x: b[0],
            y: b[1],
            z: b[2],
        });
        points.push(Point3 {
            x: rotated[0] + pose[0],
            y: rotated[1] + pose[1],
            z: rotated[2] + pose[2],
        });
    }
    let mut legs = entity(t_ns, BASE_FRAME, "legs");
    legs.lines.push(LinePrimitive {
        r#type: line_primitive::Type::LineList as i32,
        pose: None,
        thickness: LEG_THICKNESS_M,
        scale_invariant: false,
        points,
        color: Some(Color {
            r: 0.9,
            g: 0.6,
            b: 0.1,
            a: 1.0,
        }),
        colors: vec![],
        indices: vec![],
    });
    SceneUpdate {
        deletions: vec![],
        entities: vec![base, platform, legs],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// R = Rz(yaw)·Ry(pitch)·Rx(roll) as a matrix, written out independently.
    fn matrix(roll: f64, pitch: f64, yaw: f64) -> [[f64; 3]; 3] {
        let (sr, cr) = roll.sin_cos();
        let (sp, cp) = pitch.sin_cos();
        let (sy, cy) = yaw.sin_cos();
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    }

    #[test]
    fn quaternion_rotates_like_the_zyx_matrix() {
        let (roll, pitch, yaw) = (0.3, -0.2, 1.1);
        let q = quaternion_from_euler(roll, pitch, yaw);
        let m = matrix(roll, pitch, yaw);
        let v = [0.1, -0.4, 0.7];
        let by_q = rotate(q, v);
        for row in 0..3 {
            let by_m: f64 = (0..3).map(|c| m[row][c] * v[c]).sum();
            assert!((by_q[row] - by_m).abs() < 1e-12);
        }
        let norm: f64 = q.iter().map(|c| c * c).sum();
        assert!((norm - 1.0).abs() < 1e-12);
    }
}
