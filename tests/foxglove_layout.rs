//! The committed Foxglove layout (runner/assets/foxglove-layout.json) fits the recordings: every
//! panel in the tree is configured, the 3D panel follows `base` and shows the URDF
//! (`/robot_description`, hidden by default in Foxglove) and `/scene`, and every plotted message
//! path names a field of the `/telemetry` schema a run actually writes.

mod common;
use common::*;
use prost_reflect::DescriptorPool;
use serde_json::Value;
use std::collections::BTreeSet;

fn layout() -> Value {
    let path = repo_root().join("runner/assets/foxglove-layout.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("the layout is JSON")
}

/// Panel ids at the leaves of the mosaic tree.
fn leaves(node: &Value, out: &mut Vec<String>) {
    match node {
        Value::String(id) => out.push(id.clone()),
        Value::Object(split) => {
            assert!(
                matches!(split["direction"].as_str(), Some("row" | "column")),
                "{split:?}"
            );
            leaves(&split["first"], out);
            leaves(&split["second"], out);
        }
        other => panic!("unexpected layout node {other}"),
    }
}

fn telemetry_fields() -> BTreeSet<String> {
    let dir = scratch_dir("layout-fields");
    let file = write_file(
        &dir,
        "s.yaml",
        "name: layout_fields\nduration_s: 0.01\ncontroller: {kind: open_loop, period_s: 0.005, source: constant, voltage_v: 0.5}\n",
    );
    let out = dir.join("runs");
    run_passing(&out, &file);
    let bytes = std::fs::read(out.join("layout_fields.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let channel = summary
        .channels
        .values()
        .find(|c| c.topic == "/telemetry")
        .unwrap();
    let schema = channel.schema.as_ref().unwrap();
    let pool = DescriptorPool::decode(&schema.data[..]).unwrap();
    let message = pool.get_message_by_name(&schema.name).unwrap();
    message.fields().map(|f| f.name().to_string()).collect()
}

#[test]
fn every_panel_in_the_tree_is_configured_and_vice_versa() {
    let layout = layout();
    let mut ids = Vec::new();
    leaves(&layout["layout"], &mut ids);
    let configured: BTreeSet<String> = layout["configById"]
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    assert_eq!(ids.iter().cloned().collect::<BTreeSet<_>>(), configured);
    assert_eq!(ids.len(), configured.len(), "each panel appears once");
}

#[test]
fn the_3d_panel_follows_base_and_shows_the_robot_and_the_scene() {
    let layout = layout();
    let config = &layout["configById"]["3D!platform"];
    assert_eq!(config["followTf"], "base");
    assert_eq!(config["topics"]["/scene"]["visible"], true);
    assert_eq!(config["topics"]["/robot_description"]["visible"], true);
}

#[test]
fn every_plotted_path_is_a_telemetry_field_and_the_key_plots_are_there() {
    let layout = layout();
    let fields = telemetry_fields();
    let mut plotted = BTreeSet::new();
    for (id, config) in layout["configById"].as_object().unwrap() {
        if !id.starts_with("Plot!") {
            continue;
        }
        for path in config["paths"].as_array().unwrap() {
            let value = path["value"].as_str().unwrap();
            let field = value
                .strip_prefix("/telemetry.")
                .unwrap_or_else(|| panic!("{id}: {value} is not a /telemetry path"));
            assert!(
                fields.contains(field),
                "{id}: `{field}` is not in the telemetry schema"
            );
            assert_eq!(
                path["timestampMethod"], "receiveTime",
                "{id}: log time = sim time"
            );
            plotted.insert(field.to_string());
        }
    }
    let mut required = vec!["pose_z".to_string(), "reference_z".to_string()];
    for leg in 1..=6 {
        for group in ["leg_length", "current", "voltage"] {
            required.push(format!("{group}_{leg}"));
        }
    }
    for field in required {
        assert!(plotted.contains(&field), "no plot of {field}");
    }
}
