//! The `/faults` channel: one `stewart.FaultEvent` (protobuf: `t_s` double 1, `kind` string 2,
//! `detail` string 3, `value` double 4) per injected fault, at its simulation time. The channel
//! exists only in recordings of runs where a fault fired.

use super::Recorder;
use foxglove::prost_types::{
    field_descriptor_proto::{Label, Type},
    DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet,
};
use prost::Message;
use stewart_exec::fault::FaultEvent;

pub const FAULTS_TOPIC: &str = "/faults";
pub const FAULT_SCHEMA_NAME: &str = "stewart.FaultEvent";

/// The wire form of a [`FaultEvent`].
#[derive(Clone, PartialEq, prost::Message)]
pub struct FaultEventMessage {
    #[prost(double, tag = "1")]
    pub t_s: f64,
    #[prost(string, tag = "2")]
    pub kind: String,
    #[prost(string, tag = "3")]
    pub detail: String,
    #[prost(double, tag = "4")]
    pub value: f64,
}

fn schema_descriptor_set() -> Vec<u8> {
    let field = |name: &str, number: i32, r#type: Type| FieldDescriptorProto {
        name: Some(name.to_string()),
        number: Some(number),
        label: Some(Label::Optional as i32),
        r#type: Some(r#type as i32),
        json_name: Some(name.to_string()),
        ..Default::default()
    };
    let file = FileDescriptorProto {
        name: Some("stewart/FaultEvent.proto".to_string()),
        package: Some("stewart".to_string()),
        message_type: vec![DescriptorProto {
            name: Some("FaultEvent".to_string()),
            field: vec![
                field("t_s", 1, Type::Double),
                field("kind", 2, Type::String),
                field("detail", 3, Type::String),
                field("value", 4, Type::Double),
            ],
            ..Default::default()
        }],
        syntax: Some("proto3".to_string()),
        ..Default::default()
    };
    FileDescriptorSet { file: vec![file] }.encode_to_vec()
}

impl Recorder {
    /// Records one injected fault on `/faults`.
    pub fn record_fault(&mut self, event: &FaultEvent) -> std::io::Result<()> {
        let channel = match self.faults_channel {
            Some(channel) => channel,
            None => {
                let schema =
                    self.writer
                        .add_schema(FAULT_SCHEMA_NAME, "protobuf", &schema_descriptor_set());
                let channel = self.writer.add_channel(schema, FAULTS_TOPIC, "protobuf");
                self.faults_channel = Some(channel);
                channel
            }
        };
        let message = FaultEventMessage {
            t_s: event.t_s,
            kind: event.kind.to_string(),
            detail: event.detail.clone(),
            value: event.value,
        };
        let t_ns = (event.t_s * 1e9).round() as u64;
        self.sequence += 1;
        self.writer
            .write_message(channel, self.sequence, t_ns, |out| {
                message.encode(out).expect("a Vec grows as needed")
            })
    }
}
