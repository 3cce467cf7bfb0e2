//! The link ring's law and its calibration on the fine single ring and chain of three.

use crate::curve::Curve;
use crate::rig::link_curve;
use crate::ring_loop::Tension;
use crate::RIGS;
use anyhow::Result;
use ringnet_core::model::tensile::link;
use ringnet_core::model::RingParams;
use ringnet_core::Real;

/// Loading bar radius of the rig, m, and its clearance from the wire at the start.
pub const BAR_RADIUS_M: Real = 0.01;
/// Pieces of the piecewise-linear law: over the bending domain (up to 10 % of the fine
/// single ring's peak, on the diameters) and over the tensile domain (10–80 %, on the
/// quarter chords or the loop, knots evenly spaced in force).
pub use ringnet_core::model::link_ring::{BEND_PIECES, TENSILE_PIECES};
pub use ringnet_core::model::tensile::link::BAR_GAP_M;
/// The search range of the link stretch, and its golden-section iterations (the bracket
/// shrinks to 0.618^n of the range).
const STRETCH_MAX: Real = 1.0;
const STRETCH_ITERATIONS: usize = 14;

/// The link ring's law and its pieces: the core's (`ring.model = "link"` uses
/// [`ringnet_core::model::link_ring::CALIBRATED`], which this study prints).
pub use ringnet_core::model::link_ring::{LawPiece as Piece, LinkRingLaw as LinkLaw};

/// The convex piecewise-linear interpolant of `curve` through the displacements `at`, as
/// pieces (engaging at `reference − d`), after the force `base` the earlier
/// pieces carry; each capped at its share `cap_total·slope/Σslope`, or, if `cap_total` is
/// 0, at its force at the last knot.
pub fn pieces<const N: usize>(
    curve: &Curve,
    at: &[Real],
    reference: Real,
    base: Real,
    cap_total: Real,
) -> [Piece; N] {
    let mut out: Vec<Piece> = Vec::new();
    let mut last_slope = 0.0;
    let end = *at.last().unwrap_or(&0.0);
    for w in at.windows(2) {
        let fa = (curve.at(w[0]) - base).max(0.0);
        let fb = (curve.at(w[1]) - base).max(0.0);
        let slope = ((fb - fa) / (w[1] - w[0])).max(last_slope);
        let added = slope - last_slope;
        if added > 0.0 {
            out.push(Piece {
                engage: reference - w[0],
                slope: added,
                cap: added * (end - w[0]),
            });
        }
        last_slope = slope;
    }
    if cap_total > 0.0 {
        let total: Real = out.iter().map(|p| p.slope).sum();
        for p in &mut out {
            p.cap = cap_total * p.slope / total;
        }
    }
    // The core's law holds N pieces, unused ones of slope 0 (at most N knot intervals give
    // at most N pieces).
    let mut table = [Piece::NONE; N];
    table[..out.len()].copy_from_slice(&out);
    table
}

/// Where the rig's bars sit from the ring centre at the start (fine rig: `gap` clear).
pub fn bar_offset(ring: &RingParams, gap: Real) -> Real {
    link::bar_offset(ring, BAR_RADIUS_M) - gap
}

/// The bar-to-bar length a taut link group of `rows` starts at (bars touching), and the
/// fine group's slack on it ([`link::slack`]).
pub fn rig_geometry(ring: &RingParams, rows: i32) -> (Real, Real) {
    let start = 2.0 * bar_offset(ring, 0.0) + (rows - 1) as Real * link::taut_pitch(ring);
    (start, link::slack(ring, rows as u32))
}

/// Calibrates the link law: the bending law, chord stiffness and straight length on the
/// fine single ring, the wrap loss at a link on the fine chain of three.
pub fn calibrate(ring: &RingParams, single: &Curve, chain3: &Curve) -> Result<LinkLaw> {
    let (_, onset) = single.tensile_line();
    let start = 2.0 * bar_offset(ring, BAR_GAP_M);
    let straight_rig = start + onset;
    let peak = single.peak();
    // Bending: even knots from the start (the 1 mm bar gaps taken up: the link rig starts
    // touching) to 10 % of the peak; tension: knots at even steps of force to 80 %.
    let (d0, d10) = (2.0 * BAR_GAP_M, single.first_reaching(0.1 * peak));
    let bend_at: Vec<Real> = (0..=BEND_PIECES)
        .map(|k| d0 + (d10 - d0) * k as Real / BEND_PIECES as Real)
        .collect();
    let tension_at: Vec<Real> = (0..=TENSILE_PIECES)
        .map(|k| single.first_reaching(peak * (0.1 + 0.7 * k as Real / TENSILE_PIECES as Real)))
        .collect();
    let reference = straight_rig - start;
    let bend = pieces(single, &bend_at, reference, 0.0, 0.0);
    // A ring pulled straight carries twice a chord's force and the diameter's: the chords'
    // caps leave it at the fine ring's break load, 2·F_b.
    let bend_cap: Real = bend.iter().map(|p| p.cap).sum();
    let chord_cap = ring.break_force() - 0.5 * bend_cap;
    let tension = pieces(single, &tension_at, reference, single.at(d10), chord_cap);
    // The chain straightens at its tensile onset: three rings' free half perimeters less
    // two bar wraps and four link wraps (each link shortens both its rings).
    let bar_loss = LinkLaw::rod_loss(ring, BAR_RADIUS_M);
    let free_half = straight_rig + 2.0 * bar_loss;
    let (link_start, slack) = rig_geometry(ring, 3);
    let (_, chain_onset) = chain3.tensile_line();
    let link_loss = (3.0 * free_half - 2.0 * bar_loss - (link_start + chain_onset - slack)) / 4.0;
    let mut law = LinkLaw {
        straight_rig,
        bend,
        tension,
        bar_loss,
        link_loss,
        link_stretch: 0.0,
    };
    // The stretch: golden-section search on the chain's five bending points (the sum of
    // squared log force ratios), pulled with the loop. With quarter chords instead, the side
    // nodes float in the bending domain and now and then snap a chord taut: single-row force
    // spikes that made the search, and so the law, depend on the time step.
    let (_, _, _, speed) = RIGS[1];
    let points = chain3.points();
    let mut misfit = |stretch: Real| -> Result<Real> {
        law.link_stretch = stretch;
        let link = link_curve(ring, &law, Tension::Loop, (3, 1, speed), chain3, None)?.curve;
        Ok(points[..5]
            .iter()
            .map(|&d| ((link.at(d).max(1.0)) / chain3.at(d)).ln().powi(2))
            .sum())
    };
    let (mut lo, mut hi) = (0.0, STRETCH_MAX);
    let g = 0.5 * (5.0_f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut f1, mut f2) = (misfit(x1)?, misfit(x2)?);
    for _ in 0..STRETCH_ITERATIONS {
        if f1 < f2 {
            (hi, x2, f2) = (x2, x1, f1);
            x1 = hi - g * (hi - lo);
            f1 = misfit(x1)?;
        } else {
            (lo, x1, f1) = (x1, x2, f2);
            x2 = lo + g * (hi - lo);
            f2 = misfit(x2)?;
        }
    }
    law.link_stretch = 0.5 * (lo + hi);
    Ok(law)
}
