//! The ROS 2 messages of a recording, CDR-encoded (little endian, the `00 01 00 00`
//! encapsulation header; OMG XTypes §7.4.3: every primitive aligned to its size from the end of
//! that header, strings as a u32 length counting the NUL, the bytes, the NUL, sequences as a u32
//! count then the elements): `std_msgs/msg/String` (the URDF on `/robot_description`) and
//! `sensor_msgs/msg/JointState` (the plots). MCAP schemas: encoding `ros2msg`, data the message
//! definition with its dependencies, as ROS 2 bags store it.

/// Schema name and definition of `std_msgs/msg/String`.
pub const STRING_SCHEMA_NAME: &str = "std_msgs/msg/String";
pub const STRING_DEFINITION: &str = "string data\n";

/// Schema name and definition (with `std_msgs/Header` and `builtin_interfaces/Time`) of
/// `sensor_msgs/msg/JointState`.
pub const JOINT_STATE_SCHEMA_NAME: &str = "sensor_msgs/msg/JointState";
pub const JOINT_STATE_DEFINITION: &str = "std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n\n================================================================================\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\n================================================================================\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";

/// The schema encoding of these schemas and the message encoding of their channels.
pub const SCHEMA_ENCODING: &str = "ros2msg";
pub const MESSAGE_ENCODING: &str = "cdr";

/// CDR little endian, no options.
const ENCAPSULATION: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Appends CDR to a buffer; alignment counts from the end of the encapsulation header.
struct Cdr<'a> {
    out: &'a mut Vec<u8>,
    origin: usize,
}

impl<'a> Cdr<'a> {
    fn new(out: &'a mut Vec<u8>) -> Self {
        out.extend_from_slice(&ENCAPSULATION);
        let origin = out.len();
        Cdr { out, origin }
    }

    fn align(&mut self, size: usize) {
        while !(self.out.len() - self.origin).is_multiple_of(size) {
            self.out.push(0);
        }
    }

    fn u32(&mut self, v: u32) {
        self.align(4);
        self.out.extend_from_slice(&v.to_le_bytes());
    }

    fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.out.extend_from_slice(s.as_bytes());
        self.out.push(0);
    }

    fn f64s(&mut self, values: &[f64]) {
        self.u32(values.len() as u32);
        // Each element is aligned: the first one pads, none when there is none.
        if !values.is_empty() {
            self.align(8);
        }
        for v in values {
            self.out.extend_from_slice(&v.to_le_bytes());
        }
    }
}

/// Appends a `std_msgs/msg/String` holding `data`.
pub fn encode_string(data: &str, out: &mut Vec<u8>) {
    Cdr::new(out).string(data);
}

/// Appends a `sensor_msgs/msg/JointState` stamped `t_ns` with an empty `frame_id`.
pub fn encode_joint_state(
    t_ns: u64,
    names: &[String],
    position: &[f64],
    velocity: &[f64],
    effort: &[f64],
    out: &mut Vec<u8>,
) {
    let mut cdr = Cdr::new(out);
    // builtin_interfaces/Time: int32 sec, uint32 nanosec.
    cdr.u32((t_ns / 1_000_000_000) as u32);
    cdr.u32((t_ns % 1_000_000_000) as u32);
    cdr.string("");
    cdr.u32(names.len() as u32);
    for name in names {
        cdr.string(name);
    }
    cdr.f64s(position);
    cdr.f64s(velocity);
    cdr.f64s(effort);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_string_is_the_header_the_length_with_the_nul_the_bytes_and_the_nul() {
        let mut out = Vec::new();
        encode_string("<robot/>", &mut out);
        let mut expected = vec![0, 1, 0, 0, 9, 0, 0, 0];
        expected.extend_from_slice(b"<robot/>\0");
        assert_eq!(out, expected);
    }

    /// Byte for byte against a message laid out by hand from the CDR rules.
    #[test]
    fn a_joint_state_is_laid_out_with_cdr_alignment() {
        let mut out = Vec::new();
        encode_joint_state(
            2_000_000_005,
            &["ab".to_string()],
            &[1.5],
            &[],
            &[-2.0],
            &mut out,
        );
        let mut expected = vec![0, 1, 0, 0];
        expected.extend_from_slice(&2u32.to_le_bytes()); // sec        @0
        expected.extend_from_slice(&5u32.to_le_bytes()); // nanosec    @4
        expected.extend_from_slice(&[1, 0, 0, 0, 0]); // frame_id ""   @8
        expected.extend_from_slice(&[0, 0, 0]); // pad to 16
        expected.extend_from_slice(&1u32.to_le_bytes()); // 1 name     @16
        expected.extend_from_slice(&[3, 0, 0, 0, b'a', b'b', 0]); // @20
        expected.push(0); // pad to 28
        expected.extend_from_slice(&1u32.to_le_bytes()); // position count @28
        expected.extend_from_slice(&1.5f64.to_le_bytes()); // @32, aligned
        expected.extend_from_slice(&0u32.to_le_bytes()); // velocity count @40
        expected.extend_from_slice(&1u32.to_le_bytes()); // effort count @44
        expected.extend_from_slice(&(-2.0f64).to_le_bytes()); // @48
        assert_eq!(out, expected);
    }
}
