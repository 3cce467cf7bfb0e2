//! The coarse twin's cost per step on the Cortex-M4F (QEMU `mps2-an386`).
//!
//! Runs the monitoring unit's coarse twin (`ringnet_core_f32::demo::build_coarse`: a 2 × 2
//! net of octagon rings held at its corners, struck by a steel ball, through the whole
//! impact) for `COARSE_STEPS` steps, times every step on the SysTick counter, and logs one
//! line over defmt:
//!
//! ```text
//! tick_check loop_instructions=200000 ticks=…
//! coarse_twin digest=0x… steps=20000 first_step_ticks=… worst_step_ticks=… worst_step=… mean_step_ticks=… precision=f32
//! ```
//!
//! SysTick runs on the 25 MHz processor clock. Without `-icount` QEMU drives it from the
//! host's clock, so the ticks are emulation time; under `qemu -icount shift=0` every executed
//! instruction advances the clock 1 ns, so a tick is 40 instructions. The `tick_check` line
//! times a loop of a known instruction count to show that factor. The first step builds the
//! model's contact laws, shapes and first neighbour list (one-off work); the worst step is
//! the largest of the others, neighbour-list rebuilds included.
//! `tests/tests/firmware_twin.rs` runs it that way, compares the digest with the host's f32
//! digest and bounds the worst step (`docs/hil.md`, "The twin's worst case").
#![no_std]
#![no_main]

#[path = "../clock.rs"]
#[allow(dead_code)]
mod clock;
#[path = "../runtime.rs"]
mod runtime;
#[path = "../step_timing.rs"]
mod step_timing;

use cortex_m_rt::entry;
use cortex_m_semihosting::debug::{self, EXIT_SUCCESS};
use defmt_semihosting as _;
use ringnet_core_f32::demo::{build_coarse, CoarseStorage, COARSE_DT, COARSE_STEPS};
use ringnet_core_f32::{Error, Params, World};
use runtime::{fail, halt};
use step_timing::{report, time_steps, Timing};

#[entry]
fn main() -> ! {
    let mut cp = cortex_m::Peripherals::take().unwrap_or_else(|| fail("peripherals taken twice"));
    clock::start_counter(&mut cp.SYST);
    let start = clock::counter();
    count_down(LOOP_ITERATIONS);
    let ticks = clock::elapsed(start, clock::counter());
    defmt::println!(
        "tick_check loop_instructions={=u32} ticks={=u32}",
        2 * LOOP_ITERATIONS,
        ticks
    );
    report("coarse_twin", COARSE_STEPS, run());
    debug::exit(EXIT_SUCCESS);
    halt()
}

/// Iterations of the tick check's loop (two instructions each: 200,000 instructions, 5,000
/// ticks under `-icount shift=0`, well inside SysTick's 25,000-tick period).
const LOOP_ITERATIONS: u32 = 100_000;

/// Runs `n` iterations (`n` ≥ 1) of a two-instruction loop.
#[inline(never)]
fn count_down(n: u32) {
    // SAFETY: the loop decrements only the register it is given (`n`, declared inout) and
    // branches within itself while it is non-zero; it reads and writes no memory and no stack
    // (`nomem, nostack`), and the flags it changes are not declared preserved, so the compiler
    // assumes them clobbered. No Rust-visible state other than that register changes.
    unsafe {
        core::arch::asm!(
            "2:",
            "subs {n}, {n}, #1",
            "bne 2b",
            n = inout(reg) n => _,
            options(nomem, nostack),
        );
    }
}

/// Steps the twin through its impact, timing every step.
fn run() -> Result<Timing, Error> {
    let mut storage = CoarseStorage::new();
    let mut world = World::new(storage.buffers(), Params::new(COARSE_DT))?;
    build_coarse(&mut world)?;
    time_steps(&mut world, COARSE_STEPS)
}
