//! `--foxglove-live [PORT]`: serves the runs to Foxglove over its WebSocket protocol (the
//! `foxglove` crate's server, bound to 127.0.0.1 only), on the same topics, schemas and bytes as
//! the MCAP recording ([`stewart_record::sample_messages`]). Scenarios are streamed one after the
//! other, paced to the wall clock so a simulated run plays at real speed; each scenario starts a
//! new session so Foxglove clears the previous one. A client that subscribes to `/scene` in the
//! middle of a run is sent the run's last scene at once.

use foxglove::websocket::{ChannelView, Client, ServerListener};
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};
use stewart_record::sample_messages::{SampleEncoder, Topic};
use stewart_record::scene::SceneGeometry;
use stewart_scenario::signals::SampleRow;

/// Interface the server binds: this machine only.
pub const BIND_HOST: &str = "127.0.0.1";

/// A running server and its channels (one per [`Topic`], in `Topic::ALL` order).
pub struct FoxgloveServer {
    server: foxglove::WebSocketServerHandle,
    channels: Vec<Arc<RawChannel>>,
    subscriptions: Arc<Subscriptions>,
    /// The server and the channels hold only weak references to their context: this is the
    /// strong one. Dropped, it takes the channels with it and clients are never offered any.
    _context: Arc<Context>,
}

impl std::fmt::Debug for FoxgloveServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FoxgloveServer(ws://{BIND_HOST}:{})", self.server.port())
    }
}

/// What the server's listener shares with the runner: whether anyone has subscribed yet, and the
/// current run's last `/scene` message, which a client subscribing to `/scene` later receives
/// at once (the scene may be published rarely; a late joiner must not wait for the next one).
struct Subscriptions {
    scene_channel: Arc<RawChannel>,
    /// `(log time ns, bytes)` of the last `/scene` message of the current run.
    last_scene: Mutex<Option<(u64, Vec<u8>)>>,
    any_subscribed: Mutex<bool>,
    subscribed: Condvar,
}

impl Subscriptions {
    fn last_scene(&self) -> MutexGuard<'_, Option<(u64, Vec<u8>)>> {
        self.last_scene
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
    }
}

impl ServerListener for Subscriptions {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        if channel.id() == self.scene_channel.id() {
            // The client is already a sink of the channel when this is called.
            if let Some((t_ns, data)) = &*self.last_scene() {
                self.scene_channel.log_with_meta_to_sink(
                    data,
                    PartialMetadata::with_log_time(*t_ns),
                    client.sink_id(),
                );
            }
        }
        *self
            .any_subscribed
            .lock()
            .unwrap_or_else(PoisonError::into_inner) = true;
        self.subscribed.notify_all();
    }
}

/// Why the Foxglove server could not start; the message says what to do.
#[derive(Debug, thiserror::Error)]
pub enum FoxgloveStartError {
    /// The channel of a topic could not be created.
    #[error("cannot create the Foxglove channel {topic}: {source}")]
    Channel {
        topic: &'static str,
        source: foxglove::FoxgloveError,
    },
    /// The WebSocket server could not listen on the port.
    #[error("cannot serve Foxglove on {host}:{port}: {source}\n  help: give another port, e.g. --foxglove-live=8766", host = BIND_HOST)]
    Serve {
        port: u16,
        source: foxglove::FoxgloveError,
    },
}

impl FoxgloveServer {
    /// Starts the server on `127.0.0.1:port` (0 picks a free port).
    pub fn start(port: u16) -> Result<Self, FoxgloveStartError> {
        let context = Context::new();
        let channels = Topic::ALL
            .iter()
            .map(|topic| {
                let (name, encoding, data) = topic.schema();
                ChannelBuilder::new(topic.name())
                    .context(&context)
                    .message_encoding(topic.message_encoding())
                    .schema(Schema::new(name, encoding, data))
                    .build_raw()
                    .map_err(|source| FoxgloveStartError::Channel {
                        topic: topic.name(),
                        source,
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let subscriptions = Arc::new(Subscriptions {
            scene_channel: channels[Topic::Scene as usize].clone(),
            last_scene: Mutex::new(None),
            any_subscribed: Mutex::new(false),
            subscribed: Condvar::new(),
        });
        let server = WebSocketServer::new()
            .name("stewart-run")
            .bind(BIND_HOST, port)
            .context(&context)
            .listener(subscriptions.clone())
            .start_blocking()
            .map_err(|source| FoxgloveStartError::Serve { port, source })?;
        Ok(FoxgloveServer {
            server,
            channels,
            subscriptions,
            _context: context,
        })
    }

    pub fn port(&self) -> u16 {
        self.server.port()
    }

    /// Blocks until a client subscribes to one of the topics, then waits `settle` for its other
    /// subscriptions, so that the first samples are not sent to nobody.
    pub fn wait_for_subscriber(&self, settle: Duration) {
        let mut any = self
            .subscriptions
            .any_subscribed
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        while !*any {
            any = self
                .subscriptions
                .subscribed
                .wait(any)
                .unwrap_or_else(PoisonError::into_inner);
        }
        drop(any);
        std::thread::sleep(settle);
    }

    /// After the last run: keeps serving (so the client receives everything queued and can
    /// still look at the last run) until every client has disconnected.
    pub fn linger_while_clients_connected(&self) {
        if self.server.client_count() > 0 {
            eprintln!("Foxglove live: the runs are over; serving until Foxglove disconnects (Ctrl-C to stop)");
        }
        while self.server.client_count() > 0 {
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// Starts streaming one scenario.
    pub fn start_run(&self, scenario_name: &str, geometry: SceneGeometry) -> FoxgloveRun<'_> {
        *self.subscriptions.last_scene() = None;
        self.server.clear_session(Some(scenario_name.to_string()));
        FoxgloveRun {
            server: self,
            encoder: SampleEncoder::new(geometry),
            started: Instant::now(),
        }
    }
}

/// One scenario being streamed.
pub struct FoxgloveRun<'a> {
    server: &'a FoxgloveServer,
    encoder: SampleEncoder,
    started: Instant,
}

impl FoxgloveRun<'_> {
    /// Publishes one sample at its simulation time, once the wall clock has caught up with it.
    pub fn record(&mut self, row: &SampleRow) {
        let due = self.started + Duration::from_secs_f64(row[0].max(0.0));
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        let FoxgloveServer {
            channels,
            subscriptions,
            ..
        } = self.server;
        let published: Result<(), std::convert::Infallible> =
            self.encoder.encode(row, |topic, t_ns, data| {
                let channel = &channels[topic as usize];
                if topic == Topic::Scene {
                    // Under the lock: a client subscribing meanwhile gets this scene, live or latched.
                    let mut last_scene = subscriptions.last_scene();
                    channel.log_with_meta(data, PartialMetadata::with_log_time(t_ns));
                    *last_scene = Some((t_ns, data.to_vec()));
                } else {
                    channel.log_with_meta(data, PartialMetadata::with_log_time(t_ns));
                }
                Ok(())
            });
        let Ok(()) = published;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_port_in_use_is_refused_with_what_to_do() {
        let taken = std::net::TcpListener::bind((BIND_HOST, 0)).unwrap();
        let port = taken.local_addr().unwrap().port();
        let error = FoxgloveServer::start(port).unwrap_err();
        let FoxgloveStartError::Serve { source, .. } = &error else {
            panic!("{error}")
        };
        assert_eq!(
            error.to_string(),
            format!(
                "cannot serve Foxglove on 127.0.0.1:{port}: {source}\n  help: give another port, e.g. --foxglove-live=8766"
            )
        );
    }

    #[test]
    fn a_channel_that_cannot_be_created_is_named() {
        let error = FoxgloveStartError::Channel {
            topic: Topic::Scene.name(),
            source: foxglove::FoxgloveError::SchemaRequired,
        };
        assert_eq!(
            error.to_string(),
            "cannot create the Foxglove channel /scene: Schema is required"
        );
    }
}
