//! Data-logger trigger with a pre-trigger ring buffer (e.g. "record from 0.5 s before the
//! force exceeds 5 N until 1 s after").
//!
//! States: [`TriggerState::Armed`] (items go into the ring buffer, nothing is recorded) →
//! [`TriggerState::Triggered`] (the trigger channel's level crossed the threshold with the item
//! stamped `t0`: the buffered items stamped at or after `t0 − pre_us` are emitted oldest first,
//! then every item as it comes) → [`TriggerState::Done`] (an item stamped at or after
//! `t0 + post_us` has been seen). The recorded window is `[t0 − pre_us, t0 + post_us)`, so a
//! channel at rate `fs` contributes exactly `pre_us · fs` samples before the trigger sample and
//! `post_us · fs` from it on. In `Done`, an item that arrives late but is stamped inside the
//! window (a camera frame completes after its exposure) is still emitted. Items may come from
//! several sensors in one sequence, not necessarily in timestamp order.
//!
//! The ring buffer is caller-provided storage (a `&mut [T]`, or an owned buffer such as a
//! `Vec<T>` where the trigger must outlive the caller's frame) for the pre-trigger window of
//! everything pushed: `pre_us · fs + 1` items per channel (e.g. 0.5 s at 1000 Hz for 10
//! transducers: 5010 samples); items older than the window are dropped. If it is too small, the oldest items still inside the window are
//! overwritten: they are counted ([`Trigger::overwritten`]) and
//! [`Trigger::pre_trigger_complete`] turns false.

use crate::error::{Error, Result, Store};
use crate::real::Real;
use crate::wire::{Calibration, CameraFrame, Frame, Sample, TriggerEvent};
use core::marker::PhantomData;

/// Items that carry a timestamp in µs.
pub trait Stamped {
    /// The timestamp, µs of simulated time.
    fn timestamp_us(&self) -> u64;
}

impl Stamped for Sample {
    fn timestamp_us(&self) -> u64 {
        self.t_us
    }
}
impl Stamped for CameraFrame {
    fn timestamp_us(&self) -> u64 {
        self.t_us
    }
}
/// Header, sensor and end frames are stamped 0 (they are not data).
impl Stamped for Frame {
    fn timestamp_us(&self) -> u64 {
        match self {
            Frame::Sample(s) => s.t_us,
            Frame::Camera(c) => c.t_us,
            Frame::Trigger(e) => e.t_us,
            _ => 0,
        }
    }
}

/// Which side of the threshold fires the trigger.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Edge {
    /// Fires when the level is above the threshold.
    Rising,
    /// Fires when the level is below the threshold.
    Falling,
}

/// Trigger parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriggerConfig {
    /// The trigger channel.
    pub sensor: u16,
    /// Its calibration (raw counts to engineering units), for [`TriggerConfig::level`].
    pub calibration: Calibration,
    /// Threshold in engineering units.
    pub threshold: Real,
    /// Side of the threshold that fires.
    pub edge: Edge,
    /// Pre-trigger time, µs.
    pub pre_us: u64,
    /// Post-trigger time, µs.
    pub post_us: u64,
}

impl TriggerConfig {
    /// Fires when `sensor` reads above `threshold` (e.g. 5 N); records from 0.5 s before to
    /// 1 s after (the barrier's response is over within ~0.2 s of first contact).
    pub fn above(sensor: u16, calibration: Calibration, threshold: Real) -> Self {
        TriggerConfig {
            sensor,
            calibration,
            threshold,
            edge: Edge::Rising,
            pre_us: 500_000,
            post_us: 1_000_000,
        }
    }

    /// The trigger-channel level of a frame: its calibrated value if it is a sample of
    /// `sensor`, else `None`.
    pub fn level(&self, frame: &Frame) -> Option<Real> {
        match frame {
            Frame::Sample(s) => self.sample_level(s),
            _ => None,
        }
    }

    /// The calibrated value of `s` if it is a sample of `sensor`.
    pub fn sample_level(&self, s: &Sample) -> Option<Real> {
        (s.sensor == self.sensor).then(|| self.calibration.apply(s.raw) as Real)
    }

    fn fires(&self, level: Real) -> bool {
        match self.edge {
            Edge::Rising => level > self.threshold,
            Edge::Falling => level < self.threshold,
        }
    }
}

/// State of a [`Trigger`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum TriggerState {
    /// Waiting for the level to cross the threshold.
    Armed,
    /// Recording; fired at `at_us`.
    Triggered {
        /// Timestamp of the item that fired it.
        at_us: u64,
    },
    /// The post-trigger window is over; fired at `at_us`.
    Done {
        /// Timestamp of the item that fired it.
        at_us: u64,
    },
}

/// A data-logger trigger over items `T`, with caller-provided ring-buffer storage `S` (a
/// borrowed `&mut [T]` or `&mut [T; N]`, or an owned buffer).
#[derive(Debug)]
pub struct Trigger<T, S> {
    cfg: TriggerConfig,
    buf: S,
    head: usize,
    len: usize,
    newest_us: u64,
    state: TriggerState,
    overwritten: u32,
    last_overwritten_us: Option<u64>,
    item: PhantomData<T>,
}

impl<T: Stamped + Clone, S: AsRef<[T]> + AsMut<[T]>> Trigger<T, S> {
    /// An armed trigger using `storage` as its pre-trigger ring buffer (its contents are
    /// ignored; it must not be empty).
    pub fn new(cfg: TriggerConfig, storage: S) -> Result<Self> {
        if storage.as_ref().is_empty() {
            return Err(Error::CapacityFull {
                store: Store::Buffer,
                capacity: 0,
            });
        }
        Ok(Trigger {
            cfg,
            buf: storage,
            head: 0,
            len: 0,
            newest_us: 0,
            state: TriggerState::Armed,
            overwritten: 0,
            last_overwritten_us: None,
            item: PhantomData,
        })
    }

    /// Pushes an item and, if it is from the trigger channel, its level in engineering units
    /// (see [`TriggerConfig::level`]). Recorded items are passed to `emit`. Returns the event
    /// when this item fired the trigger (after the pre-trigger items and this item were
    /// emitted), so that the caller can record a [`Frame::Trigger`].
    pub fn push(
        &mut self,
        item: T,
        level: Option<Real>,
        mut emit: impl FnMut(T),
    ) -> Option<TriggerEvent> {
        let ts = item.timestamp_us();
        match self.state {
            TriggerState::Armed => {
                let buf = self.buf.as_mut();
                if level.is_some_and(|l| self.cfg.fires(l)) {
                    self.state = TriggerState::Triggered { at_us: ts };
                    for i in 0..self.len {
                        let it = &buf[(self.head + i) % buf.len()];
                        if it.timestamp_us().saturating_add(self.cfg.pre_us) >= ts {
                            emit(it.clone());
                        }
                    }
                    self.len = 0;
                    self.push_recording(ts, item, &mut emit);
                    return Some(TriggerEvent {
                        sensor: self.cfg.sensor,
                        t_us: ts,
                    });
                }
                self.newest_us = self.newest_us.max(ts);
                // Items stamped before `newest − pre` cannot be in the window of a later trigger.
                let pre = self.cfg.pre_us;
                while self.len > 0
                    && buf[self.head].timestamp_us().saturating_add(pre) < self.newest_us
                {
                    self.head = (self.head + 1) % buf.len();
                    self.len -= 1;
                }
                let cap = buf.len();
                if self.len == cap {
                    self.last_overwritten_us = Some(buf[self.head].timestamp_us());
                    self.head = (self.head + 1) % cap;
                    self.len -= 1;
                    self.overwritten += 1;
                }
                buf[(self.head + self.len) % cap] = item;
                self.len += 1;
            }
            TriggerState::Triggered { .. } | TriggerState::Done { .. } => {
                self.push_recording(ts, item, &mut emit);
            }
        }
        None
    }

    fn push_recording(&mut self, ts: u64, item: T, emit: &mut impl FnMut(T)) {
        let at_us = match self.state {
            TriggerState::Triggered { at_us } | TriggerState::Done { at_us } => at_us,
            TriggerState::Armed => return,
        };
        let end = at_us.saturating_add(self.cfg.post_us);
        if ts < end {
            emit(item);
        } else {
            self.state = TriggerState::Done { at_us };
        }
    }

    /// The state.
    pub fn state(&self) -> TriggerState {
        self.state
    }
    /// Items overwritten while armed because the storage was full before they left the
    /// pre-trigger horizon (non-zero: the storage is smaller than the window needs).
    pub fn overwritten(&self) -> u32 {
        self.overwritten
    }
    /// Whether the recorded pre-trigger part is complete: no item of `[t0 − pre_us, t0)` was
    /// overwritten (while armed: of the last `pre_us`).
    pub fn pre_trigger_complete(&self) -> bool {
        let t0 = match self.state {
            TriggerState::Armed => self.newest_us,
            TriggerState::Triggered { at_us } | TriggerState::Done { at_us } => at_us,
        };
        self.last_overwritten_us
            .is_none_or(|t| t.saturating_add(self.cfg.pre_us) < t0)
    }
    /// Items in the pre-trigger buffer now.
    pub fn buffered(&self) -> usize {
        self.len
    }
    /// The configuration.
    pub fn config(&self) -> &TriggerConfig {
        &self.cfg
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(t_us: u64, raw: i32) -> Sample {
        Sample {
            sensor: 1,
            counter: (t_us / 1000) as u32,
            t_us,
            raw,
            flags: 0,
        }
    }

    #[test]
    fn armed_triggered_done() {
        let cal = Calibration {
            gain: 1.0,
            offset: 0.0,
        };
        let cfg = TriggerConfig {
            pre_us: 3000,
            post_us: 2000,
            ..TriggerConfig::above(1, cal, 5.0)
        };
        let mut store = [Sample::default(); 8];
        let mut tr = Trigger::new(cfg, &mut store).unwrap();
        let mut out: heapless::Vec<u64, 32> = heapless::Vec::new();
        let mut ev = None;
        for k in 0..20u64 {
            let x = s(k * 1000, if k >= 10 { 9 } else { 1 });
            let l = cfg.sample_level(&x);
            if let Some(e) = tr.push(x, l, |y| out.push(y.t_us).unwrap()) {
                ev = Some(e);
            }
        }
        assert_eq!(
            ev,
            Some(TriggerEvent {
                sensor: 1,
                t_us: 10_000
            })
        );
        assert_eq!(&out[..], &[7000, 8000, 9000, 10_000, 11_000]);
        assert_eq!(tr.state(), TriggerState::Done { at_us: 10_000 });
        assert_eq!(tr.overwritten(), 0);
    }
}
