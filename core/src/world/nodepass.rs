//! The per-node pass of a step: each node gathers the loads of its bonds and contacts, takes
//! its second half kick and adds to its own energy account.
//!
//! Each node reads its loads itself, through its *incidence lists* (caller storage,
//! [`crate::Buffers`]): the bonds it is an end of, in bond order, built once by
//! [`crate::World::prepare`], its membrane elements, in element order (triangles, then
//! hinges), and its ring loops, in loop order, built there too, and the pair ends it takes,
//! in pair order, built with every neighbour list. A node therefore adds the same values in
//! the same order whatever the blocks, and needs nothing from any other node, so the pass
//! runs on any number of threads.
//!
//! A node adds what global damping took from it and what its prescribed motion or applied
//! loads fed in to its own running totals; whether a node went non-finite is a flag whose
//! merge is exact.

use crate::bond::state;
use crate::columns::{lanes, put3, vec3, Block, ColumnsRef, Group};
use crate::contact::{ContactPair, PairKind, Shape, ENDS_PER_PAIR};
use crate::membrane::{entry, Hinge, Triangle};
use crate::node::{col, pass, Incidence, Motion, NodeInfo};
use crate::num::{Wide, LANES, V3};
use crate::real::{Real, Vec3};
use crate::ring_loop::{entry as loop_entry, RingLoop};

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
    /// The second side's triangle, its first vertex: weight `1 − s − t`, no torque.
    pub const TRI_0: u32 = 6;
    /// The second side's triangle, its second vertex: weight `s`, no torque.
    pub const TRI_1: u32 = 7;
    /// The second side's triangle, its third vertex: weight `t`, no torque.
    pub const TRI_2: u32 = 8;
    /// Bits of the role in an entry.
    pub const BITS: u32 = 4;
}

/// The nodes a pair loads and how, in a fixed order.
fn pair_ends(pair: &ContactPair, shapes: &[Shape]) -> ([(u32, u32); ENDS_PER_PAIR], usize) {
    let mut out = [(0u32, 0u32); ENDS_PER_PAIR];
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
                if sh.is_triangle() {
                    out[k] = (sh.a, role::TRI_0);
                    out[k + 1] = (sh.b, role::TRI_1);
                    out[k + 2] = (sh.c, role::TRI_2);
                    k += 3;
                } else if sh.a == sh.b {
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
/// `a`) of the bonds it is an end of, in bond order.
pub(super) fn build_bond_incidence(nodes: &mut [NodeInfo], ends: &[[u32; 2]], list: &mut [u32]) {
    build_incidence(
        nodes,
        list,
        |inc| &mut inc.bonds,
        |visit| {
            for (k, &[a, b]) in ends.iter().enumerate() {
                visit(a, (k as u32) << 1);
                visit(b, (k as u32) << 1 | 1);
            }
        },
    );
}

/// Builds the contact incidence list: for every node, `pair << 4 | role` of the pair ends it
/// takes, in pair order.
pub(super) fn build_contact_incidence(
    nodes: &mut [NodeInfo],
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
pub(super) fn build_incidence(
    nodes: &mut [NodeInfo],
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

/// A block of consecutive nodes: their hot columns and their records.
pub(crate) struct NodeBlock<'a> {
    pub cols: Block<'a, { col::COUNT }>,
    pub info: &'a mut [NodeInfo],
}

/// What every node of a pass reads: the loads of the step and its parameters.
pub(super) struct NodePass<'w> {
    pub bond_state: ColumnsRef<'w, { state::COUNT }>,
    pub bond_incidence: &'w [u32],
    pub pairs: &'w [ContactPair],
    /// Whether each pair touches (read first: most candidates do not).
    pub touching: &'w [u8],
    pub contact_incidence: &'w [u32],
    pub triangles: &'w [Triangle],
    pub hinges: &'w [Hinge],
    pub membrane_incidence: &'w [u32],
    pub loops: &'w [RingLoop],
    pub loop_incidence: &'w [u32],
    pub gravity: Vec3,
    pub damping: Real,
    /// Local damping coefficient α ([`super::Params::local_damping`]).
    pub local: Real,
    pub dt: Real,
    /// Take the second half kick (not when preparing).
    pub kick: bool,
}

/// Power a node's prescribed motion or applied loads feed in at forces `f`, `t`, W (the sign
/// as the boundary work counts it).
#[inline]
fn boundary_power(n: &NodeInfo, f: Vec3, t: Vec3, v: Vec3, w: Vec3) -> Real {
    match n.motion {
        Motion::Prescribed { .. } => -(f.dot(v) + t.dot(w)),
        Motion::Free => n.applied_force.dot(v) + n.applied_torque.dot(w),
        Motion::Pinned => n.applied_torque.dot(w),
        Motion::Fixed => 0.0,
    }
}

impl NodePass<'_> {
    /// Every node's pass in `block`: new forces (gravity, applied loads, global damping, then
    /// bond loads in bond order, then contact loads in pair order, then the local damping of
    /// the sum), the boundary power before
    /// and after, the second half kick; returns true if a node went non-finite.
    pub(super) fn run(&self, block: &mut NodeBlock<'_>) -> bool {
        pass_stage(self, block)
    }

    #[inline(always)]
    fn run_inline<W: Wide>(&self, block: &mut NodeBlock<'_>) -> bool {
        let n = block.info.len();
        let mut non_finite = false;
        for g in 0..n.div_ceil(LANES) {
            let i = g * LANES;
            if i + LANES <= n {
                if let Some(chain) = group_kind(block.cols.cols.group(g)) {
                    non_finite |= self.group::<W>(block, g, chain);
                    continue;
                }
            }
            for i in i..(i + LANES).min(n) {
                non_finite |= self.single(block, i);
            }
        }
        non_finite
    }

    /// The bond-state field `c..c + 3` of bonds `idx` (plain loads if consecutive).
    #[inline(always)]
    fn bond3<W: Wide>(&self, c: usize, idx: [Real; LANES]) -> V3<W> {
        let st = &self.bond_state;
        let j = idx[0];
        if idx[1] == j + 1.0 && idx[2] == j + 2.0 && idx[3] == j + 3.0 {
            let w = st.window(j as usize);
            V3::new(w.wide(c), w.wide(c + 1), w.wide(c + 2))
        } else {
            V3::new(
                gather(st, c, idx),
                gather(st, c + 1, idx),
                gather(st, c + 2, idx),
            )
        }
    }

    /// The lane path for the block's group `g` (four nodes that are all chain nodes, `chain`,
    /// or all without bonds); the same operations in the same order as [`NodePass::single`].
    #[inline(always)]
    fn group<W: Wide>(&self, block: &mut NodeBlock<'_>, g: usize, chain: bool) -> bool {
        let c = block.cols.cols.group_mut(g);
        let (damping, dt) = (W::splat(self.damping), W::splat(self.dt));
        let half = W::splat(0.5 * self.dt);
        let v: V3<W> = vec3(c, col::VEL);
        let w: V3<W> = vec3(c, col::SPIN);
        let (mass, inertia): (W, W) = (lanes(c, col::MASS), lanes(c, col::INERTIA));
        let gravity = V3::new(
            W::splat(self.gravity.x),
            W::splat(self.gravity.y),
            W::splat(self.gravity.z),
        );
        let mut force = gravity.scale(mass);
        let mut torque = V3::<W>::zero();
        if self.damping > 0.0 {
            force = force - v.scale(damping * mass);
            torque = torque - w.scale(damping * inertia);
            let work = lanes::<W, { col::COUNT }>(c, col::DAMPING_WORK)
                + damping * (mass * v.dot(v) + inertia * w.dot(w)) * dt;
            c[col::DAMPING_WORK] = work.to_array();
        }
        if chain {
            // As the b end of one bond, then as the a end of the other.
            let (prev, next) = (c[col::CHAIN], c[col::NEXT]);
            force = force + self.bond3(state::FORCE_B, prev);
            torque = torque + self.bond3(state::TORQUE_B, prev);
            force = force - self.bond3(state::FORCE_B, next);
            torque = torque + self.bond3(state::TORQUE_A, next);
        }
        // Contacts lane by lane, after the bonds, as the single path adds them.
        let contacts = c[col::CONTACTS];
        if contacts[0] + contacts[1] + contacts[2] + contacts[3] > 0.0 {
            let (mut f, mut t) = (
                [force.x.to_array(), force.y.to_array(), force.z.to_array()],
                [
                    torque.x.to_array(),
                    torque.y.to_array(),
                    torque.z.to_array(),
                ],
            );
            for k in 0..LANES {
                let r = block.info[g * LANES + k].incidence.contacts;
                if r[1] > r[0] {
                    let (fk, tk) = self.add_contacts(
                        r,
                        Vec3::new(f[0][k], f[1][k], f[2][k]),
                        Vec3::new(t[0][k], t[1][k], t[2][k]),
                    );
                    (f[0][k], f[1][k], f[2][k]) = (fk.x, fk.y, fk.z);
                    (t[0][k], t[1][k], t[2][k]) = (tk.x, tk.y, tk.z);
                }
            }
            force = V3::new(
                W::from_array(f[0]),
                W::from_array(f[1]),
                W::from_array(f[2]),
            );
            torque = V3::new(
                W::from_array(t[0]),
                W::from_array(t[1]),
                W::from_array(t[2]),
            );
        }
        let (force, torque) = if self.local > 0.0 {
            self.local_lanes(c, force, torque, v, w)
        } else {
            (force, torque)
        };
        put3(c, col::FORCE, force);
        put3(c, col::TORQUE, torque);
        if !self.kick {
            return false;
        }
        let zero = W::splat(0.0);
        let (inv_m, inv_i): (W, W) = (lanes(c, col::INV_MASS), lanes(c, col::INV_INERTIA));
        let v = V3::select(zero.lt(inv_m), v + force.scale(half * inv_m), v);
        let w = V3::select(zero.lt(inv_i), w + torque.scale(half * inv_i), w);
        put3(c, col::VEL, v);
        put3(c, col::SPIN, w);
        let p: V3<W> = vec3(c, col::POS);
        // A rotating node went non-finite if the sum of squares of its state is not below
        // infinity (NaN compares false).
        let all = p.dot(p) + v.dot(v) + w.dot(w);
        let ok = W::or(all.lt(W::splat(Real::INFINITY)), inv_i.le(zero));
        !W::all_of(ok)
    }

    /// The local damping of a group's four nodes, lane by lane with [`local_node`] (the
    /// single path's operations): the damped force and torque; the work goes to the group's
    /// [`col::LOCAL_WORK`].
    #[inline(always)]
    fn local_lanes<W: Wide>(
        &self,
        c: &mut Group<{ col::COUNT }>,
        force: V3<W>,
        torque: V3<W>,
        v: V3<W>,
        w: V3<W>,
    ) -> (V3<W>, V3<W>) {
        let arrays = |x: V3<W>| [x.x.to_array(), x.y.to_array(), x.z.to_array()];
        let (mut f, mut t) = (arrays(force), arrays(torque));
        let (va, wa) = (arrays(v), arrays(w));
        for k in 0..LANES {
            let at = |a: &[[Real; LANES]; 3]| Vec3::new(a[0][k], a[1][k], a[2][k]);
            let (fk, tk, work) = local_node(
                at(&f),
                at(&t),
                at(&va),
                at(&wa),
                c[col::MASS][k],
                c[col::INERTIA][k],
                self.local,
            );
            (f[0][k], f[1][k], f[2][k]) = (fk.x, fk.y, fk.z);
            (t[0][k], t[1][k], t[2][k]) = (tk.x, tk.y, tk.z);
            c[col::LOCAL_WORK][k] += work * self.dt;
        }
        let wide = |a: [[Real; LANES]; 3]| {
            V3::new(
                W::from_array(a[0]),
                W::from_array(a[1]),
                W::from_array(a[2]),
            )
        };
        (wide(f), wide(t))
    }

    /// Adds the contact loads of incidence range `r` to `force`, `torque` (in pair order).
    #[inline(always)]
    fn add_contacts(&self, r: [u32; 2], mut force: Vec3, mut torque: Vec3) -> (Vec3, Vec3) {
        for &e in &self.contact_incidence[r[0] as usize..r[1] as usize] {
            let k = (e >> role::BITS) as usize;
            if self.touching[k] == 0 {
                continue;
            }
            let p = &self.pairs[k];
            let l = &p.loads;
            let (f, t, wt) = match e & ((1 << role::BITS) - 1) {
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
                role::TRI_0 | role::TRI_1 | role::TRI_2 => {
                    let wt = match e & ((1 << role::BITS) - 1) {
                        role::TRI_0 => 1.0 - p.s - p.t,
                        role::TRI_1 => p.s,
                        _ => p.t,
                    };
                    force += -l.force * wt;
                    continue;
                }
                _ => continue, // no other roles are made
            };
            force += f * wt;
            torque += t * wt;
        }
        (force, torque)
    }

    /// Node `i` of a block alone: new forces (gravity, applied loads, global damping, then
    /// bond loads in bond order, then contact loads in pair order), the boundary power before
    /// and after, the second half kick; returns true if it went non-finite.
    #[inline(always)]
    fn single(&self, block: &mut NodeBlock<'_>, i: usize) -> bool {
        let c = &mut block.cols.cols;
        let n = &mut block.info[i];
        let st = &self.bond_state;
        let (damping, dt) = (self.damping, self.dt);
        let half = 0.5 * dt;
        let v = Vec3::from_array(c.get3(col::VEL, i));
        let w = Vec3::from_array(c.get3(col::SPIN, i));
        let boundary = n.pass & pass::BOUNDARY != 0;
        let power_before = if boundary {
            let f = Vec3::from_array(c.get3(col::FORCE, i));
            let t = Vec3::from_array(c.get3(col::TORQUE, i));
            boundary_power(n, f, t, v, w)
        } else {
            0.0
        };
        let (mass, inertia) = (c.get(col::MASS, i), c.get(col::INERTIA, i));
        let mut force = self.gravity * mass;
        let mut torque = Vec3::ZERO;
        if boundary {
            if n.is_free() {
                force += n.applied_force;
            }
            if n.rotates() {
                torque = n.applied_torque;
            }
        }
        if damping > 0.0 {
            force -= v * (damping * mass);
            torque -= w * (damping * inertia);
            let work =
                c.get(col::DAMPING_WORK, i) + damping * (mass * v.dot(v) + inertia * w.dot(w)) * dt;
            c.set(col::DAMPING_WORK, i, work);
        }
        let chain = c.get(col::CHAIN, i);
        if chain >= 0.0 {
            // A chain node: as the b end of one bond, then as the a end of the other (the lane
            // path's order).
            let (prev, next) = (chain as usize, c.get(col::NEXT, i) as usize);
            force += Vec3::from_array(st.get3(state::FORCE_B, prev));
            torque += Vec3::from_array(st.get3(state::TORQUE_B, prev));
            force -= Vec3::from_array(st.get3(state::FORCE_B, next));
            torque += Vec3::from_array(st.get3(state::TORQUE_A, next));
        } else {
            let [b0, b1] = n.incidence.bonds;
            for &e in &self.bond_incidence[b0 as usize..b1 as usize] {
                let b = (e >> 1) as usize;
                let fb = Vec3::from_array(st.get3(state::FORCE_B, b));
                if e & 1 == 0 {
                    force -= fb;
                    torque += Vec3::from_array(st.get3(state::TORQUE_A, b));
                } else {
                    force += fb;
                    torque += Vec3::from_array(st.get3(state::TORQUE_B, b));
                }
            }
        }
        let [m0, m1] = n.incidence.membrane;
        for &e in &self.membrane_incidence[m0 as usize..m1 as usize] {
            let (k, slot) = ((e >> entry::BITS) as usize, (e & entry::SLOT) as usize);
            force += if e & entry::HINGE != 0 {
                self.hinges[k].force[slot]
            } else {
                self.triangles[k].force[slot]
            };
        }
        let [l0, l1] = n.incidence.loops;
        for &e in &self.loop_incidence[l0 as usize..l1 as usize] {
            let (k, slot) = (e >> loop_entry::BITS, e & loop_entry::SLOT);
            force += self.loops[k as usize].force[slot as usize];
        }
        let (mut force, mut torque) = self.add_contacts(n.incidence.contacts, force, torque);
        if self.local > 0.0 {
            let work;
            (force, torque, work) = local_node(force, torque, v, w, mass, inertia, self.local);
            c.set(col::LOCAL_WORK, i, c.get(col::LOCAL_WORK, i) + work * dt);
        }
        c.set3(col::FORCE, i, force.to_array());
        c.set3(col::TORQUE, i, torque.to_array());
        if boundary {
            n.boundary_work += power_before * half + boundary_power(n, force, torque, v, w) * half;
        }
        if !self.kick {
            return false;
        }
        if n.is_free() {
            let v = v + force * (half * c.get(col::INV_MASS, i));
            c.set3(col::VEL, i, v.to_array());
        }
        if n.rotates() {
            let w = w + torque * (half * c.get(col::INV_INERTIA, i));
            c.set3(col::SPIN, i, w.to_array());
            let pos = Vec3::from_array(c.get3(col::POS, i));
            let v = Vec3::from_array(c.get3(col::VEL, i));
            return !(pos.is_finite() && v.is_finite() && w.is_finite());
        }
        false
    }
}

/// Cundall's local damping of one component: the force `f` less `α·|f|·sign(v)` (none at
/// `v = 0`), and the power it takes, `α·|f|·|v|` ≥ 0.
#[inline(always)]
fn local_component(f: Real, v: Real, alpha: Real) -> (Real, Real) {
    let d = alpha * f.abs();
    if v > 0.0 {
        (f - d, d * v)
    } else if v < 0.0 {
        (f + d, -(d * v))
    } else {
        (f, 0.0)
    }
}

/// The local damping of one node with `mass` and `inertia` ([`col::MASS`], [`col::INERTIA`]:
/// 0 unless it is integrated): its force and torque damped component by component against
/// its velocity `v` and spin `w`, and the power taken, W (translation, then rotation).
#[inline(always)]
fn local_node(
    force: Vec3,
    torque: Vec3,
    v: Vec3,
    w: Vec3,
    mass: Real,
    inertia: Real,
    alpha: Real,
) -> (Vec3, Vec3, Real) {
    let mut power = 0.0;
    let mut damp = |x: Vec3, u: Vec3| {
        let (fx, px) = local_component(x.x, u.x, alpha);
        let (fy, py) = local_component(x.y, u.y, alpha);
        let (fz, pz) = local_component(x.z, u.z, alpha);
        power += px + py + pz;
        Vec3::new(fx, fy, fz)
    };
    let force = if mass > 0.0 { damp(force, v) } else { force };
    let torque = if inertia > 0.0 {
        damp(torque, w)
    } else {
        torque
    };
    (force, torque, power)
}

/// Field `c` of bonds `idx`.
#[inline(always)]
fn gather<W: Wide>(st: &ColumnsRef<'_, { state::COUNT }>, c: usize, idx: [Real; LANES]) -> W {
    W::set(
        st.get(c, idx[0] as usize),
        st.get(c, idx[1] as usize),
        st.get(c, idx[2] as usize),
        st.get(c, idx[3] as usize),
    )
}

/// Whether a group of four nodes can take the lane path: `Some(true)` if all are chain
/// nodes, `Some(false)` if none has bonds, `None` otherwise.
#[inline(always)]
fn group_kind(c: &Group<{ col::COUNT }>) -> Option<bool> {
    let chain = c[col::CHAIN];
    let none = col::NO_BONDS as Real;
    if chain[0] == none && chain[1] == none && chain[2] == none && chain[3] == none {
        return Some(false);
    }
    (chain[0] >= 0.0 && chain[1] >= 0.0 && chain[2] >= 0.0 && chain[3] >= 0.0).then_some(true)
}

/// The [`col::CHAIN`] and [`col::NEXT`] values of a node from its bond incidence entries: a
/// chain node is the b end of one bond and the a end of another, nothing else.
pub(super) fn chain_of(n: &NodeInfo, bond_incidence: &[u32]) -> (Real, Real) {
    let [b0, b1] = n.incidence.bonds;
    let entries = &bond_incidence[b0 as usize..b1 as usize];
    let irregular = (col::IRREGULAR as Real, 0.0);
    // Boundary nodes, membrane nodes and loop nodes gather on the single path.
    let [m, l] = [n.incidence.membrane, n.incidence.loops];
    if n.pass & pass::BOUNDARY != 0 || m[1] > m[0] || l[1] > l[0] {
        return irregular;
    }
    match *entries {
        [] => (col::NO_BONDS as Real, 0.0),
        [x, y] if (x ^ y) & 1 == 1 => {
            let (as_b, as_a) = if x & 1 == 1 { (x, y) } else { (y, x) };
            ((as_b >> 1) as Real, (as_a >> 1) as Real)
        }
        _ => irregular,
    }
}

/// [`NodePass::run_inline`] on lanes of `W`.
#[inline(always)]
fn pass_with<W: Wide>(pass: &NodePass<'_>, block: &mut NodeBlock<'_>) -> bool {
    pass.run_inline::<W>(block)
}

crate::simd::with_avx2_lanes! {
    /// [`NodePass::run`], built for the baseline and for AVX2 ([`crate::simd`]).
    fn pass_stage<'s, 'b, 'c>(pass: &'s NodePass<'c>, block: &'s mut NodeBlock<'b>) -> bool = pass_with
}
