//! `--foxglove-live [PORT]`: serves the runs to Foxglove over its WebSocket protocol (the
//! `foxglove` crate's server, bound to 127.0.0.1 only), on the same topics, schemas and bytes as
//! the MCAP recording ([`crate::record::sample_messages`]). Scenarios are streamed one after the
//! other, paced to the wall clock so a simulated run plays at real speed; each scenario starts a
//! new session so Foxglove clears the previous one.

use crate::record::sample_messages::{SampleEncoder, Topic, MESSAGE_ENCODING};
use crate::record::scene::SceneGeometry;
use crate::signals::SampleRow;
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Interface the server binds: this machine only.
pub const BIND_HOST: &str = "127.0.0.1";

/// A running server and its channels (one per [`Topic`], in `Topic::ALL` order).
pub struct FoxgloveServer {
    server: foxglove::WebSocketServerHandle,
    channels: Vec<Arc<RawChannel>>,
    /// The server and the channels hold only weak references to their context: this is the
    /// strong one. Dropped, it takes the channels with it and clients are never offered any.
    _context: Arc<Context>,
}

impl std::fmt::Debug for FoxgloveServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FoxgloveServer(ws://{BIND_HOST}:{})", self.server.port())
    }
}

impl FoxgloveServer {
    /// Starts the server on `127.0.0.1:port` (0 picks a free port).
    pub fn start(port: u16) -> Result<Self, String> {
        let context = Context::new();
        let channels = Topic::ALL
            .iter()
            .map(|topic| {
                let (name, encoding, data) = topic.schema();
                ChannelBuilder::new(topic.name())
                    .context(&context)
                    .message_encoding(MESSAGE_ENCODING)
                    .schema(Schema::new(name, encoding, data))
                    .build_raw()
                    .map_err(|e| {
                        format!("cannot create the Foxglove channel {}: {e}", topic.name())
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let server = WebSocketServer::new()
            .name("stewart-run")
            .bind(BIND_HOST, port)
            .context(&context)
            .start_blocking()
            .map_err(|e| {
                format!("cannot serve Foxglove on {BIND_HOST}:{port}: {e}\n  help: give another port, e.g. --foxglove-live=8766")
            })?;
        Ok(FoxgloveServer {
            server,
            channels,
            _context: context,
        })
    }

    pub fn port(&self) -> u16 {
        self.server.port()
    }

    /// Blocks until a client subscribes to one of the topics, then waits `settle` for its other
    /// subscriptions, so that the first samples are not sent to nobody.
    pub fn wait_for_subscriber(&self, settle: Duration) {
        while !self.channels.iter().any(|c| c.has_sinks()) {
            std::thread::sleep(Duration::from_millis(50));
        }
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
        let channels = &self.server.channels;
        let published: Result<(), std::convert::Infallible> =
            self.encoder.encode(row, |topic, t_ns, data| {
                channels[topic as usize].log_with_meta(data, PartialMetadata::with_log_time(t_ns));
                Ok(())
            });
        let Ok(()) = published;
    }
}
