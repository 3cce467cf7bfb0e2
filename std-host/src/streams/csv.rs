//! Per-instrument CSV files of a stream: one file per declared sensor, its header row with
//! units, a row per sample or camera frame (layout in [`super`]).

use super::{io_err, AtomicFile, StreamError};
use ringnet_core::wire::{sample_flags, CameraFrame, Frame, Sample, SensorInfo, SensorKind};
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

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
