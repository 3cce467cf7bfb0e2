//! The link ring's shape coupling (`ring.model = "link"`): each ring's fourth ring loop, a
//! [`crate::ring_shape`] element on its link nodes that makes its two diameters move as the
//! fine ring's do (a ring pulled longer narrows) and keeps it centred, with a stiffness that
//! follows the ring's bending force.
//!
//! * The **path** is the fine single ring's: its width against its length in the tensile
//!   rig (`width_m` of the rig's time series), the change of width scaled so that a ring
//!   pulled straight has no width in either tier (the link ring's width is its E–W node
//!   distance, 0.25 m round, about 0 straight).
//! * The **scale** is the ring's bending force as its two diameters carry it: for each,
//!   twice its loop's envelope tension at its length, up to [`LinkShape::cap`], over
//!   [`SHAPE_REF_N`]; the two summed (a ring pulled along one diameter shortens the other,
//!   whose scale is then 0).
//! * The two stiffnesses and the cap were calibrated on the fine 2 × 2 group, the path on the
//!   fine single ring (`examples/examples/link_ring`, which prints [`CALIBRATED_SHAPE`]);
//!   the single ring and the chain of three, whose sides are free, hardly feel it.

use crate::error::{Error, Result};
use crate::real::Real;
use crate::ring_loop::LoopLaw;
use crate::ring_shape::{ShapeLaw, MAX_SHAPE_KNOTS};
use crate::world::World;

/// The bending force at which the scale is 1, N.
pub const SHAPE_REF_N: Real = 1000.0;

/// The link ring's shape coupling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkShape {
    /// The free ring's path `(u, S)`, m ([`crate::ring_shape::ShapeLaw::path`]).
    pub path: [(Real, Real); MAX_SHAPE_KNOTS],
    /// Stiffness of the coupling at scale 1, N/m.
    pub stiffness: Real,
    /// Stiffness of the centring at scale 1, N/m.
    pub centring: Real,
    /// The bending force past which the scale stays, N.
    pub cap: Real,
}

/// The coupling calibrated on the fine default ring (N = 36 hinged) by
/// `examples/examples/link_ring` (2026-12-25; it prints this constant).
#[allow(clippy::excessive_precision)]
pub const CALIBRATED_SHAPE: LinkShape = LinkShape {
    path: [
        (0.026540934522436513, 0.000873377367615771),
        (0.054256847616052824, 0.00056995299334444),
        (0.08342272094285424, -0.001183431614111996),
        (0.11426711246265589, -0.004615334414568663),
        (0.14708236864232366, -0.010018101874891452),
        (0.1822392232297622, -0.017762467742984983),
        (0.2201879116817042, -0.028298667475582018),
        (0.26140718053954964, -0.04210544761408247),
        (0.3027791454199989, -0.05606492377518679),
        (0.3486283298769387, -0.07450161951278159),
        (0.3976686645422287, -0.09612946545872661),
        (0.41445583478557, -0.08554416521443),
    ],
    stiffness: 1.0e3,
    centring: 1.0e4,
    cap: 3.0e3,
};

/// Adds the shape element of the ring whose link nodes are `nodes` (E, N, W, S) to `world`,
/// which holds its two diameters' loops (nodes 0–2 and 1–3; else `InvalidParameter { name:
/// "ring_shape.nodes", .. }`); returns its index.
pub fn add_ring_shape(world: &mut World<'_>, shape: &LinkShape, nodes: [u32; 4]) -> Result<u32> {
    let law = shape_law(world, shape, nodes)?;
    world.add_ring_shape(nodes, law)
}

/// The shape law of the ring on `nodes` in `world` ([`add_ring_shape`]).
pub fn shape_law(world: &World<'_>, shape: &LinkShape, nodes: [u32; 4]) -> Result<ShapeLaw> {
    let mut scales = [[(0.0, 0.0); MAX_SHAPE_KNOTS]; 2];
    for (i, table) in scales.iter_mut().enumerate() {
        let (a, b) = (nodes[i], nodes[i + 2]);
        let diameter = world
            .ring_loops()
            .iter()
            .find(|l| l.nodes() == [a, b] || l.nodes() == [b, a])
            .ok_or(Error::InvalidParameter {
                name: "ring_shape.nodes",
                value: a as Real,
                constraint: "must have a two-node diameter loop on nodes 0-2 and 1-3 \
                             (add the ring's diameters first)",
            })?;
        let built = (world.position(a as usize) - world.position(b as usize)).length();
        *table = scale_table(shape.cap, diameter.rest, &diameter.law, built);
    }
    ShapeLaw::new(
        &shape.path,
        [&scales[0], &scales[1]],
        shape.stiffness,
        shape.centring,
    )
}

/// A diameter's scale: twice its loop's envelope tension at the stroke `δ` from `built`
/// (the loop's length `2·(built + δ)`), capped at `cap`, over [`SHAPE_REF_N`]; sampled at
/// [`MAX_SHAPE_KNOTS`] strokes evenly from 0 to where it reaches the cap (bisection, within
/// 1 m).
fn scale_table(
    cap: Real,
    rest: Real,
    law: &LoopLaw,
    built: Real,
) -> [(Real, Real); MAX_SHAPE_KNOTS] {
    let force = |stroke: Real| (2.0 * law.at(2.0 * (built + stroke) - rest).0).min(cap);
    let (mut lo, mut hi): (Real, Real) = (0.0, 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if force(mid) < cap {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let mut table = [(0.0, 0.0); MAX_SHAPE_KNOTS];
    for (k, knot) in table.iter_mut().enumerate() {
        let stroke = hi * k as Real / (MAX_SHAPE_KNOTS - 1) as Real;
        *knot = (stroke, force(stroke) / SHAPE_REF_N);
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A diameter's scale starts at its force as built, rises and ends at the cap.
    #[test]
    fn a_diameters_scale_rises_to_the_cap() {
        let law = LoopLaw::new(&[(0.1, 500.0), (0.2, 5000.0)], false).unwrap();
        let t = scale_table(3000.0, 0.4, &law, 0.2);
        assert_eq!(t[0], (0.0, 0.0));
        assert!(t.windows(2).all(|w| w[1].1 >= w[0].1));
        let end = t[MAX_SHAPE_KNOTS - 1];
        // 2·T = 3000 N at T = 1500: e = 0.1 + 0.1·1000/4500, stroke e/2.
        let stroke = 0.5 * (0.1 + 0.1 * 1000.0 / 4500.0);
        assert!((end.1 - 3.0).abs() < 1e-6 && (end.0 - stroke).abs() < 1e-6);
    }
}
