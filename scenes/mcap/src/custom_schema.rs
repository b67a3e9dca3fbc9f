//! The run's own messages (an agent's tick, a robot's wheels) as protobuf with their
//! descriptor, so that Foxglove plots their fields and Rerun reflects them: one field
//! table per message gives both the schema and the encoding order.

use prost::Message as _;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet};

/// What one field holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A `double`.
    Number,
    /// A `uint64`.
    Count,
    /// A `string`.
    Text,
    /// A `bool`.
    Flag,
    /// `repeated double` (packed).
    Numbers,
}

/// A message type of the `omnitwin` protobuf package: the run's own (static) or a
/// controller's, whose fields come from its log's header.
#[derive(Debug)]
pub struct CustomSchema<'f> {
    /// Message name (`AgentRecord`), in package `omnitwin`.
    pub name: &'f str,
    /// Fields in tag order (tag = position + 1), each with its unit in the name's doc.
    pub fields: &'f [(&'f str, Kind)],
}

impl<'f> CustomSchema<'f> {
    /// `omnitwin.<name>`, the MCAP schema name.
    pub fn full_name(&self) -> String {
        format!("omnitwin.{}", self.name)
    }

    /// The `FileDescriptorSet` that MCAP's protobuf schema encoding asks for.
    pub fn descriptor_set(&self) -> Vec<u8> {
        let field = |(i, (name, kind)): (usize, &(&str, Kind))| FieldDescriptorProto {
            name: Some(name.to_string()),
            number: Some(i as i32 + 1),
            label: Some(if *kind == Kind::Numbers {
                Label::Repeated
            } else {
                Label::Optional
            } as i32),
            r#type: Some(match kind {
                Kind::Number | Kind::Numbers => Type::Double,
                Kind::Count => Type::Uint64,
                Kind::Text => Type::String,
                Kind::Flag => Type::Bool,
            } as i32),
            json_name: Some(name.to_string()),
            ..Default::default()
        };
        let file = FileDescriptorProto {
            name: Some(format!("omnitwin/{}.proto", self.name)),
            package: Some("omnitwin".into()),
            message_type: vec![DescriptorProto {
                name: Some(self.name.to_string()),
                field: self.fields.iter().enumerate().map(field).collect(),
                ..Default::default()
            }],
            syntax: Some("proto3".into()),
            ..Default::default()
        };
        FileDescriptorSet { file: vec![file] }.encode_to_vec()
    }

    /// An encoder of one message, fields given in table order.
    pub fn message(&self) -> CustomMessage<'_> {
        CustomMessage {
            schema: self,
            next: 0,
            buf: Vec::with_capacity(256),
        }
    }
}

/// One message being encoded; each call writes the next field of the table.
#[derive(Debug)]
pub struct CustomMessage<'s> {
    schema: &'s CustomSchema<'s>,
    next: usize,
    buf: Vec<u8>,
}

impl CustomMessage<'_> {
    fn tag(&mut self, kind: Kind) -> u32 {
        let (name, want) = self.schema.fields[self.next];
        assert_eq!(want, kind, "field `{name}` of {} written as {kind:?}", self.schema.name);
        self.next += 1;
        self.next as u32
    }

    /// The next field, a number.
    pub fn number(mut self, v: f64) -> Self {
        let tag = self.tag(Kind::Number);
        prost::encoding::double::encode(tag, &v, &mut self.buf);
        self
    }

    /// The next field, a whole number.
    pub fn count(mut self, v: u64) -> Self {
        let tag = self.tag(Kind::Count);
        prost::encoding::uint64::encode(tag, &v, &mut self.buf);
        self
    }

    /// The next field, text.
    pub fn text(mut self, v: &str) -> Self {
        let tag = self.tag(Kind::Text);
        prost::encoding::string::encode(tag, &v.to_string(), &mut self.buf);
        self
    }

    /// The next field, a flag.
    pub fn flag(mut self, v: bool) -> Self {
        let tag = self.tag(Kind::Flag);
        prost::encoding::bool::encode(tag, &v, &mut self.buf);
        self
    }

    /// The next field, a list of numbers.
    pub fn numbers(mut self, v: &[f64]) -> Self {
        let tag = self.tag(Kind::Numbers);
        prost::encoding::double::encode_packed(tag, v, &mut self.buf);
        self
    }

    /// The encoded message; every field of the table must have been written.
    pub fn finish(self) -> Vec<u8> {
        assert_eq!(
            self.next,
            self.schema.fields.len(),
            "{} left fields unwritten",
            self.schema.name
        );
        self.buf
    }
}

/// One controller tick of one robot: what it received and computed (`agents.csv`'s row).
pub static AGENT_RECORD: CustomSchema<'static> = CustomSchema {
    name: "AgentRecord",
    fields: &[
        ("robot", Kind::Count),
        ("mission_state", Kind::Text),
        ("formation", Kind::Count),
        ("camera_pose", Kind::Flag),
        ("camera_x", Kind::Number),
        ("camera_y", Kind::Number),
        ("camera_psi", Kind::Number),
        ("camera_exposed", Kind::Number),
        ("est_x", Kind::Number),
        ("est_y", Kind::Number),
        ("est_psi", Kind::Number),
        ("neighbours", Kind::Count),
        ("mission_vx", Kind::Number),
        ("mission_vy", Kind::Number),
        ("lowest_vx", Kind::Number),
        ("lowest_vy", Kind::Number),
        ("obstacle_active", Kind::Count),
        ("collision_with", Kind::Count),
        ("group_obstacle_active", Kind::Flag),
        ("vx", Kind::Number),
        ("vy", Kind::Number),
        ("r", Kind::Number),
        ("wheel_speeds", Kind::Numbers),
        ("servo_commands", Kind::Numbers),
    ],
};

/// One robot's three wheels at one log period (`wheels.csv`'s rows of that time).
pub static WHEEL_STATE: CustomSchema<'static> = CustomSchema {
    name: "WheelState",
    fields: &[
        ("robot", Kind::Count),
        ("command", Kind::Numbers),
        ("shaft_speed", Kind::Numbers),
        ("slip", Kind::Numbers),
        ("drive_force", Kind::Numbers),
        ("normal_load", Kind::Numbers),
        ("current", Kind::Numbers),
        ("voltage", Kind::Numbers),
    ],
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_descriptor_names_every_field_with_its_tag_and_type() {
        let set = FileDescriptorSet::decode(AGENT_RECORD.descriptor_set().as_slice()).unwrap();
        let message = &set.file[0].message_type[0];
        assert_eq!(set.file[0].package(), "omnitwin");
        assert_eq!(message.name(), "AgentRecord");
        assert_eq!(message.field.len(), AGENT_RECORD.fields.len());
        let servo = message.field.last().unwrap();
        assert_eq!((servo.name(), servo.number()), ("servo_commands", 24));
        assert_eq!(servo.label(), Label::Repeated);
        assert_eq!(servo.r#type(), Type::Double);
        assert_eq!(message.field[1].r#type(), Type::String);
    }

    #[test]
    fn a_message_decodes_with_prost_by_the_same_tags() {
        #[derive(Clone, PartialEq, prost::Message)]
        struct Wheels {
            #[prost(uint64, tag = "1")]
            robot: u64,
            #[prost(double, repeated, tag = "2")]
            command: Vec<f64>,
            #[prost(double, repeated, tag = "8")]
            voltage: Vec<f64>,
        }
        let mut m = WHEEL_STATE.message().count(3).numbers(&[1.0, -2.5, 0.25]);
        for _ in 0..5 {
            m = m.numbers(&[0.0; 3]);
        }
        let bytes = m.numbers(&[12.0, 11.5, 12.5]).finish();
        let got = Wheels::decode(bytes.as_slice()).unwrap();
        assert_eq!(got.robot, 3);
        assert_eq!(got.command, [1.0, -2.5, 0.25]);
        assert_eq!(got.voltage, [12.0, 11.5, 12.5]);
    }
}
