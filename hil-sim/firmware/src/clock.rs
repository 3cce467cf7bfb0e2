//! Time base: SysTick on the processor clock (25 MHz on mps2-an386) with a 1 ms interrupt.
//!
//! Without `-icount` QEMU runs SysTick on the host's clock (wall time); with
//! `-icount shift=N` it advances 2^N ns per executed instruction, so [`ticks`] then counts
//! instructions (40 / 2^N per tick), not real cycles. The DWT cycle counter reads 0 under QEMU.

use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::{syst::SystClkSource, SYST};

/// SysTick ticks (processor clock) per ms.
pub const TICKS_PER_MS: u32 = 25_000;

static MS: AtomicU32 = AtomicU32::new(0);

/// Starts the 1 ms tick.
pub fn init(syst: &mut SYST) {
    start_counter(syst);
    syst.enable_interrupt();
}

/// Runs the SysTick counter over the 1 ms period without its interrupt (for timing code
/// before [`init`]).
pub fn start_counter(syst: &mut SYST) {
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(TICKS_PER_MS - 1);
    syst.clear_current();
    syst.disable_interrupt();
    syst.enable_counter();
}

/// The SysTick exception's work.
pub fn on_tick() {
    MS.fetch_add(1, Ordering::Relaxed);
}

/// Milliseconds since [`init`].
pub fn now_ms() -> u32 {
    MS.load(Ordering::Relaxed)
}

/// The SysTick counter now (counts down from `TICKS_PER_MS − 1`).
pub fn counter() -> u32 {
    SYST::get_current()
}

/// Ticks from counter value `start` to `end` of a region shorter than 1 ms (modulo 1 ms: a
/// longer region reads short). Uses the counter only, not the millisecond count, so it needs
/// no interrupt and is not misled by a wrap whose exception is still pending (under `-icount`
/// QEMU reloads the counter before it pends the exception).
pub fn elapsed(start: u32, end: u32) -> u32 {
    (start + TICKS_PER_MS - end.min(TICKS_PER_MS - 1)) % TICKS_PER_MS
}
