//! Model builders: rings, ring nets, ropes with shackles and corner hoops, the flume and the
//! boulder, and the two test set-ups of SPEC §4 (tensile calibration and rockfall impact).
//!
//! Builders fill a caller's [`crate::World`], so the same code builds a 3-ring model on the
//! firmware and the full barrier on the host. Each returns the index ranges a run needs to
//! read its instruments (which nodes are which ring, which pair of rings a transducer links).
//!
//! Every model module has the same two entry points: `capacity(p, ..)`, the storage the model
//! needs, and `build(world, p)`, which builds it into an empty world ([`flume`], [`punch`],
//! [`mesh_rigs`], [`granular_flume`], [`tensile::ring`], [`tensile::rope`]).

pub mod coarse;
pub mod flume;
pub mod granular_flume;
pub mod link_net;
pub mod link_ring;
pub mod link_shape;
pub mod membrane;
pub mod mesh;
pub mod mesh_rigs;
pub mod net;
pub mod params;
pub mod post;
pub mod procedure;
pub mod punch;
pub mod ring;
pub mod rope;
pub mod tensile;

pub use coarse::{CoarseRing, RingModel};
pub use params::*;

use crate::real::{Real, Vec3};

/// Three orthonormal axes of a local frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axes {
    /// First in-plane axis.
    pub x: Vec3,
    /// Second in-plane axis.
    pub y: Vec3,
    /// Normal.
    pub z: Vec3,
}

impl Axes {
    /// The world axes.
    pub const WORLD: Axes = Axes {
        x: Vec3::X,
        y: Vec3::Y,
        z: Vec3::Z,
    };
    /// Maps local coordinates to a world offset.
    #[inline]
    pub fn at(&self, x: Real, y: Real, z: Real) -> Vec3 {
        self.x * x + self.y * y + self.z * z
    }
}

/// Degrees to radians.
#[inline]
pub fn radians(deg: Real) -> Real {
    deg * crate::real::PI / 180.0
}
