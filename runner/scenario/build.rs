//! Embeds the git revision the tool was built from (summary.json, shard.json, the MCAP metadata
//! record). Rerun when any file of the runner's crates changes, as when the runner was one package.

use std::process::Command;

fn main() {
    let manifest_dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let runner = manifest_dir.parent().expect("runner/scenario has a parent");
    println!("cargo:rerun-if-changed={}", runner.display());
    let revision = Command::new("git")
        .args(["describe", "--always", "--dirty", "--abbrev=12"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".to_string());
    println!("cargo:rustc-env=STEWART_GIT_REVISION={revision}");
}
