//! Controller firmware for the NXP FRDM-MCXN947, the paper's board: the plant talks to it over
//! LPUART4 (the MCU-Link virtual COM port, 115200 8N1). The loop and the SysTick clock are
//! `stewart-runtime`'s, as in the QEMU firmware, so both boards run the same Algorithm 1 over the
//! same `stewart-protocol` session; this crate adds only clocks and UART.
#![no_std]
#![no_main]

mod board_clock;
mod lpuart;

use cortex_m_rt::{entry, exception};
use defmt_rtt as _;
use mcx_pac::interrupt;
use panic_probe as _;
use stewart_runtime::systick::{self, PeriodClock};
use stewart_runtime::DefmtLog;

#[entry]
fn main() -> ! {
    board_clock::init();
    let core = cortex_m::Peripherals::take().expect("core peripherals are taken once");
    let mut clock = PeriodClock::new(core.SYST, board_clock::CORE_CLOCK_HZ);
    let mut uart = lpuart::Lpuart4::init();
    defmt::info!(
        "stewart controller firmware (FRDM-MCXN947) waiting for a handshake on LPUART4 at {=u32} baud",
        lpuart::BAUD
    );
    stewart_runtime::run(&mut uart, &mut clock, &mut DefmtLog)
}

#[exception]
fn SysTick() {
    systick::on_systick();
}

#[interrupt]
fn LP_FLEXCOMM4() {
    lpuart::on_interrupt();
}
