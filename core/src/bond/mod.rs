//! Bonds: the elastic (and breakable, or plastic) links between two nodes.
//!
//! * [`beam`]: the Timoshenko beam bond of the Edinburgh Bonded Particle Model (SPEC §3);
//! * [`parallel`]: the parallel bond of Potyondy and Cundall;
//! * [`brake`]: a brake element, axial with piecewise-linear plasticity;
//! * [`batch`]: elastic beam bonds four at a time, bit for bit the scalar update.
//!
//! All three measure their deformation in the co-rotated frame of [`corotated`]. A bond's
//! update is a pure function of its two nodes ([`Bond::compute`]) that writes the loads on its
//! ends into the bond; a second pass adds them to the nodes in bond order, so the update can be
//! split over threads without changing a bit.

pub mod batch;
pub mod beam;
pub mod brake;
pub mod corotated;
pub mod parallel;

use crate::body::Node;
use crate::real::{Quat, Real, Vec3};

pub use beam::{BeamBond, BeamParams};
pub use brake::{BrakeBond, BrakeParams};
pub use parallel::{ParallelBond, ParallelParams};

/// The law of a bond.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BondLaw {
    /// Timoshenko beam (EBPM).
    Beam(BeamBond),
    /// Potyondy–Cundall parallel bond.
    Parallel(ParallelBond),
    /// Brake element.
    Brake(BrakeBond),
}

/// Loads a bond applies to its two nodes (world frame) and the local resultants that breakage
/// criteria and instruments read.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BondLoads {
    /// Force on node a, N.
    pub force_a: Vec3,
    /// Torque on node a, N·m.
    pub torque_a: Vec3,
    /// Force on node b, N.
    pub force_b: Vec3,
    /// Torque on node b, N·m.
    pub torque_b: Vec3,
    /// Elastic axial force, tension positive, N.
    pub axial: Real,
    /// Magnitude of the elastic transverse (shear) force, N.
    pub shear: Real,
    /// Elastic twisting moment, N·m.
    pub twist: Real,
    /// Magnitude of the elastic bending moment at end a, N·m.
    pub bending_a: Real,
    /// Magnitude of the elastic bending moment at end b, N·m.
    pub bending_b: Real,
    /// Elastic strain energy, J.
    pub strain_energy: Real,
    /// Power dissipated by bond damping (≥ 0), W.
    pub damping_power: Real,
    /// Energy dissipated by plastic flow in this update (≥ 0), J.
    pub plastic_work: Real,
    /// The breakage criterion was met in this update.
    pub breaks: bool,
}

/// A bond between nodes `a` and `b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bond {
    /// First node.
    pub a: u32,
    /// Second node.
    pub b: u32,
    /// Length when made, m.
    pub rest_length: Real,
    /// Orientation of the bond frame relative to node a when made.
    pub ref_a: Quat,
    /// Orientation of the bond frame relative to node b when made.
    pub ref_b: Quat,
    /// The law.
    pub law: BondLaw,
    /// Radius of the contact capsule along the bond (wire contact), or 0 for none, m.
    pub capsule_radius: Real,
    /// Contact material of the capsule.
    pub material: u8,
    /// Broken bonds carry no load and no capsule.
    pub broken: bool,
    /// Result of the last update.
    pub loads: BondLoads,
    /// Energy the bond's damping has dissipated since the start, J.
    pub(crate) damping_work: Real,
    /// Energy the bond's plastic flow has dissipated since the start, J.
    pub(crate) plastic_work: Real,
    /// Strain energy the bond held in the step it broke, J (0 while intact).
    pub(crate) released: Real,
}

impl Bond {
    /// An unused storage slot.
    pub const EMPTY: Bond = Bond {
        a: 0,
        b: 0,
        rest_length: 0.0,
        ref_a: Quat::IDENTITY,
        ref_b: Quat::IDENTITY,
        law: BondLaw::Brake(BrakeBond::EMPTY),
        capsule_radius: 0.0,
        material: 0,
        broken: false,
        loads: BondLoads {
            force_a: Vec3::ZERO,
            torque_a: Vec3::ZERO,
            force_b: Vec3::ZERO,
            torque_b: Vec3::ZERO,
            axial: 0.0,
            shear: 0.0,
            twist: 0.0,
            bending_a: 0.0,
            bending_b: 0.0,
            strain_energy: 0.0,
            damping_power: 0.0,
            plastic_work: 0.0,
            breaks: false,
        },
        damping_work: 0.0,
        plastic_work: 0.0,
        released: 0.0,
    };

    /// Computes the loads of the bond from its nodes and stores them in `self.loads`
    /// (state of plastic laws advances here: call once per step).
    #[inline]
    pub fn compute(&mut self, a: &Node, b: &Node) {
        if self.broken {
            self.loads = BondLoads::default();
            return;
        }
        let def = corotated::deformation(a, b, self.ref_a, self.ref_b, self.rest_length);
        let rates = corotated::rates(a, b, &def);
        let local = match &mut self.law {
            BondLaw::Beam(beam) => beam.loads(&def, &rates),
            BondLaw::Parallel(pb) => pb.loads(&def, &rates),
            BondLaw::Brake(br) => br.loads(&def, &rates),
        };
        self.loads = local.finish(&def, &rates);
    }

    /// How near its last loads bring an intact beam bond to breaking
    /// ([`BeamBond::utilisation`]); `None` for a broken bond or another law.
    pub fn utilisation(&self) -> Option<Real> {
        match &self.law {
            BondLaw::Beam(beam) if !self.broken => Some(beam.utilisation(&self.loads)),
            _ => None,
        }
    }

    /// True if this bond's stiffness, seen from its nodes, is a contact-capsule segment.
    #[inline]
    pub fn is_segment(&self) -> bool {
        !self.broken && self.capsule_radius > 0.0
    }
}

/// What a law computes, in the co-rotated frame: end loads `[F_a, M_a, F_b, M_b]` of its
/// elastic part and of its damping part (with `F_a = −F_b` in both), and the resultants.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct LocalLoads {
    pub elastic: [Vec3; 4],
    pub damping: [Vec3; 4],
    pub out: BondLoads,
}

impl LocalLoads {
    /// Finishes the loads: damping power from the local velocities, then the world loads
    /// (three rotations: `F_a = −F_b` is exact in floating point).
    #[inline]
    pub(crate) fn finish(
        self,
        def: &corotated::Deformation,
        rates: &corotated::Rates,
    ) -> BondLoads {
        let (e, d) = (self.elastic, self.damping);
        let mut out = self.out;
        out.damping_power = -(d[2].dot(rates.dv) + d[1].dot(rates.wa) + d[3].dot(rates.wb));
        let fb = def.rot * (e[2] + d[2]);
        out.force_b = fb;
        out.force_a = -fb;
        out.torque_a = def.rot * (e[1] + d[1]);
        out.torque_b = def.rot * (e[3] + d[3]);
        out
    }
}
