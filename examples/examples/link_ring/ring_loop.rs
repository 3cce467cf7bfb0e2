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

/// A ring's wire as a loop through its link nodes (E, N, W, S), with its rest perimeter
/// and law: the core's link ring ([`LinkLaw::wire_loop`]).
pub struct LoopPieces {
    pub nodes: Vec<u32>,
    pub rest: Real,
    pub law: LoopLaw,
}

/// The loop of one ring through `round`'s nodes (id, what the wire loses there, m).
pub fn ring_loop(law: &LinkLaw, round: &[(u32, Real, bool)]) -> ringnet_core::Result<LoopPieces> {
    let wraps: Vec<Real> = round.iter().map(|r| r.1).collect();
    let (rest, loop_law) = law.wire_loop(&wraps)?;
    Ok(LoopPieces {
        nodes: round.iter().map(|r| r.0).collect(),
        rest,
        law: loop_law,
    })
}

/// Adds `loops` to `w` as core ring loops (its loop buffers attached). A loop breaks past
/// its last knot, where every piece is at its cap: the caps sum to the tension of a ring
/// pulled straight at the fine ring's break load ([`crate::law::calibrate`]).
pub fn add_loops(w: &mut World<'_>, loops: &[LoopPieces]) -> ringnet_core::Result<()> {
    for lp in loops {
        w.add_ring_loop(&lp.nodes, lp.rest, lp.law)?;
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
