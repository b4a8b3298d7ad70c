//! Where a Rerun recording goes: a spawned viewer (the default), a running viewer, or an `.rrd`
//! file. One recording per run, with the layout of [`super::blueprint`].

use super::blueprint::run_blueprint;
use rerun::{RecordingStream, RecordingStreamError};
use std::path::PathBuf;

/// Application id of every stewart-run recording (the viewer groups recordings by it).
pub const APPLICATION_ID: &str = "stewart-run";

/// Where to send a recording.
#[derive(Debug, Clone, PartialEq)]
pub enum RerunSink {
    /// Spawn `rerun` from PATH (or use the one already listening on the default port).
    Spawn,
    /// Stream to a running viewer: `host:port` or a full `rerun+http://host:port/proxy` URL.
    Connect(String),
    /// Write an `.rrd` file.
    Save(PathBuf),
}

/// Why a recording could not be opened, fed or delivered; each message says what to do.
#[derive(Debug, thiserror::Error)]
pub enum RerunError {
    #[error("the Rerun viewer `rerun` is not on PATH\n  help: {help}", help = install_viewer_help())]
    ViewerNotOnPath,
    #[error("cannot start the Rerun viewer: {0}\n  help: {help}", help = install_viewer_help())]
    Spawn(#[source] RecordingStreamError),
    #[error("cannot connect to the Rerun viewer at {url}: {source}\n  help: start one with `rerun` ({help})", help = install_viewer_help())]
    Connect {
        url: String,
        source: RecordingStreamError,
    },
    #[error("{path}: error: cannot write the .rrd file: {source}", path = path.display())]
    Save {
        path: PathBuf,
        source: RecordingStreamError,
    },
    /// A sample or the run's static data could not be logged.
    #[error("Rerun: {0}")]
    Log(#[source] RecordingStreamError),
    #[error("cannot deliver the Rerun recording: {0}")]
    Deliver(#[source] rerun::sink::SinkFlushError),
}

/// The Rerun version this binary speaks; the viewer must match it.
pub fn sdk_version() -> String {
    rerun::build_info().version.to_string()
}

/// The message for a missing viewer.
pub fn install_viewer_help() -> String {
    format!(
        "install the matching viewer: pip install rerun-sdk=={} (or write a file with --save out.rrd and open it later)",
        sdk_version()
    )
}

/// `host:port` → `rerun+http://host:port/proxy`; a URL is kept as given.
pub fn viewer_url(addr: &str) -> String {
    if addr.contains("://") {
        addr.to_string()
    } else {
        format!("rerun+http://{addr}/proxy")
    }
}

fn executable_on_path(name: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|paths| {
        std::env::split_paths(&paths).any(|dir| {
            let candidate = dir.join(name);
            candidate.is_file() || (cfg!(windows) && candidate.with_extension("exe").is_file())
        })
    })
}

impl RerunSink {
    /// Opens a recording named `recording_name` with the run layout.
    pub fn open(&self, recording_name: &str) -> Result<RecordingStream, RerunError> {
        let builder = rerun::RecordingStreamBuilder::new(APPLICATION_ID)
            .recording_name(recording_name)
            .with_blueprint(run_blueprint());
        match self {
            RerunSink::Spawn => {
                if !executable_on_path("rerun") {
                    return Err(RerunError::ViewerNotOnPath);
                }
                builder.spawn().map_err(RerunError::Spawn)
            }
            RerunSink::Connect(addr) => {
                let url = viewer_url(addr);
                builder
                    .connect_grpc_opts(url.clone())
                    .map_err(|source| RerunError::Connect { url, source })
            }
            RerunSink::Save(path) => builder.save(path).map_err(|source| RerunError::Save {
                path: path.clone(),
                source,
            }),
        }
    }
}

/// Flushes a finished recording (to the file or over the network).
pub fn close(rec: RecordingStream) -> Result<(), RerunError> {
    rec.flush_blocking().map_err(RerunError::Deliver)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_rrd_file_that_cannot_be_written_is_named() {
        let path = PathBuf::from("/nonexistent-stewart-dir/run.rrd");
        let text = RerunSink::Save(path).open("run").unwrap_err().to_string();
        assert!(
            text.starts_with(
                "/nonexistent-stewart-dir/run.rrd: error: cannot write the .rrd file: "
            ),
            "{text}"
        );
    }

    #[test]
    fn a_missing_viewer_says_how_to_install_the_matching_one() {
        let text = RerunError::ViewerNotOnPath.to_string();
        let install = format!("pip install rerun-sdk=={}", sdk_version());
        assert!(
            text.contains("`rerun` is not on PATH") && text.contains(&install),
            "{text}"
        );
    }
}
