//! ParaView output: one VTK XML PolyData file (`.vtp`, ASCII) per body per frame, and one
//! `.pvd` collection per body that lists its files with their simulated times, so ParaView
//! opens a body as one time series.
//!
//! A body with line cells (bonds) is written as points + lines, its `cell_data` one value per
//! line; a body without lines (a point cloud, a boulder) as points + one vertex cell per point.

use super::atomic;
use crate::record::{Frame, PolyBody};
use anyhow::bail;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Escapes text for an XML attribute value.
fn xml_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c if (c as u32) < 0x20 && c != '\t' => o.push(' '),
            c => o.push(c),
        }
    }
    o
}

/// A file-name-safe version of a body name.
pub fn file_stem(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() {
        "body".into()
    } else {
        s
    }
}

fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:?}")
    } else if v.is_nan() {
        "nan".into()
    } else if v > 0.0 {
        "inf".into()
    } else {
        "-inf".into()
    }
}

fn push_values(o: &mut String, vals: impl Iterator<Item = String>) {
    for (n, v) in vals.enumerate() {
        if n % 12 == 0 {
            o.push_str("\n          ");
        } else {
            o.push(' ');
        }
        o.push_str(&v);
    }
    o.push_str("\n        ");
}

fn data_array(
    o: &mut String,
    name: &str,
    ty: &str,
    comps: usize,
    vals: impl Iterator<Item = String>,
) {
    let _ = write!(o, "        <DataArray type=\"{ty}\"");
    if !name.is_empty() {
        let _ = write!(o, " Name=\"{}\"", xml_escape(name));
    }
    if comps > 1 {
        let _ = write!(o, " NumberOfComponents=\"{comps}\"");
    }
    o.push_str(" format=\"ascii\">");
    push_values(o, vals);
    o.push_str("</DataArray>\n");
}

/// The `.vtp` document of one body.
pub fn vtp_string(body: &PolyBody) -> anyhow::Result<String> {
    let np = body.points.len();
    for (name, vals) in &body.point_data {
        if vals.len() != np {
            bail!(
                "body {}: point array {name:?} has {} values for {np} points",
                body.name,
                vals.len()
            );
        }
    }
    for l in &body.lines {
        if l.iter().any(|&i| i as usize >= np) {
            bail!(
                "body {}: line {:?} refers to a point beyond the {np} points",
                body.name,
                l
            );
        }
    }
    let nl = body.lines.len();
    for (name, vals) in &body.cell_data {
        if vals.len() != nl {
            bail!(
                "body {}: cell array {name:?} has {} values for {nl} lines",
                body.name,
                vals.len()
            );
        }
    }
    let verts = if nl == 0 { np } else { 0 };
    let mut o = String::new();
    o.push_str("<?xml version=\"1.0\"?>\n");
    o.push_str("<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    o.push_str("  <PolyData>\n");
    let _ = writeln!(
        o,
        "    <Piece NumberOfPoints=\"{np}\" NumberOfVerts=\"{verts}\" NumberOfLines=\"{nl}\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">"
    );
    o.push_str("      <PointData>\n");
    for (name, vals) in &body.point_data {
        data_array(&mut o, name, "Float64", 1, vals.iter().map(|&v| num(v)));
    }
    o.push_str("      </PointData>\n");
    o.push_str("      <CellData>\n");
    if nl > 0 {
        for (name, vals) in &body.cell_data {
            data_array(&mut o, name, "Float64", 1, vals.iter().map(|&v| num(v)));
        }
    }
    o.push_str("      </CellData>\n");
    o.push_str("      <Points>\n");
    data_array(
        &mut o,
        "Points",
        "Float64",
        3,
        body.points.iter().flat_map(|p| p.iter().map(|&v| num(v))),
    );
    o.push_str("      </Points>\n");
    o.push_str("      <Verts>\n");
    data_array(
        &mut o,
        "connectivity",
        "Int64",
        1,
        (0..verts).map(|i| i.to_string()),
    );
    data_array(
        &mut o,
        "offsets",
        "Int64",
        1,
        (1..=verts).map(|i| i.to_string()),
    );
    o.push_str("      </Verts>\n");
    o.push_str("      <Lines>\n");
    data_array(
        &mut o,
        "connectivity",
        "Int64",
        1,
        body.lines
            .iter()
            .flat_map(|l| l.iter().map(|i| i.to_string())),
    );
    data_array(
        &mut o,
        "offsets",
        "Int64",
        1,
        (1..=nl).map(|i| (2 * i).to_string()),
    );
    o.push_str("      </Lines>\n");
    o.push_str("    </Piece>\n");
    o.push_str("  </PolyData>\n");
    o.push_str("</VTKFile>\n");
    Ok(o)
}

/// The `.pvd` collection document: `(time_s, file name relative to the .pvd)` pairs.
pub fn pvd_string(entries: &[(f64, String)]) -> String {
    let mut o = String::new();
    o.push_str("<?xml version=\"1.0\"?>\n");
    o.push_str("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    o.push_str("  <Collection>\n");
    for (t, file) in entries {
        let _ = writeln!(
            o,
            "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>",
            num(*t),
            xml_escape(file)
        );
    }
    o.push_str("  </Collection>\n");
    o.push_str("</VTKFile>\n");
    o
}

/// Writes every frame's bodies into `dir` (`<body>_<frame>.vtp`) and one `<body>.pvd` per
/// body; returns the files written.
pub fn write_frames(dir: &Path, frames: &[Frame]) -> anyhow::Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    if frames.is_empty() {
        return Ok(written);
    }
    std::fs::create_dir_all(dir)?;
    // Bodies in first-seen order (a fixed order, whatever the frames hold).
    let mut collections: Vec<(String, Vec<(f64, String)>)> = Vec::new();
    for (fi, frame) in frames.iter().enumerate() {
        for body in &frame.bodies {
            let stem = file_stem(&body.name);
            let file = format!("{stem}_{fi:06}.vtp");
            let path = dir.join(&file);
            atomic::write_bytes(&path, vtp_string(body)?.as_bytes())?;
            written.push(path);
            match collections.iter_mut().find(|(s, _)| *s == stem) {
                Some((_, list)) => list.push((frame.time_s, file)),
                None => collections.push((stem, vec![(frame.time_s, file)])),
            }
        }
    }
    for (stem, list) in &collections {
        let path = dir.join(format!("{stem}.pvd"));
        atomic::write_bytes(&path, pvd_string(list).as_bytes())?;
        written.push(path);
    }
    Ok(written)
}
