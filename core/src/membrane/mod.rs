//! Membranes: flexible barriers made of triangles (fabric, rubber or steel sheets).
//!
//! This module owns the membrane elements and their storage:
//! * [`Triangle`]: a corotational constant-strain plane-stress triangle on three nodes, with
//!   damping of its strain rate ([`element`]); it is also a contact shape that node spheres
//!   touch ([`crate::contact::triangle`]), of radius half its thickness;
//! * [`Hinge`]: the bending of two triangles that share an edge ([`hinge`]), made by
//!   [`crate::World::prepare`] for every such edge;
//! * [`MembraneBuffers`]: the caller's memory for them, handed to a world with
//!   [`crate::World::attach_membranes`] (`MembraneStorage` on the host, feature `alloc`).
//!
//! The nodes are ordinary nodes: their masses are the caller's (lumped from an areal density
//! by [`crate::model::membrane`]). Each element writes its nodal forces into its own record
//! and each node gathers them in element order (triangles, then hinges) through its
//! *membrane incidence list*, as nodes gather bond loads: the sums do not depend on how the
//! work is cut into threads. Every element keeps its strain energy and what its damping
//! dissipated, which [`crate::World::energy`] sums in index order.

pub mod element;
pub mod hinge;

use crate::real::{Real, Vec3};
use element::Reference;

/// Hinges a membrane of `triangles` triangles can have (each shares at most three edges).
pub const fn hinges_for(triangles: usize) -> usize {
    triangles * 3 / 2 + 1
}

/// Membrane incidence entries a membrane of `triangles` triangles needs.
pub const fn incidence_for(triangles: usize) -> usize {
    3 * triangles + 4 * hinges_for(triangles)
}

/// How an incidence entry names its element: `element << BITS | HINGE? | vertex`.
pub(crate) mod entry {
    /// Low bits of an entry.
    pub const BITS: u32 = 3;
    /// Set for a hinge (else a triangle).
    pub const HINGE: u32 = 4;
    /// The vertex slot bits.
    pub const SLOT: u32 = 3;
}

/// What a triangle is made of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleSpec {
    /// Young's modulus of the membrane, N/m² (Pa).
    pub young: Real,
    /// Poisson's ratio (−1, 0.5).
    pub poisson: Real,
    /// Thickness, m (its half is the contact radius).
    pub thickness: Real,
    /// Areal density, kg/m² (sizes the damping; node masses are the caller's).
    pub areal_density: Real,
    /// Damping ratio η of the element's deformation rate (`C = 2η√(m·K)`, [`element`]).
    pub damping_ratio: Real,
    /// Contact material.
    pub material: u8,
}

/// A membrane triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    /// Its vertices.
    pub nodes: [u32; 3],
    /// What it is made of.
    pub spec: TriangleSpec,
    pub(crate) reference: Reference,
    /// Vertex positions when it was added (the hinges' rest angles), m.
    pub(crate) built: [Vec3; 3],
    /// Damping time constant `2η√(m/K)`, s.
    pub(crate) tau: Real,
    /// The triangle across the edge opposite each vertex, or `u32::MAX` (set by prepare).
    pub(crate) across: [u32; 3],
    /// Forces on the vertices at the last update, N.
    pub(crate) force: [Vec3; 3],
    /// Strain energy at the last update, J.
    pub(crate) energy: Real,
    /// Energy its damping has dissipated, J.
    pub(crate) dissipated: Real,
}

impl Triangle {
    /// An unused storage slot.
    pub const EMPTY: Triangle = Triangle {
        nodes: [0; 3],
        spec: TriangleSpec {
            young: 0.0,
            poisson: 0.0,
            thickness: 0.0,
            areal_density: 0.0,
            damping_ratio: 0.0,
            material: 0,
        },
        reference: Reference {
            dm_inv: [0.0; 4],
            area: 0.0,
        },
        built: [Vec3::ZERO; 3],
        tau: 0.0,
        across: [u32::MAX; 3],
        force: [Vec3::ZERO; 3],
        energy: 0.0,
        dissipated: 0.0,
    };
    /// Reference (unstressed) area, m².
    pub fn area(&self) -> Real {
        self.reference.area
    }
    /// Strain energy at the last update, J.
    pub fn strain_energy(&self) -> Real {
        self.energy
    }
    /// Forces on the three vertices at the last update (elastic and damping), N.
    pub fn forces(&self) -> [Vec3; 3] {
        self.force
    }
}

/// A bending hinge across a shared edge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hinge {
    /// Edge vertices, then the wing of the first triangle and that of the second.
    pub nodes: [u32; 4],
    /// Rest dihedral angle, rad.
    pub rest: Real,
    /// Angular stiffness `k`, N·m/rad.
    pub stiffness: Real,
    /// Damping rate `c`, N·m·s/rad.
    pub damping: Real,
    pub(crate) force: [Vec3; 4],
    pub(crate) energy: Real,
    pub(crate) dissipated: Real,
}

impl Hinge {
    /// Strain energy at the last update, J.
    pub fn strain_energy(&self) -> Real {
        self.energy
    }
    /// An unused storage slot.
    pub const EMPTY: Hinge = Hinge {
        nodes: [0; 4],
        rest: 0.0,
        stiffness: 0.0,
        damping: 0.0,
        force: [Vec3::ZERO; 4],
        energy: 0.0,
        dissipated: 0.0,
    };
}

/// The caller's memory for a world's membranes: `triangles` is the triangle capacity,
/// `hinges` at least [`hinges_for`] of it and `incidence` at least [`incidence_for`].
pub struct MembraneBuffers<'a> {
    /// Triangles.
    pub triangles: &'a mut [Triangle],
    /// Hinges.
    pub hinges: &'a mut [Hinge],
    /// Each node's membrane elements (the per-node gather of their forces).
    pub incidence: &'a mut [u32],
}

impl MembraneBuffers<'_> {
    /// No membranes.
    pub fn empty() -> MembraneBuffers<'static> {
        MembraneBuffers {
            triangles: &mut [],
            hinges: &mut [],
            incidence: &mut [],
        }
    }
}

/// A world's membranes: the buffers and how much of them is used.
pub(crate) struct Store<'a> {
    pub triangles: &'a mut [Triangle],
    pub hinges: &'a mut [Hinge],
    pub incidence: &'a mut [u32],
    pub n_triangles: usize,
    pub n_hinges: usize,
    /// Triangles `[0, hinged)` have their hinges.
    pub hinged: usize,
    /// Shape index of triangle 0 (triangles are the last shapes, in triangle order).
    pub first_shape: u32,
}

impl<'a> Store<'a> {
    pub fn new(b: MembraneBuffers<'a>) -> Self {
        Store {
            triangles: b.triangles,
            hinges: b.hinges,
            incidence: b.incidence,
            n_triangles: 0,
            n_hinges: 0,
            hinged: 0,
            first_shape: 0,
        }
    }
}

#[cfg(feature = "alloc")]
pub use heap::MembraneStorage;

#[cfg(feature = "alloc")]
mod heap {
    use super::*;
    use alloc::vec;
    use alloc::vec::Vec;

    /// Heap memory for `triangles` membrane triangles (allocated once, here).
    pub struct MembraneStorage {
        triangles: Vec<Triangle>,
        hinges: Vec<Hinge>,
        incidence: Vec<u32>,
    }

    impl MembraneStorage {
        /// Memory for up to `triangles` triangles.
        pub fn new(triangles: usize) -> Self {
            MembraneStorage {
                triangles: vec![Triangle::EMPTY; triangles],
                hinges: vec![Hinge::EMPTY; hinges_for(triangles)],
                incidence: vec![0; incidence_for(triangles)],
            }
        }
        /// Borrows the buffers for [`crate::World::attach_membranes`].
        pub fn buffers(&mut self) -> MembraneBuffers<'_> {
            MembraneBuffers {
                triangles: &mut self.triangles,
                hinges: &mut self.hinges,
                incidence: &mut self.incidence,
            }
        }
    }
}
