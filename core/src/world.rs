//! The world: the model in caller storage, and the fixed-step pipeline that advances it.
//!
//! [`World::step`] reads in order:
//! 1. **kick–drift**: half a velocity step from the last forces, then a full position step
//!    (velocity Verlet; rotations by the exact quaternion exponential);
//! 2. **neighbour list**: rebuilt by the broad phase when something moved past half the skin;
//! 3. **bonds**: each bond's loads from its two nodes; breaks are applied in bond order;
//! 4. **contacts**: narrow phase and law of each candidate pair;
//! 5. **nodes**: each node gathers gravity, global damping, its bonds' loads (in bond order)
//!    and its contacts' loads (in pair order) and takes the second half velocity step
//!    ([`crate::gather`]).
//!
//! Stages 1 and 3–5 run item by item on an [`Executor`] (threads on the host); every item
//! keeps its own dissipation and boundary work, and [`World::energy`] sums them in index
//! order when asked.

use crate::body::{flags, Motion, Node};
use crate::bond::batch;
use crate::bond::corotated::quat_from_rotation_vector;
use crate::bond::{
    BeamBond, BeamParams, Bond, BondLaw, BrakeBond, BrakeParams, ParallelBond, ParallelParams,
};
use crate::broadphase::{self, BondKey, SweepEntry};
use crate::contact::geometry::{closest_between_segments, closest_on_segment};
use crate::contact::law::{resolve, ContactLoads, ContactPoint, History};
use crate::contact::{ContactPair, Material, PairKind, PairLaw, PairOverride, Shape};
use crate::digest::Digest;
use crate::error::{Error, Result, Store};
use crate::executor::{Executor, Reduce, Serial};
use crate::gather::{self, NodePass, NonFinite};
use crate::real::{m, Real, Vec3};
use crate::storage::{Buffers, INCIDENCE_PER_BOND, INCIDENCE_PER_PAIR};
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
    /// Skin distance of the neighbour list, m.
    pub skin: Real,
    /// Highest relative impact speed the contact part of the critical step must cover, m/s.
    pub max_contact_speed: Real,
    /// Fraction of the estimated stability limit `2/ω_max` that [`World::critical_dt`] returns.
    pub dt_safety: Real,
}

impl Params {
    /// Defaults: gravity −9.81 m/s² along z, no damping, 2 mm skin, 10 m/s, safety 0.8.
    pub fn new(dt: Real) -> Self {
        Params {
            dt,
            gravity: Vec3::new(0.0, 0.0, -9.81),
            global_damping: 0.0,
            skin: 0.002,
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
}

/// Energy bookkeeping, J. [`Energy::balance`] is constant up to the integration error.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energy {
    /// Kinetic energy of free nodes (translation and rotation).
    pub kinetic: Real,
    /// Elastic energy in bonds.
    pub bond_strain: Real,
    /// Elastic energy in contact springs.
    pub contact_strain: Real,
    /// Gravitational potential of free nodes (zero at the origin).
    pub gravitational: Real,
    /// Dissipated by contact damping, sliding and rolling slip (cumulative).
    pub dissipated_contact: Real,
    /// Dissipated by bond damping (cumulative).
    pub dissipated_bond: Real,
    /// Dissipated by global damping (cumulative).
    pub dissipated_global: Real,
    /// Dissipated by plastic flow of brakes and beam hinges (cumulative).
    pub dissipated_plastic: Real,
    /// Strain energy that bonds held when they broke, released with them (cumulative).
    pub dissipated_fracture: Real,
    /// Work done on the model by prescribed nodes, moving walls and applied loads (cumulative).
    pub boundary_work: Real,
}

impl Energy {
    /// Total dissipated energy.
    pub fn dissipated(&self) -> Real {
        self.dissipated_contact
            + self.dissipated_bond
            + self.dissipated_global
            + self.dissipated_plastic
            + self.dissipated_fracture
    }
    /// Mechanical energy plus everything dissipated minus the boundary work: conserved.
    pub fn balance(&self) -> Real {
        self.kinetic
            + self.bond_strain
            + self.contact_strain
            + self.gravitational
            + self.dissipated()
            - self.boundary_work
    }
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

/// A model and its state, in caller storage.
pub struct World<'a> {
    nodes: &'a mut [Node],
    bonds: &'a mut [Bond],
    walls: &'a mut [Wall],
    shapes: &'a mut [Shape],
    pairs: &'a mut [ContactPair],
    scratch: &'a mut [ContactPair],
    sweep: &'a mut [SweepEntry],
    bond_keys: &'a mut [BondKey],
    bond_incidence: &'a mut [u32],
    contact_incidence: &'a mut [u32],
    n_nodes: usize,
    n_bonds: usize,
    n_walls: usize,
    n_shapes: usize,
    n_pairs: usize,
    /// Pairs `[0, n_shape_pairs)` are shape pairs, the rest node–wall pairs.
    n_shape_pairs: usize,
    materials: heapless::Vec<Material, MAX_MATERIALS>,
    overrides: heapless::Vec<PairOverride, MAX_OVERRIDES>,
    laws: [[PairLaw; MAX_MATERIALS]; MAX_MATERIALS],
    params: Params,
    time: Real,
    steps: u64,
    /// Work the walls' prescribed motion has done since the start, J.
    wall_work: Real,
    /// Energy dissipated by contact pairs that have left the neighbour list, J.
    contact_work_banked: Real,
    stats: StepStats,
    prepared: bool,
    rebuild: bool,
    bonds_broken: u32,
    laws_key: usize,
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
        if buffers.pairs_scratch.len() < buffers.pairs.len() {
            return Err(full(Store::ContactPairs, buffers.pairs_scratch.len()));
        }
        if buffers.sweep.len() < buffers.shapes.len() {
            return Err(full(Store::BroadPhase, buffers.sweep.len()));
        }
        if buffers.bond_keys.len() < buffers.bonds.len() {
            return Err(full(Store::Bonds, buffers.bond_keys.len()));
        }
        if buffers.bond_incidence.len() < INCIDENCE_PER_BOND * buffers.bonds.len() {
            return Err(full(
                Store::Bonds,
                buffers.bond_incidence.len() / INCIDENCE_PER_BOND,
            ));
        }
        if buffers.contact_incidence.len() < INCIDENCE_PER_PAIR * buffers.pairs.len() {
            return Err(full(
                Store::ContactPairs,
                buffers.contact_incidence.len() / INCIDENCE_PER_PAIR,
            ));
        }
        Ok(World {
            nodes: buffers.nodes,
            bonds: buffers.bonds,
            walls: buffers.walls,
            shapes: buffers.shapes,
            pairs: buffers.pairs,
            scratch: buffers.pairs_scratch,
            sweep: buffers.sweep,
            bond_keys: buffers.bond_keys,
            bond_incidence: buffers.bond_incidence,
            contact_incidence: buffers.contact_incidence,
            n_nodes: 0,
            n_bonds: 0,
            n_walls: 0,
            n_shapes: 0,
            n_pairs: 0,
            n_shape_pairs: 0,
            materials: heapless::Vec::new(),
            overrides: heapless::Vec::new(),
            laws: [[PairLaw::EMPTY; MAX_MATERIALS]; MAX_MATERIALS],
            params,
            time: 0.0,
            steps: 0,
            wall_work: 0.0,
            contact_work_banked: 0.0,
            stats: StepStats::default(),
            prepared: false,
            rebuild: true,
            bonds_broken: 0,
            laws_key: 0,
        })
    }

    // ----- building -----------------------------------------------------------------------

    /// Adds a contact material; returns its index.
    pub fn add_material(&mut self, material: Material) -> Result<u8> {
        check_positive("material.young", material.young)?;
        check_range("material.poisson", material.poisson, -1.0, 0.5)?;
        check_range("material.friction", material.friction, 0.0, Real::MAX)?;
        check_range("material.restitution", material.restitution, 1e-6, 1.0)?;
        check_range("material.rolling", material.rolling, 0.0, Real::MAX)?;
        let idx = self.materials.len() as u8;
        self.materials
            .push(material)
            .map_err(|_| full(Store::Materials, MAX_MATERIALS))?;
        self.prepared = false;
        Ok(idx)
    }

    /// Sets measured friction, restitution and rolling resistance for a pair of materials.
    pub fn set_pair(&mut self, over: PairOverride) -> Result<()> {
        check_range("pair.friction", over.friction, 0.0, Real::MAX)?;
        check_range("pair.restitution", over.restitution, 1e-6, 1.0)?;
        self.overrides
            .push(over)
            .map_err(|_| full(Store::Materials, MAX_OVERRIDES))?;
        self.prepared = false;
        Ok(())
    }

    /// Adds a node; returns its index.
    pub fn add_node(&mut self, node: Node) -> Result<u32> {
        check_positive("node.mass", node.mass)?;
        check_positive("node.inertia", node.inertia)?;
        check_range("node.radius", node.radius, 0.0, Real::MAX)?;
        if !node.pos.is_finite() || !node.vel.is_finite() {
            return Err(Error::InvalidParameter {
                name: "node.position",
                value: Real::NAN,
            });
        }
        let slot = self
            .nodes
            .get_mut(self.n_nodes)
            .ok_or(full(Store::Nodes, self.n_nodes))?;
        *slot = node;
        self.n_nodes += 1;
        self.prepared = false;
        Ok(self.n_nodes as u32 - 1)
    }

    /// Adds a wall; returns its index.
    pub fn add_wall(&mut self, wall: Wall) -> Result<u32> {
        if !wall.normal.is_finite() || !wall.point.is_finite() {
            return Err(Error::InvalidParameter {
                name: "wall.normal",
                value: Real::NAN,
            });
        }
        let cap = self.walls.len();
        let slot = self
            .walls
            .get_mut(self.n_walls)
            .ok_or(full(Store::Walls, cap))?;
        *slot = wall;
        self.n_walls += 1;
        self.prepared = false;
        Ok(self.n_walls as u32 - 1)
    }

    /// Bonds nodes `a` and `b` in their current configuration (rest length and end
    /// orientations are taken now). A `capsule_radius > 0` makes the bond a contact segment
    /// of that radius and `material`.
    pub fn add_bond(
        &mut self,
        a: u32,
        b: u32,
        spec: BondSpec,
        capsule_radius: Real,
        material: u8,
    ) -> Result<u32> {
        let n = self.n_nodes as u32;
        for idx in [a, b] {
            if idx >= n {
                return Err(Error::InvalidIndex {
                    what: "node",
                    index: idx,
                });
            }
        }
        let (na, nb) = (&self.nodes[a as usize], &self.nodes[b as usize]);
        let (ref_a, ref_b, l0) =
            crate::bond::corotated::make_reference(na, nb).ok_or(Error::InvalidParameter {
                name: "bond.length",
                value: 0.0,
            })?;
        let m_red = reduced_mass(na, nb);
        let law = match spec {
            BondSpec::Beam(p) => {
                check_positive("beam.young", p.young)?;
                check_positive("beam.shear_modulus", p.shear_modulus)?;
                check_positive("beam.radius", p.radius)?;
                check_positive("beam.shear_coefficient", p.shear_coefficient)?;
                check_range("beam.damping_ratio", p.damping_ratio, 0.0, Real::MAX)?;
                check_range("beam.bending_scale", p.bending_scale, 1e-9, 1.0)?;
                BondLaw::Beam(BeamBond::new(p, l0, m_red))
            }
            BondSpec::Parallel(p) => {
                check_positive("parallel.normal_stiffness", p.normal_stiffness)?;
                check_positive("parallel.shear_stiffness", p.shear_stiffness)?;
                check_positive("parallel.radius_multiplier", p.radius_multiplier)?;
                check_positive("parallel.node_radius", na.radius.min(nb.radius))?;
                BondLaw::Parallel(ParallelBond::new(p, na.radius, nb.radius, l0, m_red))
            }
            BondSpec::Brake(p) => {
                check_positive("brake.k1", p.k1)?;
                check_range("brake.k2", p.k2, 0.0, p.k1 * (1.0 - 1e-9))?;
                check_positive("brake.activation_force", p.activation_force)?;
                BondLaw::Brake(BrakeBond::new(p, m_red))
            }
        };
        check_range("bond.capsule_radius", capsule_radius, 0.0, Real::MAX)?;
        let cap = self.bonds.len();
        let slot = self
            .bonds
            .get_mut(self.n_bonds)
            .ok_or(full(Store::Bonds, cap))?;
        *slot = Bond {
            a,
            b,
            rest_length: l0,
            ref_a,
            ref_b,
            law,
            capsule_radius,
            material,
            broken: false,
            loads: Default::default(),
            damping_work: 0.0,
            plastic_work: 0.0,
            released: 0.0,
        };
        self.n_bonds += 1;
        self.prepared = false;
        Ok(self.n_bonds as u32 - 1)
    }

    /// Replaces the run parameters (checked again before the next step).
    pub fn set_params(&mut self, params: Params) {
        self.params = params;
        self.prepared = false;
    }

    // ----- reading ------------------------------------------------------------------------

    /// Run parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }
    /// Nodes.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes[..self.n_nodes]
    }
    /// Nodes, mutable (a moved node is caught by the broad phase's skin check).
    pub fn nodes_mut(&mut self) -> &mut [Node] {
        &mut self.nodes[..self.n_nodes]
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
    /// Energy bookkeeping after the last step.
    ///
    /// Summed over nodes, bonds and pairs in index order when called (an O(n) pass); each
    /// item keeps its own running totals of dissipation and boundary work.
    pub fn energy(&self) -> Energy {
        let g = self.params.gravity;
        let mut e = Energy {
            boundary_work: self.wall_work,
            dissipated_contact: self.contact_work_banked,
            ..Energy::default()
        };
        for n in self.nodes() {
            if n.is_free() {
                e.kinetic += n.kinetic_energy();
                e.gravitational -= n.mass * g.dot(n.pos);
            } else if let Motion::Pinned = n.motion {
                e.kinetic += 0.5 * n.inertia * n.angvel.length_squared();
            }
            e.dissipated_global += n.damping_work;
            e.boundary_work += n.boundary_work;
        }
        for b in self.bonds() {
            // A bond broken in an earlier step has zero loads; one that broke in the last
            // step still counts that step's strain.
            e.bond_strain += b.loads.strain_energy;
            e.dissipated_bond += b.damping_work;
            e.dissipated_plastic += b.plastic_work;
            if b.broken {
                // The step it broke in still counts its strain above; after that the strain
                // is gone and `released` stands for it.
                e.dissipated_fracture += b.released - b.loads.strain_energy;
            }
        }
        for p in self.pairs() {
            e.dissipated_contact += p.dissipated;
            if p.touching {
                e.contact_strain += p.loads.energy;
            }
        }
        e
    }
    /// Statistics of the last step.
    pub fn stats(&self) -> StepStats {
        self.stats
    }
    /// Bonds broken since the start.
    pub fn bonds_broken(&self) -> u32 {
        self.bonds_broken
    }
    // ----- preparing ----------------------------------------------------------------------

    /// Checks the model, builds the contact shapes and the pair laws, checks the time step
    /// against the critical one, builds the neighbour list and computes the initial forces.
    /// Called by the first [`World::step`] if not called before.
    pub fn prepare(&mut self) -> Result<()> {
        let p = self.params;
        check_positive("dt", p.dt)?;
        check_range("skin", p.skin, 0.0, Real::MAX)?;
        check_range("global_damping", p.global_damping, 0.0, Real::MAX)?;
        check_positive("max_contact_speed", p.max_contact_speed)?;
        check_range("dt_safety", p.dt_safety, 1e-6, 1.0)?;
        if !p.gravity.is_finite() {
            return Err(Error::InvalidParameter {
                name: "gravity",
                value: Real::NAN,
            });
        }
        let nm = self.materials.len();
        if nm == 0 {
            return Err(Error::InvalidIndex {
                what: "material (none defined)",
                index: 0,
            });
        }
        for n in self.nodes[..self.n_nodes].iter() {
            check_material(n.material, nm)?;
        }
        for b in self.bonds[..self.n_bonds].iter() {
            check_material(b.material, nm)?;
        }
        for w in self.walls[..self.n_walls].iter() {
            check_material(w.material, nm)?;
        }
        self.build_laws();
        self.build_shapes()?;
        self.build_bond_keys();
        gather::build_bond_incidence(
            &mut self.nodes[..self.n_nodes],
            &self.bonds[..self.n_bonds],
            self.bond_incidence,
        );
        let crit = self.critical_dt();
        if p.dt > crit {
            return Err(Error::TimeStepTooLarge {
                dt: p.dt,
                critical: crit,
            });
        }
        for p in self.pairs[..self.n_pairs].iter() {
            self.contact_work_banked += p.dissipated;
        }
        self.n_pairs = 0;
        self.rebuild_pairs()?;
        self.force_pass(0.0, &Serial, false)?;
        self.prepared = true;
        Ok(())
    }

    fn build_laws(&mut self) {
        // The restitution solve is costly (~1 ms a pair): only redo it when materials or
        // overrides were added.
        let key = self.materials.len() * 1000 + self.overrides.len() + 1;
        if self.laws_key == key {
            return;
        }
        self.laws_key = key;
        let nm = self.materials.len();
        for i in 0..nm {
            for j in 0..nm {
                let over = self.overrides.iter().rev().find(|o| {
                    (o.a as usize, o.b as usize) == (i, j) || (o.b as usize, o.a as usize) == (i, j)
                });
                self.laws[i][j] = PairLaw::combine(&self.materials[i], &self.materials[j], over);
            }
        }
    }

    fn build_shapes(&mut self) -> Result<()> {
        let cap = self.shapes.len();
        let mut k = 0usize;
        for n in self.nodes[..self.n_nodes].iter_mut() {
            n.vertex_owner = u32::MAX;
        }
        for (i, n) in self.nodes[..self.n_nodes].iter().enumerate() {
            if n.flags & flags::SPHERE != 0 {
                let slot = self.shapes.get_mut(k).ok_or(full(Store::Shapes, cap))?;
                *slot = Shape {
                    a: i as u32,
                    b: i as u32,
                    radius: n.radius,
                    material: n.material,
                    bond: u32::MAX,
                };
                k += 1;
            }
        }
        for (bi, b) in self.bonds[..self.n_bonds].iter().enumerate() {
            if b.capsule_radius > 0.0 {
                let slot = self.shapes.get_mut(k).ok_or(full(Store::Shapes, cap))?;
                *slot = Shape {
                    a: b.a,
                    b: b.b,
                    radius: b.capsule_radius,
                    material: b.material,
                    bond: bi as u32,
                };
                for v in [b.a, b.b] {
                    let node = &mut self.nodes[v as usize];
                    // A broken capsule owns nothing (as `hand_over_vertices` leaves it).
                    if node.vertex_owner == u32::MAX && !b.broken {
                        node.vertex_owner = k as u32;
                    }
                }
                k += 1;
            }
        }
        self.n_shapes = k;
        Ok(())
    }

    /// Bond `bond` has just broken: each of its end nodes whose vertex its capsule owned is
    /// handed to the first intact segment (in shape order) that still ends there, or to none.
    ///
    /// Without this the node where a wire now ends would keep a dead owner, and the surviving
    /// segment's contacts at that end would be dropped (see [`owns_vertex`]): another wire could
    /// sink into the free end unopposed and be thrown out by the whole overlap at once when the
    /// contact point left the vertex (a one-step force of 10⁸ N was seen on rockfall test 2).
    fn hand_over_vertices(&mut self, bond: u32) {
        let shapes = &self.shapes[..self.n_shapes];
        let Some(dead) = shapes.iter().position(|sh| sh.bond == bond) else {
            return;
        };
        let b = &self.bonds[bond as usize];
        for v in [b.a, b.b] {
            if self.nodes[v as usize].vertex_owner != dead as u32 {
                continue;
            }
            let heir = shapes.iter().position(|sh| {
                sh.is_segment() && (sh.a == v || sh.b == v) && !self.bonds[sh.bond as usize].broken
            });
            self.nodes[v as usize].vertex_owner = heir.map_or(u32::MAX, |k| k as u32);
        }
    }

    fn build_bond_keys(&mut self) {
        for (i, b) in self.bonds[..self.n_bonds].iter().enumerate() {
            self.bond_keys[i] = BondKey {
                key: BondKey::of(b.a, b.b),
                bond: i as u32,
            };
        }
        self.bond_keys[..self.n_bonds]
            .sort_unstable_by(|x, y| x.key.cmp(&y.key).then(x.bond.cmp(&y.bond)));
    }

    /// Estimated critical time step, s: `dt_safety · 2/ω_max`, with `ω_max²` bounded by
    /// Gershgorin's theorem on the mass-normalised bond stiffness of each node plus the
    /// stiffest contact it can make at `max_contact_speed`.
    pub fn critical_dt(&mut self) -> Real {
        if !self.prepared {
            self.build_laws();
            // Vertex owners tell which nodes make wire contact; a full capacity is reported by
            // `prepare`, here it only leaves the estimate without those nodes' contacts.
            let _ = self.build_shapes();
        }
        for n in self.nodes[..self.n_nodes].iter_mut() {
            n.stiffness = [0.0; 2];
        }
        for b in self.bonds[..self.n_bonds].iter() {
            let (ia, ib) = (b.a as usize, b.b as usize);
            let (na, nb) = (&self.nodes[ia], &self.nodes[ib]);
            let (ma, mb, ja, jb) = (
                na.inv_mass(),
                nb.inv_mass(),
                na.inv_inertia(),
                nb.inv_inertia(),
            );
            // (axial k, transverse k, trans–rot coupling, direct rot, carry rot, twist)
            let (ka, kv, kc, kd, ko, kt) = match b.law {
                BondLaw::Beam(ref bb) => (
                    bb.k_axial,
                    2.0 * bb.k_couple / b.rest_length,
                    bb.k_couple,
                    bb.k_direct,
                    bb.k_carry.abs(),
                    bb.k_twist,
                ),
                BondLaw::Parallel(ref pb) => {
                    let r2 = pb.radius * pb.radius;
                    let area = crate::real::PI * r2;
                    let i = area * r2 / 4.0;
                    let ks = pb.params.shear_stiffness * area;
                    let h = pb.half_length;
                    let kb = pb.params.normal_stiffness * i;
                    (
                        pb.params.normal_stiffness * area,
                        ks,
                        ks * h,
                        ks * h * h + kb,
                        ks * h * h + kb,
                        pb.params.shear_stiffness * 2.0 * i,
                    )
                }
                BondLaw::Brake(ref br) => (br.params.k1, 0.0, 0.0, 0.0, 0.0, 0.0),
            };
            for (me, je, mo, jo, idx) in [(ma, ja, mb, jb, ia), (mb, jb, ma, ja, ib)] {
                let sq = |x: Real| m::sqrt(x);
                let axial = ka * (me + sq(me * mo));
                let trans = kv * (me + sq(me * mo)) + kc * (sq(me * je) + sq(me * jo));
                let bend = kd * je + ko * sq(je * jo) + kc * (sq(je * me) + sq(je * mo));
                let twist = kt * (je + sq(je * jo));
                let node = &mut self.nodes[idx];
                node.stiffness[0] += axial.max(trans);
                node.stiffness[1] += bend.max(twist);
            }
        }
        let v = self.params.max_contact_speed;
        let mut lam: Real = 0.0;
        for i in 0..self.n_nodes {
            let n = self.nodes[i];
            if !n.rotates() {
                continue;
            }
            let mut contact: Real = 0.0;
            if n.flags != 0 || n.vertex_owner != u32::MAX {
                let r = if n.flags & flags::SPHERE != 0 || n.vertex_owner == u32::MAX {
                    n.radius
                } else {
                    self.shapes[n.vertex_owner as usize].radius
                };
                let mat = n.material as usize;
                for other in 0..self.materials.len() {
                    let law = &self.laws[mat][other];
                    if !(law.stiffness > 0.0) {
                        continue;
                    }
                    let m_eff = 0.5 * n.mass;
                    let k = if law.hertz {
                        let kk = (4.0 / 3.0) * law.stiffness * m::sqrt(r);
                        let delta = m::pow(2.5 * 0.5 * m_eff * v * v / kk, 0.4);
                        2.0 * law.stiffness * m::sqrt(r * delta)
                    } else {
                        law.stiffness
                    };
                    contact = contact.max(k / m_eff);
                }
            }
            let trans = if n.is_free() {
                n.stiffness[0] + contact
            } else {
                0.0
            };
            let rot = n.stiffness[1];
            lam = lam.max(trans).max(rot);
        }
        if lam <= 0.0 {
            return Real::INFINITY;
        }
        self.params.dt_safety * 2.0 / m::sqrt(lam)
    }

    // ----- stepping -----------------------------------------------------------------------

    /// Advances the model by one time step.
    pub fn step(&mut self) -> Result<StepStats> {
        self.step_with(&Serial)
    }

    /// Advances the model by one time step, running the per-node, per-bond and per-contact
    /// stages on `executor` (the result is the same to the bit for every executor).
    pub fn step_with<E: Executor>(&mut self, executor: &E) -> Result<StepStats> {
        if !self.prepared {
            self.prepare()?;
        }
        let dt = self.params.dt;
        self.stats = StepStats::default();
        let moved_sq = self.kick_drift(dt, executor);
        if self.rebuild || self.moved_past_skin(moved_sq) {
            self.rebuild_pairs()?;
            self.stats.rebuilt = true;
        }
        self.force_pass(dt, executor, true)?;
        self.time += dt;
        self.steps += 1;
        Ok(self.stats)
    }

    /// Runs `n` steps.
    pub fn run(&mut self, n: u32) -> Result<()> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// Runs `n` steps on `executor`.
    pub fn run_with<E: Executor>(&mut self, n: u32, executor: &E) -> Result<()> {
        for _ in 0..n {
            self.step_with(executor)?;
        }
        Ok(())
    }

    /// First half kick and drift of every node and wall; returns the largest squared distance
    /// a node has moved from its neighbour-list anchor.
    fn kick_drift<E: Executor>(&mut self, dt: Real, executor: &E) -> Real {
        let moved: Farthest = executor.reduce(&mut self.nodes[..self.n_nodes], &|n, far| {
            drift_node(n, dt);
            far.0 = far.0.max((n.pos - n.anchor).length_squared());
        });
        for w in self.walls[..self.n_walls].iter_mut() {
            w.point += w.velocity * dt;
        }
        moved.0
    }

    /// The neighbour list is stale: a node moved `√moved_sq` from its anchor.
    fn moved_past_skin(&self, moved_sq: Real) -> bool {
        let mut dw: Real = 0.0;
        for w in self.walls[..self.n_walls].iter() {
            dw = dw.max((w.point - w.anchor).length_squared());
        }
        let (dn, dw) = (m::sqrt(moved_sq), m::sqrt(dw));
        let skin = self.params.skin;
        2.0 * dn > skin || dn + dw > skin
    }

    /// Rebuilds the candidate pair list (broad phase), carrying contact history over.
    fn rebuild_pairs(&mut self) -> Result<()> {
        let half_skin = 0.5 * self.params.skin;
        let mut ne = 0usize;
        for (k, sh) in self.shapes[..self.n_shapes].iter().enumerate() {
            if sh.is_segment() && self.bonds[sh.bond as usize].broken {
                continue;
            }
            let (pa, pb) = (self.nodes[sh.a as usize].pos, self.nodes[sh.b as usize].pos);
            let pad = Vec3::splat(sh.radius + half_skin);
            self.sweep[ne] = SweepEntry {
                lo: pa.min(pb) - pad,
                hi: pa.max(pb) + pad,
                shape: k as u32,
            };
            ne += 1;
        }
        let axis = broadphase::widest_axis(&self.sweep[..ne]);
        broadphase::sort_entries(&mut self.sweep[..ne], axis);
        let cap = self.scratch.len();
        let mut np = 0usize;
        for i in 0..ne {
            let ei = self.sweep[i];
            for j in (i + 1)..ne {
                let ej = self.sweep[j];
                if ej.lo[axis] > ei.hi[axis] {
                    break;
                }
                if !ei.overlaps_across(&ej, axis) {
                    continue;
                }
                let (x, y) = if ei.shape < ej.shape {
                    (ei.shape, ej.shape)
                } else {
                    (ej.shape, ei.shape)
                };
                if self.excluded(x, y) {
                    continue;
                }
                let slot = self
                    .scratch
                    .get_mut(np)
                    .ok_or(full(Store::ContactPairs, cap))?;
                *slot = ContactPair::new(PairKind::Shapes, x, y);
                np += 1;
            }
        }
        let skin = self.params.skin;
        for (i, n) in self.nodes[..self.n_nodes].iter().enumerate() {
            if n.flags & flags::WALLS == 0 || !n.is_free() {
                continue;
            }
            for (w, wall) in self.walls[..self.n_walls].iter().enumerate() {
                let (_, _, dist) = wall.closest(n.pos);
                if dist - n.radius < skin {
                    let slot = self
                        .scratch
                        .get_mut(np)
                        .ok_or(full(Store::ContactPairs, cap))?;
                    *slot = ContactPair::new(PairKind::NodeWall, i as u32, w as u32);
                    np += 1;
                }
            }
        }
        self.scratch[..np].sort_unstable_by_key(|p| p.key());
        // Node–wall pairs sort after shape pairs (the kind is the key's top bit).
        self.n_shape_pairs = self.scratch[..np].partition_point(|p| p.kind == PairKind::Shapes);
        // Carry history over (both lists are sorted by key); bank what dropped pairs
        // dissipated.
        let mut o = 0usize;
        for k in 0..np {
            let key = self.scratch[k].key();
            while o < self.n_pairs && self.pairs[o].key() < key {
                self.contact_work_banked += self.pairs[o].dissipated;
                o += 1;
            }
            if o < self.n_pairs && self.pairs[o].key() == key {
                self.scratch[k].history = self.pairs[o].history;
                self.scratch[k].touching = self.pairs[o].touching;
                self.scratch[k].dissipated = self.pairs[o].dissipated;
                o += 1;
            }
        }
        for p in self.pairs[o..self.n_pairs].iter() {
            self.contact_work_banked += p.dissipated;
        }
        core::mem::swap(&mut self.pairs, &mut self.scratch);
        self.n_pairs = np;
        gather::build_contact_incidence(
            &mut self.nodes[..self.n_nodes],
            &self.pairs[..np],
            &self.shapes[..self.n_shapes],
            self.contact_incidence,
        );
        for n in self.nodes[..self.n_nodes].iter_mut() {
            n.anchor = n.pos;
        }
        for w in self.walls[..self.n_walls].iter_mut() {
            w.anchor = w.point;
        }
        self.rebuild = false;
        Ok(())
    }

    fn excluded(&self, x: u32, y: u32) -> bool {
        let (sx, sy) = (&self.shapes[x as usize], &self.shapes[y as usize]);
        if sx.a == sy.a || sx.a == sy.b || sx.b == sy.a || sx.b == sy.b {
            return true;
        }
        let nd = &self.nodes;
        if !(nd[sx.a as usize].is_free()
            || nd[sx.b as usize].is_free()
            || nd[sy.a as usize].is_free()
            || nd[sy.b as usize].is_free())
        {
            return true;
        }
        if !sx.is_segment() && !sy.is_segment() {
            let key = BondKey::of(sx.a, sy.a);
            if let Ok(k) = self.bond_keys[..self.n_bonds].binary_search_by_key(&key, |b| b.key) {
                return !self.bonds[self.bond_keys[k].bond as usize].broken;
            }
        }
        false
    }

    /// Forces of the step: bonds (on `executor`), breaks in bond order, contacts (on
    /// `executor`), then every node's pass (on `executor`: its loads gathered in bond and
    /// pair order, the second half kick if `kick`), and the walls' forces in pair order.
    /// Every item adds its dissipation and boundary work to its own running total
    /// ([`World::energy`] sums them).
    fn force_pass<E: Executor>(&mut self, dt: Real, executor: &E, kick: bool) -> Result<()> {
        // Bonds: compute from the nodes, in groups of four (the same bits as one at a time,
        // faster), the tail one by one.
        let nodes = &*self.nodes;
        let (groups, tail) = self.bonds[..self.n_bonds].as_chunks_mut::<{ batch::LANES }>();
        let mut breaks: Breaks = executor.reduce(groups, &|g, breaks| {
            batch::compute(g, nodes);
            g.iter_mut().for_each(|b| breaks.account(b, dt));
        });
        for b in tail.iter_mut() {
            b.compute(&nodes[b.a as usize], &nodes[b.b as usize]);
            breaks.account(b, dt);
        }
        if breaks.0 {
            for bi in 0..self.n_bonds {
                let b = &mut self.bonds[bi];
                if !b.broken && b.loads.breaks {
                    b.broken = true;
                    b.released = b.loads.strain_energy;
                    self.bonds_broken += 1;
                    self.stats.bonds_broken += 1;
                    self.rebuild = true;
                    self.hand_over_vertices(bi as u32);
                }
            }
        }
        // Contacts: narrow phase and laws per pair (a segment whose bond broke above is gone).
        let narrow = Narrow {
            nodes: &*self.nodes,
            bonds: &*self.bonds,
            shapes: &*self.shapes,
            walls: &*self.walls,
            laws: &self.laws,
        };
        let active: Count = executor.reduce(&mut self.pairs[..self.n_pairs], &|p, active| {
            narrow.resolve(p, dt);
            p.dissipated += p.loads.dissipated;
            active.0 += p.touching as u32;
        });
        self.stats.active_contacts = active.0;
        // Nodes: each gathers its loads and takes its kick.
        let pass = NodePass {
            bonds: &*self.bonds,
            bond_incidence: &*self.bond_incidence,
            pairs: &*self.pairs,
            contact_incidence: &*self.contact_incidence,
            gravity: self.params.gravity,
            damping: self.params.global_damping,
            dt,
            kick,
        };
        let non_finite: NonFinite =
            executor.reduce(&mut self.nodes[..self.n_nodes], &|n, bad| pass.run(n, bad));
        // Walls: power at their old forces, their new forces in pair order, power at those.
        let (mut before, mut after): (Real, Real) = (0.0, 0.0);
        for w in self.walls[..self.n_walls].iter_mut() {
            before -= w.force.dot(w.velocity);
            w.force = Vec3::ZERO;
        }
        for p in self.pairs[self.n_shape_pairs..self.n_pairs].iter() {
            if p.touching {
                self.walls[p.j as usize].force -= p.loads.force;
            }
        }
        for w in self.walls[..self.n_walls].iter() {
            after -= w.force.dot(w.velocity);
        }
        self.wall_work += before * (0.5 * dt) + after * (0.5 * dt);
        if non_finite.0 {
            let node = self.nodes[..self.n_nodes]
                .iter()
                .position(gather::is_non_finite)
                .unwrap_or(0);
            return Err(Error::NonFinite { node: node as u32 });
        }
        Ok(())
    }

    // ----- digest -------------------------------------------------------------------------

    /// 64-bit digest of the bits of the whole state: time, every node's position, velocity,
    /// orientation and spin, every bond's state, every wall's position, every contact's
    /// history.
    pub fn digest(&self) -> u64 {
        let mut d = Digest::new();
        d.u64(self.steps);
        d.real(self.time);
        for n in self.nodes() {
            d.vec3(n.pos);
            d.vec3(n.vel);
            d.quat(n.rot);
            d.vec3(n.angvel);
        }
        for b in self.bonds() {
            d.u32(b.broken as u32);
            if let BondLaw::Brake(br) = b.law {
                d.real(br.plastic_elongation);
            }
        }
        for w in self.walls() {
            d.vec3(w.point);
        }
        for p in self.pairs() {
            d.u64(p.key());
            d.u32(p.touching as u32);
            d.vec3(p.history.tangential);
            d.vec3(p.history.rolling);
        }
        d.finish()
    }
}

/// The farthest a node moved from its anchor (squared), over a stage's nodes.
#[derive(Clone, Copy, Debug, Default)]
struct Farthest(Real);

impl Reduce for Farthest {
    fn merge(&mut self, other: Self) {
        self.0 = self.0.max(other.0);
    }
}

/// Whether a bond of the stage met its breakage criterion.
#[derive(Clone, Copy, Debug, Default)]
struct Breaks(bool);

impl Breaks {
    /// Adds a bond's dissipation of this step to its totals and notes whether it breaks.
    #[inline]
    fn account(&mut self, b: &mut Bond, dt: Real) {
        if b.broken {
            return;
        }
        b.damping_work += b.loads.damping_power * dt;
        b.plastic_work += b.loads.plastic_work;
        self.0 |= b.loads.breaks;
    }
}

impl Reduce for Breaks {
    fn merge(&mut self, o: Self) {
        self.0 |= o.0;
    }
}

/// A count over a stage's items.
#[derive(Clone, Copy, Debug, Default)]
struct Count(u32);

impl Reduce for Count {
    fn merge(&mut self, o: Self) {
        self.0 += o.0;
    }
}

/// What the narrow phase reads: the state after the drift, shared by all pairs.
struct Narrow<'w> {
    nodes: &'w [Node],
    bonds: &'w [Bond],
    shapes: &'w [Shape],
    walls: &'w [Wall],
    laws: &'w [[PairLaw; MAX_MATERIALS]; MAX_MATERIALS],
}

impl Narrow<'_> {
    /// Narrow phase and contact law of a candidate pair; writes its loads and history.
    fn resolve(&self, pair: &mut ContactPair, dt: Real) {
        let point = match pair.kind {
            PairKind::Shapes => self.shape_contact(pair).map(|(cp, mi, mj, s, t)| {
                (pair.s, pair.t) = (s, t);
                (cp, mi, mj)
            }),
            PairKind::NodeWall => self.wall_contact(pair),
        };
        match point {
            Some((cp, mi, mj)) => {
                let law = &self.laws[mi as usize][mj as usize];
                pair.loads = resolve(law, &cp, &mut pair.history, dt);
                pair.touching = true;
            }
            None => {
                // Separation: whatever the springs still held is lost with the history.
                pair.loads = ContactLoads {
                    dissipated: pair.history.energy,
                    ..ContactLoads::default()
                };
                pair.touching = false;
                pair.history = History::default();
            }
        }
    }

    /// The contact point of a shape pair, its materials and the axis positions `s`, `t` of the
    /// point on each shape.
    fn shape_contact(&self, pair: &ContactPair) -> Option<(ContactPoint, u8, u8, Real, Real)> {
        let (i, j) = (pair.i, pair.j);
        let (si, sj) = (&self.shapes[i as usize], &self.shapes[j as usize]);
        if (si.is_segment() && self.bonds[si.bond as usize].broken)
            || (sj.is_segment() && self.bonds[sj.bond as usize].broken)
        {
            return None;
        }
        let nd = &self.nodes;
        let (ia0, ia1, ib0, ib1) = (
            &nd[si.a as usize],
            &nd[si.b as usize],
            &nd[sj.a as usize],
            &nd[sj.b as usize],
        );
        let (s, t) = match (si.is_segment(), sj.is_segment()) {
            (false, false) => (0.0, 0.0),
            (false, true) => (0.0, closest_on_segment(ia0.pos, ib0.pos, ib1.pos)),
            (true, false) => (closest_on_segment(ib0.pos, ia0.pos, ia1.pos), 0.0),
            (true, true) => closest_between_segments(ia0.pos, ia1.pos, ib0.pos, ib1.pos),
        };
        if si.is_segment() && !owns_vertex(ia0, ia1, s, i) {
            return None;
        }
        if sj.is_segment() && !owns_vertex(ib0, ib1, t, j) {
            return None;
        }
        let p = ia0.pos + (ia1.pos - ia0.pos) * s;
        let q = ib0.pos + (ib1.pos - ib0.pos) * t;
        let d = p - q;
        let dist = d.length();
        let overlap = si.radius + sj.radius - dist;
        if overlap <= 0.0 {
            return None;
        }
        let normal = if dist > 0.0 { d / dist } else { Vec3::Z };
        let inv_mass = (1.0 - s) * (1.0 - s) * ia0.inv_mass()
            + s * s * ia1.inv_mass()
            + (1.0 - t) * (1.0 - t) * ib0.inv_mass()
            + t * t * ib1.inv_mass();
        if inv_mass <= 0.0 {
            return None;
        }
        let lever_1 = normal * -(si.radius - 0.5 * overlap);
        let lever_2 = normal * (sj.radius - 0.5 * overlap);
        let w1 = ia0.angvel * (1.0 - s) + ia1.angvel * s;
        let w2 = ib0.angvel * (1.0 - t) + ib1.angvel * t;
        let v1 = ia0.vel * (1.0 - s) + ia1.vel * s + w1.cross(lever_1);
        let v2 = ib0.vel * (1.0 - t) + ib1.vel * t + w2.cross(lever_2);
        Some((
            ContactPoint {
                normal,
                overlap,
                lever_1,
                lever_2,
                rel_velocity: v1 - v2,
                rel_angvel: w1 - w2,
                inv_mass,
                radius: si.radius * sj.radius / (si.radius + sj.radius),
            },
            si.material,
            sj.material,
            s,
            t,
        ))
    }

    fn wall_contact(&self, pair: &ContactPair) -> Option<(ContactPoint, u8, u8)> {
        let n = &self.nodes[pair.i as usize];
        let w = &self.walls[pair.j as usize];
        let (_, normal, dist) = w.closest(n.pos);
        let overlap = n.radius - dist;
        if overlap <= 0.0 || !n.is_free() {
            return None;
        }
        let lever_1 = normal * -(n.radius - 0.5 * overlap);
        Some((
            ContactPoint {
                normal,
                overlap,
                lever_1,
                lever_2: Vec3::ZERO,
                rel_velocity: n.vel + n.angvel.cross(lever_1) - w.velocity,
                rel_angvel: n.angvel,
                inv_mass: 1.0 / n.mass,
                radius: n.radius,
            },
            n.material,
            w.material,
        ))
    }
}

/// First half kick and drift of one node (velocity Verlet).
#[inline]
fn drift_node(n: &mut Node, dt: Real) {
    let half = 0.5 * dt;
    match n.motion {
        Motion::Free => {
            n.vel += n.force * (half / n.mass);
            n.angvel += n.torque * (half / n.inertia);
        }
        Motion::Fixed => {
            n.vel = Vec3::ZERO;
            n.angvel = Vec3::ZERO;
            return;
        }
        Motion::Pinned => {
            n.vel = Vec3::ZERO;
            n.angvel += n.torque * (half / n.inertia);
        }
        Motion::Prescribed {
            velocity,
            angular_velocity,
        } => {
            n.vel = Vec3::from_array(velocity);
            n.angvel = Vec3::from_array(angular_velocity);
        }
    }
    n.pos += n.vel * dt;
    if n.angvel != Vec3::ZERO {
        n.rot = (quat_from_rotation_vector(n.angvel * dt) * n.rot).normalize();
    }
}

/// A contact at an end of segment `shape` counts only if the segment owns that vertex.
#[inline]
fn owns_vertex(a: &Node, b: &Node, s: Real, shape: u32) -> bool {
    if s == 0.0 {
        a.vertex_owner == shape
    } else if s == 1.0 {
        b.vertex_owner == shape
    } else {
        true
    }
}

fn reduced_mass(a: &Node, b: &Node) -> Real {
    match (a.is_free(), b.is_free()) {
        (true, true) => a.mass * b.mass / (a.mass + b.mass),
        (true, false) => a.mass,
        (false, true) => b.mass,
        (false, false) => a.mass.min(b.mass),
    }
}

fn check_positive(name: &'static str, value: Real) -> Result<()> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(Error::InvalidParameter { name, value })
    }
}

fn check_range(name: &'static str, value: Real, lo: Real, hi: Real) -> Result<()> {
    if value >= lo && value <= hi {
        Ok(())
    } else {
        Err(Error::InvalidParameter { name, value })
    }
}

fn check_material(index: u8, count: usize) -> Result<()> {
    if (index as usize) < count {
        Ok(())
    } else {
        Err(Error::InvalidIndex {
            what: "material",
            index: index as u32,
        })
    }
}
