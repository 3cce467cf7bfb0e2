//! The world: the model in caller storage, and the fixed-step pipeline that advances it.
//!
//! [`World::step`] reads in order ([`step`]):
//! 1. **drift**: half a velocity step from the last forces, then a full position step
//!    (velocity Verlet; rotations by the quaternion exponential);
//! 2. **neighbour list**: rebuilt by the broad phase when a node moved past its margin
//!    ([`neighbours`]);
//! 3. **bonds**: each bond's loads from its two nodes; breaks are applied in bond order;
//!    then the membrane elements' loads from their nodes ([`crate::membrane`]) and the ring
//!    loops' ([`crate::ring_loop`]);
//! 4. **contacts**: narrow phase and law of each candidate pair;
//! 5. **nodes**: each node gathers gravity, global damping, its bonds' loads (in bond order),
//!    its membrane elements' loads (in element order), its ring loops' (in loop order) and its
//!    contacts' loads (in pair order),
//!    takes the local damping off the sum and takes the second half velocity step
//!    ([`nodepass`]).
//!
//! Stages 1 and 3–5 run block by block on an [`Executor`] (threads on the host): the nodes,
//! the bonds and the pairs are cut into contiguous blocks, every item keeps its own
//! dissipation and boundary work, and [`World::energy`] sums them in index order when asked.
//! Building ([`build`]), preparing ([`prepare`]), the stability bound ([`stability`]) and the
//! energy accounts ([`energy`]) have modules of their own.

mod build;
mod energy;
mod membrane;
mod neighbours;
mod nodepass;
mod prepare;
mod ring_loops;
mod stability;
mod step;

pub use energy::Energy;

use crate::bond::{param, state, Bond, BondLoads, BrakeParams, MeshWireParams, ParallelParams};
use crate::bond::{BeamParams, BondLaw};
use crate::broadphase::{BondKey, BroadEntry};
use crate::columns::{values, Columns, MAX_BLOCKS};
use crate::contact::{ContactPair, Material, PairLaw, PairOverride, Shape};
use crate::error::{Error, Result, Store};
use crate::node::{col, Node, NodeInfo};
use crate::real::{Quat, Real, Vec3};
use crate::storage::{Buffers, GRID_TABLES_PER_SHAPE, INCIDENCE_PER_BOND, INCIDENCE_PER_PAIR};
use crate::wall::Wall;

/// Most contact materials a world can hold.
pub const MAX_MATERIALS: usize = 8;
/// Most pair overrides a world can hold.
pub const MAX_OVERRIDES: usize = 16;

/// Run parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Time step, s.
    pub dt: Real,
    /// Gravity, m/s².
    pub gravity: Vec3,
    /// Mass-proportional damping of free nodes' velocities and spins, 1/s (0: none): a force
    /// `−c·m·v` and a torque `−c·I·ω`.
    pub global_damping: Real,
    /// Cundall's local (non-viscous) damping coefficient α, 0 ≤ α < 1 (0: none): each
    /// component of a free node's force (and of a rotating node's torque) gets
    /// `−α·|F_i|·sign(v_i)` after every load is gathered. It acts on the unbalanced force
    /// only, so a node carried at a steady velocity is not braked (as mass-proportional
    /// damping would); for quasi-static loading (PFC's default scheme, α = 0.7 there).
    pub local_damping: Real,
    /// Skin distance of the neighbour list, m: each node may move half of it (or more, if it
    /// is fast: [`Params::margin_steps`]) before the list is rebuilt.
    pub skin: Real,
    /// A node's margin grows with its speed to cover this many steps of its motion at the
    /// speed it has when the list is built (0: every node keeps half the skin), so that a
    /// fast body (a boulder) does not rebuild the list every few steps.
    pub margin_steps: Real,
    /// Highest relative impact speed the contact part of the critical step must cover, m/s.
    pub max_contact_speed: Real,
    /// Fraction of the estimated stability limit `2/ω_max` that [`World::critical_dt`] returns.
    pub dt_safety: Real,
}

impl Params {
    /// Defaults: gravity −9.81 m/s² along z, no damping (global or local), 2 mm skin, margins for 50 steps,
    /// 10 m/s, safety 0.8.
    pub fn new(dt: Real) -> Self {
        Params {
            dt,
            gravity: Vec3::new(0.0, 0.0, -9.81),
            global_damping: 0.0,
            local_damping: 0.0,
            skin: 0.002,
            margin_steps: 50.0,
            max_contact_speed: 10.0,
            dt_safety: 0.8,
        }
    }
}

/// The parameters of a bond to make.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BondSpec {
    /// A Timoshenko beam bond.
    Beam(BeamParams),
    /// A parallel bond.
    Parallel(ParallelParams),
    /// A brake element.
    Brake(BrakeParams),
    /// A wire piece of a wire mesh.
    MeshWire(MeshWireParams),
}

/// What happened in one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepStats {
    /// Contacts touching in this step.
    pub active_contacts: u32,
    /// Bonds that broke in this step.
    pub bonds_broken: u32,
    /// The neighbour list was rebuilt.
    pub rebuilt: bool,
}

/// Where the stages cut their items into blocks (index bounds, ascending from 0).
#[derive(Clone, Debug, Default)]
struct Cuts {
    nodes: heapless::Vec<usize, { MAX_BLOCKS + 1 }>,
    bonds: heapless::Vec<usize, { MAX_BLOCKS + 1 }>,
    pairs: heapless::Vec<usize, { MAX_BLOCKS + 1 }>,
    /// The number of blocks these cuts are for.
    parts: usize,
}

/// A model and its state, in caller storage.
pub struct World<'a> {
    info: &'a mut [NodeInfo],
    nodes: Columns<'a, { col::COUNT }>,
    bonds: &'a mut [Bond],
    ends: &'a mut [[u32; 2]],
    bond_params: Columns<'a, { param::COUNT }>,
    bond_state: Columns<'a, { state::COUNT }>,
    walls: &'a mut [Wall],
    shapes: &'a mut [Shape],
    pairs: &'a mut [ContactPair],
    scratch: &'a mut [ContactPair],
    pair_flags: &'a mut [u8],
    grid: &'a mut [BroadEntry],
    grid_tables: &'a mut [u32],
    bond_keys: &'a mut [BondKey],
    bond_incidence: &'a mut [u32],
    contact_incidence: &'a mut [u32],
    membrane: crate::membrane::Store<'a>,
    loops: crate::ring_loop::Store<'a>,
    n_nodes: usize,
    n_bonds: usize,
    n_walls: usize,
    n_shapes: usize,
    n_pairs: usize,
    /// Pairs `[0, n_shape_pairs)` are shape pairs, the rest node–wall pairs.
    n_shape_pairs: usize,
    materials: heapless::Vec<Material, MAX_MATERIALS>,
    overrides: heapless::Vec<PairOverride, MAX_OVERRIDES>,
    laws: [PairLaw; MAX_MATERIALS * MAX_MATERIALS],
    params: Params,
    time: Real,
    steps: u64,
    /// Work the walls' prescribed motion has done since the start, J.
    wall_work: Real,
    /// Energy dissipated by contact pairs that have left the neighbour list, J.
    contact_work_banked: Real,
    /// Energy the contacts gave back beyond what they stored: the sum of the negative steps
    /// of their total dissipation, J.
    contact_created: Real,
    stats: StepStats,
    prepared: bool,
    rebuild: bool,
    bonds_broken: u32,
    laws_key: usize,
    /// Step of the last neighbour-list build.
    last_build: u64,
    /// The base margin in half skins (1, 2, 4 … [`neighbours::MAX_MARGIN_SCALE`]): doubled when
    /// motion forces rebuilds in quick succession, halved when the list lasts long.
    margin_scale: Real,
    cuts: Cuts,
}

fn full(store: Store, capacity: usize) -> Error {
    Error::CapacityFull {
        store,
        capacity: capacity as u32,
    }
}

impl<'a> World<'a> {
    /// An empty world in the given buffers.
    pub fn new(buffers: Buffers<'a>, params: Params) -> Result<Self> {
        let (n, b, s, p) = (
            buffers.nodes.len(),
            buffers.bonds.len(),
            buffers.shapes.len(),
            buffers.pairs.len(),
        );
        let short = |got: usize, want: usize| got < want;
        if short(buffers.node_state.len(), values(col::COUNT, n)) {
            return Err(full(Store::Nodes, buffers.node_state.len() / col::COUNT));
        }
        if short(buffers.bond_ends.len(), b)
            || short(buffers.bond_params.len(), values(param::COUNT, b))
            || short(buffers.bond_state.len(), values(state::COUNT, b))
            || short(buffers.bond_keys.len(), b)
            || short(buffers.bond_incidence.len(), INCIDENCE_PER_BOND * b)
        {
            return Err(full(
                Store::Bonds,
                buffers.bond_keys.len().min(buffers.bond_ends.len()),
            ));
        }
        if short(buffers.pairs_scratch.len(), p)
            || short(buffers.pair_flags.len(), p)
            || short(buffers.contact_incidence.len(), INCIDENCE_PER_PAIR * p)
        {
            return Err(full(Store::ContactPairs, buffers.pairs_scratch.len()));
        }
        if short(buffers.grid.len(), s)
            || short(buffers.grid_tables.len(), GRID_TABLES_PER_SHAPE * s)
        {
            return Err(full(Store::BroadPhase, buffers.grid.len()));
        }
        Ok(World {
            info: buffers.nodes,
            nodes: Columns::new(buffers.node_state, n),
            bonds: buffers.bonds,
            ends: buffers.bond_ends,
            bond_params: Columns::new(buffers.bond_params, b),
            bond_state: Columns::new(buffers.bond_state, b),
            walls: buffers.walls,
            shapes: buffers.shapes,
            pairs: buffers.pairs,
            scratch: buffers.pairs_scratch,
            pair_flags: buffers.pair_flags,
            grid: buffers.grid,
            grid_tables: buffers.grid_tables,
            bond_keys: buffers.bond_keys,
            bond_incidence: buffers.bond_incidence,
            contact_incidence: buffers.contact_incidence,
            membrane: crate::membrane::Store::new(crate::membrane::MembraneBuffers::empty()),
            loops: crate::ring_loop::Store::new(crate::ring_loop::LoopBuffers::empty()),
            n_nodes: 0,
            n_bonds: 0,
            n_walls: 0,
            n_shapes: 0,
            n_pairs: 0,
            n_shape_pairs: 0,
            materials: heapless::Vec::new(),
            overrides: heapless::Vec::new(),
            laws: [PairLaw::EMPTY; MAX_MATERIALS * MAX_MATERIALS],
            params,
            time: 0.0,
            steps: 0,
            wall_work: 0.0,
            contact_work_banked: 0.0,
            contact_created: 0.0,
            stats: StepStats::default(),
            prepared: false,
            rebuild: true,
            bonds_broken: 0,
            laws_key: 0,
            last_build: 0,
            margin_scale: 1.0,
            cuts: Cuts::default(),
        })
    }

    // ----- reading ------------------------------------------------------------------------

    /// Run parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }
    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.n_nodes
    }
    /// Node `i` as it is now (its hot state and its description); panics if `i` is out of
    /// range, like slice indexing.
    pub fn node(&self, i: usize) -> Node {
        assert!(i < self.n_nodes, "node {i} of {}", self.n_nodes);
        let c = &self.nodes;
        let n = &self.info[i];
        let [qx, qy, qz, qw] = c.get4(col::ROT, i);
        Node {
            pos: Vec3::from_array(c.get3(col::POS, i)),
            vel: Vec3::from_array(c.get3(col::VEL, i)),
            rot: Quat::from_xyzw(qx, qy, qz, qw),
            angvel: Vec3::from_array(c.get3(col::SPIN, i)),
            force: Vec3::from_array(c.get3(col::FORCE, i)),
            torque: Vec3::from_array(c.get3(col::TORQUE, i)),
            mass: n.mass,
            inertia: n.inertia,
            radius: n.radius,
            motion: n.motion,
            material: n.material,
            flags: n.flags,
            tag: n.tag,
            vertex_owner: n.vertex_owner,
            applied_force: n.applied_force,
            applied_torque: n.applied_torque,
        }
    }
    /// Position of node `i` (faster than [`World::node`]).
    #[inline]
    pub fn position(&self, i: usize) -> Vec3 {
        Vec3::from_array(self.nodes.get3(col::POS, i))
    }
    /// Velocity of node `i`.
    #[inline]
    pub fn velocity(&self, i: usize) -> Vec3 {
        Vec3::from_array(self.nodes.get3(col::VEL, i))
    }
    /// Tag of node `i`.
    #[inline]
    pub fn tag(&self, i: usize) -> u32 {
        self.info[i].tag
    }
    /// Every node as it is now, in index order.
    pub fn nodes(&self) -> impl ExactSizeIterator<Item = Node> + '_ {
        (0..self.n_nodes).map(|i| self.node(i))
    }
    /// Changes node `i` through `edit` (any field but the read-only ones: `force`, `torque`,
    /// `vertex_owner`); the model is prepared again before the next step, and a moved node is
    /// caught by the broad phase.
    pub fn edit_node(&mut self, i: usize, edit: impl FnOnce(&mut Node)) -> Result<()> {
        if i >= self.n_nodes {
            return Err(Error::InvalidIndex {
                what: "node",
                index: i as u32,
            });
        }
        let mut n = self.node(i);
        edit(&mut n);
        prepare::check_node(&n)?;
        let keep = self.info[i];
        self.info[i] = NodeInfo {
            incidence: keep.incidence,
            vertex_owner: keep.vertex_owner,
            stiffness: keep.stiffness,
            boundary_work: keep.boundary_work,
            ..NodeInfo::of(&n)
        };
        self.write_node(i, &n);
        self.prepared = false;
        Ok(())
    }
    /// Bonds.
    pub fn bonds(&self) -> &[Bond] {
        &self.bonds[..self.n_bonds]
    }
    /// Bonds, mutable (e.g. to drop a capsule); the model is prepared again before the next
    /// step.
    pub fn bonds_mut(&mut self) -> &mut [Bond] {
        self.prepared = false;
        &mut self.bonds[..self.n_bonds]
    }
    /// The loads of bond `i` at its last update: the forces it applies (elastic and
    /// damping), its elastic resultants and strain energy, and whether it met its breakage
    /// criterion. Zero for a bond broken before the last step.
    pub fn bond_loads(&self, i: usize) -> BondLoads {
        let b = &self.bonds[..self.n_bonds][i];
        let broke_last_step = b.broken && b.broken_at == self.steps;
        if b.broken && !broke_last_step {
            return BondLoads::default();
        }
        let st = &self.bond_state;
        let mut out = b.resultants(&self.deformation(i));
        out.force_b = Vec3::from_array(st.get3(state::FORCE_B, i));
        out.force_a = -out.force_b;
        out.torque_a = Vec3::from_array(st.get3(state::TORQUE_A, i));
        out.torque_b = Vec3::from_array(st.get3(state::TORQUE_B, i));
        out.axial = st.get(state::AXIAL, i);
        out.plastic_work = b.last_plastic_work;
        out.breaks = broke_last_step;
        out
    }
    /// Elastic axial force of bond `i` at its last update, tension positive, N (0 once
    /// broken).
    #[inline]
    pub fn bond_axial(&self, i: usize) -> Real {
        self.bond_state.get(state::AXIAL, i)
    }
    /// How near bond `i`'s last loads brought it to breaking: the larger of `σ/σ_T` and
    /// `τ_eff/τ` of its breakage criterion (the axial stress alone for a bond that fails
    /// axially only; 1 or more breaks it, 0 if unbreakable); `None` for a broken bond or one
    /// that is not a beam.
    pub fn bond_utilisation(&self, i: usize) -> Option<Real> {
        let b = &self.bonds[..self.n_bonds][i];
        if !matches!(b.law, BondLaw::Beam(_)) || b.broken {
            return None;
        }
        Some(self.bond_state.get(state::UTILISATION, i))
    }
    /// Bond `i`'s deformation at its last update.
    fn deformation(&self, i: usize) -> crate::bond::beam::Deformation<Real> {
        use crate::num::V3;
        let st = &self.bond_state;
        crate::bond::beam::Deformation {
            stretch: st.get(state::STRETCH, i),
            theta_a: V3::from_array(st.get3(state::THETA_A, i)),
            theta_b: V3::from_array(st.get3(state::THETA_B, i)),
        }
    }
    /// Walls.
    pub fn walls(&self) -> &[Wall] {
        &self.walls[..self.n_walls]
    }
    /// Walls, mutable (e.g. to change a plate's velocity).
    pub fn walls_mut(&mut self) -> &mut [Wall] {
        &mut self.walls[..self.n_walls]
    }
    /// Contact shapes (valid after [`World::prepare`]).
    pub fn shapes(&self) -> &[Shape] {
        &self.shapes[..self.n_shapes]
    }
    /// Candidate contact pairs with their last loads.
    pub fn pairs(&self) -> &[ContactPair] {
        &self.pairs[..self.n_pairs]
    }
    /// The contact materials.
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }
    /// Simulated time, s.
    pub fn time(&self) -> Real {
        self.time
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// Statistics of the last step.
    pub fn stats(&self) -> StepStats {
        self.stats
    }
    /// Bonds broken since the start.
    pub fn bonds_broken(&self) -> u32 {
        self.bonds_broken
    }

    /// Writes a node's hot state from its description.
    fn write_node(&mut self, i: usize, n: &Node) {
        let c = &mut self.nodes;
        let (vel, spin) = match n.motion {
            crate::node::Motion::Free => (n.vel, n.angvel),
            crate::node::Motion::Fixed => (Vec3::ZERO, Vec3::ZERO),
            crate::node::Motion::Pinned => (Vec3::ZERO, n.angvel),
            crate::node::Motion::Prescribed {
                velocity,
                angular_velocity,
            } => (
                Vec3::from_array(velocity),
                Vec3::from_array(angular_velocity),
            ),
        };
        c.set3(col::POS, i, n.pos.to_array());
        c.set3(col::VEL, i, vel.to_array());
        c.set4(col::ROT, i, n.rot.to_array());
        c.set3(col::SPIN, i, spin.to_array());
        c.set(col::INV_MASS, i, n.inv_mass());
        c.set(col::INV_INERTIA, i, n.inv_inertia());
        c.set(col::MASS, i, if n.is_free() { n.mass } else { 0.0 });
        c.set(col::INERTIA, i, if n.rotates() { n.inertia } else { 0.0 });
    }
}
