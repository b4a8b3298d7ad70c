//! What built this tool: its version and the git revision (`git_revision.rs`, embedded by
//! `build.rs`), for summary.json, shard.json and the MCAP metadata record.

/// The workspace version.
pub const TOOL_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The git revision the tool was built from, `unknown` outside a checkout.
pub const GIT_REVISION: &str = env!("STEWART_GIT_REVISION");

#[cfg(test)]
#[path = "git_revision.rs"]
mod git_revision;

#[cfg(test)]
mod tests {
    use super::*;

    /// The embedded revision is the checkout's as the tests run (cargo builds first): a commit
    /// or a checkout that changes only files outside `runner/` still moves it.
    #[test]
    fn the_embedded_revision_is_the_checkouts() {
        let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .ancestors()
            .nth(2)
            .unwrap();
        assert_eq!(GIT_REVISION, git_revision::revision(repo));
        // Independently of `git_revision.rs`: it names HEAD's commit.
        let head = std::process::Command::new("git")
            .args(["rev-parse", "HEAD"])
            .current_dir(repo)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8(o.stdout).unwrap());
        match head {
            Some(head) => assert!(GIT_REVISION.contains(&head[..12]), "{GIT_REVISION} {head}"),
            None => assert_eq!(GIT_REVISION, "unknown"),
        }
    }
}
