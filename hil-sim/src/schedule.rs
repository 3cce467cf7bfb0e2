//! A stream turned into a timetable: slots of encoded bytes, each due at a simulated instant.
//!
//! `Sample`, `Camera` and `Trigger` frames carry their instant (`t_us`); the stream header and
//! the sensor descriptions are due at the start, the end-of-stream frame at the last instant.
//! Due times are relative to the first timed frame and never decrease: a frame stamped before
//! one already scheduled (a camera frame is stamped at the start of its exposure but produced
//! at its end) goes out with the later one, as a live logger would send it. Consecutive frames
//! with the same due time share a slot, written to the link in one go.
//!
//! A [`SensorFilter`] keeps only some sensors (e.g. the transducers): the other sensors'
//! descriptions, samples and camera frames are left out, the header's `sensor_count` and the
//! end frame's counts are rewritten to match, and a trigger is kept if its sensor is.

use ringnet_core::wire::{self, Counts, Frame, FrameDecoder, SensorKind, MAX_FRAME};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::str::FromStr;

/// Which sensors of a stream to send.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum SensorFilter {
    /// Every sensor.
    #[default]
    All,
    /// Sensors of these kinds.
    Kinds(Vec<SensorKind>),
    /// Sensors with these ids.
    Ids(Vec<u16>),
}

impl SensorFilter {
    /// The tension-link transducers only.
    pub fn transducers() -> Self {
        SensorFilter::Kinds(vec![SensorKind::TensionLink])
    }

    fn keeps(&self, id: u16, kind: SensorKind) -> bool {
        match self {
            SensorFilter::All => true,
            SensorFilter::Kinds(k) => k.contains(&kind),
            SensorFilter::Ids(ids) => ids.contains(&id),
        }
    }
}

impl FromStr for SensorFilter {
    type Err = String;
    /// `all`, `transducers`, `cameras`, or a comma-separated list of sensor ids (`1,2,11`).
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim() {
            "all" => Ok(SensorFilter::All),
            "transducers" => Ok(SensorFilter::transducers()),
            "cameras" => Ok(SensorFilter::Kinds(vec![SensorKind::Camera])),
            list => list
                .split(',')
                .map(|x| x.trim().parse::<u16>())
                .collect::<Result<Vec<_>, _>>()
                .map(SensorFilter::Ids)
                .map_err(|_| {
                    format!(
                        "{s:?} is not a sensor selection: use `all`, `transducers`, `cameras` \
                         or a comma-separated list of sensor ids such as `1,2,11`"
                    )
                }),
        }
    }
}

/// One write to the link: whole encoded frames (each with its `0x00` delimiter).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Slot {
    /// When it is due, µs of simulated time after the first timed frame.
    pub due_us: u64,
    /// The encoded frames, concatenated.
    pub bytes: Vec<u8>,
    /// How many frames `bytes` holds.
    pub frames: usize,
}

/// A stream as a timetable of slots.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Schedule {
    /// The slots in stream order, due times non-decreasing.
    pub slots: Vec<Slot>,
    /// The frames kept, in order (decoded), for the caller's own bookkeeping.
    pub frames: Vec<Frame>,
    /// Simulated instant of the first timed frame, µs (due time 0).
    pub t0_us: u64,
    /// Frames of the source left out by the filter.
    pub filtered_out: usize,
}

/// What was wrong with a source stream.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ScheduleError {
    /// The stream file did not decode cleanly (bad frames by count).
    Damaged {
        /// Decoder counts.
        stats: wire::DecodeStats,
    },
    /// A frame could not be encoded.
    Encode(String),
    /// Nothing to send.
    Empty,
    /// A frame came after the end-of-stream frame (live).
    AfterEnd,
}

impl fmt::Display for ScheduleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ScheduleError::Damaged { stats } => write!(
                f,
                "the source stream is damaged: {} frames decoded, {} bad ({} COBS, {} CRC, {} \
                 unknown, {} overlong, {} truncated); replay needs an intact recording",
                stats.frames,
                stats.bad(),
                stats.cobs,
                stats.crc,
                stats.postcard,
                stats.overlong,
                stats.truncated
            ),
            ScheduleError::Encode(e) => write!(f, "cannot encode a frame: {e}"),
            ScheduleError::Empty => write!(f, "the stream has no frame to send"),
            ScheduleError::AfterEnd => write!(f, "a frame came after the end-of-stream frame"),
        }
    }
}

impl std::error::Error for ScheduleError {}

/// Decodes a stream file's bytes; refuses a damaged one.
pub fn decode_stream(bytes: &[u8]) -> Result<Vec<Frame>, ScheduleError> {
    let mut dec = FrameDecoder::new();
    let frames: Vec<Frame> = dec.feed(bytes).filter_map(|r| r.ok()).collect();
    dec.finish();
    let stats = dec.stats();
    if stats.bad() > 0 {
        return Err(ScheduleError::Damaged { stats });
    }
    Ok(frames)
}

/// The instant a frame carries, if it carries one.
pub fn frame_time_us(f: &Frame) -> Option<u64> {
    match f {
        Frame::Sample(s) => Some(s.t_us),
        Frame::Camera(c) => Some(c.t_us),
        Frame::Trigger(t) => Some(t.t_us),
        _ => None,
    }
}

/// Encodes one frame (with its delimiter).
pub fn encode_frame(f: &Frame) -> Result<Vec<u8>, ScheduleError> {
    let mut buf = [0u8; MAX_FRAME];
    let n = wire::encode(f, &mut buf).map_err(|e| ScheduleError::Encode(format!("{e}")))?;
    Ok(buf[..n].to_vec())
}

/// A [`SensorFilter`] applied to one stream: which frames it keeps, with the header's and the
/// end frame's counts rewritten.
#[derive(Clone, Debug)]
pub(crate) struct Keep {
    filter: SensorFilter,
    kinds: BTreeMap<u16, SensorKind>,
    kept_ids: BTreeSet<u16>,
}

impl Keep {
    /// The filter for a stream whose sensor descriptions are among `frames` (samples of
    /// undeclared sensors are kept only by `All` and by an id list naming them).
    pub(crate) fn new(filter: &SensorFilter, frames: &[Frame]) -> Self {
        let kinds: BTreeMap<u16, SensorKind> = frames
            .iter()
            .filter_map(|f| match f {
                Frame::Sensor(i) => Some((i.id, i.kind)),
                _ => None,
            })
            .collect();
        let mut k = Keep {
            filter: filter.clone(),
            kinds,
            kept_ids: BTreeSet::new(),
        };
        k.kept_ids = k.kinds.keys().copied().filter(|&id| k.kept(id)).collect();
        k
    }

    fn kept(&self, id: u16) -> bool {
        match (&self.filter, self.kinds.get(&id)) {
            (SensorFilter::All, _) => true,
            (f, Some(&k)) => f.keeps(id, k),
            (SensorFilter::Ids(ids), None) => ids.contains(&id),
            _ => false,
        }
    }

    /// The frame as sent, or `None` if the filter leaves it out.
    pub(crate) fn apply(&self, f: &Frame) -> Option<Frame> {
        let keep = match f {
            Frame::Sensor(i) => self.kept(i.id),
            Frame::Sample(s) => self.kept(s.sensor),
            Frame::Camera(c) => self.kept(c.camera),
            Frame::Trigger(t) => self.kept(t.sensor),
            // (an Event report is a unit's answer, not instrument data: left out)
            Frame::Event(_) => false,
            Frame::Header(_) | Frame::End(_) => true,
        };
        if !keep {
            return None;
        }
        Some(match f {
            Frame::Header(h) if self.filter != SensorFilter::All => {
                let mut h = *h;
                h.sensor_count = self.kept_ids.len() as u16;
                Frame::Header(h)
            }
            Frame::End(e) if self.filter != SensorFilter::All => {
                let mut e = e.clone();
                e.counts = e
                    .counts
                    .iter()
                    .filter(|c| self.kept(c.sensor))
                    .copied()
                    .collect::<Counts>();
                Frame::End(e)
            }
            f => f.clone(),
        })
    }
}

/// Groups frames into slots as they come, by the rule of [`Schedule`]: a frame is due at its
/// instant after the first timed frame (never before the latest due time so far; the end frame
/// with the last instant), and a slot is complete once a frame due later arrives, or at the end.
#[derive(Clone, Debug, Default)]
pub struct Slotter {
    t0_us: Option<u64>,
    latest: u64,
    open: Option<Slot>,
}

impl Slotter {
    /// Takes the next frame; returns the slot it completed, if any.
    pub fn push(&mut self, f: &Frame) -> Result<Option<Slot>, ScheduleError> {
        let due = match f {
            Frame::End(_) => self.latest,
            f => frame_time_us(f).map_or(0, |t| t.saturating_sub(*self.t0_us.get_or_insert(t))),
        }
        .max(self.latest);
        self.latest = due;
        let bytes = encode_frame(f)?;
        match &mut self.open {
            Some(s) if s.due_us == due => {
                s.bytes.extend_from_slice(&bytes);
                s.frames += 1;
                Ok(None)
            }
            open => Ok(open.replace(Slot {
                due_us: due,
                bytes,
                frames: 1,
            })),
        }
    }

    /// The slot still open (the last one).
    pub fn finish(&mut self) -> Option<Slot> {
        self.open.take()
    }

    /// Instant of the first timed frame so far, µs (due time 0).
    pub fn t0_us(&self) -> Option<u64> {
        self.t0_us
    }
}

impl Schedule {
    /// The timetable of `frames`, keeping the sensors `filter` selects.
    pub fn from_frames(frames: &[Frame], filter: &SensorFilter) -> Result<Self, ScheduleError> {
        let keep = Keep::new(filter, frames);
        let mut out: Vec<Frame> = Vec::with_capacity(frames.len());
        let mut filtered_out = 0;
        for f in frames {
            match keep.apply(f) {
                Some(f) => out.push(f),
                None => filtered_out += 1,
            }
        }
        if out.is_empty() {
            return Err(ScheduleError::Empty);
        }
        let mut slotter = Slotter::default();
        let mut slots: Vec<Slot> = Vec::new();
        for f in &out {
            slots.extend(slotter.push(f)?);
        }
        slots.extend(slotter.finish());
        Ok(Schedule {
            slots,
            frames: out,
            t0_us: slotter.t0_us().unwrap_or(0),
            filtered_out,
        })
    }

    /// The timetable of a stream file's bytes (which must decode cleanly).
    pub fn from_stream_bytes(bytes: &[u8], filter: &SensorFilter) -> Result<Self, ScheduleError> {
        Self::from_frames(&decode_stream(bytes)?, filter)
    }

    /// Frames in all slots.
    pub fn frame_count(&self) -> usize {
        self.slots.iter().map(|s| s.frames).sum()
    }

    /// Bytes in all slots.
    pub fn byte_count(&self) -> usize {
        self.slots.iter().map(|s| s.bytes.len()).sum()
    }

    /// Due time of the last slot, µs.
    pub fn duration_us(&self) -> u64 {
        self.slots.last().map_or(0, |s| s.due_us)
    }

    /// All slots' bytes, concatenated (what a clean link delivers).
    pub fn concatenated(&self) -> Vec<u8> {
        self.slots
            .iter()
            .flat_map(|s| s.bytes.iter().copied())
            .collect()
    }
}

/// The largest calibrated value (`gain · raw + offset`) and its instant, per scalar sensor, over
/// the samples of `frames` (a dropout sample carries no value and is skipped).
pub fn sampled_peaks(frames: &[Frame]) -> BTreeMap<u16, (f64, u64)> {
    let mut cal = BTreeMap::new();
    let mut peaks: BTreeMap<u16, (f64, u64)> = BTreeMap::new();
    for f in frames {
        match f {
            Frame::Sensor(i) if i.kind != SensorKind::Camera => {
                cal.insert(i.id, i.calibration);
            }
            Frame::Sample(s) if s.flags & wire::sample_flags::DROPOUT == 0 => {
                if let Some(c) = cal.get(&s.sensor) {
                    let x = c.apply(s.raw);
                    let e = peaks.entry(s.sensor).or_insert((f64::NEG_INFINITY, s.t_us));
                    if x > e.0 {
                        *e = (x, s.t_us);
                    }
                }
            }
            _ => {}
        }
    }
    peaks
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use ringnet_core::wire::{
        Calibration, EndOfStream, Sample, SensorCount, SensorInfo, StreamHeader, TriggerEvent,
        FORMAT_VERSION,
    };

    fn info(id: u16, kind: SensorKind) -> Frame {
        Frame::Sensor(SensorInfo {
            id,
            kind,
            name: "S".try_into().unwrap(),
            unit: "N".try_into().unwrap(),
            rate_hz: 1000,
            calibration: Calibration {
                gain: 0.5,
                offset: -1.0,
            },
            capacity: 1.0,
            camera: None,
        })
    }

    /// A small stream: header, two transducers (1, 2) and a laser (30), 1 kHz samples from
    /// t = 5 ms, a trigger, the end frame.
    pub(crate) fn stream(samples: u32) -> Vec<Frame> {
        let mut f = vec![
            Frame::Header(StreamHeader {
                version: FORMAT_VERSION,
                scenario_digest: 9,
                seed: 1,
                sensor_count: 3,
            }),
            info(1, SensorKind::TensionLink),
            info(2, SensorKind::TensionLink),
            info(30, SensorKind::Laser),
        ];
        for k in 0..samples {
            for id in [1u16, 2, 30] {
                f.push(Frame::Sample(Sample {
                    sensor: id,
                    counter: k,
                    t_us: 5000 + 1000 * k as u64,
                    raw: (k as i32 * 7 + id as i32 * 13) % 50 - 20,
                    flags: 0,
                }));
            }
            if k == 2 {
                f.push(Frame::Trigger(TriggerEvent {
                    sensor: 2,
                    t_us: 7000,
                }));
            }
        }
        let mut counts = Counts::new();
        for id in [1u16, 2, 30] {
            counts
                .push(SensorCount {
                    sensor: id,
                    count: samples,
                })
                .unwrap();
        }
        f.push(Frame::End(EndOfStream {
            counts,
            state_digest: 3,
        }));
        f
    }

    #[test]
    fn slots_group_by_instant_and_start_at_the_first_sample() {
        let s = Schedule::from_frames(&stream(4), &SensorFilter::All).unwrap();
        assert_eq!(s.t0_us, 5000);
        let dues: Vec<u64> = s.slots.iter().map(|s| s.due_us).collect();
        // header + 3 descriptions at 0 together with the first samples (due 0 too), then one
        // slot per millisecond, the trigger with the samples of its instant, the end at the last.
        assert_eq!(dues, [0, 1000, 2000, 3000]);
        assert_eq!(s.slots[0].frames, 4 + 3);
        assert_eq!(s.slots[2].frames, 4);
        assert_eq!(s.slots[3].frames, 4);
        assert_eq!(s.frame_count(), stream(4).len());
        // The bytes are the frames' encodings in order.
        let mut dec = FrameDecoder::new();
        let back: Vec<Frame> = dec.feed(&s.concatenated()).map(|r| r.unwrap()).collect();
        assert_eq!(back, stream(4));
    }

    #[test]
    fn transducer_filter_rewrites_header_and_end() {
        let s = Schedule::from_frames(&stream(3), &SensorFilter::transducers()).unwrap();
        assert_eq!(s.filtered_out, 1 + 3);
        match &s.frames[0] {
            Frame::Header(h) => assert_eq!(h.sensor_count, 2),
            f => panic!("{f:?}"),
        }
        match s.frames.last().unwrap() {
            Frame::End(e) => assert_eq!(
                e.counts.iter().map(|c| c.sensor).collect::<Vec<_>>(),
                [1, 2]
            ),
            f => panic!("{f:?}"),
        }
        assert!(s.frames.iter().any(|f| matches!(f, Frame::Trigger(_))));
        let ids = Schedule::from_frames(&stream(3), &"30".parse().unwrap()).unwrap();
        assert!(!ids.frames.iter().any(|f| matches!(f, Frame::Trigger(_))));
        assert_eq!(ids.frame_count(), 1 + 1 + 3 + 1);
    }

    #[test]
    fn due_times_never_decrease() {
        let mut f = stream(3);
        // A frame stamped before the previous one goes out with it.
        f.insert(
            9,
            Frame::Trigger(TriggerEvent {
                sensor: 1,
                t_us: 5500,
            }),
        );
        let s = Schedule::from_frames(&f, &SensorFilter::All).unwrap();
        assert!(s.slots.windows(2).all(|w| w[0].due_us < w[1].due_us));
    }

    #[test]
    fn peaks_and_filters_parse() {
        let p = sampled_peaks(&stream(10));
        let want = (0..10u32)
            .map(|k| 0.5 * ((k as i32 * 7 + 13) % 50 - 20) as f64 - 1.0)
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(p[&1].0, want);
        assert_eq!("all".parse::<SensorFilter>().unwrap(), SensorFilter::All);
        assert_eq!(
            "1, 2".parse::<SensorFilter>().unwrap(),
            SensorFilter::Ids(vec![1, 2])
        );
        assert!("trans"
            .parse::<SensorFilter>()
            .unwrap_err()
            .contains("transducers"));
    }

    #[test]
    fn damaged_source_is_refused() {
        let s = Schedule::from_frames(&stream(2), &SensorFilter::All).unwrap();
        let mut b = s.concatenated();
        b[3] ^= 0x40;
        assert!(matches!(
            Schedule::from_stream_bytes(&b, &SensorFilter::All),
            Err(ScheduleError::Damaged { .. })
        ));
    }
}
