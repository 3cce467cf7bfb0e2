//! The link twin's digest and cost per step on the Cortex-M4F (QEMU `mps2-an386`).
//!
//! Runs `ringnet_core_f32::demo::build_link_twin` (a 2 × 2 net of link rings, ring loops
//! through shared link nodes, struck by a ball: `docs/hil.md`, "The link twin") for
//! `LINK_TWIN_STEPS` steps, times every step on the SysTick counter and logs, over defmt:
//!
//! ```text
//! link_twin digest=0x… steps=8000 first_step_ticks=… worst_step_ticks=… worst_step=… mean_step_ticks=… precision=f32
//! ```
//!
//! `tests/tests/firmware_qemu.rs` runs it under `qemu -icount shift=0` (40 instructions a
//! tick), compares the digest with the host's `demo::link_twin_digest(steps)` and bounds the
//! worst and mean steps; keep the line's format.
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
use ringnet_core_f32::demo::{
    build_link_twin, link_twin_params, LinkTwinLoops, LinkTwinStorage, LINK_TWIN_STEPS,
};
use ringnet_core_f32::{Error, World};
use runtime::{fail, halt};
use step_timing::{report, time_steps, Timing};

#[entry]
fn main() -> ! {
    let mut cp = cortex_m::Peripherals::take().unwrap_or_else(|| fail("peripherals taken twice"));
    clock::start_counter(&mut cp.SYST);
    report("link_twin", LINK_TWIN_STEPS, run());
    debug::exit(EXIT_SUCCESS);
    halt()
}

/// Steps the twin through its impact, timing every step.
fn run() -> Result<Timing, Error> {
    let mut storage = LinkTwinStorage::new();
    let mut loops = LinkTwinLoops::new();
    let mut world = World::new(storage.buffers(), link_twin_params())?;
    world.attach_ring_loops(loops.buffers())?;
    build_link_twin(&mut world)?;
    time_steps(&mut world, LINK_TWIN_STEPS)
}
