//! Ending the QEMU run: semihosting `SYS_EXIT` makes `qemu-system-arm` return 0 for success and
//! 1 for failure, so a panic or a fault fails the host-side test that launched QEMU.

use cortex_m_semihosting::debug::{self, EXIT_FAILURE};

/// Stops QEMU with a non-zero exit status.
pub fn exit_failure() -> ! {
    debug::exit(EXIT_FAILURE);
    // `SYS_EXIT` does not return under QEMU; on a debugger that ignores it, stay here.
    loop {
        cortex_m::asm::bkpt();
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    defmt::error!("panic: {}", defmt::Display2Format(info));
    exit_failure()
}

#[cortex_m_rt::exception]
unsafe fn HardFault(frame: &cortex_m_rt::ExceptionFrame) -> ! {
    defmt::error!("hard fault at pc {=u32:#010x}", frame.pc());
    exit_failure()
}
