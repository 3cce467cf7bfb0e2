//! The per-node pass of a step: each node gathers the loads of its bonds and contacts, takes
//! its second half kick and adds to its own energy account.
//!
//! Loads used to be scattered: a serial pass over the bonds, then over the contact pairs,
//! added each item's loads to its nodes. Here each node reads them itself, through its
//! *incidence lists* (caller storage, [`crate::Buffers`]): the bonds it is an end of, in bond
//! order, built once by [`crate::World::prepare`], and the pair ends it takes, in pair order,
//! built with every neighbour list. A node therefore adds the same values in the same order
//! as the scatter did, so the bits are the same; but a node needs nothing from any other
//! node, so the pass runs on any number of threads, and each thread touches only the nodes
//! (and mostly the bonds) of its own part of the model.
//!
//! A node adds what global damping took from it and what its prescribed motion or applied
//! loads fed in to its own running totals; whether a node went non-finite is a flag
//! ([`NonFinite`]) whose merge is exact.

use crate::body::{Motion, Node};
use crate::bond::Bond;
use crate::contact::{ContactPair, PairKind, Shape};
use crate::executor::Reduce;
use crate::real::{Real, Vec3};
use crate::storage::INCIDENCE_PER_PAIR;

/// Where a node's entries start and end in the two incidence lists.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Incidence {
    /// Range of the node's entries in the bond incidence list.
    pub bonds: [u32; 2],
    /// Range of the node's entries in the contact incidence list.
    pub contacts: [u32; 2],
}

impl Incidence {
    pub(crate) const EMPTY: Incidence = Incidence {
        bonds: [0; 2],
        contacts: [0; 2],
    };
}

/// Whether any node of a pass went non-finite (a flag: its merge is exact).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct NonFinite(pub bool);

impl Reduce for NonFinite {
    fn merge(&mut self, o: Self) {
        self.0 |= o.0;
    }
}

/// The kick left this node with a non-finite position, velocity or spin.
#[inline]
pub(crate) fn is_non_finite(n: &Node) -> bool {
    n.rotates() && !(n.pos.is_finite() && n.vel.is_finite() && n.angvel.is_finite())
}

/// How a contact pair's loads reach one of its nodes (the low bits of an incidence entry).
mod role {
    /// The whole load of the pair's first side (a sphere, or the node of a node–wall pair).
    pub const FIRST: u32 = 0;
    /// The first side's segment, its first node: weight `1 − s`.
    pub const FIRST_A: u32 = 1;
    /// The first side's segment, its second node: weight `s`.
    pub const FIRST_B: u32 = 2;
    /// The whole (opposite) load of the second side, a sphere.
    pub const SECOND: u32 = 3;
    /// The second side's segment, its first node: weight `1 − t`.
    pub const SECOND_A: u32 = 4;
    /// The second side's segment, its second node: weight `t`.
    pub const SECOND_B: u32 = 5;
    /// Bits of the role in an entry.
    pub const BITS: u32 = 3;
}

/// The nodes a pair loads and how, in the order the scatter added them.
fn pair_ends(pair: &ContactPair, shapes: &[Shape]) -> ([(u32, u32); INCIDENCE_PER_PAIR], usize) {
    let mut out = [(0u32, 0u32); INCIDENCE_PER_PAIR];
    let mut k = 0;
    match pair.kind {
        PairKind::NodeWall => {
            out[0] = (pair.i, role::FIRST);
            k = 1;
        }
        PairKind::Shapes => {
            let sides = [
                (shapes[pair.i as usize], role::FIRST),
                (shapes[pair.j as usize], role::SECOND),
            ];
            for (sh, whole) in sides {
                if sh.a == sh.b {
                    out[k] = (sh.a, whole);
                    k += 1;
                } else {
                    out[k] = (sh.a, whole + 1);
                    out[k + 1] = (sh.b, whole + 2);
                    k += 2;
                }
            }
        }
    }
    (out, k)
}

/// Builds the bond incidence list: for every node, `bond << 1 | end` (end 0: the bond's
/// `a`) of the bonds it is an end of, in bond order. `list` holds at least
/// [`crate::storage::INCIDENCE_PER_BOND`] entries per bond.
pub(crate) fn build_bond_incidence(nodes: &mut [Node], bonds: &[Bond], list: &mut [u32]) {
    build_incidence(
        nodes,
        list,
        |inc| &mut inc.bonds,
        |visit| {
            for (k, b) in bonds.iter().enumerate() {
                visit(b.a, (k as u32) << 1);
                visit(b.b, (k as u32) << 1 | 1);
            }
        },
    );
}

/// Builds the contact incidence list: for every node, `pair << 3 | role` of the pair ends it
/// takes, in pair order. `list` holds at least [`INCIDENCE_PER_PAIR`] entries per pair.
pub(crate) fn build_contact_incidence(
    nodes: &mut [Node],
    pairs: &[ContactPair],
    shapes: &[Shape],
    list: &mut [u32],
) {
    build_incidence(
        nodes,
        list,
        |inc| &mut inc.contacts,
        |visit| {
            for (index, p) in pairs.iter().enumerate() {
                let (ends, k) = pair_ends(p, shapes);
                for &(node, role) in &ends[..k] {
                    visit(node, (index as u32) << role::BITS | role);
                }
            }
        },
    );
}

/// Fills an incidence list by counting sort: `entries` calls its argument with
/// `(node, entry)` for every entry in item order (twice: once to count, once to place), and
/// each node's `range` of `list` receives its entries in that order.
fn build_incidence(
    nodes: &mut [Node],
    list: &mut [u32],
    range: fn(&mut Incidence) -> &mut [u32; 2],
    entries: impl Fn(&mut dyn FnMut(u32, u32)),
) {
    for n in nodes.iter_mut() {
        *range(&mut n.incidence) = [0; 2];
    }
    entries(&mut |node, _| range(&mut nodes[node as usize].incidence)[1] += 1);
    let mut start = 0u32;
    for n in nodes.iter_mut() {
        let r = range(&mut n.incidence);
        let count = r[1];
        *r = [start, start];
        start += count;
    }
    entries(&mut |node, entry| {
        let r = range(&mut nodes[node as usize].incidence);
        list[r[1] as usize] = entry;
        r[1] += 1;
    });
}

/// What every node of a pass reads: the loads of the step and its parameters.
pub(crate) struct NodePass<'w> {
    pub bonds: &'w [Bond],
    pub bond_incidence: &'w [u32],
    pub pairs: &'w [ContactPair],
    pub contact_incidence: &'w [u32],
    pub gravity: Vec3,
    pub damping: Real,
    pub dt: Real,
    /// Take the second half kick (not when preparing).
    pub kick: bool,
}

impl NodePass<'_> {
    /// One node's pass: boundary power at the old forces, new forces (gravity, applied loads,
    /// global damping, then bond loads in bond order, then contact loads in pair order),
    /// boundary power at the new forces, the second half kick; a non-finite result sets
    /// `non_finite`.
    pub(crate) fn run(&self, n: &mut Node, non_finite: &mut NonFinite) {
        let power_before = boundary_power(n);
        let c = self.damping;
        let dt = self.dt;
        // Summed in registers and stored once (storing into the node after every addition
        // stalls on store forwarding).
        let (mut force, mut torque, mut damping) = (Vec3::ZERO, Vec3::ZERO, 0.0);
        if n.is_free() {
            force = self.gravity * n.mass + n.applied_force;
            torque = n.applied_torque;
            if c > 0.0 {
                force -= n.vel * (c * n.mass);
                torque -= n.angvel * (c * n.inertia);
                damping = 2.0 * c * n.kinetic_energy() * dt;
            }
        } else if let Motion::Pinned = n.motion {
            torque = n.applied_torque;
            if c > 0.0 {
                torque -= n.angvel * (c * n.inertia);
                damping = c * n.inertia * n.angvel.length_squared() * dt;
            }
        }
        let [b0, b1] = n.incidence.bonds;
        for &e in &self.bond_incidence[b0 as usize..b1 as usize] {
            let b = &self.bonds[(e >> 1) as usize];
            // Bonds broken in an earlier step carry nothing; one that breaks in this step
            // still delivers this step's loads.
            if b.broken && !b.loads.breaks {
                continue;
            }
            let l = &b.loads;
            if e & 1 == 0 {
                force += l.force_a;
                torque += l.torque_a;
            } else {
                force += l.force_b;
                torque += l.torque_b;
            }
        }
        let [c0, c1] = n.incidence.contacts;
        for &e in &self.contact_incidence[c0 as usize..c1 as usize] {
            let p = &self.pairs[(e >> role::BITS) as usize];
            if !p.touching {
                continue;
            }
            let l = &p.loads;
            let (f, t, w) = match e & ((1 << role::BITS) - 1) {
                role::FIRST => {
                    force += l.force;
                    torque += l.torque_1;
                    continue;
                }
                role::FIRST_A => (l.force, l.torque_1, 1.0 - p.s),
                role::FIRST_B => (l.force, l.torque_1, p.s),
                role::SECOND => {
                    force += -l.force;
                    torque += l.torque_2;
                    continue;
                }
                role::SECOND_A => (-l.force, l.torque_2, 1.0 - p.t),
                role::SECOND_B => (-l.force, l.torque_2, p.t),
                _ => continue, // no other roles are made
            };
            force += f * w;
            torque += t * w;
        }
        n.force = force;
        n.torque = torque;
        n.damping_work += damping;
        let half = 0.5 * dt;
        n.boundary_work += power_before * half + boundary_power(n) * half;
        if self.kick {
            if n.is_free() {
                n.vel += force * (half / n.mass);
            }
            if n.rotates() {
                n.angvel += torque * (half / n.inertia);
                non_finite.0 |= is_non_finite(n);
            }
        }
    }
}

/// Power a node's prescribed motion or applied loads feed in at its present forces, W
/// (the sign as the boundary work counts it).
#[inline]
fn boundary_power(n: &Node) -> Real {
    match n.motion {
        Motion::Prescribed { .. } => -(n.force.dot(n.vel) + n.torque.dot(n.angvel)),
        Motion::Free => n.applied_force.dot(n.vel) + n.applied_torque.dot(n.angvel),
        Motion::Pinned => n.applied_torque.dot(n.angvel),
        Motion::Fixed => 0.0,
    }
}
