//! The ring as one sliding wire loop through its link nodes, applied as node forces before
//! each step (the core has no such element yet).

use crate::law::LinkLaw;
use anyhow::Result;
use ringnet_core::{Motion, Params, Real, Vec3, World};
use std::collections::BTreeMap;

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
/// m; stiffness on the perimeter, N/m; cap on the tension, N).
pub struct RingLoop {
    pub nodes: Vec<u32>,
    pub pieces: Vec<(Real, Real, Real)>,
}

/// The loop of one ring: straight, its perimeter is twice the straight length across it,
/// less twice each link point's wrap; a ring pulled straight is two strands, so the ring's
/// slope is four times the perimeter's and its force twice the tension.
pub fn ring_loop(law: &LinkLaw, round: &[(u32, Real, bool)]) -> RingLoop {
    let perimeter = 2.0 * law.free_half() - 2.0 * round.iter().map(|r| r.1).sum::<Real>();
    let rig_perimeter = 2.0 * law.straight_rig;
    RingLoop {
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

/// Sets the loops' forces as applied forces, at the positions the coming drift gives
/// (velocity Verlet: x + dt·v + ½dt²·F/m), so that they act at the same positions as the
/// bonds'; returns each node's loop force.
pub fn apply_loops(w: &mut World<'_>, loops: &[RingLoop], dt: Real) -> Result<BTreeMap<u32, Vec3>> {
    let ahead = |w: &World<'_>, i: u32| {
        let n = w.node(i as usize);
        let a = if n.motion == Motion::Free {
            n.force / n.mass
        } else {
            Vec3::ZERO
        };
        n.pos + n.vel * dt + a * (0.5 * dt * dt)
    };
    let mut force: BTreeMap<u32, Vec3> = BTreeMap::new();
    for lp in loops {
        let x: Vec<Vec3> = lp.nodes.iter().map(|&i| ahead(w, i)).collect();
        let n = x.len();
        let length: Real = (0..n).map(|k| (x[(k + 1) % n] - x[k]).length()).sum();
        let tension: Real = lp
            .pieces
            .iter()
            .map(|&(rest, k, cap)| (k * (length - rest)).clamp(0.0, cap))
            .sum();
        for k in 0..n {
            let (prev, next) = (x[(k + n - 1) % n], x[(k + 1) % n]);
            let pull =
                ((prev - x[k]).normalize_or_zero() + (next - x[k]).normalize_or_zero()) * tension;
            *force.entry(lp.nodes[k]).or_insert(Vec3::ZERO) += pull;
        }
    }
    for (&i, &f) in &force {
        if w.node(i as usize).motion == Motion::Free {
            w.set_applied_force(i as usize, f)?;
        }
    }
    Ok(force)
}

/// Sets `w`'s time step to its stability estimate or the loops' (with the safety factor of
/// `p`), whichever is smaller, and prepares it; returns the step.
pub fn set_time_step(w: &mut World<'_>, mut p: Params, loops: &[RingLoop]) -> Result<Real> {
    p.dt = 1.0;
    w.set_params(p);
    p.dt = w
        .critical_dt()
        .min(p.dt_safety * loop_critical_dt(w, loops));
    w.set_params(p);
    w.prepare()?;
    Ok(p.dt)
}

/// A time step the loops allow: a node between two strands of a loop pulled straight, with
/// every piece engaged, against its mass (the same 2/ω bound as the bonds').
fn loop_critical_dt(w: &World<'_>, loops: &[RingLoop]) -> Real {
    let mut dt = Real::INFINITY;
    for lp in loops {
        let k: Real = lp.pieces.iter().map(|p| p.1).sum();
        for &i in &lp.nodes {
            let n = w.node(i as usize);
            if n.motion == Motion::Free {
                dt = dt.min(2.0 * (n.mass / (16.0 * k)).sqrt());
            }
        }
    }
    dt
}
