//! The one place that turns a controller sample into the messages of a run: `/telemetry` for
//! every sample (lossless: the report, the replay and the trace checks are built from it), and
//! the 3D view, `/tf` and `/scene`, once every [`DISPLAY_PERIOD_S`] of simulation time (a 3D
//! panel shows the latest transform; publishing both at the same instants keeps the platform
//! plate, drawn in the `/tf` frame, and the legs, drawn in `/scene`, in step). The MCAP
//! recorder and the live Foxglove server both publish what this produces, so a live view and a
//! recording of the same run carry the same bytes.

use super::scene::{self, SceneGeometry};
use super::telemetry;
use crate::signals::{SampleRow, SignalGroup, SignalId};
use foxglove::Encode;

/// `/tf` and `/scene` are published at most this often (simulation time): 50 Hz, a display
/// rate. At 1 kHz a `/tf` per sample was 13 % of the file and of the recording's CPU time.
pub const DISPLAY_PERIOD_S: f64 = 0.02;

/// The topics of a run, with their schemas.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topic {
    Telemetry,
    Tf,
    Scene,
}

impl Topic {
    pub const ALL: [Topic; 3] = [Topic::Telemetry, Topic::Tf, Topic::Scene];

    pub fn name(self) -> &'static str {
        match self {
            Topic::Telemetry => super::TELEMETRY_TOPIC,
            Topic::Tf => super::TF_TOPIC,
            Topic::Scene => super::SCENE_TOPIC,
        }
    }

    /// `(schema name, schema encoding, schema data)`; the message encoding is `protobuf`.
    pub fn schema(self) -> (String, String, Vec<u8>) {
        fn of<T: Encode>() -> (String, String, Vec<u8>) {
            let schema = T::get_schema().expect("foxglove message types carry a schema");
            (schema.name, schema.encoding, schema.data.into_owned())
        }
        match self {
            Topic::Telemetry => (
                telemetry::TELEMETRY_SCHEMA_NAME.to_string(),
                "protobuf".to_string(),
                telemetry::schema_descriptor_set(),
            ),
            Topic::Tf => of::<foxglove::messages::FrameTransform>(),
            Topic::Scene => of::<foxglove::messages::SceneUpdate>(),
        }
    }
}

/// The message encoding of every topic.
pub const MESSAGE_ENCODING: &str = "protobuf";

/// Where [`SampleEncoder::encode_into`] puts the messages of a sample.
pub trait MessageSink {
    type Error;
    /// Takes one message on `topic` at `log_time_ns`, whose bytes `encode` appends to the
    /// buffer it is given.
    fn message(
        &mut self,
        topic: Topic,
        log_time_ns: u64,
        encode: impl FnOnce(&mut Vec<u8>),
    ) -> Result<(), Self::Error>;
}

/// Encodes samples into messages; keeps the display throttle and a reusable buffer.
pub struct SampleEncoder {
    geometry: SceneGeometry,
    /// Reused `/tf` message (its frame ids never change).
    transform: foxglove::messages::FrameTransform,
    next_display_t_s: f64,
    /// The buffer [`SampleEncoder::encode`] encodes into.
    #[cfg(feature = "foxglove-live")]
    buffer: Vec<u8>,
}

/// A [`MessageSink`] that encodes into a buffer and hands the bytes to a closure.
#[cfg(feature = "foxglove-live")]
struct Publisher<'a, F> {
    buffer: &'a mut Vec<u8>,
    publish: F,
}

#[cfg(feature = "foxglove-live")]
impl<E, F: FnMut(Topic, u64, &[u8]) -> Result<(), E>> MessageSink for Publisher<'_, F> {
    type Error = E;
    fn message(
        &mut self,
        topic: Topic,
        log_time_ns: u64,
        encode: impl FnOnce(&mut Vec<u8>),
    ) -> Result<(), E> {
        self.buffer.clear();
        encode(self.buffer);
        (self.publish)(topic, log_time_ns, self.buffer)
    }
}

impl SampleEncoder {
    pub fn new(geometry: SceneGeometry) -> Self {
        SampleEncoder {
            geometry,
            transform: scene::platform_transform(0, &[0.0; 6]),
            next_display_t_s: 0.0,
            #[cfg(feature = "foxglove-live")]
            buffer: Vec::with_capacity(telemetry::encoded_len().max(4096)),
        }
    }

    /// Calls `publish(topic, log_time_ns, bytes)` for each message of one sample (see
    /// [`SampleEncoder::encode_into`]); the live Foxglove server's way in.
    #[cfg(feature = "foxglove-live")]
    pub fn encode<E>(
        &mut self,
        row: &SampleRow,
        publish: impl FnMut(Topic, u64, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        let mut buffer = std::mem::take(&mut self.buffer);
        let mut publisher = Publisher {
            buffer: &mut buffer,
            publish,
        };
        let result = self.encode_into(row, &mut publisher);
        self.buffer = buffer;
        result
    }

    /// Puts the messages of one sample into `sink`, in the order telemetry, then transform and
    /// scene when a display instant is due. Stops at the first error.
    pub fn encode_into<S: MessageSink>(
        &mut self,
        row: &SampleRow,
        sink: &mut S,
    ) -> Result<(), S::Error> {
        let t_s = row[0];
        let t_ns = (t_s * 1e9).round() as u64;
        sink.message(Topic::Telemetry, t_ns, |out| {
            telemetry::encode_row(row, out)
        })?;
        if t_s < self.next_display_t_s - 1e-12 {
            return Ok(());
        }
        self.next_display_t_s = t_s + DISPLAY_PERIOD_S;
        let pose: [f64; 6] =
            std::array::from_fn(|i| row[SignalId::new(SignalGroup::Pose, i).column()]);
        scene::update_platform_transform(&mut self.transform, t_ns, &pose);
        let transform = &self.transform;
        sink.message(Topic::Tf, t_ns, |out| {
            transform.encode(out).expect("a Vec grows as needed")
        })?;
        let geometry = &self.geometry;
        sink.message(Topic::Scene, t_ns, |out| {
            scene::scene_update(t_ns, geometry, &pose)
                .encode(out)
                .expect("a Vec grows as needed")
        })?;
        Ok(())
    }
}
