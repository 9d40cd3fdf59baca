//! flexlink's no_std core on a Cortex-M: `flexlink_core::selfcheck`'s lines on
//! semihosting stdout, then an exit through semihosting (failure if a line could not be
//! written, or on a panic), so that QEMU ends by itself.

#![no_std]
#![no_main]

use core::panic::PanicInfo;

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hio};

#[entry]
fn main() -> ! {
    let written = match hio::hstdout() {
        Ok(mut out) => flexlink_core::selfcheck::run(&mut out).is_ok(),
        Err(()) => false,
    };
    debug::exit(if written {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    halt()
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    debug::exit(debug::EXIT_FAILURE);
    halt()
}

/// Without a debugger or an emulator the semihosting exit returns: wait, asleep.
fn halt() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}
