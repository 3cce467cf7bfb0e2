//! `Vec`-backed storage for a core [`ringnet_core::World`] of any size (the host's way of
//! handing memory to the core).

use ringnet_core::broadphase::{BondKey, SweepEntry};
use ringnet_core::contact::{ContactPair, Shape};
use ringnet_core::storage::{INCIDENCE_PER_BOND, INCIDENCE_PER_PAIR};
use ringnet_core::{Bond, Buffers, Capacity, Node, Wall};

/// Heap storage sized by a [`Capacity`].
pub struct VecStorage {
    nodes: Vec<Node>,
    bonds: Vec<Bond>,
    walls: Vec<Wall>,
    shapes: Vec<Shape>,
    pairs: Vec<ContactPair>,
    scratch: Vec<ContactPair>,
    sweep: Vec<SweepEntry>,
    keys: Vec<BondKey>,
    bond_incidence: Vec<u32>,
    contact_incidence: Vec<u32>,
}

impl VecStorage {
    /// Storage of the given capacities.
    pub fn new(cap: Capacity) -> Self {
        VecStorage {
            nodes: vec![Node::EMPTY; cap.nodes],
            bonds: vec![Bond::EMPTY; cap.bonds],
            walls: vec![Wall::EMPTY; cap.walls],
            shapes: vec![Shape::EMPTY; cap.shapes],
            pairs: vec![ContactPair::EMPTY; cap.pairs],
            scratch: vec![ContactPair::EMPTY; cap.pairs],
            sweep: vec![SweepEntry::EMPTY; cap.shapes],
            keys: vec![BondKey::EMPTY; cap.bonds],
            bond_incidence: vec![0; INCIDENCE_PER_BOND * cap.bonds],
            contact_incidence: vec![0; INCIDENCE_PER_PAIR * cap.pairs],
        }
    }
    /// Borrows the buffers for a world.
    pub fn buffers(&mut self) -> Buffers<'_> {
        Buffers {
            nodes: &mut self.nodes,
            bonds: &mut self.bonds,
            walls: &mut self.walls,
            shapes: &mut self.shapes,
            pairs: &mut self.pairs,
            pairs_scratch: &mut self.scratch,
            sweep: &mut self.sweep,
            bond_keys: &mut self.keys,
            bond_incidence: &mut self.bond_incidence,
            contact_incidence: &mut self.contact_incidence,
        }
    }
}
