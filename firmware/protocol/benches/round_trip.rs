//! Encode + decode of one lockstep round trip: a PlantSample and a Command, each encoded to a
//! frame and fed byte by byte through the streaming decoder (what the plant and the controller
//! do per period). Target: < 1 µs on the host.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use stewart_protocol::{
    encode_frame, Command, FrameDecoder, Message, PlantSample, MAX_FRAME_BYTES,
};

fn round_trip(c: &mut Criterion) {
    let sample = PlantSample::from_si(
        1234,
        2.5,
        &[0.251234, 0.25, 0.3, 0.199999, 0.45, 0.27],
        &[0.25, 0.26, 0.27, 0.28, 0.29, 0.30],
    );
    let command = Command::from_voltages(1234, &[1.0, -1.0, 0.5, 12.0, -12.0, 0.0], 42);
    let mut decoder = FrameDecoder::new();
    let mut buffer = [0u8; MAX_FRAME_BYTES];
    c.bench_function("sample+command encode+decode", |b| {
        b.iter(|| {
            let mut decoded = 0;
            for message in [Message::PlantSample(sample), Message::Command(command)] {
                let len = encode_frame(black_box(&message), &mut buffer).unwrap();
                for &byte in &buffer[..len] {
                    if let Some(Ok(m)) = decoder.feed(byte) {
                        black_box(&m);
                        decoded += 1;
                    }
                }
            }
            assert_eq!(decoded, 2);
        })
    });
}

criterion_group!(benches, round_trip);
criterion_main!(benches);
