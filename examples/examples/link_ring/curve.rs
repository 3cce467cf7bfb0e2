//! Force–displacement curves: the fine rig's (run through the host, or read from an earlier
//! run's CSV), sampled at the rig's comparison points, with the group's width.

use anyhow::{anyhow, Result};
use ringnet_core::Real;
use std::sync::atomic::AtomicBool;

/// A force–displacement curve.
#[derive(Clone, Debug, Default)]
pub struct Curve {
    pub disp: Vec<Real>,
    pub force: Vec<Real>,
    /// The group's width across the pull at each row (the rig's `width_m`), m; empty if not
    /// known.
    pub width: Vec<Real>,
    /// The run's largest force over every step (its summary's `peak_force_n`), N: the
    /// group's break load; 0 if not known.
    pub step_peak: Real,
}

impl Curve {
    /// The force at displacement `d` (linear interpolation; 0 before the first row).
    pub fn at(&self, d: Real) -> Real {
        let i = self.disp.partition_point(|&x| x < d);
        if i == 0 || i >= self.disp.len() {
            return if i == 0 {
                0.0
            } else {
                *self.force.last().unwrap()
            };
        }
        let (x0, x1) = (self.disp[i - 1], self.disp[i]);
        let (f0, f1) = (self.force[i - 1], self.force[i]);
        f0 + (f1 - f0) * (d - x0) / (x1 - x0).max(1e-12)
    }
    pub fn peak(&self) -> Real {
        self.force.iter().cloned().fold(0.0, Real::max)
    }
    /// The first displacement where the force reaches `f`.
    pub fn first_reaching(&self, f: Real) -> Real {
        let i = self.force.iter().position(|&x| x >= f).unwrap_or(0);
        self.disp[i]
    }
    /// The tensile domain as a line through the points at 20 % and 80 % of the peak: its
    /// slope (N/m) and where it meets zero force (m).
    pub fn tensile_line(&self) -> (Real, Real) {
        let peak = self.peak();
        let (d20, d80) = (
            self.first_reaching(0.2 * peak),
            self.first_reaching(0.8 * peak),
        );
        let k = (self.at(d80) - self.at(d20)) / (d80 - d20);
        (k, d20 - self.at(d20) / k)
    }
    /// The rig's 10 comparison displacements.
    pub fn points(&self) -> [Real; 10] {
        let peak = self.peak();
        let d10 = self.first_reaching(0.1 * peak);
        let mut p = [0.0; 10];
        for k in 0..5 {
            p[k] = d10 * (0.15 + 0.15 * k as Real);
            p[5 + k] = self.first_reaching(peak * (0.2 + 0.15 * k as Real));
        }
        p
    }
}

/// Runs the fine rig (the shipped ring, N = 36 hinged) through the host and returns its
/// force–displacement curve, cut at the peak (the break).
pub fn fine_curve(group: &str, speed: Real) -> Result<Curve> {
    let duration = if group == "single" { 20.0 } else { 8.0 };
    let src = format!(
        "[scenario]\nname = \"fine_{group}\"\ndescription = \"fine reference\"\n\
         [run]\nduration_s = {duration}\noutput_interval_s = 0.002\n\
         [model]\nkind = \"ring_tensile\"\ngroup = \"{group}\"\npull_speed_mps = {speed}\n"
    );
    let scenario = ringnet::scenario::parse_str(&src, "fine.toml")?;
    let cancel = AtomicBool::new(false);
    let (out, _) = ringnet::run::simulate(&scenario, &mut |_, _| {}, &cancel)?;
    let table = out
        .tables
        .iter()
        .find(|t| t.name == "force_displacement")
        .ok_or_else(|| anyhow!("no force_displacement table"))?;
    let mut c = Curve::default();
    for row in &table.rows {
        c.disp.push(row[0]);
        c.force.push(row[1]);
    }
    // The time series has a row for each of the curve's, in the same order.
    let series = out.tables.iter().find(|t| t.name == "timeseries");
    let col = series.and_then(|t| t.columns.iter().position(|n| n == "width_m"));
    if let (Some(t), Some(i)) = (series, col) {
        c.width = t.rows.iter().map(|r| r[i]).collect();
    }
    c.step_peak = out.summary["peak_force_n"].as_f64().unwrap_or(0.0);
    Ok(cut_at_peak(c))
}

/// A curve from a `force_displacement.csv` (header, then displacement and force).
pub fn read_curve(path: &str) -> Result<Curve> {
    let text = std::fs::read_to_string(path).map_err(|e| anyhow!("{path}: {e}"))?;
    let mut c = Curve::default();
    for line in text.lines().skip(1) {
        let mut cols = line.split(',').map(|v| v.trim().parse::<Real>());
        match (cols.next(), cols.next()) {
            (Some(Ok(d)), Some(Ok(f))) => {
                c.disp.push(d);
                c.force.push(f);
            }
            _ => return Err(anyhow!("{path}: not a displacement,force row: {line}")),
        }
    }
    // The run's time series and summary beside it, if there are.
    let series = std::path::Path::new(path).with_file_name("timeseries.csv");
    if let Ok(text) = std::fs::read_to_string(&series) {
        let mut lines = text.lines();
        let header = lines.next().unwrap_or("");
        if let Some(i) = header.split(',').position(|n| n.trim() == "width_m") {
            for line in lines {
                let v = line.split(',').nth(i).map(|v| v.trim().parse::<Real>());
                match v {
                    Some(Ok(w)) => c.width.push(w),
                    _ => return Err(anyhow!("{}: no width in row {line}", series.display())),
                }
            }
        }
    }
    let summary = std::path::Path::new(path).with_file_name("summary.json");
    if let Ok(text) = std::fs::read_to_string(&summary) {
        let v: serde_json::Value = serde_json::from_str(&text)?;
        c.step_peak = v["peak_force_n"].as_f64().unwrap_or(0.0);
    }
    Ok(cut_at_peak(c))
}

/// The curve up to its peak (the break).
pub fn cut_at_peak(mut c: Curve) -> Curve {
    let i_peak = c
        .force
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map(|(i, _)| i)
        .unwrap_or(0);
    c.disp.truncate(i_peak + 1);
    c.force.truncate(i_peak + 1);
    c.width.truncate(i_peak + 1);
    c
}

/// Writes the fine rigs' comparison points and break loads (the test data of
/// `tests/tests/link_ring_calibration.rs`) to `path`: `rig,point,displacement_m,force_n`,
/// points 1–10, then `peak` (the run's largest force over every step, no displacement).
pub fn write_points(path: &str, rigs: &[(&str, &Curve)]) -> Result<()> {
    let mut text = String::from(
        "# The fine rigs (the shipped ring, N = 36 hinged) at the 10 comparison points, and each\n\
         # rig's break load (its largest force over every step). Written by\n\
         # `cargo run --release -p ringnet-examples --example link_ring -- DIR FILE`.\n\
         rig,point,displacement_m,force_n\n",
    );
    for (name, c) in rigs {
        for (k, d) in c.points().iter().enumerate() {
            text += &format!("{name},{},{d:?},{:?}\n", k + 1, c.at(*d));
        }
        text += &format!("{name},peak,,{:?}\n", c.step_peak);
    }
    let tmp = format!("{path}.tmp");
    std::fs::write(&tmp, text).map_err(|e| anyhow!("{tmp}: {e}"))?;
    std::fs::rename(&tmp, path).map_err(|e| anyhow!("{path}: {e}"))?;
    Ok(())
}
