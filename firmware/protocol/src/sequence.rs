//! Classifying sequence numbers (u16, wrapping) of a stream: in order, duplicate, gap, stale.

/// How a sequence number departs from "the one after the last accepted".
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SequenceError {
    /// The same number as the last accepted one (a retransmission).
    Duplicate {
        /// The repeated number.
        sequence: u16,
    },
    /// Numbers were skipped; the new number is accepted and becomes the last one.
    Gap {
        /// The number that was expected.
        expected: u16,
        /// The number received.
        received: u16,
        /// How many numbers are missing.
        missing: u16,
    },
    /// Older than the last accepted number (reordered or stale); not accepted.
    OutOfOrder {
        /// The number that was expected.
        expected: u16,
        /// The number received.
        received: u16,
    },
}

/// Tracks the last accepted sequence number. A number is "ahead" when it is at most 32767 steps
/// after the expected one (modulo 65536), "behind" otherwise.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SequenceTracker {
    last: Option<u16>,
}

impl SequenceTracker {
    /// A tracker that accepts any first number.
    pub const fn new() -> Self {
        SequenceTracker { last: None }
    }

    /// The last accepted number.
    pub fn last(&self) -> Option<u16> {
        self.last
    }

    /// Forgets the history (after a reset or handshake).
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// Classifies `sequence`; `Ok` when it is exactly the next one (or the first).
    pub fn observe(&mut self, sequence: u16) -> Result<(), SequenceError> {
        let Some(last) = self.last else {
            self.last = Some(sequence);
            return Ok(());
        };
        if sequence == last {
            return Err(SequenceError::Duplicate { sequence });
        }
        let expected = last.wrapping_add(1);
        let ahead = sequence.wrapping_sub(expected);
        if ahead == 0 {
            self.last = Some(sequence);
            Ok(())
        } else if ahead < 0x8000 {
            self.last = Some(sequence);
            Err(SequenceError::Gap {
                expected,
                received: sequence,
                missing: ahead,
            })
        } else {
            Err(SequenceError::OutOfOrder {
                expected,
                received: sequence,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classifies_in_order_duplicate_gap_and_stale_numbers() {
        let mut tracker = SequenceTracker::new();
        assert_eq!(tracker.observe(10), Ok(()));
        assert_eq!(tracker.observe(11), Ok(()));
        assert_eq!(
            tracker.observe(11),
            Err(SequenceError::Duplicate { sequence: 11 })
        );
        assert_eq!(
            tracker.observe(14),
            Err(SequenceError::Gap {
                expected: 12,
                received: 14,
                missing: 2
            })
        );
        assert_eq!(tracker.last(), Some(14));
        assert_eq!(
            tracker.observe(13),
            Err(SequenceError::OutOfOrder {
                expected: 15,
                received: 13
            })
        );
        assert_eq!(tracker.last(), Some(14));
        assert_eq!(tracker.observe(15), Ok(()));
    }

    #[test]
    fn wraps_around_at_65536() {
        let mut tracker = SequenceTracker::new();
        assert_eq!(tracker.observe(u16::MAX), Ok(()));
        assert_eq!(tracker.observe(0), Ok(()));
        assert_eq!(
            tracker.observe(u16::MAX),
            Err(SequenceError::OutOfOrder {
                expected: 1,
                received: u16::MAX
            })
        );
        tracker.reset();
        assert_eq!(tracker.observe(500), Ok(()));
    }
}
