//! Live views of the scenarios while they run (`--rerun-live`, `--foxglove-live`). Each sample
//! goes through the same code as the recording and the replay: [`crate::rerun_log`] for Rerun
//! (one recording per scenario) and [`stewart_record::sample_messages`] for Foxglove.

#[cfg(feature = "foxglove-live")]
use std::sync::Arc;
use stewart_exec::fault::FaultEvent;
use stewart_exec::observer::{Cut, ObserverError, RunObserver};
use stewart_scenario::scenario::Scenario;
use stewart_scenario::signals::SampleRow;

/// What live views the user asked for; shared by all scenarios of a batch.
#[derive(Debug, Clone, Default)]
pub struct LiveOptions {
    #[cfg(feature = "rerun")]
    rerun: Option<super::rerun_sink::RerunSink>,
    #[cfg(feature = "foxglove-live")]
    foxglove: Option<Arc<super::foxglove_live::FoxgloveServer>>,
    /// Foxglove shows one run at a time: with it, scenarios run one after the other.
    sequential_runs: bool,
}

/// A live view could not be set up or fed: the batch's error (exit 2) or the run's.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// `replay` or `--rerun-live` in a build without Rerun.
    #[error("this stewart-run was built without Rerun support (cargo feature `rerun`)\n  help: rebuild with the feature: cargo install --path runner --features rerun (then pip install rerun-sdk==0.36.3 for the viewer)")]
    RerunNotBuilt,
    /// `--foxglove-live` in a build without the WebSocket server.
    #[error("this stewart-run was built without the Foxglove live server (cargo feature `foxglove-live`)\n  help: rebuild with the feature: cargo install --path runner --features foxglove-live")]
    FoxgloveNotBuilt,
    /// The Rerun viewer could not be reached or fed; the message says which and what to do.
    #[cfg(feature = "rerun")]
    #[error(transparent)]
    Rerun(#[from] super::rerun_sink::RerunError),
    /// The Foxglove server could not start; the message says why and what to do.
    #[cfg(feature = "foxglove-live")]
    #[error(transparent)]
    Foxglove(#[from] super::foxglove_live::FoxgloveStartError),
}

impl LiveOptions {
    /// From the command line: `rerun_live` is `spawn` or a viewer address, `foxglove_port` the
    /// WebSocket port. Starts the Foxglove server and waits for a client to subscribe.
    pub fn from_args(
        rerun_live: Option<&str>,
        foxglove_port: Option<u16>,
    ) -> Result<Self, LiveError> {
        #[allow(unused_mut)]
        let mut options = LiveOptions::default();
        if let Some(addr) = rerun_live {
            #[cfg(feature = "rerun")]
            {
                use super::rerun_sink::RerunSink;
                options.rerun = Some(if addr == SPAWN {
                    RerunSink::Spawn
                } else {
                    RerunSink::Connect(addr.to_string())
                });
            }
            #[cfg(not(feature = "rerun"))]
            {
                let _ = addr;
                return Err(LiveError::RerunNotBuilt);
            }
        }
        if let Some(port) = foxglove_port {
            #[cfg(feature = "foxglove-live")]
            {
                let server = super::foxglove_live::FoxgloveServer::start(port)?;
                eprintln!(
                    "Foxglove live: in Foxglove choose Open connection → Foxglove WebSocket → ws://{}:{} (layout: runner/assets/foxglove-layout.json); waiting for it to subscribe...",
                    super::foxglove_live::BIND_HOST,
                    server.port()
                );
                server.wait_for_subscriber(std::time::Duration::from_millis(500));
                options.foxglove = Some(Arc::new(server));
                options.sequential_runs = true;
            }
            #[cfg(not(feature = "foxglove-live"))]
            {
                let _ = port;
                return Err(LiveError::FoxgloveNotBuilt);
            }
        }
        Ok(options)
    }

    /// Foxglove shows one run at a time: with it, scenarios run one after the other.
    pub fn needs_sequential_runs(&self) -> bool {
        self.sequential_runs
    }

    /// At the end of the batch: the Foxglove server stays up while a client is connected.
    pub fn finish_batch(&self) {
        #[cfg(feature = "foxglove-live")]
        if let Some(server) = &self.foxglove {
            server.linger_while_clients_connected();
        }
    }
}

/// `--rerun-live` without a value: spawn the viewer.
pub const SPAWN: &str = "spawn";

/// The live views of one scenario.
pub struct LiveRun<'a> {
    #[cfg(feature = "rerun")]
    rerun: Option<(rerun::RecordingStream, super::rerun_log::RerunLogger)>,
    #[cfg(feature = "foxglove-live")]
    foxglove: Option<super::foxglove_live::FoxgloveRun<'a>>,
    _options: std::marker::PhantomData<&'a LiveOptions>,
}

impl<'a> LiveRun<'a> {
    /// Opens the live views for `scenario` (a Rerun recording named after it, a Foxglove session).
    pub fn start(
        options: &'a LiveOptions,
        scenario: &Scenario,
        target_name: &str,
    ) -> Result<Self, LiveError> {
        #[cfg(any(feature = "rerun", feature = "foxglove-live"))]
        let geometry = {
            let geometry = stewart_model::Geometry::from_params(&scenario.params);
            stewart_record::scene::SceneGeometry {
                base_joints_m: geometry.base_joints_m,
                platform_joints_m: geometry.platform_joints_m,
            }
        };
        #[cfg(not(any(feature = "rerun", feature = "foxglove-live")))]
        let _ = (options, scenario);
        #[cfg(not(feature = "rerun"))]
        let _ = target_name;
        Ok(LiveRun {
            #[cfg(feature = "rerun")]
            rerun: match &options.rerun {
                Some(sink) => {
                    let rec = sink.open(&scenario.name)?;
                    let logger =
                        super::rerun_log::RerunLogger::new(geometry.clone(), &scenario.params);
                    let metadata = [
                        ("scenario", scenario.name.clone()),
                        ("target", target_name.to_string()),
                        (
                            "integrator",
                            stewart_scenario::plant::integrator_name(scenario),
                        ),
                        ("scenario_yaml", scenario.yaml_text.clone()),
                    ]
                    .map(|(k, v)| (k.to_string(), v));
                    logger
                        .log_static(&rec, &metadata)
                        .map_err(super::rerun_sink::RerunError::Log)?;
                    Some((rec, logger))
                }
                None => None,
            },
            #[cfg(feature = "foxglove-live")]
            foxglove: options
                .foxglove
                .as_ref()
                .map(|server| server.start_run(&scenario.name, geometry)),
            _options: std::marker::PhantomData,
        })
    }

    /// Sends one sample to every live view.
    pub fn record(&mut self, row: &SampleRow) -> Result<(), LiveError> {
        #[cfg(feature = "rerun")]
        if let Some((rec, logger)) = &self.rerun {
            logger
                .log_sample(rec, row)
                .map_err(super::rerun_sink::RerunError::Log)?;
        }
        #[cfg(feature = "foxglove-live")]
        if let Some(run) = &mut self.foxglove {
            run.record(row);
        }
        #[cfg(not(any(feature = "rerun", feature = "foxglove-live")))]
        let _ = row;
        Ok(())
    }

    /// Delivers what is still buffered.
    pub fn finish(&mut self) -> Result<(), LiveError> {
        #[cfg(feature = "rerun")]
        if let Some((rec, _)) = self.rerun.take() {
            super::rerun_sink::close(rec)?;
        }
        Ok(())
    }
}

impl RunObserver for LiveRun<'_> {
    fn sample(&mut self, _: u64, row: &SampleRow, _: &[FaultEvent]) -> Result<(), ObserverError> {
        self.record(row).map_err(ObserverError::new)
    }

    fn complete(&mut self) -> Result<(), ObserverError> {
        self.finish().map_err(ObserverError::new)
    }

    /// A run stopped by a signal delivers what it sent; one cut by its target does not.
    fn cut(&mut self, cut: Cut) -> Result<String, ObserverError> {
        if let Cut::Interrupted { .. } = cut {
            self.finish().map_err(ObserverError::new)?;
        }
        Ok(String::new())
    }
}
