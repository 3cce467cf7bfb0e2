//! Caller-supplied storage: the buffers a [`crate::World`] works in.
//!
//! On the host these are `Vec`-backed slices of any size; on the firmware a
//! [`StaticStorage`] with its capacities in the type (as heapless does) lives in a `static`.

use crate::body::Node;
use crate::bond::Bond;
use crate::broadphase::{BondKey, SweepEntry};
use crate::contact::{ContactPair, Shape};
use crate::wall::Wall;

/// Entries of [`Buffers::bond_incidence`] per bond (one per end).
pub const INCIDENCE_PER_BOND: usize = 2;
/// Entries of [`Buffers::contact_incidence`] per candidate pair (at most two nodes a side).
pub const INCIDENCE_PER_PAIR: usize = 4;

/// Capacities of a model's stores.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capacity {
    /// Nodes.
    pub nodes: usize,
    /// Bonds.
    pub bonds: usize,
    /// Walls.
    pub walls: usize,
    /// Contact shapes (sphere nodes + wire segments).
    pub shapes: usize,
    /// Candidate contact pairs (each of the two pair buffers).
    pub pairs: usize,
}

/// Borrowed buffers for a [`crate::World`]. Every slice's length is that store's capacity.
pub struct Buffers<'a> {
    /// Nodes.
    pub nodes: &'a mut [Node],
    /// Bonds.
    pub bonds: &'a mut [Bond],
    /// Walls.
    pub walls: &'a mut [Wall],
    /// Contact shapes.
    pub shapes: &'a mut [Shape],
    /// Candidate pairs (current list).
    pub pairs: &'a mut [ContactPair],
    /// Candidate pairs (list being built); same length as `pairs`.
    pub pairs_scratch: &'a mut [ContactPair],
    /// Broad-phase entries; at least as long as `shapes`.
    pub sweep: &'a mut [SweepEntry],
    /// Bonded-pair index; at least as long as `bonds`.
    pub bond_keys: &'a mut [BondKey],
    /// Each node's bonds (the per-node gather of bond loads); at least
    /// [`INCIDENCE_PER_BOND`] entries per bond.
    pub bond_incidence: &'a mut [u32],
    /// Each node's contact pair ends (the per-node gather of contact loads); at least
    /// [`INCIDENCE_PER_PAIR`] entries per candidate pair.
    pub contact_incidence: &'a mut [u32],
}

/// Storage with its capacities in the type, for `static` use on firmware:
/// `N` nodes, `B` bonds, `W` walls, `S` shapes, `P` candidate pairs.
pub struct StaticStorage<
    const N: usize,
    const B: usize,
    const W: usize,
    const S: usize,
    const P: usize,
> {
    nodes: [Node; N],
    bonds: [Bond; B],
    walls: [Wall; W],
    shapes: [Shape; S],
    pairs: [ContactPair; P],
    pairs_scratch: [ContactPair; P],
    sweep: [SweepEntry; S],
    bond_keys: [BondKey; B],
    bond_incidence: [[u32; INCIDENCE_PER_BOND]; B],
    contact_incidence: [[u32; INCIDENCE_PER_PAIR]; P],
}

impl<const N: usize, const B: usize, const W: usize, const S: usize, const P: usize> Default
    for StaticStorage<N, B, W, S, P>
{
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize, const B: usize, const W: usize, const S: usize, const P: usize>
    StaticStorage<N, B, W, S, P>
{
    /// Empty storage (usable in a `static` initialiser).
    pub const fn new() -> Self {
        StaticStorage {
            nodes: [Node::EMPTY; N],
            bonds: [Bond::EMPTY; B],
            walls: [Wall::EMPTY; W],
            shapes: [Shape::EMPTY; S],
            pairs: [ContactPair::EMPTY; P],
            pairs_scratch: [ContactPair::EMPTY; P],
            sweep: [SweepEntry::EMPTY; S],
            bond_keys: [BondKey::EMPTY; B],
            bond_incidence: [[0; INCIDENCE_PER_BOND]; B],
            contact_incidence: [[0; INCIDENCE_PER_PAIR]; P],
        }
    }

    /// Borrows the buffers.
    pub fn buffers(&mut self) -> Buffers<'_> {
        Buffers {
            nodes: &mut self.nodes,
            bonds: &mut self.bonds,
            walls: &mut self.walls,
            shapes: &mut self.shapes,
            pairs: &mut self.pairs,
            pairs_scratch: &mut self.pairs_scratch,
            sweep: &mut self.sweep,
            bond_keys: &mut self.bond_keys,
            bond_incidence: self.bond_incidence.as_flattened_mut(),
            contact_incidence: self.contact_incidence.as_flattened_mut(),
        }
    }
}
