//! Controller firmware for QEMU's mps2-an505 (Cortex-M33): the plant talks to it over UART0.
#![no_std]
#![no_main]

mod clock;
mod exit;
mod uart;

use cortex_m_rt::{entry, exception};
use defmt_semihosting as _;

/// Core clock of the AN505 in QEMU (the machine's 20 MHz `sysclk`).
const CORE_CLOCK_HZ: u32 = 20_000_000;

#[entry]
fn main() -> ! {
    let core = cortex_m::Peripherals::take().expect("core peripherals are taken once");
    let mut clock = clock::PeriodClock::new(core.SYST, CORE_CLOCK_HZ);
    let mut uart = uart::Uart0::init(115_200);
    defmt::info!("stewart firmware (mps2-an505) up");
    #[cfg(feature = "deliberate-panic")]
    panic!("deliberate panic (feature deliberate-panic)");
    clock.start(10_000).expect("10 ms fits SysTick");
    let mut last_byte_cycles = clock.now_cycles();
    loop {
        match uart.read_byte() {
            Some(byte) => {
                uart.write_all(&[byte]);
                last_byte_cycles = clock.now_cycles();
            }
            None => {
                if clock.elapsed_us(last_byte_cycles, clock.now_cycles()) > 300 {
                    sleep_until_interrupt(&uart);
                }
            }
        }
    }
}

/// Sleeps unless a byte is already waiting. Interrupts are masked around the check so that one
/// arriving in between still wakes the `wfi` (it pends; PRIMASK only delays its handler).
fn sleep_until_interrupt(uart: &uart::Uart0) {
    cortex_m::interrupt::disable();
    if !uart.has_received() {
        cortex_m::asm::wfi();
    }
    // SAFETY: re-enables the interrupts masked just above; no critical section spans this point.
    unsafe { cortex_m::interrupt::enable() };
}

#[exception]
fn SysTick() {
    clock::on_systick();
}

#[exception]
unsafe fn DefaultHandler(irqn: i16) {
    if irqn == uart::Uart0Interrupt::Rx as i16 {
        uart::on_rx_interrupt();
    }
}
