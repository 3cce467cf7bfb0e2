//! Ring loops: a ring's wire as one loop through its link nodes, sliding freely through them.
//!
//! This module owns the element and its storage:
//! * [`RingLoop`]: a closed wire through 2 to [`MAX_LOOP_NODES`] nodes, in order round the
//!   ring, that slides through each as over a frictionless pulley. It has one tension `T`,
//!   a function of its perimeter `L` (the sum of the straight segments between consecutive
//!   nodes) alone, so however the wire's length splits between the link points, every strand
//!   carries the same force. Its potential is `∫T dL`, and node `k` takes
//!   `T·(û(k→k+1) + û(k→k−1))`, that potential's negative gradient.
//! * [`LoopLaw`]: the tension as a piecewise-linear function of the extension `L − rest`
//!   (slack below 0, tabulated knots, flat after the last, or broken there if `breaks`).
//! * [`LoopBuffers`]: the caller's memory, handed to a world with
//!   [`crate::World::attach_ring_loops`] (`RingLoopStorage` on the host, feature `alloc`).
//!
//! The coarse link-node ring of the calibration study (`examples/examples/link_ring`) is its
//! user: four link nodes shared where rings hook, bending carried by bonds on the diameters,
//! tension by the loop. Each loop writes its nodal forces into its own record and each node
//! gathers them in loop order through its *loop incidence list*, as nodes gather bond loads:
//! the sums do not depend on how the work is cut into threads. The law is elastic (a loop
//! unloads along its loading path) and undamped.

use crate::error::{Error, Result};
use crate::real::{m, Real, Vec3};

/// Most nodes a loop passes through.
pub const MAX_LOOP_NODES: usize = 8;
/// Most knots of a loop's law.
pub const MAX_LOOP_KNOTS: usize = 16;

/// Loop incidence entries `loops` loops need.
pub const fn incidence_for(loops: usize) -> usize {
    MAX_LOOP_NODES * loops
}

/// How an incidence entry names its loop and slot: `loop << BITS | slot`.
pub(crate) mod entry {
    /// Low bits of an entry.
    pub const BITS: u32 = 3;
    /// The slot bits.
    pub const SLOT: u32 = 7;
}

/// A loop's tension law: 0 while the extension `e = L − rest` is at most 0, linear from
/// `(0, 0)` through the knots `(e, T)` (m, N), and the last knot's tension beyond it; if
/// `breaks`, the loop breaks when `e` passes the last knot instead.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopLaw {
    knots: [(Real, Real); MAX_LOOP_KNOTS],
    count: u8,
    breaks: bool,
}

/// What a loop law's table must be (the constraint of its [`Error::InvalidParameter`]).
const LAW_RULE: &str = "must be 1 to 16 knots (e, T), e > 0 increasing and T >= 0 \
     non-decreasing, all finite (value: the first knot that is not, or the count)";

impl LoopLaw {
    /// A law through `knots`: 1 to [`MAX_LOOP_KNOTS`] finite points with the extension
    /// positive and increasing and the tension non-negative and non-decreasing, else
    /// `InvalidParameter { name: "ring_loop.law", .. }` naming the first knot that is not.
    pub fn new(knots: &[(Real, Real)], breaks: bool) -> Result<LoopLaw> {
        let bad = |value: usize| Error::InvalidParameter {
            name: "ring_loop.law",
            value: value as Real,
            constraint: LAW_RULE,
        };
        if knots.is_empty() || knots.len() > MAX_LOOP_KNOTS {
            return Err(bad(knots.len()));
        }
        let mut last = (0.0, 0.0);
        for (i, &(e, t)) in knots.iter().enumerate() {
            if !(e.is_finite() && t.is_finite() && e > last.0 && t >= last.1) {
                return Err(bad(i));
            }
            last = (e, t);
        }
        let mut table = [(0.0, 0.0); MAX_LOOP_KNOTS];
        table[..knots.len()].copy_from_slice(knots);
        Ok(LoopLaw {
            knots: table,
            count: knots.len() as u8,
            breaks,
        })
    }

    /// The knots.
    pub fn knots(&self) -> &[(Real, Real)] {
        &self.knots[..self.count as usize]
    }

    /// Whether the loop breaks past the last knot.
    pub fn breaks(&self) -> bool {
        self.breaks
    }

    /// The extension past which a breaking loop breaks, m.
    pub fn break_extension(&self) -> Real {
        self.knots()[self.count as usize - 1].0
    }

    /// The tension at extension `e`, N, and the potential `∫₀ᵉ T`, J.
    pub fn at(&self, e: Real) -> (Real, Real) {
        let (mut a, mut energy) = ((0.0, 0.0), 0.0);
        if !(e > 0.0) {
            return (0.0, 0.0);
        }
        for &b in self.knots() {
            if e <= b.0 {
                let t = a.1 + (b.1 - a.1) * (e - a.0) / (b.0 - a.0);
                return (t, energy + 0.5 * (a.1 + t) * (e - a.0));
            }
            energy += 0.5 * (a.1 + b.1) * (b.0 - a.0);
            a = b;
        }
        (a.1, energy + a.1 * (e - a.0))
    }

    /// The steepest slope of the law, N/m.
    pub fn max_slope(&self) -> Real {
        let mut a = (0.0, 0.0);
        let mut k: Real = 0.0;
        for &b in self.knots() {
            k = k.max((b.1 - a.1) / (b.0 - a.0));
            a = b;
        }
        k
    }

    /// The largest tension, N.
    pub fn max_tension(&self) -> Real {
        self.knots()[self.count as usize - 1].1
    }
}

/// A ring loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RingLoop {
    nodes: [u32; MAX_LOOP_NODES],
    count: u8,
    /// Perimeter at zero tension, m.
    pub rest: Real,
    /// The tension law.
    pub law: LoopLaw,
    pub(crate) force: [Vec3; MAX_LOOP_NODES],
    pub(crate) length: Real,
    pub(crate) tension: Real,
    pub(crate) energy: Real,
    pub(crate) broken: bool,
    /// The potential it held when it broke, J.
    pub(crate) released: Real,
}

impl RingLoop {
    /// An unused storage slot.
    pub const EMPTY: RingLoop = RingLoop {
        nodes: [0; MAX_LOOP_NODES],
        count: 0,
        rest: 0.0,
        law: LoopLaw {
            knots: [(0.0, 0.0); MAX_LOOP_KNOTS],
            count: 0,
            breaks: false,
        },
        force: [Vec3::ZERO; MAX_LOOP_NODES],
        length: 0.0,
        tension: 0.0,
        energy: 0.0,
        broken: false,
        released: 0.0,
    };

    /// A loop through `nodes` (in order round the ring) of rest perimeter `rest` and law
    /// `law`; the world checks the nodes when it is added.
    pub(crate) fn new(nodes: &[u32], rest: Real, law: LoopLaw) -> RingLoop {
        let mut ids = [0; MAX_LOOP_NODES];
        ids[..nodes.len()].copy_from_slice(nodes);
        RingLoop {
            nodes: ids,
            count: nodes.len() as u8,
            rest,
            law,
            ..RingLoop::EMPTY
        }
    }

    /// The nodes it passes through, in order.
    pub fn nodes(&self) -> &[u32] {
        &self.nodes[..self.count as usize]
    }

    /// The tension at the last update, N (0 once broken).
    pub fn tension(&self) -> Real {
        self.tension
    }

    /// The perimeter at the last update, m.
    pub fn length(&self) -> Real {
        self.length
    }

    /// The potential `∫T dL` at the last update, J (0 once broken).
    pub fn strain_energy(&self) -> Real {
        self.energy
    }

    /// Whether it has broken.
    pub fn is_broken(&self) -> bool {
        self.broken
    }

    /// The forces on its nodes at the last update, N, in the order of [`RingLoop::nodes`].
    pub fn forces(&self) -> &[Vec3] {
        &self.force[..self.count as usize]
    }

    /// Its perimeter, tension, potential and nodal forces at positions `x` (of its nodes, in
    /// order); a breaking law past its last knot breaks it, and what it held is released.
    pub(crate) fn update(&mut self, x: &[Vec3]) {
        let n = self.count as usize;
        let mut dir = [Vec3::ZERO; MAX_LOOP_NODES];
        let mut length = 0.0;
        for k in 0..n {
            let d = x[(k + 1) % n] - x[k];
            let l = m::sqrt(d.length_squared());
            length += l;
            if l > 0.0 {
                dir[k] = d * (1.0 / l);
            }
        }
        self.length = length;
        let e = length - self.rest;
        if !self.broken && self.law.breaks && e > self.law.break_extension() {
            self.broken = true;
            self.released = self.law.at(e).1;
        }
        if self.broken {
            (self.tension, self.energy) = (0.0, 0.0);
            self.force = [Vec3::ZERO; MAX_LOOP_NODES];
            return;
        }
        (self.tension, self.energy) = self.law.at(e);
        for k in 0..n {
            self.force[k] = (dir[k] - dir[(k + n - 1) % n]) * self.tension;
        }
    }
}

/// The caller's memory for a world's ring loops: `loops` is the capacity and `incidence` at
/// least [`incidence_for`] of it.
pub struct LoopBuffers<'a> {
    /// Loops.
    pub loops: &'a mut [RingLoop],
    /// Each node's loops (the per-node gather of their forces).
    pub incidence: &'a mut [u32],
}

impl LoopBuffers<'_> {
    /// No loops.
    pub fn empty() -> LoopBuffers<'static> {
        LoopBuffers {
            loops: &mut [],
            incidence: &mut [],
        }
    }
}

/// A world's ring loops: the buffers and how much of them is used.
pub(crate) struct Store<'a> {
    pub loops: &'a mut [RingLoop],
    pub incidence: &'a mut [u32],
    pub n_loops: usize,
}

impl<'a> Store<'a> {
    pub fn new(b: LoopBuffers<'a>) -> Self {
        Store {
            loops: b.loops,
            incidence: b.incidence,
            n_loops: 0,
        }
    }
}

#[cfg(feature = "alloc")]
pub use heap::RingLoopStorage;

#[cfg(feature = "alloc")]
mod heap {
    use super::*;
    use alloc::vec;
    use alloc::vec::Vec;

    /// Heap memory for `loops` ring loops (allocated once, here).
    pub struct RingLoopStorage {
        loops: Vec<RingLoop>,
        incidence: Vec<u32>,
    }

    impl RingLoopStorage {
        /// Memory for up to `loops` loops.
        pub fn new(loops: usize) -> Self {
            RingLoopStorage {
                loops: vec![RingLoop::EMPTY; loops],
                incidence: vec![0; incidence_for(loops)],
            }
        }

        /// Borrows the buffers for [`crate::World::attach_ring_loops`].
        pub fn buffers(&mut self) -> LoopBuffers<'_> {
            LoopBuffers {
                loops: &mut self.loops,
                incidence: &mut self.incidence,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The law's tension and potential against hand values: a knee at (1, 10), then 30 N/m
    /// to (2, 40), flat after; the potential is the area under it.
    #[test]
    fn the_law_interpolates_and_integrates_its_table() {
        let law = LoopLaw::new(&[(1.0, 10.0), (2.0, 40.0)], false).unwrap();
        assert_eq!(law.at(-1.0), (0.0, 0.0));
        assert_eq!(law.at(0.5), (5.0, 1.25));
        assert_eq!(law.at(1.5), (25.0, 5.0 + 8.75));
        assert_eq!(law.at(3.0), (40.0, 5.0 + 25.0 + 40.0));
        assert_eq!(law.max_slope(), 30.0);
        assert!(LoopLaw::new(&[(1.0, 10.0), (1.0, 20.0)], false).is_err());
        assert!(LoopLaw::new(&[(1.0, 10.0), (2.0, 5.0)], false).is_err());
        assert!(LoopLaw::new(&[], false).is_err());
    }

    /// Three nodes: one tension on every strand, each node pulled along the bisector of its
    /// two strands by `T·(û₁ + û₂)`, the forces summing to zero.
    #[test]
    fn a_loop_pulls_each_node_along_its_two_strands_with_one_tension() {
        let law = LoopLaw::new(&[(1.0, 100.0)], false).unwrap();
        let x = [
            Vec3::ZERO,
            Vec3::new(3.0, 0.0, 0.0),
            Vec3::new(0.0, 4.0, 0.0),
        ];
        let mut lp = RingLoop::new(&[0, 1, 2], 11.5, law);
        lp.update(&x);
        assert_eq!(lp.length(), 12.0);
        assert_eq!(lp.tension(), 50.0);
        assert_eq!(lp.forces()[0], Vec3::new(50.0, 50.0, 0.0));
        let f1 = lp.forces()[1];
        assert!((f1 - Vec3::new(-50.0 - 30.0, 40.0, 0.0)).length() < 1e-3);
        let sum: Vec3 = lp.forces().iter().copied().sum();
        assert!(sum.length() < 1e-3);
    }
}
