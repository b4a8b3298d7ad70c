//! Every channel of a recording carries a protobuf schema that parses as a FileDescriptorSet
//! (read with prost-reflect, independently of the writer), every message decodes with it, and
//! the `/scene` and `/tf` messages are well-formed for Foxglove's 3D panel: known frame ids,
//! stable entity ids, no expiring lifetimes, and legs that end where the telemetry says.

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
    /// topic → (log_time, message)
    by_topic: BTreeMap<String, Vec<(u64, DynamicMessage)>>,
}

fn record_and_decode(test_name: &str) -> Decoded {
    let dir = scratch_dir(test_name);
    let file = write_file(&dir, "channels.yaml", SCENARIO);
    let out = dir.join("runs");
    run_passing(&out, &file);
    let bytes = std::fs::read(out.join("channels_check.mcap")).unwrap();

    let mut descriptors: BTreeMap<String, MessageDescriptor> = BTreeMap::new();
    let mut by_topic: BTreeMap<String, Vec<(u64, DynamicMessage)>> = BTreeMap::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        let topic = message.channel.topic.clone();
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
    Decoded { by_topic }
}

#[test]
fn every_channel_schema_parses_and_every_message_decodes() {
    let decoded = record_and_decode("channels-decode");
    let telemetry = &decoded.by_topic["/telemetry"];
    // 0.1 s at 2 ms: samples k = 0..=50.
    assert_eq!(telemetry.len(), 51);
    // The 3D view at 50 Hz of simulation time: t = 0, 0.02, ..., 0.1 s.
    let display_times: Vec<u64> = (0..=5).map(|i| i * 20_000_000).collect();
    for topic in ["/tf", "/scene"] {
        let times: Vec<u64> = decoded.by_topic[topic].iter().map(|(t, _)| *t).collect();
        assert_eq!(times, display_times, "{topic}");
    }
    for (log_time, message) in telemetry {
        let t_s = f64_of(message, "t");
        assert_eq!(*log_time, (t_s * 1e9).round() as u64);
    }
}

#[test]
fn tf_follows_the_telemetry_pose() {
    let decoded = record_and_decode("channels-tf");
    let telemetry: BTreeMap<u64, &DynamicMessage> = decoded.by_topic["/telemetry"]
        .iter()
        .map(|(t, m)| (*t, m))
        .collect();
    for (log_time, tf) in &decoded.by_topic["/tf"] {
        assert_eq!(string_of(tf, "parent_frame_id"), "base");
        assert_eq!(string_of(tf, "child_frame_id"), "platform");
        let translation = point(field(tf, "translation").as_message().unwrap());
        let sample = telemetry[log_time];
        for (k, axis) in ["pose_x", "pose_y", "pose_z"].iter().enumerate() {
            assert_eq!(translation[k], f64_of(sample, axis));
        }
        let q = field(tf, "rotation");
        let q = q.as_message().unwrap();
        let norm: f64 = ["x", "y", "z", "w"]
            .iter()
            .map(|k| f64_of(q, k).powi(2))
            .sum();
        assert!((norm - 1.0).abs() < 1e-12);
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
    // One scene per 20 ms of the 100 ms run: t = 0, 20, ..., 100 ms.
    assert_eq!(scenes.len(), 6);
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
