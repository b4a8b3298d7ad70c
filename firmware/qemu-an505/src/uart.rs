//! CMSDK APB UART0 of the mps2-an505 (secure alias `0x5020_0000`), the link to the plant.
//!
//! Reception is interrupt driven: the RX interrupt (IRQ 32) moves each byte into a ring buffer,
//! so the main loop can sleep in `wfi` between frames instead of polling the device. QEMU's model
//! of this UART holds a single received byte; draining it in the interrupt lets QEMU fetch the next
//! byte from the socket at once. Transmission polls `STATE.TXFULL` (QEMU sends each byte at once).

use core::ptr::{read_volatile, write_volatile};

use cortex_m::interrupt::InterruptNumber;
use cortex_m::peripheral::NVIC;
use stewart_runtime::rx_buffer::RxBuffer;
use stewart_runtime::ByteUart;

/// Secure-alias base address of UART0.
const UART0_BASE: usize = 0x5020_0000;
const DATA: usize = 0x00;
const STATE: usize = 0x04;
const CTRL: usize = 0x08;
const INTCLEAR: usize = 0x0C;
const BAUDDIV: usize = 0x10;

const STATE_TX_FULL: u32 = 1 << 0;
const STATE_RX_FULL: u32 = 1 << 1;
const STATE_RX_OVERRUN: u32 = 1 << 3;
const CTRL_TX_ENABLE: u32 = 1 << 0;
const CTRL_RX_ENABLE: u32 = 1 << 1;
const CTRL_RX_INTERRUPT_ENABLE: u32 = 1 << 3;
const INT_RX: u32 = 1 << 1;
const INT_RX_OVERRUN: u32 = 1 << 3;

/// APB clock of the AN505 peripherals (QEMU's `apb_periph_frq` = the 20 MHz system clock).
const APB_CLOCK_HZ: u32 = 20_000_000;

/// Capacity of the receive ring buffer: several full frames, so a burst from the plant is never
/// dropped while the controller computes.
const RX_BUFFER_BYTES: usize = 1024;

/// External interrupt numbers of UART0 on the AN505 (RX, as wired in QEMU's mps2-tz and the AN505
/// application note).
#[derive(Clone, Copy)]
pub enum Uart0Interrupt {
    Rx = 32,
}

// SAFETY: the value is the external interrupt number of an existing AN505 interrupt line.
unsafe impl InterruptNumber for Uart0Interrupt {
    fn number(self) -> u16 {
        self as u16
    }
}

static RX_BYTES: RxBuffer<RX_BUFFER_BYTES> = RxBuffer::new();

fn reg(offset: usize) -> *mut u32 {
    (UART0_BASE + offset) as *mut u32
}

/// Owner of UART0 once [`Uart0::init`] has configured it.
pub struct Uart0 {
    _private: (),
}

impl Uart0 {
    /// Sets the baud divisor (QEMU ignores the rate but requires a divisor of at least 16),
    /// enables TX, RX and the RX interrupt, and unmasks IRQ 32 in the NVIC.
    pub fn init(baud: u32) -> Self {
        let divisor = (APB_CLOCK_HZ / baud).max(16);
        // SAFETY: UART0 is a memory-mapped device at this address on the AN505; nothing else in
        // the firmware touches it.
        unsafe {
            write_volatile(reg(CTRL), 0);
            write_volatile(reg(BAUDDIV), divisor);
            write_volatile(reg(INTCLEAR), INT_RX | INT_RX_OVERRUN);
            write_volatile(
                reg(CTRL),
                CTRL_TX_ENABLE | CTRL_RX_ENABLE | CTRL_RX_INTERRUPT_ENABLE,
            );
            NVIC::unmask(Uart0Interrupt::Rx);
        }
        Uart0 { _private: () }
    }
}

impl ByteUart for Uart0 {
    fn read_byte(&mut self) -> Option<u8> {
        RX_BYTES.pop()
    }

    fn write_all(&mut self, bytes: &[u8]) {
        for &byte in bytes {
            // SAFETY: see `init`.
            unsafe {
                while read_volatile(reg(STATE)) & STATE_TX_FULL != 0 {}
                write_volatile(reg(DATA), u32::from(byte));
            }
        }
    }

    fn sleep_until_activity(&mut self) {
        RX_BYTES.sleep_until_nonempty();
    }
}

/// The UART0 RX interrupt body: drains the device into the ring buffer.
pub fn on_rx_interrupt() {
    // SAFETY: see `Uart0::init`; the interrupt only runs after `init`.
    unsafe {
        // Clear the interrupt before draining: a byte that arrives after the last `RX_FULL`
        // check raises a fresh interrupt instead of being stranded.
        write_volatile(reg(INTCLEAR), INT_RX | INT_RX_OVERRUN);
        if read_volatile(reg(STATE)) & STATE_RX_OVERRUN != 0 {
            write_volatile(reg(STATE), STATE_RX_OVERRUN);
            defmt::warn!("UART0 receive overrun: a byte was lost");
        }
        while read_volatile(reg(STATE)) & STATE_RX_FULL != 0 {
            let byte = read_volatile(reg(DATA)) as u8;
            if RX_BYTES.push(byte).is_err() {
                defmt::warn!("receive buffer full: a byte was lost");
            }
        }
    }
}
