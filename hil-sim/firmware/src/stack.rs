//! Stack high-water mark: [`paint`] fills a window below the stack pointer with a pattern at
//! boot; [`used`] later finds the deepest word that no longer holds it.

/// Bytes painted below the stack pointer at [`paint`] time.
pub const WINDOW: usize = 512 * 1024;
const PATTERN: u32 = 0xC0FF_EE55;
/// Bytes left unpainted just below the stack pointer (this function's own use).
const MARGIN: usize = 256;

/// Fills `[sp − WINDOW, sp − MARGIN)` with the pattern; returns `sp`. Call first in `main`,
/// before any interrupt is enabled.
#[inline(never)]
pub fn paint() -> usize {
    let sp = cortex_m::register::msp::read() as usize;
    let mut a = (sp - WINDOW) & !3;
    while a < sp - MARGIN {
        // SAFETY: the address lies in RAM below the stack pointer: the stack starts at the top
        // of the 4 MiB RAM and static data occupies a few kB at its bottom, so the window holds
        // no Rust object; no interrupt is enabled yet and this loop makes no calls, so nothing
        // else uses that memory while it is written.
        unsafe { core::ptr::write_volatile(a as *mut u32, PATTERN) };
        a += 4;
    }
    sp
}

/// The deepest stack use below `sp` (what [`paint`] returned) since then, in bytes; `WINDOW`
/// means the window overflowed (the true use is at least that).
pub fn used(sp: usize) -> usize {
    let mut a = (sp - WINDOW) & !3;
    while a < sp - MARGIN {
        // SAFETY: a volatile read of a word of RAM inside the painted window (see `paint`);
        // it may hold stale stack data, which is only compared with the pattern.
        if unsafe { core::ptr::read_volatile(a as *const u32) } != PATTERN {
            break;
        }
        a += 4;
    }
    sp - a
}

extern "C" {
    /// Top of the stack (cortex-m-rt's linker script: the end of RAM).
    static _stack_start: u32;
    /// End of the static data (cortex-m-rt's linker script: `.data`, `.bss` and `.uninit`
    /// lie below it; 4-aligned).
    static __sheap: u32;
}

/// Fills all the RAM between the end of the static data and `MARGIN` below the stack pointer
/// with the pattern; returns `sp`. For stacks larger than [`WINDOW`] (a model's storage on
/// the stack). Call first in `main`, before any interrupt is enabled.
#[allow(dead_code)] // the mesh twin's binary, not the monitoring firmware
#[inline(never)]
pub fn paint_free() -> usize {
    let sp = cortex_m::register::msp::read() as usize;
    let mut a = core::ptr::addr_of!(__sheap) as usize;
    while a < sp - MARGIN {
        // SAFETY: the address lies in RAM between the end of all static data (`__sheap`) and
        // the stack pointer, so it holds no Rust object (there is no heap); no interrupt is
        // enabled yet and this loop makes no calls, so nothing else uses that memory while it
        // is written.
        unsafe { core::ptr::write_volatile(a as *mut u32, PATTERN) };
        a += 4;
    }
    sp
}

/// The deepest stack use below `sp` (what [`paint_free`] returned) since then, in bytes, and
/// the bytes of free RAM still holding the pattern below it (0: the stack reached the static
/// data).
#[allow(dead_code)] // the mesh twin's binary, not the monitoring firmware
pub fn used_free(sp: usize) -> (usize, usize) {
    let bottom = core::ptr::addr_of!(__sheap) as usize;
    let mut a = bottom;
    while a < sp - MARGIN {
        // SAFETY: a volatile read of a word of RAM inside the painted range (see
        // `paint_free`); it may hold stale stack data, which is only compared with the pattern.
        if unsafe { core::ptr::read_volatile(a as *const u32) } != PATTERN {
            break;
        }
        a += 4;
    }
    (sp - a, a - bottom)
}

/// Bytes between the top of the stack and `sp` (the frames above `main`'s stack pointer:
/// `main`'s own locals and the reset handler's).
pub fn above(sp: usize) -> usize {
    (core::ptr::addr_of!(_stack_start) as usize).saturating_sub(sp)
}
