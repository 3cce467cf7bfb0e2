//! The neighbour list: candidate contact pairs from the broad phase, rebuilt when a node has
//! moved past its margin, with contact history carried over from the last list.

use super::{full, World, MAX_MATERIALS};
use crate::broadphase::{BondKey, BroadEntry, Grid};
use crate::contact::geometry::closest_between_segments;
use crate::contact::{ContactPair, Geometry, PairKind, Shape};
use crate::error::{Result, Store};
use crate::node::{col, flags, NodeInfo};
use crate::real::{Real, Vec3};

/// Squared distance between two shapes that are spheres or segments (a sphere's `b` is its
/// `a`, so it is read as a segment of zero length).
fn shape_distance2(sx: &Shape, sy: &Shape, pos_of: &impl Fn(u32) -> Vec3) -> Real {
    let ends = |sh: &Shape| {
        let a = pos_of(sh.a);
        (a, if sh.is_segment() { pos_of(sh.b) } else { a })
    };
    let ((p0, p1), (q0, q1)) = (ends(sx), ends(sy));
    let (s, t) = closest_between_segments(p0, p1, q0, q1);
    ((p0 + (p1 - p0) * s) - (q0 + (q1 - q0) * t)).length_squared()
}

/// True if two shapes whose boxes overlap can come into contact before the next rebuild:
/// two spheres or a segment and a sphere or segment within their radii and margins (a
/// segment's box is loose: a long capsule across the axes has a box far larger than itself,
/// and no point of a segment moves farther than its ends' larger margin before a rebuild).
/// Pairs with a triangle are kept on their boxes.
fn may_touch(
    sx: &Shape,
    sy: &Shape,
    pos_of: &impl Fn(u32) -> Vec3,
    margin_of: &impl Fn(u32) -> Real,
) -> bool {
    if sx.is_triangle() || sy.is_triangle() {
        return true;
    }
    let margin = |sh: &Shape| margin_of(sh.a).max(margin_of(sh.b));
    let reach = sx.radius + sy.radius + margin(sx) + margin(sy);
    shape_distance2(sx, sy, pos_of) < reach * reach
}

/// A fresh candidate pair of shapes `x < y`.
fn shape_pair(x: u32, y: u32, shapes: &[Shape]) -> ContactPair {
    let (sx, sy) = (&shapes[x as usize], &shapes[y as usize]);
    if sy.is_triangle() {
        // A sphere (shapes before the triangles) and a triangle.
        return ContactPair {
            kind: PairKind::Shapes,
            i: x,
            j: y,
            geometry: Geometry::SphereTriangle,
            law: (sx.material as usize * MAX_MATERIALS + sy.material as usize) as u8,
            nodes: [sx.a, sy.a, sy.b, sy.c],
            radii: [sx.radius, sy.radius],
            ..ContactPair::EMPTY
        };
    }
    let geometry = match (sx.is_segment(), sy.is_segment()) {
        (false, false) => Geometry::SphereSphere,
        (false, true) => Geometry::SphereSegment,
        (true, false) => Geometry::SegmentSphere,
        (true, true) => Geometry::SegmentSegment,
    };
    ContactPair {
        kind: PairKind::Shapes,
        i: x,
        j: y,
        geometry,
        law: (sx.material as usize * MAX_MATERIALS + sy.material as usize) as u8,
        nodes: [sx.a, sx.b, sy.a, sy.b],
        radii: [sx.radius, sy.radius],
        ..ContactPair::EMPTY
    }
}

/// True if shapes `x`, `y` may not touch: they share a node, none of their nodes moves,
/// they are two spheres joined by an intact bond, two segments of one contact group
/// ([`crate::Bond::group`]), or a triangle and anything but a sphere (triangles are
/// touched by spheres only).
fn excluded(
    x: u32,
    y: u32,
    shapes: &[Shape],
    info: &[NodeInfo],
    keys: &[BondKey],
    bonds: &[crate::bond::Bond],
) -> bool {
    let (sx, sy) = (&shapes[x as usize], &shapes[y as usize]);
    if sx.is_triangle() || sy.is_triangle() {
        // Triangles are the last shapes: `sy` is the triangle.
        if !sx.is_sphere() || [sy.a, sy.b, sy.c].contains(&sx.a) {
            return true;
        }
        let free = |v: u32| info[v as usize].is_free();
        return !(free(sx.a) || free(sy.a) || free(sy.b) || free(sy.c));
    }
    if sx.a == sy.a || sx.a == sy.b || sx.b == sy.a || sx.b == sy.b {
        return true;
    }
    if sx.is_segment() && sy.is_segment() {
        let group = bonds[sx.bond as usize].group;
        if group != 0 && group == bonds[sy.bond as usize].group {
            return true;
        }
    }
    if !(info[sx.a as usize].is_free()
        || info[sx.b as usize].is_free()
        || info[sy.a as usize].is_free()
        || info[sy.b as usize].is_free())
    {
        return true;
    }
    if !sx.is_segment() && !sy.is_segment() {
        let key = BondKey::of(sx.a, sy.a);
        if let Ok(k) = keys.binary_search_by_key(&key, |b| b.key) {
            return !bonds[keys[k].bond as usize].broken;
        }
    }
    false
}

/// Largest base margin, in half skins.
pub(super) const MAX_MARGIN_SCALE: Real = 16.0;
/// A list that motion forces to rebuild within this many steps of the last build was too
/// tight: the base margin doubles.
const SHORT_LIST_STEPS: u64 = 16;
/// A list that lasts this many steps was looser than it needs: the base margin halves.
const LONG_LIST_STEPS: u64 = 512;

impl World<'_> {
    /// Adapts the base margin to how long the last list lasted, before a rebuild that motion
    /// forced. Nodes struck from rest (a net under an impact) have no speed to size their
    /// margin from and would force a rebuild every few steps; wider margins cost only
    /// candidate pairs that do not touch, and the list, its touching pairs and their order
    /// (so the bits) do not depend on when it was built.
    pub(super) fn adapt_margins(&mut self) {
        let lasted = self.steps - self.last_build;
        if lasted < SHORT_LIST_STEPS {
            self.margin_scale = (2.0 * self.margin_scale).min(MAX_MARGIN_SCALE);
        } else if lasted >= LONG_LIST_STEPS {
            self.margin_scale = (0.5 * self.margin_scale).max(1.0);
        }
    }

    /// Rebuilds the candidate pair list (broad phase), carrying contact history over.
    pub(super) fn rebuild_pairs(&mut self) -> Result<()> {
        self.set_margins();
        let c = &self.nodes;
        let margin_of = |i: u32| c.get(col::MARGIN, i as usize);
        let pos_of = |i: u32| Vec3::from_array(c.get3(col::POS, i as usize));
        let mut ne = 0usize;
        for (k, sh) in self.shapes[..self.n_shapes].iter().enumerate() {
            if sh.is_segment() && self.bonds[sh.bond as usize].broken {
                continue;
            }
            let (pa, pb) = (pos_of(sh.a), pos_of(sh.b));
            let mut margin = margin_of(sh.a).max(margin_of(sh.b));
            let (mut lo, mut hi) = (pa.min(pb), pa.max(pb));
            if sh.is_triangle() {
                let pc = pos_of(sh.c);
                (lo, hi) = (lo.min(pc), hi.max(pc));
                margin = margin.max(margin_of(sh.c));
            }
            let pad = Vec3::splat(sh.radius + margin);
            self.grid[ne] = BroadEntry {
                lo: lo - pad,
                hi: hi + pad,
                shape: k as u32,
                cell: [0; 3],
            };
            ne += 1;
        }
        let s = self.shapes.len();
        let (order, rest) = self.grid_tables.split_at_mut(s);
        let (big, buckets) = rest.split_at_mut(s);
        let grid = Grid::build(&mut self.grid[..ne], order, buckets, big);
        let (shapes, info, keys, bonds) = (
            &*self.shapes,
            &*self.info,
            &self.bond_keys[..self.n_bonds],
            &*self.bonds,
        );
        let scratch = &mut *self.scratch;
        let cap = scratch.len();
        let mut np = 0usize;
        let mut overflow = false;
        for e in 0..ne {
            let start = np;
            let x = grid.entry(e).shape;
            let sx = &shapes[x as usize];
            grid.neighbours(e, |j| {
                let y = grid.entry(j).shape;
                let sy = &shapes[y as usize];
                if !may_touch(sx, sy, &pos_of, &margin_of) {
                    return;
                }
                if excluded(x, y, shapes, info, keys, bonds) {
                    return;
                }
                if np < cap {
                    scratch[np] = shape_pair(x, y, shapes);
                    np += 1;
                } else {
                    overflow = true;
                }
            });
            scratch[start..np].sort_unstable_by_key(|p| p.j);
        }
        if overflow {
            return Err(full(Store::ContactPairs, cap));
        }
        let n_shape_pairs = np;
        let wall_margin = 0.5 * self.params.skin;
        for i in 0..self.n_nodes {
            let n = &self.info[i];
            if n.flags & flags::WALLS == 0 || !n.is_free() {
                continue;
            }
            let (p, m) = (pos_of(i as u32), margin_of(i as u32));
            for (w, wall) in self.walls[..self.n_walls].iter().enumerate() {
                let (_, _, dist) = wall.closest(p);
                if dist - n.radius < m + wall_margin {
                    let slot = scratch.get_mut(np).ok_or(full(Store::ContactPairs, cap))?;
                    *slot = ContactPair {
                        kind: PairKind::NodeWall,
                        i: i as u32,
                        j: w as u32,
                        geometry: Geometry::NodeWall,
                        law: (n.material as usize * MAX_MATERIALS + wall.material as usize) as u8,
                        nodes: [i as u32; 4],
                        radii: [n.radius, 0.0],
                        ..ContactPair::EMPTY
                    };
                    np += 1;
                }
            }
        }
        self.n_shape_pairs = n_shape_pairs;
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
                let old = self.pairs[o];
                self.scratch[k].carry(&old);
                o += 1;
            }
        }
        for p in self.pairs[o..self.n_pairs].iter() {
            self.contact_work_banked += p.dissipated;
        }
        core::mem::swap(&mut self.pairs, &mut self.scratch);
        self.n_pairs = np;
        for (f, p) in self.pair_flags.iter_mut().zip(&self.pairs[..np]) {
            *f = p.touching as u8;
        }
        super::nodepass::build_contact_incidence(
            &mut self.info[..self.n_nodes],
            &self.pairs[..np],
            &self.shapes[..self.n_shapes],
            self.contact_incidence,
        );
        let c = &mut self.nodes;
        for (i, n) in self.info[..self.n_nodes].iter().enumerate() {
            let p = c.get3(col::POS, i);
            c.set3(col::ANCHOR, i, p);
            let r = n.incidence.contacts;
            c.set(col::CONTACTS, i, (r[1] - r[0]) as Real);
        }
        for w in self.walls[..self.n_walls].iter_mut() {
            w.anchor = w.point;
        }
        self.rebuild = false;
        self.last_build = self.steps;
        self.cuts.parts = 0;
        Ok(())
    }

    /// True if a wall has moved past its margin (half the skin) since the last build.
    pub(super) fn walls_moved(&self) -> bool {
        let m = 0.5 * self.params.skin;
        self.walls[..self.n_walls]
            .iter()
            .any(|w| (w.point - w.anchor).length_squared() > m * m)
    }
}
