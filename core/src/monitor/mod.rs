//! Impact monitoring as a monitoring unit runs it on the received instrument stream: per force
//! channel baseline and drift tracking, onset detection with a pre-trigger buffer, peak force
//! and its time, saturation count, impact end and duration, and the [`EventReport`] that the
//! unit sends back. Used unchanged by the firmware (`hil-sim/firmware`) and by host tests.
//!
//! No allocation, no panics, no `unsafe`; all arithmetic is `f32` (the wire's precision), so
//! the f64 and the f32 build of the core compute the same report bits from the same frames.
//!
//! # What it does with each frame
//! * `Header`: starts a new stream (forgets every channel and the event).
//! * `Sensor`: a `TensionLink` or `LoadCell` becomes a channel (at most [`MAX_CHANNELS`], in
//!   arrival order; a repeated id updates its calibration); lasers, cameras, a sensor with a
//!   non-finite calibration and channels beyond the capacity are ignored and counted.
//! * `Sample` of a channel: calibrated `value = gain · raw + offset` (f32); a `DROPOUT`
//!   sample, a sample of an unknown id and a sample not later than the channel's previous one
//!   are ignored and counted ([`MonitorStats`]).
//! * `End`: the stream is over ([`Notice::StreamEnd`]); [`Monitor::report`] gives the result.
//!
//! # Per channel
//! * **Pre-trigger buffer**: the last [`PRE_TRIGGER`] samples (time, value).
//! * **Baseline and drift** (Holt's linear smoothing in time): a sample enters the baseline
//!   when it leaves the pre-trigger buffer, i.e. [`PRE_TRIGGER`] samples late, so the rising
//!   edge of an impact has not reached the baseline when the trigger fires. Level gain
//!   `a = dt / baseline_tau_s` (a running mean for the first `1/a` samples), slope gain
//!   `dt / drift_tau_s`; the baseline at time `t` is `level + drift · (t − t_level)`. A noise
//!   estimate (EMA of the squared residual) is kept for the log. Every baseline freezes when
//!   the event starts.
//! * **Onset**: armed once the baseline has `arm_after_s` of samples. The trigger fires when the
//!   mean of the last [`Config::average_samples`] baseline-subtracted samples exceeds
//!   [`Config::threshold`]. The onset is then refined backwards through the pre-trigger
//!   buffer: the earliest sample of that averaging window that exceeds half the threshold,
//!   extended further back while the samples before it also exceed half the threshold (a
//!   contiguous run). The event's onset is the earliest channel onset; channels that trigger
//!   later during the event can still move it earlier.
//! * **Peak**: the largest calibrated value of the whole stream (absolute, the baseline not
//!   subtracted; the baseline is reported beside it) and its timestamp.
//! * **Saturation**: samples flagged `CLIPPED` or `OVER_CAPACITY`.
//! * **End**: a sample is *loud* if its baseline-subtracted value is at least
//!   `max(threshold, end_fraction · the channel's largest baseline-subtracted value since the
//!   event started)`. The event ends at the last loud sample of any channel once a sample
//!   stamped more than `hold_us` later arrives; `duration = end − onset`. If the stream ends
//!   first, the report says not ended and the duration runs to the last sample.
//!
//! One event per stream (a drop test): after the end, peaks and saturation counts go on, the
//! onset and end stay.
//!
//! # Expected on rockfall test 2 (stream `streams/instruments.bin`, defaults)
//! TL06 triggers at 1 815 ms (mean of 1 808…1 815 ms above 50 N); its samples at 1 810…1 815 ms
//! read 73.6, 91.6, 86.6, 28.3, 18.1, 183.9 N, so the refined onset is 1 810 000 µs on TL06 —
//! the ground-truth onset (the first true force 50 N above its hanging value).

use crate::wire::{
    sample_flags, ChannelReport, ChannelReports, EventReport, Frame, RxCounts, Sample, SensorInfo,
    SensorKind, MAX_REPORT_CHANNELS,
};
use heapless::HistoryBuf;

/// Most force channels a monitor tracks (what one [`EventReport`] can carry).
pub const MAX_CHANNELS: usize = MAX_REPORT_CHANNELS;
/// Samples per channel in the pre-trigger buffer (also the baseline's delay): 32 ms at 1 kHz.
pub const PRE_TRIGGER: usize = 32;

/// Monitoring parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Config {
    /// Onset threshold above the baseline, engineering units. Default 50 N: the links see
    /// ±10–20 N single-sample ring-contact chatter before the load arrives, and the 2 N rms
    /// noise makes a 5 N level unreliable per sample; 50 N is far above both and still
    /// reached within ~1 ms by an impact's rise (kN per ms).
    pub threshold: f32,
    /// Samples averaged by the trigger (1…[`PRE_TRIGGER`]). Default 8: a single spike must be
    /// above 8 × the threshold to fire it alone; σ of the mean is 0.7 N for 2 N rms noise.
    pub average_samples: u8,
    /// Time constant of the baseline level, s. Default 0.1 s: 0.14 N of noise on the level
    /// for 2 N rms at 1 kHz, and it follows a slow drift.
    pub baseline_tau_s: f32,
    /// Time constant of the drift (slope), s. Default 1 s.
    pub drift_tau_s: f32,
    /// Baseline time needed before the trigger arms, s. Default 0.1 s (one level time
    /// constant; the stream starts 0.5 s before the trigger).
    pub arm_after_s: f32,
    /// End level as a fraction of a channel's event peak above baseline. Default 0.1.
    pub end_fraction: f32,
    /// Every channel quiet this long ends the event, µs. Default 20 ms (several periods of
    /// the net's ring-contact rattling after the load has gone).
    pub hold_us: u64,
}

impl Config {
    /// The defaults documented at each field.
    pub const DEFAULT: Config = Config {
        threshold: 50.0,
        average_samples: 8,
        baseline_tau_s: 0.1,
        drift_tau_s: 1.0,
        arm_after_s: 0.1,
        end_fraction: 0.1,
        hold_us: 20_000,
    };

    fn average(&self) -> usize {
        (self.average_samples as usize).clamp(1, PRE_TRIGGER)
    }
}

impl Default for Config {
    fn default() -> Self {
        Config::DEFAULT
    }
}

/// Something noteworthy that a frame caused (for the unit's log).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Notice {
    /// A `Header`: a new stream started.
    Stream,
    /// A channel's trigger fired.
    Onset {
        /// The channel.
        sensor: u16,
        /// Its refined onset, µs.
        onset_us: u64,
        /// The sample that fired the trigger, µs.
        trigger_us: u64,
        /// It started the event (false: a later channel during the event).
        first: bool,
    },
    /// The event ended.
    Ended {
        /// The last loud sample, µs.
        end_us: u64,
    },
    /// The `End` frame arrived.
    StreamEnd,
}

/// Frames and samples the monitor ignored, by cause.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct MonitorStats {
    /// Samples used.
    pub samples: u32,
    /// Samples of an id that is not a channel (unknown sensor, laser, its `Sensor` frame lost).
    pub unknown: u32,
    /// Samples not later than their channel's previous sample.
    pub out_of_order: u32,
    /// `DROPOUT` samples.
    pub dropouts: u32,
    /// Force sensors beyond [`MAX_CHANNELS`], or with a non-finite calibration.
    pub rejected_sensors: u32,
}

/// One channel's state, for the log ([`Monitor::channels`]).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ChannelStatus {
    /// Sensor id.
    pub sensor: u16,
    /// Baseline now (frozen at the event start).
    pub baseline: f32,
    /// Drift, units per s.
    pub drift_per_s: f32,
    /// Noise estimate (rms residual of the baseline tracker).
    pub noise_rms: f32,
    /// Largest value and its time, µs (`None` before the first sample).
    pub peak: Option<(f32, u64)>,
    /// Saturated samples.
    pub saturated: u32,
    /// Refined onset of this channel, µs.
    pub onset_us: Option<u64>,
    /// Samples used.
    pub samples: u32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    Quiet,
    Active { last_loud_us: u64 },
    Ended { end_us: u64 },
}

/// Holt's linear tracker of a channel's quiet level.
#[derive(Clone, Copy, Debug)]
struct Baseline {
    n: u32,
    first_us: u64,
    t_us: u64,
    level: f32,
    slope: f32,
    var: f32,
}

impl Baseline {
    const fn new() -> Self {
        Baseline {
            n: 0,
            first_us: 0,
            t_us: 0,
            level: 0.0,
            slope: 0.0,
            var: 0.0,
        }
    }

    fn at(&self, t_us: u64) -> f32 {
        self.level + self.slope * secs_between(self.t_us, t_us)
    }

    fn update(&mut self, cfg: &Config, t_us: u64, x: f32) {
        if self.n == 0 {
            *self = Baseline {
                n: 1,
                first_us: t_us,
                t_us,
                level: x,
                slope: 0.0,
                var: 0.0,
            };
            return;
        }
        if t_us <= self.t_us {
            return;
        }
        let dt = secs_between(self.t_us, t_us);
        let a_time = (dt / cfg.baseline_tau_s).min(1.0);
        let warm = a_time.is_finite() && (self.n as f32) * a_time < 1.0;
        let a = if warm {
            1.0 / (self.n as f32 + 1.0)
        } else if a_time.is_finite() {
            a_time
        } else {
            1.0
        };
        let pred = self.level + self.slope * dt;
        let r = x - pred;
        self.level = pred + a * r;
        if !warm {
            let b = (dt / cfg.drift_tau_s).min(1.0);
            if b.is_finite() {
                self.slope += b * a * r / dt;
            }
        }
        self.var += a * (r * r - self.var);
        self.t_us = t_us;
        self.n = self.n.saturating_add(1);
    }
}

/// Seconds from `a` to `b` (negative if `b` is earlier).
fn secs_between(a: u64, b: u64) -> f32 {
    if b >= a {
        (b - a) as f32 * 1.0e-6
    } else {
        -((a - b) as f32 * 1.0e-6)
    }
}

#[derive(Clone, Debug)]
struct Channel {
    id: u16,
    gain: f32,
    offset: f32,
    pre: HistoryBuf<(u64, f32), PRE_TRIGGER>,
    base: Baseline,
    last_t_us: Option<u64>,
    onset_us: Option<u64>,
    peak: Option<(f32, u64)>,
    event_rise: f32,
    saturated: u32,
    samples: u32,
}

impl Channel {
    fn new(info: &SensorInfo) -> Self {
        Channel {
            id: info.id,
            gain: info.calibration.gain,
            offset: info.calibration.offset,
            pre: HistoryBuf::new(),
            base: Baseline::new(),
            last_t_us: None,
            onset_us: None,
            peak: None,
            event_rise: 0.0,
            saturated: 0,
            samples: 0,
        }
    }

    fn armed(&self, cfg: &Config) -> bool {
        self.base.n > 0
            && secs_between(self.base.first_us, self.base.t_us) >= cfg.arm_after_s
            && self.pre.len() >= cfg.average()
    }

    /// Mean of the last `average` baseline-subtracted samples.
    fn level(&self, cfg: &Config) -> f32 {
        let k = cfg.average();
        let sum: f32 = self
            .pre
            .oldest_ordered()
            .rev()
            .take(k)
            .map(|&(t, v)| v - self.base.at(t))
            .sum();
        sum / k as f32
    }

    /// The refined onset after the trigger fired (see the module doc).
    fn refine_onset(&self, cfg: &Config, trigger_us: u64) -> u64 {
        let half = 0.5 * cfg.threshold;
        let k_avg = cfg.average();
        let mut onset: Option<(usize, u64)> = None;
        for (k, &(t, v)) in self.pre.oldest_ordered().rev().enumerate() {
            let above = v - self.base.at(t) > half;
            if k < k_avg {
                if above {
                    onset = Some((k, t));
                }
            } else if above && onset.is_some_and(|(j, _)| j + 1 == k) {
                onset = Some((k, t));
            } else {
                break;
            }
        }
        onset.map_or(trigger_us, |(_, t)| t)
    }
}

/// The monitoring logic of one unit (see the module doc). About 5 kB.
#[derive(Clone, Debug)]
pub struct Monitor {
    cfg: Config,
    channels: heapless::Vec<Channel, MAX_CHANNELS>,
    phase: Phase,
    onset: Option<(u64, u16)>,
    newest_us: Option<u64>,
    stats: MonitorStats,
    stream_ended: bool,
}

impl Monitor {
    /// A monitor waiting for a stream.
    pub const fn new(cfg: Config) -> Self {
        Monitor {
            cfg,
            channels: heapless::Vec::new(),
            phase: Phase::Quiet,
            onset: None,
            newest_us: None,
            stats: MonitorStats {
                samples: 0,
                unknown: 0,
                out_of_order: 0,
                dropouts: 0,
                rejected_sensors: 0,
            },
            stream_ended: false,
        }
    }

    /// Forgets everything but the configuration.
    pub fn reset(&mut self) {
        *self = Monitor::new(self.cfg);
    }

    /// Takes one decoded frame.
    pub fn push(&mut self, frame: &Frame) -> Option<Notice> {
        match frame {
            Frame::Header(_) => {
                self.reset();
                Some(Notice::Stream)
            }
            Frame::Sensor(info) => {
                self.sensor(info);
                None
            }
            Frame::Sample(s) => self.sample(s),
            Frame::End(_) => {
                self.stream_ended = true;
                Some(Notice::StreamEnd)
            }
            _ => None,
        }
    }

    fn sensor(&mut self, info: &SensorInfo) {
        if !matches!(info.kind, SensorKind::TensionLink | SensorKind::LoadCell) {
            return;
        }
        let cal = info.calibration;
        if !(cal.gain.is_finite() && cal.offset.is_finite()) {
            self.stats.rejected_sensors += 1;
            return;
        }
        if let Some(c) = self.channels.iter_mut().find(|c| c.id == info.id) {
            c.gain = cal.gain;
            c.offset = cal.offset;
        } else if self.channels.push(Channel::new(info)).is_err() {
            self.stats.rejected_sensors += 1;
        }
    }

    fn sample(&mut self, s: &Sample) -> Option<Notice> {
        let cfg = self.cfg;
        let Some(idx) = self.channels.iter().position(|c| c.id == s.sensor) else {
            self.stats.unknown = self.stats.unknown.saturating_add(1);
            return None;
        };
        if s.flags & sample_flags::DROPOUT != 0 {
            self.stats.dropouts = self.stats.dropouts.saturating_add(1);
            return None;
        }
        let phase = self.phase;
        let ch = self.channels.get_mut(idx)?;
        let t = s.t_us;
        if ch.last_t_us.is_some_and(|last| t <= last) {
            self.stats.out_of_order = self.stats.out_of_order.saturating_add(1);
            return None;
        }
        ch.last_t_us = Some(t);
        ch.samples = ch.samples.saturating_add(1);
        self.stats.samples = self.stats.samples.saturating_add(1);
        self.newest_us = Some(self.newest_us.map_or(t, |n| n.max(t)));
        let v = ch.gain * s.raw as f32 + ch.offset;
        if s.flags & (sample_flags::CLIPPED | sample_flags::OVER_CAPACITY) != 0 {
            ch.saturated = ch.saturated.saturating_add(1);
        }
        if ch.peak.is_none_or(|(p, _)| v > p) {
            ch.peak = Some((v, t));
        }
        if ch.pre.is_full() {
            if let Some(&(t_old, v_old)) = ch.pre.oldest() {
                if phase == Phase::Quiet {
                    ch.base.update(&cfg, t_old, v_old);
                }
            }
        }
        ch.pre.write((t, v));

        let mut notice = None;
        if ch.onset_us.is_none()
            && !matches!(phase, Phase::Ended { .. })
            && ch.armed(&cfg)
            && ch.level(&cfg) > cfg.threshold
        {
            let onset_us = ch.refine_onset(&cfg, t);
            ch.onset_us = Some(onset_us);
            let id = ch.id;
            let first = phase == Phase::Quiet;
            if first {
                self.phase = Phase::Active { last_loud_us: t };
            }
            if self.onset.is_none_or(|(o, _)| onset_us < o) {
                self.onset = Some((onset_us, id));
            }
            notice = Some(Notice::Onset {
                sensor: id,
                onset_us,
                trigger_us: t,
                first,
            });
        }
        if let Phase::Active { last_loud_us } = self.phase {
            let ch = self.channels.get_mut(idx)?;
            let rise = v - ch.base.at(t);
            if rise > ch.event_rise {
                ch.event_rise = rise;
            }
            let loud_level = cfg.threshold.max(cfg.end_fraction * ch.event_rise);
            if rise >= loud_level {
                self.phase = Phase::Active {
                    last_loud_us: last_loud_us.max(t),
                };
            } else if t.saturating_sub(last_loud_us) > cfg.hold_us {
                self.phase = Phase::Ended {
                    end_us: last_loud_us,
                };
                return Some(Notice::Ended {
                    end_us: last_loud_us,
                });
            }
        }
        notice
    }

    /// The report now (the firmware sends it after the stream's `End`), with the unit's
    /// receive counts `rx`.
    pub fn report(&self, rx: RxCounts) -> EventReport {
        let newest = self.newest_us.unwrap_or(0);
        let (triggered, onset_us, onset_sensor) = match self.onset {
            Some((t, id)) => (true, t, id),
            None => (false, 0, 0),
        };
        let (ended, end_us) = match self.phase {
            Phase::Ended { end_us } => (true, end_us),
            _ if triggered => (false, newest),
            _ => (false, 0),
        };
        let duration_us = u32::try_from(end_us.saturating_sub(onset_us)).unwrap_or(u32::MAX);
        let at = if triggered { onset_us } else { newest };
        let mut channels = ChannelReports::new();
        for c in &self.channels {
            let (peak, peak_t) = c.peak.unwrap_or((0.0, 0));
            // Cannot fail: both vectors hold MAX_CHANNELS.
            let _ = channels.push(ChannelReport {
                sensor: c.id,
                baseline: if c.base.n > 0 { c.base.at(at) } else { 0.0 },
                drift_per_s: c.base.slope,
                peak,
                peak_t_us: u32::try_from(peak_t).unwrap_or(u32::MAX),
                saturated: c.saturated,
            });
        }
        EventReport {
            triggered,
            onset_us,
            onset_sensor,
            ended,
            end_us,
            duration_us,
            channels,
            rx,
        }
    }

    /// The state of each channel, in arrival order.
    pub fn channels(&self) -> impl Iterator<Item = ChannelStatus> + '_ {
        self.channels.iter().map(|c| ChannelStatus {
            sensor: c.id,
            baseline: c.base.at(c.base.t_us),
            drift_per_s: c.base.slope,
            noise_rms: libm::sqrtf(c.base.var),
            peak: c.peak,
            saturated: c.saturated,
            onset_us: c.onset_us,
            samples: c.samples,
        })
    }

    /// The event's onset (µs, sensor), once triggered.
    pub fn onset(&self) -> Option<(u64, u16)> {
        self.onset
    }
    /// The event's end, µs, once ended.
    pub fn end_us(&self) -> Option<u64> {
        match self.phase {
            Phase::Ended { end_us } => Some(end_us),
            _ => None,
        }
    }
    /// Whether the `End` frame has arrived.
    pub fn stream_ended(&self) -> bool {
        self.stream_ended
    }
    /// The newest sample time of any channel, µs.
    pub fn newest_us(&self) -> Option<u64> {
        self.newest_us
    }
    /// What was used and ignored.
    pub fn stats(&self) -> MonitorStats {
        self.stats
    }
    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.cfg
    }
}

#[cfg(test)]
mod tests;
