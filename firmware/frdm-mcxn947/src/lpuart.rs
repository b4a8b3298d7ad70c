//! LPUART4 on LP_FLEXCOMM4, the FRDM-MCXN947's MCU-Link virtual COM port (pins P1_8 = FC4_P0 =
//! RXD and P1_9 = FC4_P1 = TXD, pin function ALT2, as in NXP's board pin setup), at 115200 8N1.
//!
//! Baud rate: `baud = f_clk / ((OSR + 1) · SBR)` with f_clk = FRO_12M = 12 MHz. 12 MHz / 115200
//! = 104.17 clocks per bit; OSR + 1 = 26 and SBR = 4 give 104 clocks, 115 385 baud (+0.16 %,
//! well inside a UART's ±2 % tolerance; 16× oversampling would need SBR = 6.5 → 7, −7 %).
//!
//! Reception is interrupt driven (LP_FLEXCOMM4 interrupt → ring buffer), as on QEMU, so that the
//! loop can sleep between frames; transmission polls the transmit FIFO.

use cortex_m::peripheral::NVIC;
use mcx_pac::lp_flexcomm::LP_FLEXCOMM4;
use mcx_pac::lpuart::{regs, LPUART, LPUART4};
use mcx_pac::port::PORT1;
use mcx_pac::syscon::SYSCON0;
use mcx_pac::Interrupt;
use stewart_runtime::rx_buffer::RxBuffer;
use stewart_runtime::ByteUart;

use crate::board_clock::FLEXCOMM4_CLOCK_HZ;

/// The paper's link rate.
pub const BAUD: u32 = 115_200;
/// Oversampling ratio minus one (26× oversampling).
const OSR: u8 = 25;
/// Baud-rate modulo divisor.
const SBR: u16 = 4;
/// The rate those divisors give.
const ACTUAL_BAUD: u32 = FLEXCOMM4_CLOCK_HZ / ((OSR as u32 + 1) * SBR as u32);
// Within 1 % of the nominal rate (it is +0.16 %); fails the build if a clock or divisor changes.
const _: () = assert!(ACTUAL_BAUD.abs_diff(BAUD) * 100 <= BAUD);

/// PORT1 pins of the virtual COM port and their pin-mux function.
const RX_PIN: usize = 8;
const TX_PIN: usize = 9;
const PIN_FUNCTION_FC4: u8 = 2;
/// LP_FLEXCOMM `PSELID.PERSEL` value selecting the LPUART.
const PERSEL_LPUART: u8 = 1;

/// Capacity of the receive ring buffer: several full frames.
const RX_BUFFER_BYTES: usize = 1024;

static RX_BYTES: RxBuffer<RX_BUFFER_BYTES> = RxBuffer::new();

fn lpuart() -> LPUART {
    // SAFETY: LPUART4 exists on the MCXN947; only this module touches it.
    unsafe { LPUART4::instance() }.regs()
}

/// Owner of LPUART4 once [`Lpuart4::init`] has configured it.
pub struct Lpuart4 {
    _private: (),
}

impl Lpuart4 {
    /// Clocks PORT1 and LP_FLEXCOMM4, muxes P1_8/P1_9, selects the LPUART function, programs
    /// 115200 8N1 with both FIFOs, enables TX, RX and the receive interrupt. Call after
    /// `board_clock::init`.
    pub fn init() -> Self {
        // SAFETY: these peripherals exist on the MCXN947; nothing else in the firmware uses them.
        let syscon = unsafe { SYSCON0::instance() }.regs();
        let port1 = unsafe { PORT1::instance() }.regs();
        let flexcomm = unsafe { LP_FLEXCOMM4::instance() }.regs();
        let uart = lpuart();

        syscon.AHBCLKCTRL0().modify(|w| w.set_PORT1(true));
        syscon.AHBCLKCTRL1().modify(|w| w.set_FC4(true));
        syscon.PRESETCTRL0().modify(|w| w.set_PORT1_RST(false));
        syscon.PRESETCTRL1().modify(|w| w.set_FC4_RST(false));

        for pin in [RX_PIN, TX_PIN] {
            port1.PCR(pin).write(|w| {
                w.set_MUX(PIN_FUNCTION_FC4);
                w.set_IBE(true);
            });
        }
        flexcomm.PSELID().write(|w| w.set_PERSEL(PERSEL_LPUART));

        uart.GLOBAL().write(|w| w.set_RST(true));
        uart.GLOBAL().write(|w| w.set_RST(false));
        uart.BAUD().write(|w| {
            w.set_OSR(OSR);
            w.set_SBR(SBR);
        });
        uart.FIFO().modify(|w| {
            w.set_RXFE(true);
            w.set_TXFE(true);
            w.set_RXFLUSH(true);
            w.set_TXFLUSH(true);
        });
        // RDRF (and the receive interrupt) whenever the receive FIFO holds at least one word.
        uart.WATER().write(|w| w.set_RXWATER(0));
        uart.CTRL().write(|w| {
            w.set_TE(true);
            w.set_RE(true);
            w.set_RIE(true);
            w.set_ORIE(true);
        });
        // SAFETY: the handler (`on_interrupt`) only touches the ring buffer and this UART.
        unsafe { NVIC::unmask(Interrupt::LP_FLEXCOMM4) };
        Lpuart4 { _private: () }
    }
}

impl ByteUart for Lpuart4 {
    fn read_byte(&mut self) -> Option<u8> {
        RX_BYTES.pop()
    }

    fn write_all(&mut self, bytes: &[u8]) {
        let uart = lpuart();
        for &byte in bytes {
            while !uart.STAT().read().TDRE() {}
            uart.DATA().write_value(regs::DATA(u32::from(byte)));
        }
    }

    fn sleep_until_activity(&mut self) {
        RX_BYTES.sleep_until_nonempty();
    }
}

/// The LP_FLEXCOMM4 interrupt body: drains the receive FIFO into the ring buffer.
pub fn on_interrupt() {
    let uart = lpuart();
    if uart.STAT().read().OR() {
        // Write-one-to-clear; the other flags written as 0 keep their reset configuration.
        uart.STAT().write(|w| w.set_OR(true));
        defmt::warn!("LPUART4 receive overrun: bytes were lost");
    }
    while !uart.FIFO().read().RXEMPT() {
        let byte = uart.DATA().read().0 as u8;
        if RX_BYTES.push(byte).is_err() {
            defmt::warn!("receive buffer full: a byte was lost");
        }
    }
}
