//! A flexlink controller on a Cortex-M, written by `flexlink firmware`: the scenario's
//! AMPC (`controller.rs`, its numbers compiled in) steps through the samples of
//! `replay.rs` and prints one `t,u` line per sample (17 significant digits) on
//! semihosting stdout, then exits through semihosting (failure on an error, which it
//! prints first), so that QEMU ends by itself.
//!
//! Built to measure, it prints what a step costs instead (`measure.rs`): run it
//! under `qemu-system-arm -icount shift=0,align=off`, whose virtual clock advances one
//! nanosecond per instruction.

#![no_std]
#![no_main]

mod controller;
mod measure;
mod replay;

use core::fmt::Write;
use core::panic::PanicInfo;

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hio};
use flexlink_core::Real;

use controller::{NX, Scalar};

#[entry]
fn main() -> ! {
    let ok = match hio::hstdout() {
        Ok(mut out) if replay::MEASURE => measure::run(&mut out).is_ok(),
        Ok(mut out) => run(&mut out).is_ok(),
        Err(()) => false,
    };
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    halt()
}

/// Every sample's command, or the first error.
fn run<W: Write>(out: &mut W) -> Result<(), ()> {
    let mut ampc = match controller::controller() {
        Ok(c) => c,
        Err(e) => {
            let _ = writeln!(out, "error: the controller refused its settings: {e:?}");
            return Err(());
        }
    };
    let mut x = [Scalar::ZERO; NX];
    for k in 0..replay::SAMPLES {
        for (xi, v) in x.iter_mut().zip(&replay::STATES[k]) {
            *xi = Scalar::from_f64(*v);
        }
        let t = replay::T[k];
        match ampc.step::<false>(&x) {
            Ok(u) => writeln!(out, "{t:.16e},{u:.16e}").map_err(|_| ())?,
            Err(e) => {
                let _ = writeln!(out, "error at sample {k} (t = {t}): {e:?}");
                return Err(());
            }
        }
    }
    Ok(())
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
