//! Bonds: the elastic (and breakable, or plastic) links between two nodes.
//!
//! * [`beam`]: the Timoshenko beam bond of the Edinburgh Bonded Particle Model (SPEC §3);
//! * [`parallel`]: the parallel bond of Potyondy and Cundall;
//! * [`brake`]: a brake element, axial with piecewise-linear plasticity;
//! * [`mesh_wire`]: a wire piece of a wire mesh, tension-only, elasto-plastic to a plateau;
//! * [`frame`]: the co-rotated frame all three measure their deformation in;
//! * [`lanes`]: the bond stage of a step, beam bonds and mesh wires four at a time.
//!
//! A bond is stored in two parts: its record ([`Bond`]: ends, law, plastic state, strength),
//! which the caller reads, and its hot columns in caller storage ([`param`] for the constants
//! the update reads, [`state`] for what it writes: its loads, its last deformation and its
//! damping account). A bond's update is a pure function of its two nodes and its own state,
//! so the stage can be split over threads without changing a bit; each node then reads its
//! bonds' loads itself, in bond order.

pub mod beam;
pub mod brake;
pub mod frame;
pub(crate) mod lanes;
pub mod mesh_wire;
pub mod parallel;

use crate::node::Node;
use crate::num::{Q4, V3};
use crate::real::{m, Quat, Real, Vec3};
use beam::{BeamUpdate, Deformation};

pub use beam::{BeamBond, BeamParams};
pub use brake::{BrakeBond, BrakeParams};
pub use mesh_wire::{MeshWireBond, MeshWireParams};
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
    /// Wire-mesh wire piece.
    MeshWire(MeshWireBond),
}

/// The loads of a bond and the local resultants that breakage criteria and instruments read
/// ([`crate::World::bond_loads`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BondLoads {
    /// Force on node a (elastic and damping), N.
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
    /// Energy dissipated by plastic flow in the last update (≥ 0), J.
    pub plastic_work: Real,
    /// The breakage criterion was met in the last update.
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
    /// The law, with its plastic state.
    pub law: BondLaw,
    /// Radius of the contact capsule along the bond (wire contact), or 0 for none, m.
    pub capsule_radius: Real,
    /// Contact material of the capsule.
    pub material: u8,
    /// Broken bonds carry no load and no capsule.
    pub broken: bool,
    /// Contact group of the capsule, or 0 for none: capsules of one non-zero group never
    /// touch each other (the strands of one coarse ring, whose contact is the ring law's own
    /// geometry).
    pub group: u32,
    /// The breakage criterion was met in the last update (the bond breaks at its end).
    pub(crate) breaking: bool,
    /// Energy plastic flow dissipated in the last update, J.
    pub(crate) last_plastic_work: Real,
    /// Energy the bond's plastic flow has dissipated since the start, J.
    pub(crate) plastic_work: Real,
    /// Strain energy the bond held in the step it broke, J (0 while intact).
    pub(crate) released: Real,
    /// The step count at the end of the step it broke in (valid once broken).
    pub(crate) broken_at: u64,
}

/// Column indices of a bond's constants ([`crate::storage::Buffers::bond_params`]), filled
/// from its record when the model is prepared.
pub mod param {
    /// Reference orientation of the frame relative to node a (x, y, z, w).
    pub const REF_A: usize = 0;
    /// Reference orientation relative to node b.
    pub const REF_B: usize = 4;
    /// Rest length, m.
    pub const REST_LENGTH: usize = 8;
    /// Axial stiffness, N/m (a mesh wire's elastic `EA/L0`: its beam part has none, and the
    /// stiffness only damps its axial rate).
    pub const K_AXIAL: usize = 9;
    /// Torsional stiffness, N·m/rad.
    pub const K_TWIST: usize = 10;
    /// Direct bending stiffness, N·m/rad.
    pub const K_DIRECT: usize = 11;
    /// Carry-over bending stiffness, N·m/rad.
    pub const K_CARRY: usize = 12;
    /// Damping coefficient over the time step, β/dt.
    pub const BETA_DT: usize = 13;
    /// 1/A, 1/m².
    pub const INV_AREA: usize = 14;
    /// r/I of the tension criterion (0: axial failure only), 1/m³.
    pub const R_OVER_I: usize = 15;
    /// 1/σ_T, 1/Pa (0: unbreakable).
    pub const INV_TENSILE: usize = 16;
    /// 1/τ, 1/Pa (0: unbreakable in shear).
    pub const INV_SHEAR: usize = 17;
    /// What computes the bond ([`super::kind`]).
    pub const KIND: usize = 18;
    /// 1 if the frame's reference relative to node a is the identity (the node's frame is
    /// the bond's: the update skips a quaternion product), else 0.
    pub const ALIGNED: usize = 19;
    /// Number of columns.
    pub const COUNT: usize = 20;
}

/// Column indices of a bond's state ([`crate::storage::Buffers::bond_state`]).
pub mod state {
    /// Stretch at the last update, m.
    pub const STRETCH: usize = 0;
    /// End a's rotation measure at the last update.
    pub const THETA_A: usize = 1;
    /// End b's rotation measure at the last update.
    pub const THETA_B: usize = 4;
    /// Force on node b (world), N.
    pub const FORCE_B: usize = 7;
    /// Torque on node a (world), N·m.
    pub const TORQUE_A: usize = 10;
    /// Torque on node b (world), N·m.
    pub const TORQUE_B: usize = 13;
    /// Elastic axial force, N.
    pub const AXIAL: usize = 16;
    /// Energy damping has dissipated since the start, J.
    pub const DISSIPATED: usize = 17;
    /// Utilisation of the breakage criterion at the last update (1 or more breaks).
    pub const UTILISATION: usize = 18;
    /// Number of columns.
    pub const COUNT: usize = 19;
}

/// Values of the [`param::KIND`] column.
pub mod kind {
    /// An elastic beam: the lane kernel.
    pub const BEAM: f64 = 0.0;
    /// A beam with plastic hinges: the lane kernel, the hinges' flow lane by lane.
    pub const HINGED_BEAM: f64 = 1.0;
    /// A parallel bond or a brake: the scalar path.
    pub const OTHER: f64 = 2.0;
    /// Broken: no update.
    pub const BROKEN: f64 = 3.0;
    /// A mesh wire: the lane kernel's frame and bending, the axial law lane by lane.
    pub const MESH_WIRE: f64 = 4.0;
}

/// One bond's end kinematics.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Ends {
    pub pa: V3<Real>,
    pub pb: V3<Real>,
    pub qa: Q4<Real>,
    pub qb: Q4<Real>,
}

impl Ends {
    pub(crate) fn of(a: &Node, b: &Node) -> Ends {
        Ends {
            pa: V3::from_vec(a.pos),
            pb: V3::from_vec(b.pos),
            qa: Q4::from_quat(a.rot),
            qb: Q4::from_quat(b.rot),
        }
    }
}

/// What one bond's update gives the step: its loads, its new deformation (for the next
/// rate) and the plastic work of this update.
pub(crate) struct Updated {
    pub loads: BeamUpdate<Real>,
    pub now: Deformation<Real>,
    pub plastic_work: Real,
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
        group: 0,
        breaking: false,
        last_plastic_work: 0.0,
        plastic_work: 0.0,
        released: 0.0,
        broken_at: 0,
    };

    /// True if this bond's stiffness, seen from its nodes, is a contact-capsule segment.
    #[inline]
    pub fn is_segment(&self) -> bool {
        !self.broken && self.capsule_radius > 0.0
    }

    /// The value of the [`param::KIND`] column.
    pub(crate) fn kind(&self) -> Real {
        match self.law {
            _ if self.broken => kind::BROKEN as Real,
            BondLaw::Beam(b) if b.is_hinged() => kind::HINGED_BEAM as Real,
            BondLaw::Beam(_) => kind::BEAM as Real,
            BondLaw::MeshWire(_) => kind::MESH_WIRE as Real,
            _ => kind::OTHER as Real,
        }
    }

    /// Updates the bond (any law) from its ends: the same operations as the lane kernel on
    /// a beam or a mesh wire. `prev` is the last update's deformation (`None`: no damping
    /// rate), `beta_dt` the damping coefficient over the time step. Advances the plastic
    /// state.
    pub(crate) fn update(
        &mut self,
        ends: &Ends,
        prev: Option<&Deformation<Real>>,
        beta_dt: Real,
    ) -> Updated {
        let fa = if self.ref_a == Quat::IDENTITY {
            ends.qa
        } else {
            ends.qa.times(Q4::from_quat(self.ref_a))
        };
        let fb = ends.qb.times(Q4::from_quat(self.ref_b));
        let fr = frame::measure(ends.pa, ends.pb, fa, fb);
        let now = Deformation {
            stretch: fr.length - self.rest_length,
            theta_a: fr.theta_a(),
            theta_b: fr.theta_b(),
        };
        let prev = prev.unwrap_or(&now);
        match &mut self.law {
            BondLaw::Beam(beam) => {
                let (mut ta, mut tb, mut work) = (now.theta_a, now.theta_b, 0.0);
                if beam.is_hinged() {
                    let (a, b, w) = beam.flow(
                        now.theta_a.vec() - beam.plastic_a,
                        now.theta_b.vec() - beam.plastic_b,
                    );
                    (ta, tb, work) = (V3::from_vec(a), V3::from_vec(b), w);
                }
                let loads = beam::update(
                    &fr,
                    &beam.stiffness(),
                    &beam.strength(),
                    &now,
                    (ta, tb),
                    prev,
                    beta_dt,
                );
                Updated {
                    loads,
                    now,
                    plastic_work: work,
                }
            }
            BondLaw::Parallel(pb) => Updated {
                loads: pb.update(&fr, &now, prev, beta_dt),
                now,
                plastic_work: 0.0,
            },
            BondLaw::Brake(br) => {
                let (loads, work) = br.update(&fr, &now, prev, beta_dt);
                Updated {
                    loads,
                    now,
                    plastic_work: work,
                }
            }
            BondLaw::MeshWire(wire) => {
                let (loads, work) = wire.update(&fr, &now, prev, beta_dt);
                Updated {
                    loads,
                    now,
                    plastic_work: work,
                }
            }
        }
    }

    /// The resultants of an elastic deformation `now` of this bond (its record's plastic
    /// state taken off): axial, shear, twist, bending moments and strain energy; the forces
    /// are left zero (the caller fills them from the bond's state).
    pub(crate) fn resultants(&self, now: &Deformation<Real>) -> BondLoads {
        match &self.law {
            BondLaw::Beam(beam) => {
                let ta = now.theta_a - V3::from_vec(beam.plastic_a);
                let tb = now.theta_b - V3::from_vec(beam.plastic_b);
                let k = beam.stiffness();
                let (n, ga, gb) = k.gradients(now.stretch, ta, tb);
                let half = |t: V3<Real>| t.scale(0.5);
                let w = |t: V3<Real>| {
                    let h = half(t);
                    m::sqrt((1.0 - h.dot(h)).max(0.0))
                };
                let ma = frame::moment(half(now.theta_a), w(now.theta_a), ga);
                let mb = frame::moment(half(now.theta_b), w(now.theta_b), gb);
                let length = self.rest_length + now.stretch;
                let [fb, la, lb] = frame::end_loads(n, ma, mb, 1.0 / length);
                BondLoads {
                    axial: n,
                    shear: m::sqrt(fb.y * fb.y + fb.z * fb.z),
                    twist: la.x,
                    bending_a: m::sqrt(la.y * la.y + la.z * la.z),
                    bending_b: m::sqrt(lb.y * lb.y + lb.z * lb.z),
                    strain_energy: k.energy(now.stretch, ta, tb),
                    ..BondLoads::default()
                }
            }
            BondLaw::Parallel(pb) => pb.resultants(now),
            BondLaw::Brake(br) => br.resultants(now),
            BondLaw::MeshWire(w) => w.resultants(now),
        }
    }

    /// The elastic strain energy of a deformation `now` of this bond, J.
    pub(crate) fn strain_energy(&self, now: &Deformation<Real>) -> Real {
        match &self.law {
            BondLaw::Beam(beam) => {
                let ta = now.theta_a - V3::from_vec(beam.plastic_a);
                let tb = now.theta_b - V3::from_vec(beam.plastic_b);
                beam.stiffness().energy(now.stretch, ta, tb)
            }
            _ => self.resultants(now).strain_energy,
        }
    }

    /// The loads of this bond between nodes `a` and `b` in their present state, as one
    /// update would compute them without a damping rate; advances the plastic state (call
    /// once per configuration). A single-bond probe for tests and analyses; the step uses the
    /// same operations.
    pub fn compute(&mut self, a: &Node, b: &Node) -> BondLoads {
        if self.broken {
            return BondLoads::default();
        }
        let up = self.update(&Ends::of(a, b), None, 0.0);
        let mut out = self.resultants(&up.now);
        out.force_b = up.loads.force_b.vec();
        out.force_a = -out.force_b;
        out.torque_a = up.loads.torque_a.vec();
        out.torque_b = up.loads.torque_b.vec();
        out.plastic_work = up.plastic_work;
        out.breaks = up.loads.breaks;
        out
    }
}
