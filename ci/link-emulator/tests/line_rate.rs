//! The emulator against the line it claims to be, through real ptys and threads: both directions
//! at once carry the line's byte rate (PROTOCOL.md §1: 11 520 bytes/s at 115200 8N1) with every
//! byte intact and in order, and a one-way latency delays each byte by at least that latency
//! plus its character time.
//!
//! Tolerances: the rate can only exceed the line rate by the timing error of the first and last
//! reads (a late first read shortens the measured span), so the upper limit 100.5 % allows 10 ms
//! of that over 2 s; the lower limit 97 % allows the relay threads to be descheduled for up to
//! 60 ms in total on a loaded host. Both are the emulator's stated accuracy (README, "Targets").

use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::os::fd::AsRawFd;
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;
use std::thread;
use std::time::{Duration, Instant};
use stewart_link_emulator::{pty, Emulator, Framing, LineConfig};

fn open(path: &Path) -> File {
    let file = OpenOptions::new()
        .read(true)
        .write(true)
        .custom_flags(libc::O_NOCTTY)
        .open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    pty::make_raw(file.as_raw_fd()).unwrap();
    file
}

fn line(baud: u32, latency: Duration) -> LineConfig {
    LineConfig {
        baud,
        framing: Framing::EIGHT_N_ONE,
        latency,
        tx_buffer: 256,
    }
}

fn pattern(n: usize, salt: u8) -> Vec<u8> {
    (0..n).map(|i| (i % 251) as u8 ^ salt).collect()
}

/// Reads `n` bytes and returns them with the achieved rate: bytes after the first read over the
/// time from the first read to the last one.
fn receive(mut file: File, n: usize) -> (Vec<u8>, f64) {
    let mut received = Vec::with_capacity(n);
    let mut buffer = [0u8; 4096];
    let mut first: Option<(Instant, usize)> = None;
    let mut last = Instant::now();
    while received.len() < n {
        let count = file.read(&mut buffer).expect("read");
        let now = Instant::now();
        received.extend_from_slice(&buffer[..count]);
        first.get_or_insert((now, received.len()));
        last = now;
    }
    let (t0, first_bytes) = first.expect("bytes");
    let rate = (received.len() - first_bytes) as f64 / (last - t0).as_secs_f64();
    (received, rate)
}

#[test]
fn both_directions_at_once_carry_the_line_rate() {
    let emulator = Emulator::start(line(115_200, Duration::ZERO)).unwrap();
    let (a, b) = (open(emulator.path_a()), open(emulator.path_b()));
    // Two seconds of bytes each way.
    let n = 23_040;
    let (a_to_b, b_to_a) = (pattern(n, 0), pattern(n, 0x5a));
    let writers: Vec<_> = [
        (a.try_clone().unwrap(), a_to_b.clone()),
        (b.try_clone().unwrap(), b_to_a.clone()),
    ]
    .into_iter()
    .map(|(mut file, bytes)| thread::spawn(move || file.write_all(&bytes).unwrap()))
    .collect();
    let reader_b = thread::spawn(move || receive(b, n));
    let reader_a = thread::spawn(move || receive(a, n));
    let (at_b, rate_ab) = reader_b.join().unwrap();
    let (at_a, rate_ba) = reader_a.join().unwrap();
    writers.into_iter().for_each(|w| w.join().unwrap());
    assert!(at_b == a_to_b, "A -> B bytes changed or reordered");
    assert!(at_a == b_to_a, "B -> A bytes changed or reordered");
    for (direction, rate) in [("A -> B", rate_ab), ("B -> A", rate_ba)] {
        let percent = rate / 11_520.0 * 100.0;
        eprintln!("{direction}: {rate:.1} bytes/s = {percent:.3} % of 11520");
        assert!(
            (97.0..=100.5).contains(&percent),
            "{direction}: {percent:.3} %"
        );
    }
    // The relay counts a byte once its write to the far end returns, which can be just after
    // the reader there has seen it: wait (bounded) for the count to catch up.
    let counted = std::time::Instant::now() + Duration::from_secs(2);
    while emulator.relayed() != [n as u64, n as u64] && std::time::Instant::now() < counted {
        thread::sleep(Duration::from_millis(1));
    }
    assert_eq!(emulator.relayed(), [n as u64, n as u64]);
    emulator.stop().unwrap();
}

#[test]
fn a_one_way_latency_delays_every_byte() {
    let latency = Duration::from_millis(1);
    let emulator = Emulator::start(line(115_200, latency)).unwrap();
    let (mut a, mut b) = (open(emulator.path_a()), open(emulator.path_b()));
    let character = Duration::from_nanos(86_806);
    let mut delays = Vec::new();
    for i in 0..20u8 {
        let sent = Instant::now();
        a.write_all(&[i]).unwrap();
        let mut byte = [0u8];
        b.read_exact(&mut byte).unwrap();
        delays.push(sent.elapsed());
        assert_eq!(byte[0], i);
    }
    delays.sort();
    let median = delays[delays.len() / 2];
    eprintln!("one-way delay: min {:?}, median {median:?}", delays[0]);
    // Physically it cannot be sooner; the upper limit allows 2 ms of host scheduling.
    assert!(
        delays[0] >= latency + character - Duration::from_micros(1),
        "{delays:?}"
    );
    assert!(
        median < latency + character + Duration::from_millis(2),
        "{delays:?}"
    );
    emulator.stop().unwrap();
}
