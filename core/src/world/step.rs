//! The fixed-step pipeline: drift, neighbour list, bonds, breaks, contacts, node pass, walls.

use super::nodepass::{NodeBlock, NodePass};
use super::World;
use crate::bond::lanes::{BondBlock, BondStage};
use crate::bond::{kind, param};
use crate::columns::{lanes, put3, quat, vec3, Block, MAX_BLOCKS};
use crate::contact::narrow::{BlockTally, Narrow};
use crate::contact::{ContactPair, TALLY_UNITS_PER_J};
use crate::error::{Error, Result};
use crate::executor::{Executor, Reduce, Serial};
use crate::node::{col, NodeInfo};
use crate::num::{Num, Wide, LANES, Q4, V3};
use crate::real::{Real, Vec3};
use crate::rotation::{exp_libm, exp_series, renormalise};

/// A flag raised by any item of a stage (its merge is exact).
#[derive(Clone, Copy, Debug, Default)]
struct Flag(bool);

impl Reduce for Flag {
    fn merge(&mut self, o: Self) {
        self.0 |= o.0;
    }
}

/// A count over a stage's items.
#[derive(Clone, Copy, Debug, Default)]
struct Count(BlockTally);

impl Reduce for Count {
    fn merge(&mut self, o: Self) {
        self.0.touching += o.0.touching;
        self.0.tally += o.0.tally;
    }
}

/// What [`drift`] returns: velocity, spin, position, orientation, and whether the rotation's
/// series held.
type Drifted<T> = (V3<T>, V3<T>, V3<T>, Q4<T>, <T as Num>::Mask);

/// The first half kick and the drift of one node (or four), velocity Verlet: returns the new
/// velocity, spin, position and orientation, and whether the rotation's series held (else
/// the orientation must be redone with libm).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn drift<T: Num>(
    pos: V3<T>,
    vel: V3<T>,
    rot: Q4<T>,
    spin: V3<T>,
    force: V3<T>,
    torque: V3<T>,
    inv_mass: T,
    inv_inertia: T,
    half: T,
    dt: T,
) -> Drifted<T> {
    let zero = T::splat(0.0);
    let free = zero.lt(inv_mass);
    let rotates = zero.lt(inv_inertia);
    let vel = V3::select(free, vel + force.scale(half * inv_mass), vel);
    let spin = V3::select(rotates, spin + torque.scale(half * inv_inertia), spin);
    let pos = pos + vel.scale(dt);
    let (turn, series) = exp_series(spin.scale(dt));
    let turning = zero.lt(spin.dot(spin));
    let rot = Q4::select(turning, renormalise(turn.times(rot)), rot);
    (vel, spin, pos, rot, series)
}

impl World<'_> {
    /// Advances the model by one time step.
    pub fn step(&mut self) -> Result<super::StepStats> {
        self.step_with(&Serial)
    }

    /// Advances the model by one time step, running the per-node, per-bond and per-contact
    /// stages on `executor` (the result is the same to the bit for every executor).
    pub fn step_with<E: Executor>(&mut self, executor: &E) -> Result<super::StepStats> {
        if !self.prepared {
            self.prepare()?;
        }
        let dt = self.params.dt;
        self.stats = super::StepStats::default();
        let beyond = self.kick_drift(dt, executor);
        if self.rebuild || beyond || self.walls_moved() {
            if beyond && !self.rebuild {
                self.adapt_margins();
            }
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

    /// The nodes cut into the blocks of the last cut, with their records.
    fn node_blocks(&mut self) -> heapless::Vec<NodeBlock<'_>, MAX_BLOCKS> {
        let cols = self.nodes.blocks(&self.cuts.nodes);
        let mut info: &mut [NodeInfo] = &mut self.info[..self.n_nodes];
        let mut out = heapless::Vec::new();
        for cb in cols {
            let (head, tail) = core::mem::take(&mut info).split_at_mut(cb.cols.len());
            info = tail;
            let _ = out.push(NodeBlock {
                cols: cb,
                info: head,
            });
        }
        out
    }

    /// First half kick and drift of every node and wall; true if a node has moved past its
    /// margin since the last neighbour-list build.
    fn kick_drift<E: Executor>(&mut self, dt: Real, executor: &E) -> bool {
        self.cut_blocks(executor.threads());
        let beyond: Flag = {
            let mut blocks = self.node_blocks();
            executor.reduce(&mut blocks, &|b, flag| {
                flag.0 |= drift_block(&mut b.cols, dt)
            })
        };
        for w in self.walls[..self.n_walls].iter_mut() {
            w.point += w.velocity * dt;
        }
        beyond.0
    }

    /// Forces of the step: bonds (on `executor`), breaks in bond order, contacts (on
    /// `executor`), then every node's pass (on `executor`: its loads gathered in bond and
    /// pair order, the second half kick if `kick`), and the walls' forces in pair order.
    /// `kick` false is the initial force pass of [`World::prepare`] (no damping rate).
    pub(super) fn force_pass<E: Executor>(
        &mut self,
        dt: Real,
        executor: &E,
        kick: bool,
    ) -> Result<()> {
        self.cut_blocks(executor.threads());
        // Bonds.
        let breaks = {
            let stage = BondStage {
                nodes: self.nodes.view(),
                params: self.bond_params.view(),
                ends: &self.ends[..self.n_bonds],
                rates: kick,
            };
            let cols = self.bond_state.blocks(&self.cuts.bonds);
            let mut bonds: &mut [crate::bond::Bond] = &mut self.bonds[..self.n_bonds];
            let mut blocks: heapless::Vec<BondBlock<'_>, MAX_BLOCKS> = heapless::Vec::new();
            for cb in cols {
                let (head, tail) = core::mem::take(&mut bonds).split_at_mut(cb.cols.len());
                bonds = tail;
                let _ = blocks.push(BondBlock {
                    state: cb,
                    bonds: head,
                });
            }
            let flag: Flag = executor.reduce(&mut blocks, &|b, flag| flag.0 |= stage.run(b));
            flag.0
        };
        if breaks {
            self.apply_breaks();
        }
        self.membrane_pass(dt, kick, executor);
        self.loop_pass(executor);
        // Contacts: narrow phase and laws per pair (a segment whose bond broke above is gone).
        {
            let narrow = Narrow {
                nodes: self.nodes.view(),
                info: &self.info[..self.n_nodes],
                shapes: &self.shapes[..self.n_shapes],
                bond_params: self.bond_params.view(),
                triangles: &self.membrane.triangles[..self.membrane.n_triangles],
                first_triangle: self.membrane.first_shape,
                membrane_incidence: &*self.membrane.incidence,
                walls: &self.walls[..self.n_walls],
                laws: &self.laws,
            };
            let mut pairs: &mut [ContactPair] = &mut self.pairs[..self.n_pairs];
            let mut flags: &mut [u8] = &mut self.pair_flags[..self.n_pairs];
            let mut blocks: heapless::Vec<(&mut [ContactPair], &mut [u8]), MAX_BLOCKS> =
                heapless::Vec::new();
            for w in self.cuts.pairs.windows(2) {
                let (head, tail) = core::mem::take(&mut pairs).split_at_mut(w[1] - w[0]);
                let (fh, ft) = core::mem::take(&mut flags).split_at_mut(w[1] - w[0]);
                pairs = tail;
                flags = ft;
                let _ = blocks.push((head, fh));
            }
            let active: Count = executor.reduce(&mut blocks, &|(ps, fs), count| {
                let t = contact_block(&narrow, ps, dt);
                count.0.touching += t.touching;
                count.0.tally += t.tally;
                for (f, p) in fs.iter_mut().zip(ps.iter()) {
                    *f = p.touching as u8;
                }
            });
            self.stats.active_contacts = active.0.touching;
            // A step in which the contacts together dissipated less than nothing gave energy
            // back that they never stored.
            if active.0.tally < 0 {
                self.contact_created -= active.0.tally as Real / TALLY_UNITS_PER_J;
            }
        }
        // Nodes: each gathers its loads and takes its kick.
        let non_finite = {
            let pass = NodePass {
                bond_state: self.bond_state.view(),
                bond_incidence: &*self.bond_incidence,
                pairs: &self.pairs[..self.n_pairs],
                touching: &self.pair_flags[..self.n_pairs],
                contact_incidence: &*self.contact_incidence,
                triangles: &self.membrane.triangles[..self.membrane.n_triangles],
                hinges: &self.membrane.hinges[..self.membrane.n_hinges],
                membrane_incidence: &*self.membrane.incidence,
                loops: &self.loops.loops[..self.loops.n_loops],
                loop_incidence: &*self.loops.incidence,
                gravity: self.params.gravity,
                damping: self.params.global_damping,
                local: self.params.local_damping,
                dt,
                kick,
            };
            let cols = self.nodes.blocks(&self.cuts.nodes);
            let mut info: &mut [NodeInfo] = &mut self.info[..self.n_nodes];
            let mut blocks: heapless::Vec<NodeBlock<'_>, MAX_BLOCKS> = heapless::Vec::new();
            for cb in cols {
                let (head, tail) = core::mem::take(&mut info).split_at_mut(cb.cols.len());
                info = tail;
                let _ = blocks.push(NodeBlock {
                    cols: cb,
                    info: head,
                });
            }
            let flag: Flag = executor.reduce(&mut blocks, &|b, flag| flag.0 |= pass.run(b));
            flag.0
        };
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
        if non_finite {
            let c = &self.nodes;
            let node = (0..self.n_nodes)
                .position(|i| {
                    self.info[i].rotates()
                        && !(0..3).all(|k| {
                            c.get(col::POS + k, i).is_finite()
                                && c.get(col::VEL + k, i).is_finite()
                                && c.get(col::SPIN + k, i).is_finite()
                        })
                })
                .unwrap_or(0);
            return Err(Error::NonFinite { node: node as u32 });
        }
        Ok(())
    }

    /// Breaks the bonds that met their criterion this step, in bond order.
    fn apply_breaks(&mut self) {
        for bi in 0..self.n_bonds {
            if !self.bonds[bi].breaking {
                continue;
            }
            self.bonds[bi].breaking = false;
            if self.bonds[bi].broken {
                continue;
            }
            let released = self.bonds[bi]
                .resultants(&self.deformation(bi))
                .strain_energy;
            let b = &mut self.bonds[bi];
            b.broken = true;
            b.broken_at = self.steps + 1;
            b.released = released;
            self.bond_params.set(param::KIND, bi, kind::BROKEN as Real);
            self.bonds_broken += 1;
            self.stats.bonds_broken += 1;
            self.rebuild = true;
            self.hand_over_vertices(bi as u32);
        }
    }
}

/// [`Narrow::resolve_block`] on lanes of `W`.
#[inline(always)]
fn contacts_with<W: Wide>(narrow: &Narrow<'_>, pairs: &mut [ContactPair], dt: Real) -> BlockTally {
    narrow.resolve_block::<W>(pairs, dt)
}

crate::simd::with_avx2_lanes! {
    /// The narrow phase and contact laws of a block of pairs; returns how many touch and
    /// what they dissipated.
    fn contact_block<'n, 'p, 'q>(narrow: &'n Narrow<'q>, pairs: &'p mut [ContactPair], dt: Real) -> BlockTally = contacts_with
}

crate::simd::with_avx2_lanes! {
    /// Kick and drift of the nodes of a block; true if one moved past its margin.
    fn drift_block<'b, 'c>(cols: &'b mut Block<'c, { col::COUNT }>, dt: Real) -> bool = drift_inline
}

#[inline(always)]
fn drift_inline<W: Wide>(cols: &mut Block<'_, { col::COUNT }>, dt: Real) -> bool {
    let c = &mut cols.cols;
    let n = c.len();
    let mut beyond = false;
    let whole = n / LANES;
    for g in 0..whole {
        let i = g * LANES;
        let grp = c.group_mut(g);
        let before: Q4<W> = quat(grp, col::ROT);
        let (vel, spin, pos, rot, series) = drift::<W>(
            vec3(grp, col::POS),
            vec3(grp, col::VEL),
            before,
            vec3(grp, col::SPIN),
            vec3(grp, col::FORCE),
            vec3(grp, col::TORQUE),
            lanes(grp, col::INV_MASS),
            lanes(grp, col::INV_INERTIA),
            W::splat(0.5 * dt),
            W::splat(dt),
        );
        put3(grp, col::VEL, vel);
        put3(grp, col::SPIN, spin);
        put3(grp, col::POS, pos);
        grp[col::ROT] = rot.x.to_array();
        grp[col::ROT + 1] = rot.y.to_array();
        grp[col::ROT + 2] = rot.z.to_array();
        grp[col::ROT + 3] = rot.w.to_array();
        let d = pos - vec3(grp, col::ANCHOR);
        let m: W = lanes(grp, col::MARGIN);
        beyond |= W::any((m * m).lt(d.dot(d)));
        if !W::all(series) {
            let before = [
                before.x.to_array(),
                before.y.to_array(),
                before.z.to_array(),
                before.w.to_array(),
            ];
            let [bx, by, bz, bw] = before;
            for k in 0..LANES {
                if !W::mask_lane(series, k) {
                    let q = Q4::new(bx[k], by[k], bz[k], bw[k]);
                    turn_with_libm(c, i + k, q, dt);
                }
            }
        }
    }
    let i = whole * LANES;
    for i in i..n {
        let [x, y, z, w] = c.get4(col::ROT, i);
        let before = Q4::new(x, y, z, w);
        let (vel, spin, pos, rot, series) = drift(
            V3::from_array(c.get3(col::POS, i)),
            V3::from_array(c.get3(col::VEL, i)),
            before,
            V3::from_array(c.get3(col::SPIN, i)),
            V3::from_array(c.get3(col::FORCE, i)),
            V3::from_array(c.get3(col::TORQUE, i)),
            c.get(col::INV_MASS, i),
            c.get(col::INV_INERTIA, i),
            0.5 * dt,
            dt,
        );
        c.set3(col::VEL, i, [vel.x, vel.y, vel.z]);
        c.set3(col::SPIN, i, [spin.x, spin.y, spin.z]);
        c.set3(col::POS, i, [pos.x, pos.y, pos.z]);
        c.set4(col::ROT, i, [rot.x, rot.y, rot.z, rot.w]);
        if !series {
            turn_with_libm(c, i, before, dt);
        }
        let d = pos - V3::from_array(c.get3(col::ANCHOR, i));
        let m = c.get(col::MARGIN, i);
        beyond |= m * m < d.dot(d);
    }
    beyond
}

/// Node `i`'s orientation after this step's turn `spin·dt` from `before`, with libm's sine
/// and cosine: for a node turning more than 0.2 rad in a step, where the series does not hold.
#[cold]
fn turn_with_libm(
    c: &mut crate::columns::Columns<'_, { col::COUNT }>,
    i: usize,
    before: Q4<Real>,
    dt: Real,
) {
    let spin = V3::from_array(c.get3(col::SPIN, i));
    let q = renormalise(exp_libm(spin.scale(dt)).times(before));
    c.set4(col::ROT, i, [q.x, q.y, q.z, q.w]);
}
