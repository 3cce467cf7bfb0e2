//! The in-plane calibration rigs of the DT mesh (SPEC §6, issue 20): constant-width tensile
//! tests along the pattern (u, K1) and across it (v, K2), and a shear test (K_shear).
//!
//! A panel without selvedge lies in the plane z = 0 (u along x, v along y), its corner
//! (0, 0) at the origin. Two opposite edges are clamped: every edge node of one is fixed,
//! every edge node of the other moves at the pull speed (the tensile tests: away from the
//! fixed clamp; the shear test: along the clamp), so the clamps keep their width. The nodes
//! of the two side edges follow the clamps' affine field: a node at a distance `s` from the
//! fixed clamp moves at `v·s/L0`. In the tensile tests that holds the width constant along
//! the whole specimen (uniaxial strain: the hexagons cannot narrow, which would let a
//! pin-jointed lattice stretch without stretching its wires); in the shear test it is a
//! uniform simple shear (a rail shear whose free edges are guided, so that the square
//! specimen has no stress-free edges). Every boundary node's motion is prescribed, so the
//! stiffness the host measures from the work of the rig is the mesh's own (kinematic
//! boundary conditions: it converges from above as the specimen grows).

use super::mesh::{add_mesh, MeshIndex, MeshParams};
use super::Axes;
use crate::contact::Material;
use crate::error::{Error, Result};
use crate::node::Motion;
use crate::real::{Real, Vec3};
use crate::storage::Capacity;
use crate::world::{Params, World};
use serde::{Deserialize, Serialize};

/// Which rig.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MeshRig {
    /// Tensile along the pattern (the twists, u): K1.
    Along,
    /// Tensile across the pattern (v): K2.
    Across,
    /// Rail shear: clamps along u, one moved along u: K_shear.
    Shear,
}

/// Parameters of a calibration rig.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeshRigParams {
    /// The specimen (default 1 m × 1 m, no selvedge).
    pub mesh: MeshParams,
    /// The rig (`mesh_tensile`: `along` or `across`; `mesh_shear` uses `shear`).
    pub direction: MeshRig,
    /// Clamp speed, m/s.
    pub pull_speed_mps: Real,
    /// Clamp travel, m.
    pub pull_m: Real,
    /// Global damping, 1/s.
    pub global_damping_per_s: Real,
    /// Local damping coefficient α, 0 ≤ α < 1 ([`crate::world::Params::local_damping`]).
    pub local_damping: Real,
}

impl Default for MeshRigParams {
    fn default() -> Self {
        MeshRigParams {
            mesh: MeshParams {
                length_m: 1.0,
                width_m: 1.0,
                selvedge: false,
                ..MeshParams::default()
            },
            direction: MeshRig::Along,
            pull_speed_mps: 0.01,
            pull_m: 0.002,
            global_damping_per_s: 20.0,
            local_damping: 0.0,
        }
    }
}

/// Where the parts of a rig are.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigLayout {
    /// The specimen.
    pub mesh: MeshIndex,
    /// The fixed clamp's edge ([`super::mesh::MeshGeometry::edge`]).
    pub fixed_edge: u32,
    /// The moving clamp's edge.
    pub moving_edge: u32,
    /// The moving clamp's direction (unit).
    pub direction: Vec3,
    /// Clamp length w, m.
    pub clamp_length: Real,
    /// Distance between the clamps L0, m.
    pub gauge: Real,
    /// The axis from the fixed clamp to the moving one (unit).
    pub gauge_axis: Vec3,
}

/// Capacity that fits a rig.
pub fn capacity(p: &MeshRigParams) -> Result<Capacity> {
    let g = super::mesh::MeshGeometry::of(&p.mesh)?;
    let nodes = g.nodes() as usize;
    Ok(Capacity {
        nodes,
        bonds: 3 * nodes,
        walls: 0,
        shapes: 3 * nodes,
        pairs: 8 * nodes,
    })
}

/// The run parameters of a rig at a time step `dt`: no gravity, the rig's global damping,
/// contacts slow (the wires barely touch).
pub fn params(p: &MeshRigParams, dt: Real) -> Params {
    let mut q = Params::new(dt);
    q.gravity = Vec3::ZERO;
    q.global_damping = p.global_damping_per_s;
    q.local_damping = p.local_damping;
    q.max_contact_speed = 1.0;
    q
}

/// Builds a rig (the edges' motions set; the moving clamp at the pull speed).
pub fn build(world: &mut World<'_>, p: &MeshRigParams) -> Result<RigLayout> {
    for (name, value) in [("pull_speed_mps", p.pull_speed_mps), ("pull_m", p.pull_m)] {
        if !(value > 0.0) {
            return Err(Error::InvalidParameter {
                name,
                value,
                constraint: "must be > 0",
            });
        }
    }
    let steel = world.add_material(Material::hertz(2.0e11, 0.3, 0.2, 0.5))?;
    let mesh = add_mesh(world, Vec3::ZERO, &Axes::WORLD, &p.mesh, steel)?;
    let g = mesh.geometry;
    let (fixed_edge, moving_edge, direction, clamp_length, gauge) = match p.direction {
        MeshRig::Along => (0, 1, Vec3::X, g.width(), g.length()),
        MeshRig::Across => (2, 3, Vec3::Y, g.length(), g.width()),
        MeshRig::Shear => (2, 3, Vec3::X, g.length(), g.width()),
    };
    let v = direction * p.pull_speed_mps;
    for (edge, motion) in [
        (fixed_edge, Motion::Fixed),
        (
            moving_edge,
            Motion::Prescribed {
                velocity: [v.x, v.y, v.z],
                angular_velocity: [0.0; 3],
            },
        ),
    ] {
        let mut err = Ok(());
        g.edge(edge, |n| {
            if err.is_ok() {
                err = world.edit_node((mesh.first_node + n) as usize, |node| node.motion = motion);
            }
        });
        err?;
    }
    // The two side edges follow the affine field of the clamps' motion: a node at a distance
    // `s` from the fixed clamp moves at `v·s/L0` (uniform stretch; uniform simple shear).
    let (lateral, gauge_axis) = match p.direction {
        MeshRig::Along => ([2, 3], Vec3::X),
        MeshRig::Across | MeshRig::Shear => ([0, 1], Vec3::Y),
    };
    for edge in lateral {
        let mut err = Ok(());
        g.edge(edge, |n| {
            let i = (mesh.first_node + n) as usize;
            let vs = v * (world.position(i).dot(gauge_axis) / gauge);
            if err.is_ok() {
                err = world.edit_node(i, |node| {
                    node.motion = Motion::Prescribed {
                        velocity: [vs.x, vs.y, vs.z],
                        angular_velocity: [0.0; 3],
                    }
                });
            }
        });
        err?;
    }
    Ok(RigLayout {
        mesh,
        fixed_edge,
        moving_edge,
        direction,
        clamp_length,
        gauge,
        gauge_axis,
    })
}

/// Parameters of the rail shear test (`mesh_shear`): the rig of [`MeshRigParams`] with the
/// moving clamp sliding along the pattern.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeshShearParams {
    /// The specimen (default 1 m × 1 m, no selvedge).
    pub mesh: MeshParams,
    /// Rail speed, m/s.
    pub shear_speed_mps: Real,
    /// Rail travel, m.
    pub shear_m: Real,
    /// Global damping, 1/s.
    pub global_damping_per_s: Real,
    /// Local damping coefficient α, 0 ≤ α < 1 ([`crate::world::Params::local_damping`]).
    pub local_damping: Real,
}

impl Default for MeshShearParams {
    fn default() -> Self {
        let r = MeshRigParams::default();
        MeshShearParams {
            mesh: r.mesh,
            shear_speed_mps: r.pull_speed_mps,
            shear_m: r.pull_m,
            global_damping_per_s: r.global_damping_per_s,
            local_damping: r.local_damping,
        }
    }
}

impl MeshShearParams {
    /// The rig's parameters.
    pub fn rig(&self) -> MeshRigParams {
        MeshRigParams {
            mesh: self.mesh,
            direction: MeshRig::Shear,
            pull_speed_mps: self.shear_speed_mps,
            pull_m: self.shear_m,
            global_damping_per_s: self.global_damping_per_s,
            local_damping: self.local_damping,
        }
    }
}
