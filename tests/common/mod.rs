//! Helpers shared by the end-to-end tests: run the `stewart-run` binary, scratch directories,
//! and an independent protobuf decoder for `/telemetry`.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The binary under test.
pub fn stewart_run() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stewart-run"))
}

/// The repository root (scenarios/ lives there).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("runner/ has a parent")
        .to_path_buf()
}

/// A fresh, empty scratch directory unique to `name` and this process.
pub fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("stewart-run-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create scratch dir");
    dir
}

/// Writes `text` to `dir/file_name` and returns the path.
pub fn write_file(dir: &Path, file_name: &str, text: &str) -> PathBuf {
    let path = dir.join(file_name);
    std::fs::write(&path, text).expect("write test file");
    path
}

pub fn run(args: &[&str]) -> Output {
    stewart_run()
        .args(args)
        .current_dir(repo_root())
        .output()
        .expect("run stewart-run")
}

/// Runs `stewart-run --quiet --out <out> <file>` (recording) and checks that it passed.
pub fn run_passing(out: &Path, file: &Path) -> Output {
    let output = run(&[
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        file.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    output
}

pub fn stdout(output: &Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

pub fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// Reads a varint at `*at`, advancing it.
fn varint(bytes: &[u8], at: &mut usize) -> u64 {
    let mut value = 0u64;
    let mut shift = 0;
    loop {
        let byte = bytes[*at];
        *at += 1;
        value |= u64::from(byte & 0x7f) << shift;
        if byte & 0x80 == 0 {
            return value;
        }
        shift += 7;
    }
}

/// Decodes a protobuf message made only of `double` fields into (field number, value) pairs,
/// following the wire format spec (tag = number << 3 | wire type 1, then 8 LE bytes).
pub fn decode_doubles(bytes: &[u8]) -> Vec<(u32, f64)> {
    let mut at = 0;
    let mut out = Vec::new();
    while at < bytes.len() {
        let tag = varint(bytes, &mut at);
        assert_eq!(
            tag & 7,
            1,
            "every telemetry field is a double (wire type 1)"
        );
        let value = f64::from_le_bytes(bytes[at..at + 8].try_into().unwrap());
        at += 8;
        out.push(((tag >> 3) as u32, value));
    }
    out
}

/// Field numbers → names from the `/telemetry` schema (a serialized FileDescriptorSet), read
/// with a minimal descriptor walk: FileDescriptorSet.file(1) → FileDescriptorProto
/// .message_type(4) → DescriptorProto.field(2) → FieldDescriptorProto.name(1), .number(3).
pub fn telemetry_field_names(schema: &[u8]) -> Vec<(u32, String)> {
    fn fields(bytes: &[u8]) -> Vec<(u64, Result<&[u8], u64>)> {
        let mut at = 0;
        let mut out = Vec::new();
        while at < bytes.len() {
            let tag = varint(bytes, &mut at);
            match tag & 7 {
                0 => out.push((tag >> 3, Err(varint(bytes, &mut at)))),
                2 => {
                    let len = varint(bytes, &mut at) as usize;
                    out.push((tag >> 3, Ok(&bytes[at..at + len])));
                    at += len;
                }
                other => panic!("unexpected wire type {other} in descriptor"),
            }
        }
        out
    }
    let mut names = Vec::new();
    for (n, file) in fields(schema) {
        assert_eq!(n, 1);
        for (n, message) in fields(file.unwrap()) {
            if n != 4 {
                continue;
            }
            for (n, field) in fields(message.unwrap()) {
                if n != 2 {
                    continue;
                }
                let mut name = String::new();
                let mut number = 0;
                for (n, v) in fields(field.unwrap()) {
                    match (n, v) {
                        (1, Ok(s)) => name = String::from_utf8(s.to_vec()).unwrap(),
                        (3, Err(x)) => number = x as u32,
                        _ => {}
                    }
                }
                names.push((number, name));
            }
        }
    }
    names
}

/// `/telemetry` of a recording: one map field name → value per sample (stops at a cut).
pub fn telemetry_rows(path: &Path) -> Vec<std::collections::BTreeMap<String, f64>> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut names: Option<std::collections::BTreeMap<u32, String>> = None;
    let mut rows = Vec::new();
    for message in mcap::MessageStream::new(&bytes).expect("an MCAP file") {
        let Ok(message) = message else { break };
        if message.channel.topic != "/telemetry" {
            continue;
        }
        let names = names.get_or_insert_with(|| {
            let schema = message.channel.schema.as_ref().expect("a schema");
            telemetry_field_names(&schema.data).into_iter().collect()
        });
        rows.push(
            decode_doubles(&message.data)
                .into_iter()
                .map(|(n, v)| (names[&n].clone(), v))
                .collect(),
        );
    }
    rows
}

/// The `stewart-run` metadata record of a finished recording (scenario, target, pacing, …).
pub fn run_metadata(path: &Path) -> std::collections::BTreeMap<String, String> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let summary = mcap::Summary::read(&bytes)
        .expect("an MCAP file")
        .expect("a finished file has a summary");
    summary
        .metadata_indexes
        .iter()
        .map(|index| mcap::read::metadata(&bytes, index).expect("a metadata record"))
        .find(|m| m.name == "stewart-run")
        .expect("the stewart-run metadata record")
        .metadata
}
