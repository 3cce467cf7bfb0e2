//! The shape coupling's calibration ([`ringnet_core::model::link_shape`]): its path from the
//! fine single ring's width, its two stiffnesses and its cap by a grid search on the three
//! fine rigs (in effect on the 2 × 2 group: the others' sides are free).

use crate::curve::Curve;
use crate::law::LinkLaw;
use crate::rig::link_curve;
use crate::ring_loop::Tension;
use crate::RIGS;
use anyhow::{anyhow, Result};
use ringnet_core::model::link_shape::LinkShape;
use ringnet_core::model::tensile::link;
use ringnet_core::model::RingParams;
use ringnet_core::ring_shape::MAX_SHAPE_KNOTS;
use ringnet_core::Real;

/// The path from the fine single ring's width against its pull: the stroke `Δa` (the pull
/// past the rig's slack) and the change of width `Δw` scaled by `σ` = the link ring's width
/// over the fine ring's loss of width to straight (the curve's end), so that a straight ring
/// has no width in either tier: `u = Δa − σ·Δw`, `S = Δa + σ·Δw`, sampled at 12 strokes
/// evenly to the end.
pub fn path(ring: &RingParams, single: &Curve) -> Result<[(Real, Real); MAX_SHAPE_KNOTS]> {
    if single.width.len() != single.disp.len() || single.width.is_empty() {
        return Err(anyhow!(
            "the fine single ring's curve has no width (width_m) rows"
        ));
    }
    let slack = link::slack(ring, 1);
    let (w0, w_end) = (single.width[0], single.width[single.width.len() - 1]);
    let sigma = link::link_width(ring) / (w0 - w_end);
    let rows: Vec<(Real, Real)> = single
        .disp
        .iter()
        .zip(&single.width)
        .filter(|(d, _)| **d >= slack)
        .map(|(d, w)| (d - slack, sigma * (w - w0)))
        .collect();
    let end = rows.last().map(|r| r.0).unwrap_or(0.0);
    let mut knots = [(0.0, 0.0); MAX_SHAPE_KNOTS];
    for (k, knot) in knots.iter_mut().enumerate() {
        let stroke = end * (k + 1) as Real / MAX_SHAPE_KNOTS as Real;
        let i = rows.partition_point(|r| r.0 < stroke).min(rows.len() - 1);
        let (da, dw) = rows[i];
        *knot = (da - dw, da + dw);
    }
    Ok(knots)
}

/// The worst error of each link rig (wire as a loop, with `shape`) against the fine one
/// (`fine`, in [`crate::RIGS`] order), as a fraction: over its 10 points (the break loads are
/// compared, and asserted, on their own).
fn worst(ring: &RingParams, law: &LinkLaw, shape: &LinkShape, fine: &[Curve]) -> Result<[Real; 3]> {
    let mut worst = [0.0; 3];
    for ((&(_, rows, cols, speed), f), w) in RIGS.iter().zip(fine).zip(&mut worst) {
        let run = link_curve(
            ring,
            law,
            Tension::Loop,
            (rows, cols, speed),
            f,
            Some(shape),
        )?;
        let err = |d: Real| (run.curve.at(d) / f.at(d) - 1.0).abs();
        *w = f.points().iter().map(|&d| err(d)).fold(0.0, Real::max);
    }
    Ok(worst)
}

/// The stiffnesses and cap of the smallest worst error of the three rigs over a grid (coupling
/// 300–3000 N/m, centring 3e3–3e4 N/m, cap 1.5–6 kN), with `path`: the single ring and the chain
/// hardly feel the coupling, so the grid is chosen by the 2 × 2 group, but a setting that upsets
/// them is not taken.
pub fn calibrate(
    ring: &RingParams,
    law: &LinkLaw,
    path: [(Real, Real); MAX_SHAPE_KNOTS],
    fine: &[Curve],
) -> Result<(LinkShape, Real)> {
    let mut best: Option<(LinkShape, Real)> = None;
    for stiffness in [3e2, 1e3, 3e3] {
        for centring in [3e3, 1e4, 3e4] {
            for cap in [1.5e3, 3e3, 6e3] {
                let shape = LinkShape {
                    path,
                    stiffness,
                    centring,
                    cap,
                };
                let each = worst(ring, law, &shape, fine)?;
                let worst = each.iter().copied().fold(0.0, Real::max);
                println!(
                    "  grid {stiffness:.0e} N/m, {centring:.0e} N/m, {:.1} kN: worst {:.1} % \
                     (single {:.1}, chain {:.1}, 2 × 2 {:.1})",
                    cap / 1e3,
                    100.0 * worst,
                    100.0 * each[0],
                    100.0 * each[1],
                    100.0 * each[2]
                );
                if best.as_ref().is_none_or(|b| worst < b.1) {
                    best = Some((shape, worst));
                }
            }
        }
    }
    best.ok_or_else(|| anyhow!("empty grid"))
}
