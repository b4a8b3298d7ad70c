//! MCAP recording of a run (ARCHITECTURE.md, "MCAP channels"): `/robot_description` (the URDF, once at t = 0),
//! `/telemetry`, `/tf`, `/scene`, the plot topics `/pose`, `/legs`, `/motors` (see
//! [`sample_messages`]), `/faults` when a fault fired, and one metadata record. MCAP encodes per
//! channel: the ROS 2 topics are CDR beside the protobuf ones. Log and publish times are
//! simulation time in nanoseconds. Chunks are uncompressed, carry message indexes (Foxglove's
//! indexed reader seeks with them) and are written as they fill, whole, so a killed run leaves a
//! file that is readable up to its last complete chunk.
//! No CRCs: chunk and data-section CRCs are 0, which the MCAP spec defines as "not computed"
//! (readers skip the check); hashing and the copies it needs cost more than the rest of the
//! writer. The summary section keeps its CRC. [`mcap_file`] writes the file: messages are
//! encoded straight into the open chunk. Nothing from the wall clock goes into the file on `sim`; the
//! `timing.*` telemetry of the `qemu` and `serial` targets is measured on the host's wall clock.

pub mod error;
pub mod faults;
pub mod mcap_file;
pub mod plots;
pub mod readback;
pub mod robot;
pub mod ros2;
pub mod run_recorder;
pub mod sample_messages;
pub mod scene;
pub mod telemetry;

use error::RecordError;
use mcap_file::McapFile;
use sample_messages::{MessageSink, SampleEncoder, Topic};
use scene::SceneGeometry;
use std::collections::BTreeMap;
use std::fs::File;
use std::path::Path;
use stewart_scenario::signals::SampleRow;

/// Target uncompressed chunk size, bytes (≈ 280 samples at 1 kHz: what a killed run may lose).
/// Each chunk reaches the kernel in one `write`.
pub const CHUNK_SIZE_BYTES: u64 = 256 * 1024;

/// The MCAP header's `library`: what wrote the file.
pub const LIBRARY: &str = concat!("stewart-run/", env!("CARGO_PKG_VERSION"));

/// Topics of a run recording.
pub const TELEMETRY_TOPIC: &str = "/telemetry";
pub const TF_TOPIC: &str = "/tf";
pub const SCENE_TOPIC: &str = "/scene";
pub const ROBOT_DESCRIPTION_TOPIC: &str = "/robot_description";
/// Name of the metadata record.
pub const METADATA_NAME: &str = "stewart-run";
/// Name of the metadata record of a run stopped by a signal (`signal`, `last_sample_t_s`).
pub const INTERRUPTED_METADATA_NAME: &str = "stewart-run.interrupted";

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
    /// `lockstep`, `realtime`, `pipelined` or `pipelined-lockstep`.
    pub pacing: String,
    /// Real-time pacing on a hardware target: the loop thread's scheduling (`fifo-50` or
    /// `normal`, summary.json's `timing.scheduling`); `None` (no key) otherwise.
    pub scheduling: Option<String>,
}

/// Writes one run to `<out>/<scenario>.mcap`.
pub struct Recorder {
    writer: McapFile<File>,
    /// MCAP channel id of each [`Topic`], in `Topic::ALL` order.
    channels: [u16; Topic::ALL.len()],
    /// `/faults`, added with the first fault event.
    faults_channel: Option<u16>,
    sequence: u32,
    encoder: SampleEncoder,
}

/// The recorder's side of [`SampleEncoder::encode_into`]: each message straight into the chunk.
struct ChunkSink<'a> {
    writer: &'a mut McapFile<File>,
    channels: &'a [u16; Topic::ALL.len()],
    sequence: &'a mut u32,
}

impl MessageSink for ChunkSink<'_> {
    type Error = std::io::Error;
    fn message(
        &mut self,
        topic: Topic,
        log_time_ns: u64,
        encode: impl FnOnce(&mut Vec<u8>),
    ) -> std::io::Result<()> {
        *self.sequence += 1;
        self.writer.write_message(
            self.channels[topic as usize],
            *self.sequence,
            log_time_ns,
            encode,
        )
    }
}

impl Recorder {
    /// Creates the file and writes the header, the metadata record, the channel definitions
    /// and, at t = 0, `robot_description` (the URDF, [`robot::urdf`]) on `/robot_description`.
    pub fn create(
        path: &Path,
        metadata: &RunMetadata,
        geometry: SceneGeometry,
        robot_description: &str,
    ) -> Result<Self, RecordError> {
        remove_earlier_recording(path)?;
        // A new file: never through a link planted at the path after it was removed.
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(|source| RecordError::Create {
                path: path.to_path_buf(),
                source,
            })?;
        let write_error = |source| RecordError::Header {
            path: path.to_path_buf(),
            source,
        };
        let mut writer =
            McapFile::create(file, "", LIBRARY, CHUNK_SIZE_BYTES as usize).map_err(write_error)?;
        writer
            .write_metadata(METADATA_NAME, &metadata_map(metadata))
            .map_err(write_error)?;
        let schema_id = writer.add_schema(
            ros2::STRING_SCHEMA_NAME,
            ros2::SCHEMA_ENCODING,
            ros2::STRING_DEFINITION.as_bytes(),
        );
        let description_channel =
            writer.add_channel(schema_id, ROBOT_DESCRIPTION_TOPIC, ros2::MESSAGE_ENCODING);
        let mut channels = [0; Topic::ALL.len()];
        // Schema ids by schema name: topics of one schema share it.
        let mut schema_ids: Vec<(String, u16)> = Vec::new();
        for (channel, topic) in channels.iter_mut().zip(Topic::ALL) {
            let (name, encoding, data) = topic.schema();
            let schema_id = match schema_ids.iter().find(|(n, _)| *n == name) {
                Some((_, id)) => *id,
                None => {
                    let id = writer.add_schema(&name, &encoding, &data);
                    schema_ids.push((name, id));
                    id
                }
            };
            *channel = writer.add_channel(schema_id, topic.name(), topic.message_encoding());
        }
        let sequence = 1;
        writer
            .write_message(description_channel, sequence, 0, |out| {
                ros2::encode_string(robot_description, out)
            })
            .map_err(write_error)?;
        Ok(Recorder {
            writer,
            channels,
            faults_channel: None,
            sequence,
            encoder: SampleEncoder::new(geometry),
        })
    }

    /// Records one controller sample (see [`SampleEncoder::encode_into`]).
    pub fn record(&mut self, row: &SampleRow) -> std::io::Result<()> {
        let mut sink = ChunkSink {
            writer: &mut self.writer,
            channels: &self.channels,
            sequence: &mut self.sequence,
        };
        self.encoder.encode_into(row, &mut sink)
    }

    /// Writes the summary section and closes the file.
    pub fn finish(self) -> std::io::Result<()> {
        self.writer.finish()?;
        Ok(())
    }

    /// Marks the recording as stopped by `signal` at its last sample (`last_sample_t_s`), then
    /// finishes it.
    pub fn finish_interrupted(mut self, signal: &str, last_sample_t_s: f64) -> std::io::Result<()> {
        let marker = BTreeMap::from([
            ("signal".to_string(), signal.to_string()),
            ("last_sample_t_s".to_string(), format!("{last_sample_t_s}")),
        ]);
        self.writer
            .write_metadata(INTERRUPTED_METADATA_NAME, &marker)?;
        self.finish()
    }
}

/// Removes the recording of an earlier run at `path`, so the new one is a new file rather than
/// that one truncated: ext4 writes a file that was truncated to zero and rewritten back to disk
/// when it is closed (`auto_da_alloc`), in the closing process, which cost each 100 s recording
/// ≈ 5 ms of CPU; the kernel's flusher threads write a new file back on their own.
fn remove_earlier_recording(path: &Path) -> Result<(), RecordError> {
    match std::fs::remove_file(path) {
        Err(source) if source.kind() != std::io::ErrorKind::NotFound => Err(RecordError::Replace {
            path: path.to_path_buf(),
            source,
        }),
        _ => Ok(()),
    }
}

fn metadata_map(metadata: &RunMetadata) -> BTreeMap<String, String> {
    let mut map = BTreeMap::from([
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
            stewart_scenario::build_info::GIT_REVISION.to_string(),
        ),
    ]);
    if let Some(scheduling) = &metadata.scheduling {
        map.insert("scheduling".to_string(), scheduling.clone());
    }
    map
}

#[cfg(test)]
mod tests {
    use super::*;

    fn metadata(scheduling: Option<&str>) -> RunMetadata {
        RunMetadata {
            scenario_name: "s".to_string(),
            scenario_yaml: String::new(),
            params_json: String::new(),
            integrator: "exponential".to_string(),
            plant_step_s: 0.001,
            controller_period_s: 0.001,
            target: "serial:/dev/ttyACM0".to_string(),
            pacing: "pipelined".to_string(),
            scheduling: scheduling.map(str::to_string),
        }
    }

    /// The scheduling of a real-time run is a key of the record; without one (lockstep, sim)
    /// the record has exactly the keys it had before there was one.
    #[test]
    fn the_scheduling_key_is_there_only_when_there_is_a_scheduling() {
        let with = metadata_map(&metadata(Some("fifo-50")));
        assert_eq!(with["scheduling"], "fifo-50");
        assert_eq!(with["pacing"], "pipelined");
        let without = metadata_map(&metadata(None));
        assert!(!without.contains_key("scheduling"));
        let mut keys: Vec<&str> = with.keys().map(String::as_str).collect();
        keys.retain(|k| *k != "scheduling");
        assert_eq!(keys, without.keys().map(String::as_str).collect::<Vec<_>>());
        assert_eq!(without.len(), 10);
    }
}
