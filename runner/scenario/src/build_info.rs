//! What built this tool: its version and the git revision (`git describe --dirty`, from
//! `build.rs`), for summary.json, shard.json and the MCAP metadata record.

/// The workspace version.
pub const TOOL_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The git revision the tool was built from, `unknown` outside a checkout.
pub const GIT_REVISION: &str = env!("STEWART_GIT_REVISION");
