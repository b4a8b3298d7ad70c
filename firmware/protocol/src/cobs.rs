//! Consistent Overhead Byte Stuffing (Cheshire & Baker, 1999): removes every 0x00 from a frame so
//! that 0x00 can delimit frames. The encoding is a sequence of blocks `code, code − 1 data bytes`;
//! a block with `code < 0xFF` is followed by an implied 0x00 unless it ends the frame.
//! Overhead: one byte per started 254 bytes of payload (one byte for payloads ≤ 254 bytes).

/// Largest encoded length of a payload of `len` bytes (without the 0x00 delimiter).
pub const fn max_encoded_len(len: usize) -> usize {
    len + len / 254 + 1
}

/// COBS-encodes `input` into `output`; returns the encoded length, `None` if `output` is too small.
pub fn encode(input: &[u8], output: &mut [u8]) -> Option<usize> {
    let mut code_index = 0;
    let mut write = 1;
    let mut code: u8 = 1;
    *output.get_mut(code_index)? = 0;
    for (index, &byte) in input.iter().enumerate() {
        if byte != 0 {
            *output.get_mut(write)? = byte;
            write += 1;
            code += 1;
        }
        // A zero ends the block; so does a full block (254 data bytes) that more input follows.
        // A full block at the very end needs no extra code byte (canonical, minimal encoding).
        if byte == 0 || (code == 0xFF && index + 1 < input.len()) {
            output[code_index] = code;
            code_index = write;
            *output.get_mut(write)? = 0;
            write += 1;
            code = 1;
        }
    }
    output[code_index] = code;
    Some(write)
}

/// Decodes a COBS frame (without delimiter) in place; returns the decoded length, `None` when the
/// frame is malformed (a zero byte, or a block running past the end).
pub fn decode_in_place(buffer: &mut [u8]) -> Option<usize> {
    let len = buffer.len();
    let mut read = 0;
    let mut write = 0;
    while read < len {
        let code = usize::from(buffer[read]);
        if code == 0 || read + code > len {
            return None;
        }
        read += 1;
        for _ in 1..code {
            let byte = buffer[read];
            if byte == 0 {
                return None;
            }
            buffer[write] = byte;
            write += 1;
            read += 1;
        }
        if code < 0xFF && read < len {
            buffer[write] = 0;
            write += 1;
        }
    }
    Some(write)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Examples from the COBS paper / Wikipedia's table of examples.
    #[test]
    fn published_examples() {
        let cases: &[(&[u8], &[u8])] = &[
            (&[0x00], &[0x01, 0x01]),
            (&[0x00, 0x00], &[0x01, 0x01, 0x01]),
            (&[0x00, 0x11, 0x00], &[0x01, 0x02, 0x11, 0x01]),
            (&[0x11, 0x22, 0x00, 0x33], &[0x03, 0x11, 0x22, 0x02, 0x33]),
            (&[0x11, 0x22, 0x33, 0x44], &[0x05, 0x11, 0x22, 0x33, 0x44]),
            (&[0x11, 0x00, 0x00, 0x00], &[0x02, 0x11, 0x01, 0x01, 0x01]),
        ];
        for (plain, encoded) in cases {
            let mut out = [0u8; 16];
            let n = encode(plain, &mut out).unwrap();
            assert_eq!(&out[..n], *encoded);
            let mut buf = [0u8; 16];
            buf[..n].copy_from_slice(encoded);
            let m = decode_in_place(&mut buf[..n]).unwrap();
            assert_eq!(&buf[..m], *plain);
        }
    }

    #[test]
    fn long_runs_without_zero_use_0xff_blocks() {
        let plain: std::vec::Vec<u8> = (1..=255u8).collect();
        let mut out = [0u8; 300];
        let n = encode(&plain, &mut out).unwrap();
        assert_eq!(n, 257);
        assert_eq!(out[0], 0xFF);
        assert_eq!(out[255], 0x02);
        assert!(n <= max_encoded_len(plain.len()));
        let m = decode_in_place(&mut out[..n]).unwrap();
        assert_eq!(&out[..m], &plain[..]);
    }

    #[test]
    fn full_block_at_the_end_needs_no_extra_code_byte() {
        let plain: std::vec::Vec<u8> = (1..=254u8).collect();
        let mut out = [0u8; 300];
        let n = encode(&plain, &mut out).unwrap();
        assert_eq!(n, 255);
        assert_eq!(out[0], 0xFF);
        let m = decode_in_place(&mut out[..n]).unwrap();
        assert_eq!(&out[..m], &plain[..]);
    }

    #[test]
    fn malformed_input_is_rejected() {
        assert_eq!(decode_in_place(&mut [0x05, 0x11]), None);
        assert_eq!(decode_in_place(&mut [0x02, 0x00]), None);
        assert_eq!(decode_in_place(&mut [0x00]), None);
    }
}
