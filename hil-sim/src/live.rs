//! The receiving end of a live simulation: frames handed over as the simulation makes them
//! final, turned into the slots of a [`crate::Schedule`] as they complete.
//!
//! The simulation thread sends one [`Handoff`] per solver step that finalised frames (the
//! simulated instant and the wall instant of the hand-off with them) over a
//! `std::sync::mpsc` channel, and drops its sender when the run is over. [`LiveSchedule`]
//! applies the same [`SensorFilter`] and the same slot rule as [`crate::Schedule`] (a slot is
//! complete once a frame due later arrives, or with the end-of-stream frame), so a live play
//! writes exactly the slots a replay of the recorded file would. The filter is set from the
//! stream's opening, the header and the sensor descriptions, which come before any other frame.
//! [`LiveStream`] waits on the channel for the next complete slot and says when it became
//! ready: the hand-off that completed it.

use crate::schedule::{Keep, ScheduleError, SensorFilter, Slot, Slotter};
use ringnet_core::wire::Frame;
use std::collections::VecDeque;
use std::io;
use std::sync::mpsc::Receiver;
use std::time::Instant;

/// Frames the simulation made final in one step.
#[derive(Clone, Debug)]
pub struct Handoff {
    /// The frames, in stream order.
    pub frames: Vec<Frame>,
    /// The step's simulated instant, µs, in the stream's time base (the frames' `t_us`).
    pub sim_us: u64,
    /// When it was handed over.
    pub at: Instant,
}

impl Handoff {
    /// A hand-off made now, at simulated instant `t_s` (s).
    pub fn now(frames: Vec<Frame>, t_s: f64) -> Self {
        Handoff {
            frames,
            sim_us: (t_s.max(0.0) * 1e6).round() as u64,
            at: Instant::now(),
        }
    }
}

/// A [`crate::Schedule`] built as the frames come.
#[derive(Clone, Debug)]
pub struct LiveSchedule {
    filter: SensorFilter,
    /// Set at the first frame after the opening.
    keep: Option<Keep>,
    opening: Vec<Frame>,
    slotter: Slotter,
    /// The frames kept, in order (decoded), for the caller's own bookkeeping.
    pub frames: Vec<Frame>,
    /// Frames left out by the filter.
    pub filtered_out: usize,
    ended: bool,
}

impl LiveSchedule {
    /// An empty schedule that will keep the sensors `filter` selects.
    pub fn new(filter: &SensorFilter) -> Self {
        LiveSchedule {
            filter: filter.clone(),
            keep: None,
            opening: Vec::new(),
            slotter: Slotter::default(),
            frames: Vec::new(),
            filtered_out: 0,
            ended: false,
        }
    }

    /// Takes the next frames; returns the slots they completed, in order. The end-of-stream
    /// frame completes the last slot; a frame after it is an error.
    pub fn push(&mut self, frames: &[Frame]) -> Result<Vec<Slot>, ScheduleError> {
        let mut out = Vec::new();
        for f in frames {
            if self.ended {
                return Err(ScheduleError::AfterEnd);
            }
            if self.keep.is_none() {
                if matches!(f, Frame::Header(_) | Frame::Sensor(_)) {
                    self.opening.push(f.clone());
                    continue;
                }
                self.open_stream(&mut out)?;
            }
            self.one(f, &mut out)?;
        }
        Ok(out)
    }

    fn open_stream(&mut self, out: &mut Vec<Slot>) -> Result<(), ScheduleError> {
        let opening = std::mem::take(&mut self.opening);
        self.keep = Some(Keep::new(&self.filter, &opening));
        for f in &opening {
            self.one(f, out)?;
        }
        Ok(())
    }

    fn one(&mut self, f: &Frame, out: &mut Vec<Slot>) -> Result<(), ScheduleError> {
        let Some(g) = self.keep.as_ref().and_then(|k| k.apply(f)) else {
            self.filtered_out += 1;
            return Ok(());
        };
        out.extend(self.slotter.push(&g)?);
        if matches!(g, Frame::End(_)) {
            self.ended = true;
            out.extend(self.slotter.finish());
        }
        self.frames.push(g);
        Ok(())
    }

    /// The slot still open when the stream stopped without its end frame (or an opening that
    /// nothing followed).
    pub fn finish(&mut self) -> Result<Option<Slot>, ScheduleError> {
        let mut out = Vec::new();
        if self.keep.is_none() && !self.opening.is_empty() {
            self.open_stream(&mut out)?;
        }
        out.extend(self.slotter.finish());
        Ok(out.pop())
    }

    /// Whether the end-of-stream frame has come.
    pub fn ended(&self) -> bool {
        self.ended
    }

    /// Simulated instant of the first timed frame, µs (due time 0), once known.
    pub fn t0_us(&self) -> Option<u64> {
        self.slotter.t0_us()
    }

    /// Frames kept so far.
    pub fn frame_count(&self) -> usize {
        self.frames.len()
    }
}

/// A complete slot and when it became ready.
#[derive(Clone, Debug)]
pub struct ReadySlot {
    /// The slot.
    pub slot: Slot,
    /// Simulated instant of the hand-off that completed it, µs.
    pub sim_us: u64,
    /// Wall instant of that hand-off.
    pub at: Instant,
    /// The last slot, with the end-of-stream frame.
    pub last: bool,
}

/// The slots of a live simulation, as they complete.
#[derive(Debug)]
pub struct LiveStream {
    rx: Receiver<Handoff>,
    /// The schedule so far.
    pub schedule: LiveSchedule,
    queue: VecDeque<ReadySlot>,
    closed: bool,
    last_sim_us: u64,
}

impl LiveStream {
    /// The slots of what arrives on `rx`, filtered by `filter`.
    pub fn new(rx: Receiver<Handoff>, filter: &SensorFilter) -> Self {
        LiveStream {
            rx,
            schedule: LiveSchedule::new(filter),
            queue: VecDeque::new(),
            closed: false,
            last_sim_us: 0,
        }
    }

    /// The next complete slot, waiting for the simulation; `None` once the simulation has
    /// dropped its sender and every slot was taken. A stream that stops without its end frame
    /// (the simulation failed or was stopped) ends with the slot that was open.
    pub fn next_slot(&mut self) -> io::Result<Option<ReadySlot>> {
        let bad = |e: ScheduleError| io::Error::new(io::ErrorKind::InvalidData, e.to_string());
        loop {
            if let Some(s) = self.queue.pop_front() {
                return Ok(Some(s));
            }
            if self.closed {
                return Ok(None);
            }
            match self.rx.recv() {
                Ok(h) => {
                    let slots = self.schedule.push(&h.frames).map_err(bad)?;
                    let n = slots.len();
                    let ended = self.schedule.ended();
                    self.last_sim_us = h.sim_us;
                    for (i, slot) in slots.into_iter().enumerate() {
                        self.queue.push_back(ReadySlot {
                            slot,
                            sim_us: h.sim_us,
                            at: h.at,
                            last: ended && i + 1 == n,
                        });
                    }
                }
                Err(_) => {
                    self.closed = true;
                    if let Some(slot) = self.schedule.finish().map_err(bad)? {
                        self.queue.push_back(ReadySlot {
                            slot,
                            sim_us: self.last_sim_us,
                            at: Instant::now(),
                            last: false,
                        });
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schedule::tests::stream;
    use crate::Schedule;
    use std::sync::mpsc;

    /// However the frames are split into hand-offs, the live schedule completes the slots of
    /// the replayed schedule, the end frame completing the last one.
    #[test]
    fn live_slots_are_the_replay_slots_for_any_split() {
        for filter in [
            SensorFilter::All,
            SensorFilter::transducers(),
            "2,30".parse().unwrap(),
        ] {
            let frames = stream(40);
            let want = Schedule::from_frames(&frames, &filter).unwrap();
            for chunk in [1, 2, 5, 7, 64, 1000] {
                let mut live = LiveSchedule::new(&filter);
                let mut got = Vec::new();
                for c in frames.chunks(chunk) {
                    got.extend(live.push(c).unwrap());
                }
                assert!(live.ended());
                assert_eq!(live.finish().unwrap(), None);
                assert_eq!(got, want.slots, "{filter:?}, chunks of {chunk}");
                assert_eq!(live.frames, want.frames);
                assert_eq!(live.filtered_out, want.filtered_out);
                assert_eq!(live.t0_us(), Some(want.t0_us));
            }
        }
    }

    #[test]
    fn a_stream_without_its_end_ends_with_the_open_slot() {
        let frames = stream(5);
        let n = frames.len() - 1;
        let (tx, rx) = mpsc::channel();
        tx.send(Handoff::now(frames[..4].to_vec(), 0.004)).unwrap();
        tx.send(Handoff::now(frames[4..n].to_vec(), 0.009)).unwrap();
        drop(tx);
        let mut s = LiveStream::new(rx, &SensorFilter::All);
        let mut slots = Vec::new();
        while let Some(r) = s.next_slot().unwrap() {
            slots.push(r);
        }
        // The opening waits for the first sample; 5 sample instants, the last one open until
        // the sender went away; none marked as the end.
        assert_eq!(slots.len(), 5);
        assert!(slots.iter().all(|r| !r.last));
        assert_eq!(slots[0].sim_us, 9000);
        assert_eq!(slots[4].slot.due_us, 4000);
        let mut ended = LiveSchedule::new(&SensorFilter::All);
        ended.push(&frames).unwrap();
        assert!(ended
            .push(&frames[..1])
            .unwrap_err()
            .to_string()
            .contains("after the end"));
    }
}
