//! SysTick as the controller clock, the same on every Cortex-M board (the FRDM-MCXN947 firmware
//! compiles this file too): it interrupts once per
//! controller period (the real-time pace) and its down-counter, extended by the period count, is a
//! cycle-resolution monotonic clock for measuring compute time. (QEMU does not implement the DWT
//! cycle counter, so SysTick serves both boards.)

use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::{SCB, SYST};

/// Largest SysTick reload value (a 24-bit counter).
const MAX_RELOAD: u32 = 0x00FF_FFFF;

/// Controller periods elapsed since [`PeriodClock::start`], counted by the SysTick exception.
static ELAPSED_PERIODS: AtomicU32 = AtomicU32::new(0);

/// The SysTick exception body.
pub fn on_systick() {
    ELAPSED_PERIODS.fetch_add(1, Ordering::Release);
}

/// SysTick programmed to one interrupt per controller period.
pub struct PeriodClock {
    syst: SYST,
    core_clock_hz: u32,
    period_cycles: u32,
}

/// The requested period does not fit SysTick's 24-bit counter at this core clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq, defmt::Format)]
pub struct PeriodOutOfRange {
    pub period_us: u32,
}

impl PeriodClock {
    /// Takes SysTick; it runs from the core clock of `core_clock_hz`.
    pub fn new(mut syst: SYST, core_clock_hz: u32) -> Self {
        syst.disable_counter();
        syst.disable_interrupt();
        syst.set_clock_source(SystClkSource::Core);
        PeriodClock {
            syst,
            core_clock_hz,
            period_cycles: MAX_RELOAD + 1,
        }
    }

    /// Core clock cycles per microsecond.
    pub fn cycles_per_us(&self) -> u32 {
        self.core_clock_hz / 1_000_000
    }

    /// Restarts SysTick with one interrupt every `period_us` and resets the period count.
    pub fn start(&mut self, period_us: u32) -> Result<(), PeriodOutOfRange> {
        let period_cycles = u64::from(period_us) * u64::from(self.cycles_per_us());
        if period_cycles < 2 || period_cycles > u64::from(MAX_RELOAD) + 1 {
            return Err(PeriodOutOfRange { period_us });
        }
        self.restart(period_cycles as u32);
        Ok(())
    }

    /// Restarts SysTick with its longest period, for a session that is not paced by the clock
    /// (lockstep) but still measures compute time.
    pub fn start_free_running(&mut self) {
        self.restart(MAX_RELOAD + 1);
    }

    fn restart(&mut self, period_cycles: u32) {
        self.syst.disable_counter();
        self.period_cycles = period_cycles;
        self.syst.set_reload(period_cycles - 1);
        self.syst.clear_current();
        ELAPSED_PERIODS.store(0, Ordering::Release);
        self.syst.enable_interrupt();
        self.syst.enable_counter();
    }

    /// Controller periods elapsed since [`PeriodClock::start`].
    pub fn elapsed_periods(&self) -> u32 {
        ELAPSED_PERIODS.load(Ordering::Acquire)
    }

    /// Core clock cycles since [`PeriodClock::start`] (monotonic, wraps after 2^64 cycles).
    pub fn now_cycles(&self) -> u64 {
        critical_section::with(|_| {
            let mut periods = ELAPSED_PERIODS.load(Ordering::Acquire);
            let remaining = SYST::get_current();
            // A reload that happened inside this critical section has not been counted yet: the
            // exception is pending and the counter has restarted near the top.
            if SCB::is_pendst_pending() && remaining > self.period_cycles / 2 {
                periods = periods.wrapping_add(1);
            }
            let into_period = (self.period_cycles - 1).saturating_sub(remaining);
            u64::from(periods) * u64::from(self.period_cycles) + u64::from(into_period)
        })
    }

    /// Microseconds since the last (re)start, wrapping: the clock the protocol session uses to
    /// time the controller step.
    pub fn now_us(&self) -> u32 {
        (self.now_cycles() / u64::from(self.cycles_per_us())) as u32
    }

    /// Microseconds between two [`PeriodClock::now_cycles`] readings, saturated to `u32`.
    pub fn elapsed_us(&self, from_cycles: u64, to_cycles: u64) -> u32 {
        let us = to_cycles.saturating_sub(from_cycles) / u64::from(self.cycles_per_us());
        u32::try_from(us).unwrap_or(u32::MAX)
    }
}
