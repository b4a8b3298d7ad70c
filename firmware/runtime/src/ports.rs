//! What the loop needs from a board: a byte UART, a microsecond clock and a tick source.

/// The byte link to the plant (a UART).
pub trait ByteUart {
    /// Takes the oldest received byte, if any.
    fn read_byte(&mut self) -> Option<u8>;
    /// Sends all bytes (blocking until the transmitter took them).
    fn write_all(&mut self, bytes: &[u8]);
    /// Sleeps until an interrupt (a received byte or a clock tick), unless a byte is already
    /// waiting.
    fn sleep_until_activity(&mut self);
}

/// A free-running microsecond clock that wraps at 2³². It may jump when its [`TickSource`] is
/// restarted (SysTick serves both); the loop only subtracts readings taken after a restart.
pub trait MicrosClock {
    /// Microseconds, wrapping.
    fn now_us(&self) -> u32;
}

/// A periodic tick: in real time, one per controller period (PROTOCOL.md §5.3).
pub trait TickSource {
    /// Starts ticking once every `period_us` with the tick count at 0; refuses a period the
    /// hardware cannot count.
    fn start_ticking(&mut self, period_us: u32) -> Result<(), PeriodOutOfRange>;
    /// Lockstep: the period is not paced by the board; [`TickSource::ticks`] means nothing until
    /// the next [`TickSource::start_ticking`] (the clock keeps running).
    fn stop_ticking(&mut self);
    /// Ticks since the last [`TickSource::start_ticking`], wrapping.
    fn ticks(&self) -> u32;
}

/// The requested real-time period does not fit the board's tick source.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PeriodOutOfRange {
    /// The period the handshake asked for, µs.
    pub period_us: u32,
    /// The longest period the tick source counts, µs.
    pub max_period_us: u32,
}
