//! Looking at runs: `stewart-run replay` into Rerun, and live views of running
//! scenarios in Rerun (`--rerun-live`) and Foxglove (`--foxglove-live`). Rerun sits behind the
//! cargo feature `rerun` (off by default), the Foxglove server behind `foxglove-live`; without them
//! the commands exist and say how to enable them.

pub mod live;

#[cfg(feature = "rerun")]
pub mod blueprint;
#[cfg(feature = "foxglove-live")]
pub mod foxglove_live;
#[cfg(feature = "rerun")]
pub mod rerun_log;
#[cfg(feature = "rerun")]
pub mod rerun_sink;
#[cfg(feature = "rerun")]
pub mod run_file;

/// The Rerun SDK this crate logs with, for readers that must decode what it wrote with the same
/// version (tests/replay.rs reads the `.rrd` files back).
#[cfg(feature = "rerun")]
pub use rerun;
