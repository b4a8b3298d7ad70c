//! The one place that turns a controller sample into the messages of a run: `/telemetry` for
//! every sample (lossless: the report, the replay and the trace checks are built from it), and
//! for the viewers, once every [`DISPLAY_PERIOD_S`] of simulation time, the 3D view, `/tf` (the
//! pose of every link of the URDF on `/robot_description`, see [`super::robot`]) and `/scene`
//! (a 3D panel shows the latest transform; publishing both at the same instants keeps the links
//! and the `/scene` drawing in step), and the plots `/pose`, `/legs` and `/motors`
//! (`sensor_msgs/msg/JointState`, see [`super::plots`]). The MCAP recorder and the live Foxglove server both publish what this produces, so a live view and a
//! recording of the same run carry the same bytes.

use super::plots::{self, PlotTopic};
use super::robot::{self, MOVING_LINK_COUNT};
use super::scene::{self, SceneGeometry};
use super::{ros2, telemetry};
use foxglove::messages::{FrameTransform, FrameTransforms, Quaternion, Vector3};
use foxglove::Encode;
use stewart_scenario::signals::{SampleRow, SignalGroup, SignalId};

/// The viewers' topics are published at most this often (simulation time): 25 Hz, a display
/// rate (`/telemetry` has every sample). At 1 kHz a platform-only `/tf` per sample was 13 % of
/// the file and of the recording's CPU time; at 25 Hz the 13 link transforms, the scene and the
/// three plots together are 7.9 % of a 1 kHz recording (at 50 Hz they would be 15 %).
pub const DISPLAY_PERIOD_S: f64 = 0.04;

/// The topics published per sample, with their schemas.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topic {
    Telemetry,
    Tf,
    Scene,
    Pose,
    Legs,
    Motors,
}

impl Topic {
    pub const ALL: [Topic; 6] = [
        Topic::Telemetry,
        Topic::Tf,
        Topic::Scene,
        Topic::Pose,
        Topic::Legs,
        Topic::Motors,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Topic::Telemetry => super::TELEMETRY_TOPIC,
            Topic::Tf => super::TF_TOPIC,
            Topic::Scene => super::SCENE_TOPIC,
            Topic::Pose | Topic::Legs | Topic::Motors => self.plot().topic,
        }
    }

    /// The plot a JointState topic carries.
    fn plot(self) -> PlotTopic {
        match self {
            Topic::Pose => plots::pose(),
            Topic::Legs => plots::legs(),
            Topic::Motors => plots::motors(),
            Topic::Telemetry | Topic::Tf | Topic::Scene => {
                unreachable!("{self:?} is not a plot topic")
            }
        }
    }

    /// `(schema name, schema encoding, schema data)`.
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
            Topic::Tf => of::<FrameTransforms>(),
            Topic::Scene => of::<foxglove::messages::SceneUpdate>(),
            Topic::Pose | Topic::Legs | Topic::Motors => (
                ros2::JOINT_STATE_SCHEMA_NAME.to_string(),
                ros2::SCHEMA_ENCODING.to_string(),
                ros2::JOINT_STATE_DEFINITION.as_bytes().to_vec(),
            ),
        }
    }

    /// The message encoding: `protobuf` for the protobuf schemas, `cdr` for the ROS 2 ones.
    pub fn message_encoding(self) -> &'static str {
        match self {
            Topic::Telemetry | Topic::Tf | Topic::Scene => PROTOBUF,
            Topic::Pose | Topic::Legs | Topic::Motors => ros2::MESSAGE_ENCODING,
        }
    }
}

/// The message encoding of the protobuf topics.
pub const PROTOBUF: &str = "protobuf";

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
    transforms: FrameTransforms,
    /// The plot topics with what they show.
    plots: [(Topic, PlotTopic); 3],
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
            transforms: FrameTransforms {
                transforms: robot::moving_links()
                    .into_iter()
                    .map(|child| FrameTransform {
                        parent_frame_id: scene::BASE_FRAME.to_string(),
                        child_frame_id: child,
                        ..Default::default()
                    })
                    .collect(),
            },
            plots: [Topic::Pose, Topic::Legs, Topic::Motors].map(|t| (t, t.plot())),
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

    /// Puts the messages of one sample into `sink`, in the order telemetry, then, when a display
    /// instant is due, transforms, scene and plots. Stops at the first error.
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
        update_link_transforms(&mut self.transforms, t_ns, &self.geometry, &pose);
        let transforms = &self.transforms;
        sink.message(Topic::Tf, t_ns, |out| {
            transforms.encode(out).expect("a Vec grows as needed")
        })?;
        let geometry = &self.geometry;
        sink.message(Topic::Scene, t_ns, |out| {
            scene::scene_update(t_ns, geometry, &pose)
                .encode(out)
                .expect("a Vec grows as needed")
        })?;
        for (topic, plot) in &self.plots {
            sink.message(*topic, t_ns, |out| plot.encode(t_ns, row, out))?;
        }
        Ok(())
    }
}

/// Sets the timestamp and pose of every link's transform (in [`robot::moving_links`] order).
fn update_link_transforms(
    transforms: &mut FrameTransforms,
    t_ns: u64,
    geometry: &SceneGeometry,
    pose: &[f64; 6],
) {
    let poses = robot::link_poses(geometry, pose);
    debug_assert_eq!(transforms.transforms.len(), MOVING_LINK_COUNT);
    for (transform, link) in transforms.transforms.iter_mut().zip(&poses) {
        let [x, y, z] = link.translation_m;
        let [qx, qy, qz, qw] = link.rotation;
        transform.timestamp = Some(scene::timestamp(t_ns));
        transform.translation = Some(Vector3 { x, y, z });
        transform.rotation = Some(Quaternion {
            x: qx,
            y: qy,
            z: qz,
            w: qw,
        });
    }
}
