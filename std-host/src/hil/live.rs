//! `ringnet hil --live`: the scenario is simulated on a thread of its own while its instrument
//! stream is played as it is computed.
//!
//! ```text
//! simulation thread: experiment ─▶ Recorder ─▶ logger ─▶ LiveTap ──(mpsc: Handoff per step)──┐
//! this thread:       LiveStream (slots as they complete) ─▶ play_live (clock, faults) ─▶ link ◀┘
//! ```
//!
//! The logger hands frames over at the end of the solver step that made them final (see
//! `instruments::logger`): the stream opens when the transducers are zeroed, and the recorded
//! window starts when the trigger fires, with its pre-trigger part at once. The link is opened
//! and the live clock started when the first slot is complete, that is at the trigger: what
//! comes before (settling the net, the boulder's approach) runs ahead unpaced, and a unit that
//! boots when it is connected (QEMU with `wait=on`) starts when there is data for it. From then
//! on each slot is due when it would be in a replay of the recorded file, so the stream runs a
//! fixed latency behind the simulation, the recorded pre-trigger time (0.5 s by default).
//! `docs/hil.md` (live mode) has the reasons and the measured figures.

use super::{conclude, open_link, play_options, HilInputError, HilOptions, HilOutcome};
use super::{Played, Sent};
use crate::experiments::ModelSection;
use crate::instruments::LiveTap;
use crate::parallel::Pool;
use crate::run::{self, Progress};
use crate::scenario;
use anyhow::{anyhow, bail, Context};
use ringnet_hil::live_play::PACER_PRIORITY;
use ringnet_hil::{
    play_live, Handoff, Injector, LiveStream, RealtimePriority, Replies, VirtualClock, WallClock,
};
use std::io::Write;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc;
use std::time::Instant;

/// The simulation's hand-off failed: the live stream is no longer taking frames.
#[derive(Debug)]
struct StreamGone;

impl std::fmt::Display for StreamGone {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("the live stream stopped taking frames")
    }
}

impl std::error::Error for StreamGone {}

/// Runs `ringnet hil --live`.
pub(super) fn run_live(
    opts: &HilOptions,
    cancel: &'static AtomicBool,
    msg: &mut dyn Write,
) -> anyhow::Result<HilOutcome> {
    let is_scenario = opts
        .source
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    if !is_scenario {
        return Err(HilInputError(format!(
            "--live simulates a scenario while it streams it: give a scenario file (.toml), \
             not {}; a recorded stream is replayed without --live",
            opts.source.display()
        ))
        .into());
    }
    let sc = scenario::load(&opts.source)?;
    let settings = sc.instruments.clone().unwrap_or_default();
    if !matches!(sc.model, ModelSection::Rockfall(_)) || !settings.enabled {
        return Err(HilInputError(format!(
            "scenario {} records no instrument stream: --live needs a rockfall scenario with \
             [instruments] enabled (the default)",
            opts.source.display()
        ))
        .into());
    }
    let start = if settings.trigger.enabled {
        format!(
            "at the logger's trigger, with its {} s pre-trigger window: it runs {} s behind the \
             simulation",
            settings.trigger.pre_s, settings.trigger.pre_s
        )
    } else {
        format!(
            "once the transducers are zeroed ({} s after the release), with everything since \
             the release: it runs that far behind the simulation",
            settings.transducers.tare_s
        )
    };
    writeln!(
        msg,
        "simulating scenario {:?} live (up to {} s simulated); the stream starts {start}; \
         link {}, {}",
        sc.meta.name, sc.run.duration_s, opts.link, opts.speed
    )?;
    msg.flush()?;

    let (tx, rx) = mpsc::channel::<Handoff>();
    let tap: LiveTap = Box::new(move |frames, t_s| {
        tx.send(Handoff::now(frames.to_vec(), t_s))
            .map_err(|_| anyhow::Error::new(StreamGone))
    });
    let (played, simulated) = std::thread::scope(|scope| {
        let sim = scope.spawn(|| {
            let mut p = Progress::new(opts.progress);
            let r = run::simulate_live(
                &sc,
                &Pool::Serial,
                &mut |t, e| p.update(t, e),
                cancel,
                Some(tap),
            );
            p.finish();
            r
        });
        // Drops the receiver on its way out: a simulation still running then fails at its
        // next hand-off instead of running on for nothing.
        let played = stream(opts, LiveStream::new(rx, &opts.sensors), cancel, msg);
        let simulated = sim
            .join()
            .unwrap_or_else(|_| Err(anyhow!("the simulation thread panicked")));
        (played, simulated)
    });
    match simulated {
        Ok((out, wall)) => {
            if out.interrupted {
                writeln!(msg, "interrupted: the simulation stopped early")?;
            }
            writeln!(msg, "simulated in {wall:.2} s wall")?;
        }
        // The stream stopped (failed, or Ctrl-C) and the simulation could not hand over: the
        // stream's error, if any, is the one to report.
        Err(e) if e.chain().any(|c| c.is::<StreamGone>()) => {}
        Err(e) => return Err(e.context("the simulation failed during the live stream")),
    }
    conclude(opts, msg, played?)
}

/// Waits for the first slot, opens the link, plays the stream as it comes.
fn stream(
    opts: &HilOptions,
    mut live: LiveStream,
    cancel: &'static AtomicBool,
    msg: &mut dyn Write,
) -> anyhow::Result<Played> {
    let Some(first) = live.next_slot().context("the live stream")? else {
        bail!("the simulation ended before its instrument stream started");
    };
    writeln!(
        msg,
        "stream ready at t = {:.6} s simulated: opening link {}",
        first.sim_us as f64 / 1e6,
        opts.link
    )?;
    msg.flush()?;
    let mut link = open_link(opts, msg)?;
    let replies = link.reader.take().map(Replies::spawn);
    let mut injector = opts.faults.filter(|f| !f.is_clean()).map(Injector::new);
    let popts = play_options(opts, cancel);
    let writer = &mut *link.writer;
    let faults = injector.as_mut();
    let report = if opts.speed.is_virtual() {
        let mut clock = VirtualClock::default();
        play_live(&mut live, first, &popts, &mut clock, writer, faults).map(|mut r| {
            r.pacer = "normal priority (on the virtual clock it does not sleep)".into();
            r
        })
    } else {
        // A pacer that sleeps to each slot's due time preempts the simulation (and whatever
        // else runs at normal priority) when it wakes, if the system lets it.
        let (guard, pacer) = match opts.speed.factor() {
            None => (
                None,
                "normal priority (at max speed it does not sleep)".to_string(),
            ),
            Some(_) => match RealtimePriority::acquire() {
                Ok(g) => (Some(g), format!("SCHED_FIFO priority {PACER_PRIORITY}")),
                Err(e) => (
                    None,
                    format!(
                        "normal priority: SCHED_FIFO was refused ({e}); on a loaded machine \
                         frames will go out later (allow it with CAP_SYS_NICE or `ulimit -r \
                         {PACER_PRIORITY}`)"
                    ),
                ),
            },
        };
        let mut clock = WallClock::new(opts.spin);
        let r = play_live(&mut live, first, &popts, &mut clock, writer, faults);
        drop(guard);
        r.map(|mut r| {
            r.pacer = pacer;
            r
        })
    }
    .with_context(|| format!("writing to {}", link.description))?;
    write!(msg, "{report}")?;
    msg.flush()?;
    let s = &live.schedule;
    let sent = Sent {
        frames: s.frames.clone(),
        slots: report.play.slots as usize,
        bytes: report.slot_bytes as usize,
        t0_us: s.t0_us().unwrap_or(0),
        duration_s: report.play.simulated_s,
        filtered_out: s.filtered_out,
    };
    let now = Instant::now();
    Ok(Played {
        sent,
        play: report.play.clone(),
        replies,
        started: report.first_write.unwrap_or(now),
        ended: report.last_write.unwrap_or(now),
        live: Some(report),
        link: Some(link),
    })
}
