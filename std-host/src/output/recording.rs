//! The instruments' files: `<out>/streams/`.
//!
//! | file | written when |
//! |---|---|
//! | `streams/<stream>` (e.g. `instruments.bin`) | `[output] streams` |
//! | `streams/<sensor>.csv` (`TL01.csv`, `CAM_FRONT.csv`): the stream decoded | `streams` and `csv` |
//! | `streams/<table>.csv` (measured beside the truth, tracking) | `streams` and `csv` |
//!
//! The per-sensor CSV files are made by decoding the stream file just written
//! ([`crate::streams::decode_to_csv`]), so they are byte for byte those that
//! `ringnet decode streams/instruments.bin --csv DIR` gives. The recording's tables are written
//! with integers as integers (`timestamp_us`, `raw_counts`, `flags`), other numbers in their
//! shortest round-trip form, and an empty cell for a missing value (NaN). `[output]
//! streams = false` writes nothing under `streams/`; the recording's summary goes into
//! `summary.json` under `instruments` in every case.

use super::{atomic, csv, vtk};
use crate::record::{Recording, Table};
use crate::streams::decode_to_csv;
use anyhow::{bail, Context};
use std::path::{Path, PathBuf};

/// Name of the instruments' sub-folder.
pub const STREAMS_DIR: &str = "streams";

/// Formats one cell of a recording table.
pub fn fmt_cell(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else if v.fract() == 0.0 && v.abs() < 9.007_199_254_740_992e15 {
        format!("{}", v as i64)
    } else {
        csv::fmt_f64(v)
    }
}

/// Writes a recording table to `path` atomically.
pub fn write_recording_table(path: &Path, table: &Table) -> anyhow::Result<()> {
    let header: Vec<String> = table.columns.clone();
    let mut rows = Vec::with_capacity(table.rows.len());
    for (i, row) in table.rows.iter().enumerate() {
        if row.len() != table.columns.len() {
            bail!(
                "table {}: row {} has {} values for {} columns",
                table.name,
                i,
                row.len(),
                table.columns.len()
            );
        }
        rows.push(row.iter().map(|&v| fmt_cell(v)).collect());
    }
    csv::write_string_rows(path, &header, &rows)
}

/// Writes `rec` under `out_dir/streams/` as the two switches ask; returns the files written.
pub fn write_recording(
    out_dir: &Path,
    rec: &Recording,
    streams: bool,
    csv_files: bool,
) -> anyhow::Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    if !streams || (rec.streams.is_empty() && rec.tables.is_empty()) {
        return Ok(written);
    }
    let dir = out_dir.join(STREAMS_DIR);
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("cannot create folder {}", dir.display()))?;
    for (name, bytes) in &rec.streams {
        let safe = !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
            && !name.starts_with('.');
        if !safe {
            bail!("stream file name {name:?} is not a plain file name");
        }
        let path = dir.join(name);
        atomic::write_bytes(&path, bytes)?;
        written.push(path.clone());
        if csv_files {
            let report = decode_to_csv(&path, &dir)
                .map_err(crate::Error::Stream)
                .with_context(|| format!("cannot decode {}", path.display()))?;
            if !report.is_complete() {
                log::warn!("{}: {report}", path.display());
            }
            written.extend(report.sensors.iter().map(|s| s.csv.clone()));
        }
    }
    if csv_files {
        for t in &rec.tables {
            let path = dir.join(format!("{}.csv", vtk::file_stem(&t.name)));
            write_recording_table(&path, t)?;
            written.push(path);
        }
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::fmt_cell;

    #[test]
    fn cells() {
        assert_eq!(fmt_cell(1000.0), "1000");
        assert_eq!(fmt_cell(-3.0), "-3");
        assert_eq!(fmt_cell(0.25), "0.25");
        assert_eq!(fmt_cell(f64::NAN), "");
        assert_eq!(fmt_cell(1e300), "1e300");
    }
}
