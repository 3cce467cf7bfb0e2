//! Driver for UART0 of the MPS2 board (ARM CMSDK APB UART, QEMU `cmsdk-apb-uart`): interrupt
//! driven receive into a bounded byte queue, polled transmit.
//!
//! Register map (CMSDK TRM DDI0479, QEMU `hw/char/cmsdk-apb-uart.c`), base `0x4000_4000` on
//! `mps2-an386` (QEMU `hw/arm/mps2.c`: UART0 RX is IRQ 0, TX is IRQ 1, 25 MHz PCLK):
//!
//! | offset | register | bits used |
//! |---|---|---|
//! | 0x00 | DATA | read: received byte (clears RXFULL); write: byte to send |
//! | 0x04 | STATE | 0 TXFULL, 1 RXFULL, 2 TXOVERRUN, 3 RXOVERRUN (2, 3 write-1-to-clear) |
//! | 0x08 | CTRL | 0 TX enable, 1 RX enable, 2 TX int, 3 RX int, 4 TX overrun int, 5 RX overrun int |
//! | 0x0C | INTSTATUS | 0 TX, 1 RX, 2 TXO, 3 RXO (write 1 to clear) |
//! | 0x10 | BAUDDIV | PCLK / baud, at least 16 |
//!
//! The UART holds one received byte. The RX interrupt handler moves it into [`RX`], a
//! `heapless::spsc::Queue` inside a `critical_section::Mutex`. A full queue pauses the RX
//! interrupt until the main loop has taken bytes; bytes lost meanwhile are hardware overruns
//! (STATE.RXOVERRUN), counted ([`overflow`]). QEMU hands the UART the next byte of its character
//! backend only once the previous one has been read, so under QEMU nothing is lost, the count
//! stays 0 and the TCP connection paces the sender.

use core::cell::{Cell, RefCell};

use cortex_m::interrupt::InterruptNumber;
use critical_section::Mutex;
use heapless::spsc::Queue;

/// Base address of UART0.
const BASE: usize = 0x4000_4000;
const DATA: usize = 0x00;
const STATE: usize = 0x04;
const CTRL: usize = 0x08;
const INTSTATUS: usize = 0x0C;
const BAUDDIV: usize = 0x10;

const STATE_TXFULL: u32 = 1 << 0;
const STATE_RXFULL: u32 = 1 << 1;
const STATE_RXOVERRUN: u32 = 1 << 3;
const CTRL_TX_EN: u32 = 1 << 0;
const CTRL_RX_EN: u32 = 1 << 1;
const CTRL_RX_INTEN: u32 = 1 << 3;
const INT_RX: u32 = 1 << 1;
const INT_RXO: u32 = 1 << 3;

/// Peripheral clock of the MPS2 FPGA images, Hz.
const PCLK_HZ: u32 = 25_000_000;
/// Line rate: 115 200 Bd 8N1 (QEMU ignores it; real hardware would not).
const BAUD: u32 = 115_200;

/// Bytes the receive queue holds (a `spsc::Queue<_, N>` holds N − 1): 4 frames of the largest
/// size, 16 ms of the instrument stream at 1 kHz × 10 channels.
pub const RX_QUEUE: usize = 1024;

/// The receive queue, filled by the RX interrupt, drained by the main loop.
static RX: Mutex<RefCell<Queue<u8, RX_QUEUE>>> = Mutex::new(RefCell::new(Queue::new()));
/// Bytes lost: hardware overruns (a byte arrived before the previous one was read, e.g. while
/// the queue was full).
static OVERFLOW: Mutex<Cell<u32>> = Mutex::new(Cell::new(0));
/// The RX interrupt is disabled because the queue was full.
static PAUSED: Mutex<Cell<bool>> = Mutex::new(Cell::new(false));
/// Bytes received by the interrupt handler.
static RECEIVED: Mutex<Cell<u32>> = Mutex::new(Cell::new(0));

/// The device's interrupt lines that this firmware uses.
#[derive(Clone, Copy, Debug)]
pub enum Irq {
    /// UART0 receive.
    Uart0Rx = 0,
}

// SAFETY: `number` returns the variant's discriminant, a valid interrupt line of the
// mps2-an386 NVIC (IRQ 0 = UART0 RX), as the trait requires.
unsafe impl InterruptNumber for Irq {
    fn number(self) -> u16 {
        self as u16
    }
}

fn read(offset: usize) -> u32 {
    // SAFETY: BASE + offset is one of the UART0 registers listed in the module doc: a
    // device register of the MPS2 memory map, aligned, always mapped, with no memory
    // semantics Rust could rely on. Volatile keeps every access.
    unsafe { core::ptr::read_volatile((BASE + offset) as *const u32) }
}

fn write(offset: usize, value: u32) {
    // SAFETY: as in `read`; writing these registers has effects on the UART only.
    unsafe { core::ptr::write_volatile((BASE + offset) as *mut u32, value) }
}

/// Sets 115 200 Bd, enables transmit, receive and the receive interrupt, and unmasks it.
pub fn init() {
    write(CTRL, 0);
    write(BAUDDIV, PCLK_HZ / BAUD);
    write(INTSTATUS, 0xF);
    write(CTRL, CTRL_TX_EN | CTRL_RX_EN | CTRL_RX_INTEN);
    // SAFETY: unmasking can break mask-based critical sections; this firmware has none
    // (critical-section-single-core masks with PRIMASK) and the handler only touches the
    // queue and counters through `critical_section::with`.
    unsafe { cortex_m::peripheral::NVIC::unmask(Irq::Uart0Rx) };
}

/// The RX interrupt handler's work: moves received bytes into the queue while it has room.
///
/// The interrupt is acknowledged first, so a byte arriving while the handler runs raises it
/// again. When the queue is full, the RX interrupt is disabled instead of dropping the byte: it
/// waits in the UART until [`take`] has made room and enables it again. Under QEMU that is
/// lossless (QEMU delivers the next byte only once DATA has been read, and the TCP connection
/// paces the sender); on hardware further bytes would overrun the UART and be counted.
pub fn on_rx_interrupt() {
    critical_section::with(|cs| {
        write(INTSTATUS, INT_RX | INT_RXO);
        let mut q = RX.borrow_ref_mut(cs);
        let mut lost = 0u32;
        let mut got = 0u32;
        loop {
            let state = read(STATE);
            if state & STATE_RXOVERRUN != 0 {
                lost += 1;
                write(STATE, STATE_RXOVERRUN);
            }
            if state & STATE_RXFULL == 0 {
                break;
            }
            if q.is_full() {
                // QEMU's IRQ line follows INTSTATUS, not CTRL: clear it too.
                write(CTRL, CTRL_TX_EN | CTRL_RX_EN);
                write(INTSTATUS, INT_RX);
                PAUSED.borrow(cs).set(true);
                break;
            }
            // Reading DATA frees the UART for the next byte (QEMU delivers it at once).
            let byte = read(DATA) as u8;
            got += 1;
            let _ = q.enqueue(byte);
        }
        let o = OVERFLOW.borrow(cs);
        o.set(o.get().saturating_add(lost));
        let r = RECEIVED.borrow(cs);
        r.set(r.get().wrapping_add(got));
    });
}

/// Moves up to `out.len()` received bytes into `out`; returns how many.
pub fn take(out: &mut [u8]) -> usize {
    critical_section::with(|cs| {
        let mut q = RX.borrow_ref_mut(cs);
        let mut n = 0;
        for slot in out.iter_mut() {
            match q.dequeue() {
                Some(b) => {
                    *slot = b;
                    n += 1;
                }
                None => break,
            }
        }
        if n > 0 && PAUSED.borrow(cs).replace(false) {
            // Room again. The byte waiting in the UART raised no interrupt (INTSTATUS.RX is set
            // only on arrival with the interrupt enabled): pend the handler to take it.
            write(CTRL, CTRL_TX_EN | CTRL_RX_EN | CTRL_RX_INTEN);
            cortex_m::peripheral::NVIC::pend(Irq::Uart0Rx);
        }
        n
    })
}

/// Sleeps until an interrupt is pending unless received bytes are waiting.
pub fn wait_for_bytes() {
    critical_section::with(|cs| {
        if RX.borrow_ref(cs).is_empty() {
            // With interrupts masked, WFI still wakes on a pending interrupt, which then runs
            // when the critical section ends: no byte can slip in between check and sleep.
            cortex_m::asm::wfi();
        }
    });
}

/// Bytes lost so far (queue full or hardware overrun).
pub fn overflow() -> u32 {
    critical_section::with(|cs| OVERFLOW.borrow(cs).get())
}

/// Bytes received so far.
pub fn received() -> u32 {
    critical_section::with(|cs| RECEIVED.borrow(cs).get())
}

/// Sends `bytes`, waiting for the transmitter before each one.
pub fn write_all(bytes: &[u8]) {
    for &b in bytes {
        while read(STATE) & STATE_TXFULL != 0 {}
        write(DATA, b as u32);
    }
}
