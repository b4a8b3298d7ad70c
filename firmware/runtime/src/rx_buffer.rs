//! The receive ring buffer between a UART's RX interrupt and the loop, with the sleep that a
//! received byte ends. Both boards' UART drivers keep one in a `static`.

use core::cell::RefCell;

use critical_section::Mutex;
use heapless::Deque;

/// Received bytes, oldest first: the RX interrupt pushes, [`crate::ByteUart::read_byte`] pops.
pub struct RxBuffer<const N: usize> {
    bytes: Mutex<RefCell<Deque<u8, N>>>,
}

/// The buffer was full: the byte was dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RxBufferFull;

impl<const N: usize> RxBuffer<N> {
    /// An empty buffer (usable in a `static`).
    pub const fn new() -> Self {
        RxBuffer {
            bytes: Mutex::new(RefCell::new(Deque::new())),
        }
    }

    /// Appends a received byte (from the RX interrupt).
    pub fn push(&self, byte: u8) -> Result<(), RxBufferFull> {
        critical_section::with(|cs| self.bytes.borrow_ref_mut(cs).push_back(byte))
            .map_err(|_| RxBufferFull)
    }

    /// Takes the oldest byte, if any.
    pub fn pop(&self) -> Option<u8> {
        critical_section::with(|cs| self.bytes.borrow_ref_mut(cs).pop_front())
    }

    /// Sleeps in `wfi` unless a byte is waiting. Interrupts are masked around the check so that a
    /// byte arriving in between still wakes the `wfi` (the interrupt pends; PRIMASK only delays
    /// its handler).
    pub fn sleep_until_nonempty(&self) {
        cortex_m::interrupt::disable();
        let idle = critical_section::with(|cs| self.bytes.borrow_ref(cs).is_empty());
        if idle {
            cortex_m::asm::wfi();
        }
        // SAFETY: re-enables the interrupts masked above; no critical section spans this point.
        unsafe { cortex_m::interrupt::enable() };
    }
}

impl<const N: usize> Default for RxBuffer<N> {
    fn default() -> Self {
        Self::new()
    }
}
