//! Every protobuf channel of a recording carries a schema that parses as a FileDescriptorSet
//! (read with prost-reflect, independently of the writer) and every message decodes with it;
//! the ROS 2 channels (CDR, read here with a decoder written from the CDR rules) hold the URDF
//! and the plots; `/scene` and `/tf` are well-formed for Foxglove's 3D panel: known frame ids,
//! stable entity ids, no expiring lifetimes, legs that end where the telemetry says, and a
//! transform for every link of the URDF, placing it where the pose and the legs are.

mod common;
use common::*;
use prost_reflect::{DescriptorPool, DynamicMessage, MessageDescriptor, ReflectMessage, Value};
use std::collections::{BTreeMap, BTreeSet};

const SCENARIO: &str = "name: channels_check\nduration_s: 0.1\nmodel:\n  integrator: rk4\n  plant_step_s: 0.0001\ncontroller: {kind: open_loop, period_s: 0.002, source: constant, voltage_v: 1.0}\n";

fn field<'a>(message: &'a DynamicMessage, name: &str) -> std::borrow::Cow<'a, Value> {
    message
        .get_field_by_name(name)
        .unwrap_or_else(|| panic!("{} has no field `{name}`", message.descriptor().full_name()))
}

fn f64_of(message: &DynamicMessage, name: &str) -> f64 {
    field(message, name).as_f64().expect("a double")
}

fn string_of(message: &DynamicMessage, name: &str) -> String {
    field(message, name).as_str().expect("a string").to_string()
}

fn messages_of(message: &DynamicMessage, name: &str) -> Vec<DynamicMessage> {
    field(message, name)
        .as_list()
        .expect("a repeated field")
        .iter()
        .map(|v| v.as_message().expect("a message").clone())
        .collect()
}

fn point(message: &DynamicMessage) -> [f64; 3] {
    ["x", "y", "z"].map(|k| f64_of(message, k))
}

struct Decoded {
    /// protobuf topic → (log_time, message)
    by_topic: BTreeMap<String, Vec<(u64, DynamicMessage)>>,
    /// ROS 2 topic → (log_time, CDR bytes)
    ros: BTreeMap<String, Vec<(u64, Vec<u8>)>>,
}

/// The ROS 2 topics with their schema names.
const ROS_TOPICS: [(&str, &str); 4] = [
    ("/legs", "sensor_msgs/msg/JointState"),
    ("/motors", "sensor_msgs/msg/JointState"),
    ("/pose", "sensor_msgs/msg/JointState"),
    ("/robot_description", "std_msgs/msg/String"),
];

fn record_and_decode(test_name: &str) -> Decoded {
    let dir = scratch_dir(test_name);
    let file = write_file(&dir, "channels.yaml", SCENARIO);
    let out = dir.join("runs");
    run_passing(&out, &file);
    let bytes = std::fs::read(out.join("channels_check.mcap")).unwrap();

    let mut descriptors: BTreeMap<String, MessageDescriptor> = BTreeMap::new();
    let mut by_topic: BTreeMap<String, Vec<(u64, DynamicMessage)>> = BTreeMap::new();
    let mut ros: BTreeMap<String, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        let topic = message.channel.topic.clone();
        if let Some((_, schema_name)) = ROS_TOPICS.iter().find(|(t, _)| *t == topic) {
            assert_eq!(message.channel.message_encoding, "cdr", "{topic}");
            let schema = message.channel.schema.as_ref().expect("a schema");
            assert_eq!(schema.encoding, "ros2msg", "{topic}");
            assert_eq!(&schema.name, schema_name, "{topic}");
            ros.entry(topic)
                .or_default()
                .push((message.log_time, message.data.to_vec()));
            continue;
        }
        let descriptor = descriptors.entry(topic.clone()).or_insert_with(|| {
            assert_eq!(message.channel.message_encoding, "protobuf", "{topic}");
            let schema = message
                .channel
                .schema
                .as_ref()
                .expect("every channel has a schema");
            assert_eq!(schema.encoding, "protobuf", "{topic}");
            let pool = DescriptorPool::decode(&schema.data[..])
                .unwrap_or_else(|e| panic!("{topic}: the schema is not a FileDescriptorSet: {e}"));
            pool.get_message_by_name(&schema.name)
                .unwrap_or_else(|| panic!("{topic}: the schema does not define {}", schema.name))
        });
        let decoded = DynamicMessage::decode(descriptor.clone(), &message.data[..])
            .unwrap_or_else(|e| panic!("{topic} at {} ns does not decode: {e}", message.log_time));
        by_topic
            .entry(topic)
            .or_default()
            .push((message.log_time, decoded));
    }
    assert_eq!(
        by_topic.keys().map(String::as_str).collect::<Vec<_>>(),
        ["/scene", "/telemetry", "/tf"]
    );
    assert_eq!(
        ros.keys().map(String::as_str).collect::<Vec<_>>(),
        ROS_TOPICS.map(|(t, _)| t)
    );
    Decoded { by_topic, ros }
}

#[test]
fn every_channel_schema_parses_and_every_message_decodes() {
    let decoded = record_and_decode("channels-decode");
    let telemetry = &decoded.by_topic["/telemetry"];
    // 0.1 s at 2 ms: samples k = 0..=50.
    assert_eq!(telemetry.len(), 51);
    // The viewers' topics at 25 Hz of simulation time: t = 0, 0.04, 0.08 s.
    let display_times: Vec<u64> = (0..=2).map(|i| i * 40_000_000).collect();
    for topic in ["/tf", "/scene"] {
        let times: Vec<u64> = decoded.by_topic[topic].iter().map(|(t, _)| *t).collect();
        assert_eq!(times, display_times, "{topic}");
    }
    for topic in ["/pose", "/legs", "/motors"] {
        let times: Vec<u64> = decoded.ros[topic].iter().map(|(t, _)| *t).collect();
        assert_eq!(times, display_times, "{topic}");
    }
    for (log_time, message) in telemetry {
        let t_s = f64_of(message, "t");
        assert_eq!(*log_time, (t_s * 1e9).round() as u64);
    }
}

/// The unit quaternion `[x, y, z, w]` as a rotation matrix (the textbook formula).
fn matrix_of(q: [f64; 4]) -> [[f64; 3]; 3] {
    let [x, y, z, w] = q;
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// `R = Rz(yaw)·Ry(pitch)·Rx(roll)` written out.
fn zyx_matrix(roll: f64, pitch: f64, yaw: f64) -> [[f64; 3]; 3] {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

fn link_name(k: usize) -> String {
    match k {
        0 => "platform".to_string(),
        1..=6 => format!("leg{k}_lower"),
        _ => format!("leg{}_upper", k - 6),
    }
}

#[test]
fn tf_places_every_link_where_the_pose_and_the_legs_are() {
    let decoded = record_and_decode("channels-tf");
    let telemetry: BTreeMap<u64, &DynamicMessage> = decoded.by_topic["/telemetry"]
        .iter()
        .map(|(t, m)| (*t, m))
        .collect();
    let geometry = stewart_model::Geometry::from_params(&stewart_model::Params::default());
    for (log_time, tf) in &decoded.by_topic["/tf"] {
        let sample = telemetry[log_time];
        let transforms = messages_of(tf, "transforms");
        assert_eq!(transforms.len(), 13, "the platform and the 12 leg parts");
        let mut frames = Vec::new();
        for (k, transform) in transforms.iter().enumerate() {
            assert_eq!(string_of(transform, "parent_frame_id"), "base");
            assert_eq!(string_of(transform, "child_frame_id"), link_name(k));
            let stamp = field(transform, "timestamp");
            let stamp = stamp.as_message().unwrap();
            let stamp_ns = f64_of_int(stamp, "seconds") * 1e9 + f64_of_int(stamp, "nanos");
            assert_eq!(stamp_ns, *log_time as f64, "timestamp = log time");
            let translation = point(field(transform, "translation").as_message().unwrap());
            let q = field(transform, "rotation");
            let q = ["x", "y", "z", "w"].map(|c| f64_of(q.as_message().unwrap(), c));
            let norm: f64 = q.iter().map(|c| c * c).sum();
            assert!((norm - 1.0).abs() < 1e-12);
            frames.push((translation, matrix_of(q)));
        }
        // The platform: at the pose, turned by R(roll, pitch, yaw).
        let pose =
            ["x", "y", "z", "roll", "pitch", "yaw"].map(|a| f64_of(sample, &format!("pose_{a}")));
        let (translation, rotation) = &frames[0];
        assert_eq!(translation, &[pose[0], pose[1], pose[2]]);
        let expected = zyx_matrix(pose[3], pose[4], pose[5]);
        for (row, expected_row) in rotation.iter().zip(&expected) {
            for (a, b) in row.iter().zip(expected_row) {
                assert!((a - b).abs() < 1e-12);
            }
        }
        // Each leg: the lower part at its base joint, the upper part one recorded leg length
        // further along both frames' z axis.
        for leg in 0..6 {
            let (lower, lower_rotation) = &frames[1 + leg];
            let (upper, upper_rotation) = &frames[7 + leg];
            assert_eq!(lower, &geometry.base_joints_m[leg], "leg {}", leg + 1);
            let length = f64_of(sample, &format!("leg_length_{}", leg + 1));
            for k in 0..3 {
                let along = lower[k] + length * lower_rotation[k][2];
                assert!((along - upper[k]).abs() < 1e-9, "leg {}", leg + 1);
                assert!((lower_rotation[k][2] - upper_rotation[k][2]).abs() < 1e-15);
            }
        }
    }
}

/// Reads CDR (little endian) the way the OMG XTypes spec lays it out: primitives aligned to
/// their size from the end of the 4-byte encapsulation header.
struct CdrReader<'a> {
    body: &'a [u8],
    at: usize,
}

impl<'a> CdrReader<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        assert_eq!(bytes[..4], [0, 1, 0, 0], "CDR little endian, no options");
        CdrReader {
            body: &bytes[4..],
            at: 0,
        }
    }
    fn take(&mut self, size: usize) -> &'a [u8] {
        self.at = self.at.div_ceil(size) * size;
        let bytes = &self.body[self.at..self.at + size];
        self.at += size;
        bytes
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take(4).try_into().unwrap())
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take(8).try_into().unwrap())
    }
    fn string(&mut self) -> String {
        let length = self.u32() as usize;
        let bytes = &self.body[self.at..self.at + length];
        self.at += length;
        assert_eq!(bytes.last(), Some(&0), "a string ends with its NUL");
        String::from_utf8(bytes[..length - 1].to_vec()).unwrap()
    }
    fn f64s(&mut self) -> Vec<f64> {
        let n = self.u32() as usize;
        (0..n).map(|_| self.f64()).collect()
    }
    fn end(&self) -> bool {
        self.at == self.body.len()
    }
}

struct JointState {
    stamp_ns: u64,
    name: Vec<String>,
    position: Vec<f64>,
    velocity: Vec<f64>,
    effort: Vec<f64>,
}

fn joint_state(bytes: &[u8]) -> JointState {
    let mut cdr = CdrReader::new(bytes);
    let stamp_ns = u64::from(cdr.u32()) * 1_000_000_000 + u64::from(cdr.u32());
    let _frame_id = cdr.string();
    let names = cdr.u32();
    let name = (0..names).map(|_| cdr.string()).collect();
    let message = JointState {
        stamp_ns,
        name,
        position: cdr.f64s(),
        velocity: cdr.f64s(),
        effort: cdr.f64s(),
    };
    assert!(cdr.end(), "nothing after effort[]");
    message
}

#[test]
fn robot_description_is_one_urdf_at_t0_and_every_link_has_a_transform() {
    let decoded = record_and_decode("channels-urdf");
    let messages = &decoded.ros["/robot_description"];
    assert_eq!(messages.len(), 1);
    let (log_time, bytes) = &messages[0];
    assert_eq!(*log_time, 0);
    let length = u32::from_le_bytes(bytes[4..8].try_into().unwrap()) as usize;
    assert_eq!(length, bytes.len() - 8, "the length counts the NUL");
    let urdf = CdrReader::new(bytes).string();
    let document = roxmltree::Document::parse(&urdf).expect("the URDF is well-formed XML");
    let robot = document.root_element();
    assert_eq!(robot.tag_name().name(), "robot");
    let links: BTreeSet<&str> = robot
        .children()
        .filter(|n| n.has_tag_name("link"))
        .map(|n| n.attribute("name").unwrap())
        .collect();
    assert_eq!(links.len(), 14, "base, platform, 12 leg parts");
    let mut children = BTreeSet::new();
    for joint in robot.children().filter(|n| n.has_tag_name("joint")) {
        assert_eq!(joint.attribute("type"), Some("floating"));
        let link_of = |tag: &str| {
            joint
                .children()
                .find(|n| n.has_tag_name(tag))
                .and_then(|n| n.attribute("link"))
                .unwrap()
        };
        assert_eq!(link_of("parent"), "base");
        assert!(children.insert(link_of("child")), "one joint per link");
    }
    let roots: Vec<&&str> = links.iter().filter(|l| !children.contains(**l)).collect();
    assert_eq!(roots, [&"base"], "one root link");
    for link in robot.children().filter(|n| n.has_tag_name("link")) {
        let geometry = link
            .descendants()
            .find(|n| n.has_tag_name("geometry"))
            .expect("every link has a visual");
        assert!(geometry.children().any(|n| n.has_tag_name("cylinder")));
        assert!(!link.descendants().any(|n| n.has_tag_name("mesh")));
    }
    // Every link but the root is a child frame of base in every /tf message.
    for (_, tf) in &decoded.by_topic["/tf"] {
        let moved: BTreeSet<String> = messages_of(tf, "transforms")
            .iter()
            .map(|t| string_of(t, "child_frame_id"))
            .collect();
        let expected: BTreeSet<String> = children.iter().map(|c| c.to_string()).collect();
        assert_eq!(moved, expected);
    }
}

#[test]
fn plot_topics_hold_the_telemetry_values() {
    let decoded = record_and_decode("channels-plots");
    let telemetry: BTreeMap<u64, &DynamicMessage> = decoded.by_topic["/telemetry"]
        .iter()
        .map(|(t, m)| (*t, m))
        .collect();
    let axes = ["x", "y", "z", "roll", "pitch", "yaw"];
    let legs: Vec<String> = (1..=6).map(|n| n.to_string()).collect();
    let fields = |prefix: &str, parts: &[String]| -> Vec<String> {
        parts.iter().map(|p| format!("{prefix}_{p}")).collect()
    };
    let axes: Vec<String> = axes.map(String::from).to_vec();
    // topic → (names, position, velocity, effort) as telemetry fields.
    let expected = [
        (
            "/pose",
            axes.iter()
                .cloned()
                .chain(axes.iter().map(|a| format!("{a}_ref")))
                .collect::<Vec<_>>(),
            [fields("pose", &axes), fields("reference", &axes)].concat(),
            fields("pose_rate", &axes),
            fields("error", &axes),
        ),
        (
            "/legs",
            (1..=6)
                .map(|n| format!("leg{n}"))
                .chain((1..=6).map(|n| format!("leg{n}_ref")))
                .collect(),
            [fields("leg_length", &legs), fields("reference_leg", &legs)].concat(),
            fields("leg_rate", &legs),
            fields("leg_error", &legs),
        ),
        (
            "/motors",
            (1..=6).map(|n| format!("leg{n}")).collect(),
            fields("current", &legs),
            fields("voltage", &legs),
            fields("force", &legs),
        ),
    ];
    // With the 3D view, 25 Hz of simulation time over the 0.1 s run: t = 0, 0.04, 0.08 s.
    let plot_times: Vec<u64> = (0..=2).map(|i| i * 40_000_000).collect();
    for (topic, names, position, velocity, effort) in expected {
        let messages = &decoded.ros[topic];
        assert_eq!(
            messages.iter().map(|(t, _)| *t).collect::<Vec<_>>(),
            plot_times,
            "{topic}"
        );
        for (log_time, bytes) in messages {
            let message = joint_state(bytes);
            assert_eq!(message.stamp_ns, *log_time, "{topic}");
            assert_eq!(message.name, names, "{topic}");
            let sample = telemetry[log_time];
            for (values, fields) in [
                (&message.position, &position),
                (&message.velocity, &velocity),
                (&message.effort, &effort),
            ] {
                let recorded: Vec<f64> = fields.iter().map(|f| f64_of(sample, f)).collect();
                assert_eq!(values, &recorded, "{topic} at {log_time} ns");
            }
        }
    }
}

#[test]
fn scene_entities_are_well_formed_and_legs_match_the_leg_lengths() {
    let decoded = record_and_decode("channels-scene");
    let telemetry: BTreeMap<u64, &DynamicMessage> = decoded.by_topic["/telemetry"]
        .iter()
        .map(|(t, m)| (*t, m))
        .collect();
    let scenes = &decoded.by_topic["/scene"];
    // One scene per 40 ms of the 100 ms run: t = 0, 40, 80 ms.
    assert_eq!(scenes.len(), 3);
    for (log_time, scene) in scenes {
        assert!(messages_of(scene, "deletions").is_empty());
        let entities = messages_of(scene, "entities");
        let ids: BTreeSet<String> = entities.iter().map(|e| string_of(e, "id")).collect();
        assert_eq!(
            ids,
            BTreeSet::from(["base_plate", "legs", "platform_plate"].map(String::from))
        );
        for entity in &entities {
            let id = string_of(entity, "id");
            let frame = string_of(entity, "frame_id");
            let expected_frame = if id == "platform_plate" {
                "platform"
            } else {
                "base"
            };
            assert_eq!(frame, expected_frame, "{id}");
            // No lifetime (or zero) means "until replaced", so the entity never blinks out
            // between two scene updates.
            if let Some(lifetime) = field(entity, "lifetime").as_message() {
                assert_eq!(
                    f64_of_int(lifetime, "seconds") + f64_of_int(lifetime, "nanos"),
                    0.0,
                    "{id}"
                );
            }
            let stamp = field(entity, "timestamp");
            let stamp = stamp.as_message().unwrap();
            let stamp_ns = f64_of_int(stamp, "seconds") * 1e9 + f64_of_int(stamp, "nanos");
            assert_eq!(stamp_ns, *log_time as f64, "{id}");
        }
        let legs = entities
            .iter()
            .find(|e| string_of(e, "id") == "legs")
            .unwrap();
        let lines = messages_of(legs, "lines");
        assert_eq!(lines.len(), 1);
        let points: Vec<[f64; 3]> = messages_of(&lines[0], "points").iter().map(point).collect();
        assert_eq!(points.len(), 12, "six legs, two points each");
        let sample = telemetry[log_time];
        for leg in 0..6 {
            let (a, b) = (points[2 * leg], points[2 * leg + 1]);
            let drawn: f64 = (0..3).map(|k| (b[k] - a[k]).powi(2)).sum::<f64>().sqrt();
            let recorded = f64_of(sample, &format!("leg_length_{}", leg + 1));
            assert!(
                (drawn - recorded).abs() < 1e-9,
                "leg {}: {drawn} vs {recorded}",
                leg + 1
            );
            assert_eq!(a[2], 0.0, "legs start on the base plane");
        }
    }
}

/// An integer field (`uint32`/`int32`) as f64.
fn f64_of_int(message: &DynamicMessage, name: &str) -> f64 {
    match &*field(message, name) {
        Value::U32(v) => f64::from(*v),
        Value::I32(v) => f64::from(*v),
        Value::U64(v) => *v as f64,
        Value::I64(v) => *v as f64,
        other => panic!("`{name}` is not an integer: {other:?}"),
    }
}
