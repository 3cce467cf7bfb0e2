//! The sweep's tables and plots: `sweep.csv` (one row per run, or with replicates one per
//! point with the median, minimum and maximum of each figure), `runs.csv` and the plots of
//! the main figures against each swept key (with replicates, the median and its band).

use super::replicates::median;
use super::{value_text, RunResult, RunStatus, SweepPlan};
use crate::output::{self, csv::fmt_f64};
use crate::record::{Curve, PlotSpec, Table};
use serde_json::{Map, Value as Json};
use std::path::{Path, PathBuf};
use toml::Value;

/// The numeric figures of a summary as (column, value): top-level numbers by their
/// `summary.json` names, and lists of objects with an `id` (such as `transducers`) flattened
/// as `<singular>_<id>_<field>`. The wall-clock times ([`WALL_CLOCK_KEYS`]) are left out: they
/// differ from run to run, and a sweep's tables are the same bits wherever it runs.
pub fn summary_figures(summary: &Map<String, Json>) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for (k, v) in summary {
        match v {
            Json::Number(n) if !WALL_CLOCK_KEYS.contains(&k.as_str()) => {
                if let Some(x) = n.as_f64() {
                    out.push((k.clone(), x));
                }
            }
            Json::Array(items) => {
                let singular = k.strip_suffix('s').unwrap_or(k);
                for item in items {
                    let Json::Object(o) = item else { continue };
                    let Some(id) = o.get("id") else { continue };
                    let id = match id {
                        Json::String(s) => s.clone(),
                        other => other.to_string(),
                    };
                    for (f, fv) in o {
                        if f == "id" {
                            continue;
                        }
                        if let Some(x) = fv.as_f64() {
                            out.push((format!("{singular}_{id}_{f}"), x));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    out
}

/// Summary keys that are wall-clock times, not results.
pub const WALL_CLOCK_KEYS: &[&str] = &[
    "wall_s",
    "compute_s",
    "settle_wall_s",
    "impact_wall_s",
    "impact_realtime_factor",
    "packing_wall_s",
    "flow_wall_s",
    "particle_steps_per_s",
];

/// One row per run as text cells: `run`, `dir`, (with replicates `point`, `replicate` and
/// the perturbed key's offset), the swept keys, `status`, `digest`, then the summary figures (columns
/// in first-seen order over the runs in index order).
pub fn sweep_table(plan: &SweepPlan, results: &[RunResult]) -> (Vec<String>, Vec<Vec<String>>) {
    let figures: Vec<Vec<(String, f64)>> = results
        .iter()
        .map(|r| r.summary.as_ref().map(summary_figures).unwrap_or_default())
        .collect();
    let mut columns: Vec<String> = Vec::new();
    for f in &figures {
        for (c, _) in f {
            if !columns.contains(c) {
                columns.push(c.clone());
            }
        }
    }
    let mut header = vec!["run".to_string(), "dir".to_string()];
    if let Some(reps) = &plan.replicates {
        header.extend([
            "point".into(),
            "replicate".into(),
            format!("{}_offset", reps.key),
        ]);
    }
    header.extend(plan.parameters.iter().map(|p| p.key.clone()));
    header.extend(["status".into(), "digest".into()]);
    header.extend(columns.iter().cloned());
    let mut rows = Vec::new();
    for ((pr, r), f) in plan.runs.iter().zip(results).zip(&figures) {
        let mut row = vec![pr.index.to_string(), pr.dir_name.clone()];
        if plan.replicates.is_some() {
            row.extend([
                pr.point.to_string(),
                pr.replicate.to_string(),
                fmt_f64(pr.offset),
            ]);
        }
        row.extend(pr.assignments.iter().map(|(_, v)| value_text(v)));
        row.push(r.status.text());
        row.push(
            r.summary
                .as_ref()
                .and_then(|s| s.get("digest"))
                .and_then(Json::as_str)
                .unwrap_or_default()
                .to_string(),
        );
        for c in &columns {
            row.push(
                f.iter()
                    .find(|(n, _)| n == c)
                    .map(|(_, x)| fmt_f64(*x))
                    .unwrap_or_default(),
            );
        }
        rows.push(row);
    }
    (header, rows)
}

/// Summary figures plotted against each swept numeric parameter (those that the summaries
/// have): the rockfall barrier's, then the wire-mesh punch test's (its F/D against D/L, one
/// curve per post case, is the punch study's plot).
pub const PLOTTED: &[&str] = &[
    "peak_impact_force_n",
    "peak_transducer_force_n",
    "max_elongation_m",
    "final_force_over_diameter_n_per_m",
    "initial_stiffness_n_per_m",
];

/// The y axis's title of a sweep plot of `figure`: a title with its unit for the figures that
/// have one here (a force axis in N or N/m is drawn in kN or kN/m from 10 k on), else the
/// figure's name.
fn axis_title(figure: &str) -> String {
    match figure {
        "final_force_over_diameter_n_per_m" => {
            "final force over platter diameter, F/D (N/m)".into()
        }
        "initial_stiffness_n_per_m" => "initial stiffness, X < 0.1 m (N/m)".into(),
        _ => figure.to_string(),
    }
}
/// Most curves in one sweep plot (one per combination of the other parameters).
pub const MAX_CURVES: usize = 20;

/// One point of a sweep: its swept values and, per figure, the values of its copies that ran
/// to their end.
struct Point {
    point: usize,
    assignments: Vec<(String, Value)>,
    copies: usize,
    complete: usize,
    figures: Vec<(String, Vec<f64>)>,
}

fn points(plan: &SweepPlan, results: &[RunResult]) -> Vec<Point> {
    let mut out: Vec<Point> = Vec::new();
    for (pr, r) in plan.runs.iter().zip(results) {
        if out.last().is_none_or(|p| p.point != pr.point) {
            out.push(Point {
                point: pr.point,
                assignments: pr.assignments.clone(),
                copies: 0,
                complete: 0,
                figures: Vec::new(),
            });
        }
        let p = out.last_mut().expect("pushed above");
        p.copies += 1;
        let (RunStatus::Complete, Some(summary)) = (&r.status, &r.summary) else {
            continue;
        };
        p.complete += 1;
        for (c, x) in summary_figures(summary) {
            match p.figures.iter_mut().find(|(n, _)| *n == c) {
                Some((_, v)) => v.push(x),
                None => p.figures.push((c, vec![x])),
            }
        }
    }
    out
}

/// Median, minimum and maximum of `v`.
fn band(v: &[f64]) -> Option<(f64, f64, f64)> {
    let lo = v.iter().copied().reduce(f64::min)?;
    let hi = v.iter().copied().reduce(f64::max)?;
    Some((median(v)?, lo, hi))
}

/// `sweep.csv` with replicates, one row per point: `point`, the swept keys, `copies`,
/// `complete` (how many copies ran to their end), then for every figure its median, minimum
/// and maximum over the complete copies, as `<figure>_median`, `_min`, `_max`.
pub fn point_table(plan: &SweepPlan, results: &[RunResult]) -> (Vec<String>, Vec<Vec<String>>) {
    let points = points(plan, results);
    let mut columns: Vec<String> = Vec::new();
    for p in &points {
        for (c, _) in &p.figures {
            if !columns.contains(c) {
                columns.push(c.clone());
            }
        }
    }
    let mut header = vec!["point".to_string()];
    header.extend(plan.parameters.iter().map(|p| p.key.clone()));
    header.extend(["copies".to_string(), "complete".to_string()]);
    for c in &columns {
        header.extend([
            format!("{c}_median"),
            format!("{c}_min"),
            format!("{c}_max"),
        ]);
    }
    let rows = points
        .iter()
        .map(|p| {
            let mut row = vec![p.point.to_string()];
            row.extend(p.assignments.iter().map(|(_, v)| value_text(v)));
            row.extend([p.copies.to_string(), p.complete.to_string()]);
            for c in &columns {
                let b = p
                    .figures
                    .iter()
                    .find(|(n, _)| n == c)
                    .and_then(|(_, v)| band(v));
                match b {
                    Some((m, lo, hi)) => row.extend([fmt_f64(m), fmt_f64(lo), fmt_f64(hi)]),
                    None => row.extend([String::new(), String::new(), String::new()]),
                }
            }
            row
        })
        .collect();
    (header, rows)
}

/// The plots: each of [`PLOTTED`] against each numeric swept key, one curve per combination
/// of the other factors' keys; with replicates the curve is the median and a shaded band spans the
/// copies' minimum to maximum.
pub(super) fn write_sweep_plots(
    dir: &Path,
    plan: &SweepPlan,
    results: &[RunResult],
) -> Vec<PathBuf> {
    let points = points(plan, results);
    let banded = plan.replicates.is_some();
    let mut files = Vec::new();
    for (pi, p) in plan.parameters.iter().enumerate() {
        if !p
            .values
            .iter()
            .all(|v| v.as_float().is_some() || v.as_integer().is_some())
        {
            continue;
        }
        for y in PLOTTED {
            let (y_min, y_max) = (format!("{y}_min"), format!("{y}_max"));
            // One table per combination of the other parameters.
            let mut tables: Vec<Table> = Vec::new();
            for pt in &points {
                let Some((m, lo, hi)) = pt
                    .figures
                    .iter()
                    .find(|(n, _)| n == y)
                    .and_then(|(_, v)| band(v))
                else {
                    continue;
                };
                let x = match &pt.assignments[pi].1 {
                    Value::Float(f) => *f,
                    Value::Integer(i) => *i as f64,
                    _ => continue,
                };
                // Keys of the same factor (a zip, the design) change with this one.
                let group: Vec<String> = pt
                    .assignments
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| plan.parameters[*i].factor != p.factor)
                    .map(|(_, (k, v))| format!("{k}={}", value_text(v)))
                    .collect();
                let name = group.join(", ");
                match tables.iter_mut().find(|t| t.name == name) {
                    Some(t) => t.push(vec![x, m, lo, hi]),
                    None => {
                        let mut t = Table::new(&name, &[&p.key, y, &y_min, &y_max]);
                        t.push(vec![x, m, lo, hi]);
                        tables.push(t);
                    }
                }
            }
            if tables.is_empty() {
                continue;
            }
            if tables.len() > MAX_CURVES {
                log::warn!(
                    "sweep plot of {y} against {}: only the first {MAX_CURVES} of {} curves drawn",
                    p.key,
                    tables.len()
                );
                tables.truncate(MAX_CURVES);
            }
            for t in &mut tables {
                t.rows.sort_by(|a, b| a[0].total_cmp(&b[0]));
            }
            let spec = PlotSpec {
                file: format!("sweep_{y}_vs_{}.png", p.key),
                title: if banded {
                    format!("{y} against {} (median, band: min to max)", p.key)
                } else {
                    format!("{y} against {}", p.key)
                },
                x_label: p.key.clone(),
                y_label: axis_title(y),
                curves: tables
                    .iter()
                    .map(|t| Curve {
                        table: t.name.clone(),
                        x: p.key.clone(),
                        y: y.to_string(),
                        label: t.name.clone(),
                        band: banded.then(|| (y_min.clone(), y_max.clone())),
                    })
                    .collect(),
            };
            let path = dir.join(&spec.file);
            match output::plot::write_plot(&path, &spec, &tables) {
                Ok(()) => files.push(path),
                Err(e) => log::warn!("{e:#}"),
            }
        }
    }
    files
}
