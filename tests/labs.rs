//! Every lab in scenarios/labs/ gives the verdicts its README promises: each scenario runs with
//! the binary and its verdict matches the `expect:` written in the file (`pass` → pass,
//! `fail` → expected fail); each `refused_*.yaml` is refused with exit 2 by the run and by
//! `validate`, with the message the README quotes; every README names every scenario file.

mod common;
use common::*;
use std::path::{Path, PathBuf};

fn labs() -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(repo_root().join("scenarios/labs"))
        .expect("scenarios/labs exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    dirs
}

fn yaml_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    files.sort();
    files
}

/// The `expect:` of a scenario file, read from its text (default `pass`).
fn expectation(file: &Path) -> &'static str {
    let text = std::fs::read_to_string(file).unwrap();
    match text.lines().find_map(|l| l.strip_prefix("expect:")) {
        Some(v) if v.trim() == "fail" => "fail",
        Some(v) if v.trim() == "pass" => "pass",
        Some(v) => panic!("{}: unknown expect `{v}`", file.display()),
        None => "pass",
    }
}

fn is_refused(file: &Path) -> bool {
    file.file_name()
        .is_some_and(|n| n.to_string_lossy().starts_with("refused_"))
}

#[test]
fn there_are_at_least_four_labs_each_with_a_readme_naming_its_files() {
    let labs = labs();
    assert!(labs.len() >= 4, "{labs:?}");
    for lab in &labs {
        let readme = std::fs::read_to_string(lab.join("README.md"))
            .unwrap_or_else(|e| panic!("{}: no README.md: {e}", lab.display()));
        for heading in [
            "## Goal",
            "## Run",
            "## Change",
            "## Look at",
            "## Questions",
        ] {
            assert!(
                readme.contains(heading),
                "{}: no `{heading}`",
                lab.display()
            );
        }
        let files = yaml_files(lab);
        assert!(!files.is_empty(), "{}: no scenarios", lab.display());
        for file in files {
            let name = file.file_name().unwrap().to_string_lossy().into_owned();
            assert!(
                readme.contains(&name),
                "{}: README does not mention {name}",
                lab.display()
            );
        }
    }
}

#[test]
fn every_lab_scenario_gives_the_verdict_its_file_expects() {
    for lab in labs() {
        let runnable: Vec<PathBuf> = yaml_files(&lab)
            .into_iter()
            .filter(|f| !is_refused(f))
            .collect();
        if runnable.is_empty() {
            continue;
        }
        let out = scratch_dir(&format!(
            "labs-{}",
            lab.file_name().unwrap().to_string_lossy()
        ));
        let mut args = vec![
            "--quiet".to_string(),
            "--no-record".to_string(),
            "--out".to_string(),
            out.display().to_string(),
        ];
        args.extend(runnable.iter().map(|f| f.display().to_string()));
        let arg_refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let output = run(&arg_refs);
        assert_eq!(
            output.status.code(),
            Some(0),
            "{}:\n{}\n{}",
            lab.display(),
            stdout(&output),
            stderr(&output)
        );
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        let scenarios = summary["scenarios"].as_array().unwrap();
        assert_eq!(scenarios.len(), runnable.len());
        for file in &runnable {
            let report = scenarios
                .iter()
                .find(|s| Path::new(s["file"].as_str().unwrap()) == file.as_path())
                .unwrap_or_else(|| panic!("{} missing from summary.json", file.display()));
            let expected_verdict = match expectation(file) {
                "fail" => "expected_fail",
                _ => "pass",
            };
            assert_eq!(
                report["verdict"].as_str(),
                Some(expected_verdict),
                "{}",
                file.display()
            );
        }
    }
}

#[test]
fn refused_scenarios_are_refused_with_the_message_the_readme_quotes() {
    let mut refused = 0;
    for lab in labs() {
        let readme = std::fs::read_to_string(lab.join("README.md")).unwrap();
        for file in yaml_files(&lab).into_iter().filter(|f| is_refused(f)) {
            refused += 1;
            let path = file.display().to_string();
            let out = scratch_dir("labs-refused");
            for args in [
                vec!["validate", path.as_str()],
                vec!["--quiet", "--out", out.to_str().unwrap(), path.as_str()],
            ] {
                let output = run(&args);
                assert_eq!(
                    output.status.code(),
                    Some(2),
                    "{args:?}: {}",
                    stderr(&output)
                );
                let message = stderr(&output);
                let first = message.lines().next().unwrap();
                let what = first
                    .split(": error: ")
                    .nth(1)
                    .unwrap_or_else(|| panic!("no error in {first}"));
                assert!(
                    readme.contains(what),
                    "{}: README does not quote `{what}`",
                    lab.display()
                );
            }
        }
    }
    assert!(refused >= 1);
}

/// Lab 4 part B (the README's "What to expect"): on `--target qemu` in lockstep, every file
/// gives the verdict its `expect:` promises and exactly sim's step response (the plant waits
/// for each command, so the link's latency never reaches the physics), while the timing
/// columns hold what the link measured: a round-trip latency above the firmware's compute
/// time, both well inside a second, no misses. Reads `$STEWART_QEMU_LAWS_RUNS/lab4/{sim,qemu}`
/// from ci/qemu-laws.sh, or runs both here (the firmware must be built first).
#[test]
#[ignore = "boots the QEMU firmware: run by ci/qemu-laws.sh (or build it and use --ignored)"]
fn lab4_part_b_on_qemu_gives_the_verdicts_and_step_responses_of_sim() {
    let lab = repo_root().join("scenarios/labs/04-latency-qemu");
    let files = yaml_files(&lab);
    let (sim, qemu) = match std::env::var_os("STEWART_QEMU_LAWS_RUNS") {
        Some(dir) => {
            let dir = Path::new(&dir).join("lab4");
            (dir.join("sim"), dir.join("qemu"))
        }
        None => {
            let dir = scratch_dir("lab4-qemu");
            for target in ["sim", "qemu"] {
                let out = dir.join(target).display().to_string();
                let mut args = vec!["--quiet", "--no-record", "--target", target, "--out", &out];
                let paths: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
                args.extend(paths.iter().map(String::as_str));
                let output = run(&args);
                assert_eq!(
                    output.status.code(),
                    Some(0),
                    "{target}: {}",
                    stderr(&output)
                );
            }
            (dir.join("sim"), dir.join("qemu"))
        }
    };
    let read = |dir: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
    };
    let (sim, qemu) = (read(&sim), read(&qemu));
    let entry = |summary: &serde_json::Value, file: &Path| {
        let stem = file.file_stem().unwrap().to_string_lossy().into_owned();
        summary["scenarios"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| {
                s["file"]
                    .as_str()
                    .is_some_and(|f| f.ends_with(&format!("{stem}.yaml")))
            })
            .unwrap_or_else(|| panic!("{stem} not in summary.json"))
            .clone()
    };
    for file in &files {
        let (s, q) = (entry(&sim, file), entry(&qemu, file));
        let name = file.display();
        let expected = match expectation(file) {
            "fail" => "expected_fail",
            _ => "pass",
        };
        assert_eq!(q["target"], "qemu");
        assert_eq!(q["verdict"].as_str(), Some(expected), "{name}");
        assert_eq!(
            q["metrics"], s["metrics"],
            "{name}: the step response differs from sim"
        );
        let timing = &q["timing"];
        let latency = timing["latency_s"]["median"].as_f64().unwrap();
        let compute = timing["compute_s"]["median"].as_f64().unwrap();
        assert!(
            compute > 0.0 && compute < latency && latency < 1.0,
            "{name}: {timing}"
        );
        assert_eq!(timing["misses"].as_u64(), Some(0), "{name}: {timing}");
        assert_eq!(timing["pacing"], "lockstep");
        // sim measures nothing: its controller clock and link are ideal.
        assert_eq!(
            s["timing"]["latency_s"]["max"].as_f64(),
            Some(0.0),
            "{name}"
        );
    }
}
