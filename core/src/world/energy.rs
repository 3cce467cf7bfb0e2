//! The energy accounts of a world, summed when asked, and the digest of its state.

use super::World;
use crate::bond::{state, BondLaw};
use crate::digest::Digest;
use crate::node::col;
use crate::real::{Quat, Real, Vec3};

/// Energy bookkeeping, J. [`Energy::balance`] is constant up to the integration error.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energy {
    /// Kinetic energy of free nodes (translation and rotation).
    pub kinetic: Real,
    /// Elastic energy in bonds.
    pub bond_strain: Real,
    /// Elastic energy in membrane triangles and hinges.
    pub membrane_strain: Real,
    /// Dissipated by membrane damping (cumulative).
    pub dissipated_membrane: Real,
    /// The ring loops' potential (`∫T dL`; a plastic loop's elastic part).
    pub loop_strain: Real,
    /// Elastic energy in contact springs.
    pub contact_strain: Real,
    /// Gravitational potential of free nodes (zero at the origin).
    pub gravitational: Real,
    /// Dissipated by contact damping, sliding and rolling slip (cumulative).
    pub dissipated_contact: Real,
    /// The sum of the negative steps of the contacts' total dissipation, sign turned
    /// (cumulative, ≥ 0): energy the contacts gave back beyond what they had stored, which
    /// exact contacts never do (a measure of the contact integration's error).
    pub created_contact: Real,
    /// Dissipated by bond damping (cumulative).
    pub dissipated_bond: Real,
    /// Dissipated by global damping (cumulative).
    pub dissipated_global: Real,
    /// Dissipated by local (non-viscous) damping (cumulative).
    pub dissipated_local: Real,
    /// Dissipated by plastic flow of brakes, beam hinges and plastic ring loops (cumulative).
    pub dissipated_plastic: Real,
    /// Strain energy that bonds and ring loops held when they broke, released with them
    /// (cumulative).
    pub dissipated_fracture: Real,
    /// Work done on the model by prescribed nodes, moving walls and applied loads (cumulative).
    pub boundary_work: Real,
}

impl Energy {
    /// Total dissipated energy.
    pub fn dissipated(&self) -> Real {
        self.dissipated_contact
            + self.dissipated_bond
            + self.dissipated_global
            + self.dissipated_local
            + self.dissipated_plastic
            + self.dissipated_fracture
            + self.dissipated_membrane
    }
    /// Mechanical energy plus everything dissipated minus the boundary work: conserved.
    pub fn balance(&self) -> Real {
        self.kinetic
            + self.bond_strain
            + self.contact_strain
            + self.membrane_strain
            + self.loop_strain
            + self.gravitational
            + self.dissipated()
            - self.boundary_work
    }
}

impl World<'_> {
    /// Kinetic energy of the nodes, J (translation and rotation; an O(nodes) pass, far
    /// cheaper than [`World::energy`], which also sums every bond's strain).
    pub fn kinetic_energy(&self) -> Real {
        let c = &self.nodes;
        (0..self.n_nodes)
            .map(|i| {
                let v = Vec3::from_array(c.get3(col::VEL, i));
                let w = Vec3::from_array(c.get3(col::SPIN, i));
                0.5 * c.get(col::MASS, i) * v.length_squared()
                    + 0.5 * c.get(col::INERTIA, i) * w.length_squared()
            })
            .sum()
    }

    /// Energy bookkeeping after the last step.
    ///
    /// Summed over nodes, bonds and pairs in index order when called (an O(n) pass; the
    /// bonds' strain energy is computed here from the deformation of their last update);
    /// each item keeps its own running totals of dissipation and boundary work.
    pub fn energy(&self) -> Energy {
        let g = self.params.gravity;
        let mut e = Energy {
            boundary_work: self.wall_work,
            dissipated_contact: self.contact_work_banked,
            created_contact: self.contact_created,
            ..Energy::default()
        };
        let c = &self.nodes;
        for (i, n) in self.info[..self.n_nodes].iter().enumerate() {
            let v = Vec3::from_array(c.get3(col::VEL, i));
            let w = Vec3::from_array(c.get3(col::SPIN, i));
            let (mass, inertia) = (c.get(col::MASS, i), c.get(col::INERTIA, i));
            e.kinetic += 0.5 * mass * v.length_squared() + 0.5 * inertia * w.length_squared();
            e.gravitational -= mass * g.dot(Vec3::from_array(c.get3(col::POS, i)));
            e.dissipated_global += c.get(col::DAMPING_WORK, i);
            e.dissipated_local += c.get(col::LOCAL_WORK, i);
            e.boundary_work += n.boundary_work;
        }
        let st = &self.bond_state;
        for (i, b) in self.bonds[..self.n_bonds].iter().enumerate() {
            e.dissipated_bond += st.get(state::DISSIPATED, i);
            e.dissipated_plastic += b.plastic_work;
            if b.broken && b.broken_at == self.steps {
                // In the step it broke in the bond still counts its strain (its loads acted in
                // that step); after that the strain is gone and `released` stands for it.
                e.bond_strain += b.released;
            } else if b.broken {
                e.dissipated_fracture += b.released;
            } else {
                e.bond_strain += b.strain_energy(&self.deformation(i));
            }
        }
        (e.membrane_strain, e.dissipated_membrane) = self.membrane_energy();
        let (loop_strain, loop_released, loop_plastic) = self.loop_energy();
        e.loop_strain = loop_strain;
        e.dissipated_fracture += loop_released;
        e.dissipated_plastic += loop_plastic;
        for p in self.pairs() {
            e.dissipated_contact += p.dissipated;
            if p.touching {
                e.contact_strain += p.history.energy;
            }
        }
        e
    }

    /// 64-bit digest of the bits of the whole state: time, every node's position, velocity,
    /// orientation and spin, every bond's state, every ring loop's, every wall's position,
    /// every contact's history.
    pub fn digest(&self) -> u64 {
        let mut d = Digest::new();
        d.u64(self.steps);
        d.real(self.time);
        let c = &self.nodes;
        for i in 0..self.n_nodes {
            let [x, y, z, w] = c.get4(col::ROT, i);
            d.vec3(Vec3::from_array(c.get3(col::POS, i)));
            d.vec3(Vec3::from_array(c.get3(col::VEL, i)));
            d.quat(Quat::from_xyzw(x, y, z, w));
            d.vec3(Vec3::from_array(c.get3(col::SPIN, i)));
        }
        for b in self.bonds() {
            d.u32(b.broken as u32);
            match b.law {
                BondLaw::Brake(br) => d.real(br.plastic_elongation),
                BondLaw::MeshWire(w) => d.real(w.plastic_elongation),
                BondLaw::Beam(bb) if bb.is_hinged() => {
                    d.vec3(bb.plastic_a);
                    d.vec3(bb.plastic_b);
                    // Hardening hinges only (the perfectly plastic hinges' digest is unchanged).
                    if bb.params.hinge_hardening > 0.0 {
                        d.real(bb.accumulated_a);
                        d.real(bb.accumulated_b);
                    }
                }
                _ => {}
            }
        }
        for lp in self.ring_loops() {
            d.u32(lp.broken as u32);
            if lp.law.is_plastic() {
                d.real(lp.reach);
            }
        }
        for w in self.walls() {
            d.vec3(w.point);
        }
        // Only touching pairs: which non-touching candidates the list holds depends on when
        // it was built, not on the state.
        for p in self.pairs().iter().filter(|p| p.touching) {
            d.u64(p.key());
            d.u32(p.touching as u32);
            d.vec3(p.history.tangential);
            d.vec3(p.history.rolling);
        }
        d.finish()
    }
}
