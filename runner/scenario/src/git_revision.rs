//! The git revision of the code a build is made from, for `build.rs` (which embeds it) and the
//! test that checks the embedded one against the checkout.

use std::path::Path;
use std::process::Command;

/// What the `stewart-run` binary is built from, relative to the repository root: the runner's
/// crates, the model, the control and protocol crates and the workspace's manifest and lock.
pub const CODE_PATHS: [&str; 6] = [
    "runner",
    "model",
    "firmware/control",
    "firmware/protocol",
    "Cargo.toml",
    "Cargo.lock",
];

/// `git`'s trimmed output in `repo`, or `None` when it fails or prints nothing.
pub fn git(repo: &Path, args: &[&str]) -> Option<String> {
    let output = Command::new("git")
        .args(args)
        .current_dir(repo)
        .output()
        .ok()
        .filter(|o| o.status.success())?;
    String::from_utf8(output.stdout)
        .ok()
        .map(|s| s.trim().to_string())
}

/// `git describe --always --abbrev=12` of HEAD, with `-dirty` when a file of [`CODE_PATHS`]
/// differs from it (changed, staged or new); `unknown` outside a checkout.
pub fn revision(repo: &Path) -> String {
    let Some(head) = git(repo, &["describe", "--always", "--abbrev=12"]).filter(|s| !s.is_empty())
    else {
        return "unknown".to_string();
    };
    let mut status = vec!["status", "--porcelain", "--"];
    status.extend(CODE_PATHS);
    match git(repo, &status) {
        Some(changes) if changes.is_empty() => head,
        _ => format!("{head}-dirty"),
    }
}
