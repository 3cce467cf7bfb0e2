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
//! This module owns the errors, the atomic file and the binary writer; [`csv`] the CSV files,
//! [`decode`] reading a stream back, [`memory`] a stream built in memory ([`StreamBytes`]).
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

mod csv;
mod decode;
mod memory;

pub use csv::CsvWriters;
pub use decode::{decode_to_csv, DecodeReport, SensorReport};
pub use memory::StreamBytes;

use std::fmt;
use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use ringnet_core::wire::{self, Frame, MAX_FRAME};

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
    /// More sensors than one stream's end frame can count.
    TooManySensors(usize),
}

impl fmt::Display for StreamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StreamError::Io { path, source } => write!(f, "{}: {source}", path.display()),
            StreamError::Encode(e) => write!(f, "cannot encode frame: {e}"),
            StreamError::TooManySensors(n) => write!(
                f,
                "{n} sensors in one stream; the wire format counts at most {}",
                ringnet_core::wire::MAX_SENSORS
            ),
        }
    }
}

impl std::error::Error for StreamError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            StreamError::Io { source, .. } => Some(source),
            StreamError::Encode(e) => Some(e),
            StreamError::TooManySensors(_) => None,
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

#[cfg(test)]
mod tests;
