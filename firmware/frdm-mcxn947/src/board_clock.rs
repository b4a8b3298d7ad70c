//! Clock setup of the MCXN947: the core and the LPUART both run from FRO_12M.
//!
//! FRO_12M (SCG "SIRC") is on after reset, needs no PLL, flash wait-state or voltage changes, and
//! is the clock NXP's SDK examples give the debug UART on this board (`kFRO12M_to_FLEXCOMM4`).
//! A PID for six legs is a few hundred floating-point operations, tens of microseconds at most at
//! 12 MHz, far inside a 5–10 ms period, so
//! the paper's 150 MHz (PLL0 plus over-drive voltage) is not needed for the loop.

use mcx_pac::scg::SCG0;
use mcx_pac::syscon::SYSCON0;

/// Core clock (main_clk = FRO_12M, AHBCLKDIV = 1), which also drives SysTick.
pub const CORE_CLOCK_HZ: u32 = 12_000_000;
/// Functional clock of LP_FLEXCOMM4 (FRO_12M, divider 1).
pub const FLEXCOMM4_CLOCK_HZ: u32 = 12_000_000;

/// SCG `RCCR.SCS` / `CSR.SCS` value selecting SIRC (FRO_12M) as main_clk.
const SCS_FRO_12M: u8 = 2;
/// SYSCON `FCCLKSEL[n].SEL` value selecting FRO_12M (`kFRO12M_to_FLEXCOMMn`).
const FCCLKSEL_FRO_12M: u8 = 2;
/// LP_FLEXCOMM4 is the MCU-Link virtual COM port's UART.
const FLEXCOMM4: usize = 4;

/// Switches main_clk to FRO_12M, keeps AHBCLKDIV at 1, and feeds FRO_12M undivided to
/// LP_FLEXCOMM4.
pub fn init() {
    // SAFETY: SCG0 and SYSCON0 exist on the MCXN947; this runs once, before anything else uses
    // the clocks.
    let scg = unsafe { SCG0::instance() }.regs();
    let syscon = unsafe { SYSCON0::instance() }.regs();

    scg.SIRCCSR().modify(|w| w.set_SIRC_CLK_PERIPH_EN(true));
    scg.RCCR().modify(|w| w.set_SCS(SCS_FRO_12M));
    while scg.CSR().read().SCS() != SCS_FRO_12M {}
    syscon.AHBCLKDIV().modify(|w| w.set_DIV(0));

    syscon
        .FCCLKSEL(FLEXCOMM4)
        .write(|w| w.set_SEL(FCCLKSEL_FRO_12M));
    syscon.FLEXCOMMCLKDIV(FLEXCOMM4).write(|w| {
        w.set_DIV(0);
        w.set_RESET(false);
        w.set_HALT(false);
    });
    while syscon.FLEXCOMMCLKDIV(FLEXCOMM4).read().UNSTAB() {}
}
