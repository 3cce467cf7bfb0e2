//! The ring as one sliding wire loop through its link nodes: the calibrated tensile pieces
//! as the tabulated law of a core [`ringnet_core::ring_loop::RingLoop`].

use crate::law::LinkLaw;
use anyhow::Result;
use ringnet_core::ring_loop::LoopLaw;
use ringnet_core::{Params, Real, World};

/// How a link ring carries its tensile domain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tension {
    /// Four quarter chords, each between two fixed link points of the wire.
    Chords,
    /// One wire loop through the four link nodes that slides freely through them (a
    /// frictionless pulley at each): one tension round the ring, whatever the split of its
    /// length between the link points.
    Loop,
}

/// A ring's wire as a loop through its link nodes (E, N, W, S): pieces of (rest perimeter,
/// m; stiffness on the perimeter, N/m; cap on the tension, N), summed by [`core_law`].
pub struct LoopPieces {
    pub nodes: Vec<u32>,
    pub pieces: Vec<(Real, Real, Real)>,
}

/// The loop of one ring: straight, its perimeter is twice the straight length across it,
/// less twice each link point's wrap; a ring pulled straight is two strands, so the ring's
/// slope is four times the perimeter's and its force twice the tension.
pub fn ring_loop(law: &LinkLaw, round: &[(u32, Real, bool)]) -> LoopPieces {
    let perimeter = 2.0 * law.free_half() - 2.0 * round.iter().map(|r| r.1).sum::<Real>();
    let rig_perimeter = 2.0 * law.straight_rig;
    LoopPieces {
        nodes: round.iter().map(|r| r.0).collect(),
        pieces: law
            .tension
            .iter()
            .map(|pc| {
                let k = 0.25 * pc.slope * rig_perimeter / perimeter;
                (perimeter - 2.0 * pc.engage, k, pc.cap)
            })
            .collect(),
    }
}

/// The core law of a loop's pieces: the rest perimeter where the first piece engages, and
/// the tension `Σ clamp(kᵢ·(L − restᵢ), 0, capᵢ)` as knots at every piece's engagement and
/// cap (piecewise linear between them: exact), breaking past the last knot if `breaks`.
pub fn core_law(
    pieces: &[(Real, Real, Real)],
    breaks: bool,
) -> ringnet_core::Result<(Real, LoopLaw)> {
    let rest = pieces.iter().map(|p| p.0).fold(Real::INFINITY, Real::min);
    let tension = |l: Real| -> Real {
        pieces
            .iter()
            .map(|&(r, k, cap)| (k * (l - r)).clamp(0.0, cap))
            .sum()
    };
    let mut at: Vec<Real> = pieces
        .iter()
        .flat_map(|&(r, k, cap)| [r, r + cap / k])
        .filter(|&l| l > rest)
        .collect();
    at.sort_by(Real::total_cmp);
    at.dedup_by(|a, b| *a - *b < 1e-12);
    let knots: Vec<(Real, Real)> = at.iter().map(|&l| (l - rest, tension(l))).collect();
    Ok((rest, LoopLaw::new(&knots, breaks)?))
}

/// Adds `loops` to `w` as core ring loops (its loop buffers attached). A loop breaks past
/// its last knot, where every piece is at its cap: the caps sum to the tension of a ring
/// pulled straight at the fine ring's break load ([`crate::law::calibrate`]).
pub fn add_loops(w: &mut World<'_>, loops: &[LoopPieces]) -> ringnet_core::Result<()> {
    for lp in loops {
        let (rest, law) = core_law(&lp.pieces, true)?;
        w.add_ring_loop(&lp.nodes, rest, law)?;
    }
    Ok(())
}

/// Sets `w`'s time step to its stability estimate (the loops' bound included, with the
/// safety factor of `p`) and prepares it; returns the step.
pub fn set_time_step(w: &mut World<'_>, mut p: Params) -> Result<Real> {
    p.dt = 1.0;
    w.set_params(p);
    p.dt = w.critical_dt();
    w.set_params(p);
    w.prepare()?;
    Ok(p.dt)
}
