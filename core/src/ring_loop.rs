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
//!   (slack below 0, tabulated knots, flat after the last, or broken there if `breaks`),
//!   elastic (unloading along the same path) or plastic ([`LoopLaw::plastic`]: the law is
//!   the envelope, and a loop unloads from the furthest extension it reached along a steeper
//!   line). A two-node loop is a tension-only tabulated spring between its nodes (two
//!   strands: `L = 2d`), which the link ring uses for its bending diameters.
//! * [`LoopBuffers`]: the caller's memory, handed to a world with
//!   [`crate::World::attach_ring_loops`] (`RingLoopStorage` on the host, feature `alloc`).
//!
//! The coarse link-node ring of the calibration study (`examples/examples/link_ring`) is its user:
//! four link nodes shared where rings hook, tension carried by a loop through them, bending by a
//! plastic two-node loop on each diameter. Each loop writes its nodal forces into its own record
//! and each node gathers them in loop order through its *loop incidence list*, as nodes gather bond
//! loads: the sums do not depend on how the work is cut into threads. Loops are undamped. An
//! elastic loop's potential is the law's integral; a plastic one keeps the work done on it
//! (trapezoidal over each step's change of perimeter), its elastic part `T²/2k_u` and the rest as
//! plastic dissipation. A record may instead hold a ring shape element ([`crate::ring_shape`]):
//! it shares the store, the incidence list and the loop stage.

use crate::error::{Error, Result};
use crate::real::{m, Real, Vec3};
use crate::ring_shape::ShapeLaw;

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
/// `breaks`, the loop breaks when `e` passes the last knot instead. Plastic if `unload > 0`
/// ([`LoopLaw::plastic`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopLaw {
    knots: [(Real, Real); MAX_LOOP_KNOTS],
    count: u8,
    breaks: bool,
    unload: Real,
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
            unload: 0.0,
        })
    }

    /// The same law as a plastic envelope: from the furthest extension `e_max` reached, the
    /// loop unloads (and reloads) along a line of slope `unload` times the steepest slope of
    /// the law's pieces below `e_max` (`unload` ≥ 1, finite; else `InvalidParameter { name:
    /// "ring_loop.unload", .. }`). A convex law so unloads as a bundle of wires that engage
    /// one after another, each loading with its slope and unloading `unload` times stiffer.
    pub fn plastic(mut self, unload: Real) -> Result<LoopLaw> {
        if !(unload >= 1.0 && unload.is_finite()) {
            return Err(Error::InvalidParameter {
                name: "ring_loop.unload",
                value: unload,
                constraint: "must be finite and >= 1 (times the law's slope)",
            });
        }
        self.unload = unload;
        Ok(self)
    }

    /// Whether the law is plastic.
    pub fn is_plastic(&self) -> bool {
        self.unload > 0.0
    }

    /// The unloading slope from the furthest extension `reach`, N/m (0 below the first
    /// knot's start, or for an elastic law).
    pub fn unloading_slope(&self, reach: Real) -> Real {
        self.unload * self.steepest_below(reach)
    }

    /// The steepest slope of the law's pieces that start below extension `reach`, N/m.
    fn steepest_below(&self, reach: Real) -> Real {
        let mut a = (0.0, 0.0);
        let mut k: Real = 0.0;
        for &b in self.knots() {
            if !(reach > a.0) {
                break;
            }
            k = k.max((b.1 - a.1) / (b.0 - a.0));
            a = b;
        }
        k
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
        self.knots().last().map_or(0.0, |k| k.0)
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

    /// The steepest slope of the law, N/m (unloading included).
    pub fn max_slope(&self) -> Real {
        self.steepest_below(Real::INFINITY) * self.unload.max(1.0)
    }

    /// The largest tension, N.
    pub fn max_tension(&self) -> Real {
        self.knots().last().map_or(0.0, |k| k.1)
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
    /// A plastic loop's furthest extension, m, the work done on it and what its plastic
    /// flow dissipated, J.
    pub(crate) reach: Real,
    pub(crate) work: Real,
    pub(crate) dissipated: Real,
    /// A shape element's law ([`crate::ring_shape`]): then `law` and `rest` are unused.
    pub(crate) shape: Option<ShapeLaw>,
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
            unload: 0.0,
        },
        force: [Vec3::ZERO; MAX_LOOP_NODES],
        length: 0.0,
        tension: 0.0,
        energy: 0.0,
        broken: false,
        released: 0.0,
        reach: 0.0,
        work: 0.0,
        dissipated: 0.0,
        shape: None,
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

    /// A ring shape element on four nodes (the two diameters 0–2 and 1–3) with `law` (its
    /// rest diameters set); the world checks the nodes when it is added.
    pub(crate) fn shape(nodes: &[u32; 4], law: ShapeLaw) -> RingLoop {
        RingLoop {
            shape: Some(law),
            ..RingLoop::new(nodes, 0.0, RingLoop::EMPTY.law)
        }
    }

    /// The shape law, if this is a ring shape element ([`crate::ring_shape`]).
    pub fn shape_law(&self) -> Option<&ShapeLaw> {
        self.shape.as_ref()
    }

    /// The nodes it passes through, in order.
    pub fn nodes(&self) -> &[u32] {
        &self.nodes[..self.count as usize]
    }

    /// The tension at the last update, N (0 once broken); a shape element's coupling force
    /// `s·k·h`.
    pub fn tension(&self) -> Real {
        self.tension
    }

    /// The perimeter at the last update, m.
    pub fn length(&self) -> Real {
        self.length
    }

    /// The potential at the last update, J (0 once broken): `∫T dL` for an elastic law,
    /// the elastic part `T²/2k_u` for a plastic one.
    pub fn strain_energy(&self) -> Real {
        self.energy
    }

    /// What its plastic flow has dissipated, J (0 for an elastic law).
    pub fn plastic_work(&self) -> Real {
        self.dissipated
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
        if let Some(law) = &self.shape {
            let (f, energy, kh) = law.forces(x);
            self.force[..4].copy_from_slice(&f);
            (self.energy, self.tension) = (energy, kh);
            return;
        }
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
        let (length_before, tension_before) = (self.length, self.tension);
        self.length = length;
        let e = length - self.rest;
        if !self.broken && self.law.breaks && e > self.law.break_extension() {
            self.broken = true;
            self.released = if self.law.is_plastic() {
                self.energy
            } else {
                self.law.at(e).1
            };
        }
        if self.broken {
            (self.tension, self.energy) = (0.0, 0.0);
            self.force = [Vec3::ZERO; MAX_LOOP_NODES];
            return;
        }
        if self.law.is_plastic() {
            self.reach = self.reach.max(e);
            let k_u = self.law.unloading_slope(self.reach);
            let envelope = self.law.at(e).0;
            let unloading = self.law.at(self.reach).0 - k_u * (self.reach - e);
            self.tension = envelope.min(unloading).max(0.0);
            self.energy = if k_u > 0.0 {
                0.5 * self.tension * self.tension / k_u
            } else {
                0.0
            };
            // The first update has no step behind it: a loop built stretched holds its
            // elastic part and has dissipated nothing.
            if length_before > 0.0 {
                self.work += 0.5 * (tension_before + self.tension) * (length - length_before);
            } else {
                self.work = self.energy;
            }
            self.dissipated = self.work - self.energy;
        } else {
            (self.tension, self.energy) = self.law.at(e);
        }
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

    /// A plastic two-node loop (`L = 2d`) taken out, back, out again: it loads along the
    /// envelope, unloads along `unload` × the steepest slope reached (here 2 × 30 N/m),
    /// goes slack below that line, and rejoins the envelope where the line meets it.
    #[test]
    fn a_plastic_loop_unloads_along_the_steeper_line_and_rejoins_its_envelope() {
        let law = LoopLaw::new(&[(1.0, 10.0), (2.0, 40.0)], false)
            .unwrap()
            .plastic(2.0)
            .unwrap();
        let mut lp = RingLoop::new(&[0, 1], 1.0, law);
        // Moves the loop to extension `e` in steps of 1 mm (the work is trapezoidal over
        // each update).
        let mut now: Real = 0.0;
        let mut to = |e: Real| {
            let n = ((e - now).abs() * 1000.0).round() as i32;
            for k in 1..=n {
                let x = now + (e - now) * k as Real / n as Real;
                lp.update(&[Vec3::ZERO, Vec3::new(0.5 * (1.0 + x), 0.0, 0.0)]);
            }
            now = e;
            (lp.tension(), lp.plastic_work())
        };
        to(0.0);
        let close = |a: Real, b: Real| (a - b).abs() < 1e-3;
        assert!(close(to(1.5).0, 25.0));
        assert_eq!(to(1.0).0, 0.0);
        assert!(close(to(1.25).0, 10.0));
        assert!(close(to(1.5).0, 25.0));
        let (t, dissipated) = to(1.75);
        assert!(close(t, 32.5));
        // Work: the envelope to 1.5 (5 + 8.75), back and forth on the line (nothing net),
        // on to 1.75 (7.1875); stored 32.5²/120; the rest dissipated.
        let want = 5.0 + 8.75 + 7.1875 - 32.5 * 32.5 / 120.0;
        assert!(
            (dissipated - want).abs() < 1e-3,
            "{dissipated} J, want {want} J"
        );
        assert!(LoopLaw::new(&[(1.0, 1.0)], false)
            .unwrap()
            .plastic(0.5)
            .is_err());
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
