//! The narrow phase: for each candidate pair, whether its shapes touch, where, and how fast
//! they move there; then its contact law.
//!
//! Each pair knows its query from when it was made ([`Geometry`]) and the nodes of its
//! shapes, so a pair of spheres (the granular case) goes straight to a centre distance
//! compared on squares, with no segment closest-point query and no look-up of its shapes.

use super::geometry::{closest_between_segments, closest_on_segment};
use super::law::{resolve, ContactPoint, History};
use super::{ContactLoads, ContactPair, Geometry, PairLaw, Shape};
use crate::bond::{kind, param};
use crate::columns::ColumnsRef;
use crate::node::{col, NodeInfo};
use crate::real::{m, Real, Vec3};
use crate::wall::Wall;
use crate::world::MAX_MATERIALS;

/// What the narrow phase reads: the state after the drift, shared by all pairs.
pub(crate) struct Narrow<'w> {
    pub nodes: ColumnsRef<'w, { col::COUNT }>,
    pub info: &'w [NodeInfo],
    pub shapes: &'w [Shape],
    pub bond_params: ColumnsRef<'w, { param::COUNT }>,
    pub walls: &'w [Wall],
    pub laws: &'w [PairLaw; MAX_MATERIALS * MAX_MATERIALS],
}

/// The kinematics of a node the narrow phase reads.
struct Kin {
    pos: Vec3,
    vel: Vec3,
    spin: Vec3,
    inv_mass: Real,
}

impl Narrow<'_> {
    #[inline(always)]
    fn v3(&self, c: usize, i: u32) -> Vec3 {
        Vec3::from_array(self.nodes.get3(c, i as usize))
    }

    #[inline(always)]
    fn kin(&self, i: u32) -> Kin {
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
            None => {
                // Separation: whatever the springs still held is lost with the history.
                let lost = pair.history.energy;
                pair.loads = ContactLoads::EMPTY;
                pair.touching = false;
                pair.history = History::EMPTY;
                lost
            }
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
            radius: r1 * r2 / reach,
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
            radius: r1 * r2 / reach,
        })
    }

    /// A node and a wall.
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
