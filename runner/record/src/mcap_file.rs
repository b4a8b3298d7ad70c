//! The MCAP writer of a run recording: the records of the MCAP spec (mcap.dev/spec), laid out as
//! the `mcap` crate lays them out with the options the recorder uses (uncompressed chunks with
//! message indexes, no chunk or data-section CRCs, a summary with schemas, channels, statistics,
//! chunk and metadata indexes and summary offsets, and its CRC). Messages are encoded straight
//! into the open chunk's buffer, and each chunk reaches the file in one `write`, whole (its
//! header, its records and its message indexes), only once it is complete: a run stopped by a second
//! signal leaves complete chunks only (the write is guarded by `interrupt::whole_write`), and so
//! does a `kill -9` unless it lands during that one `write`. Each chunk costs one system call and no copy besides the kernel's.

use std::collections::BTreeMap;
use std::io::{self, Write};

/// The 8 bytes that open and close an MCAP file.
const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const MESSAGE_INDEX: u8 = 0x07;
    pub const CHUNK_INDEX: u8 = 0x08;
    pub const STATISTICS: u8 = 0x0B;
    pub const METADATA: u8 = 0x0C;
    pub const METADATA_INDEX: u8 = 0x0D;
    pub const SUMMARY_OFFSET: u8 = 0x0E;
    pub const DATA_END: u8 = 0x0F;
}

/// Opcode and length prefix of every record.
const RECORD_PREFIX_BYTES: usize = 9;
/// A chunk record up to its records: prefix, start and end time, uncompressed size, CRC, the
/// empty compression string, records length.
const CHUNK_HEADER_BYTES: usize = RECORD_PREFIX_BYTES + 8 + 8 + 8 + 4 + 4 + 8;
/// A message record up to its data: prefix, channel id, sequence, log and publish time.
const MESSAGE_HEADER_BYTES: usize = RECORD_PREFIX_BYTES + 2 + 4 + 8 + 8;

/// Appending the MCAP primitive types (little-endian integers, length-prefixed strings and
/// maps) to a byte buffer.
trait Put {
    fn u8(&mut self, v: u8);
    fn u16(&mut self, v: u16);
    fn u32(&mut self, v: u32);
    fn u64(&mut self, v: u64);
    fn string(&mut self, s: &str);
    /// Opens a record: opcode and a length to patch with [`Put::close_record`]; returns where.
    fn open_record(&mut self, opcode: u8) -> usize;
    fn close_record(&mut self, start: usize);
}

impl Put for Vec<u8> {
    fn u8(&mut self, v: u8) {
        self.push(v);
    }
    fn u16(&mut self, v: u16) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn string(&mut self, s: &str) {
        self.u32(s.len() as u32);
        self.extend_from_slice(s.as_bytes());
    }
    fn open_record(&mut self, opcode: u8) -> usize {
        let start = self.len();
        self.u8(opcode);
        self.u64(0);
        start
    }
    fn close_record(&mut self, start: usize) {
        let length = (self.len() - start - RECORD_PREFIX_BYTES) as u64;
        self[start + 1..start + RECORD_PREFIX_BYTES].copy_from_slice(&length.to_le_bytes());
    }
}

/// A `map<string, string>`: its byte length, then key and value of each entry in key order.
fn put_string_map(out: &mut Vec<u8>, map: &BTreeMap<String, String>) {
    let at = out.len();
    out.u32(0);
    for (key, value) in map {
        out.string(key);
        out.string(value);
    }
    let length = (out.len() - at - 4) as u32;
    out[at..at + 4].copy_from_slice(&length.to_le_bytes());
}

/// A `map<uint16, uint64>` in key order.
fn put_id_map(out: &mut Vec<u8>, entries: impl ExactSizeIterator<Item = (u16, u64)>) {
    out.u32((entries.len() * 10) as u32);
    for (id, value) in entries {
        out.u16(id);
        out.u64(value);
    }
}

/// A channel as the summary repeats it.
struct ChannelEntry {
    schema_id: u16,
    topic: String,
    message_encoding: String,
    /// Messages written on it.
    message_count: u64,
    /// `(log_time, offset in the chunk's records)` of its messages in the open chunk.
    index: Vec<(u64, u64)>,
}

/// A written chunk, as the summary's chunk index describes it.
struct ChunkIndexEntry {
    time_bounds_ns: (u64, u64),
    start_offset: u64,
    length: u64,
    /// `(channel id, file offset of its message index)`, in channel order.
    message_index_offsets: Vec<(u16, u64)>,
    message_index_length: u64,
    records_length: u64,
}

/// Writes one MCAP file to `out` (see the module doc).
pub struct McapFile<W: Write> {
    out: W,
    /// Bytes written to `out`: the file offset of the next record outside a chunk.
    position: u64,
    /// The open chunk: room for its header, then its records; empty when no chunk is open.
    chunk: Vec<u8>,
    /// Log-time bounds of the open chunk's messages.
    chunk_bounds_ns: Option<(u64, u64)>,
    /// A chunk is closed before the next message once its records exceed this, bytes.
    chunk_target_bytes: usize,
    /// `(name, encoding, data)` of schema `i + 1`.
    schemas: Vec<(String, String, Vec<u8>)>,
    /// Channel `i + 1`.
    channels: Vec<ChannelEntry>,
    chunk_indexes: Vec<ChunkIndexEntry>,
    /// `(offset, length, name)` of each metadata record.
    metadata_indexes: Vec<(u64, u64, String)>,
    message_bounds_ns: Option<(u64, u64)>,
}

fn widen(bounds: Option<(u64, u64)>, t_ns: u64) -> Option<(u64, u64)> {
    Some(bounds.map_or((t_ns, t_ns), |(start, end)| {
        (start.min(t_ns), end.max(t_ns))
    }))
}

impl<W: Write> McapFile<W> {
    /// Writes the magic and the header record (`profile`, `library`).
    pub fn create(
        mut out: W,
        profile: &str,
        library: &str,
        chunk_target_bytes: usize,
    ) -> io::Result<Self> {
        let mut bytes = MAGIC.to_vec();
        let header = bytes.open_record(op::HEADER);
        bytes.string(profile);
        bytes.string(library);
        bytes.close_record(header);
        out.write_all(&bytes)?;
        Ok(McapFile {
            out,
            position: bytes.len() as u64,
            chunk: Vec::with_capacity(chunk_target_bytes + 64 * 1024),
            chunk_bounds_ns: None,
            chunk_target_bytes,
            schemas: Vec::new(),
            channels: Vec::new(),
            chunk_indexes: Vec::new(),
            metadata_indexes: Vec::new(),
            message_bounds_ns: None,
        })
    }

    /// Closes the open chunk, if any, and writes a metadata record outside the chunks.
    pub fn write_metadata(
        &mut self,
        name: &str,
        metadata: &BTreeMap<String, String>,
    ) -> io::Result<()> {
        self.finish_chunk()?;
        let mut bytes = Vec::new();
        let record = bytes.open_record(op::METADATA);
        bytes.string(name);
        put_string_map(&mut bytes, metadata);
        bytes.close_record(record);
        self.out.write_all(&bytes)?;
        self.metadata_indexes
            .push((self.position, bytes.len() as u64, name.to_string()));
        self.position += bytes.len() as u64;
        Ok(())
    }

    /// The open chunk's buffer, with room for the chunk header when it was closed.
    fn open_chunk(&mut self) -> &mut Vec<u8> {
        if self.chunk.is_empty() {
            self.chunk.resize(CHUNK_HEADER_BYTES, 0);
        }
        &mut self.chunk
    }

    /// Adds a schema (into the open chunk) and returns its id (1, 2, ...).
    pub fn add_schema(&mut self, name: &str, encoding: &str, data: &[u8]) -> u16 {
        let id = self.schemas.len() as u16 + 1;
        let chunk = self.open_chunk();
        let record = chunk.open_record(op::SCHEMA);
        chunk.u16(id);
        chunk.string(name);
        chunk.string(encoding);
        chunk.u32(data.len() as u32);
        chunk.extend_from_slice(data);
        chunk.close_record(record);
        self.schemas
            .push((name.to_string(), encoding.to_string(), data.to_vec()));
        id
    }

    /// Adds a channel without metadata (into the open chunk) and returns its id (1, 2, ...).
    pub fn add_channel(&mut self, schema_id: u16, topic: &str, message_encoding: &str) -> u16 {
        let id = self.channels.len() as u16 + 1;
        let chunk = self.open_chunk();
        let record = chunk.open_record(op::CHANNEL);
        chunk.u16(id);
        chunk.u16(schema_id);
        chunk.string(topic);
        chunk.string(message_encoding);
        put_string_map(chunk, &BTreeMap::new());
        chunk.close_record(record);
        self.channels.push(ChannelEntry {
            schema_id,
            topic: topic.to_string(),
            message_encoding: message_encoding.to_string(),
            message_count: 0,
            index: Vec::new(),
        });
        id
    }

    /// Writes one message on `channel_id` whose data `encode` appends to the buffer it is
    /// given, publish time = log time. Closes the open chunk first if it is full.
    ///
    /// # Panics
    /// If `channel_id` was not returned by [`McapFile::add_channel`] (a bug, not input).
    pub fn write_message(
        &mut self,
        channel_id: u16,
        sequence: u32,
        log_time_ns: u64,
        encode: impl FnOnce(&mut Vec<u8>),
    ) -> io::Result<()> {
        if self.chunk.len() > CHUNK_HEADER_BYTES + self.chunk_target_bytes {
            self.finish_chunk()?;
        }
        let chunk = self.open_chunk();
        let start = chunk.len();
        let mut header = [0u8; MESSAGE_HEADER_BYTES];
        header[0] = op::MESSAGE;
        header[9..11].copy_from_slice(&channel_id.to_le_bytes());
        header[11..15].copy_from_slice(&sequence.to_le_bytes());
        header[15..23].copy_from_slice(&log_time_ns.to_le_bytes());
        header[23..31].copy_from_slice(&log_time_ns.to_le_bytes());
        chunk.extend_from_slice(&header);
        encode(chunk);
        chunk.close_record(start);
        let channel = &mut self.channels[usize::from(channel_id) - 1];
        channel.message_count += 1;
        channel
            .index
            .push((log_time_ns, (start - CHUNK_HEADER_BYTES) as u64));
        self.chunk_bounds_ns = widen(self.chunk_bounds_ns, log_time_ns);
        self.message_bounds_ns = widen(self.message_bounds_ns, log_time_ns);
        Ok(())
    }

    /// Writes the open chunk, if any, with its header and message indexes in one `write`.
    fn finish_chunk(&mut self) -> io::Result<()> {
        if self.chunk.is_empty() {
            return Ok(());
        }
        let chunk = &mut self.chunk;
        let records_length = (chunk.len() - CHUNK_HEADER_BYTES) as u64;
        let bounds = self.chunk_bounds_ns.take().unwrap_or((0, 0));
        let mut header = Vec::with_capacity(CHUNK_HEADER_BYTES);
        header.u8(op::CHUNK);
        header.u64((chunk.len() - RECORD_PREFIX_BYTES) as u64);
        header.u64(bounds.0);
        header.u64(bounds.1);
        header.u64(records_length); // uncompressed size
        header.u32(0); // uncompressed CRC: 0 = not computed
        header.string(""); // no compression
        header.u64(records_length);
        chunk[..CHUNK_HEADER_BYTES].copy_from_slice(&header);
        let chunk_length = chunk.len() as u64;
        let mut message_index_offsets = Vec::new();
        for (i, channel) in self.channels.iter_mut().enumerate() {
            if channel.index.is_empty() {
                continue;
            }
            let id = i as u16 + 1;
            message_index_offsets.push((id, self.position + chunk.len() as u64));
            let record = chunk.open_record(op::MESSAGE_INDEX);
            chunk.u16(id);
            chunk.u32((channel.index.len() * 16) as u32);
            for &(log_time_ns, offset) in &channel.index {
                chunk.u64(log_time_ns);
                chunk.u64(offset);
            }
            chunk.close_record(record);
            channel.index.clear();
        }
        stewart_exec::interrupt::whole_write(|| self.out.write_all(chunk))?;
        self.chunk_indexes.push(ChunkIndexEntry {
            time_bounds_ns: bounds,
            start_offset: self.position,
            length: chunk_length,
            message_index_offsets,
            message_index_length: chunk.len() as u64 - chunk_length,
            records_length,
        });
        self.position += chunk.len() as u64;
        chunk.clear();
        Ok(())
    }

    /// Closes the open chunk and writes the data end, the summary section and the footer.
    pub fn finish(mut self) -> io::Result<W> {
        self.finish_chunk()?;
        let mut bytes = Vec::new();
        let data_end = bytes.open_record(op::DATA_END);
        bytes.u32(0); // data section CRC: 0 = not computed
        bytes.close_record(data_end);
        let summary_start = self.position + bytes.len() as u64;
        let summary_at = bytes.len();
        let mut groups: Vec<(u8, u64, u64)> = Vec::new();
        let mut group = |opcode: u8, bytes: &mut Vec<u8>, write: &dyn Fn(&mut Vec<u8>)| {
            let start = bytes.len();
            write(bytes);
            let offset = self.position + start as u64;
            groups.push((opcode, offset, (bytes.len() - start) as u64));
        };
        if !self.schemas.is_empty() {
            group(op::SCHEMA, &mut bytes, &|bytes| {
                for (i, (name, encoding, data)) in self.schemas.iter().enumerate() {
                    let record = bytes.open_record(op::SCHEMA);
                    bytes.u16(i as u16 + 1);
                    bytes.string(name);
                    bytes.string(encoding);
                    bytes.u32(data.len() as u32);
                    bytes.extend_from_slice(data);
                    bytes.close_record(record);
                }
            });
        }
        if !self.channels.is_empty() {
            group(op::CHANNEL, &mut bytes, &|bytes| {
                for (i, channel) in self.channels.iter().enumerate() {
                    let record = bytes.open_record(op::CHANNEL);
                    bytes.u16(i as u16 + 1);
                    bytes.u16(channel.schema_id);
                    bytes.string(&channel.topic);
                    bytes.string(&channel.message_encoding);
                    put_string_map(bytes, &BTreeMap::new());
                    bytes.close_record(record);
                }
            });
        }
        group(op::STATISTICS, &mut bytes, &|bytes| {
            let counts: Vec<(u16, u64)> = (self.channels.iter().enumerate())
                .filter(|(_, c)| c.message_count > 0)
                .map(|(i, c)| (i as u16 + 1, c.message_count))
                .collect();
            let bounds = self.message_bounds_ns.unwrap_or((0, 0));
            let record = bytes.open_record(op::STATISTICS);
            bytes.u64(counts.iter().map(|(_, n)| n).sum());
            bytes.u16(self.schemas.len() as u16);
            bytes.u32(self.channels.len() as u32);
            bytes.u32(0); // attachments
            bytes.u32(self.metadata_indexes.len() as u32);
            bytes.u32(self.chunk_indexes.len() as u32);
            bytes.u64(bounds.0);
            bytes.u64(bounds.1);
            put_id_map(bytes, counts.into_iter());
            bytes.close_record(record);
        });
        if !self.chunk_indexes.is_empty() {
            group(op::CHUNK_INDEX, &mut bytes, &|bytes| {
                for chunk in &self.chunk_indexes {
                    let record = bytes.open_record(op::CHUNK_INDEX);
                    bytes.u64(chunk.time_bounds_ns.0);
                    bytes.u64(chunk.time_bounds_ns.1);
                    bytes.u64(chunk.start_offset);
                    bytes.u64(chunk.length);
                    put_id_map(bytes, chunk.message_index_offsets.iter().copied());
                    bytes.u64(chunk.message_index_length);
                    bytes.string("");
                    bytes.u64(chunk.records_length); // compressed size
                    bytes.u64(chunk.records_length); // uncompressed size
                    bytes.close_record(record);
                }
            });
        }
        if !self.metadata_indexes.is_empty() {
            group(op::METADATA_INDEX, &mut bytes, &|bytes| {
                for (offset, length, name) in &self.metadata_indexes {
                    let record = bytes.open_record(op::METADATA_INDEX);
                    bytes.u64(*offset);
                    bytes.u64(*length);
                    bytes.string(name);
                    bytes.close_record(record);
                }
            });
        }
        let summary_offset_start = self.position + bytes.len() as u64;
        for (opcode, start, length) in groups {
            let record = bytes.open_record(op::SUMMARY_OFFSET);
            bytes.u8(opcode);
            bytes.u64(start);
            bytes.u64(length);
            bytes.close_record(record);
        }
        // The footer's CRC covers the summary section up to the CRC itself.
        bytes.u8(op::FOOTER);
        bytes.u64(8 + 8 + 4);
        bytes.u64(summary_start);
        bytes.u64(summary_offset_start);
        let crc = crc32fast::hash(&bytes[summary_at..]);
        bytes.u32(crc);
        bytes.extend_from_slice(MAGIC);
        self.out.write_all(&bytes)?;
        self.out.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mcap::records::MessageHeader;

    /// What the file holds: metadata, then schemas, channels and messages interleaved.
    enum Step {
        Metadata(&'static str, BTreeMap<String, String>),
        Schema(&'static str, Vec<u8>),
        Channel(u16, &'static str),
        Message(u16, u64, Vec<u8>),
    }

    /// Metadata, two channels, a third channel added after many messages, one channel that
    /// never gets a message, messages of varying sizes and out-of-order log times, spread over
    /// many small chunks.
    fn steps() -> Vec<Step> {
        let mut steps = vec![
            Step::Metadata(
                "run",
                BTreeMap::from([
                    ("b".to_string(), "two".to_string()),
                    ("a".to_string(), "one\nline".to_string()),
                ]),
            ),
            Step::Schema("s.One", vec![1, 2, 3]),
            Step::Channel(1, "/one"),
            Step::Schema("s.Two", Vec::new()),
            Step::Channel(2, "/two"),
            Step::Channel(1, "/silent"),
        ];
        for k in 0..500u64 {
            let size = (k * 37 % 300) as usize;
            steps.push(Step::Message(1, k * 1000, vec![k as u8; size]));
            if k % 7 == 0 {
                steps.push(Step::Message(2, k * 1000 - k % 3, vec![0xA5; 3]));
            }
            if k == 300 {
                steps.push(Step::Schema("s.Late", vec![9; 40]));
                steps.push(Step::Channel(3, "/late"));
            }
            if k > 300 && k % 11 == 0 {
                steps.push(Step::Message(4, k * 1000 + 1, vec![7; 12]));
            }
        }
        steps
    }

    const CHUNK_TARGET_BYTES: usize = 2000;

    fn with_mcap_crate(steps: &[Step]) -> Vec<u8> {
        let options = mcap::WriteOptions::new()
            .compression(None)
            .chunk_size(Some(CHUNK_TARGET_BYTES as u64))
            .calculate_chunk_crcs(false)
            .calculate_data_section_crc(false)
            .profile("")
            .library("test-library/1");
        let mut writer = options.create(std::io::Cursor::new(Vec::new())).unwrap();
        for (sequence, step) in steps.iter().enumerate() {
            match step {
                Step::Metadata(name, map) => writer
                    .write_metadata(&mcap::records::Metadata {
                        name: name.to_string(),
                        metadata: map.clone(),
                    })
                    .unwrap(),
                Step::Schema(name, data) => {
                    writer.add_schema(name, "protobuf", data).unwrap();
                }
                Step::Channel(schema, topic) => {
                    writer
                        .add_channel(*schema, topic, "protobuf", &BTreeMap::new())
                        .unwrap();
                }
                Step::Message(channel, t_ns, data) => writer
                    .write_to_known_channel(
                        &MessageHeader {
                            channel_id: *channel,
                            sequence: sequence as u32,
                            log_time: *t_ns,
                            publish_time: *t_ns,
                        },
                        data,
                    )
                    .unwrap(),
            }
        }
        writer.finish().unwrap();
        writer.into_inner().into_inner()
    }

    fn with_mcap_file(steps: &[Step]) -> Vec<u8> {
        let mut file =
            McapFile::create(Vec::new(), "", "test-library/1", CHUNK_TARGET_BYTES).unwrap();
        for (sequence, step) in steps.iter().enumerate() {
            match step {
                Step::Metadata(name, map) => file.write_metadata(name, map).unwrap(),
                Step::Schema(name, data) => {
                    file.add_schema(name, "protobuf", data);
                }
                Step::Channel(schema, topic) => {
                    file.add_channel(*schema, topic, "protobuf");
                }
                Step::Message(channel, t_ns, data) => file
                    .write_message(*channel, sequence as u32, *t_ns, |out| {
                        out.extend_from_slice(data)
                    })
                    .unwrap(),
            }
        }
        file.finish().unwrap()
    }

    #[test]
    fn writes_the_bytes_the_mcap_crate_writes() {
        let steps = steps();
        let expected = with_mcap_crate(&steps);
        let written = with_mcap_file(&steps);
        let summary = mcap::Summary::read(&expected).unwrap().unwrap();
        assert!(
            summary.chunk_indexes.len() > 20,
            "the test spans many chunks"
        );
        assert_eq!(written.len(), expected.len());
        let first_difference = written.iter().zip(&expected).position(|(a, b)| a != b);
        assert_eq!(first_difference, None, "first differing byte");
    }

    /// A cut file holds complete chunks only: chunks are written whole.
    #[test]
    fn only_complete_chunks_reach_the_output() {
        /// Records the length of every write.
        struct Writes(Vec<u8>, Vec<usize>);
        impl Write for Writes {
            fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
                self.0.extend_from_slice(buf);
                self.1.push(buf.len());
                Ok(buf.len())
            }
            fn flush(&mut self) -> io::Result<()> {
                Ok(())
            }
        }
        let mut file =
            McapFile::create(Writes(Vec::new(), Vec::new()), "", "l", CHUNK_TARGET_BYTES).unwrap();
        let schema = file.add_schema("s", "protobuf", &[]);
        let channel = file.add_channel(schema, "/t", "protobuf");
        for k in 0..100u64 {
            file.write_message(channel, k as u32, k, |out| out.extend_from_slice(&[1; 100]))
                .unwrap();
        }
        let Writes(bytes, writes) = file.finish().unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        // The magic and header, then one write per chunk (with its message index), then the end.
        assert_eq!(writes.len(), 1 + summary.chunk_indexes.len() + 1);
        for (chunk, &length) in summary.chunk_indexes.iter().zip(&writes[1..]) {
            assert_eq!(
                length as u64,
                chunk.chunk_length + chunk.message_index_length
            );
        }
    }
}
