//! Contacts: shapes, candidate pairs with their history, the narrow phase and the laws.
//!
//! Shapes are node spheres (boulders, grains), wire segments: capsules along bonds, so that
//! interlocked rings and a cable through rings can never pass between nodes, whatever the node
//! count, and membrane triangles ([`triangle`]), which only spheres touch. A sphere or a
//! segment is described by two end nodes (a sphere is a segment whose ends coincide), a
//! triangle by three.
//! The contact point on a segment carries the weights `(1 − s, s)` of its end nodes: forces,
//! velocities and masses are interpolated with them, which keeps the total force and its
//! moment exact.
//!
//! Where wire segments meet, a contact at the shared vertex would be found by both segments;
//! it is kept only for the vertex's owner segment (the first that uses the node), so a smooth
//! wire feels no doubled force at its joints.

pub mod curvature;
pub mod geometry;
pub mod law;
pub mod material;
pub(crate) mod narrow;
pub mod triangle;

use crate::real::Real;
pub use law::{ContactLoads, ContactPoint, History};

/// Units of a step's dissipation tally: 2⁴⁰ per joule (about a picojoule each). Integers,
/// so that the tally is the same however the pairs are cut into blocks and threads.
pub(crate) const TALLY_UNITS_PER_J: Real = 1_099_511_627_776.0;
pub use material::{Material, NormalKind, NormalLaw, PairLaw, PairOverride};

/// A contact shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shape {
    /// First node.
    pub a: u32,
    /// Second node (`== a` for a sphere).
    pub b: u32,
    /// Contact radius, m.
    pub radius: Real,
    /// Contact material.
    pub material: u8,
    /// The bond this segment follows, or `u32::MAX` for a sphere or a triangle.
    pub bond: u32,
    /// A triangle's third node, or `u32::MAX` for a sphere or a segment.
    pub c: u32,
}

impl Shape {
    /// An unused storage slot.
    pub const EMPTY: Shape = Shape {
        a: 0,
        b: 0,
        radius: 0.0,
        material: 0,
        bond: u32::MAX,
        c: u32::MAX,
    };
    /// True for a wire segment.
    #[inline]
    pub fn is_segment(&self) -> bool {
        self.bond != u32::MAX
    }
    /// True for a membrane triangle.
    #[inline]
    pub fn is_triangle(&self) -> bool {
        self.c != u32::MAX
    }
    /// True for a node sphere.
    #[inline]
    pub fn is_sphere(&self) -> bool {
        !self.is_segment() && !self.is_triangle()
    }
}

/// What a candidate pair joins.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[repr(u8)]
pub enum PairKind {
    /// Two shapes (`i`, `j` shape indices, `i < j`).
    Shapes = 0,
    /// A node and a wall (`i` node, `j` wall).
    NodeWall = 1,
}

/// Which narrow-phase query a pair takes (set when the pair is made).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub(crate) enum Geometry {
    /// Two spheres.
    SphereSphere,
    /// A sphere (first) and a segment.
    SphereSegment,
    /// A segment (first) and a sphere.
    SegmentSphere,
    /// Two segments.
    SegmentSegment,
    /// A sphere (first) and a membrane triangle (`nodes`: the sphere, then the triangle's
    /// three; `s`, `t`: the weights of its second and third vertex).
    SphereTriangle,
    /// A node and a wall.
    NodeWall,
}

/// A candidate contact pair of the neighbour list, with its history and last result.
///
/// Laid out (`repr(C)`) with what the narrow phase reads of every candidate first, in one
/// cache line; the history and loads after it are read and written only while it touches.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct ContactPair {
    /// Kind.
    pub kind: PairKind,
    /// The narrow-phase query.
    pub(crate) geometry: Geometry,
    /// Material pair (row · [`crate::world::MAX_MATERIALS`] + column of the law table).
    pub(crate) law: u8,
    /// Touching in the last force pass.
    pub touching: bool,
    /// First index (shape or node).
    pub i: u32,
    /// Second index (shape or wall).
    pub j: u32,
    /// End nodes `(a_i, b_i, a_j, b_j)` of the two shapes (a node–wall pair: the node first).
    pub(crate) nodes: [u32; 4],
    /// Radii of the two shapes, m.
    pub(crate) radii: [Real; 2],
    /// Weight of the second end node of shape `i` at the contact point.
    pub s: Real,
    /// Weight of the second end node of shape `j` at the contact point.
    pub t: Real,
    /// Contact history.
    pub history: History,
    /// Loads of the last force pass.
    pub loads: ContactLoads,
    /// Energy this pair has dissipated since it entered the neighbour list, J.
    pub(crate) dissipated: Real,
}

impl ContactPair {
    /// An unused storage slot.
    pub const EMPTY: ContactPair = ContactPair {
        kind: PairKind::Shapes,
        i: 0,
        j: 0,
        touching: false,
        s: 0.0,
        t: 0.0,
        history: History::EMPTY,
        loads: ContactLoads::EMPTY,
        geometry: Geometry::SphereSphere,
        law: 0,
        nodes: [0; 4],
        radii: [0.0; 2],
        dissipated: 0.0,
    };

    /// Books one step's dissipation increment `d`, J, to the pair and to `tally`, the step's
    /// total over a block in units of [`TALLY_UNITS_PER_J`].
    #[inline(always)]
    pub(crate) fn book(&mut self, d: Real, tally: &mut i64) {
        self.dissipated += d;
        *tally += (d * TALLY_UNITS_PER_J) as i64;
    }

    /// Sort key: kind, then `i`, then `j`.
    #[inline]
    pub fn key(&self) -> u64 {
        ((self.kind as u64) << 62) | ((self.i as u64) << 31) | self.j as u64
    }

    /// Carries the contact state of `old` (the same pair in the last neighbour list) over.
    #[inline]
    pub(crate) fn carry(&mut self, old: &ContactPair) {
        self.touching = old.touching;
        self.s = old.s;
        self.t = old.t;
        self.history = old.history;
        self.loads = old.loads;
        self.dissipated = old.dissipated;
    }
}

/// Most contact pairs a node can be an end of in one neighbour list is not bounded; the
/// contact incidence list holds at most this many entries per pair (two nodes a side, or a
/// sphere and a triangle's three).
pub const ENDS_PER_PAIR: usize = 4;
