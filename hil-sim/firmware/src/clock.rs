//! Time base: SysTick on the processor clock (25 MHz on mps2-an386) with a 1 ms interrupt.
//!
//! Without `-icount` QEMU runs SysTick on the host's clock (wall time); with
//! `-icount shift=N` it advances 2^N ns per executed instruction, so [`ticks`] then counts
//! instructions (40 / 2^N per tick), not real cycles. The DWT cycle counter reads 0 under QEMU.

use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::{syst::SystClkSource, SCB, SYST};

/// SysTick ticks (processor clock) per ms.
pub const TICKS_PER_MS: u32 = 25_000;

static MS: AtomicU32 = AtomicU32::new(0);

/// Starts the 1 ms tick.
pub fn init(syst: &mut SYST) {
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(TICKS_PER_MS - 1);
    syst.clear_current();
    syst.enable_interrupt();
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

/// Processor-clock ticks since [`init`], read with interrupts masked (inside a critical
/// section): a counter wrap whose SysTick exception is still pending is added here. Exact for
/// regions shorter than 1 ms.
pub fn ticks_masked() -> u64 {
    let p1 = SCB::is_pendst_pending();
    let mut down = SYST::get_current();
    let p2 = SCB::is_pendst_pending();
    if p1 != p2 {
        // Wrapped between the two reads: read the counter again, after the wrap.
        down = SYST::get_current();
    }
    let ms = MS.load(Ordering::Relaxed) as u64 + p2 as u64;
    let into = TICKS_PER_MS - 1 - down.min(TICKS_PER_MS - 1);
    ms * TICKS_PER_MS as u64 + into as u64
}
