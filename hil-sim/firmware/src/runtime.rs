//! What every firmware binary here needs from the runtime: failure and halt through
//! semihosting, and the panic and hard-fault handlers that log and exit QEMU with a failure
//! status.

use cortex_m_rt::{exception, ExceptionFrame};
use cortex_m_semihosting::debug::{self, EXIT_FAILURE};

/// Logs `msg` and exits QEMU with a failure status.
pub fn fail(msg: &str) -> ! {
    defmt::println!("error: {=str}", msg);
    debug::exit(EXIT_FAILURE);
    halt()
}

/// Parks the core once semihosting exit has returned (it does not on QEMU).
pub fn halt() -> ! {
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
