//! Caller-supplied storage: the buffers a [`crate::World`] works in.
//!
//! On the host these are `Vec`-backed slices of any size ([`VecStorage`], feature `alloc`);
//! on the firmware a [`StaticStorage`] with its capacities in the type (as heapless does)
//! lives in a `static`. Either way the memory is allocated once, before the first step.

use crate::bond::{param, state, Bond};
use crate::broadphase::{BondKey, BroadEntry};
use crate::contact::{ContactPair, Shape, ENDS_PER_PAIR};
use crate::node::{col, NodeInfo};
use crate::real::Real;
use crate::wall::Wall;

/// Entries of [`Buffers::bond_incidence`] per bond (one per end).
pub const INCIDENCE_PER_BOND: usize = 2;
/// Entries of [`Buffers::contact_incidence`] per candidate pair (at most two nodes a side).
pub const INCIDENCE_PER_PAIR: usize = ENDS_PER_PAIR;
/// Values of [`Buffers::grid_tables`] per shape.
pub const GRID_TABLES_PER_SHAPE: usize = 4;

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

/// Borrowed buffers for a [`crate::World`]. The length of `nodes`, `bonds`, `walls`, `shapes`
/// and `pairs` is that store's capacity; the others are sized from them as documented.
pub struct Buffers<'a> {
    /// Nodes (their cold part).
    pub nodes: &'a mut [NodeInfo],
    /// The nodes' hot state: [`col::COUNT`] values per node, in whole groups of four
    /// ([`crate::columns::values`]).
    pub node_state: &'a mut [Real],
    /// Bonds.
    pub bonds: &'a mut [Bond],
    /// Each bond's end nodes; one per bond.
    pub bond_ends: &'a mut [[u32; 2]],
    /// The bonds' constants: [`param::COUNT`] values per bond, in whole groups of four.
    pub bond_params: &'a mut [Real],
    /// The bonds' state: [`state::COUNT`] values per bond, in whole groups of four.
    pub bond_state: &'a mut [Real],
    /// Walls.
    pub walls: &'a mut [Wall],
    /// Contact shapes.
    pub shapes: &'a mut [Shape],
    /// Candidate pairs (current list).
    pub pairs: &'a mut [ContactPair],
    /// Candidate pairs (list being built); same length as `pairs`.
    pub pairs_scratch: &'a mut [ContactPair],
    /// Whether each candidate pair touches (what the node pass reads before a pair's loads);
    /// one per pair.
    pub pair_flags: &'a mut [u8],
    /// Broad-phase boxes; one per shape.
    pub grid: &'a mut [BroadEntry],
    /// Broad-phase tables; [`GRID_TABLES_PER_SHAPE`] per shape.
    pub grid_tables: &'a mut [u32],
    /// Bonded-pair index; one per bond.
    pub bond_keys: &'a mut [BondKey],
    /// Each node's bonds (the per-node gather of bond loads); [`INCIDENCE_PER_BOND`]
    /// entries per bond.
    pub bond_incidence: &'a mut [u32],
    /// Each node's contact pair ends (the per-node gather of contact loads);
    /// [`INCIDENCE_PER_PAIR`] entries per candidate pair.
    pub contact_incidence: &'a mut [u32],
}

/// Storage with its capacities in the type, for `static` use on firmware:
/// `N` nodes, `B` bonds, `W` walls, `S` shapes, `P` candidate pairs (`N` and `B` multiples of
/// four: the hot state is stored in groups of four).
pub struct StaticStorage<
    const N: usize,
    const B: usize,
    const W: usize,
    const S: usize,
    const P: usize,
> {
    nodes: [NodeInfo; N],
    node_state: [[Real; N]; col::COUNT],
    bonds: [Bond; B],
    bond_ends: [[u32; 2]; B],
    bond_params: [[Real; B]; param::COUNT],
    bond_state: [[Real; B]; state::COUNT],
    walls: [Wall; W],
    shapes: [Shape; S],
    pairs: [ContactPair; P],
    pairs_scratch: [ContactPair; P],
    pair_flags: [u8; P],
    grid: [BroadEntry; S],
    grid_tables: [[u32; S]; GRID_TABLES_PER_SHAPE],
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
        const {
            assert!(
                N.is_multiple_of(4) && B.is_multiple_of(4),
                "node and bond capacities must be multiples of 4"
            )
        };
        StaticStorage {
            nodes: [NodeInfo::EMPTY; N],
            node_state: [[0.0; N]; col::COUNT],
            bonds: [Bond::EMPTY; B],
            bond_ends: [[0; 2]; B],
            bond_params: [[0.0; B]; param::COUNT],
            bond_state: [[0.0; B]; state::COUNT],
            walls: [Wall::EMPTY; W],
            shapes: [Shape::EMPTY; S],
            pairs: [ContactPair::EMPTY; P],
            pairs_scratch: [ContactPair::EMPTY; P],
            pair_flags: [0; P],
            grid: [BroadEntry::EMPTY; S],
            grid_tables: [[0; S]; GRID_TABLES_PER_SHAPE],
            bond_keys: [BondKey::EMPTY; B],
            bond_incidence: [[0; INCIDENCE_PER_BOND]; B],
            contact_incidence: [[0; INCIDENCE_PER_PAIR]; P],
        }
    }

    /// Borrows the buffers.
    pub fn buffers(&mut self) -> Buffers<'_> {
        Buffers {
            nodes: &mut self.nodes,
            node_state: self.node_state.as_flattened_mut(),
            bonds: &mut self.bonds,
            bond_ends: &mut self.bond_ends,
            bond_params: self.bond_params.as_flattened_mut(),
            bond_state: self.bond_state.as_flattened_mut(),
            walls: &mut self.walls,
            shapes: &mut self.shapes,
            pairs: &mut self.pairs,
            pairs_scratch: &mut self.pairs_scratch,
            pair_flags: &mut self.pair_flags,
            grid: &mut self.grid,
            grid_tables: self.grid_tables.as_flattened_mut(),
            bond_keys: &mut self.bond_keys,
            bond_incidence: self.bond_incidence.as_flattened_mut(),
            contact_incidence: self.contact_incidence.as_flattened_mut(),
        }
    }
}

#[cfg(feature = "alloc")]
pub use heap::VecStorage;

#[cfg(feature = "alloc")]
mod heap {
    use super::*;
    use crate::columns::values;
    use alloc::vec;
    use alloc::vec::Vec;

    /// Heap storage sized by a [`Capacity`] (allocated once, here; stepping allocates
    /// nothing).
    pub struct VecStorage {
        nodes: Vec<NodeInfo>,
        node_state: Vec<Real>,
        bonds: Vec<Bond>,
        bond_ends: Vec<[u32; 2]>,
        bond_params: Vec<Real>,
        bond_state: Vec<Real>,
        walls: Vec<Wall>,
        shapes: Vec<Shape>,
        pairs: Vec<ContactPair>,
        scratch: Vec<ContactPair>,
        flags: Vec<u8>,
        grid: Vec<BroadEntry>,
        grid_tables: Vec<u32>,
        keys: Vec<BondKey>,
        bond_incidence: Vec<u32>,
        contact_incidence: Vec<u32>,
    }

    impl VecStorage {
        /// Storage of the given capacities.
        pub fn new(cap: Capacity) -> Self {
            VecStorage {
                nodes: vec![NodeInfo::EMPTY; cap.nodes],
                node_state: vec![0.0; values(col::COUNT, cap.nodes)],
                bonds: vec![Bond::EMPTY; cap.bonds],
                bond_ends: vec![[0; 2]; cap.bonds],
                bond_params: vec![0.0; values(param::COUNT, cap.bonds)],
                bond_state: vec![0.0; values(state::COUNT, cap.bonds)],
                walls: vec![Wall::EMPTY; cap.walls],
                shapes: vec![Shape::EMPTY; cap.shapes],
                pairs: vec![ContactPair::EMPTY; cap.pairs],
                scratch: vec![ContactPair::EMPTY; cap.pairs],
                flags: vec![0; cap.pairs],
                grid: vec![BroadEntry::EMPTY; cap.shapes],
                grid_tables: vec![0; GRID_TABLES_PER_SHAPE * cap.shapes],
                keys: vec![BondKey::EMPTY; cap.bonds],
                bond_incidence: vec![0; INCIDENCE_PER_BOND * cap.bonds],
                contact_incidence: vec![0; INCIDENCE_PER_PAIR * cap.pairs],
            }
        }

        /// Borrows the buffers for a world.
        pub fn buffers(&mut self) -> Buffers<'_> {
            Buffers {
                nodes: &mut self.nodes,
                node_state: &mut self.node_state,
                bonds: &mut self.bonds,
                bond_ends: &mut self.bond_ends,
                bond_params: &mut self.bond_params,
                bond_state: &mut self.bond_state,
                walls: &mut self.walls,
                shapes: &mut self.shapes,
                pairs: &mut self.pairs,
                pairs_scratch: &mut self.scratch,
                pair_flags: &mut self.flags,
                grid: &mut self.grid,
                grid_tables: &mut self.grid_tables,
                bond_keys: &mut self.keys,
                bond_incidence: &mut self.bond_incidence,
                contact_incidence: &mut self.contact_incidence,
            }
        }

        /// Bytes this storage holds.
        pub fn bytes(&self) -> usize {
            use core::mem::size_of_val;
            size_of_val(&self.nodes[..])
                + size_of_val(&self.node_state[..])
                + size_of_val(&self.bonds[..])
                + size_of_val(&self.bond_ends[..])
                + size_of_val(&self.bond_params[..])
                + size_of_val(&self.bond_state[..])
                + size_of_val(&self.walls[..])
                + size_of_val(&self.shapes[..])
                + size_of_val(&self.pairs[..])
                + size_of_val(&self.scratch[..])
                + size_of_val(&self.flags[..])
                + size_of_val(&self.grid[..])
                + size_of_val(&self.grid_tables[..])
                + size_of_val(&self.keys[..])
                + size_of_val(&self.bond_incidence[..])
                + size_of_val(&self.contact_incidence[..])
        }
    }
}
