//! Host writers of instrument streams: the binary stream file (the firmware's wire format,
//! written atomically), per-instrument CSV files for analysis, and [`decode_to_csv`], which
//! turns a stream file back into the same CSV files.
//!
//! A run loop writes every frame to both sinks:
//!
//! ```ignore
//! let mut stream = StreamWriter::create(Path::new("out/run.rnet"))?;
//! let mut csv = CsvWriters::create(Path::new("out/csv"))?;
//! for frame in frames {            // Header, Sensor ×n, Sample/Camera/Trigger…, End
//!     stream.write(&frame)?;
//!     csv.write(&frame)?;
//! }
//! stream.finish()?;
//! csv.finish()?;
//! ```
//!
//! Both sinks and the decoder go through [`CsvWriters`], so the CSV files of a run and those
//! decoded from its stream are byte-identical.
//!
//! CSV layout (one file per sensor, named after the sensor, header row with units, loads in
//! pandas with `pd.read_csv(path)` as is):
//! * tension link, load cell: `timestamp_us,counter,raw_counts,flags,force_n`
//! * laser: `timestamp_us,counter,raw_counts,flags,distance_m` (empty distance on dropout)
//! * camera: `timestamp_us,counter,target0_u_px,target0_v_px,target0_flags,target1_u_px,…`
//!
//! Engineering values are `gain · raw + offset` from the stream header, in f64, printed with
//! one decimal more than one count needs (tension link: 4 decimals of N for 4.8 mN per count;
//! laser: 6 decimals of m for 10 µm); the raw counts are beside them. Camera coordinates are
//! exact (`counts / subpixel`). Rows are in stream order, so a file is sorted by timestamp.

use std::collections::BTreeMap;
use std::fmt;
use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use ringnet_core::wire::{
    self, sample_flags, CameraFrame, DecodeStats, EndOfStream, Frame, FrameDecoder, Sample,
    SensorInfo, SensorKind, StreamHeader, TriggerEvent, MAX_FRAME,
};

/// What went wrong while writing or decoding a stream.
#[derive(Debug)]
pub enum StreamError {
    /// A file could not be created, written or renamed.
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: io::Error,
    },
    /// A frame could not be encoded (too large for the wire format).
    Encode(ringnet_core::Error),
}

impl fmt::Display for StreamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StreamError::Io { path, source } => write!(f, "{}: {source}", path.display()),
            StreamError::Encode(e) => write!(f, "cannot encode frame: {e}"),
        }
    }
}

impl std::error::Error for StreamError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            StreamError::Io { source, .. } => Some(source),
            StreamError::Encode(e) => Some(e),
        }
    }
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> StreamError + '_ {
    move |source| StreamError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A file written under a temporary name in the same directory and renamed into place by
/// `commit`, so that a reader never sees a partial file; dropped uncommitted, it is removed.
struct AtomicFile {
    path: PathBuf,
    tmp: PathBuf,
    out: Option<BufWriter<File>>,
}

impl AtomicFile {
    fn create(path: &Path) -> Result<Self, StreamError> {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
        let f = File::create(&tmp).map_err(io_err(&tmp))?;
        Ok(AtomicFile {
            path: path.to_path_buf(),
            tmp,
            out: Some(BufWriter::new(f)),
        })
    }

    fn write_all(&mut self, bytes: &[u8]) -> Result<(), StreamError> {
        let out = self.out.as_mut().expect("written after commit");
        out.write_all(bytes).map_err(io_err(&self.tmp))
    }

    fn commit(mut self) -> Result<PathBuf, StreamError> {
        let out = self.out.take().expect("committed twice");
        let f = out.into_inner().map_err(|e| StreamError::Io {
            path: self.tmp.clone(),
            source: e.into_error(),
        })?;
        f.sync_all().map_err(io_err(&self.tmp))?;
        drop(f);
        fs::rename(&self.tmp, &self.path).map_err(io_err(&self.path))?;
        Ok(self.path.clone())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

/// Writes a binary stream file: a leading `0x00` (so that a reader resynchronises at once),
/// then every frame encoded by [`wire::encode`]. The file appears at its path only on
/// [`StreamWriter::finish`].
pub struct StreamWriter {
    file: AtomicFile,
    bytes: u64,
    frames: u64,
}

impl StreamWriter {
    /// Starts a stream file at `path` (its directory must exist).
    pub fn create(path: &Path) -> Result<Self, StreamError> {
        let mut file = AtomicFile::create(path)?;
        file.write_all(&[wire::DELIMITER])?;
        Ok(StreamWriter {
            file,
            bytes: 1,
            frames: 0,
        })
    }

    /// Appends one frame.
    pub fn write(&mut self, frame: &Frame) -> Result<(), StreamError> {
        let mut buf = [0u8; MAX_FRAME];
        let n = wire::encode(frame, &mut buf).map_err(StreamError::Encode)?;
        self.file.write_all(&buf[..n])?;
        self.bytes += n as u64;
        self.frames += 1;
        Ok(())
    }

    /// Flushes, syncs and renames the file into place; returns its size in bytes.
    pub fn finish(self) -> Result<u64, StreamError> {
        self.file.commit()?;
        Ok(self.bytes)
    }

    /// Frames written so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }
}

/// The engineering-value column of a scalar sensor: quantity and unit, e.g. `force_n`.
fn value_column(info: &SensorInfo) -> String {
    let quantity = match info.kind {
        SensorKind::TensionLink | SensorKind::LoadCell => "force",
        SensorKind::Laser => "distance",
        SensorKind::Camera => "position",
    };
    let unit: String = info
        .unit
        .chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .collect::<String>()
        .to_ascii_lowercase();
    if unit.is_empty() {
        quantity.to_string()
    } else {
        format!("{quantity}_{unit}")
    }
}

/// Decimals that print a calibrated value to one digit finer than one count.
fn value_decimals(gain: f32) -> usize {
    let g = (gain as f64).abs();
    if g > 0.0 && g.is_finite() {
        // (tolerate the f32 rounding of decimal gains such as 1e-5)
        (-g.log10() - 1e-6).ceil().clamp(0.0, 15.0) as usize + 1
    } else {
        6
    }
}

/// A file-name-safe form of a sensor name.
fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

struct SensorCsv {
    info: SensorInfo,
    file: AtomicFile,
    rows: u64,
    /// Decimals of the engineering value: one more than the resolution (one count) needs.
    decimals: usize,
}

impl SensorCsv {
    fn sample_row(&mut self, s: &Sample) -> Result<(), StreamError> {
        let value = if s.flags & sample_flags::DROPOUT != 0 {
            String::new()
        } else {
            format!("{:.*}", self.decimals, self.info.calibration.apply(s.raw))
        };
        let line = format!("{},{},{},{},{}\n", s.t_us, s.counter, s.raw, s.flags, value);
        self.rows += 1;
        self.file.write_all(line.as_bytes())
    }

    fn camera_row(&mut self, c: &CameraFrame) -> Result<(), StreamError> {
        let sub = self.info.camera.map_or(1, |ci| ci.subpixel.max(1)) as f64;
        let n = self.info.camera.map_or(0, |ci| ci.targets as usize);
        let mut line = format!("{},{}", c.t_us, c.counter);
        for i in 0..n {
            match c.targets.get(i) {
                Some(t) => line.push_str(&format!(
                    ",{},{},{}",
                    t.u as f64 / sub,
                    t.v as f64 / sub,
                    t.flags
                )),
                None => line.push_str(",,,"),
            }
        }
        line.push('\n');
        self.rows += 1;
        self.file.write_all(line.as_bytes())
    }
}

/// Per-instrument CSV files, opened as the stream's [`SensorInfo`] frames arrive.
pub struct CsvWriters {
    dir: PathBuf,
    sensors: BTreeMap<u16, SensorCsv>,
    orphans: u64,
}

impl CsvWriters {
    /// CSV files in `dir` (created if missing).
    pub fn create(dir: &Path) -> Result<Self, StreamError> {
        fs::create_dir_all(dir).map_err(io_err(dir))?;
        Ok(CsvWriters {
            dir: dir.to_path_buf(),
            sensors: BTreeMap::new(),
            orphans: 0,
        })
    }

    /// Takes one frame: a sensor description opens its file, a sample or camera frame adds a
    /// row, anything else is ignored. A sample of an undeclared sensor is counted
    /// ([`CsvWriters::orphans`]) and dropped.
    pub fn write(&mut self, frame: &Frame) -> Result<(), StreamError> {
        match frame {
            Frame::Sensor(info) => self.open(info),
            Frame::Sample(s) => match self.sensors.get_mut(&s.sensor) {
                Some(c) if c.info.kind != SensorKind::Camera => c.sample_row(s),
                _ => {
                    self.orphans += 1;
                    Ok(())
                }
            },
            Frame::Camera(f) => match self.sensors.get_mut(&f.camera) {
                Some(c) if c.info.kind == SensorKind::Camera => c.camera_row(f),
                _ => {
                    self.orphans += 1;
                    Ok(())
                }
            },
            _ => Ok(()),
        }
    }

    fn open(&mut self, info: &SensorInfo) -> Result<(), StreamError> {
        if self.sensors.contains_key(&info.id) {
            return Ok(()); // a repeated header (e.g. re-sent for late joiners)
        }
        let mut stem = file_stem(&info.name);
        let taken = |s: &str| {
            self.sensors
                .values()
                .any(|c| c.file.path.file_stem().is_some_and(|f| f == s))
        };
        if stem.is_empty() || taken(&stem) {
            stem = if stem.is_empty() {
                format!("sensor_{}", info.id)
            } else {
                format!("{stem}_{}", info.id)
            };
        }
        let mut file = AtomicFile::create(&self.dir.join(format!("{stem}.csv")))?;
        let header = if info.kind == SensorKind::Camera {
            let mut h = String::from("timestamp_us,counter");
            for t in 0..info.camera.map_or(0, |c| c.targets) {
                h.push_str(&format!(",target{t}_u_px,target{t}_v_px,target{t}_flags"));
            }
            h
        } else {
            format!(
                "timestamp_us,counter,raw_counts,flags,{}",
                value_column(info)
            )
        };
        file.write_all(header.as_bytes())?;
        file.write_all(b"\n")?;
        self.sensors.insert(
            info.id,
            SensorCsv {
                info: info.clone(),
                file,
                rows: 0,
                decimals: value_decimals(info.calibration.gain),
            },
        );
        Ok(())
    }

    /// Samples or frames that named no declared sensor.
    pub fn orphans(&self) -> u64 {
        self.orphans
    }

    /// Rows written per sensor id.
    pub fn rows(&self) -> BTreeMap<u16, u64> {
        self.sensors.iter().map(|(&id, c)| (id, c.rows)).collect()
    }

    /// Closes every file and moves it into place; returns the paths by sensor id.
    pub fn finish(self) -> Result<BTreeMap<u16, PathBuf>, StreamError> {
        let mut out = BTreeMap::new();
        for (id, c) in self.sensors {
            out.insert(id, c.file.commit()?);
        }
        Ok(out)
    }
}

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

#[cfg(test)]
mod tests {
    use super::*;
    use ringnet_core::sensors::{
        AnalogConfig, AnalogSensor, Camera, CameraConfig, Laser, LaserConfig,
    };
    use ringnet_core::wire::{Counts, SensorCount, FORMAT_VERSION};
    use ringnet_core::{Real, Vec3};

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("ringnet-streams-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    /// A short synthetic run: two tension links, a laser and a camera with two targets.
    fn frames() -> Vec<Frame> {
        let mut tl1 = AnalogSensor::new(1, AnalogConfig::tension_link_20kn(), 5).unwrap();
        let mut tl2 = AnalogSensor::new(2, AnalogConfig::tension_link_20kn(), 5).unwrap();
        let mut laser =
            Laser::new(30, LaserConfig::over_flume(Vec3::ZERO, Vec3::Z, 0.25), 5).unwrap();
        let mut cfg = CameraConfig::default_front(Vec3::new(0.0, 0.0, 1.0), Vec3::X, Vec3::Z);
        cfg.targets = 2;
        let mut cam = Camera::new(11, cfg, 5).unwrap();
        let infos = [
            tl1.info("TL01"),
            tl2.info("TL02"),
            laser.info("laser"),
            cam.info("cam front"),
        ];
        let mut out = vec![Frame::Header(StreamHeader {
            version: FORMAT_VERSION,
            scenario_digest: 1,
            seed: 5,
            sensor_count: infos.len() as u16,
        })];
        out.extend(infos.iter().cloned().map(Frame::Sensor));
        let dt = 1e-5;
        for i in 0..=2000u32 {
            let t = i as Real * dt;
            let f = 10_000.0 * t;
            tl1.update(t, f, |s| out.push(Frame::Sample(s))).unwrap();
            tl2.update(t, -f, |s| out.push(Frame::Sample(s))).unwrap();
            laser
                .update(t, if t < 0.01 { 0.01 } else { 0.24 }, |s| {
                    out.push(Frame::Sample(s))
                })
                .unwrap();
            let b = Vec3::new(-1.0 + 5.0 * t, 0.0, 1.0);
            cam.update(t, &[b, Vec3::new(0.0, 0.5, 1.2)], &[], |c| {
                out.push(Frame::Camera(c))
            })
            .unwrap();
        }
        let mut counts = Counts::new();
        for (id, n) in [
            (1, tl1.count()),
            (2, tl2.count()),
            (30, laser.count()),
            (11, cam.count()),
        ] {
            counts
                .push(SensorCount {
                    sensor: id,
                    count: n,
                })
                .unwrap();
        }
        out.push(Frame::End(EndOfStream {
            counts,
            state_digest: 77,
        }));
        out
    }

    fn read_dir(d: &Path) -> BTreeMap<String, String> {
        fs::read_dir(d)
            .unwrap()
            .map(|e| {
                let p = e.unwrap().path();
                (
                    p.file_name().unwrap().to_string_lossy().into_owned(),
                    fs::read_to_string(&p).unwrap(),
                )
            })
            .collect()
    }

    #[test]
    fn live_csv_and_decoded_csv_are_identical() {
        let d = scratch("roundtrip");
        let frames = frames();
        let mut w = StreamWriter::create(&d.join("run.rnet")).unwrap();
        let mut csv = CsvWriters::create(&d.join("live")).unwrap();
        for f in &frames {
            w.write(f).unwrap();
            csv.write(f).unwrap();
        }
        w.finish().unwrap();
        csv.finish().unwrap();
        let report = decode_to_csv(&d.join("run.rnet"), &d.join("decoded")).unwrap();
        assert!(report.is_complete(), "{report}");
        let live = read_dir(&d.join("live"));
        assert_eq!(live, read_dir(&d.join("decoded")));
        let names: Vec<&str> = live.keys().map(|s| s.as_str()).collect();
        assert_eq!(
            names,
            ["TL01.csv", "TL02.csv", "cam_front.csv", "laser.csv"]
        );
        let tl = &live["TL01.csv"];
        let mut lines = tl.lines();
        assert_eq!(
            lines.next(),
            Some("timestamp_us,counter,raw_counts,flags,force_n")
        );
        assert_eq!(tl.lines().count(), 1 + 21);
        assert!(live["laser.csv"].starts_with("timestamp_us,counter,raw_counts,flags,distance_m\n"));
        // Dropout rows have an empty distance (NaN in pandas).
        assert!(live["laser.csv"].lines().any(|l| l.ends_with(",4,")));
        assert!(live["cam_front.csv"].starts_with(
            "timestamp_us,counter,target0_u_px,target0_v_px,target0_flags,target1_u_px,target1_v_px,target1_flags\n"
        ));
        assert_eq!(report.sensors.len(), 4);
        assert_eq!(report.sensors[0].samples, 21);
        // No temporary files are left behind.
        assert!(fs::read_dir(&d).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .ends_with(".tmp")));
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn corrupted_stream_is_reported_not_fatal() {
        let d = scratch("corrupt");
        let mut w = StreamWriter::create(&d.join("run.rnet")).unwrap();
        for f in &frames() {
            w.write(f).unwrap();
        }
        w.finish().unwrap();
        let mut bytes = fs::read(d.join("run.rnet")).unwrap();
        let n = bytes.len();
        bytes[n / 2] ^= 0x20; // one corrupted frame
        bytes.truncate(n - 3); // and the end frame cut off
        fs::write(d.join("bad.rnet"), &bytes).unwrap();
        let r = decode_to_csv(&d.join("bad.rnet"), &d.join("csv")).unwrap();
        assert!(!r.is_complete());
        assert!(r.end.is_none());
        assert_eq!(r.stats.truncated, 1);
        assert!(r.stats.bad() >= 2, "{r}");
        assert!(r.sensors.iter().map(|s| s.counter_gaps).sum::<u64>() <= 1);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn unfinished_writer_leaves_nothing() {
        let d = scratch("atomic");
        {
            let mut w = StreamWriter::create(&d.join("run.rnet")).unwrap();
            w.write(&frames()[0]).unwrap();
        }
        assert_eq!(fs::read_dir(&d).unwrap().count(), 0);
        fs::remove_dir_all(&d).unwrap();
    }
}
