//! Caller-supplied storage: the buffers a [`crate::World`] works in.
//!
//! On the host these are `Vec`-backed slices of any size; on the firmware a
//! [`StaticStorage`] with its capacities in the type (as heapless does) lives in a `static`.

use crate::body::Node;
use crate::bond::Bond;
use crate::broadphase::{BondKey, SweepEntry};
use crate::contact::{ContactPair, Shape};
use crate::wall::Wall;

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
        }
    }
}
