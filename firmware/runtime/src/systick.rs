//! SysTick as the controller's clock and tick source, the same on every Cortex-M board: it
//! interrupts once per real-time period (the tick) and its down-counter, extended by the count of
//! those interrupts, is a cycle-resolution monotonic clock for measuring compute time. (QEMU does
//! not implement the DWT cycle counter, so SysTick serves both boards.)

use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::{SCB, SYST};

use crate::ports::{MicrosClock, PeriodOutOfRange, TickSource};

/// Largest SysTick reload value (a 24-bit counter).
const MAX_RELOAD: u32 = 0x00FF_FFFF;

/// SysTick periods elapsed since the last restart, counted by the SysTick exception.
static ELAPSED_PERIODS: AtomicU32 = AtomicU32::new(0);

/// The SysTick exception body: call it from the board's `#[exception] fn SysTick()`.
pub fn on_systick() {
    ELAPSED_PERIODS.fetch_add(1, Ordering::Release);
}

/// SysTick programmed to one interrupt per controller period (or its longest period in lockstep).
pub struct PeriodClock {
    syst: SYST,
    core_clock_hz: u32,
    period_cycles: u32,
}

impl PeriodClock {
    /// Takes SysTick, which runs from the core clock of `core_clock_hz` (at least 1 MHz), and
    /// starts it free running.
    pub fn new(mut syst: SYST, core_clock_hz: u32) -> Self {
        syst.disable_counter();
        syst.disable_interrupt();
        syst.set_clock_source(SystClkSource::Core);
        let mut clock = PeriodClock {
            syst,
            core_clock_hz,
            period_cycles: MAX_RELOAD + 1,
        };
        clock.restart(MAX_RELOAD + 1);
        clock
    }

    /// Core clock cycles per microsecond.
    fn cycles_per_us(&self) -> u32 {
        self.core_clock_hz / 1_000_000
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

    /// Core clock cycles since the last restart (monotonic, wraps after 2⁶⁴ cycles).
    fn now_cycles(&self) -> u64 {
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
}

impl MicrosClock for PeriodClock {
    /// Microseconds since the last restart, wrapping.
    fn now_us(&self) -> u32 {
        (self.now_cycles() / u64::from(self.cycles_per_us())) as u32
    }
}

impl TickSource for PeriodClock {
    /// Restarts SysTick with one interrupt every `period_us` (at most 2²⁴ core cycles: 0.84 s at
    /// 20 MHz, 1.40 s at 12 MHz).
    fn start_ticking(&mut self, period_us: u32) -> Result<(), PeriodOutOfRange> {
        let period_cycles = u64::from(period_us) * u64::from(self.cycles_per_us());
        if period_cycles < 2 || period_cycles > u64::from(MAX_RELOAD) + 1 {
            return Err(PeriodOutOfRange {
                period_us,
                max_period_us: (MAX_RELOAD + 1) / self.cycles_per_us(),
            });
        }
        self.restart(period_cycles as u32);
        Ok(())
    }

    /// Restarts SysTick with its longest period: it keeps serving the microsecond clock.
    fn stop_ticking(&mut self) {
        self.restart(MAX_RELOAD + 1);
    }

    fn ticks(&self) -> u32 {
        ELAPSED_PERIODS.load(Ordering::Acquire)
    }
}
