//! Nodal particles: the bodies the solver integrates (wire nodes, boulders, grains).
//!
//! A node is a sphere with translation and rotation (unit quaternion), a lumped mass and an
//! isotropic rotational inertia. A wire node usually carries the mass of the wire it stands for
//! and the inertia `m·L²/12` of that wire piece across its axis (SPEC §3): a small sphere's own
//! `2/5·m·r²` would make rotation the stiffest mode of the model.

use crate::gather::Incidence;
use crate::real::{Quat, Real, Vec3};

/// How a node moves.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Motion {
    /// Integrated from the forces on it.
    Free,
    /// Never moves.
    Fixed,
    /// Position fixed, rotation free (a hinge or a ring on a pin).
    Pinned,
    /// Moves at a prescribed constant velocity and spin (a clamp or a plate in a quasi-static test).
    Prescribed {
        /// Velocity in m/s.
        velocity: [Real; 3],
        /// Angular velocity in rad/s.
        angular_velocity: [Real; 3],
    },
}

/// Contact flags of a node.
pub mod flags {
    /// The node is a contact sphere of its own (boulders, grains). Wire nodes usually are not:
    /// the wire touches through the capsules of its segments.
    pub const SPHERE: u8 = 1;
    /// The node touches walls (as a sphere of its radius).
    pub const WALLS: u8 = 2;
}

/// One nodal particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    /// Position of the centre, m.
    pub pos: Vec3,
    /// Velocity, m/s.
    pub vel: Vec3,
    /// Orientation (body to world).
    pub rot: Quat,
    /// Angular velocity in the world frame, rad/s.
    pub angvel: Vec3,
    /// Force on the node at the end of the last force pass, N.
    pub force: Vec3,
    /// Torque on the node at the end of the last force pass, N·m.
    pub torque: Vec3,
    /// Mass, kg (> 0, even for fixed nodes: contact laws use it).
    pub mass: Real,
    /// Isotropic rotational inertia, kg·m².
    pub inertia: Real,
    /// Contact radius, m.
    pub radius: Real,
    /// How the node moves.
    pub motion: Motion,
    /// Index into the contact material table.
    pub material: u8,
    /// Contact flags ([`flags`]).
    pub flags: u8,
    /// A user tag (ring number, body number); not used by the solver.
    pub tag: u32,
    /// The wire segment (shape index) that owns this node as a vertex for contact, or `u32::MAX`.
    /// Set by [`crate::World::prepare`]; contacts at a shared vertex are reported once, by its owner.
    pub vertex_owner: u32,
    /// A constant external force applied every step (a test load, a pretension), N.
    pub applied_force: Vec3,
    /// A constant external torque applied every step, N·m.
    pub applied_torque: Vec3,
    /// Position at the last neighbour-list build (the broad phase's skin check), m.
    pub anchor: Vec3,
    /// Gershgorin bounds of (translational, rotational) ω² from bonds, 1/s²; scratch of
    /// [`crate::World::critical_dt`].
    pub(crate) stiffness: [Real; 2],
    /// Where this node's bonds and contacts are in the incidence lists ([`crate::gather`]).
    pub(crate) incidence: Incidence,
    /// Energy global damping has taken from this node since the start, J.
    pub(crate) damping_work: Real,
    /// Work this node's prescribed motion and applied loads have done since the start, J.
    pub(crate) boundary_work: Real,
}

impl Node {
    /// An unused storage slot (also what a fresh `StaticStorage` is filled with).
    pub const EMPTY: Node = Node {
        pos: Vec3::ZERO,
        vel: Vec3::ZERO,
        rot: Quat::IDENTITY,
        angvel: Vec3::ZERO,
        force: Vec3::ZERO,
        torque: Vec3::ZERO,
        mass: 1.0,
        inertia: 1.0,
        radius: 0.0,
        motion: Motion::Free,
        material: 0,
        flags: 0,
        tag: 0,
        vertex_owner: u32::MAX,
        applied_force: Vec3::ZERO,
        applied_torque: Vec3::ZERO,
        anchor: Vec3::ZERO,
        stiffness: [0.0; 2],
        incidence: Incidence::EMPTY,
        damping_work: 0.0,
        boundary_work: 0.0,
    };

    /// A free node at rest.
    pub fn new(pos: Vec3, radius: Real, mass: Real, inertia: Real) -> Self {
        Node {
            pos,
            radius,
            mass,
            inertia,
            ..Node::EMPTY
        }
    }

    /// A free solid sphere of density `rho` (inertia 2/5·m·r²) that contacts spheres, wire and walls.
    pub fn sphere(pos: Vec3, radius: Real, rho: Real) -> Self {
        let mass = rho * (4.0 / 3.0) * crate::real::PI * radius * radius * radius;
        Node {
            flags: flags::SPHERE | flags::WALLS,
            ..Node::new(pos, radius, mass, 0.4 * mass * radius * radius)
        }
    }

    /// Sets the motion.
    pub fn with_motion(mut self, motion: Motion) -> Self {
        self.motion = motion;
        self
    }
    /// Sets the material index.
    pub fn with_material(mut self, material: u8) -> Self {
        self.material = material;
        self
    }
    /// Sets the contact flags.
    pub fn with_flags(mut self, flags: u8) -> Self {
        self.flags = flags;
        self
    }
    /// Sets the velocity.
    pub fn with_velocity(mut self, vel: Vec3) -> Self {
        self.vel = vel;
        self
    }
    /// Sets the user tag.
    pub fn with_tag(mut self, tag: u32) -> Self {
        self.tag = tag;
        self
    }

    /// True if the node is integrated from its forces.
    #[inline]
    pub fn is_free(&self) -> bool {
        matches!(self.motion, Motion::Free)
    }
    /// 1/m for free nodes, 0 for fixed and prescribed ones (they behave as infinitely heavy).
    #[inline]
    pub fn inv_mass(&self) -> Real {
        if self.is_free() {
            1.0 / self.mass
        } else {
            0.0
        }
    }
    /// True if the node's rotation is integrated from its torques (free or pinned).
    #[inline]
    pub fn rotates(&self) -> bool {
        matches!(self.motion, Motion::Free | Motion::Pinned)
    }
    /// 1/I for free and pinned nodes, 0 otherwise.
    #[inline]
    pub fn inv_inertia(&self) -> Real {
        if self.rotates() {
            1.0 / self.inertia
        } else {
            0.0
        }
    }
    /// Kinetic energy (translation and rotation), J.
    #[inline]
    pub fn kinetic_energy(&self) -> Real {
        0.5 * self.mass * self.vel.length_squared()
            + 0.5 * self.inertia * self.angvel.length_squared()
    }
}
