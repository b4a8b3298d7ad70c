//! One direction of a UART line as a pure model of time: a bounded transmit buffer in front of a
//! wire that carries one character per character time (start bit, data bits, parity, stop bits
//! at the baud rate), then a fixed propagation latency. No clock is read here: every call gets
//! `now`, so the model is exact and testable without sleeping.

use std::collections::VecDeque;
use std::fmt;
use std::str::FromStr;
use std::time::{Duration, Instant};

/// Character framing, e.g. `8N1`: data bits, parity, stop bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Framing {
    pub data_bits: u8,
    pub parity: bool,
    pub stop_bits: u8,
}

impl Framing {
    /// 8 data bits, no parity, 1 stop bit (PROTOCOL.md §1).
    pub const EIGHT_N_ONE: Framing = Framing {
        data_bits: 8,
        parity: false,
        stop_bits: 1,
    };

    /// Bit times per character: start bit + data + parity + stop (10 for 8N1).
    pub fn bits_per_byte(self) -> u32 {
        1 + u32::from(self.data_bits) + u32::from(self.parity) + u32::from(self.stop_bits)
    }
}

impl FromStr for Framing {
    type Err = String;

    /// `<data bits 5–8><parity N|E|O><stop bits 1|2>`, e.g. `8N1`, `7E1`, `8N2`.
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let bytes = text.as_bytes();
        let bad = || {
            format!("framing `{text}`: write data bits 5-8, parity N/E/O, stop bits 1/2, e.g. 8N1")
        };
        if bytes.len() != 3 {
            return Err(bad());
        }
        let data_bits = match bytes[0] {
            b @ b'5'..=b'8' => b - b'0',
            _ => return Err(bad()),
        };
        let parity = match bytes[1].to_ascii_uppercase() {
            b'N' => false,
            b'E' | b'O' => true,
            _ => return Err(bad()),
        };
        let stop_bits = match bytes[2] {
            b @ b'1'..=b'2' => b - b'0',
            _ => return Err(bad()),
        };
        Ok(Framing {
            data_bits,
            parity,
            stop_bits,
        })
    }
}

impl fmt::Display for Framing {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parity = if self.parity { "P" } else { "N" };
        write!(f, "{}{parity}{}", self.data_bits, self.stop_bits)
    }
}

/// What one direction of the line is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LineConfig {
    pub baud: u32,
    pub framing: Framing,
    /// Propagation delay after a character's last bit left (e.g. a USB-serial bridge).
    pub latency: Duration,
    /// Characters the transmit buffer holds, the one on the wire included (≥ 1).
    pub tx_buffer: usize,
}

impl LineConfig {
    /// Characters per second the line carries.
    pub fn byte_rate(&self) -> f64 {
        f64::from(self.baud) / f64::from(self.framing.bits_per_byte())
    }
}

/// One direction: bytes accepted into the transmit buffer leave it back to back at the line
/// rate and arrive `latency` after their last bit.
#[derive(Debug)]
pub struct Wire {
    config: LineConfig,
    /// Bytes in the transmit buffer with the instant their last bit leaves.
    sending: VecDeque<(Instant, u8)>,
    /// Bytes past the transmitter with the instant they arrive.
    arriving: VecDeque<(Instant, u8)>,
    /// The current burst of back-to-back characters: its first bit's instant and the characters
    /// scheduled in it. Character n of a burst ends at start + n · bits / baud exactly (integer
    /// nanoseconds from the burst start, so no rounding accumulates).
    burst: Option<(Instant, u64)>,
}

impl Wire {
    pub fn new(config: LineConfig) -> Wire {
        Wire {
            config: LineConfig {
                tx_buffer: config.tx_buffer.max(1),
                ..config
            },
            sending: VecDeque::new(),
            arriving: VecDeque::new(),
            burst: None,
        }
    }

    /// The end of character `n` of a burst that started at `start`.
    fn end_of(&self, start: Instant, n: u64) -> Instant {
        let bits = u128::from(n) * u128::from(self.config.framing.bits_per_byte());
        let nanos = bits * 1_000_000_000 / u128::from(self.config.baud.max(1));
        start + Duration::from_nanos(u64::try_from(nanos).unwrap_or(u64::MAX))
    }

    /// Moves every character whose last bit has left by `now` from the buffer onto the line.
    fn advance(&mut self, now: Instant) {
        while let Some(&(done, byte)) = self.sending.front() {
            if done > now {
                break;
            }
            self.sending.pop_front();
            self.arriving.push_back((done + self.config.latency, byte));
        }
    }

    /// Free places in the transmit buffer at `now`.
    pub fn room(&mut self, now: Instant) -> usize {
        self.advance(now);
        self.config.tx_buffer - self.sending.len()
    }

    /// Puts `bytes` (at most [`Wire::room`]) into the transmit buffer at `now`.
    pub fn accept(&mut self, now: Instant, bytes: &[u8]) {
        debug_assert!(bytes.len() <= self.room(now));
        for &byte in bytes {
            // A character starts when the previous one ends, or now if the line is idle.
            let (start, count) = match self.burst {
                Some((start, count)) if self.end_of(start, count) >= now => (start, count),
                _ => (now, 0),
            };
            let done = self.end_of(start, count + 1);
            self.burst = Some((start, count + 1));
            self.sending.push_back((done, byte));
        }
    }

    /// Appends to `out` every byte that has arrived at the far end by `now`.
    pub fn take_arrived(&mut self, now: Instant, out: &mut Vec<u8>) {
        self.advance(now);
        while let Some(&(at, byte)) = self.arriving.front() {
            if at > now {
                break;
            }
            self.arriving.pop_front();
            out.push(byte);
        }
    }

    /// The next instant something happens: a character leaves the buffer or arrives.
    pub fn next_event(&self) -> Option<Instant> {
        let leaves = self.sending.front().map(|&(t, _)| t);
        let arrives = self.arriving.front().map(|&(t, _)| t);
        match (leaves, arrives) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(baud: u32, latency_us: u64, tx_buffer: usize) -> LineConfig {
        LineConfig {
            baud,
            framing: Framing::EIGHT_N_ONE,
            latency: Duration::from_micros(latency_us),
            tx_buffer,
        }
    }

    /// Arrival instants of every byte (µs after t0), stepping the model in `step_us` steps.
    fn arrivals(wire: &mut Wire, t0: Instant, until_us: u64, step_us: u64) -> Vec<(u64, u8)> {
        let mut seen = Vec::new();
        let mut out = Vec::new();
        let mut t = 0;
        while t <= until_us {
            out.clear();
            wire.take_arrived(t0 + Duration::from_micros(t), &mut out);
            seen.extend(out.iter().map(|&b| (t, b)));
            t += step_us;
        }
        seen
    }

    #[test]
    fn framings_count_their_bits() {
        assert_eq!("8N1".parse::<Framing>().unwrap().bits_per_byte(), 10);
        assert_eq!("7E2".parse::<Framing>().unwrap().bits_per_byte(), 11);
        assert_eq!("8o1".parse::<Framing>().unwrap().bits_per_byte(), 11);
        for bad in ["", "9N1", "8X1", "8N3", "8N1x"] {
            assert!(bad.parse::<Framing>().is_err(), "{bad}");
        }
        assert_eq!(Framing::EIGHT_N_ONE.to_string(), "8N1");
    }

    /// 100 bytes at 100 000 baud 8N1 (100 µs each) arrive 100 µs apart, the first one character
    /// time plus the latency after it was written, the last exactly 100 character times after
    /// the first was written (no accumulated rounding).
    #[test]
    fn characters_leave_back_to_back_at_the_line_rate_then_wait_the_latency() {
        let mut wire = Wire::new(line(100_000, 1_000, 1_000));
        let t0 = Instant::now();
        let bytes: Vec<u8> = (0..100).collect();
        wire.accept(t0, &bytes);
        let seen = arrivals(&mut wire, t0, 20_000, 1);
        assert_eq!(seen.len(), 100);
        for (n, &(t_us, byte)) in seen.iter().enumerate() {
            assert_eq!(byte, n as u8);
            assert_eq!(t_us, 1_000 + 100 * (n as u64 + 1), "byte {n}");
        }
    }

    /// 115200 baud: 86.805… µs per character; 11 520 characters take exactly one second.
    #[test]
    fn a_second_of_characters_at_115200_takes_a_second() {
        let config = line(115_200, 0, 20_000);
        assert!((config.byte_rate() - 11_520.0).abs() < 1e-9);
        let mut wire = Wire::new(config);
        let t0 = Instant::now();
        wire.accept(t0, &vec![0x55; 11_520]);
        let mut out = Vec::new();
        wire.take_arrived(t0 + Duration::from_nanos(999_999_999), &mut out);
        assert_eq!(out.len(), 11_519);
        wire.take_arrived(t0 + Duration::from_secs(1), &mut out);
        assert_eq!(out.len(), 11_520);
    }

    /// A full buffer takes nothing until a character has left; an idle line starts the next
    /// character when it is written, not when the previous burst would have continued.
    #[test]
    fn the_transmit_buffer_is_bounded_and_an_idle_line_restarts() {
        let mut wire = Wire::new(line(100_000, 0, 4));
        let t0 = Instant::now();
        assert_eq!(wire.room(t0), 4);
        wire.accept(t0, &[1, 2, 3, 4]);
        assert_eq!(wire.room(t0 + Duration::from_micros(99)), 0);
        assert_eq!(wire.room(t0 + Duration::from_micros(100)), 1);
        assert_eq!(wire.room(t0 + Duration::from_micros(400)), 4);
        assert_eq!(wire.next_event(), Some(t0 + Duration::from_micros(100)));
        // Idle from 400 µs to 1000 µs: the next character ends at 1100 µs.
        let t1 = t0 + Duration::from_micros(1_000);
        wire.take_arrived(t1, &mut Vec::new());
        wire.accept(t1, &[5]);
        let seen = arrivals(&mut wire, t0, 2_000, 1);
        assert_eq!(seen, [(1_100, 5)]);
        assert_eq!(wire.next_event(), None);
    }
}
