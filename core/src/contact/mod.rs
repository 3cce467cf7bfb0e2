//! Contacts: shapes, candidate pairs with their history, and the narrow phase.
//!
//! Shapes are node spheres (boulders, grains) and wire segments: capsules along bonds, so that
//! interlocked rings and a cable through rings can never pass between nodes, whatever the node
//! count. A shape is described by two end nodes and weights: a sphere is a segment whose ends
//! coincide. The contact point on a segment carries the weights `(1 − s, s)` of its end nodes:
//! forces, velocities and masses are interpolated with them, which keeps the total force and
//! its moment exact.
//!
//! Where wire segments meet, a contact at the shared vertex would be found by both segments;
//! it is kept only for the vertex's owner segment (the first that uses the node), so a smooth
//! wire feels no doubled force at its joints.

pub mod geometry;
pub mod law;
pub mod material;

use crate::real::{Real, Vec3};
pub use law::{ContactLoads, ContactPoint, History};
pub use material::{Material, NormalLaw, PairLaw, PairOverride};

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
    /// The bond this segment follows, or `u32::MAX` for a sphere.
    pub bond: u32,
}

impl Shape {
    /// An unused storage slot.
    pub const EMPTY: Shape = Shape {
        a: 0,
        b: 0,
        radius: 0.0,
        material: 0,
        bond: u32::MAX,
    };
    /// True for a wire segment.
    #[inline]
    pub fn is_segment(&self) -> bool {
        self.bond != u32::MAX
    }
}

/// What a candidate pair joins.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum PairKind {
    /// Two shapes (`i`, `j` shape indices, `i < j`).
    Shapes = 0,
    /// A node and a wall (`i` node, `j` wall).
    NodeWall = 1,
}

/// A candidate contact pair of the neighbour list, with its history and last result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactPair {
    /// Kind.
    pub kind: PairKind,
    /// First index (shape or node).
    pub i: u32,
    /// Second index (shape or wall).
    pub j: u32,
    /// Contact history.
    pub history: History,
    /// Touching in the last force pass.
    pub touching: bool,
    /// Weight of the second end node of shape `i` at the contact point.
    pub s: Real,
    /// Weight of the second end node of shape `j` at the contact point.
    pub t: Real,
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
        history: History {
            tangential: Vec3::ZERO,
            rolling: Vec3::ZERO,
            energy: 0.0,
            force: Vec3::ZERO,
            rolling_torque: Vec3::ZERO,
        },
        touching: false,
        s: 0.0,
        t: 0.0,
        loads: ContactLoads {
            force: Vec3::ZERO,
            torque_1: Vec3::ZERO,
            torque_2: Vec3::ZERO,
            normal_force: 0.0,
            energy: 0.0,
            dissipated: 0.0,
        },
        dissipated: 0.0,
    };

    /// A fresh candidate.
    pub fn new(kind: PairKind, i: u32, j: u32) -> Self {
        ContactPair {
            kind,
            i,
            j,
            ..ContactPair::EMPTY
        }
    }

    /// Sort key: kind, then `i`, then `j`.
    #[inline]
    pub fn key(&self) -> u64 {
        ((self.kind as u64) << 62) | ((self.i as u64) << 31) | self.j as u64
    }
}
