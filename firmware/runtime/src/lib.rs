//! The board-independent runtime of the stewart-hil controller firmwares: the paper's Algorithm 1
//! around `stewart-protocol`'s [`ControllerSession`](stewart_protocol::ControllerSession), written
//! against three small traits so that the QEMU (mps2-an505) and FRDM-MCXN947 firmwares run the same
//! loop and the loop is tested on the host with fakes.
//!
//! - [`ByteUart`] — the plant link: take a received byte, send bytes, sleep until something
//!   happens.
//! - [`MicrosClock`] — a free-running microsecond clock (times the control law, paces polling).
//! - [`TickSource`] — one tick per real-time period, the board's own clock of the loop.
//! - [`ControllerLoop`] / [`run`] — frames in, session, frames out; what happened is reported to
//!   an [`EventLog`] as [`LoopEvent`]s (the firmwares log them with defmt: [`DefmtLog`]).
//!
//! With the `cortex-m` feature: [`systick::PeriodClock`] (SysTick as clock and tick source) and
//! [`rx_buffer::RxBuffer`] (the ring buffer an RX interrupt fills, with the `wfi` sleep).
#![no_std]
#![cfg_attr(not(feature = "cortex-m"), forbid(unsafe_code))]

mod controller_loop;
#[cfg(feature = "defmt")]
mod defmt_log;
mod ports;
#[cfg(feature = "cortex-m")]
pub mod rx_buffer;
#[cfg(feature = "cortex-m")]
pub mod systick;

pub use controller_loop::{run, ControllerLoop, EventLog, LoopEvent, SPIN_BEFORE_SLEEP_US};
#[cfg(feature = "defmt")]
pub use defmt_log::DefmtLog;
pub use ports::{ByteUart, MicrosClock, PeriodOutOfRange, TickSource};
