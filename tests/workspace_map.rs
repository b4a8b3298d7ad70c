//! `stewart-run inspect --workspace`: the SVG is well-formed XML with labelled axes and a colour
//! bar; the home pose lies inside the reachable region with the closed-form heave interval of a
//! level platform; a pose whose leg would need more than the stroke horizontally is outside.

mod common;
use common::*;

/// Horizontal joint offset of a leg at zero tilt (default layout), m.
fn horizontal_offset_m() -> f64 {
    let (b, p) = ((-10f64).to_radians(), (-50f64).to_radians());
    (0.12 * p.cos() - 0.2 * b.cos()).hypot(0.12 * p.sin() - 0.2 * b.sin())
}

fn workspace(args: &[&str]) -> serde_json::Value {
    let mut all = vec!["inspect", "--workspace", "--json"];
    all.extend_from_slice(args);
    let output = run(&all);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    serde_json::from_str(&stdout(&output)).expect("inspect --workspace --json prints JSON")
}

#[test]
fn svg_parses_and_home_is_inside_with_the_level_interval() {
    let dir = scratch_dir("workspace-svg");
    let svg_path = dir.join("workspace.svg");
    let map = workspace(&["--cells", "9", "--svg", svg_path.to_str().unwrap()]);
    let text = std::fs::read_to_string(&svg_path).expect("the SVG was written");
    let doc = roxmltree::Document::parse(&text).expect("the SVG is well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    assert_eq!(
        root.tag_name().namespace(),
        Some("http://www.w3.org/2000/svg")
    );
    let texts: Vec<String> = root
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text().map(str::to_string))
        .collect();
    for label in [
        "pitch [°]",
        "roll [°]",
        "heave range z_max − z_min [mm]",
        "home",
    ] {
        assert!(
            texts.iter().any(|t| t == label),
            "no `{label}` in {texts:?}"
        );
    }
    // One titled cell per grid point.
    let cells = root
        .descendants()
        .filter(|n| n.has_tag_name("rect") && n.children().any(|c| c.has_tag_name("title")))
        .count();
    assert_eq!(cells, 81);

    // Grid −20°..20° in 9 points: index 4 is roll = pitch = 0, the home orientation.
    assert_eq!(map["row_values"][4].as_f64(), Some(0.0));
    let home = &map["cells"][4][4];
    let (z_min, z_max) = (
        home["min_m"].as_f64().unwrap(),
        home["max_m"].as_f64().unwrap(),
    );
    assert!(
        z_min < 0.25 && 0.25 < z_max,
        "home z outside [{z_min}, {z_max}]"
    );
    // Level: every leg is √(z² + d²), so the stroke [0.23, 0.35] m gives z by Pythagoras.
    let d = horizontal_offset_m();
    assert!((z_min - (0.23f64.powi(2) - d * d).sqrt()).abs() < 1e-5);
    assert!((z_max - (0.35f64.powi(2) - d * d).sqrt()).abs() < 1e-5);
    // Tilting 20° about both axes: legs outside the stroke or the joints at every height.
    assert!(map["cells"][8][8].is_null(), "{}", map["cells"][8][8]);
}

#[test]
fn a_pose_beyond_the_legs_horizontal_reach_is_outside() {
    // x-y plane, ±300 mm in 3 points: the cell x = −300 mm, y = 0 moves leg 1's platform joint
    // (r = 0.12 m at −50°) 0.42 m away from its base joint (r = 0.2 m at −10°) horizontally,
    // more than the 0.35 m stroke allows at any height.
    let (b, p) = ((-10f64).to_radians(), (-50f64).to_radians());
    let reach_m = (0.12 * p.cos() - 0.3 - 0.2 * b.cos()).hypot(0.12 * p.sin() - 0.2 * b.sin());
    assert!(reach_m > 0.35);
    let map = workspace(&["--plane", "x-y", "--extent", "300", "--cells", "3"]);
    assert_eq!(map["column_values"][0].as_f64(), Some(-300.0));
    assert!(map["cells"][1][0].is_null(), "{}", map["cells"][1][0]);
    let home = &map["cells"][1][1];
    assert!(home["min_m"].as_f64().unwrap() < 0.25 && home["max_m"].as_f64().unwrap() > 0.25);
}

#[test]
fn workspace_table_and_bad_options() {
    let output = run(&["inspect", "--workspace", "--cells", "5"]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let text = stdout(&output);
    assert!(text.contains("reachable heave z_min-z_max [mm]"), "{text}");
    assert!(
        text.contains(" 188-324 "),
        "the level interval in mm: {text}"
    );
    // --svg without --workspace, and a pose together with --workspace, are usage errors.
    assert_eq!(
        run(&["inspect", "--pose", "0,0,0.25,0,0,0", "--svg", "x.svg"])
            .status
            .code(),
        Some(2)
    );
    assert_eq!(
        run(&["inspect", "--workspace", "--pose", "0,0,0.25,0,0,0"])
            .status
            .code(),
        Some(2)
    );
    let bad = run(&["inspect", "--workspace", "--extent=-3"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("not a positive number"));
}
