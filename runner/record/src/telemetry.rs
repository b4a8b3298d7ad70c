//! The `/telemetry` message: one protobuf message per controller sample whose fields are the
//! signals of [`stewart_scenario::signals`] in row order, every one a `double` (field number = column + 1,
//! name = signal name with `.` → `_`, e.g. `pose_z`, `leg_length_3`, `energy_electrical_in`).
//! Every field is always written (no proto3 default elision), so each message has the same size.

use foxglove::prost_types::{
    field_descriptor_proto::{Label, Type},
    DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet,
};
use prost::Message;
use stewart_scenario::signals::{telemetry_field_name, SampleRow, SignalId, SIGNAL_COUNT};

/// Fully qualified protobuf name of the telemetry message (the MCAP schema name).
pub const TELEMETRY_SCHEMA_NAME: &str = "stewart.Telemetry";

// Two-byte tags cover field numbers up to 2047.
const _: () = assert!(SIGNAL_COUNT < 2048);

/// Fields with a one-byte tag (field numbers 1..=15); the rest have two-byte tags.
const ONE_BYTE_TAG_FIELDS: usize = if SIGNAL_COUNT < 15 { SIGNAL_COUNT } else { 15 };

/// Bytes of one encoded telemetry message: per field a one- or two-byte tag and 8 bytes.
pub const fn encoded_len() -> usize {
    ONE_BYTE_TAG_FIELDS * 9 + (SIGNAL_COUNT - ONE_BYTE_TAG_FIELDS) * 10
}

/// The schema: a serialized `google.protobuf.FileDescriptorSet` describing `stewart.Telemetry`.
pub fn schema_descriptor_set() -> Vec<u8> {
    let field = SignalId::all()
        .enumerate()
        .map(|(i, id)| FieldDescriptorProto {
            name: Some(telemetry_field_name(id)),
            number: Some(i as i32 + 1),
            label: Some(Label::Optional as i32),
            r#type: Some(Type::Double as i32),
            json_name: Some(telemetry_field_name(id)),
            ..Default::default()
        })
        .collect();
    let file = FileDescriptorProto {
        name: Some("stewart/Telemetry.proto".to_string()),
        package: Some("stewart".to_string()),
        message_type: vec![DescriptorProto {
            name: Some("Telemetry".to_string()),
            field,
            ..Default::default()
        }],
        syntax: Some("proto3".to_string()),
        ..Default::default()
    };
    FileDescriptorSet { file: vec![file] }.encode_to_vec()
}

/// The whole message with all values zero: the tag bytes of every field, built at compile
/// time, so encoding a sample is one copy of this and one 8-byte store per field.
const TEMPLATE: [u8; encoded_len()] = {
    let mut bytes = [0u8; encoded_len()];
    let mut at = 0;
    let mut i = 0;
    while i < SIGNAL_COUNT {
        // Tag: field number << 3 | wire type 1 (64-bit), as a varint (1 or 2 bytes here).
        let tag = ((i as u32 + 1) << 3) | 1;
        if tag < 0x80 {
            bytes[at] = tag as u8;
            at += 1;
        } else {
            bytes[at] = (tag & 0x7f) as u8 | 0x80;
            bytes[at + 1] = (tag >> 7) as u8;
            at += 2;
        }
        at += 8;
        i += 1;
    }
    bytes
};

/// Appends one sample, encoded as `stewart.Telemetry`, to `out`.
pub fn encode_row(row: &SampleRow, out: &mut Vec<u8>) {
    let start = out.len();
    out.extend_from_slice(&TEMPLATE);
    // Fixed-size fields at fixed strides: no offset table, no bounds checks in the loops.
    let (short, long) = out[start..].split_at_mut(ONE_BYTE_TAG_FIELDS * 9);
    let (first, rest) = row.split_at(ONE_BYTE_TAG_FIELDS);
    for (field, value) in short.chunks_exact_mut(9).zip(first) {
        field[1..].copy_from_slice(&value.to_le_bytes());
    }
    for (field, value) in long.chunks_exact_mut(10).zip(rest) {
        field[2..].copy_from_slice(&value.to_le_bytes());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encoding_matches_prost_for_a_double_field_message() {
        // An independent check: prost encodes `double` field n as tag (n<<3|1) + 8 LE bytes.
        #[derive(Clone, PartialEq, prost::Message)]
        struct FirstTwo {
            #[prost(double, tag = "1")]
            t: f64,
            #[prost(double, tag = "2")]
            x: f64,
        }
        let mut row = [0.0; SIGNAL_COUNT];
        row[0] = 1.25;
        row[1] = -3.5;
        let mut out = Vec::new();
        encode_row(&row, &mut out);
        assert_eq!(out.len(), encoded_len());
        let expected = FirstTwo { t: 1.25, x: -3.5 }.encode_to_vec();
        assert_eq!(&out[..expected.len()], &expected[..]);
        let decoded = FirstTwo::decode(&out[..expected.len()]).unwrap();
        assert_eq!(decoded.x, -3.5);
    }

    /// Every field against a plain tag-by-tag encoder written from the protobuf spec.
    #[test]
    fn template_encoding_equals_field_by_field_encoding() {
        let row: SampleRow = std::array::from_fn(|i| (i as f64 - 40.0) * 0.37 + 1e-9 * i as f64);
        let mut expected = Vec::new();
        for (i, value) in row.iter().enumerate() {
            prost::encoding::double::encode(i as u32 + 1, value, &mut expected);
        }
        let mut out = vec![0xAA];
        encode_row(&row, &mut out);
        assert_eq!(out[0], 0xAA, "appends, keeps what was there");
        assert_eq!(&out[1..], &expected[..]);
    }

    #[test]
    fn descriptor_names_every_signal() {
        let set = FileDescriptorSet::decode(&schema_descriptor_set()[..]).unwrap();
        let fields = &set.file[0].message_type[0].field;
        assert_eq!(fields.len(), SIGNAL_COUNT);
        assert_eq!(fields[3].name(), "pose_z");
        assert!(fields.iter().any(|f| f.name() == "energy_electrical_in"));
    }
}
