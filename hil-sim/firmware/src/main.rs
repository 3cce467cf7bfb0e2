//! Monitoring-firmware prototype for a Cortex-M4F (QEMU `mps2-an386`).
//!
//! Runs the small f32 reference model of `ringnet-core-f32` for [`STEPS`] steps and logs one
//! line over defmt (semihosting transport):
//!
//! ```text
//! digest=0x0123456789abcdef steps=1000 precision=f32
//! ```
//!
//! then exits through semihosting: status 0 on success, 1 on a solver error, a panic or a hard
//! fault. The integration test `tests/tests/firmware_qemu.rs` parses that line and compares the
//! digest with the host's `ringnet_core_f32::demo::reference_digest(steps)`; keep its format.
#![no_std]
#![no_main]

use cortex_m::peripheral::DWT;
use cortex_m_rt::{entry, exception, ExceptionFrame};
use cortex_m_semihosting::debug::{self, EXIT_FAILURE, EXIT_SUCCESS};
// Transport of the defmt frames: semihosting SYS_WRITE to the host's stdout.
use defmt_semihosting as _;
use ringnet_core_f32::demo::reference_digest;

/// Number of steps of the reference model. The host test reads it back from the log line.
const STEPS: u32 = 1000;

#[entry]
fn main() -> ! {
    // The DWT cycle counter does not count under QEMU (it reads 0); on hardware it does.
    let mut cp = cortex_m::Peripherals::take().unwrap_or_else(|| fail("peripherals taken twice"));
    cp.DCB.enable_trace();
    DWT::unlock();
    cp.DWT.enable_cycle_counter();
    let start = DWT::cycle_count();

    let result = reference_digest(STEPS);

    let cycles = DWT::cycle_count().wrapping_sub(start);
    match result {
        Ok(digest) => {
            defmt::println!(
                "digest={=u64:#018x} steps={=u32} precision={=str}",
                digest,
                STEPS,
                ringnet_core_f32::real::PRECISION
            );
            if cycles != 0 {
                defmt::println!("cycles={=u32}", cycles);
            } else {
                defmt::println!("cycles=unavailable (DWT CYCCNT not counting)");
            }
            debug::exit(EXIT_SUCCESS);
        }
        Err(e) => {
            defmt::println!("error: reference model failed: {}", e);
            debug::exit(EXIT_FAILURE);
        }
    }
    halt()
}

/// Logs `msg` and exits QEMU with a failure status.
fn fail(msg: &str) -> ! {
    defmt::println!("error: {=str}", msg);
    debug::exit(EXIT_FAILURE);
    halt()
}

/// Parks the core once semihosting exit has returned (it does not on QEMU).
fn halt() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    defmt::println!("panic: {}", defmt::Display2Format(info));
    debug::exit(EXIT_FAILURE);
    halt()
}

/// `defmt::panic!` and failed `defmt::assert!`s end here.
#[defmt::panic_handler]
fn defmt_panic() -> ! {
    debug::exit(EXIT_FAILURE);
    halt()
}

#[exception]
unsafe fn HardFault(frame: &ExceptionFrame) -> ! {
    defmt::println!("hard fault at pc={=u32:#010x}", frame.pc());
    debug::exit(EXIT_FAILURE);
    halt()
}
