//! Controller firmware for QEMU's mps2-an505 (Cortex-M33): the plant talks to it over UART0; the
//! loop and the SysTick clock are `stewart-runtime`'s, shared with the FRDM-MCXN947 firmware.
#![no_std]
#![no_main]

mod exit;
mod uart;

use cortex_m_rt::{entry, exception};
use defmt_semihosting as _;
use stewart_runtime::systick::{self, PeriodClock};
use stewart_runtime::DefmtLog;

/// Core clock of the AN505 in QEMU (the machine's 20 MHz `sysclk`, which also drives SysTick).
const CORE_CLOCK_HZ: u32 = 20_000_000;

/// The paper's link rate. QEMU ignores it (bytes move as fast as the emulation takes them) but the
/// UART is programmed as a real AN505 would be.
const PLANT_LINK_BAUD: u32 = 115_200;

#[entry]
fn main() -> ! {
    let core = cortex_m::Peripherals::take().expect("core peripherals are taken once");
    let mut clock = PeriodClock::new(core.SYST, CORE_CLOCK_HZ);
    let mut uart = uart::Uart0::init(PLANT_LINK_BAUD);
    defmt::info!("stewart controller firmware (mps2-an505) waiting for a handshake on UART0");
    if cfg!(feature = "deliberate-panic") {
        panic!("deliberate panic (feature deliberate-panic)");
    }
    stewart_runtime::run(&mut uart, &mut clock, &mut DefmtLog)
}

#[exception]
fn SysTick() {
    systick::on_systick();
}

#[exception]
unsafe fn DefaultHandler(irqn: i16) {
    if irqn == uart::Uart0Interrupt::Rx as i16 {
        uart::on_rx_interrupt();
    }
}
