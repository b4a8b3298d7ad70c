//! What the runner says when something is off, in the user's terms: no parser internals
//! (DuplicateKeyPolicy, from_str_multiple, "budget breached"), no misleading advice (a plant-step
//! hint for a singular pose, "check the path" for a file that is not UTF-8, "File exists" for an
//! `--out` that names a file), nothing quoted from a file that is not YAML; and the CLI's
//! smaller truths (inspect's exit code and columns, an empty shard, `sim` timing without a
//! serial link).

mod common;
use common::*;

const PID: &str = "controller: {kind: pid, period_s: 0.001, kp: 20000, ki: 0, kd: 40}\n";

/// `stewart-run validate <file>` on `text`: exit 2; returns stderr.
fn refused(name: &str, text: &[u8]) -> String {
    let dir = scratch_dir(&format!("messages-{name}"));
    let file = dir.join(format!("{name}.yaml"));
    std::fs::write(&file, text).unwrap();
    let output = run(&["validate", file.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(2), "{name}: {}", stderr(&output));
    let err = stderr(&output);
    assert!(err.contains("help:"), "{name}: says what to do:\n{err}");
    err
}

#[test]
fn a_duplicate_key_is_named_without_parser_options() {
    let err = refused(
        "duplicate",
        format!("name: a\nduration_s: 0.1\nname: b\n{PID}").as_bytes(),
    );
    assert!(err.contains("duplicate.yaml:3:1:"), "{err}");
    assert!(
        err.contains("the key `name` appears a second time in this mapping"),
        "{err}"
    );
    assert!(!err.contains("DuplicateKeyPolicy"), "{err}");
}

#[test]
fn a_second_document_is_named_without_parser_functions() {
    let err = refused(
        "two_documents",
        format!("name: a\nduration_s: 0.1\n{PID}---\nname: b\n").as_bytes(),
    );
    assert!(err.contains("a second YAML document starts here"), "{err}");
    assert!(!err.contains("from_str_multiple"), "{err}");
}

/// 30 000 waypoints are 330 000 YAML nodes, beyond serde-saphyr's default budget of 250 000
/// (which refused them with "budget breached: Nodes { nodes: 250001 }").
#[test]
fn thirty_thousand_waypoints_are_accepted() {
    let dir = scratch_dir("messages-waypoints");
    let mut text =
        format!("name: many\nduration_s: 0.1\n{PID}reference:\n  waypoints:\n    points:\n");
    for k in 0..30_000 {
        text.push_str(&format!(
            "      - {{t_s: {}, pose: [0, 0, 0.25, 0, 0, 0]}}\n",
            f64::from(k) * 0.001
        ));
    }
    let file = write_file(&dir, "many.yaml", &text);
    let output = run(&["validate", file.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
}

#[test]
fn a_file_that_is_not_utf8_is_not_told_to_check_its_path() {
    let err = refused("latin1", b"name: caf\xe9\nduration_s: 0.1\n");
    assert!(err.contains("not UTF-8 text"), "{err}");
    assert!(!err.contains("check the path"), "{err}");
}

/// A singular initial pose (the platform in the base plane, with a stroke that allows it) is
/// about the pose, not the plant step.
#[test]
fn a_singular_initial_pose_gets_a_pose_hint() {
    let text = format!(
        "name: flat\nduration_s: 0.1\n{PID}model:\n  params: {{leg.stroke_min_m: 0.09, \
         leg.lower_com_from_base_joint_m: 0.02, leg.upper_com_from_platform_joint_m: 0.02, \
         leg.stroke_max_m: 2.0}}\ninitial: {{pose: [0, 0, 0, 0, 0, 0]}}\n"
    );
    let err = refused("singular", text.as_bytes());
    assert!(err.contains("singular.yaml:6:17:"), "{err}");
    assert!(err.contains("is singular"), "{err}");
    assert!(err.contains("initial pose inside the workspace"), "{err}");
    assert!(!err.contains("plant_step"), "{err}");
}

/// A `params_file` that is not a parameter set (here a file of secrets) is refused by line and
/// column, without quoting it.
#[test]
fn a_params_file_that_is_not_yaml_is_not_quoted() {
    let dir = scratch_dir("messages-params");
    write_file(&dir, "secrets.txt", "s3cr3t-t0ken:x:0:0:root\nline two\n");
    let file = write_file(
        &dir,
        "p.yaml",
        &format!("name: p\nduration_s: 0.1\n{PID}model: {{params_file: secrets.txt}}\n"),
    );
    let output = run(&["validate", file.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(2));
    let err = stderr(&output);
    assert!(err.contains("secrets.txt"), "{err}");
    assert!(err.contains("line 1, column"), "{err}");
    assert!(!err.contains("s3cr3t"), "{err}");
}

#[test]
fn out_on_a_file_says_it_is_a_file() {
    let dir = scratch_dir("messages-out-file");
    let file = write_file(&dir, "not-a-dir", "x");
    let output = run(&[
        "--quiet",
        "--out",
        file.to_str().unwrap(),
        "scenarios/hold_voltage.yaml",
    ]);
    assert_eq!(output.status.code(), Some(2));
    let err = stderr(&output);
    assert!(
        err.contains("`--out` names a file, not a directory"),
        "{err}"
    );
    assert!(err.contains("help:"), "{err}");
    let nested = file.join("sub");
    let output = run(&[
        "--quiet",
        "--out",
        nested.to_str().unwrap(),
        "scenarios/hold_voltage.yaml",
    ]);
    assert_eq!(output.status.code(), Some(2));
    let err = stderr(&output);
    assert!(err.contains("is a file, not a directory"), "{err}");
    assert!(!err.contains("os error"), "{err}");
}

/// Columns a line takes on a terminal up to `needle` (combining marks take none).
fn column_of(line: &str, needle: &str) -> usize {
    let at = line.find(needle).unwrap();
    line[..at]
        .chars()
        .filter(|c| !('\u{0300}'..='\u{036F}').contains(c))
        .count()
}

/// `inspect` exits 1 when a leg is outside its stroke (after printing everything), and its
/// vector rows line up, L̇'s (a combining dot) included.
#[test]
fn inspect_outside_the_stroke_exits_1_and_rows_line_up() {
    let output = run(&[
        "inspect",
        "--pose",
        "0,0,0.25,0,0,0",
        "--rate",
        "0,0,0.01,0,0,0",
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let text = stdout(&output);
    let row = |start: &str| {
        text.lines()
            .find(|l| l.starts_with(start))
            .unwrap_or_else(|| panic!("no `{start}` row in\n{text}"))
            .to_string()
    };
    // The first number of each row ends at the same column.
    let pose = row("pose X");
    let rate = row("leg rates");
    let first_end = |line: &str, number: &str| column_of(line, number) + number.len();
    let pose_first = pose.split_whitespace().nth(2).unwrap().to_string();
    let rate_first = rate.split_whitespace().nth(8).unwrap().to_string();
    assert_eq!(
        first_end(&pose, &pose_first),
        first_end(&rate, &rate_first),
        "\n{pose}\n{rate}"
    );

    let output = run(&["inspect", "--pose", "0,0,0.40,0,0,0"]);
    assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
    assert!(
        stdout(&output).contains("NO (exit code 1)"),
        "{}",
        stdout(&output)
    );
    let output = run(&["inspect", "--json", "--pose", "0,0,0.40,0,0,0"]);
    assert_eq!(output.status.code(), Some(1));
    let json: serde_json::Value = serde_json::from_str(&stdout(&output)).unwrap();
    assert_eq!(json["within_stroke"], false);
}

/// A shard with no runs says so, instead of "simulated -0.000 s … real-time factor inf×".
#[test]
fn an_empty_shard_says_it_ran_nothing() {
    let out = scratch_dir("messages-empty-shard");
    let output = run(&[
        "--no-record",
        "--shard",
        "2/2",
        "--out",
        out.to_str().unwrap(),
        "scenarios/hold_voltage.yaml",
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let text = stdout(&output);
    assert!(text.contains("no runs in this batch"), "{text}");
    assert!(!text.contains("inf") && !text.contains("-0.000"), "{text}");
}

/// `sim` has no serial link: its timing lists no baud and no wire-limited rate.
#[test]
fn sim_timing_lists_no_baud() {
    let out = scratch_dir("messages-sim-timing");
    let output = run(&[
        "--quiet",
        "--no-record",
        "--out",
        out.to_str().unwrap(),
        "scenarios/hold_voltage.yaml",
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let timing = &summary["scenarios"][0]["timing"];
    assert!(timing["baud"].is_null(), "{timing}");
    assert!(timing["wire_limited_rate_hz"].is_null(), "{timing}");
    assert_eq!(timing["wire_bytes_per_round_trip"], 68, "{timing}");
}
