//! MCAP recording of a run (design.md §3): `/telemetry`, `/tf`, `/scene` and one metadata
//! record. Log and publish times are simulation time in nanoseconds. Chunks are small and
//! uncompressed and are written as they fill, so a killed run leaves a file that is readable
//! up to its last complete chunk. Nothing from the wall clock goes into the file on `sim`; the
//! `timing.*` telemetry of the `qemu` and `serial` targets is measured on the host's wall clock.

pub mod faults;
pub mod scene;
pub mod telemetry;

use crate::signals::{SampleRow, SignalGroup, SignalId};
use foxglove::Encode;
use mcap::records::{MessageHeader, Metadata};
use scene::SceneGeometry;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

/// Target uncompressed chunk size, bytes.
pub const CHUNK_SIZE_BYTES: u64 = 64 * 1024;
/// `/scene` is published at most this often (simulation time), to keep files small.
pub const SCENE_PERIOD_S: f64 = 0.02;

/// Topics of a run recording.
pub const TELEMETRY_TOPIC: &str = "/telemetry";
pub const TF_TOPIC: &str = "/tf";
pub const SCENE_TOPIC: &str = "/scene";
/// Name of the metadata record.
pub const METADATA_NAME: &str = "stewart-run";

/// What the metadata record holds.
#[derive(Debug, Clone)]
pub struct RunMetadata {
    pub scenario_name: String,
    pub scenario_yaml: String,
    pub params_json: String,
    pub integrator: String,
    pub plant_step_s: f64,
    pub controller_period_s: f64,
    pub target: String,
    /// `lockstep` or `realtime`.
    pub pacing: String,
}

/// Writes one run to `<out>/<scenario>.mcap`.
pub struct Recorder {
    writer: mcap::Writer<BufWriter<File>>,
    telemetry_channel: u16,
    tf_channel: u16,
    scene_channel: u16,
    /// `/faults`, added with the first fault event.
    faults_channel: Option<u16>,
    sequence: u32,
    geometry: SceneGeometry,
    /// Reused `/tf` message (its frame ids never change).
    transform: foxglove::messages::FrameTransform,
    next_scene_t_s: f64,
    buffer: Vec<u8>,
}

fn mcap_error(path: &Path, e: mcap::McapError) -> String {
    format!("{}: cannot write MCAP: {e}", path.display())
}

impl Recorder {
    /// Creates the file and writes the header, the metadata record and the channel definitions.
    pub fn create(
        path: &Path,
        metadata: &RunMetadata,
        geometry: SceneGeometry,
    ) -> Result<Self, String> {
        let file =
            File::create(path).map_err(|e| format!("{}: cannot create: {e}", path.display()))?;
        let options = mcap::WriteOptions::new()
            .compression(None)
            .chunk_size(Some(CHUNK_SIZE_BYTES))
            .profile("");
        let mut writer = options
            .create(BufWriter::with_capacity(CHUNK_SIZE_BYTES as usize, file))
            .map_err(|e| mcap_error(path, e))?;
        writer
            .write_metadata(&Metadata {
                name: METADATA_NAME.to_string(),
                metadata: metadata_map(metadata),
            })
            .map_err(|e| mcap_error(path, e))?;
        let no_metadata = BTreeMap::new();
        let telemetry_schema = writer
            .add_schema(
                telemetry::TELEMETRY_SCHEMA_NAME,
                "protobuf",
                &telemetry::schema_descriptor_set(),
            )
            .map_err(|e| mcap_error(path, e))?;
        let telemetry_channel = writer
            .add_channel(telemetry_schema, TELEMETRY_TOPIC, "protobuf", &no_metadata)
            .map_err(|e| mcap_error(path, e))?;
        let tf_channel =
            add_foxglove_channel::<foxglove::messages::FrameTransform>(&mut writer, TF_TOPIC)
                .map_err(|e| mcap_error(path, e))?;
        let scene_channel =
            add_foxglove_channel::<foxglove::messages::SceneUpdate>(&mut writer, SCENE_TOPIC)
                .map_err(|e| mcap_error(path, e))?;
        Ok(Recorder {
            writer,
            telemetry_channel,
            tf_channel,
            scene_channel,
            faults_channel: None,
            sequence: 0,
            geometry,
            transform: scene::platform_transform(0, &[0.0; 6]),
            next_scene_t_s: 0.0,
            buffer: Vec::with_capacity(4096),
        })
    }

    /// Records one controller sample: telemetry and transform always, the scene every
    /// [`SCENE_PERIOD_S`].
    pub fn record(&mut self, row: &SampleRow) -> Result<(), mcap::McapError> {
        let t_s = row[0];
        let t_ns = (t_s * 1e9).round() as u64;
        self.buffer.clear();
        telemetry::encode_row(row, &mut self.buffer);
        self.write(self.telemetry_channel, t_ns)?;
        let pose: [f64; 6] =
            std::array::from_fn(|i| row[SignalId::new(SignalGroup::Pose, i).column()]);
        self.buffer.clear();
        scene::update_platform_transform(&mut self.transform, t_ns, &pose);
        self.transform
            .encode(&mut self.buffer)
            .expect("a Vec grows as needed");
        self.write(self.tf_channel, t_ns)?;
        if t_s >= self.next_scene_t_s - 1e-12 {
            self.next_scene_t_s = t_s + SCENE_PERIOD_S;
            self.buffer.clear();
            scene::scene_update(t_ns, &self.geometry, &pose)
                .encode(&mut self.buffer)
                .expect("a Vec grows as needed");
            self.write(self.scene_channel, t_ns)?;
        }
        Ok(())
    }

    fn write(&mut self, channel_id: u16, t_ns: u64) -> Result<(), mcap::McapError> {
        self.sequence += 1;
        self.writer.write_to_known_channel(
            &MessageHeader {
                channel_id,
                sequence: self.sequence,
                log_time: t_ns,
                publish_time: t_ns,
            },
            &self.buffer,
        )
    }

    /// Writes the summary section and closes the file.
    pub fn finish(mut self) -> Result<(), mcap::McapError> {
        self.writer.finish()?;
        Ok(())
    }
}

fn add_foxglove_channel<T: Encode>(
    writer: &mut mcap::Writer<BufWriter<File>>,
    topic: &str,
) -> Result<u16, mcap::McapError> {
    let schema = T::get_schema().expect("foxglove message types carry a schema");
    let schema_id = writer.add_schema(&schema.name, &schema.encoding, &schema.data)?;
    writer.add_channel(
        schema_id,
        topic,
        &T::get_message_encoding(),
        &BTreeMap::new(),
    )
}

fn metadata_map(metadata: &RunMetadata) -> BTreeMap<String, String> {
    BTreeMap::from([
        ("scenario".to_string(), metadata.scenario_name.clone()),
        ("scenario_yaml".to_string(), metadata.scenario_yaml.clone()),
        ("params_json".to_string(), metadata.params_json.clone()),
        ("integrator".to_string(), metadata.integrator.clone()),
        (
            "plant_step_s".to_string(),
            format!("{}", metadata.plant_step_s),
        ),
        (
            "controller_period_s".to_string(),
            format!("{}", metadata.controller_period_s),
        ),
        ("target".to_string(), metadata.target.clone()),
        ("pacing".to_string(), metadata.pacing.clone()),
        (
            "tool_version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        (
            "git_revision".to_string(),
            env!("STEWART_GIT_REVISION").to_string(),
        ),
    ])
}
