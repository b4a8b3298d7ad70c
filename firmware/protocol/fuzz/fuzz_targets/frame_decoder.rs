//! Feeds arbitrary bytes to the streaming decoder. It must never panic, and every message it
//! accepts must re-encode to a frame that decodes and re-encodes to the very same bytes (bytes,
//! not messages, are compared: a configuration may legally carry NaN, and NaN != NaN).
//!
//! Run: `cd firmware/protocol/fuzz && RUSTC_BOOTSTRAP=1 cargo fuzz run frame_decoder`
#![no_main]

use libfuzzer_sys::fuzz_target;
use stewart_protocol::{encode_frame, FrameDecoder, MAX_FRAME_BYTES};

fuzz_target!(|data: &[u8]| {
    let mut decoder = FrameDecoder::new();
    let mut check = FrameDecoder::new();
    let mut frame = [0u8; MAX_FRAME_BYTES];
    let mut frame_again = [0u8; MAX_FRAME_BYTES];
    for &byte in data {
        if let Some(Ok(message)) = decoder.feed(byte) {
            let len = encode_frame(&message, &mut frame).expect("a decoded message re-encodes");
            let again = frame[..len]
                .iter()
                .find_map(|&b| check.feed(b))
                .expect("a whole frame")
                .expect("a re-encoded frame decodes");
            let len_again = encode_frame(&again, &mut frame_again).expect("re-encodes again");
            assert_eq!(&frame[..len], &frame_again[..len_again]);
        }
    }
});
