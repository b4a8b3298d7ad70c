//! `stewart-run replay <run.mcap> [--save out.rrd | --connect [ADDR]]`: a recorded run in Rerun.

use crate::cli::exit::{CliError, Outcome};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
#[command(
    after_help = "Examples:\n  stewart-run replay runs/pid_step_heave.mcap\n  \
    stewart-run replay runs/pid_step_heave.mcap --save /tmp/pid_step_heave.rrd\n  \
    stewart-run replay runs/pid_step_heave.mcap --connect 127.0.0.1:9876\n\n\
    The viewer must be the Rerun version this binary was built with \
    (`pip install rerun-sdk==0.36.3`)."
)]
pub struct ReplayArgs {
    /// A recording written by `stewart-run` (<out>/<scenario>.mcap).
    #[arg(value_name = "RUN.mcap")]
    pub run: PathBuf,

    /// Write the Rerun recording to this .rrd file instead of showing it (open it later with
    /// `rerun out.rrd`).
    #[arg(long, value_name = "OUT.rrd", conflicts_with = "connect")]
    pub save: Option<PathBuf>,

    /// Stream to a running Rerun viewer (default 127.0.0.1:9876; also takes a
    /// rerun+http://host:port/proxy URL) instead of spawning one.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:9876")]
    pub connect: Option<String>,
}

/// Why a replay stopped: an unreadable recording, an unreachable viewer, or logging that failed.
#[cfg(feature = "rerun")]
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The recording could not be read or is not one of ours (the message names the file).
    #[error(transparent)]
    RunFile(#[from] stewart_viz::run_file::RunFileError),
    /// The viewer could not be opened or the recording not delivered.
    #[error("error: {0}")]
    Viewer(#[from] stewart_viz::rerun_sink::RerunError),
    /// A sample or the run's static data could not be logged.
    #[error("error: {0}")]
    Log(#[source] stewart_viz::rerun::RecordingStreamError),
}

#[cfg(feature = "rerun")]
pub fn execute(args: &ReplayArgs) -> Result<Outcome, CliError> {
    use stewart_viz::rerun_log::RerunLogger;
    use stewart_viz::rerun_sink::{close, RerunSink};
    use stewart_viz::run_file::read_run_file;

    let run = read_run_file(&args.run).map_err(ReplayError::from)?;
    if let Some(reason) = &run.truncated {
        eprintln!(
            "{}: warning: the recording ends early ({reason}); replaying its {} complete samples",
            args.run.display(),
            run.rows.len()
        );
    }
    let sink = match (&args.save, &args.connect) {
        (Some(path), _) => RerunSink::Save(path.clone()),
        (None, Some(addr)) => RerunSink::Connect(addr.clone()),
        (None, None) => RerunSink::Spawn,
    };
    let rec = sink.open(run.scenario_name()).map_err(ReplayError::from)?;
    let logger = RerunLogger::new(run.scene_geometry(), &run.params);
    let metadata: Vec<(String, String)> = run
        .metadata
        .iter()
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    let logged = logger.log_static(&rec, &metadata).and_then(|()| {
        run.rows
            .iter()
            .try_for_each(|row| logger.log_sample(&rec, row))
    });
    logged.map_err(ReplayError::Log)?;
    close(rec).map_err(ReplayError::from)?;
    match &sink {
        RerunSink::Save(path) => outln!(
            "wrote {} ({} samples of `{}`); open it with `rerun {}`",
            path.display(),
            run.rows.len(),
            run.scenario_name(),
            path.display()
        ),
        _ => outln!(
            "sent {} samples of `{}` to the Rerun viewer",
            run.rows.len(),
            run.scenario_name()
        ),
    }
    Ok(Outcome::Passed)
}

#[cfg(not(feature = "rerun"))]
pub fn execute(args: &ReplayArgs) -> Result<Outcome, CliError> {
    let _ = (&args.run, &args.save, &args.connect);
    Err(stewart_viz::live::LiveError::RerunNotBuilt.into())
}

#[cfg(all(test, feature = "rerun"))]
mod tests {
    use super::*;
    use stewart_viz::rerun::RecordingStreamError;
    use stewart_viz::rerun_sink::{install_viewer_help, RerunError};

    #[test]
    fn viewer_and_logging_errors_are_prefixed_as_errors() {
        assert_eq!(
            ReplayError::Viewer(RerunError::ViewerNotOnPath).to_string(),
            format!(
                "error: the Rerun viewer `rerun` is not on PATH\n  help: {}",
                install_viewer_help()
            )
        );
        let logging = RecordingStreamError::SpawnThread {
            name: "batcher".to_string(),
            err: std::io::Error::other("no threads"),
        };
        assert_eq!(
            ReplayError::Log(logging).to_string(),
            "error: Failed to spawn background thread 'batcher': no threads"
        );
    }
}
