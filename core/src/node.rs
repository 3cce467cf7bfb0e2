//! Nodal particles: the bodies the solver integrates (wire nodes, boulders, grains).
//!
//! A node is a sphere with translation and rotation (unit quaternion), a lumped mass and an
//! isotropic rotational inertia. A wire node usually carries the mass of the wire it stands for
//! and the inertia `m·L²/12` of that wire piece across its axis (SPEC §3): a small sphere's own
//! `2/5·m·r²` would make rotation the stiffest mode of the model.
//!
//! [`Node`] is how a node is described and read: the caller builds one and adds it to a
//! [`crate::World`], and [`crate::World::node`] returns one. Inside the world a node is split
//! into its hot state, the columns the step reads and writes every step ([`col`]: position,
//! velocity, orientation, spin, loads, inverse mass and inertia), and the rest
//! ([`NodeInfo`]: radius, motion, material, tags, the node's incidence lists and its energy
//! accounts).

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

impl Motion {
    /// True if the node is integrated from its forces.
    #[inline]
    pub fn is_free(&self) -> bool {
        matches!(self, Motion::Free)
    }
    /// True if the node's rotation is integrated from its torques (free or pinned).
    #[inline]
    pub fn rotates(&self) -> bool {
        matches!(self, Motion::Free | Motion::Pinned)
    }
}

/// Contact flags of a node.
pub mod flags {
    /// The node is a contact sphere of its own (boulders, grains). Wire nodes usually are not:
    /// the wire touches through the capsules of its segments.
    pub const SPHERE: u8 = 1;
    /// The node touches walls (as a sphere of its radius).
    pub const WALLS: u8 = 2;
}

/// One nodal particle, as built and as read.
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
    /// Force on the node at the end of the last force pass, N (read only).
    pub force: Vec3,
    /// Torque on the node at the end of the last force pass, N·m (read only).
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
    /// The wire segment (shape index) that owns this node as a vertex for contact, or
    /// `u32::MAX` (read only: set by [`crate::World::prepare`]; contacts at a shared vertex
    /// are reported once, by its owner).
    pub vertex_owner: u32,
    /// A constant external force applied every step (a test load, a pretension), N.
    pub applied_force: Vec3,
    /// A constant external torque applied every step, N·m.
    pub applied_torque: Vec3,
}

impl Node {
    /// An unused storage slot.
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
    /// Sets the orientation.
    pub fn with_rotation(mut self, rot: Quat) -> Self {
        self.rot = rot;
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
        self.motion.is_free()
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
        self.motion.rotates()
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

/// The hot state of the nodes: column indices of [`crate::storage::Buffers::node_state`].
pub mod col {
    /// Position x, y, z (three columns from here).
    pub const POS: usize = 0;
    /// Velocity.
    pub const VEL: usize = 3;
    /// Orientation x, y, z, w (four columns).
    pub const ROT: usize = 6;
    /// Angular velocity.
    pub const SPIN: usize = 10;
    /// Force of the last force pass.
    pub const FORCE: usize = 13;
    /// Torque of the last force pass.
    pub const TORQUE: usize = 16;
    /// 1/m (0 unless free).
    pub const INV_MASS: usize = 19;
    /// 1/I (0 unless rotating).
    pub const INV_INERTIA: usize = 20;
    /// m if free, else 0 (gravity, damping, kinetic energy).
    pub const MASS: usize = 21;
    /// I if rotating, else 0.
    pub const INERTIA: usize = 22;
    /// Position at the last neighbour-list build.
    pub const ANCHOR: usize = 23;
    /// How far the node may move from its anchor before the neighbour list is rebuilt, m.
    pub const MARGIN: usize = 26;
    /// How the node pass takes the node: the bond of which it is the b end, if it is the
    /// end of exactly two bonds, the b of one and the a of the other ([`NEXT`]), as a wire
    /// node in a ring or a rope is; [`NO_BONDS`] if it has no bonds (a grain); [`IRREGULAR`]
    /// otherwise, and for nodes with a prescribed motion or applied loads.
    pub const CHAIN: usize = 27;
    /// The bond of which a chain node ([`CHAIN`] ≥ 0) is the a end.
    pub const NEXT: usize = 28;
    /// The node's contact pair ends in the present neighbour list.
    pub const CONTACTS: usize = 29;
    /// Energy global damping has taken from the node since the start, J.
    pub const DAMPING_WORK: usize = 30;
    /// Energy local damping has taken from the node since the start, J.
    pub const LOCAL_WORK: usize = 31;
    /// Number of columns.
    pub const COUNT: usize = 32;
    /// [`CHAIN`] of a node without bonds.
    pub const NO_BONDS: f64 = -2.0;
    /// [`CHAIN`] of a node the node pass takes alone.
    pub const IRREGULAR: f64 = -1.0;
}

/// What the node pass must do besides the common case, per node (bits of
/// [`NodeInfo::pass`]).
pub(crate) mod pass {
    /// Integrated in translation.
    pub const FREE: u8 = 1;
    /// Integrated in rotation.
    pub const ROTATES: u8 = 2;
    /// Has a prescribed motion or applied loads: boundary work to account.
    pub const BOUNDARY: u8 = 4;
}

/// Where a node's entries start and end in the two incidence lists.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Incidence {
    /// Range of the node's entries in the bond incidence list.
    pub bonds: [u32; 2],
    /// Range of the node's entries in the contact incidence list.
    pub contacts: [u32; 2],
    /// Range of the node's entries in the membrane incidence list.
    pub membrane: [u32; 2],
    /// Range of the node's entries in the loop incidence list.
    pub loops: [u32; 2],
}

impl Incidence {
    pub(crate) const EMPTY: Incidence = Incidence {
        bonds: [0; 2],
        contacts: [0; 2],
        membrane: [0; 2],
        loops: [0; 2],
    };
}

/// The cold part of a node: everything but its hot columns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeInfo {
    /// Where this node's bonds and contacts are in the incidence lists.
    pub(crate) incidence: Incidence,
    /// [`pass`] bits.
    pub(crate) pass: u8,
    /// Contact flags ([`flags`]).
    pub(crate) flags: u8,
    /// Contact material.
    pub(crate) material: u8,
    /// The wire segment that owns this node as a contact vertex, or `u32::MAX`.
    pub(crate) vertex_owner: u32,
    /// Contact radius, m.
    pub(crate) radius: Real,
    /// Mass, kg.
    pub(crate) mass: Real,
    /// Inertia, kg·m².
    pub(crate) inertia: Real,
    /// How the node moves.
    pub(crate) motion: Motion,
    /// User tag.
    pub(crate) tag: u32,
    /// Applied force, N.
    pub(crate) applied_force: Vec3,
    /// Applied torque, N·m.
    pub(crate) applied_torque: Vec3,
    /// Gershgorin bounds of (translational, rotational) ω² from bonds, 1/s²; scratch of
    /// [`crate::World::critical_dt`].
    pub(crate) stiffness: [Real; 2],
    /// Work this node's prescribed motion and applied loads have done since the start, J.
    pub(crate) boundary_work: Real,
}

impl NodeInfo {
    /// An unused storage slot.
    pub const EMPTY: NodeInfo = NodeInfo {
        incidence: Incidence::EMPTY,
        pass: 0,
        flags: 0,
        material: 0,
        vertex_owner: u32::MAX,
        radius: 0.0,
        mass: 1.0,
        inertia: 1.0,
        motion: Motion::Free,
        tag: 0,
        applied_force: Vec3::ZERO,
        applied_torque: Vec3::ZERO,
        stiffness: [0.0; 2],
        boundary_work: 0.0,
    };

    /// The cold part of `n`.
    pub(crate) fn of(n: &Node) -> NodeInfo {
        let mut pass_bits = 0;
        if n.is_free() {
            pass_bits |= pass::FREE;
        }
        if n.rotates() {
            pass_bits |= pass::ROTATES;
        }
        if matches!(n.motion, Motion::Prescribed { .. })
            || n.applied_force != Vec3::ZERO
            || n.applied_torque != Vec3::ZERO
        {
            pass_bits |= pass::BOUNDARY;
        }
        NodeInfo {
            pass: pass_bits,
            flags: n.flags,
            material: n.material,
            vertex_owner: n.vertex_owner,
            radius: n.radius,
            mass: n.mass,
            inertia: n.inertia,
            motion: n.motion,
            tag: n.tag,
            applied_force: n.applied_force,
            applied_torque: n.applied_torque,
            ..NodeInfo::EMPTY
        }
    }

    /// True if the node is integrated from its forces.
    #[inline]
    pub(crate) fn is_free(&self) -> bool {
        self.pass & pass::FREE != 0
    }
    /// True if the node's rotation is integrated.
    #[inline]
    pub(crate) fn rotates(&self) -> bool {
        self.pass & pass::ROTATES != 0
    }
}
