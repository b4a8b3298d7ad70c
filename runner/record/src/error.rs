//! What can go wrong writing a recording or reading one back; every message names the file.

use std::path::PathBuf;

/// A recording could not be written: the run's error.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The recording of an earlier run under the same name could not be removed.
    #[error("{}: cannot replace the earlier recording: {source}", path.display())]
    Replace {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: cannot create: {source}", path.display())]
    Create {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The header, metadata or robot description could not be written.
    #[error("{}: cannot write MCAP: {source}", path.display())]
    Header {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A sample or fault event could not be written.
    #[error("cannot write the MCAP recording: {0}")]
    Sample(std::io::Error),
    /// The summary section could not be written.
    #[error("cannot finish the MCAP recording: {0}")]
    Finish(std::io::Error),
}

/// A recording could not be read back.
#[derive(Debug, thiserror::Error)]
pub enum ReadbackError {
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: not a readable MCAP file: {source}", path.display())]
    NotMcap {
        path: PathBuf,
        source: mcap::McapError,
    },
    /// A `/telemetry` message is not a `stewart.Telemetry` of doubles.
    #[error("{}: /telemetry message at log time {log_time_ns} ns: {reason}", path.display())]
    Telemetry {
        path: PathBuf,
        log_time_ns: u64,
        reason: String,
    },
}
