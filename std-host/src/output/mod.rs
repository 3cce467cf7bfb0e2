//! Output writers: a [`RunOutput`] → files in a run's output folder.
//!
//! | file | written when |
//! |---|---|
//! | `summary.json` | always |
//! | `<table>.csv` | `[output] csv` (default true) |
//! | `<plot>.png`, `<picture>.png` | `[output] plots` (default true) |
//! | `paraview/<body>.pvd`, `paraview/<body>_<frame>.vtp` | `[output] paraview` (default true) and the run made frames |
//! | `streams/…`: instrument stream, its per-sensor CSV files, measured-vs-truth tables | the run has instruments; see [`recording`] |
//!
//! Every file goes through [`atomic`]: written to a temporary name, renamed when complete.

pub mod atomic;
pub mod csv;
pub mod picture;
pub mod plot;
pub mod recording;
pub mod summary;
pub mod vtk;

pub use summary::RunMeta;

use crate::record::RunOutput;
use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `[output]` in a scenario file: which kinds of files a run writes.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSettings {
    /// PNG plots.
    pub plots: bool,
    /// ParaView `.pvd`/`.vtp` files (only if the run settings ask for frames).
    pub paraview: bool,
    /// CSV tables.
    pub csv: bool,
    /// Binary instrument streams (written by the instrument stream writer).
    pub streams: bool,
}

impl Default for OutputSettings {
    fn default() -> Self {
        OutputSettings {
            plots: true,
            paraview: true,
            csv: true,
            streams: true,
        }
    }
}

/// Name of the ParaView sub-folder.
pub const PARAVIEW_DIR: &str = "paraview";

/// Writes everything `out` holds into `out_dir` (created if needed) as `settings` asks;
/// returns the files written. CSV tables and `summary.json` come first; an instrument file,
/// plot or frame that cannot be written does not stop the others, and the first such error is
/// returned at the end.
pub fn write_all(
    out_dir: &Path,
    out: &RunOutput,
    settings: &OutputSettings,
    meta: &RunMeta,
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(out_dir)
        .with_context(|| format!("cannot create output folder {}", out_dir.display()))?;
    let mut written = Vec::new();
    if settings.csv {
        for t in &out.tables {
            let path = out_dir.join(format!("{}.csv", vtk::file_stem(&t.name)));
            csv::write_table(&path, t)?;
            written.push(path);
        }
    }
    let path = out_dir.join("summary.json");
    summary::write_summary(&path, out, meta)?;
    written.push(path);

    let mut first_err: Option<anyhow::Error> = None;
    if let Some(rec) = &out.recording {
        match recording::write_recording(out_dir, rec, settings.streams, settings.csv) {
            Ok(mut files) => written.append(&mut files),
            Err(e) => {
                log::warn!("{e:#}");
                first_err.get_or_insert(e);
            }
        }
    }
    if settings.plots {
        for p in &out.plots {
            let stem = p.file.strip_suffix(".png").unwrap_or(&p.file);
            let path = out_dir.join(vtk::file_stem(stem) + ".png");
            match plot::write_plot(&path, p, &out.tables) {
                Ok(()) => written.push(path),
                Err(e) => {
                    log::warn!("{e:#}");
                    first_err.get_or_insert(e);
                }
            }
        }
        for p in &out.pictures {
            let stem = p.file.strip_suffix(".png").unwrap_or(&p.file);
            let path = out_dir.join(vtk::file_stem(stem) + ".png");
            match picture::write_picture(&path, p) {
                Ok(()) => written.push(path),
                Err(e) => {
                    log::warn!("{e:#}");
                    first_err.get_or_insert(e);
                }
            }
        }
    }
    if settings.paraview && !out.frames.is_empty() {
        let dir = out_dir.join(PARAVIEW_DIR);
        // Frames of an earlier run in the same folder (`--force`) would mix with ours.
        remove_stale_frames(&dir);
        match vtk::write_frames(&dir, &out.frames) {
            Ok(mut files) => written.append(&mut files),
            Err(e) => {
                log::warn!("{e:#}");
                first_err.get_or_insert(e);
            }
        }
    }
    match first_err {
        Some(e) => Err(e),
        None => Ok(written),
    }
}

/// Removes `.vtp` and `.pvd` files from a ParaView folder (and nothing else).
fn remove_stale_frames(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if matches!(p.extension().and_then(|x| x.to_str()), Some("vtp" | "pvd")) {
            let _ = std::fs::remove_file(p);
        }
    }
}
