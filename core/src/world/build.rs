//! Building a world: materials, nodes, walls and bonds, each checked as it is added.

use super::{full, BondSpec, Params, World, MAX_MATERIALS, MAX_OVERRIDES};
use crate::bond::{BeamBond, Bond, BondLaw, BrakeBond, MeshWireBond, ParallelBond};
use crate::contact::{Material, PairOverride};
use crate::error::{Error, Result, Store};
use crate::node::{Node, NodeInfo};
use crate::num::Q4;
use crate::real::{Quat, Real, Vec3};
use crate::wall::Wall;

impl World<'_> {
    /// Adds a contact material; returns its index.
    pub fn add_material(&mut self, material: Material) -> Result<u8> {
        check_positive("material.young", material.young)?;
        check_range(
            "material.poisson",
            material.poisson,
            -1.0,
            0.5,
            "must be -1 to 0.5",
        )?;
        check_non_negative("material.friction", material.friction)?;
        check_range(
            "material.restitution",
            material.restitution,
            1e-6,
            1.0,
            "must be 1e-6 to 1",
        )?;
        check_non_negative("material.rolling", material.rolling)?;
        let idx = self.materials.len() as u8;
        self.materials
            .push(material)
            .map_err(|_| full(Store::Materials, MAX_MATERIALS))?;
        self.prepared = false;
        Ok(idx)
    }

    /// Sets measured friction, restitution and rolling resistance for a pair of materials.
    pub fn set_pair(&mut self, over: PairOverride) -> Result<()> {
        check_non_negative("pair.friction", over.friction)?;
        check_range(
            "pair.restitution",
            over.restitution,
            1e-6,
            1.0,
            "must be 1e-6 to 1",
        )?;
        self.overrides
            .push(over)
            .map_err(|_| full(Store::Materials, MAX_OVERRIDES))?;
        self.prepared = false;
        Ok(())
    }

    /// Adds a node; returns its index.
    pub fn add_node(&mut self, node: Node) -> Result<u32> {
        super::prepare::check_node(&node)?;
        let i = self.n_nodes;
        if i >= self.info.len() {
            return Err(full(Store::Nodes, self.info.len()));
        }
        self.info[i] = NodeInfo::of(&node);
        self.write_node(i, &node);
        self.n_nodes += 1;
        self.prepared = false;
        Ok(i as u32)
    }

    /// Sets node `i`'s applied force (a load that changes as the run goes, e.g. a follower
    /// pressure), without preparing the model again; its work is boundary work.
    pub fn set_applied_force(&mut self, i: usize, force: Vec3) -> Result<()> {
        if i >= self.n_nodes || !force.is_finite() {
            return Err(Error::InvalidIndex {
                what: "node (or non-finite force)",
                index: i as u32,
            });
        }
        let n = &mut self.info[i];
        n.applied_force = force;
        n.pass |= crate::node::pass::BOUNDARY;
        // A boundary node takes the single path of the node pass.
        self.nodes.set(
            crate::node::col::CHAIN,
            i,
            crate::node::col::IRREGULAR as Real,
        );
        Ok(())
    }

    /// Adds a wall; returns its index.
    pub fn add_wall(&mut self, wall: Wall) -> Result<u32> {
        if !wall.normal.is_finite() || !wall.point.is_finite() {
            return Err(Error::InvalidParameter {
                name: "wall.normal",
                value: Real::NAN,
                constraint: "must be finite, as must wall.point",
            });
        }
        let cap = self.walls.len();
        let slot = self
            .walls
            .get_mut(self.n_walls)
            .ok_or(full(Store::Walls, cap))?;
        *slot = wall;
        self.n_walls += 1;
        self.prepared = false;
        Ok(self.n_walls as u32 - 1)
    }

    /// Bonds nodes `a` and `b` in their current configuration (rest length and end
    /// orientations are taken now). A `capsule_radius > 0` makes the bond a contact segment
    /// of that radius and `material`.
    pub fn add_bond(
        &mut self,
        a: u32,
        b: u32,
        spec: BondSpec,
        capsule_radius: Real,
        material: u8,
    ) -> Result<u32> {
        let n = self.n_nodes as u32;
        for idx in [a, b] {
            if idx >= n {
                return Err(Error::InvalidIndex {
                    what: "node",
                    index: idx,
                });
            }
        }
        let (na, nb) = (self.node(a as usize), self.node(b as usize));
        let (ref_a, ref_b, l0) = make_reference(&na, &nb).ok_or(Error::InvalidParameter {
            name: "bond.length",
            value: 0.0,
            constraint: "must be > 0 (the bond's two nodes are at the same point)",
        })?;
        let m_red = reduced_mass(&na, &nb);
        let law = match spec {
            BondSpec::Beam(p) => {
                check_positive("beam.young", p.young)?;
                check_positive("beam.shear_modulus", p.shear_modulus)?;
                check_positive("beam.radius", p.radius)?;
                check_positive("beam.shear_coefficient", p.shear_coefficient)?;
                check_non_negative("beam.damping_ratio", p.damping_ratio)?;
                // Above 1: a calibrated element stiffer in bending than its circle (the coarse ring).
                check_range(
                    "beam.bending_scale",
                    p.bending_scale,
                    1e-9,
                    1e3,
                    "must be 1e-9 to 1000",
                )?;
                check_non_negative("beam.hinge_hardening", p.hinge_hardening)?;
                BondLaw::Beam(BeamBond::new(p, l0, m_red))
            }
            BondSpec::Parallel(p) => {
                check_positive("parallel.normal_stiffness", p.normal_stiffness)?;
                check_positive("parallel.shear_stiffness", p.shear_stiffness)?;
                check_positive("parallel.radius_multiplier", p.radius_multiplier)?;
                check_positive("parallel.node_radius", na.radius.min(nb.radius))?;
                BondLaw::Parallel(ParallelBond::new(p, na.radius, nb.radius, l0, m_red))
            }
            BondSpec::Brake(p) => {
                check_positive("brake.k1", p.k1)?;
                check_range(
                    "brake.k2",
                    p.k2,
                    0.0,
                    p.k1 * (1.0 - 1e-9),
                    "must be ≥ 0 and below brake.k1",
                )?;
                check_positive("brake.activation_force", p.activation_force)?;
                BondLaw::Brake(BrakeBond::new(p, m_red))
            }
            BondSpec::MeshWire(p) => {
                check_positive("mesh_wire.young", p.young)?;
                check_positive("mesh_wire.radius", p.radius)?;
                check_positive("mesh_wire.strands", p.strands)?;
                check_positive("mesh_wire.yield_force", p.yield_force)?;
                check_range(
                    "mesh_wire.hardening_ratio",
                    p.hardening_ratio,
                    0.0,
                    0.999,
                    "must be 0 to 0.999",
                )?;
                check_range(
                    "mesh_wire.plateau_force",
                    p.plateau_force,
                    p.yield_force,
                    Real::MAX,
                    "must be finite and at least mesh_wire.yield_force",
                )?;
                check_range(
                    "mesh_wire.bending_scale",
                    p.bending_scale,
                    0.0,
                    1e6,
                    "must be 0 to 1e6",
                )?;
                check_non_negative("mesh_wire.damping_ratio", p.damping_ratio)?;
                BondLaw::MeshWire(MeshWireBond::new(p, l0, m_red))
            }
        };
        check_non_negative("bond.capsule_radius", capsule_radius)?;
        let cap = self.bonds.len();
        let slot = self
            .bonds
            .get_mut(self.n_bonds)
            .ok_or(full(Store::Bonds, cap))?;
        *slot = Bond {
            a,
            b,
            rest_length: l0,
            ref_a,
            ref_b,
            law,
            capsule_radius,
            material,
            ..Bond::EMPTY
        };
        self.n_bonds += 1;
        self.prepared = false;
        Ok(self.n_bonds as u32 - 1)
    }

    /// Replaces the run parameters (checked again before the next step).
    pub fn set_params(&mut self, params: Params) {
        self.params = params;
        self.prepared = false;
    }
}

/// The reference orientations of the ends for a bond made now between `a` and `b`
/// (returns `(ref_a, ref_b, L0)`), or `None` if the nodes coincide. The bond's frame has its
/// x axis on the chord.
pub fn make_reference(a: &Node, b: &Node) -> Option<(Quat, Quat, Real)> {
    let d = b.pos - a.pos;
    let len = d.length();
    if !(len > 0.0) {
        return None;
    }
    let frame0 = crate::rotation::rotation_arc(Vec3::X, d / len);
    let rel = |q: Quat| snap(Q4::from_quat(q).conj_mul(Q4::from_quat(frame0)).quat());
    Some((rel(a.rot), rel(b.rot), len))
}

/// The identity if `q` is within rounding of it (a node whose frame is the bond's, as the
/// model builders lay wire nodes: its bonds then skip a quaternion product every step).
fn snap(q: Quat) -> Quat {
    let tiny = 8.0 * crate::real::EPS;
    if q.x.abs() <= tiny && q.y.abs() <= tiny && q.z.abs() <= tiny && (q.w - 1.0).abs() <= tiny {
        Quat::IDENTITY
    } else {
        q
    }
}

fn reduced_mass(a: &Node, b: &Node) -> Real {
    match (a.is_free(), b.is_free()) {
        (true, true) => a.mass * b.mass / (a.mass + b.mass),
        (true, false) => a.mass,
        (false, true) => b.mass,
        (false, false) => a.mass.min(b.mass),
    }
}

pub(super) fn check_positive(name: &'static str, value: Real) -> Result<()> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(Error::InvalidParameter {
            name,
            value,
            constraint: "must be finite and > 0",
        })
    }
}

pub(super) fn check_non_negative(name: &'static str, value: Real) -> Result<()> {
    check_range(name, value, 0.0, Real::MAX, "must be finite and ≥ 0")
}

/// `lo <= value <= hi`, else the error with `constraint` (which states the range).
pub(super) fn check_range(
    name: &'static str,
    value: Real,
    lo: Real,
    hi: Real,
    constraint: &'static str,
) -> Result<()> {
    if value >= lo && value <= hi {
        Ok(())
    } else {
        Err(Error::InvalidParameter {
            name,
            value,
            constraint,
        })
    }
}

pub(super) fn check_material(index: u8, count: usize) -> Result<()> {
    if (index as usize) < count {
        Ok(())
    } else {
        Err(Error::InvalidIndex {
            what: "material",
            index: index as u32,
        })
    }
}
