//! Embeds the git revision the tool was built from (summary.json, shard.json, the MCAP metadata
//! record; `src/git_revision.rs`). Reruns when the code it is built from changes, or HEAD moves.

#[path = "src/git_revision.rs"]
mod git_revision;

use std::path::{Path, PathBuf};

fn main() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .expect("runner/scenario is two levels below the repository root");
    for path in git_revision::CODE_PATHS {
        println!("cargo:rerun-if-changed={}", repo.join(path).display());
    }
    for path in head_files(repo) {
        println!("cargo:rerun-if-changed={}", path.display());
    }
    let revision = git_revision::revision(repo);
    println!("cargo:rustc-env=STEWART_GIT_REVISION={revision}");
}

/// The git files whose change moves HEAD: HEAD itself (a checkout), the branch it is on (a
/// commit) and the packed refs, those that exist (cargo reruns a build script every time for a
/// path that does not); none outside a checkout.
fn head_files(repo: &Path) -> Vec<PathBuf> {
    let mut names = vec!["HEAD".to_string(), "packed-refs".to_string()];
    names.extend(git_revision::git(repo, &["symbolic-ref", "-q", "HEAD"]));
    names
        .iter()
        .filter_map(|name| git_revision::git(repo, &["rev-parse", "--git-path", name]))
        .map(|path| repo.join(path))
        .filter(|path| path.exists())
        .collect()
}
