//! Where a Rerun recording goes: a spawned viewer (the default), a running viewer, or an `.rrd`
//! file. One recording per run, with the layout of [`super::blueprint`].

use super::blueprint::run_blueprint;
use rerun::RecordingStream;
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
    pub fn open(&self, recording_name: &str) -> Result<RecordingStream, String> {
        let builder = rerun::RecordingStreamBuilder::new(APPLICATION_ID)
            .recording_name(recording_name)
            .with_blueprint(run_blueprint());
        match self {
            RerunSink::Spawn => {
                if !executable_on_path("rerun") {
                    return Err(format!(
                        "the Rerun viewer `rerun` is not on PATH\n  help: {}",
                        install_viewer_help()
                    ));
                }
                builder.spawn().map_err(|e| {
                    format!(
                        "cannot start the Rerun viewer: {e}\n  help: {}",
                        install_viewer_help()
                    )
                })
            }
            RerunSink::Connect(addr) => {
                let url = viewer_url(addr);
                builder.connect_grpc_opts(url.clone()).map_err(|e| {
                    format!("cannot connect to the Rerun viewer at {url}: {e}\n  help: start one with `rerun` ({})", install_viewer_help())
                })
            }
            RerunSink::Save(path) => builder
                .save(path)
                .map_err(|e| format!("{}: error: cannot write the .rrd file: {e}", path.display())),
        }
    }
}

/// Flushes a finished recording (to the file or over the network).
pub fn close(rec: RecordingStream) -> Result<(), String> {
    rec.flush_blocking()
        .map_err(|e| format!("cannot deliver the Rerun recording: {e}"))
}
