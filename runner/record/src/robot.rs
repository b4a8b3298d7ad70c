//! The platform as a robot model: a URDF of primitive shapes (the `/robot_description` topic)
//! and the pose of each of its links in the base frame (the `/tf` topic).
//!
//! Links: `base` (the root: the base plate), `platform` (the platform plate, at the pose
//! `X = [P, roll, pitch, yaw]`, `R = Rz(yaw)·Ry(pitch)·Rx(roll)`), and per leg `i` = 1..6 the
//! lower part `leg<i>_lower` (the motor and cylinder, a frame at the base joint `b_i`) and the
//! upper part `leg<i>_upper` (the piston rod, a frame at the platform joint `R·p_i + P`, eq. 7).
//! Both leg frames have their z axis along the leg, from `b_i` towards `R·p_i + P`, turned from
//! the base z axis by the shortest rotation; the lower part's cylinder runs up its z axis from
//! the base joint, the upper part's down its z axis from the platform joint. Every link but
//! `base` hangs on a `floating` joint from `base` whose origin is the link's pose at the home
//! pose; viewers place the links from `/tf`, which carries every link's pose at the display rate.

use super::scene::{quaternion_from_euler, rotate, SceneGeometry, BASE_FRAME, PLATFORM_FRAME};
use std::fmt::Write;
use stewart_model::{Geometry, Params};

/// The URDF's robot name (Rerun puts the robot's geometry under this entity path).
pub const ROBOT_NAME: &str = "stewart_platform";

/// Links on `/tf`: the platform, the six lower and the six upper leg parts.
pub const MOVING_LINK_COUNT: usize = 13;

/// Plate thickness and leg radii drawn, metres (as in `/scene`).
const PLATE_THICKNESS_M: f64 = 0.006;
const LOWER_LEG_RADIUS_M: f64 = 0.012;
const UPPER_LEG_RADIUS_M: f64 = 0.006;

/// A link's frame in the base frame: translation, m, and rotation `[x, y, z, w]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkPose {
    pub translation_m: [f64; 3],
    pub rotation: [f64; 4],
}

/// Name of the lower part of leg `leg` (0-based; numbered 1..6 as in the paper).
pub fn lower_link(leg: usize) -> String {
    format!("leg{}_lower", leg + 1)
}

/// Name of the upper part of leg `leg` (0-based).
pub fn upper_link(leg: usize) -> String {
    format!("leg{}_upper", leg + 1)
}

/// The moving links in `/tf` order: `platform`, `leg1_lower` … `leg6_lower`, `leg1_upper` …
/// `leg6_upper`.
pub fn moving_links() -> [String; MOVING_LINK_COUNT] {
    std::array::from_fn(|k| match k {
        0 => PLATFORM_FRAME.to_string(),
        1..=6 => lower_link(k - 1),
        _ => upper_link(k - 7),
    })
}

/// The shortest rotation taking the z axis onto the unit vector `d` (`d_z > -1`), `[x, y, z, w]`:
/// axis `z × d`, angle `acos(d_z)`; its z component is 0.
fn rotation_from_z(d: [f64; 3]) -> [f64; 4] {
    let q = [-d[1], d[0], 0.0, 1.0 + d[2]];
    let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
    q.map(|c| c / norm)
}

/// The pose of every moving link (in [`moving_links`] order) at platform pose `pose`.
pub fn link_poses(geometry: &SceneGeometry, pose: &[f64; 6]) -> [LinkPose; MOVING_LINK_COUNT] {
    let q = quaternion_from_euler(pose[3], pose[4], pose[5]);
    let mut poses = [LinkPose {
        translation_m: [pose[0], pose[1], pose[2]],
        rotation: q,
    }; MOVING_LINK_COUNT];
    for leg in 0..6 {
        let b = geometry.base_joints_m[leg];
        let arm = rotate(q, geometry.platform_joints_m[leg]);
        let top = [arm[0] + pose[0], arm[1] + pose[1], arm[2] + pose[2]];
        let v = [top[0] - b[0], top[1] - b[1], top[2] - b[2]];
        let length = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let rotation = rotation_from_z(v.map(|c| c / length));
        poses[1 + leg] = LinkPose {
            translation_m: b,
            rotation,
        };
        poses[7 + leg] = LinkPose {
            translation_m: top,
            rotation,
        };
    }
    poses
}

/// Roll, pitch, yaw of the unit quaternion `q = [x, y, z, w]` with `R = Rz(yaw)·Ry(pitch)·Rx(roll)`
/// (URDF's `rpy`), for |pitch| < 90°.
pub fn euler_from_quaternion(q: [f64; 4]) -> [f64; 3] {
    let [x, y, z, w] = q;
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    [roll, pitch, yaw]
}

fn plate_radius_m(points: &[[f64; 3]; 6]) -> f64 {
    points
        .iter()
        .map(|p| (p[0] * p[0] + p[1] * p[1]).sqrt())
        .fold(0.0, f64::max)
}

/// Appends a link with one cylinder (axis along the link's z) centred at `z_offset_m`.
fn push_link(
    out: &mut String,
    name: &str,
    radius_m: f64,
    length_m: f64,
    z_offset_m: f64,
    rgba: &str,
) {
    let _ = write!(
        out,
        "  <link name=\"{name}\">\n    <visual>\n      <origin xyz=\"0 0 {z_offset_m}\" rpy=\"0 0 0\"/>\n      <geometry><cylinder radius=\"{radius_m}\" length=\"{length_m}\"/></geometry>\n      <material name=\"{name}\"><color rgba=\"{rgba}\"/></material>\n    </visual>\n  </link>\n"
    );
}

/// Appends the floating joint `base → child` whose origin is `home`.
fn push_floating_joint(out: &mut String, child: &str, home: &LinkPose) {
    let [x, y, z] = home.translation_m;
    let [roll, pitch, yaw] = euler_from_quaternion(home.rotation);
    let _ = write!(
        out,
        "  <joint name=\"{child}_joint\" type=\"floating\">\n    <parent link=\"{BASE_FRAME}\"/>\n    <child link=\"{child}\"/>\n    <origin xyz=\"{x} {y} {z}\" rpy=\"{roll} {pitch} {yaw}\"/>\n  </joint>\n"
    );
}

/// The URDF of the platform of `params`: plates as thin cylinders on the joint circles, each leg
/// part a cylinder as long as the shortest leg (`leg.stroke_min_m`), so that the two parts
/// overlap over the whole stroke and neither passes the other part's joint.
pub fn urdf(params: &Params) -> String {
    let model = Geometry::from_params(params);
    let geometry = SceneGeometry {
        base_joints_m: model.base_joints_m,
        platform_joints_m: model.platform_joints_m,
    };
    let home = link_poses(&geometry, &params.home.as_pose());
    let part_m = params.leg.stroke_min_m;
    let mut out = format!("<?xml version=\"1.0\"?>\n<robot name=\"{ROBOT_NAME}\">\n");
    push_link(
        &mut out,
        BASE_FRAME,
        plate_radius_m(&geometry.base_joints_m),
        PLATE_THICKNESS_M,
        0.0,
        "0.35 0.35 0.4 1",
    );
    push_link(
        &mut out,
        PLATFORM_FRAME,
        plate_radius_m(&geometry.platform_joints_m),
        PLATE_THICKNESS_M,
        0.0,
        "0.2 0.5 0.8 0.9",
    );
    push_floating_joint(&mut out, PLATFORM_FRAME, &home[0]);
    for leg in 0..6 {
        let lower = lower_link(leg);
        push_link(
            &mut out,
            &lower,
            LOWER_LEG_RADIUS_M,
            part_m,
            part_m / 2.0,
            "0.9 0.6 0.1 1",
        );
        push_floating_joint(&mut out, &lower, &home[1 + leg]);
        let upper = upper_link(leg);
        push_link(
            &mut out,
            &upper,
            UPPER_LEG_RADIUS_M,
            part_m,
            -part_m / 2.0,
            "0.8 0.8 0.8 1",
        );
        push_floating_joint(&mut out, &upper, &home[7 + leg]);
    }
    out.push_str("</robot>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geometry() -> SceneGeometry {
        let model = Geometry::from_params(&Params::default());
        SceneGeometry {
            base_joints_m: model.base_joints_m,
            platform_joints_m: model.platform_joints_m,
        }
    }

    #[test]
    fn leg_frames_point_from_the_base_joint_to_the_platform_joint() {
        let pose = [0.01, -0.02, 0.27, 0.05, -0.03, 0.1];
        let geometry = geometry();
        let lengths =
            stewart_model::inverse_kinematics(&Geometry::from_params(&Params::default()), &pose)
                .length_m;
        let poses = link_poses(&geometry, &pose);
        for leg in 0..6 {
            let (lower, upper) = (poses[1 + leg], poses[7 + leg]);
            assert_eq!(lower.rotation, upper.rotation);
            assert_eq!(lower.rotation[2], 0.0, "no turn about the base z axis");
            // The lower frame's z axis, carried along by the leg length, reaches the upper frame.
            let z = rotate(lower.rotation, [0.0, 0.0, 1.0]);
            for ((from, to), axis) in lower.translation_m.iter().zip(upper.translation_m).zip(z) {
                assert!((from + lengths[leg] * axis - to).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn euler_angles_round_trip_through_the_quaternion() {
        for angles in [[0.3, -0.2, 1.1], [-0.05, 0.4, -2.9], [0.0, 0.0, 0.0]] {
            let back =
                euler_from_quaternion(quaternion_from_euler(angles[0], angles[1], angles[2]));
            for k in 0..3 {
                assert!((back[k] - angles[k]).abs() < 1e-12, "{angles:?} → {back:?}");
            }
        }
    }

    #[test]
    fn urdf_joint_origins_are_the_home_poses() {
        let params = Params::default();
        let text = urdf(&params);
        let document = roxmltree::Document::parse(&text).expect("well-formed XML");
        let robot = document.root_element();
        assert_eq!(robot.tag_name().name(), "robot");
        let home = link_poses(&geometry(), &params.home.as_pose());
        let links = moving_links();
        let joints: Vec<_> = robot
            .children()
            .filter(|n| n.has_tag_name("joint"))
            .collect();
        assert_eq!(joints.len(), MOVING_LINK_COUNT);
        for joint in joints {
            assert_eq!(joint.attribute("type"), Some("floating"));
            let child = joint
                .children()
                .find(|n| n.has_tag_name("child"))
                .and_then(|n| n.attribute("link"))
                .unwrap();
            let k = links.iter().position(|l| l == child).unwrap();
            let origin = joint.children().find(|n| n.has_tag_name("origin")).unwrap();
            let numbers = |name: &str| -> Vec<f64> {
                origin
                    .attribute(name)
                    .unwrap()
                    .split(' ')
                    .map(|v| v.parse().unwrap())
                    .collect()
            };
            assert_eq!(numbers("xyz"), home[k].translation_m.to_vec(), "{child}");
            let rpy = numbers("rpy");
            let q = quaternion_from_euler(rpy[0], rpy[1], rpy[2]);
            let dot: f64 = (0..4).map(|i| q[i] * home[k].rotation[i]).sum();
            assert!((dot.abs() - 1.0).abs() < 1e-12, "{child}");
        }
    }
}
