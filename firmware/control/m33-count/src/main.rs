//! Instructions per `update` of every closed-loop law on QEMU's Cortex-M33 (mps2-an505).
//!
//! Run under `qemu-system-arm -icount shift=0`, where the virtual clock advances exactly 1 ns per
//! executed instruction, so SysTick ticks count instructions. The program calibrates the ratio
//! itself with a loop of known length (two instructions per iteration), then times
//! [`UPDATES`] updates of each law on a moving reference and prints instructions per update via
//! semihosting. QEMU models no pipeline, caches or wait states: these are instruction counts, not
//! cycle counts (an M33 needs about 1–1.5 cycles per instruction on such code, more for the
//! soft-float f64 inside `libm`'s `sinf`/`cosf`).
#![no_std]
#![no_main]

use cortex_m::peripheral::{syst::SystClkSource, SYST};
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use stewart_control::kinematics::{legs_and_jacobian, Geometry};
use stewart_control::{AnyController, ControlInput, Controller};

/// Updates timed per law.
const UPDATES: usize = 200;
/// Iterations of the calibration loop.
const CALIBRATION_ITERATIONS: u32 = 200_000;

mod panic_exit {
    use core::panic::PanicInfo;
    use cortex_m_semihosting::debug;

    #[panic_handler]
    fn panic(_: &PanicInfo) -> ! {
        debug::exit(debug::EXIT_FAILURE);
        loop {}
    }
}

/// SysTick counts down from 0xFF_FFFF; elapsed ticks between two readings.
fn elapsed(start: u32, end: u32) -> u32 {
    start.wrapping_sub(end) & 0x00FF_FFFF
}

/// `2·n` instructions: `subs` and `bne` per iteration.
fn known_loop(n: u32) {
    let mut counter = n;
    // SAFETY: a register-only countdown loop; touches no memory.
    unsafe {
        core::arch::asm!("1:", "subs {0}, #1", "bne 1b", inout(reg) counter, options(nomem, nostack));
    }
    let _ = counter;
}

#[entry]
fn main() -> ! {
    let mut peripherals = cortex_m::Peripherals::take().expect("peripherals");
    let syst = &mut peripherals.SYST;
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(0x00FF_FFFF);
    syst.clear_current();
    syst.enable_counter();

    let start = SYST::get_current();
    known_loop(CALIBRATION_ITERATIONS);
    let calibration_ticks = elapsed(start, SYST::get_current());
    let instructions_per_tick = (2 * CALIBRATION_ITERATIONS) as f32 / calibration_ticks as f32;

    let geometry = Geometry::default();
    let inputs: [ControlInput; UPDATES] = core::array::from_fn(|k| {
        let t_s = k as f32 * 0.001;
        // A 1 Hz heave-and-roll motion, linearised in time over 0.2 s (no sin on the host side).
        let reference = [0.0, 0.0, 0.25 + 0.0314 * t_s, 0.1256 * t_s, 0.0, 0.0];
        let mut measured = reference;
        measured[2] -= 5e-5;
        ControlInput {
            t_s,
            measured_leg_m: legs_and_jacobian(&geometry, &measured).0.length_m,
            reference_leg_m: legs_and_jacobian(&geometry, &reference).0.length_m,
            measured_pose: None,
        }
    });
    let laws = stewart_control::benchmark_laws::benchmark_laws();
    hprintln!("instructions per SysTick tick: {}", instructions_per_tick);
    for (name, config) in laws.iter() {
        let mut controller = AnyController::new(config).expect("valid configuration");
        // The first update solves forward kinematics from a cold start; time the warm ones.
        let mut checksum = controller.update(&inputs[0])[0];
        let start = SYST::get_current();
        for input in inputs[1..].iter() {
            checksum += core::hint::black_box(controller.update(core::hint::black_box(input)))[0];
        }
        let ticks = elapsed(start, SYST::get_current());
        let per_update = ticks as f32 * instructions_per_tick / (UPDATES - 1) as f32;
        hprintln!(
            "{}: {} instructions per update (checksum {})",
            name,
            per_update as u32,
            checksum
        );
    }
    debug::exit(debug::EXIT_SUCCESS);
    loop {}
}
