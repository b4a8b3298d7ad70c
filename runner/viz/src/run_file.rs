//! Reads a run recording back (ARCHITECTURE.md, "MCAP channels"): checks that an MCAP file is one of ours (the
//! `stewart-run` metadata record and the `stewart.Telemetry` schema), and decodes every
//! `/telemetry` message into a [`SampleRow`] by field name, so a recording made by an older or
//! newer runner with other columns still replays what both know.

use foxglove::prost_types::FileDescriptorSet;
use mcap::records::Record;
use prost::encoding::{decode_key, skip_field, DecodeContext, WireType};
use prost::Message;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;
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

/// Opens and decodes `path`. The error names the file and says what to do.
pub fn read_run_file(path: &Path) -> Result<RunFile, String> {
    let bytes = std::fs::read(path).map_err(|e| {
        format!(
            "{}: error: cannot read the recording: {e}\n  help: {NOT_OURS_HELP}",
            path.display()
        )
    })?;
    decode_run(&bytes).map_err(|message| {
        format!(
            "{}: error: {message}\n  help: {NOT_OURS_HELP}",
            path.display()
        )
    })
}

/// Decodes an in-memory recording.
pub fn decode_run(bytes: &[u8]) -> Result<RunFile, String> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err("not an MCAP file (it does not start with the MCAP magic bytes)".to_string());
    }
    let metadata = read_metadata(bytes)?.ok_or_else(|| {
        format!("no `{METADATA_NAME}` metadata record: not a stewart-run recording")
    })?;
    let params_json = metadata
        .get("params_json")
        .ok_or("the metadata record has no `params_json`")?;
    let params: Params = serde_json::from_str(params_json)
        .map_err(|e| format!("the metadata `params_json` is not a parameter set: {e}"))?;

    let mut columns: Option<HashMap<u32, usize>> = None;
    let mut rows = Vec::new();
    let mut truncated = None;
    let stream =
        mcap::MessageStream::new_with_options(bytes, mcap::read::Options::IgnoreEndMagic.into())
            .map_err(|e| format!("cannot read MCAP: {e}"))?;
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
                .ok_or_else(|| {
                    format!("`{TELEMETRY_TOPIC}` does not carry the protobuf `{TELEMETRY_SCHEMA_NAME}` schema")
                })?;
            columns = Some(field_columns(&schema.data)?);
        }
        let columns = columns.as_ref().expect("set above");
        let row = decode_telemetry(&message.data, columns).map_err(|e| {
            format!(
                "a `{TELEMETRY_TOPIC}` message at log time {} ns does not decode: {e}",
                message.log_time
            )
        })?;
        rows.push(row);
    }
    if columns.is_none() {
        return Err(format!("no `{TELEMETRY_TOPIC}` messages"));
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
fn read_metadata(bytes: &[u8]) -> Result<Option<BTreeMap<String, String>>, String> {
    let reader = mcap::read::LinearReader::new_with_options(
        bytes,
        mcap::read::Options::IgnoreEndMagic.into(),
    )
    .map_err(|e| format!("cannot read MCAP: {e}"))?;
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
fn field_columns(schema: &[u8]) -> Result<HashMap<u32, usize>, String> {
    let set = FileDescriptorSet::decode(schema).map_err(|e| {
        format!("the `{TELEMETRY_SCHEMA_NAME}` schema is not a FileDescriptorSet: {e}")
    })?;
    let message = set
        .file
        .iter()
        .flat_map(|f| f.message_type.iter().map(move |m| (f.package(), m)))
        .find(|(package, m)| format!("{package}.{}", m.name()) == TELEMETRY_SCHEMA_NAME)
        .map(|(_, m)| m)
        .ok_or_else(|| format!("the schema does not define `{TELEMETRY_SCHEMA_NAME}`"))?;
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
            return Err(format!(
                "the `{TELEMETRY_SCHEMA_NAME}` schema has no `{}` field",
                telemetry_field_name(id)
            ));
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
        assert!(decode_run(b"hello")
            .unwrap_err()
            .contains("not an MCAP file"));
        let mut cursor = std::io::Cursor::new(Vec::new());
        let mut writer = mcap::Writer::new(&mut cursor).unwrap();
        writer.finish().unwrap();
        drop(writer);
        let err = decode_run(cursor.get_ref()).unwrap_err();
        assert!(err.contains("metadata record"), "{err}");
    }
}
