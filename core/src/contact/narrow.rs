//! The narrow phase: for each candidate pair, whether its shapes touch, where, and how fast
//! they move there; then its contact law.
//!
//! Each pair knows its query from when it was made ([`Geometry`]) and the nodes of its
//! shapes, so a pair of spheres (the granular case) goes straight to a centre distance
//! compared on squares, with no segment closest-point query and no look-up of its shapes.

use super::curvature;
use super::geometry::{closest_between_segments, closest_on_segment};
use super::law::{
    law, normal_code, resolve, ContactPoint, Hist, History, LawParams, Point, DASHPOT, HERTZ,
    LINEAR,
};
use super::{ContactLoads, ContactPair, Geometry, PairLaw, Shape};
use crate::bond::{kind, param};
use crate::columns::ColumnsRef;
use crate::node::{col, NodeInfo};
use crate::num::{Wide, LANES, V3};
use crate::real::{m, Real, Vec3};
use crate::wall::Wall;
use crate::world::MAX_MATERIALS;

/// What the narrow phase reads: the state after the drift, shared by all pairs.
pub(crate) struct Narrow<'w> {
    pub nodes: ColumnsRef<'w, { col::COUNT }>,
    pub info: &'w [NodeInfo],
    pub shapes: &'w [Shape],
    pub bond_params: ColumnsRef<'w, { param::COUNT }>,
    /// Membrane triangles, their first shape index and the membrane incidence list.
    pub triangles: &'w [crate::membrane::Triangle],
    pub first_triangle: u32,
    pub membrane_incidence: &'w [u32],
    pub walls: &'w [Wall],
    pub laws: &'w [PairLaw; MAX_MATERIALS * MAX_MATERIALS],
}

/// A pair that stopped touching: whatever its springs still held is lost with its history
/// (returned as dissipated).
#[inline(always)]
fn separate(pair: &mut ContactPair) -> Real {
    let lost = pair.history.energy;
    pair.loads = ContactLoads::EMPTY;
    pair.touching = false;
    pair.history = History::EMPTY;
    lost
}

/// The lanes of a vector.
#[inline(always)]
fn arrays<W: Wide>(x: V3<W>) -> [[Real; LANES]; 3] {
    [x.x.to_array(), x.y.to_array(), x.z.to_array()]
}

/// What a block of pairs did in a step.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct BlockTally {
    /// Pairs touching.
    pub touching: u32,
    /// Energy the block's contacts dissipated, in units of [`super::TALLY_UNITS_PER_J`].
    pub tally: i64,
}

/// Up to four touching contacts waiting for the law.
#[derive(Clone, Copy)]
struct Lane4 {
    pair: [usize; LANES],
    point: [ContactPoint; LANES],
    len: usize,
}

impl Lane4 {
    const EMPTY: Lane4 = Lane4 {
        pair: [0; LANES],
        point: [ContactPoint {
            normal: Vec3::Z,
            overlap: 0.0,
            lever_1: Vec3::ZERO,
            lever_2: Vec3::ZERO,
            rel_velocity: Vec3::ZERO,
            rel_angvel: Vec3::ZERO,
            inv_mass: 1.0,
            radius: 1.0,
        }; LANES],
        len: 0,
    };

    #[inline(always)]
    fn push(&mut self, pair: usize, point: ContactPoint) {
        self.pair[self.len] = pair;
        self.point[self.len] = point;
        self.len += 1;
    }
}

/// Batch slots: one per normal law ([`normal_code`]) without rolling resistance, then one per
/// normal law with it ([`ROLLING_SLOT`] + the code).
const SLOTS: usize = 6;
/// Offset of the rolling-resistance slots.
const ROLLING_SLOT: u8 = 3;

/// The waiting contacts, by slot.
struct Batch {
    waiting: [Lane4; SLOTS],
}

impl Batch {
    const EMPTY: Batch = Batch {
        waiting: [Lane4::EMPTY; SLOTS],
    };
}

/// The kinematics of a node the narrow phase reads.
pub(super) struct Kin {
    pub pos: Vec3,
    pub vel: Vec3,
    pub spin: Vec3,
    pub inv_mass: Real,
}

impl Narrow<'_> {
    #[inline(always)]
    pub(super) fn v3(&self, c: usize, i: u32) -> Vec3 {
        Vec3::from_array(self.nodes.get3(c, i as usize))
    }

    #[inline(always)]
    pub(super) fn kin(&self, i: u32) -> Kin {
        Kin {
            pos: self.v3(col::POS, i),
            vel: self.v3(col::VEL, i),
            spin: self.v3(col::SPIN, i),
            inv_mass: self.nodes.get(col::INV_MASS, i as usize),
        }
    }

    /// Narrow phase and contact law of a candidate pair; writes its loads and history and
    /// returns the energy it dissipated in this step.
    #[inline]
    pub(crate) fn resolve(&self, pair: &mut ContactPair, dt: Real) -> Real {
        let point = match pair.geometry {
            Geometry::SphereSphere => self.spheres(pair),
            Geometry::NodeWall => self.wall(pair),
            Geometry::SphereTriangle => self.sphere_triangle(pair),
            _ => self.segments(pair),
        };
        match point {
            Some(cp) => {
                let law = &self.laws[pair.law as usize];
                let last = if pair.touching {
                    pair.loads.force
                } else {
                    Vec3::ZERO
                };
                let (loads, dissipated) = resolve(law, &cp, &mut pair.history, last, dt);
                pair.loads = loads;
                pair.touching = true;
                dissipated
            }
            None if pair.touching => separate(pair),
            None => 0.0,
        }
    }

    /// Narrow phase and contact law of every pair of a block: touching sphere–sphere and
    /// node–wall contacts go through the law four at a time ([`law::law`] over lanes of `W`,
    /// grouped by normal law and by whether they have rolling resistance), the rest one at a
    /// time; either way each pair gets the bits of [`Narrow::resolve`]'s law. Adds each pair's dissipation to its total and
    /// returns how many touch and the block's dissipation this step.
    #[inline(always)]
    pub(crate) fn resolve_block<W: Wide>(&self, pairs: &mut [ContactPair], dt: Real) -> BlockTally {
        let mut batch = Batch::EMPTY;
        let mut touching = 0u32;
        let mut tally = 0i64;
        for k in 0..pairs.len() {
            let pair = &mut pairs[k];
            let batched = match pair.geometry {
                Geometry::SphereSphere | Geometry::NodeWall => {
                    let law = &self.laws[pair.law as usize];
                    let rolling = if law.rolling > 0.0 { ROLLING_SLOT } else { 0 };
                    Some(normal_code(law.kind) + rolling)
                }
                _ => None,
            };
            let Some(normal) = batched else {
                let d = self.resolve(pair, dt);
                pair.book(d, &mut tally);
                touching += pair.touching as u32;
                continue;
            };
            let point = match pair.geometry {
                Geometry::SphereSphere => self.spheres(pair),
                _ => self.wall(pair),
            };
            match point {
                Some(cp) => {
                    touching += 1;
                    let slot = &mut batch.waiting[normal as usize];
                    slot.push(k, cp);
                    if slot.len == LANES {
                        let full = core::mem::replace(slot, Lane4::EMPTY);
                        self.laws4::<W>(pairs, &full, normal, dt, &mut tally);
                    }
                }
                None => {
                    if pair.touching {
                        let d = separate(pair);
                        pair.book(d, &mut tally);
                    }
                }
            }
        }
        for (normal, part) in batch.waiting.iter().enumerate() {
            if part.len > 0 {
                self.laws4::<W>(pairs, part, normal as u8, dt, &mut tally);
            }
        }
        BlockTally { touching, tally }
    }

    /// The contact law of up to four touching pairs of `pairs` side by side (empty lanes
    /// repeat the first and are not written back); `slot` is their batch slot.
    #[inline(always)]
    fn laws4<W: Wide>(
        &self,
        pairs: &mut [ContactPair],
        b: &Lane4,
        slot: u8,
        dt: Real,
        tally: &mut i64,
    ) {
        let (normal, rolling) = (slot % ROLLING_SLOT, slot >= ROLLING_SLOT);
        let idx: [usize; LANES] = core::array::from_fn(|k| b.pair[if k < b.len { k } else { 0 }]);
        let cps: [&ContactPoint; LANES] =
            core::array::from_fn(|k| &b.point[if k < b.len { k } else { 0 }]);
        let laws: [LawParams<Real>; LANES] =
            core::array::from_fn(|k| LawParams::of(&self.laws[pairs[idx[k]].law as usize]));
        let hist: [(History, Vec3); LANES] = core::array::from_fn(|k| {
            let p = &pairs[idx[k]];
            (
                p.history,
                if p.touching {
                    p.loads.force
                } else {
                    Vec3::ZERO
                },
            )
        });
        // Four lanes of an expression in `k` (written out: no closure, so that the lane type's
        // instructions are inlined into the AVX2 build).
        macro_rules! s {
            ($k:ident => $e:expr) => {
                W::set(
                    {
                        let $k = 0;
                        $e
                    },
                    {
                        let $k = 1;
                        $e
                    },
                    {
                        let $k = 2;
                        $e
                    },
                    {
                        let $k = 3;
                        $e
                    },
                )
            };
        }
        macro_rules! v {
            ($k:ident => $e:expr) => {
                V3::new(s!($k => $e.x), s!($k => $e.y), s!($k => $e.z))
            };
        }
        let lp = LawParams {
            stiffness: s!(k => laws[k].stiffness),
            tangential: s!(k => laws[k].tangential),
            alpha: s!(k => laws[k].alpha),
            damping_ratio: s!(k => laws[k].damping_ratio),
            friction: s!(k => laws[k].friction),
            rolling: if rolling {
                s!(k => laws[k].rolling)
            } else {
                W::splat(0.0)
            },
        };
        let point = Point {
            normal: v!(k => cps[k].normal),
            overlap: s!(k => cps[k].overlap),
            lever_1: v!(k => cps[k].lever_1),
            lever_2: v!(k => cps[k].lever_2),
            rel_velocity: v!(k => cps[k].rel_velocity),
            rel_angvel: v!(k => cps[k].rel_angvel),
            inv_mass: s!(k => cps[k].inv_mass),
            radius: s!(k => cps[k].radius),
        };
        let mut h = Hist {
            tangential: v!(k => hist[k].0.tangential),
            rolling: if rolling {
                v!(k => hist[k].0.rolling)
            } else {
                V3::zero()
            },
            energy: s!(k => hist[k].0.energy),
            rolling_torque: if rolling {
                v!(k => hist[k].0.rolling_torque)
            } else {
                V3::zero()
            },
            last_force: v!(k => hist[k].1),
        };
        let dtw = W::splat(dt);
        let out = match (normal, rolling) {
            (HERTZ, false) => law::<W, HERTZ, false>(&lp, &point, &mut h, dtw),
            (LINEAR, false) => law::<W, LINEAR, false>(&lp, &point, &mut h, dtw),
            (_, false) => law::<W, DASHPOT, false>(&lp, &point, &mut h, dtw),
            (HERTZ, true) => law::<W, HERTZ, true>(&lp, &point, &mut h, dtw),
            (LINEAR, true) => law::<W, LINEAR, true>(&lp, &point, &mut h, dtw),
            (_, true) => law::<W, DASHPOT, true>(&lp, &point, &mut h, dtw),
        };
        let (force, t1, t2) = (
            arrays(out.force),
            arrays(out.torque_1),
            arrays(out.torque_2),
        );
        let (xi, energy) = (arrays(h.tangential), h.energy.to_array());
        let (roll, roll_torque) = (arrays(h.rolling), arrays(h.rolling_torque));
        let (fnorm, diss) = (out.normal_force.to_array(), out.dissipated.to_array());
        let at = |x: &[[Real; LANES]; 3], k: usize| Vec3::new(x[0][k], x[1][k], x[2][k]);
        for k in 0..b.len {
            let p = &mut pairs[idx[k]];
            p.loads = ContactLoads {
                force: at(&force, k),
                torque_1: at(&t1, k),
                torque_2: at(&t2, k),
                normal_force: fnorm[k],
            };
            p.history = History {
                tangential: at(&xi, k),
                rolling: at(&roll, k),
                energy: energy[k],
                rolling_torque: at(&roll_torque, k),
            };
            p.touching = true;
            p.book(diss[k], tally);
        }
    }

    /// Two spheres: centre distance on squares first.
    #[inline(always)]
    fn spheres(&self, pair: &mut ContactPair) -> Option<ContactPoint> {
        let (i, j) = (pair.nodes[0], pair.nodes[2]);
        let (r1, r2) = (pair.radii[0], pair.radii[1]);
        let (pi, pj) = (self.v3(col::POS, i), self.v3(col::POS, j));
        let d = pi - pj;
        let dist2 = d.length_squared();
        let reach = r1 + r2;
        if !(dist2 < reach * reach) {
            return None;
        }
        let (a, b) = (self.kin(i), self.kin(j));
        let inv_mass = a.inv_mass + b.inv_mass;
        if !(inv_mass > 0.0) {
            return None;
        }
        let dist = m::sqrt(dist2);
        let overlap = reach - dist;
        let normal = if dist > 0.0 { d / dist } else { Vec3::Z };
        let lever_1 = normal * -(r1 - 0.5 * overlap);
        let lever_2 = normal * (r2 - 0.5 * overlap);
        pair.s = 0.0;
        pair.t = 0.0;
        Some(ContactPoint {
            normal,
            overlap,
            lever_1,
            lever_2,
            rel_velocity: (a.vel + a.spin.cross(lever_1)) - (b.vel + b.spin.cross(lever_2)),
            rel_angvel: a.spin - b.spin,
            inv_mass,
            radius: curvature::spheres(r1, r2),
        })
    }

    /// A segment's contact at an end counts only if the segment owns that vertex.
    #[inline(always)]
    fn owns_vertex(&self, a: u32, b: u32, s: Real, shape: u32) -> bool {
        if s == 0.0 {
            self.info[a as usize].vertex_owner == shape
        } else if s == 1.0 {
            self.info[b as usize].vertex_owner == shape
        } else {
            true
        }
    }

    #[inline(always)]
    fn broken(&self, shape: u32) -> bool {
        let bond = self.shapes[shape as usize].bond;
        self.bond_params.get(param::KIND, bond as usize) == kind::BROKEN as Real
    }

    /// A pair with at least one segment.
    fn segments(&self, pair: &mut ContactPair) -> Option<ContactPoint> {
        let seg_i = matches!(
            pair.geometry,
            Geometry::SegmentSphere | Geometry::SegmentSegment
        );
        let seg_j = matches!(
            pair.geometry,
            Geometry::SphereSegment | Geometry::SegmentSegment
        );
        if (seg_i && self.broken(pair.i)) || (seg_j && self.broken(pair.j)) {
            return None;
        }
        let [a0, a1, b0, b1] = pair.nodes;
        let (pa0, pa1, pb0, pb1) = (
            self.v3(col::POS, a0),
            self.v3(col::POS, a1),
            self.v3(col::POS, b0),
            self.v3(col::POS, b1),
        );
        let (s, t) = match (seg_i, seg_j) {
            (false, true) => (0.0, closest_on_segment(pa0, pb0, pb1)),
            (true, false) => (closest_on_segment(pb0, pa0, pa1), 0.0),
            _ => closest_between_segments(pa0, pa1, pb0, pb1),
        };
        if seg_i && !self.owns_vertex(a0, a1, s, pair.i) {
            return None;
        }
        if seg_j && !self.owns_vertex(b0, b1, t, pair.j) {
            return None;
        }
        let p = pa0 + (pa1 - pa0) * s;
        let q = pb0 + (pb1 - pb0) * t;
        let d = p - q;
        let dist2 = d.length_squared();
        let (r1, r2) = (pair.radii[0], pair.radii[1]);
        let reach = r1 + r2;
        if !(dist2 < reach * reach) {
            return None;
        }
        let (ka0, ka1, kb0, kb1) = (self.kin(a0), self.kin(a1), self.kin(b0), self.kin(b1));
        let inv_mass = (1.0 - s) * (1.0 - s) * ka0.inv_mass
            + s * s * ka1.inv_mass
            + (1.0 - t) * (1.0 - t) * kb0.inv_mass
            + t * t * kb1.inv_mass;
        if !(inv_mass > 0.0) {
            return None;
        }
        let dist = m::sqrt(dist2);
        let overlap = reach - dist;
        let normal = if dist > 0.0 { d / dist } else { Vec3::Z };
        let lever_1 = normal * -(r1 - 0.5 * overlap);
        let lever_2 = normal * (r2 - 0.5 * overlap);
        let w1 = ka0.spin * (1.0 - s) + ka1.spin * s;
        let w2 = kb0.spin * (1.0 - t) + kb1.spin * t;
        let v1 = ka0.vel * (1.0 - s) + ka1.vel * s + w1.cross(lever_1);
        let v2 = kb0.vel * (1.0 - t) + kb1.vel * t + w2.cross(lever_2);
        pair.s = s;
        pair.t = t;
        Some(ContactPoint {
            normal,
            overlap,
            lever_1,
            lever_2,
            rel_velocity: v1 - v2,
            rel_angvel: w1 - w2,
            inv_mass,
            radius: match (seg_i, seg_j) {
                (false, _) => curvature::sphere_on_cylinder(r1, r2),
                (_, false) => curvature::sphere_on_cylinder(r2, r1),
                _ => curvature::crossed_cylinders(r1, r2),
            },
        })
    }

    /// A node and a wall.
    #[inline(always)]
    fn wall(&self, pair: &mut ContactPair) -> Option<ContactPoint> {
        let node = pair.nodes[0];
        let n = self.kin(node);
        let w = &self.walls[pair.j as usize];
        let radius = pair.radii[0];
        let (_, normal, dist) = w.closest(n.pos);
        let overlap = radius - dist;
        if overlap <= 0.0 || !(n.inv_mass > 0.0) {
            return None;
        }
        let lever_1 = normal * -(radius - 0.5 * overlap);
        pair.s = 0.0;
        pair.t = 0.0;
        Some(ContactPoint {
            normal,
            overlap,
            lever_1,
            lever_2: Vec3::ZERO,
            rel_velocity: n.vel + n.spin.cross(lever_1) - w.velocity,
            rel_angvel: n.spin,
            inv_mass: n.inv_mass,
            radius,
        })
    }
}
