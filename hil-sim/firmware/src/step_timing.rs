//! Timing a twin's steps on the SysTick counter ([`crate::clock`]): the first step (model
//! set-up: contact laws, shapes, the first neighbour list), the worst of the others and the
//! mean, in ticks (40 instructions a tick under `qemu -icount shift=0`).

use crate::clock;
use crate::runtime::fail;
use ringnet_core_f32::{Error, World};

/// What a timed run measured, in SysTick ticks.
pub struct Timing {
    pub digest: u64,
    /// The first step.
    pub first: u32,
    /// The largest of the other steps, and which step it was.
    pub worst: u32,
    pub worst_step: u32,
    /// Mean over all steps.
    pub mean: u32,
}

/// Steps `world` `steps` times (≥ 1), timing every step; returns the timing and the digest
/// after the last. SysTick's interrupt stays off, so no exception is counted in a step.
pub fn time_steps(world: &mut World<'_>, steps: u32) -> Result<Timing, Error> {
    let (mut first, mut worst, mut worst_step, mut total) = (0u32, 0u32, 0u32, 0u64);
    for k in 0..steps {
        let start = clock::counter();
        world.step()?;
        let ticks = clock::elapsed(start, clock::counter());
        if k == 0 {
            first = ticks;
        } else if ticks > worst {
            (worst, worst_step) = (ticks, k);
        }
        total += ticks as u64;
    }
    Ok(Timing {
        digest: world.digest(),
        first,
        worst,
        worst_step,
        mean: (total / steps.max(1) as u64) as u32,
    })
}

/// Logs a timed run of twin `name` over `steps` steps as one line (`<name> digest=…
/// steps=… first_step_ticks=… worst_step_ticks=… worst_step=… mean_step_ticks=…
/// precision=…`, which `tests/tests/firmware_qemu.rs` parses), or its error and fails.
pub fn report(name: &str, steps: u32, run: Result<Timing, Error>) {
    match run {
        Ok(t) => defmt::println!(
            "{=str} digest={=u64:#018x} steps={=u32} first_step_ticks={=u32} worst_step_ticks={=u32} worst_step={=u32} mean_step_ticks={=u32} precision={=str}",
            name,
            t.digest,
            steps,
            t.first,
            t.worst,
            t.worst_step,
            t.mean,
            ringnet_core_f32::real::PRECISION
        ),
        Err(e) => {
            defmt::println!("error: {=str} failed: {}", name, e);
            fail("twin failed")
        }
    }
}
