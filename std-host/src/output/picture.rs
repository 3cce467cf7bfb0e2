//! [`SegmentPicture`] → PNG: line segments coloured by their value on a colour scale from 0
//! (light grey) through blue and orange to dark red at the largest value, drawn in order of
//! increasing value (the largest on top), equal scales on both axes, circles as black
//! outlines and a colour bar at the right. Values below 0 are drawn as 0. Written atomically
//! like the plots ([`super::plot`]).

use super::atomic;
use super::plot::{ensure_font, padded_range, tick};
use crate::record::SegmentPicture;
use anyhow::anyhow;
use plotters::prelude::*;
use std::path::Path;

/// Picture size in pixels.
pub const SIZE: (u32, u32) = (1000, 900);
/// Width of the colour bar's strip, pixels.
const BAR_STRIP: u32 = 170;
/// The colour scale's stops, from 0 to 1.
const STOPS: [(f64, [f64; 3]); 4] = [
    (0.0, [225.0, 225.0, 225.0]),
    (0.35, [40.0, 90.0, 220.0]),
    (0.7, [245.0, 150.0, 20.0]),
    (1.0, [150.0, 0.0, 0.0]),
];

/// The colour of `t` in [0, 1] (clamped).
pub fn colour(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let i = STOPS
        .iter()
        .position(|s| s.0 >= t)
        .unwrap_or(STOPS.len() - 1)
        .max(1);
    let ((t0, c0), (t1, c1)) = (STOPS[i - 1], STOPS[i]);
    let f = (t - t0) / (t1 - t0);
    let c = |k: usize| (c0[k] + f * (c1[k] - c0[k])).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

/// The picture's ranges: the segments' and circles' extent, padded, widened so that a metre
/// has as many pixels across as up in a plotting area of `(w, h)` pixels.
fn ranges(pic: &SegmentPicture, sign: f64, (w, h): (u32, u32)) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) =
        (f64::INFINITY, -f64::INFINITY, f64::INFINITY, -f64::INFINITY);
    let mut add = |x: f64, y: f64, r: f64| {
        if x.is_finite() && y.is_finite() {
            (x0, x1) = (x0.min(sign * x - r), x1.max(sign * x + r));
            (y0, y1) = (y0.min(y - r), y1.max(y + r));
        }
    };
    for s in &pic.segments {
        add(s.a.0, s.a.1, 0.0);
        add(s.b.0, s.b.1, 0.0);
    }
    for &(x, y, r) in &pic.circles {
        add(x, y, r.abs());
    }
    let ((x0, x1), (y0, y1)) = (padded_range(x0, x1), padded_range(y0, y1));
    let per_px = ((x1 - x0) / w.max(1) as f64).max((y1 - y0) / h.max(1) as f64);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (hx, hy) = (0.5 * per_px * w as f64, 0.5 * per_px * h as f64);
    ((cx - hx, cx + hx), (cy - hy, cy + hy))
}

/// Draws `pic` into the PNG file `path`.
pub fn write_picture(path: &Path, pic: &SegmentPicture) -> anyhow::Result<()> {
    ensure_font();
    let sign = if pic.x_leftwards { -1.0 } else { 1.0 };
    let top = pic
        .segments
        .iter()
        .map(|s| s.value)
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let mut order: Vec<usize> = (0..pic.segments.len()).collect();
    order.sort_by(|&a, &b| pic.segments[a].value.total_cmp(&pic.segments[b].value));
    atomic::write_via_temp(path, |tmp| {
        let e = |what: &str, err: String| anyhow!("picture {}: {what}: {err}", pic.file);
        let root = BitMapBackend::new(tmp, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e("fill", x.to_string()))?;
        let titled = root
            .titled(&pic.title, ("sans-serif", 24))
            .map_err(|x| e("title", x.to_string()))?;
        let (left, right) = titled.split_horizontally(SIZE.0 - BAR_STRIP);
        let frame = |area| {
            let mut b = ChartBuilder::on(area);
            b.margin(16).x_label_area_size(48).y_label_area_size(64);
            b
        };
        // Built once to learn the plotting area's size (building draws nothing).
        let probe = frame(&left)
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)
            .map_err(|x| e("axes", x.to_string()))?;
        let (xr, yr) = ranges(pic, sign, probe.plotting_area().dim_in_pixel());
        let mut chart = frame(&left)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(|x| e("axes", x.to_string()))?;
        let x_ticks = |v: &f64| tick(sign * *v);
        let y_ticks = |v: &f64| tick(*v);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(pic.x_label.as_str())
            .y_desc(pic.y_label.as_str())
            .x_label_formatter(&x_ticks)
            .y_label_formatter(&y_ticks)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|x| e("mesh", x.to_string()))?;
        let scale = if top > 0.0 { 1.0 / top } else { 0.0 };
        chart
            .draw_series(order.iter().map(|&i| {
                let s = &pic.segments[i];
                let pts = vec![(sign * s.a.0, s.a.1), (sign * s.b.0, s.b.1)];
                PathElement::new(pts, colour(s.value * scale).stroke_width(2))
            }))
            .map_err(|x| e("segments", x.to_string()))?;
        chart
            .draw_series(pic.circles.iter().map(|&(x, y, r)| {
                let pts = (0..=96)
                    .map(|k| {
                        let a = k as f64 / 96.0 * std::f64::consts::TAU;
                        (sign * x + r * a.cos(), y + r * a.sin())
                    })
                    .collect::<Vec<_>>();
                PathElement::new(pts, BLACK.stroke_width(2))
            }))
            .map_err(|x| e("circles", x.to_string()))?;
        colour_bar(&right, pic, top).map_err(|x| e("colour bar", x.to_string()))?;
        root.present().map_err(|x| e("write", x.to_string()))?;
        Ok(())
    })
}

/// The colour bar from 0 to `top` (in the picture's unit) in `area`.
fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    pic: &SegmentPicture,
    top: f64,
) -> anyhow::Result<()> {
    let e = |x: String| anyhow!(x);
    let hi = if top > 0.0 {
        top * pic.value_scale
    } else {
        1.0
    };
    let mut bar = ChartBuilder::on(area)
        .margin_top(16)
        .margin_bottom(16 + 48)
        .margin_right(40)
        .y_label_area_size(90)
        .build_cartesian_2d(0.0..1.0, 0.0..hi)
        .map_err(|x| e(x.to_string()))?;
    const LEVELS: usize = 200;
    bar.draw_series((0..LEVELS).map(|k| {
        let (a, b) = (k as f64 / LEVELS as f64, (k + 1) as f64 / LEVELS as f64);
        Rectangle::new(
            [(0.0, a * hi), (1.0, b * hi)],
            colour(0.5 * (a + b)).filled(),
        )
    }))
    .map_err(|x| e(x.to_string()))?;
    // The labels after the bar, padded: the last character of a label reached under it.
    let y_ticks = |v: &f64| format!("{}  ", tick(*v));
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(pic.value_label.as_str())
        .y_label_formatter(&y_ticks)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|x| e(x.to_string()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_colour_scale_runs_from_grey_to_dark_red() {
        assert_eq!(colour(0.0), RGBColor(225, 225, 225));
        assert_eq!(colour(1.0), RGBColor(150, 0, 0));
        assert_eq!(colour(2.0), colour(1.0));
        assert_eq!(colour(-1.0), colour(0.0));
        assert_eq!(colour(f64::NAN), colour(0.0));
        assert_eq!(colour(0.35), RGBColor(40, 90, 220));
    }
}
