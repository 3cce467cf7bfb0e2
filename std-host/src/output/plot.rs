//! [`PlotSpec`] → PNG line plots with plotters, built without fontconfig/freetype: the text
//! is drawn with an embedded DejaVu Sans (see `assets/DejaVuSans-LICENSE.txt`). A plot is
//! drawn to a temporary file and renamed only on success (the bitmap backend writes its file
//! even when drawing fails).

use super::atomic;
use crate::record::{PlotSpec, Table};
use anyhow::anyhow;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Plot size in pixels.
pub const SIZE: (u32, u32) = (1024, 640);

pub(super) fn ensure_font() {
    REGISTER.call_once(|| {
        // The embedded font is a valid TTF; if it were not, text would be missing and
        // drawing would report the error.
        let _ = register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// The finite (x, y) points of one curve, or an error naming what is missing.
fn curve_points(
    tables: &[Table],
    table: &str,
    x: &str,
    y: &str,
) -> anyhow::Result<Vec<(f64, f64)>> {
    let t = tables
        .iter()
        .find(|t| t.name == table)
        .ok_or_else(|| anyhow!("no table named {table:?}"))?;
    let xi = t
        .column(x)
        .ok_or_else(|| anyhow!("table {table:?} has no column {x:?}"))?;
    let yi = t
        .column(y)
        .ok_or_else(|| anyhow!("table {table:?} has no column {y:?}"))?;
    Ok(t.rows
        .iter()
        .filter_map(|r| Some((*r.get(xi)?, *r.get(yi)?)))
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .collect())
}

pub(super) fn padded_range(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) || lo > hi {
        return (0.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * hi.abs().max(lo.abs()).max(1e-300) {
        let d = if lo == 0.0 { 0.5 } else { lo.abs() * 0.05 };
        return (lo - d, hi + d);
    }
    let pad = (hi - lo) * 0.03;
    (lo - pad, hi + pad)
}

/// A tick label: the value to 6 significant digits in its shortest form (`20000`, not
/// `20000.0`; `0.3`, not `0.30000000000000004`).
pub(super) fn tick(v: f64) -> String {
    let v: f64 = format!("{v:.5e}").parse().unwrap_or(v);
    if v == 0.0 {
        "0".into()
    } else {
        format!("{v}")
    }
}

/// The factor and axis title a force axis (N, or N/m) is drawn with: kN (kN/m) where the
/// values reach 10 k.
fn force_axis(label: &str, lo: f64, hi: f64) -> (f64, String) {
    let large = lo.abs().max(hi.abs()) >= 1e4;
    match (label.strip_suffix("(N)"), label.strip_suffix("(N/m)")) {
        (Some(head), _) if large => (1e-3, format!("{head}(kN)")),
        (_, Some(head)) if large => (1e-3, format!("{head}(kN/m)")),
        _ => (1.0, label.to_string()),
    }
}

/// Draws `spec` from `tables` into the PNG file `path`.
pub fn write_plot(path: &Path, spec: &PlotSpec, tables: &[Table]) -> anyhow::Result<()> {
    ensure_font();
    let mut curves = Vec::with_capacity(spec.curves.len());
    // Each curve's band as a closed outline: along the lower column, back along the upper.
    let mut bands: Vec<Vec<(f64, f64)>> = Vec::with_capacity(spec.curves.len());
    for c in &spec.curves {
        let named = |e: anyhow::Error| anyhow!("plot {}: curve {:?}: {e}", spec.file, c.label);
        let pts = curve_points(tables, &c.table, &c.x, &c.y).map_err(named)?;
        let mut outline = Vec::new();
        if let Some((lo, hi)) = &c.band {
            outline = curve_points(tables, &c.table, &c.x, lo).map_err(named)?;
            let mut upper = curve_points(tables, &c.table, &c.x, hi).map_err(named)?;
            upper.reverse();
            outline.extend(upper);
        }
        curves.push((c.label.clone(), pts));
        bands.push(outline);
    }
    let all = curves
        .iter()
        .flat_map(|(_, p)| p.iter())
        .chain(bands.iter().flatten());
    let (mut x0, mut x1, mut y0, mut y1) =
        (f64::INFINITY, -f64::INFINITY, f64::INFINITY, -f64::INFINITY);
    for &(x, y) in all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let (x0, x1) = padded_range(x0, x1);
    let (y0, y1) = padded_range(y0, y1);

    atomic::write_via_temp(path, |tmp| {
        let e = |what: &str, err: String| anyhow!("plot {}: {what}: {err}", spec.file);
        let root = BitMapBackend::new(tmp, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e("fill", x.to_string()))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&spec.title, ("sans-serif", 24))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|x| e("axes", x.to_string()))?;
        let (y_scale, y_label) = force_axis(&spec.y_label, y0, y1);
        let x_ticks = |v: &f64| tick(*v);
        let y_ticks = |v: &f64| tick(*v * y_scale);
        chart
            .configure_mesh()
            .x_desc(spec.x_label.as_str())
            .y_desc(y_label.as_str())
            .x_label_formatter(&x_ticks)
            .y_label_formatter(&y_ticks)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|x| e("mesh", x.to_string()))?;
        for (i, outline) in bands.iter().enumerate() {
            if outline.len() > 2 {
                let color = Palette99::pick(i).mix(0.2);
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        outline.clone(),
                        color.filled(),
                    )))
                    .map_err(|x| e("band", x.to_string()))?;
            }
        }
        for (i, (label, pts)) in curves.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
                .map_err(|x| e("curve", x.to_string()))?
                .label(label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        if curves.len() > 1 || curves.iter().any(|(l, _)| !l.is_empty()) {
            chart
                .configure_series_labels()
                .label_font(("sans-serif", 14))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(|x| e("legend", x.to_string()))?;
        }
        root.present().map_err(|x| e("write", x.to_string()))?;
        Ok(())
    })
}

#[cfg(test)]
mod tick_tests {
    use super::*;

    #[test]
    fn ticks_are_short_and_large_forces_are_drawn_in_kn() {
        assert_eq!(tick(20000.0), "20000");
        assert_eq!(tick(0.1 + 0.2), "0.3");
        assert_eq!(tick(-0.0), "0");
        assert_eq!(tick(2.5e-4), "0.00025");
        assert_eq!(
            force_axis("force (N)", 0.0, 25e3),
            (1e-3, "force (kN)".into())
        );
        assert_eq!(
            force_axis("force (N)", 0.0, 900.0),
            (1.0, "force (N)".into())
        );
        assert_eq!(
            force_axis("F/D (N/m)", 0.0, 2e5),
            (1e-3, "F/D (kN/m)".into())
        );
        assert_eq!(
            force_axis("energy (J)", 0.0, 2e4),
            (1.0, "energy (J)".into())
        );
    }
}
