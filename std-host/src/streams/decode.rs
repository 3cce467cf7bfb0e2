//! Reading a stream file back: [`decode_to_csv`] writes the CSV files a run writes and
//! reports what it found (sensors, counter gaps, triggers, bad frames, completeness).

use super::{io_err, CsvWriters, StreamError};
use ringnet_core::wire::{
    DecodeStats, EndOfStream, Frame, FrameDecoder, SensorInfo, StreamHeader, TriggerEvent,
};
use std::collections::BTreeMap;
use std::fmt;
use std::fs;
use std::path::{Path, PathBuf};

/// One sensor as seen by [`decode_to_csv`].
#[derive(Clone, Debug, PartialEq)]
pub struct SensorReport {
    /// Its description from the stream header.
    pub info: SensorInfo,
    /// Samples (frames) decoded.
    pub samples: u64,
    /// Samples missing according to the sample counters (lost or corrupted frames).
    pub counter_gaps: u64,
    /// Its CSV file.
    pub csv: PathBuf,
}

/// What [`decode_to_csv`] found in a stream.
#[derive(Clone, Debug, PartialEq)]
pub struct DecodeReport {
    /// Size of the stream file.
    pub bytes: u64,
    /// The stream header, if one decoded.
    pub header: Option<StreamHeader>,
    /// Every declared sensor, by id.
    pub sensors: Vec<SensorReport>,
    /// Trigger events.
    pub triggers: Vec<TriggerEvent>,
    /// The end-of-stream frame, if one decoded.
    pub end: Option<EndOfStream>,
    /// Good and bad frame counts of the decoder.
    pub stats: DecodeStats,
    /// Samples of undeclared sensors.
    pub orphans: u64,
}

impl DecodeReport {
    /// Whether the stream is complete and intact: a header, an end frame whose per-sensor
    /// counts match what was decoded, no bad frame and no counter gap.
    pub fn is_complete(&self) -> bool {
        let Some(end) = &self.end else { return false };
        let counts_match = end.counts.iter().all(|c| {
            self.sensors
                .iter()
                .find(|s| s.info.id == c.sensor)
                .map_or(c.count == 0, |s| s.samples == c.count as u64)
        });
        self.header.is_some()
            && counts_match
            && self.stats.bad() == 0
            && self.sensors.iter().all(|s| s.counter_gaps == 0)
            && self.orphans == 0
    }
}

impl fmt::Display for DecodeReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = &self.stats;
        writeln!(
            f,
            "{} bytes, {} frames decoded, {} bad",
            self.bytes,
            s.frames,
            s.bad()
        )?;
        if s.bad() > 0 {
            writeln!(
                f,
                "  bad frames: {} COBS, {} CRC, {} unknown/invalid, {} overlong, {} truncated",
                s.cobs, s.crc, s.postcard, s.overlong, s.truncated
            )?;
        }
        match &self.header {
            Some(h) => writeln!(
                f,
                "  format v{}, scenario {:016x}, seed {}, {} sensors",
                h.version, h.scenario_digest, h.seed, h.sensor_count
            )?,
            None => writeln!(f, "  no stream header")?,
        }
        for r in &self.sensors {
            writeln!(
                f,
                "  {:>3} {:<12} {:?} {} Hz: {} samples, {} missing -> {}",
                r.info.id,
                r.info.name.as_str(),
                r.info.kind,
                r.info.rate_hz,
                r.samples,
                r.counter_gaps,
                r.csv.display()
            )?;
        }
        for t in &self.triggers {
            writeln!(f, "  trigger on sensor {} at {} us", t.sensor, t.t_us)?;
        }
        match &self.end {
            Some(e) => writeln!(f, "  end of stream, state digest {:016x}", e.state_digest)?,
            None => writeln!(f, "  no end-of-stream frame (truncated stream)")?,
        }
        write!(
            f,
            "  {}",
            if self.is_complete() {
                "complete"
            } else {
                "INCOMPLETE"
            }
        )
    }
}

/// Decodes the stream file `stream_path` into one CSV file per sensor in `out_dir` (the same
/// files a run writes); corrupted frames are skipped, counted, and reported.
pub fn decode_to_csv(stream_path: &Path, out_dir: &Path) -> Result<DecodeReport, StreamError> {
    let bytes = fs::read(stream_path).map_err(io_err(stream_path))?;
    let mut csv = CsvWriters::create(out_dir)?;
    let mut dec = FrameDecoder::new();
    let mut header = None;
    let mut infos: Vec<SensorInfo> = Vec::new();
    let mut next_counter: BTreeMap<u16, u32> = BTreeMap::new();
    let mut gaps: BTreeMap<u16, u64> = BTreeMap::new();
    let mut triggers = Vec::new();
    let mut end = None;
    let mut frames: Vec<Frame> = dec.feed(&bytes).filter_map(Result::ok).collect();
    let _ = dec.finish();
    for frame in frames.drain(..) {
        csv.write(&frame)?;
        let counter = match &frame {
            Frame::Header(h) => {
                header = Some(*h);
                None
            }
            Frame::Sensor(i) => {
                if !infos.iter().any(|x| x.id == i.id) {
                    infos.push(i.clone());
                }
                None
            }
            Frame::Sample(s) => Some((s.sensor, s.counter)),
            Frame::Camera(c) => Some((c.camera, c.counter)),
            Frame::Trigger(t) => {
                triggers.push(*t);
                None
            }
            Frame::End(e) => {
                end = Some(e.clone());
                None
            }
            // A monitoring unit's report (hil-sim/firmware), not instrument data.
            Frame::Event(_) => None,
        };
        if let Some((id, k)) = counter {
            let want = next_counter.get(&id).copied().unwrap_or(0);
            if k > want {
                *gaps.entry(id).or_default() += (k - want) as u64;
            }
            next_counter.insert(id, k.wrapping_add(1));
        }
    }
    let rows = csv.rows();
    let orphans = csv.orphans();
    let paths = csv.finish()?;
    let sensors = infos
        .into_iter()
        .map(|info| SensorReport {
            samples: rows.get(&info.id).copied().unwrap_or(0),
            counter_gaps: gaps.get(&info.id).copied().unwrap_or(0),
            csv: paths.get(&info.id).cloned().unwrap_or_default(),
            info,
        })
        .collect();
    Ok(DecodeReport {
        bytes: bytes.len() as u64,
        header,
        sensors,
        triggers,
        end,
        stats: dec.stats(),
        orphans,
    })
}
