//! Reads a run recording back (ARCHITECTURE.md, "MCAP channels"): checks that an MCAP file is one of ours (the
//! `stewart-run` metadata record and the `stewart.Telemetry` schema), and decodes every
//! `/telemetry` message into a [`SampleRow`] by field name, so a recording made by an older or
//! newer runner with other columns still replays what both know.

use foxglove::prost_types::FileDescriptorSet;
use mcap::records::Record;
use prost::encoding::{decode_key, skip_field, DecodeContext, WireType};
use prost::Message;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use stewart_model::{Geometry, Params};
use stewart_record::scene::SceneGeometry;
use stewart_record::telemetry::TELEMETRY_SCHEMA_NAME;
use stewart_record::{METADATA_NAME, TELEMETRY_TOPIC};
use stewart_scenario::signals::{
    telemetry_field_name, SampleRow, SignalGroup, SignalId, SIGNAL_COUNT,
};

/// A recorded run, decoded.
#[derive(Debug, Clone)]
pub struct RunFile {
    /// The `stewart-run` metadata record (scenario, params_json, integrator, target, ...).
    pub metadata: BTreeMap<String, String>,
    /// The parameter set of the run.
    pub params: Params,
    /// One row per `/telemetry` message, in log-time order; signals the file lacks are NaN.
    pub rows: Vec<SampleRow>,
    /// Set when the file ends early (a killed run): what stopped the reading.
    pub truncated: Option<String>,
}

impl RunFile {
    pub fn scenario_name(&self) -> &str {
        self.metadata
            .get("scenario")
            .map_or("unnamed", String::as_str)
    }

    pub fn scene_geometry(&self) -> SceneGeometry {
        let geometry = Geometry::from_params(&self.params);
        SceneGeometry {
            base_joints_m: geometry.base_joints_m,
            platform_joints_m: geometry.platform_joints_m,
        }
    }
}

const NOT_OURS_HELP: &str =
    "give a recording written by `stewart-run` (runs/<scenario>.mcap); record one with `stewart-run scenarios/<x>.yaml`";

/// Why [`read_run_file`] refused a file: the message names it and says what to do.
#[derive(Debug, thiserror::Error)]
pub enum RunFileError {
    /// The file could not be read.
    #[error("{path}: error: cannot read the recording: {source}\n  help: {help}", path = path.display(), help = NOT_OURS_HELP)]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The file was read but is not a recording of ours.
    #[error("{path}: error: {source}\n  help: {help}", path = path.display(), help = NOT_OURS_HELP)]
    Decode { path: PathBuf, source: DecodeError },
}

/// Why bytes are not a `stewart-run` recording that can be replayed ([`decode_run`]).
#[derive(Debug, thiserror::Error)]
pub enum DecodeError {
    /// The MCAP magic bytes are missing.
    #[error("not an MCAP file (it does not start with the MCAP magic bytes)")]
    NotMcap,
    /// The MCAP reader refused the file.
    #[error("cannot read MCAP: {0}")]
    Mcap(#[source] mcap::McapError),
    /// No `stewart-run` metadata record: someone else's MCAP.
    #[error("no `{name}` metadata record: not a stewart-run recording", name = METADATA_NAME)]
    NoMetadata,
    /// The metadata record lacks the parameter set.
    #[error("the metadata record has no `params_json`")]
    NoParams,
    /// The metadata's parameter set does not parse.
    #[error("the metadata `params_json` is not a parameter set: {0}")]
    BadParams(#[source] serde_json::Error),
    /// The telemetry channel has another schema or encoding.
    #[error("`{topic}` does not carry the protobuf `{schema}` schema", topic = TELEMETRY_TOPIC, schema = TELEMETRY_SCHEMA_NAME)]
    NotTelemetrySchema,
    /// The telemetry schema's bytes do not decode.
    #[error("the `{schema}` schema is not a FileDescriptorSet: {0}", schema = TELEMETRY_SCHEMA_NAME)]
    SchemaNotDescriptorSet(#[source] prost::DecodeError),
    /// The schema defines no telemetry message.
    #[error("the schema does not define `{schema}`", schema = TELEMETRY_SCHEMA_NAME)]
    SchemaWithoutMessage,
    /// The schema lacks a field every replay needs (the time or a pose coordinate).
    #[error("the `{schema}` schema has no `{field}` field", schema = TELEMETRY_SCHEMA_NAME)]
    SchemaWithoutField { field: String },
    /// A telemetry message does not decode.
    #[error("a `{topic}` message at log time {log_time_ns} ns does not decode: {source}", topic = TELEMETRY_TOPIC)]
    BadMessage {
        log_time_ns: u64,
        source: prost::DecodeError,
    },
    /// The recording has no telemetry at all.
    #[error("no `{topic}` messages", topic = TELEMETRY_TOPIC)]
    NoTelemetry,
}

/// Opens and decodes `path`. The error names the file and says what to do.
pub fn read_run_file(path: &Path) -> Result<RunFile, RunFileError> {
    let bytes = read_recording(path).map_err(|source| RunFileError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    decode_run(&bytes).map_err(|source| RunFileError::Decode {
        path: path.to_path_buf(),
        source,
    })
}

/// The largest recording `replay` reads, bytes (8 GiB; a run at the duration limit records
/// about 4.0 GB).
pub const MAX_RECORDING_BYTES: u64 = 8 << 30;

/// The bytes of the recording `path`: a regular file of at most [`MAX_RECORDING_BYTES`] (a
/// device such as /dev/zero is refused before any byte is read).
fn read_recording(path: &Path) -> std::io::Result<Vec<u8>> {
    if !std::fs::metadata(path)?.is_file() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a regular file",
        ));
    }
    stewart_scenario::input_file::read_bytes(path, MAX_RECORDING_BYTES, "a recording")
}

/// Decodes an in-memory recording.
pub fn decode_run(bytes: &[u8]) -> Result<RunFile, DecodeError> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(DecodeError::NotMcap);
    }
    let metadata = read_metadata(bytes)?.ok_or(DecodeError::NoMetadata)?;
    let params_json = metadata.get("params_json").ok_or(DecodeError::NoParams)?;
    let params: Params = serde_json::from_str(params_json).map_err(DecodeError::BadParams)?;

    let mut columns: Option<HashMap<u32, usize>> = None;
    let mut rows = Vec::new();
    let mut truncated = None;
    let stream =
        mcap::MessageStream::new_with_options(bytes, mcap::read::Options::IgnoreEndMagic.into())
            .map_err(DecodeError::Mcap)?;
    for message in stream {
        let message = match message {
            Ok(message) => message,
            Err(e) => {
                truncated = Some(e.to_string());
                break;
            }
        };
        if message.channel.topic != TELEMETRY_TOPIC {
            continue;
        }
        if columns.is_none() {
            let schema = message
                .channel
                .schema
                .as_ref()
                .filter(|s| s.name == TELEMETRY_SCHEMA_NAME && s.encoding == "protobuf")
                .ok_or(DecodeError::NotTelemetrySchema)?;
            columns = Some(field_columns(&schema.data)?);
        }
        let columns = columns.as_ref().expect("set above");
        let row =
            decode_telemetry(&message.data, columns).map_err(|source| DecodeError::BadMessage {
                log_time_ns: message.log_time,
                source,
            })?;
        rows.push(row);
    }
    if columns.is_none() {
        return Err(DecodeError::NoTelemetry);
    }
    Ok(RunFile {
        metadata,
        params,
        rows,
        truncated,
    })
}

/// The `stewart-run` metadata record, read from the data section (so a killed run without a
/// summary still has it).
fn read_metadata(bytes: &[u8]) -> Result<Option<BTreeMap<String, String>>, DecodeError> {
    let reader = mcap::read::LinearReader::new_with_options(
        bytes,
        mcap::read::Options::IgnoreEndMagic.into(),
    )
    .map_err(DecodeError::Mcap)?;
    for record in reader {
        match record {
            Ok(Record::Metadata(m)) if m.name == METADATA_NAME => return Ok(Some(m.metadata)),
            Ok(_) => {}
            Err(_) => break,
        }
    }
    Ok(None)
}

/// Field number → row column, from the telemetry schema (a `FileDescriptorSet`). Fields this
/// runner does not know are skipped; the time and pose fields must be there.
fn field_columns(schema: &[u8]) -> Result<HashMap<u32, usize>, DecodeError> {
    let set = FileDescriptorSet::decode(schema).map_err(DecodeError::SchemaNotDescriptorSet)?;
    let message = set
        .file
        .iter()
        .flat_map(|f| f.message_type.iter().map(move |m| (f.package(), m)))
        .find(|(package, m)| format!("{package}.{}", m.name()) == TELEMETRY_SCHEMA_NAME)
        .map(|(_, m)| m)
        .ok_or(DecodeError::SchemaWithoutMessage)?;
    let by_name: HashMap<String, usize> = SignalId::all()
        .map(|id| (telemetry_field_name(id), id.column()))
        .collect();
    let columns: HashMap<u32, usize> = message
        .field
        .iter()
        .filter_map(|f| Some((u32::try_from(f.number()).ok()?, *by_name.get(f.name())?)))
        .collect();
    let required = std::iter::once(SignalId::new(SignalGroup::Time, 0))
        .chain((0..6).map(|i| SignalId::new(SignalGroup::Pose, i)));
    for id in required {
        if !columns.values().any(|c| *c == id.column()) {
            return Err(DecodeError::SchemaWithoutField {
                field: telemetry_field_name(id),
            });
        }
    }
    Ok(columns)
}

/// Decodes one telemetry message (protobuf wire format) into a row.
fn decode_telemetry(
    mut data: &[u8],
    columns: &HashMap<u32, usize>,
) -> Result<SampleRow, prost::DecodeError> {
    let mut row = [f64::NAN; SIGNAL_COUNT];
    while !data.is_empty() {
        let (number, wire_type) = decode_key(&mut data)?;
        match columns.get(&number) {
            Some(&column) if wire_type == WireType::SixtyFourBit => {
                let mut value = 0.0;
                prost::encoding::double::merge(
                    wire_type,
                    &mut value,
                    &mut data,
                    DecodeContext::default(),
                )?;
                row[column] = value;
            }
            _ => skip_field(wire_type, number, &mut data, DecodeContext::default())?,
        }
    }
    Ok(row)
}

#[cfg(test)]
mod tests {
    use super::*;
    use stewart_record::telemetry::{encode_row, schema_descriptor_set};

    /// A device (here /dev/zero, which never ends) is refused from its kind, and a file past
    /// the limit from its size (sparse: nothing is written), before any byte is read.
    #[test]
    fn a_device_or_an_oversized_file_is_refused_unread() {
        let error = read_run_file(Path::new("/dev/zero")).unwrap_err();
        assert_eq!(
            error.to_string(),
            format!(
                "/dev/zero: error: cannot read the recording: not a regular file\n  help: {NOT_OURS_HELP}"
            )
        );
        let dir = std::env::temp_dir().join(format!("stewart-viz-run-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let huge = dir.join("huge.mcap");
        std::fs::File::create(&huge)
            .unwrap()
            .set_len(MAX_RECORDING_BYTES + 1)
            .unwrap();
        let error = read_run_file(&huge).unwrap_err().to_string();
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(error.contains("larger than 8192 MiB"), "{error}");
    }

    #[test]
    fn a_row_survives_encoding_and_decoding_by_field_name() {
        let row: SampleRow = std::array::from_fn(|i| i as f64 * 0.5 - 3.0);
        let mut bytes = Vec::new();
        encode_row(&row, &mut bytes);
        let columns = field_columns(&schema_descriptor_set()).unwrap();
        assert_eq!(columns.len(), SIGNAL_COUNT);
        assert_eq!(decode_telemetry(&bytes, &columns).unwrap(), row);
    }

    #[test]
    fn unknown_fields_are_skipped_and_missing_ones_are_nan() {
        // Field 1 (t) as a double, then an unknown varint field 500.
        let mut bytes = Vec::new();
        prost::encoding::double::encode(1, &2.5, &mut bytes);
        prost::encoding::uint32::encode(500, &7, &mut bytes);
        let columns = HashMap::from([(1, 0)]);
        let row = decode_telemetry(&bytes, &columns).unwrap();
        assert_eq!(row[0], 2.5);
        assert!(row[1].is_nan());
    }

    #[test]
    fn other_files_are_refused_with_the_reason() {
        assert!(matches!(decode_run(b"hello"), Err(DecodeError::NotMcap)));
        let mut cursor = std::io::Cursor::new(Vec::new());
        let mut writer = mcap::Writer::new(&mut cursor).unwrap();
        writer.finish().unwrap();
        drop(writer);
        let err = decode_run(cursor.get_ref()).unwrap_err();
        assert!(matches!(err, DecodeError::NoMetadata), "{err}");
    }

    #[test]
    fn a_refused_file_is_named_with_the_reason_and_what_to_do() {
        let help = "\n  help: give a recording written by `stewart-run` (runs/<scenario>.mcap); record one with `stewart-run scenarios/<x>.yaml`";
        let path = PathBuf::from("runs/x.mcap");
        let read = RunFileError::Read {
            path: path.clone(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "gone"),
        };
        assert_eq!(
            read.to_string(),
            format!("runs/x.mcap: error: cannot read the recording: gone{help}")
        );
        let no_metadata = RunFileError::Decode {
            path: path.clone(),
            source: DecodeError::NoMetadata,
        };
        assert_eq!(
            no_metadata.to_string(),
            format!(
                "runs/x.mcap: error: no `stewart-run` metadata record: not a stewart-run recording{help}"
            )
        );
        let no_field = RunFileError::Decode {
            path,
            source: DecodeError::SchemaWithoutField {
                field: "pose_x".to_string(),
            },
        };
        assert_eq!(
            no_field.to_string(),
            format!(
                "runs/x.mcap: error: the `stewart.Telemetry` schema has no `pose_x` field{help}"
            )
        );
        // A varint cut after its first byte.
        let source = decode_telemetry(&[0x80], &HashMap::new()).unwrap_err();
        let expected = format!("a `/telemetry` message at log time 7 ns does not decode: {source}");
        let bad_message = DecodeError::BadMessage {
            log_time_ns: 7,
            source,
        };
        assert_eq!(bad_message.to_string(), expected);
        assert_eq!(
            DecodeError::NotTelemetrySchema.to_string(),
            "`/telemetry` does not carry the protobuf `stewart.Telemetry` schema"
        );
        assert_eq!(
            DecodeError::NoTelemetry.to_string(),
            "no `/telemetry` messages"
        );
    }
}
