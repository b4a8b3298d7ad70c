//! Reads a run back from its MCAP recording: the `stewart-run` metadata record and every
//! `/telemetry` message as a [`Trace`] row. The report is built from what was recorded (the
//! contract every target writes), not from the runner's memory.

use crate::record::{METADATA_NAME, TELEMETRY_TOPIC};
use crate::signals::{SampleRow, Trace, SIGNAL_COUNT};
use mcap::records::Record;
use std::collections::{BTreeMap, HashSet};
use std::path::Path;

/// A recorded run.
#[derive(Debug, Clone, Default)]
pub struct Recording {
    /// The `stewart-run` metadata record (scenario, target, integrator, ...).
    pub metadata: BTreeMap<String, String>,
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

/// Reads `path`. Errors name the file and what is wrong with it.
pub fn read(path: &Path) -> Result<Recording, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let bad = |e: mcap::McapError| format!("{}: not a readable MCAP file: {e}", path.display());
    let mut recording = Recording::default();
    let mut telemetry_channels = HashSet::new();
    for record in mcap::read::ChunkFlattener::new(&bytes).map_err(bad)? {
        match record.map_err(bad)? {
            Record::Metadata(metadata) if metadata.name == METADATA_NAME => {
                recording.metadata = metadata.metadata;
            }
            Record::Channel(channel) if channel.topic == TELEMETRY_TOPIC => {
                telemetry_channels.insert(channel.id);
            }
            Record::Message { header, data } if telemetry_channels.contains(&header.channel_id) => {
                let row = decode_row(&data).map_err(|e| {
                    format!(
                        "{}: /telemetry message at log time {} ns: {e}",
                        path.display(),
                        header.log_time
                    )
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
    use crate::record::telemetry::encode_row;

    #[test]
    fn rows_round_trip_through_the_telemetry_encoding() {
        let row: SampleRow = std::array::from_fn(|i| i as f64 * 0.5 - 3.0);
        let mut bytes = Vec::new();
        encode_row(&row, &mut bytes);
        assert_eq!(decode_row(&bytes).unwrap(), row);
        assert!(decode_row(&bytes[..bytes.len() - 3]).is_err());
    }
}
