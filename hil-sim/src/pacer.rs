//! Plays a [`Schedule`] into a byte link at its real rate, faster on a virtual clock, or as
//! fast as the link takes it, and measures how late each frame went out.
//!
//! Slot `k` is due at wall instant `start + due_us / speed`. The pacer sleeps until then
//! (the last [`PlayOptions::spin`] of the wait in a yield loop, because a thread sleep
//! overshoots by tens of µs), passes the slot through the fault injector if there is one
//! (an injected delay is a pause before the write), writes it and flushes. **Lateness** of a
//! frame = the instant its slot's write returned − the instant it was due, in wall-clock time;
//! the frames of one slot share it. At `max` speed nothing is due at any particular time and
//! only the throughput is reported.

use crate::faults::{account, Accounting, FaultStats, Injector};
use crate::schedule::Schedule;
use ringnet_core::wire::DELIMITER;
use serde::Serialize;
use std::fmt;
use std::io::{self, Write};
use std::str::FromStr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How fast to play.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum Speed {
    /// Simulated time = wall time.
    RealTime,
    /// `factor` times faster than real time on the wall clock (0.5: half speed).
    Factor(f64),
    /// No pacing: each slot as soon as the link takes the previous one.
    Max,
    /// Live only: `factor` times faster than the *virtual* clock, whose time is the simulated
    /// time the running simulation has reached (`crate::live_play::VirtualClock`).
    Virtual(f64),
}

impl Speed {
    /// The factor between stream time and clock time (`None` for [`Speed::Max`]).
    pub fn factor(&self) -> Option<f64> {
        match self {
            Speed::RealTime => Some(1.0),
            Speed::Factor(f) | Speed::Virtual(f) => Some(*f),
            Speed::Max => None,
        }
    }

    /// Whether this is a [`Speed::Virtual`] clock.
    pub fn is_virtual(&self) -> bool {
        matches!(self, Speed::Virtual(_))
    }
}

impl fmt::Display for Speed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Speed::RealTime => f.write_str("real time"),
            Speed::Factor(x) => write!(f, "{x}× real time"),
            Speed::Max => f.write_str("as fast as the link takes it"),
            Speed::Virtual(x) if *x == 1.0 => f.write_str("the virtual clock (simulated time)"),
            Speed::Virtual(x) => write!(f, "{x}× the virtual clock (simulated time)"),
        }
    }
}

fn parse_factor(s: &str, x: &str) -> Result<f64, String> {
    let f: f64 = x.trim_end_matches(['x', 'X']).parse().map_err(|_| {
        format!(
            "{s:?} is not a speed: use `realtime`, `max`, a factor such as `20`, or (with \
             --live) `virtual` or `virtual:20`"
        )
    })?;
    if (0.001..=1e6).contains(&f) {
        Ok(f)
    } else {
        Err(format!(
            "speed {f} is out of range: give a factor from 0.001 to 1000000"
        ))
    }
}

impl FromStr for Speed {
    type Err = String;
    /// `realtime`, `max`, a factor such as `20` or `20x` (from 0.001 to 1e6), `virtual` or
    /// `virtual:FACTOR`.
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim() {
            "realtime" | "real-time" | "1" | "1x" => Ok(Speed::RealTime),
            "max" => Ok(Speed::Max),
            "virtual" => Ok(Speed::Virtual(1.0)),
            x => match x.strip_prefix("virtual:") {
                Some(v) => parse_factor(s, v).map(Speed::Virtual),
                None => parse_factor(s, x).map(Speed::Factor),
            },
        }
    }
}

/// Time since the start of a play.
pub trait Clock {
    /// The time elapsed since the clock started.
    fn now(&mut self) -> Duration;
    /// Returns at `t` (since the start) or as soon after as it can; at once if `t` has passed.
    fn sleep_until(&mut self, t: Duration);
    /// Pauses for `d` (an injected link delay).
    fn pause(&mut self, d: Duration) {
        let t = self.now() + d;
        self.sleep_until(t);
    }
}

/// The monotonic wall clock, sleeping to within `spin` of a deadline and yielding from there.
#[derive(Clone, Copy, Debug)]
pub struct WallClock {
    pub(crate) start: Instant,
    spin: Duration,
}

impl WallClock {
    /// A clock started now.
    pub fn new(spin: Duration) -> Self {
        WallClock {
            start: Instant::now(),
            spin,
        }
    }
}

impl Clock for WallClock {
    fn now(&mut self) -> Duration {
        self.start.elapsed()
    }
    fn sleep_until(&mut self, t: Duration) {
        loop {
            let now = self.start.elapsed();
            if now >= t {
                return;
            }
            let left = t - now;
            if left > self.spin {
                std::thread::sleep(left - self.spin);
            } else {
                std::thread::yield_now();
            }
        }
    }
}

/// Options of [`play`].
#[derive(Clone, Copy, Debug)]
pub struct PlayOptions {
    /// How fast.
    pub speed: Speed,
    /// The part of each wait spent yielding instead of sleeping.
    pub spin: Duration,
    /// Send one `0x00` first, so that a receiver drops any partial frame it holds.
    pub leading_delimiter: bool,
    /// Send the last slot (the end-of-stream frame) without faults, after a `0x00` that ends
    /// whatever partial frame the faults left, so that the receiver learns the stream ended.
    pub clean_end: bool,
    /// Set (e.g. by Ctrl-C) to stop before the next slot; the report says it was stopped.
    pub stop: Option<&'static AtomicBool>,
}

impl Default for PlayOptions {
    fn default() -> Self {
        PlayOptions {
            speed: Speed::RealTime,
            spin: Duration::from_micros(200),
            leading_delimiter: true,
            clean_end: true,
            stop: None,
        }
    }
}

/// Statistics of a set of lateness values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct LatenessStats {
    /// Frames measured.
    pub count: u64,
    /// Median, µs.
    pub median_us: f64,
    /// 99th percentile (nearest rank), µs.
    pub p99_us: f64,
    /// Largest, µs.
    pub max_us: f64,
    /// Mean, µs.
    pub mean_us: f64,
    /// Frames later than 1 ms.
    pub over_1ms: u64,
    /// Frames later than 5 ms.
    pub over_5ms: u64,
}

impl LatenessStats {
    /// Statistics of `values_ns` (nanoseconds; any order).
    pub fn of(values_ns: &[i64]) -> Self {
        if values_ns.is_empty() {
            return LatenessStats::default();
        }
        let mut v = values_ns.to_vec();
        v.sort_unstable();
        let n = v.len();
        // Nearest rank: the smallest value with at least p·n values at or below it.
        let rank = |p: f64| v[((p * n as f64).ceil() as usize).clamp(1, n) - 1] as f64 * 1e-3;
        LatenessStats {
            count: n as u64,
            median_us: rank(0.5),
            p99_us: rank(0.99),
            max_us: v[n - 1] as f64 * 1e-3,
            mean_us: v.iter().map(|&x| x as f64).sum::<f64>() / n as f64 * 1e-3,
            over_1ms: v.iter().filter(|&&x| x > 1_000_000).count() as u64,
            over_5ms: v.iter().filter(|&&x| x > 5_000_000).count() as u64,
        }
    }
}

impl fmt::Display for LatenessStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "lateness over {} frames: median {:.1} µs, p99 {:.1} µs, max {:.1} µs, mean {:.1} \
             µs; {} later than 1 ms, {} later than 5 ms",
            self.count,
            self.median_us,
            self.p99_us,
            self.max_us,
            self.mean_us,
            self.over_1ms,
            self.over_5ms
        )
    }
}

/// What a play did.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PlayReport {
    /// Slots written.
    pub slots: u64,
    /// Frames written (before faults).
    pub frames: u64,
    /// Bytes handed to the link (after faults).
    pub bytes_written: u64,
    /// Simulated span of the schedule, s.
    pub simulated_s: f64,
    /// Wall-clock time of the play, s.
    pub wall_s: f64,
    /// Stopped before the end ([`PlayOptions::stop`]).
    pub stopped: bool,
    /// Lateness of the frames (absent at `max` speed).
    pub lateness: Option<LatenessStats>,
    /// What the fault injector did (absent without one).
    pub faults: Option<FaultStats>,
    /// What a receiver will count (absent without an injector).
    pub accounting: Option<Accounting>,
    /// Every byte written (kept only with an injector).
    #[serde(skip)]
    pub emitted: Vec<u8>,
}

impl fmt::Display for PlayReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} frames in {} slots, {} bytes: {:.3} s simulated in {:.3} s wall ({:.2}× real \
             time, {:.0} kB/s)",
            self.frames,
            self.slots,
            self.bytes_written,
            self.simulated_s,
            self.wall_s,
            if self.wall_s > 0.0 {
                self.simulated_s / self.wall_s
            } else {
                f64::INFINITY
            },
            self.bytes_written as f64 / self.wall_s.max(1e-9) / 1e3
        )?;
        if let Some(l) = &self.lateness {
            writeln!(f, "  {l}")?;
        }
        if let Some(s) = &self.faults {
            writeln!(f, "  faults: {s}")?;
        }
        if let Some(a) = &self.accounting {
            writeln!(f, "  {a}")?;
        }
        Ok(())
    }
}

/// Writes slots to a link, through the fault injector if there is one, and keeps what the
/// accounting needs (shared by [`play`] and the live pacer).
pub(crate) struct SlotWriter<'a> {
    faults: Option<&'a mut Injector>,
    buf: Vec<u8>,
    /// Every byte written (kept only with an injector).
    emitted: Vec<u8>,
    /// The slots' bytes before faults (kept only with an injector).
    sent: Vec<u8>,
    pub(crate) bytes_written: u64,
}

impl<'a> SlotWriter<'a> {
    pub(crate) fn new(faults: Option<&'a mut Injector>) -> Self {
        SlotWriter {
            faults,
            buf: Vec::new(),
            emitted: Vec::new(),
            sent: Vec::new(),
            bytes_written: 0,
        }
    }

    /// The leading `0x00` ([`PlayOptions::leading_delimiter`]).
    pub(crate) fn leading<W: Write + ?Sized>(&mut self, link: &mut W) -> io::Result<()> {
        link.write_all(&[DELIMITER])?;
        self.bytes_written += 1;
        self.emitted.push(DELIMITER);
        Ok(())
    }

    /// Writes one slot and flushes; `clean`: the clean end ([`PlayOptions::clean_end`]).
    pub(crate) fn write<C: Clock, W: Write + ?Sized>(
        &mut self,
        slot: &[u8],
        clean: bool,
        clock: &mut C,
        link: &mut W,
    ) -> io::Result<()> {
        let bytes: &[u8] = match self.faults.as_deref_mut() {
            Some(inj) if !clean => {
                let d = inj.slot_delay();
                if d > Duration::ZERO {
                    clock.pause(d);
                }
                self.buf.clear();
                inj.apply(slot, &mut self.buf);
                &self.buf
            }
            Some(_) => {
                self.buf.clear();
                self.buf.push(DELIMITER);
                self.buf.extend_from_slice(slot);
                &self.buf
            }
            None => slot,
        };
        link.write_all(bytes)?;
        link.flush()?;
        if self.faults.is_some() {
            self.emitted.extend_from_slice(bytes);
            self.sent.extend_from_slice(slot);
        }
        self.bytes_written += bytes.len() as u64;
        Ok(())
    }

    /// Fills the report's byte count, fault statistics and accounting.
    pub(crate) fn finish(self, report: &mut PlayReport) {
        report.bytes_written = self.bytes_written;
        if let Some(inj) = self.faults {
            report.faults = Some(inj.stats());
            // A stopped play is compared with the part of the stream it sent.
            report.accounting = Some(account(&self.sent, &self.emitted));
            report.emitted = self.emitted;
        }
    }
}

/// Plays `schedule` into `link`; with `faults`, every byte goes through the injector (except
/// the clean end, see [`PlayOptions::clean_end`]) and the report says what a receiver counts.
pub fn play<C: Clock, W: Write + ?Sized>(
    schedule: &Schedule,
    opts: &PlayOptions,
    clock: &mut C,
    link: &mut W,
    faults: Option<&mut Injector>,
) -> io::Result<PlayReport> {
    let mut lateness: Vec<i64> = Vec::with_capacity(schedule.frame_count());
    let mut writer = SlotWriter::new(faults);
    let mut report = PlayReport {
        simulated_s: schedule.duration_us() as f64 * 1e-6,
        ..PlayReport::default()
    };
    let start = clock.now();
    if opts.leading_delimiter {
        writer.leading(link)?;
    }
    let last = schedule.slots.len().saturating_sub(1);
    for (k, slot) in schedule.slots.iter().enumerate() {
        if opts.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            report.stopped = true;
            break;
        }
        let due = opts
            .speed
            .factor()
            .map(|f| start + Duration::from_secs_f64(slot.due_us as f64 * 1e-6 / f));
        if let Some(due) = due {
            clock.sleep_until(due);
        }
        let clean = opts.clean_end && k == last && k > 0;
        writer.write(&slot.bytes, clean, clock, link)?;
        let done = clock.now();
        report.slots += 1;
        report.frames += slot.frames as u64;
        if let Some(due) = due {
            let late = done.as_nanos() as i64 - due.as_nanos() as i64;
            lateness.extend(std::iter::repeat_n(late, slot.frames));
        }
    }
    report.wall_s = (clock.now() - start).as_secs_f64();
    if opts.speed.factor().is_some() {
        report.lateness = Some(LatenessStats::of(&lateness));
    }
    writer.finish(&mut report);
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::faults::FaultConfig;
    use crate::schedule::{tests::stream, SensorFilter};
    use ringnet_core::wire::FrameDecoder;
    use std::cell::Cell;
    use std::rc::Rc;

    /// A fake clock: sleeping jumps to the deadline plus a fixed oversleep; every write costs
    /// a fixed time per byte (the link shares the clock).
    #[derive(Clone)]
    struct FakeClock {
        now: Rc<Cell<Duration>>,
        oversleep: Duration,
    }

    impl Clock for FakeClock {
        fn now(&mut self) -> Duration {
            self.now.get()
        }
        fn sleep_until(&mut self, t: Duration) {
            if t > self.now.get() {
                self.now.set(t + self.oversleep);
            }
        }
    }

    struct FakeLink {
        now: Rc<Cell<Duration>>,
        per_byte: Duration,
        bytes: Vec<u8>,
    }

    impl Write for FakeLink {
        fn write(&mut self, b: &[u8]) -> io::Result<usize> {
            self.now
                .set(self.now.get() + self.per_byte * b.len() as u32);
            self.bytes.extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    fn fake(oversleep_us: u64, per_byte_ns: u64) -> (FakeClock, FakeLink) {
        let now = Rc::new(Cell::new(Duration::ZERO));
        (
            FakeClock {
                now: now.clone(),
                oversleep: Duration::from_micros(oversleep_us),
            },
            FakeLink {
                now,
                per_byte: Duration::from_nanos(per_byte_ns),
                bytes: Vec::new(),
            },
        )
    }

    #[test]
    fn lateness_from_a_fake_clock() {
        let s = Schedule::from_frames(&stream(100), &SensorFilter::All).unwrap();
        let (mut clock, mut link) = fake(10, 100);
        let opts = PlayOptions {
            speed: Speed::Factor(2.0),
            ..PlayOptions::default()
        };
        let r = play(&s, &opts, &mut clock, &mut link, None).unwrap();
        // Each slot: 10 µs oversleep + its bytes at 100 ns; the first slot starts late by the
        // leading delimiter only (due at 0, no sleep).
        let lat: Vec<f64> = s
            .slots
            .iter()
            .enumerate()
            .map(|(k, sl)| {
                let write = sl.bytes.len() as f64 * 0.1;
                if k == 0 {
                    0.1 + write
                } else {
                    10.0 + write
                }
            })
            .collect();
        let l = r.lateness.unwrap();
        let max = lat.iter().cloned().fold(0.0, f64::max);
        assert!((l.max_us - max).abs() < 1e-6, "{l} vs {max}");
        assert_eq!(l.count, s.frame_count() as u64);
        assert!(l.median_us >= 10.0 && l.p99_us <= l.max_us, "{l}");
        // 99 ms of simulated time at 2×: 49.5 ms of wall time, plus the last slot's lateness.
        assert!((r.wall_s - 0.0495).abs() < 1e-4, "{}", r.wall_s);
        assert_eq!(link.bytes[0], 0);
        assert_eq!(&link.bytes[1..], &s.concatenated()[..]);
    }

    #[test]
    fn slow_link_makes_frames_late_and_max_speed_reports_none() {
        let s = Schedule::from_frames(&stream(50), &SensorFilter::All).unwrap();
        // 20 µs per byte: a 3-sample slot of ~50 bytes takes 1 ms, longer than its period at 2×.
        let (mut clock, mut link) = fake(0, 20_000);
        let opts = PlayOptions {
            speed: Speed::Factor(2.0),
            ..PlayOptions::default()
        };
        let r = play(&s, &opts, &mut clock, &mut link, None).unwrap();
        let l = r.lateness.unwrap();
        assert!(l.max_us > 10_000.0, "{l}");
        let (mut clock, mut link) = fake(0, 0);
        let opts = PlayOptions {
            speed: Speed::Max,
            ..PlayOptions::default()
        };
        let r = play(&s, &opts, &mut clock, &mut link, None).unwrap();
        assert!(r.lateness.is_none());
        assert_eq!(r.wall_s, 0.0);
    }

    #[test]
    fn percentiles() {
        let v: Vec<i64> = (1..=1000).map(|x| x * 1000).collect();
        let l = LatenessStats::of(&v);
        assert_eq!((l.median_us, l.p99_us, l.max_us), (500.0, 990.0, 1000.0));
        assert_eq!(LatenessStats::of(&[]).count, 0);
        // Strictly later than 1 ms / 5 ms.
        let l = LatenessStats::of(&[999_999, 1_000_000, 1_000_001, 5_000_000, 5_000_001, -3]);
        assert_eq!((l.over_1ms, l.over_5ms), (3, 1));
    }

    #[test]
    fn faults_clean_end_and_accounting() {
        let s = Schedule::from_frames(&stream(200), &SensorFilter::All).unwrap();
        let (mut clock, mut link) = fake(0, 0);
        let mut inj = Injector::new(
            "corrupt=0.01,burst=0.002,burst_len=12,delay=0.1,delay_ms=1,seed=5"
                .parse::<FaultConfig>()
                .unwrap(),
        );
        let opts = PlayOptions {
            speed: Speed::RealTime,
            ..PlayOptions::default()
        };
        let r = play(&s, &opts, &mut clock, &mut link, Some(&mut inj)).unwrap();
        assert_eq!(r.emitted, link.bytes);
        let a = r.accounting.unwrap();
        let mut d = FrameDecoder::new();
        let frames: Vec<_> = d.feed(&link.bytes).filter_map(|r| r.ok()).collect();
        assert_eq!(d.stats().bad() as u64, a.bad_frames);
        assert_eq!(d.stats().frames as u64, a.intact);
        assert!(a.bad_frames > 0 && a.pending_bytes == 0);
        // The end frame always arrives.
        assert_eq!(frames.last(), s.frames.last());
        let f = r.faults.unwrap();
        assert!(f.delays > 0);
        // Delays show up as lateness (1 ms each).
        assert!(r.lateness.unwrap().max_us >= 1000.0);
    }

    #[test]
    fn speeds_parse() {
        assert_eq!("realtime".parse::<Speed>().unwrap(), Speed::RealTime);
        assert_eq!("20x".parse::<Speed>().unwrap(), Speed::Factor(20.0));
        assert_eq!("max".parse::<Speed>().unwrap(), Speed::Max);
        assert!("fast".parse::<Speed>().unwrap_err().contains("realtime"));
        assert!("0".parse::<Speed>().unwrap_err().contains("range"));
        assert_eq!("virtual".parse::<Speed>().unwrap(), Speed::Virtual(1.0));
        assert_eq!("virtual:50".parse::<Speed>().unwrap(), Speed::Virtual(50.0));
        assert!("virtual:0".parse::<Speed>().unwrap_err().contains("range"));
        assert!("virtual:x"
            .parse::<Speed>()
            .unwrap_err()
            .contains("virtual:20"));
    }
}
