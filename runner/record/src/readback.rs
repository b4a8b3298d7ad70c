//! Reads a run back from its MCAP recording: the `stewart-run` metadata record and every
//! `/telemetry` message as a [`Trace`] row of the signals the caller reads. The report is built
//! from what was recorded (the contract every target writes), not from the runner's memory.
//! The file is streamed through one reused buffer of about a chunk, not read whole, and the
//! trace is sized from the file's length and keeps only the signals asked for, so reading back
//! a 100 s run allocates no 100 MB copy, regrows no column and stores no column nobody reads.

use crate::error::ReadbackError;
use crate::telemetry::encoded_len;
use crate::{CHUNK_SIZE_BYTES, METADATA_NAME, TELEMETRY_TOPIC};
use mcap::records::{op, Record};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader};
use std::collections::{BTreeMap, HashSet};
use std::io::Read;
use std::path::Path;
use stewart_scenario::signals::{SampleRow, SignalId, Trace, SIGNAL_COUNT};

/// Bytes of an MCAP message record around its data: opcode and length (9), channel id,
/// sequence, log and publish time (22).
const MESSAGE_RECORD_OVERHEAD_BYTES: u64 = 31;

/// A recorded run.
#[derive(Debug, Clone)]
pub struct Recording {
    /// The `stewart-run` metadata record (scenario, target, integrator, ...).
    pub metadata: BTreeMap<String, String>,
    /// `t` and the signals asked for; reading another one panics ([`Trace::keeping`]).
    pub trace: Trace,
}

/// Reads a varint at `*at`, advancing it; `None` past the end.
fn varint(bytes: &[u8], at: &mut usize) -> Option<u64> {
    let mut value = 0u64;
    for shift in (0..64).step_by(7) {
        let byte = *bytes.get(*at)?;
        *at += 1;
        value |= u64::from(byte & 0x7f) << shift;
        if byte & 0x80 == 0 {
            return Some(value);
        }
    }
    None
}

/// Decodes one `stewart.Telemetry` message (field n = column n − 1, every field a double).
fn decode_row(bytes: &[u8]) -> Result<SampleRow, String> {
    let mut row = [f64::NAN; SIGNAL_COUNT];
    let mut at = 0;
    while at < bytes.len() {
        let tag = varint(bytes, &mut at).ok_or("truncated field tag")?;
        if tag & 7 != 1 {
            return Err(format!("field {} is not a double", tag >> 3));
        }
        let chunk = bytes
            .get(at..at + 8)
            .ok_or("truncated double field")?
            .try_into()
            .map_err(|_| "truncated double field")?;
        at += 8;
        let column = (tag >> 3) as usize;
        if (1..=SIGNAL_COUNT).contains(&column) {
            row[column - 1] = f64::from_le_bytes(chunk);
        }
    }
    Ok(row)
}

/// At most this many `/telemetry` messages fit in a file of `file_len` bytes written by this
/// runner (each is a record of [`encoded_len`] bytes of data).
fn max_samples(file_len: u64) -> usize {
    let per_sample = encoded_len() as u64 + MESSAGE_RECORD_OVERHEAD_BYTES;
    usize::try_from(file_len / per_sample).unwrap_or(usize::MAX)
}

/// Reads `path`, keeping `t` and `signals` of its samples. Errors name the file and what is
/// wrong with it.
pub fn read(
    path: &Path,
    signals: impl IntoIterator<Item = SignalId>,
) -> Result<Recording, ReadbackError> {
    let signals: Vec<SignalId> = signals.into_iter().collect();
    let cannot_read = |source| ReadbackError::Read {
        path: path.to_path_buf(),
        source,
    };
    let mut file = std::fs::File::open(path).map_err(cannot_read)?;
    let file_len = file.metadata().map_err(cannot_read)?.len();
    let bad = |source| ReadbackError::NotMcap {
        path: path.to_path_buf(),
        source,
    };
    let mut recording = Recording {
        metadata: BTreeMap::new(),
        trace: Trace::keeping(0, signals.iter().copied()),
    };
    let mut telemetry_channels = HashSet::new();
    let mut reader = LinearReader::new();
    while let Some(event) = reader.next_event() {
        let (opcode, data) = match event.map_err(bad)? {
            LinearReadEvent::ReadRequest(need) => {
                // `need` is a hint, often a record header's 9 bytes: read a chunk's worth.
                let want = need.max(CHUNK_SIZE_BYTES as usize);
                let read = file.read(reader.insert(want)).map_err(cannot_read)?;
                reader.notify_read(read);
                continue;
            }
            LinearReadEvent::Record { opcode, data } => (opcode, data),
        };
        if !matches!(opcode, op::METADATA | op::CHANNEL | op::MESSAGE) {
            continue;
        }
        match mcap::parse_record(opcode, data).map_err(bad)? {
            Record::Metadata(metadata) if metadata.name == METADATA_NAME => {
                recording.metadata = metadata.metadata;
            }
            Record::Channel(channel) if channel.topic == TELEMETRY_TOPIC => {
                // Sized once the file has shown itself to be a recording.
                if recording.trace.is_empty() {
                    recording.trace =
                        Trace::keeping(max_samples(file_len), signals.iter().copied());
                }
                telemetry_channels.insert(channel.id);
            }
            Record::Message { header, data } if telemetry_channels.contains(&header.channel_id) => {
                let row = decode_row(&data).map_err(|reason| ReadbackError::Telemetry {
                    path: path.to_path_buf(),
                    log_time_ns: header.log_time,
                    reason,
                })?;
                recording.trace.push(&row);
            }
            _ => {}
        }
    }
    Ok(recording)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::SceneGeometry;
    use crate::telemetry::encode_row;
    use crate::{Recorder, RunMetadata};

    /// Rows that differ in every column and from sample to sample, with negative zeros,
    /// subnormals and infinities among them.
    fn rows(count: usize) -> Vec<SampleRow> {
        (0..count)
            .map(|k| {
                std::array::from_fn(|i| match (k + i) % 7 {
                    0 => -0.0,
                    1 => f64::MIN_POSITIVE / 3.0,
                    2 => f64::INFINITY,
                    _ => (k as f64 * 0.001).sin() * (i as f64 + 1.0) + k as f64,
                })
            })
            .collect()
    }

    fn record(path: &Path, rows: &[SampleRow]) {
        let metadata = RunMetadata {
            scenario_name: "readback".to_string(),
            scenario_yaml: String::new(),
            params_json: String::new(),
            integrator: "rk4".to_string(),
            plant_step_s: 0.001,
            controller_period_s: 0.001,
            target: "sim".to_string(),
            pacing: "lockstep".to_string(),
            scheduling: None,
        };
        let geometry = SceneGeometry {
            base_joints_m: [[0.1, 0.0, 0.0]; 6],
            platform_joints_m: [[0.05, 0.0, 0.0]; 6],
        };
        let urdf = crate::robot::urdf(&stewart_model::Params::default());
        let mut recorder = Recorder::create(path, &metadata, geometry, &urdf).unwrap();
        for (k, row) in rows.iter().enumerate() {
            let mut row = *row;
            row[0] = k as f64 * 0.001;
            recorder.record(&row).unwrap();
        }
        recorder.finish().unwrap();
    }

    #[test]
    fn a_recording_of_many_chunks_reads_back_bit_for_bit() {
        let dir = std::env::temp_dir().join(format!("stewart-readback-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("readback.mcap");
        let mut written = rows(2000);
        record(&path, &written);
        for (k, row) in written.iter_mut().enumerate() {
            row[0] = k as f64 * 0.001;
        }
        assert!(std::fs::metadata(&path).unwrap().len() > 4 * crate::CHUNK_SIZE_BYTES);
        let recording = read(&path, SignalId::all()).unwrap();
        assert_eq!(recording.metadata["scenario"], "readback");
        assert_eq!(recording.trace.len(), written.len());
        for id in SignalId::all() {
            let read_back: Vec<u64> = recording.trace.column(id).map(f64::to_bits).collect();
            let expected: Vec<u64> = written.iter().map(|r| r[id.column()].to_bits()).collect();
            assert_eq!(read_back, expected, "{id:?}");
        }

        // Cut in the middle (no summary, no footer): an error that names the file.
        let bytes = std::fs::read(&path).unwrap();
        let cut = dir.join("cut.mcap");
        std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
        let error = read(&cut, SignalId::all()).unwrap_err().to_string();
        assert!(
            error.contains("cut.mcap") && error.contains("not a readable MCAP"),
            "{error}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn rows_round_trip_through_the_telemetry_encoding() {
        let row: SampleRow = std::array::from_fn(|i| i as f64 * 0.5 - 3.0);
        let mut bytes = Vec::new();
        encode_row(&row, &mut bytes);
        assert_eq!(decode_row(&bytes).unwrap(), row);
        assert!(decode_row(&bytes[..bytes.len() - 3]).is_err());
    }
}
