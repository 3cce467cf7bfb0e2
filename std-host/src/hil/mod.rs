//! `ringnet hil`: play an instrument stream into a byte link at its real rates (or faster on a
//! virtual clock), optionally through the seeded fault injector, and show what the monitoring
//! firmware at the other end reports back. The library is `ringnet-hil` (`hil-sim/`);
//! `docs/hil.md` describes the pipeline.
//!
//! The source is a recorded stream (`streams/instruments.bin` of `ringnet run`), replayed, or
//! a scenario file: the simulation runs first (a rockfall run takes minutes, at about 0.014×
//! real time) and its instrument stream is then played. With `--live` ([`live`]) the scenario
//! is simulated on a thread of its own while its stream is played as it is computed.
//!
//! This module owns the options, the replay and what both modes do once the stream is sent
//! (the reply, the messages, the report).

mod live;

use crate::instruments::STREAM_FILE;
use crate::output::atomic;
use crate::run::{self, Progress};
use crate::scenario;
use anyhow::{bail, Context};
use ringnet_core::monitor::{Config as MonitorConfig, Monitor};
use ringnet_core::wire::{DecodeStats, EventReport, Frame, RxCounts};
use ringnet_hil::{
    link, FaultConfig, Injector, LinkSpec, OpenOptions, PlayOptions, PlayReport, Received, Replies,
    Schedule, SensorFilter, Speed, WallClock,
};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::fmt;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// Invalid input to `ringnet hil` (exit status 2): names what was wrong and how to fix it.
#[derive(Debug)]
pub struct HilInputError(pub String);

impl fmt::Display for HilInputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for HilInputError {}

/// How `ringnet hil` was asked to run.
#[derive(Clone, Debug)]
pub struct HilOptions {
    /// A stream file or a scenario (`.toml`).
    pub source: PathBuf,
    /// Where to send it.
    pub link: LinkSpec,
    /// How fast.
    pub speed: Speed,
    /// Which sensors.
    pub sensors: SensorFilter,
    /// Link faults (`None`: a clean link).
    pub faults: Option<FaultConfig>,
    /// JSON report file.
    pub report: Option<PathBuf>,
    /// Wait for the firmware's `Event` frame after the stream (failure if none comes).
    pub expect_reply: bool,
    /// How long to wait for it.
    pub reply_timeout: Duration,
    /// How long to wait for the other end of the link.
    pub connect_timeout: Duration,
    /// The part of each wait spent yielding (finer timing, more CPU).
    pub spin: Duration,
    /// Progress of a simulation.
    pub progress: bool,
    /// Simulate the scenario and stream it as it is computed (`--live`).
    pub live: bool,
}

/// What `ringnet hil` did.
#[derive(Clone, Debug)]
pub struct HilOutcome {
    /// The play.
    pub play: PlayReport,
    /// What came back (links that can reply).
    pub received: Option<Received>,
    /// The firmware's event report, if one came back.
    pub event: Option<EventReport>,
    /// The same monitor run here on the frames sent (clean link).
    pub host_monitor: EventReport,
    /// Largest calibrated value and its instant per sensor, over the samples sent.
    pub host_peaks: BTreeMap<u16, (f64, u64)>,
    /// Seconds from the first byte to the arrival of the firmware's event report.
    pub reply_after_s: Option<f64>,
    /// Seconds from the stream's end (the last write returned) to that arrival.
    pub reply_after_end_s: Option<f64>,
    /// The live play's report (`--live`).
    pub live: Option<ringnet_hil::LiveReport>,
    /// The JSON report (also written to `--report`).
    pub report: Value,
}

/// The stream bytes of `source`: read from a stream file, or recorded by simulating a
/// scenario (`.toml`).
pub fn load_stream(
    source: &Path,
    progress: bool,
    cancel: &AtomicBool,
    msg: &mut dyn Write,
) -> anyhow::Result<Vec<u8>> {
    let is_scenario = source
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    if !is_scenario {
        return std::fs::read(source)
            .with_context(|| format!("cannot read stream file {}", source.display()));
    }
    let sc = scenario::load(source)?;
    let _ = writeln!(
        msg,
        "simulating scenario {:?} first (up to {} s simulated; a rockfall run takes minutes at \
         about 0.014× real time), then streaming its instruments",
        sc.meta.name, sc.run.duration_s
    );
    let mut p = Progress::new(progress);
    let result = run::simulate(&sc, &mut |t, e| p.update(t, e), cancel);
    p.finish();
    let (out, wall) = result?;
    if out.interrupted {
        bail!("interrupted during the simulation: nothing streamed");
    }
    let _ = writeln!(msg, "simulated in {wall:.1} s");
    out.recording
        .and_then(|r| r.streams.into_iter().find(|(n, _)| n == STREAM_FILE))
        .map(|(_, b)| b)
        .ok_or_else(|| {
            HilInputError(format!(
                "scenario {} records no instrument stream: only rockfall scenarios with \
                 [instruments] enabled (the default) do; give one, or a recorded \
                 streams/{STREAM_FILE}",
                source.display()
            ))
            .into()
        })
}

fn stats_json(s: &DecodeStats) -> Value {
    json!({
        "frames": s.frames, "cobs": s.cobs, "crc": s.crc, "postcard": s.postcard,
        "overlong": s.overlong, "truncated": s.truncated, "bad": s.bad(),
    })
}

/// The bad frames an [`EventReport`] counts.
pub fn report_bad_frames(rx: &RxCounts) -> u32 {
    rx.cobs + rx.crc + rx.postcard + rx.overlong
}

/// Runs `ringnet hil`; messages go to `msg`.
pub fn run_hil(
    opts: &HilOptions,
    cancel: &'static AtomicBool,
    msg: &mut dyn Write,
) -> anyhow::Result<HilOutcome> {
    if let Some(f) = &opts.faults {
        f.validate()
            .map_err(|e| HilInputError(format!("--faults: {e}")))?;
    }
    if opts.expect_reply && opts.link == LinkSpec::Stdout {
        return Err(HilInputError(
            "--expect-reply needs a link that can answer: use --link tcp:HOST:PORT, \
             listen:PORT, unix:PATH or pty (stdout only sends)"
                .into(),
        )
        .into());
    }
    if opts.live {
        return live::run_live(opts, cancel, msg);
    }
    if opts.speed.is_virtual() {
        return Err(HilInputError(format!(
            "--speed {}: the virtual clock is the time of a running simulation, so it needs \
             --live with a scenario file; to replay a recording faster, give a factor such as \
             `--speed 20`, or `--speed max`",
            play_speed_arg(opts.speed)
        ))
        .into());
    }
    let bytes = load_stream(&opts.source, opts.progress, cancel, msg)?;
    let schedule = Schedule::from_stream_bytes(&bytes, &opts.sensors).map_err(|e| {
        HilInputError(format!(
            "{}: {e} (with --sensors {:?})",
            opts.source.display(),
            opts.sensors
        ))
    })?;
    writeln!(
        msg,
        "{} frames ({} left out by --sensors), {} bytes, {:.3} s of stream from t = {:.6} s; \
         link {}, {}",
        schedule.frame_count(),
        schedule.filtered_out,
        schedule.byte_count(),
        schedule.duration_us() as f64 / 1e6,
        schedule.t0_us as f64 / 1e6,
        opts.link,
        opts.speed
    )?;
    msg.flush()?;

    let mut link = open_link(opts, msg)?;
    let replies = link.reader.take().map(Replies::spawn);
    let mut injector = opts.faults.filter(|f| !f.is_clean()).map(Injector::new);
    let mut clock = WallClock::new(opts.spin);
    let started = Instant::now();
    let play = ringnet_hil::play(
        &schedule,
        &play_options(opts, cancel),
        &mut clock,
        &mut *link.writer,
        injector.as_mut(),
    )
    .with_context(|| format!("writing to {}", link.description))?;
    let ended = Instant::now();
    write!(msg, "{play}")?;
    let sent = Sent {
        frames: schedule.frames.clone(),
        slots: schedule.slots.len(),
        bytes: schedule.byte_count(),
        t0_us: schedule.t0_us,
        duration_s: schedule.duration_us() as f64 / 1e6,
        filtered_out: schedule.filtered_out,
    };
    conclude(
        opts,
        msg,
        Played {
            sent,
            play,
            live: None,
            replies,
            started,
            ended,
            link: Some(link),
        },
    )
}

/// Opens the link, telling `msg` where it can be reached and what it connected to.
fn open_link(opts: &HilOptions, msg: &mut dyn Write) -> anyhow::Result<ringnet_hil::Link> {
    let link = link::open(
        &opts.link,
        &OpenOptions {
            timeout: opts.connect_timeout,
        },
        &mut |m| {
            let _ = writeln!(msg, "{m}");
            let _ = msg.flush();
        },
    )
    .with_context(|| format!("cannot open link {}", opts.link))?;
    writeln!(msg, "connected: {}", link.description)?;
    Ok(link)
}

fn play_options(opts: &HilOptions, cancel: &'static AtomicBool) -> PlayOptions {
    PlayOptions {
        speed: opts.speed,
        spin: opts.spin,
        stop: Some(cancel),
        ..PlayOptions::default()
    }
}

/// What was sent (a replayed or a live schedule), for the host's monitor and the report.
struct Sent {
    frames: Vec<Frame>,
    slots: usize,
    bytes: usize,
    t0_us: u64,
    duration_s: f64,
    filtered_out: usize,
}

/// A finished play, in either mode.
struct Played {
    sent: Sent,
    play: PlayReport,
    live: Option<ringnet_hil::LiveReport>,
    replies: Option<Replies>,
    /// The first write, and the return of the last one (the stream's end).
    started: Instant,
    ended: Instant,
    /// Kept open until the reply has come.
    link: Option<ringnet_hil::Link>,
}

/// After the stream: waits for the reply, compares it with the host's own monitor, writes the
/// messages and the report; fails if `--expect-reply` got none.
fn conclude(opts: &HilOptions, msg: &mut dyn Write, p: Played) -> anyhow::Result<HilOutcome> {
    let Played {
        sent,
        play,
        live,
        replies,
        started,
        ended,
        link,
    } = p;
    if play.stopped {
        writeln!(msg, "interrupted: the stream was not sent to its end")?;
    }
    let host_peaks = ringnet_hil::sampled_peaks(&sent.frames);
    let mut mon = Monitor::new(MonitorConfig::DEFAULT);
    for f in &sent.frames {
        mon.push(f);
    }
    let host_monitor = mon.report(RxCounts {
        frames: sent.frames.len() as u32,
        ..RxCounts::default()
    });

    let is_event = |r: &Received| r.frames.iter().any(|f| matches!(f, Frame::Event(_)));
    let received = replies.map(|r| {
        let wait = if opts.expect_reply {
            opts.reply_timeout
        } else {
            Duration::from_millis(200)
        };
        r.wait_until(wait, is_event);
        r.snapshot()
    });
    drop(link);
    let event = received.as_ref().and_then(|r| {
        r.frames.iter().rev().find_map(|f| match f {
            Frame::Event(e) => Some(e.clone()),
            _ => None,
        })
    });
    // When the report arrived: the firmware sends it as soon as it has processed the End
    // frame, so this is the end-to-end delivery time of the stream (socket buffers included).
    let arrival = received.as_ref().and_then(|r| {
        r.frames
            .iter()
            .zip(&r.arrivals)
            .find(|(f, _)| matches!(f, Frame::Event(_)))
            .map(|(_, t)| *t)
    });
    let since_end = |t: Instant| match t.checked_duration_since(ended) {
        Some(d) => d.as_secs_f64(),
        None => -ended.duration_since(t).as_secs_f64(),
    };
    let mut out = HilOutcome {
        play,
        received,
        event,
        host_monitor,
        host_peaks,
        reply_after_s: arrival.map(|t| t.duration_since(started).as_secs_f64()),
        reply_after_end_s: arrival.map(since_end),
        live,
        report: Value::Null,
    };
    write_reply(msg, &out)?;
    out.report = report_json(opts, &sent, &out)?;
    if let Some(path) = &opts.report {
        let text = serde_json::to_string_pretty(&out.report)? + "\n";
        atomic::write_bytes(path, text.as_bytes())?;
        writeln!(msg, "report written to {}", path.display())?;
    }
    if opts.expect_reply && out.event.is_none() {
        bail!(
            "no Event frame came back within {:?} of the stream's end (--expect-reply)",
            opts.reply_timeout
        );
    }
    Ok(out)
}

/// The messages about what came back: when the event report arrived, the frames received,
/// and the event compared with the host's monitor (or the host's onset alone).
fn write_reply(msg: &mut dyn Write, o: &HilOutcome) -> anyhow::Result<()> {
    if let (Some(t), Some(e)) = (o.reply_after_s, o.reply_after_end_s) {
        writeln!(
            msg,
            "event report arrived {t:.3} s after the first byte, {e:.3} s after the stream's \
             end: the stream reached the firmware at {:.2}× real time",
            o.play.simulated_s / t
        )?;
    }
    if let Some(r) = &o.received {
        writeln!(
            msg,
            "received {} bytes: {} frames, {} bad{}",
            r.bytes.len(),
            r.stats.frames,
            r.stats.bad(),
            if r.closed { ", link closed" } else { "" }
        )?;
        for f in &r.frames {
            if !matches!(f, Frame::Event(_)) {
                writeln!(msg, "  {f:?}")?;
            }
        }
    }
    let host = &o.host_monitor;
    if let Some(e) = &o.event {
        write_event(msg, e, host, &o.host_peaks, o.play.accounting.as_ref())?;
    } else {
        writeln!(
            msg,
            "host monitor on the frames sent: onset {}",
            if host.triggered {
                format!(
                    "{:.6} s on sensor {}",
                    host.onset_us as f64 / 1e6,
                    host.onset_sensor
                )
            } else {
                "none".into()
            }
        )?;
    }
    Ok(())
}

/// The JSON report of a play of `sent` (its `report` field left out).
fn report_json(opts: &HilOptions, sent: &Sent, o: &HilOutcome) -> anyhow::Result<Value> {
    let live_json = o
        .live
        .as_ref()
        .map(|l| -> anyhow::Result<Value> {
            let mut v = serde_json::to_value(l)?;
            if let Some(o) = v.as_object_mut() {
                o.remove("play");
            }
            Ok(v)
        })
        .transpose()?;
    Ok(json!({
        "source": opts.source.display().to_string(),
        "link": opts.link.to_string(),
        "speed": play_speed_json(opts.speed),
        "sensors": format!("{:?}", opts.sensors),
        "schedule": {
            "frames": sent.frames.len(), "slots": sent.slots,
            "bytes": sent.bytes, "t0_us": sent.t0_us,
            "duration_s": sent.duration_s,
            "filtered_out": sent.filtered_out,
        },
        "play": serde_json::to_value(&o.play)?,
        "live": live_json,
        "fault_config": opts.faults.map(serde_json::to_value).transpose()?,
        "received": o.received.as_ref().map(|r| json!({
            "bytes": r.bytes.len(), "decoder": stats_json(&r.stats), "closed": r.closed,
            "error": r.error,
            "frames": r.frames.iter().filter(|f| !matches!(f, Frame::Event(_)))
                .map(|f| format!("{f:?}")).collect::<Vec<_>>(),
        })),
        "event": o.event.as_ref().map(serde_json::to_value).transpose()?,
        "reply_after_s": o.reply_after_s,
        "reply_after_end_s": o.reply_after_end_s,
        "host_monitor": serde_json::to_value(&o.host_monitor)?,
        "host_peaks": o.host_peaks.iter().map(|(id, (p, t))| (id.to_string(), json!({
            "peak": p, "t_us": t,
        }))).collect::<serde_json::Map<_, _>>(),
    }))
}

fn play_speed_json(s: Speed) -> Value {
    match s {
        Speed::RealTime => json!(1.0),
        Speed::Factor(f) => json!(f),
        Speed::Max => json!("max"),
        Speed::Virtual(f) => json!(format!("virtual:{f}")),
    }
}

/// The `--speed` value as a user would write it.
fn play_speed_arg(s: Speed) -> String {
    match s {
        Speed::RealTime => "realtime".into(),
        Speed::Factor(f) => format!("{f}"),
        Speed::Max => "max".into(),
        Speed::Virtual(1.0) => "virtual".into(),
        Speed::Virtual(f) => format!("virtual:{f}"),
    }
}

fn write_event(
    msg: &mut dyn Write,
    e: &EventReport,
    host: &EventReport,
    peaks: &BTreeMap<u16, (f64, u64)>,
    acc: Option<&ringnet_hil::Accounting>,
) -> std::io::Result<()> {
    let us = |t: u64| format!("{:.6} s", t as f64 / 1e6);
    writeln!(msg, "firmware event report:")?;
    if e.triggered {
        writeln!(
            msg,
            "  onset {} on sensor {} (host monitor: {} on {}), end {}{}, duration {:.1} ms",
            us(e.onset_us),
            e.onset_sensor,
            us(host.onset_us),
            host.onset_sensor,
            us(e.end_us),
            if e.ended { "" } else { " (not ended)" },
            e.duration_us as f64 * 1e-3
        )?;
    } else {
        writeln!(msg, "  no event detected")?;
    }
    writeln!(
        msg,
        "  {:>6} {:>12} {:>12} {:>9} {:>10} {:>9}",
        "sensor", "peak", "host peak", "diff %", "peak t", "saturated"
    )?;
    for c in &e.channels {
        let hp = peaks.get(&c.sensor).map(|p| p.0).unwrap_or(f64::NAN);
        writeln!(
            msg,
            "  {:>6} {:>12.1} {:>12.1} {:>9.4} {:>10} {:>9}",
            c.sensor,
            c.peak,
            hp,
            (c.peak as f64 - hp) / hp.abs() * 100.0,
            us(c.peak_t_us as u64),
            c.saturated
        )?;
    }
    let rx = &e.rx;
    writeln!(
        msg,
        "  received {} frames, {} bad ({} COBS, {} CRC, {} invalid, {} overlong), {} bytes lost \
         to a full queue{}",
        rx.frames,
        report_bad_frames(rx),
        rx.cobs,
        rx.crc,
        rx.postcard,
        rx.overlong,
        rx.queue_overflow,
        match acc {
            Some(a) => format!(
                "; the injector predicted {} intact and {} bad",
                a.intact, a.bad_frames
            ),
            None => String::new(),
        }
    )
}
