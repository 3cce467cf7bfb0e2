//! The live pacer: writes the slots of a running simulation ([`LiveStream`]) when they fall
//! due, on the wall clock or on a virtual clock, and says when the simulation fell behind.
//!
//! * The **live clock** starts (time 0) once the first slot is ready and the link is open:
//!   what the simulation computes before its stream starts (for a rockfall run, the settle and
//!   approach phases before the logger's trigger) runs ahead unpaced. Slot `k` is due at clock
//!   time `due_us / speed`, `due_us` counted from the stream's first timed frame as in a replay.
//! * A slot is **behind** when it became ready (the hand-off that completed it) after it was
//!   due: the simulation had not computed it yet. It is written as soon as it is ready; its
//!   lateness (write returned − due, as in [`crate::play`]) includes the wait.
//! * **Virtual clock** ([`VirtualClock`], `--speed virtual`): the clock's time is the simulated
//!   time the simulation has reached since the stream started (a slot is ready at the
//!   simulated instant of its hand-off), and waits and writes take no time on it. It models a
//!   simulation that runs at exactly real time on an infinitely fast link, so its figures do
//!   not depend on the machine or its load: lateness is zero unless a slot is behind, and then
//!   it is how far behind. `virtual:F` makes the stream `F` times faster than the simulation.

use crate::faults::Injector;
use crate::live::{LiveStream, ReadySlot};
use crate::pacer::{Clock, LatenessStats, PlayOptions, PlayReport, SlotWriter, WallClock};
use serde::Serialize;
use std::fmt;
use std::io::{self, Write};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

/// A clock for a live play.
pub trait LiveClock: Clock {
    /// Starts the clock (time 0) at the first slot.
    fn start(&mut self, first: &ReadySlot);
    /// When `r` became ready, on this clock (zero if before the start).
    fn ready_at(&self, r: &ReadySlot) -> Duration;
    /// `wall` or `virtual`.
    fn name(&self) -> &'static str;
}

impl LiveClock for WallClock {
    fn start(&mut self, _first: &ReadySlot) {
        self.start = Instant::now();
    }
    fn ready_at(&self, r: &ReadySlot) -> Duration {
        r.at.saturating_duration_since(self.start)
    }
    fn name(&self) -> &'static str {
        "wall"
    }
}

/// The virtual clock: simulated time since the stream started; waits and writes take none.
#[derive(Clone, Copy, Debug, Default)]
pub struct VirtualClock {
    start_us: u64,
    now: Duration,
}

impl Clock for VirtualClock {
    fn now(&mut self) -> Duration {
        self.now
    }
    fn sleep_until(&mut self, t: Duration) {
        self.now = self.now.max(t);
    }
}

impl LiveClock for VirtualClock {
    fn start(&mut self, first: &ReadySlot) {
        self.start_us = first.sim_us;
        self.now = Duration::ZERO;
    }
    fn ready_at(&self, r: &ReadySlot) -> Duration {
        Duration::from_micros(r.sim_us.saturating_sub(self.start_us))
    }
    fn name(&self) -> &'static str {
        "virtual"
    }
}

/// What a live play did.
#[derive(Clone, Debug, Default, Serialize)]
pub struct LiveReport {
    /// Slots, frames, bytes, lateness, faults as for a replay (`wall_s`: wall-clock seconds
    /// from the first write to the last, on either clock).
    pub play: PlayReport,
    /// `wall` or `virtual`.
    pub clock: String,
    /// Simulated instant at which the live clock started (the hand-off of the first slot), s.
    pub started_sim_s: f64,
    /// Simulated instant of the stream's first timed frame (its due time 0), s; the stream runs
    /// `started_sim_s − t0_s` behind the simulation (the logger's recorded pre-trigger time).
    pub t0_s: f64,
    /// Some slot was not computed yet when it was due.
    pub fell_behind: bool,
    /// Slots and frames that were behind.
    pub slots_behind: u64,
    /// Frames in those slots.
    pub frames_behind: u64,
    /// How far behind the worst one was (ready − due), ms.
    pub max_behind_ms: f64,
    /// Stream time (due, s after `t0_s`) of the first slot behind.
    pub first_behind_s: Option<f64>,
    /// The smallest lead of the simulation over the stream (due − ready), ms, over the slots
    /// it completed after the clock started (those ready at the start, such as the
    /// pre-trigger window, are not a race); negative when it fell behind (absent at `max`
    /// speed, or when every slot was ready at the start).
    pub min_lead_ms: Option<f64>,
    /// The end-of-stream frame was sent.
    pub complete: bool,
    /// Bytes of the slots written, before faults (the leading `0x00` not counted).
    pub slot_bytes: u64,
    /// How the pacer thread was scheduled (filled in by the caller, see [`RealtimePriority`]).
    pub pacer: String,
    /// When the first byte was written.
    #[serde(skip)]
    pub first_write: Option<Instant>,
    /// When the last write returned (the stream's end).
    #[serde(skip)]
    pub last_write: Option<Instant>,
}

impl fmt::Display for LiveReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.play)?;
        if !self.pacer.is_empty() {
            writeln!(f, "  pacer thread: {}", self.pacer)?;
        }
        writeln!(
            f,
            "  {} clock started at t = {:.6} s simulated; the stream (from t = {:.6} s) ran \
             {:.3} s behind the simulation",
            self.clock,
            self.started_sim_s,
            self.t0_s,
            self.started_sim_s - self.t0_s
        )?;
        if self.fell_behind {
            writeln!(
                f,
                "warning: the simulation fell behind: {} slots ({} frames) were not computed \
                 when due, the worst by {:.3} ms, the first {:.3} s into the stream",
                self.slots_behind,
                self.frames_behind,
                self.max_behind_ms,
                self.first_behind_s.unwrap_or(0.0)
            )?;
        } else if self.play.lateness.is_some() {
            write!(f, "  kept up: every slot was computed before it was due")?;
            match self.min_lead_ms {
                Some(lead) => writeln!(f, ", the closest {lead:.3} ms before")?,
                None => writeln!(f)?,
            }
        }
        if !self.complete && !self.play.stopped {
            writeln!(f, "  the stream ended without its end-of-stream frame")?;
        }
        Ok(())
    }
}

/// Plays `stream` into `link` from its first slot `first` (taken by the caller, who opens the
/// link once it is ready); `clock` starts at `first`. With `faults` as in [`crate::play`].
pub fn play_live<C: LiveClock, W: Write + ?Sized>(
    stream: &mut LiveStream,
    first: ReadySlot,
    opts: &PlayOptions,
    clock: &mut C,
    link: &mut W,
    faults: Option<&mut Injector>,
) -> io::Result<LiveReport> {
    let mut writer = SlotWriter::new(faults);
    let mut lateness: Vec<i64> = Vec::new();
    let mut rep = LiveReport {
        clock: clock.name().into(),
        started_sim_s: first.sim_us as f64 * 1e-6,
        t0_s: stream.schedule.t0_us().unwrap_or(0) as f64 * 1e-6,
        ..LiveReport::default()
    };
    let factor = opts.speed.factor();
    clock.start(&first);
    let wall_start = Instant::now();
    rep.first_write = Some(wall_start);
    if opts.leading_delimiter {
        writer.leading(link)?;
    }
    let mut max_behind = Duration::ZERO;
    let mut next = Some(first);
    while let Some(r) = next.take() {
        if opts.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            rep.play.stopped = true;
            break;
        }
        // On the virtual clock, time moves on to when the simulation had the slot; on the
        // wall clock that instant has passed.
        let ready = clock.ready_at(&r);
        clock.sleep_until(ready);
        let due = factor.map(|f| Duration::from_secs_f64(r.slot.due_us as f64 * 1e-6 / f));
        if let Some(due) = due {
            if ready > Duration::ZERO {
                let lead = (due.as_secs_f64() - ready.as_secs_f64()) * 1e3;
                rep.min_lead_ms = Some(rep.min_lead_ms.map_or(lead, |m: f64| m.min(lead)));
            }
            if ready > due {
                rep.slots_behind += 1;
                rep.frames_behind += r.slot.frames as u64;
                max_behind = max_behind.max(ready - due);
                rep.first_behind_s
                    .get_or_insert(r.slot.due_us as f64 * 1e-6);
            }
            clock.sleep_until(due);
        }
        let clean = opts.clean_end && r.last && rep.play.slots > 0;
        writer.write(&r.slot.bytes, clean, clock, link)?;
        let done = clock.now();
        rep.last_write = Some(Instant::now());
        rep.play.slots += 1;
        rep.play.frames += r.slot.frames as u64;
        rep.slot_bytes += r.slot.bytes.len() as u64;
        rep.play.simulated_s = r.slot.due_us as f64 * 1e-6;
        rep.complete |= r.last;
        if let Some(due) = due {
            let late = done.as_nanos() as i64 - due.as_nanos() as i64;
            lateness.extend(std::iter::repeat_n(late, r.slot.frames));
        }
        next = stream.next_slot()?;
    }
    let end = *rep.last_write.get_or_insert_with(Instant::now);
    rep.play.wall_s = end.duration_since(wall_start).as_secs_f64();
    rep.fell_behind = rep.slots_behind > 0;
    rep.max_behind_ms = max_behind.as_secs_f64() * 1e3;
    if factor.is_some() {
        rep.play.lateness = Some(LatenessStats::of(&lateness));
    }
    writer.finish(&mut rep.play);
    Ok(rep)
}

/// The calling thread scheduled `SCHED_FIFO` at priority [`PACER_PRIORITY`] while this lives
/// (Linux), back to the normal policy when dropped. A pacer that sleeps between slots then
/// preempts the simulation, and everything else at normal priority, the moment it wakes.
/// Never for a thread that does not sleep (`max` speed, the virtual clock): it would take a
/// core from the simulation.
#[derive(Debug)]
pub struct RealtimePriority(());

/// The `SCHED_FIFO` priority of a live pacer (1–99; modest, below the kernel's own threads).
pub const PACER_PRIORITY: i32 = 10;

impl RealtimePriority {
    /// Asks for it; fails where it is not permitted (neither `CAP_SYS_NICE` nor an `rtprio`
    /// limit of at least [`PACER_PRIORITY`]) or not supported.
    pub fn acquire() -> io::Result<Self> {
        set_fifo(true)?;
        Ok(RealtimePriority(()))
    }
}

impl Drop for RealtimePriority {
    fn drop(&mut self) {
        let _ = set_fifo(false);
    }
}

#[cfg(target_os = "linux")]
fn set_fifo(on: bool) -> io::Result<()> {
    let (policy, priority) = if on {
        (libc::SCHED_FIFO, PACER_PRIORITY)
    } else {
        (libc::SCHED_OTHER, 0)
    };
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `param` is a valid sched_param that outlives the call, which only reads it;
    // pthread_self() is the calling thread, alive for the call.
    let r = unsafe { libc::pthread_setschedparam(libc::pthread_self(), policy, &param) };
    if r == 0 {
        Ok(())
    } else {
        Err(io::Error::from_raw_os_error(r))
    }
}

#[cfg(not(target_os = "linux"))]
fn set_fifo(_on: bool) -> io::Result<()> {
    Err(io::Error::new(
        io::ErrorKind::Unsupported,
        "real-time scheduling is only asked for on Linux",
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::live::Handoff;
    use crate::schedule::{tests::stream, SensorFilter};
    use crate::{Schedule, Speed};
    use ringnet_core::wire::Frame;
    use std::sync::mpsc;

    /// The frames of `stream(n)` handed over as a logger would: everything up to sample
    /// instant `burst` at once when the simulation reaches it, then each instant's frames
    /// when it reaches that instant, the end frame 1 µs after the last.
    fn handoffs(n: u32, burst: u32) -> Vec<Handoff> {
        let frames = stream(n);
        let t = |k: u32| 5000 + 1000 * k as u64;
        let instant = |f: &Frame| crate::schedule::frame_time_us(f);
        let mut out = Vec::new();
        let mut cur: Vec<Frame> = Vec::new();
        let mut cur_t = t(burst);
        for f in frames {
            match (&f, instant(&f)) {
                (Frame::End(_), _) => {
                    out.push(Handoff::now(std::mem::take(&mut cur), cur_t as f64 * 1e-6));
                    cur_t += 1;
                }
                (_, Some(ft)) if ft > cur_t => {
                    out.push(Handoff::now(std::mem::take(&mut cur), cur_t as f64 * 1e-6));
                    cur_t = ft;
                }
                _ => {}
            }
            cur.push(f);
        }
        out.push(Handoff::now(cur, cur_t as f64 * 1e-6));
        out.retain(|h| !h.frames.is_empty());
        out
    }

    fn run<C: LiveClock>(hs: Vec<Handoff>, speed: Speed, clock: &mut C) -> (LiveReport, Vec<u8>) {
        let (tx, rx) = mpsc::channel();
        for h in hs {
            tx.send(h).unwrap();
        }
        drop(tx);
        let mut s = LiveStream::new(rx, &SensorFilter::All);
        let first = s.next_slot().unwrap().unwrap();
        let opts = PlayOptions {
            speed,
            ..PlayOptions::default()
        };
        let mut link = Vec::new();
        let r = play_live(&mut s, first, &opts, clock, &mut link, None).unwrap();
        (r, link)
    }

    #[test]
    fn virtual_clock_keeps_up_exactly_and_counts_how_far_behind() {
        let replay = Schedule::from_frames(&stream(200), &SensorFilter::All).unwrap();
        let (r, link) = run(
            handoffs(200, 100),
            Speed::Virtual(1.0),
            &mut VirtualClock::default(),
        );
        assert_eq!(link[0], 0);
        assert_eq!(&link[1..], &replay.concatenated()[..]);
        let l = r.play.lateness.unwrap();
        assert_eq!(
            (l.count, l.max_us, l.over_1ms),
            (replay.frame_count() as u64, 0.0, 0)
        );
        assert!(!r.fell_behind && r.complete, "{r}");
        assert!((r.started_sim_s - 0.105).abs() < 1e-12 && (r.t0_s - 0.005).abs() < 1e-12);
        // The closest call among the slots computed after the start: 99 ms (the burst's 100 ms
        // less the 1 ms until an instant's slot is complete), 99.999 ms for the end slot.
        assert!((r.min_lead_ms.unwrap() - 99.0).abs() < 1e-9, "{r}");
        // Four times faster than the simulation: slot k (due 1000·k µs of stream, ÷ 4) is
        // ready when the simulation reaches the next instant, 1000·(k + 1) − 100 000 µs after
        // the clock started; the last one with the end frame, 1 µs after its own instant.
        let (r, _) = run(
            handoffs(200, 100),
            Speed::Virtual(4.0),
            &mut VirtualClock::default(),
        );
        let behind: Vec<f64> = (0..200u64)
            .map(|k| {
                let ready = match k {
                    0..99 => 0,
                    199 => 1000 * k - 100_000 + 1,
                    _ => 1000 * (k + 1) - 100_000,
                };
                (ready as f64 - 1000.0 * k as f64 / 4.0).max(0.0)
            })
            .collect();
        let n_behind = behind.iter().filter(|&&b| b > 0.0).count() as u64;
        assert!(r.fell_behind, "{r}");
        assert_eq!(r.slots_behind, n_behind);
        let worst = behind.iter().cloned().fold(0.0, f64::max);
        assert!((r.max_behind_ms - worst * 1e-3).abs() < 1e-9, "{r}");
        assert!((r.min_lead_ms.unwrap() + worst * 1e-3).abs() < 1e-9, "{r}");
        let first = behind.iter().position(|&b| b > 0.0).unwrap();
        assert!((r.first_behind_s.unwrap() - first as f64 * 1e-3).abs() < 1e-12);
        // Lateness on the virtual clock is how far behind.
        assert!((r.play.lateness.unwrap().max_us - worst).abs() < 1e-6);
        assert!(r
            .to_string()
            .contains("warning: the simulation fell behind"));
    }

    /// Either the thread runs `SCHED_FIFO` while the guard lives and normally after, or the
    /// request is refused as not permitted (no `CAP_SYS_NICE`, no `rtprio` limit).
    #[cfg(target_os = "linux")]
    #[test]
    fn realtime_priority_is_given_and_given_back_or_refused() {
        // SAFETY: a query about the calling thread, no memory passed.
        let policy = || unsafe { libc::sched_getscheduler(0) };
        assert_eq!(policy(), libc::SCHED_OTHER);
        match RealtimePriority::acquire() {
            Ok(g) => {
                assert_eq!(policy(), libc::SCHED_FIFO);
                drop(g);
                assert_eq!(policy(), libc::SCHED_OTHER);
            }
            Err(e) => assert_eq!(e.kind(), io::ErrorKind::PermissionDenied, "{e}"),
        }
    }

    #[test]
    fn wall_clock_sees_a_simulation_that_stalls() {
        // Everything ready at once: nothing behind at real time.
        let (r, _) = run(
            handoffs(30, 10),
            Speed::RealTime,
            &mut WallClock::new(Duration::from_micros(200)),
        );
        assert!(!r.fell_behind && r.complete, "{r}");
        // A simulation that stalls for 300 ms once the stream started: the slots due after the
        // first 10 ms of stream (at 1×) are behind, by up to 290 ms.
        let hs = handoffs(30, 10);
        let (tx, rx) = mpsc::channel();
        let mut hs = hs.into_iter();
        tx.send(hs.next().unwrap()).unwrap();
        let mut s = LiveStream::new(rx, &SensorFilter::All);
        let first = s.next_slot().unwrap().unwrap();
        let producer = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(300));
            for mut h in hs {
                h.at = Instant::now();
                tx.send(h).unwrap();
            }
        });
        let mut link = Vec::new();
        let mut clock = WallClock::new(Duration::from_micros(200));
        let r = play_live(
            &mut s,
            first,
            &PlayOptions::default(),
            &mut clock,
            &mut link,
            None,
        )
        .unwrap();
        producer.join().unwrap();
        assert!(r.fell_behind, "{r}");
        assert!(r.max_behind_ms > 100.0, "{r}");
        assert!(r.play.lateness.unwrap().over_5ms > 0);
        let replay = Schedule::from_frames(&stream(30), &SensorFilter::All).unwrap();
        assert_eq!(&link[1..], &replay.concatenated()[..]);
    }
}
