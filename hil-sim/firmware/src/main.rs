//! Monitoring-firmware prototype for a Cortex-M4F (QEMU `mps2-an386`).
//!
//! 1. **Digital twin.** Runs the small f32 reference model of `ringnet-core-f32` for [`STEPS`]
//!    steps and logs one line over defmt (semihosting transport):
//!
//!    ```text
//!    digest=0x0123456789abcdef steps=1000 precision=f32
//!    ```
//!
//!    The integration test `tests/tests/firmware_qemu.rs` parses that line and compares the
//!    digest with the host's `ringnet_core_f32::demo::reference_digest(steps)`; keep its format.
//! 2. **Monitor.** Receives an instrument stream (`docs/wire-format.md`) on UART0 (RX
//!    interrupt into a queue, [`uart`]), decodes it with `wire::FrameDecoder` (bad frames are
//!    counted and skipped), runs `ringnet_core_f32::monitor::Monitor` on the frames and logs
//!    onsets and the end of the event.
//! 3. **Report.** On the stream's `End` frame, or once the stream has been idle for
//!    [`STREAM_IDLE_MS`] (the `End` frame was lost), it sends `0x00` and the
//!    `Frame::Event(EventReport)` frame on UART0 TX, logs the results, and exits. If no byte
//!    arrives within [`BOOT_IDLE_MS`] of the start of monitoring, it logs `no stream` and
//!    exits (the plain QEMU run of `cargo fw-run` and the digest test attach no stream).
//!
//! Exit through semihosting: status 0 on success (a report sent, or no stream), 1 on a solver
//! error, a panic or a fault. `hil-sim/qemu-uart.sh` runs it with UART0 on a TCP port.
#![no_std]
#![no_main]

mod clock;
mod runtime;
mod stack;
mod uart;

use cortex_m::peripheral::DWT;
use cortex_m_rt::{entry, exception};
use cortex_m_semihosting::debug::{self, EXIT_FAILURE, EXIT_SUCCESS};
use runtime::{fail, halt};
// Transport of the defmt frames: semihosting SYS_WRITE to the host's stdout.
use defmt_semihosting as _;
use ringnet_core_f32::demo::reference_digest;
use ringnet_core_f32::monitor::{Config, Monitor, Notice};
use ringnet_core_f32::wire::{self, FrameDecoder, RxCounts, MAX_FRAME};

/// Number of steps of the reference model. The host test reads it back from the log line.
const STEPS: u32 = 1000;
/// No byte within this long after monitoring starts: no stream attached, exit.
const BOOT_IDLE_MS: u32 = 2000;
/// After the first byte, this long without one ends the stream (its `End` frame was lost).
const STREAM_IDLE_MS: u32 = 1000;

#[entry]
fn main() -> ! {
    let sp0 = stack::paint();
    let mut cp = cortex_m::Peripherals::take().unwrap_or_else(|| fail("peripherals taken twice"));

    // 1. Digital twin. The DWT cycle counter does not count under QEMU (it reads 0); on
    // hardware it does.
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
        }
        Err(e) => {
            defmt::println!("error: reference model failed: {}", e);
            debug::exit(EXIT_FAILURE);
            halt()
        }
    }
    let twin_stack = stack::used(sp0);
    // Paint again for the monitor's own high-water mark (no interrupt is enabled yet).
    let sp1 = stack::paint();

    // 2. Monitor.
    clock::init(&mut cp.SYST);
    uart::init();
    defmt::println!(
        "monitor: listening on UART0 (no stream after {=u32} ms: exit)",
        BOOT_IDLE_MS
    );
    let mut decoder = FrameDecoder::new();
    let mut monitor = Monitor::new(Config::DEFAULT);
    let mut worst_ticks: u64 = 0;
    let mut total_ticks: u64 = 0;
    let mut last_byte_ms = clock::now_ms();
    let mut streaming = false;
    let mut chunk = [0u8; 64];
    let why = 'run: loop {
        let n = uart::take(&mut chunk);
        if n == 0 {
            let idle = clock::now_ms().wrapping_sub(last_byte_ms);
            if !streaming && idle >= BOOT_IDLE_MS {
                defmt::println!("no stream");
                defmt::println!(
                    "stack main_frame={=usize} twin={=usize} bytes",
                    stack::above(sp0),
                    twin_stack
                );
                debug::exit(EXIT_SUCCESS);
                halt()
            }
            if streaming && idle >= STREAM_IDLE_MS {
                break 'run "stream idle (End frame lost)";
            }
            uart::wait_for_bytes();
            continue;
        }
        streaming = true;
        last_byte_ms = clock::now_ms();
        for &b in &chunk[..n] {
            if b != wire::DELIMITER {
                let _ = decoder.push(b);
                continue;
            }
            // A delimiter completes a frame: time its decoding and monitoring, with interrupts
            // masked so that the receive handler's work is not counted.
            let (notice, ticks) = critical_section::with(|_| {
                let t0 = clock::counter();
                let notice = match decoder.push(b) {
                    Some(Ok(frame)) => monitor.push(&frame),
                    _ => None,
                };
                (notice, clock::elapsed(t0, clock::counter()) as u64)
            });
            worst_ticks = worst_ticks.max(ticks);
            total_ticks += ticks;
            match notice {
                Some(Notice::Onset {
                    sensor,
                    onset_us,
                    trigger_us,
                    first,
                }) => defmt::println!(
                    "onset sensor={=u16} onset_us={=u64} trigger_us={=u64} first={=bool}",
                    sensor,
                    onset_us,
                    trigger_us,
                    first
                ),
                Some(Notice::Ended { end_us }) => defmt::println!("event end_us={=u64}", end_us),
                Some(Notice::Stream) => defmt::println!("stream header"),
                Some(Notice::StreamEnd) => break 'run "End frame",
                None => {}
            }
        }
    };

    // 3. Report.
    let _ = decoder.finish();
    let d = decoder.stats();
    let rx = RxCounts {
        frames: d.frames,
        cobs: d.cobs,
        crc: d.crc,
        postcard: d.postcard,
        overlong: d.overlong,
        queue_overflow: uart::overflow(),
    };
    let report = monitor.report(rx);
    let mut out = [0u8; MAX_FRAME];
    let sent = match wire::encode(&wire::Frame::Event(report.clone()), &mut out) {
        Ok(len) => {
            uart::write_all(&[wire::DELIMITER]);
            uart::write_all(&out[..len]);
            len + 1
        }
        Err(e) => {
            defmt::println!("error: report does not encode: {}", e);
            0
        }
    };
    defmt::println!("stream ended: {=str}", why);
    for c in monitor.channels() {
        let (peak, peak_t) = c.peak.unwrap_or((0.0, 0));
        defmt::println!(
            "channel sensor={=u16} samples={=u32} baseline={=f32} drift_per_s={=f32} noise_rms={=f32} peak={=f32} peak_t_us={=u64} saturated={=u32} onset_us={}",
            c.sensor,
            c.samples,
            c.baseline,
            c.drift_per_s,
            c.noise_rms,
            peak,
            peak_t,
            c.saturated,
            c.onset_us
        );
    }
    let m = monitor.stats();
    defmt::println!(
        "rx bytes={=u32} frames={=u32} cobs={=u32} crc={=u32} postcard={=u32} overlong={=u32} truncated={=u32} queue_overflow={=u32}",
        uart::received(),
        d.frames,
        d.cobs,
        d.crc,
        d.postcard,
        d.overlong,
        d.truncated,
        rx.queue_overflow
    );
    defmt::println!(
        "monitor samples={=u32} unknown={=u32} out_of_order={=u32} dropouts={=u32} rejected_sensors={=u32}",
        m.samples,
        m.unknown,
        m.out_of_order,
        m.dropouts,
        m.rejected_sensors
    );
    defmt::println!(
        "frame_time max_ticks={=u64} total_ticks={=u64} frames={=u32} (SysTick at 25 MHz: wall time without -icount; instructions = ticks * 40 / 2^N under -icount shift=N)",
        worst_ticks,
        total_ticks,
        d.frames + d.bad()
    );
    defmt::println!(
        "stack main_frame={=usize} twin={=usize} monitor={=usize} bytes (below main's frame)",
        stack::above(sp0),
        twin_stack,
        stack::used(sp1)
    );
    defmt::println!(
        "event triggered={=bool} onset_us={=u64} onset_sensor={=u16} ended={=bool} end_us={=u64} duration_us={=u32} report_bytes={=usize}",
        report.triggered,
        report.onset_us,
        report.onset_sensor,
        report.ended,
        report.end_us,
        report.duration_us,
        sent
    );
    debug::exit(EXIT_SUCCESS);
    halt()
}

#[exception]
fn SysTick() {
    clock::on_tick();
}

/// Device interrupts (no peripheral access crate: cortex-m-rt's vector table sends every IRQ
/// here). IRQ 0 is UART0 RX; no other one is unmasked.
#[exception]
unsafe fn DefaultHandler(irqn: i16) {
    if irqn == uart::Irq::Uart0Rx as i16 {
        uart::on_rx_interrupt();
    } else {
        defmt::println!("error: unexpected exception or interrupt {=i16}", irqn);
        debug::exit(EXIT_FAILURE);
    }
}
