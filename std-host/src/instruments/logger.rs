//! The data logger, run on the instruments' items as they are produced: zero balance (tare) of
//! the transducers, the trigger with its pre-trigger ring buffer, the recorded window's own
//! counters, and the stream. A frame is encoded the moment it is final, into the stream file's
//! bytes and, for a live run, handed to a [`LiveTap`] after the solver step that made it final.
//!
//! Order of events, which fixes what "final" means:
//! 1. Items wait in a pending list until every transducer has read past its `tare_s` window
//!    (the zero balance is then known, and with it each channel's calibration).
//! 2. The stream opens: header and sensor descriptions. The pending items, then every later
//!    item, go through the trigger filter and the trigger in the order they were produced.
//! 3. The trigger passes nothing until it fires; then it releases its pre-trigger buffer (the
//!    last `pre_s`), the trigger event, and from then on each item as it comes, until the
//!    post-trigger window is over. With the trigger off every item passes.
//! 4. At the end of the run, the end-of-stream frame (counts, final state digest).
//!
//! Replaying the whole sequence at the end of a run gives the same frames in the same order:
//! the recorded stream file does not depend on whether anyone listened live.

use super::recorder::{Cam, Item, Link};
use super::settings::InstrumentSettings;
use crate::experiments::core_err;
use anyhow::Result;
use ringnet_core::sensors::{Edge, Trigger, TriggerConfig};
use ringnet_core::wire::{
    self, Calibration, Counts, EndOfStream, Frame, SensorCount, StreamHeader, TriggerEvent,
    FORMAT_VERSION, MAX_FRAME, MAX_SENSORS,
};
use std::collections::BTreeMap;

/// Receives the stream's frames live: the frames that became final during one solver step, in
/// stream order, and that step's simulated time (s, the stream's own time base). An error
/// stops the run.
pub type LiveTap = Box<dyn FnMut(&[Frame], f64) -> Result<()> + Send>;

/// What the logger recorded, for the tables and the summary.
pub(super) struct Logged {
    /// Each transducer's calibration after the zero balance (in `links` order).
    pub(super) cals: Vec<Calibration>,
    /// The recorded items (counters renumbered), with the trigger event among them.
    pub(super) recorded: Vec<Item>,
    /// The trigger event, if it fired.
    pub(super) event: Option<TriggerEvent>,
    /// No item of the pre-trigger window was overwritten.
    pub(super) pre_complete: bool,
    /// Items overwritten in the pre-trigger buffer.
    pub(super) overwritten: u32,
    /// The stream file: `0x00`, then every frame encoded.
    pub(super) bytes: Vec<u8>,
}

/// The logger once zeroed.
struct Zeroed {
    cals: Vec<Calibration>,
    /// The logger arms once every channel is zeroed.
    arm_us: Option<u64>,
    /// Absent with the trigger off.
    trigger: Option<Trigger<Item, Vec<Item>>>,
    /// Per channel: the last `average_samples` calibrated readings, how many so far, their sum.
    rings: Vec<(Vec<f64>, usize, f64)>,
    /// Sensor ids in stream order (for the end frame's counts).
    ids: Vec<u16>,
}

/// Everything the logger emits goes through here.
struct Out {
    recorded: Vec<Item>,
    counts: BTreeMap<u16, u32>,
    bytes: Vec<u8>,
    /// Frames final since the last [`Logger::flush_live`] (kept only with a tap).
    fresh: Vec<Frame>,
    live: Option<LiveTap>,
}

impl Out {
    fn put(&mut self, f: Frame) -> Result<()> {
        let mut buf = [0u8; MAX_FRAME];
        let n = wire::encode(&f, &mut buf).map_err(core_err)?;
        self.bytes.extend_from_slice(&buf[..n]);
        if self.live.is_some() {
            self.fresh.push(f);
        }
        Ok(())
    }

    /// Records an item: the logger counts what it recorded (its own counters), then encodes it.
    fn record(&mut self, mut it: Item) -> Result<()> {
        let counter = match &mut it {
            Item::Sample { s, .. } => Some((s.sensor, &mut s.counter)),
            Item::Camera { f, .. } => Some((f.camera, &mut f.counter)),
            Item::Trigger(_) => None,
        };
        if let Some((id, c)) = counter {
            let n = self.counts.entry(id).or_default();
            *c = *n;
            *n += 1;
        }
        self.put(match &it {
            Item::Sample { s, .. } => Frame::Sample(*s),
            Item::Camera { f, .. } => Frame::Camera(f.clone()),
            Item::Trigger(e) => Frame::Trigger(*e),
        })?;
        self.recorded.push(it);
        Ok(())
    }
}

/// The data logger of one run.
pub(super) struct Logger {
    settings: InstrumentSettings,
    scenario_digest: u64,
    tare_us: u64,
    nominal: Calibration,
    /// Transducer id → channel index.
    index: BTreeMap<u16, usize>,
    /// Per channel: first sample instant, (sum, count) of readings in the tare window, and
    /// whether a reading past the window has been seen.
    first_us: Vec<Option<u64>>,
    sums: Vec<(f64, u64)>,
    past_tare: Vec<bool>,
    pending: Vec<Item>,
    zeroed: Option<Zeroed>,
    event: Option<TriggerEvent>,
    scratch: Vec<Item>,
    out: Out,
}

impl Logger {
    /// A logger for transducers `ids` (in the recorder's order).
    pub(super) fn new(settings: &InstrumentSettings, scenario_digest: u64, ids: &[u16]) -> Self {
        let n = ids.len();
        Logger {
            settings: settings.clone(),
            scenario_digest,
            tare_us: (settings.transducers.tare_s * 1e6).round() as u64,
            nominal: settings.transducers.analog_config().calibration(),
            index: ids.iter().enumerate().map(|(i, &id)| (id, i)).collect(),
            first_us: vec![None; n],
            sums: vec![(0.0, 0); n],
            past_tare: vec![false; n],
            pending: Vec::new(),
            zeroed: None,
            event: None,
            scratch: Vec::new(),
            out: Out {
                recorded: Vec::new(),
                counts: BTreeMap::new(),
                bytes: vec![wire::DELIMITER],
                fresh: Vec::new(),
                live: None,
            },
        }
    }

    /// Hands every frame to `tap` as it becomes final (see [`Logger::flush_live`]).
    pub(super) fn set_live(&mut self, tap: LiveTap) {
        self.out.live = Some(tap);
    }

    /// Takes the next item the instruments produced.
    pub(super) fn push(&mut self, item: Item, links: &[Link], cams: &[Cam]) -> Result<()> {
        if self.zeroed.is_some() {
            return self.process(item);
        }
        if let Item::Sample { s, .. } = &item {
            let i = self.index[&s.sensor];
            let t0 = *self.first_us[i].get_or_insert(s.t_us);
            if s.t_us < t0 + self.tare_us {
                self.sums[i].0 += self.nominal.apply(s.raw);
                self.sums[i].1 += 1;
            } else {
                self.past_tare[i] = true;
            }
        }
        self.pending.push(item);
        // A channel's readings come in time order: none of its later readings can fall in its
        // tare window, so the zero balance is final.
        if self.past_tare.iter().all(|&p| p) {
            self.zero(links, cams)?;
        }
        Ok(())
    }

    /// Computes the calibrations, opens the stream and passes the pending items on.
    fn zero(&mut self, links: &[Link], cams: &[Cam]) -> Result<()> {
        let s = &self.settings;
        let cals: Vec<Calibration> = self
            .sums
            .iter()
            .map(|&(sum, n)| {
                let tare = if n > 0 { sum / n as f64 } else { 0.0 };
                Calibration {
                    gain: self.nominal.gain,
                    offset: (self.nominal.offset as f64 - tare) as f32,
                }
            })
            .collect();
        let arm_us = self
            .first_us
            .iter()
            .flatten()
            .map(|&t| t + self.tare_us)
            .max();
        let g = &s.trigger;
        let trigger = if g.enabled {
            let pre_us = (g.pre_s * 1e6).round() as u64;
            let post_us = (g.post_s * 1e6).round() as u64;
            let rates: u64 = links
                .iter()
                .map(|_| s.transducers.rate_hz as u64)
                .chain(cams.iter().map(|c| c.cfg.fps as u64))
                .map(|r| (pre_us * r).div_ceil(1_000_000) + 4)
                .sum();
            let storage = vec![Item::default(); rates.max(1) as usize];
            let first_id = links.first().map_or(0, |l| l.id);
            let tcfg = TriggerConfig {
                sensor: g.channel.map_or(first_id, |c| c as u16),
                calibration: cals.first().copied().unwrap_or(self.nominal),
                threshold: g.threshold_n,
                edge: Edge::Rising,
                pre_us,
                post_us,
            };
            Some(Trigger::new(tcfg, storage).map_err(core_err)?)
        } else {
            None
        };
        let n_avg = g.average_samples as usize;
        let mut infos = Vec::with_capacity(links.len() + cams.len());
        for (l, cal) in links.iter().zip(&cals) {
            let mut info = l.sensor.info(&l.name);
            info.calibration = *cal;
            infos.push(info);
        }
        for c in cams {
            infos.push(c.cam.info(c.name));
        }
        self.out.put(Frame::Header(StreamHeader {
            version: FORMAT_VERSION,
            scenario_digest: self.scenario_digest,
            seed: s.seed,
            sensor_count: infos.len() as u16,
        }))?;
        let ids = infos.iter().map(|i| i.id).collect();
        for info in infos {
            self.out.put(Frame::Sensor(info))?;
        }
        self.zeroed = Some(Zeroed {
            cals,
            arm_us,
            trigger,
            rings: vec![(vec![0.0; n_avg], 0, 0.0); links.len()],
            ids,
        });
        for item in std::mem::take(&mut self.pending) {
            self.process(item)?;
        }
        Ok(())
    }

    /// One item through the trigger filter and the trigger (zeroed logger).
    fn process(&mut self, item: Item) -> Result<()> {
        let Some(z) = self.zeroed.as_mut() else {
            return Ok(());
        };
        let Some(tr) = z.trigger.as_mut() else {
            return self.out.record(item);
        };
        let g = &self.settings.trigger;
        let n_avg = g.average_samples as usize;
        let mut from = None;
        let level = match &item {
            Item::Sample { s: smp, .. } => {
                let i = self.index[&smp.sensor];
                let x = z.cals[i].apply(smp.raw);
                let (ring, filled, sum) = &mut z.rings[i];
                let slot = *filled % n_avg;
                if *filled >= n_avg {
                    *sum -= ring[slot];
                }
                ring[slot] = x;
                *sum += x;
                *filled += 1;
                let armed = z.arm_us.is_some_and(|a| smp.t_us >= a);
                let watched = g.channel.is_none_or(|c| c == smp.sensor as u32);
                from = Some(smp.sensor);
                (armed && watched && *filled >= n_avg).then(|| *sum / n_avg as f64)
            }
            _ => None,
        };
        let mut passed = std::mem::take(&mut self.scratch);
        let fired = tr.push(item, level, |x| passed.push(x));
        let mut result = Ok(());
        for x in passed.drain(..) {
            if result.is_ok() {
                result = self.out.record(x);
            }
        }
        self.scratch = passed;
        result?;
        if let Some(mut e) = fired {
            e.sensor = from.unwrap_or(e.sensor);
            self.out.record(Item::Trigger(e))?;
            self.event = Some(e);
        }
        Ok(())
    }

    /// Hands the frames final since the last call to the live tap, stamped `t_s`.
    pub(super) fn flush_live(&mut self, t_s: f64) -> Result<()> {
        if let Some(tap) = self.out.live.as_mut() {
            if !self.out.fresh.is_empty() {
                tap(&self.out.fresh, t_s)?;
                self.out.fresh.clear();
            }
        }
        Ok(())
    }

    /// Ends the stream (zeroing now if the run ended inside the tare window): the end frame
    /// with the counts and `state_digest`, handed live stamped `t_s`.
    pub(super) fn finish(
        mut self,
        links: &[Link],
        cams: &[Cam],
        state_digest: u64,
        t_s: f64,
    ) -> Result<Logged> {
        if self.zeroed.is_none() {
            self.zero(links, cams)?;
        }
        let z = self.zeroed.take().expect("zeroed above");
        let mut end = Counts::new();
        for &sensor in &z.ids {
            let count = self.out.counts.get(&sensor).copied().unwrap_or(0);
            end.push(SensorCount { sensor, count })
                .map_err(|_| anyhow::anyhow!("more than {MAX_SENSORS} sensors"))?;
        }
        self.out.put(Frame::End(EndOfStream {
            counts: end,
            state_digest,
        }))?;
        self.flush_live(t_s)?;
        let (pre_complete, overwritten) = z
            .trigger
            .as_ref()
            .map_or((true, 0), |t| (t.pre_trigger_complete(), t.overwritten()));
        Ok(Logged {
            cals: z.cals,
            recorded: self.out.recorded,
            event: self.event,
            pre_complete,
            overwritten,
            bytes: self.out.bytes,
        })
    }
}
