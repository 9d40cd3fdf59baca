//! What a step costs on this core, measured without a cycle counter: instructions per
//! step from SysTick under QEMU's `-icount shift=0` (its virtual clock advances 1 ns per
//! instruction, SysTick counts the board's clock), calibrated on a loop of a known
//! number of instructions; the step's stack from a painted stack; the controller's own
//! memory from its type.

use core::fmt::Write;

use cortex_m::peripheral::SYST;
use cortex_m::peripheral::syst::SystClkSource;
use flexlink_core::Real;

use crate::controller::{self, Controller, NX, Scalar};
use crate::replay;

/// What an unused stack word holds.
const PAINT: u32 = 0xDEAD_BEEF;
/// Samples measured (the first second of a 1 kHz move): the median and the maximum.
const MEASURED: usize = 1000;
/// The stack window painted below the measuring frame (a step needs far less; a depth
/// of the whole window would say the window was too small).
const WINDOW: usize = 32 * 1024;
/// Iterations of the calibration loop (two instructions each).
const CALIBRATION_LOOPS: u32 = 1_000_000;

unsafe extern "C" {
    /// The end of the static data (cortex-m-rt's linker script): the stack grows down
    /// to it.
    static __sheap: u32;
}

/// SysTick's count down since `start` (24 bits, so at most 16.7 M ticks apart).
fn ticks_since(start: u32) -> u32 {
    start.wrapping_sub(SYST::get_current()) & 0x00FF_FFFF
}

/// Ticks of `2 * CALIBRATION_LOOPS` instructions (`subs` and `bne` per loop).
fn calibration_ticks() -> u32 {
    let start = SYST::get_current();
    let mut n = CALIBRATION_LOOPS;
    // SAFETY: a register counted down to zero; no memory is touched.
    unsafe {
        core::arch::asm!("1:", "subs {0}, {0}, #1", "bne 1b", inout(reg) n);
    }
    core::hint::black_box(n);
    ticks_since(start)
}

/// Paint [`WINDOW`] bytes of free stack below the current frame (leaving `margin`
/// bytes); where the paint ends at the top.
#[inline(never)]
fn paint_below(margin: usize) -> usize {
    let top = cortex_m::register::msp::read() as usize - margin;
    let bottom = window_bottom(top);
    let mut p = bottom;
    while p < top {
        // SAFETY: between the static data and the live frame, nothing is in use.
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
    top
}

/// The window's lowest address: `WINDOW` below `top`, or the end of the static data.
fn window_bottom(top: usize) -> usize {
    top.saturating_sub(WINDOW).max(&raw const __sheap as usize)
}

/// The lowest word written since [`paint_below`] returned `top`: the depth used below.
fn used_below(top: usize) -> usize {
    let mut p = window_bottom(top);
    // SAFETY: reading words of the stack region painted above.
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    top - p
}

/// Every figure, one `key=value` line each.
pub fn run<W: Write>(out: &mut W) -> Result<(), ()> {
    let Some(peripherals) = cortex_m::Peripherals::take() else {
        return Err(());
    };
    let mut syst = peripherals.SYST;
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(0x00FF_FFFF);
    syst.clear_current();
    syst.enable_counter();
    let per_tick = (2 * CALIBRATION_LOOPS) as f64 / calibration_ticks().max(1) as f64;
    let mut ampc = controller::controller().map_err(|e| {
        let _ = writeln!(out, "error: the controller refused its settings: {e:?}");
    })?;
    let n = replay::SAMPLES.min(MEASURED);
    let mut kept = [0u32; MEASURED];
    let (mut worst, mut depth) = (0u32, 0usize);
    let mut x = [Scalar::ZERO; NX];
    for k in 0..n {
        for (xi, v) in x.iter_mut().zip(&replay::STATES[k]) {
            *xi = Scalar::from_f64(*v);
        }
        let top = paint_below(256);
        let start = SYST::get_current();
        let stepped = ampc.step::<false>(&x);
        let ticks = ticks_since(start);
        depth = depth.max(used_below(top));
        if let Err(e) = stepped {
            let _ = writeln!(out, "error at sample {k}: {e:?}");
            return Err(());
        }
        worst = worst.max(ticks);
        kept[k] = ticks;
    }
    let kept = &mut kept[..n];
    kept.sort_unstable();
    let median = kept[n / 2];
    let instructions = |t: u32| (t as f64 * per_tick) as u64;
    writeln!(out, "samples={n}").map_err(|_| ())?;
    writeln!(out, "instructions_per_tick={per_tick:.3}").map_err(|_| ())?;
    writeln!(out, "instructions_per_step_median={}", instructions(median)).map_err(|_| ())?;
    writeln!(out, "instructions_per_step_max={}", instructions(worst)).map_err(|_| ())?;
    writeln!(out, "stack_bytes={depth}").map_err(|_| ())?;
    writeln!(out, "controller_bytes={}", core::mem::size_of::<Controller>()).map_err(|_| ())
}
