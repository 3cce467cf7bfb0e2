//! Broad phase: a uniform grid of cells over the shapes' boxes, building a Verlet neighbour
//! list with a margin per node.
//!
//! Each shape's box is its bounding box grown by its radius and its nodes' margins. The
//! cell size is the largest box of the ordinary shapes; shapes whose box is more than twice
//! the mean (a boulder among ring segments) are *big* and are tested against every box on
//! their own, so one large body does not make the cells coarse. Every ordinary shape sits in
//! the cell of its box's lower corner, so two overlapping boxes sit in neighbouring cells
//! (at most one apart on each axis); cells are found through a hash table of buckets, filled
//! by a counting sort. The table is caller memory, and the grid needs no bounds: a long thin
//! flume and a compact net cost the same per shape.
//!
//! The list stays valid until some node has moved farther than its margin from where it was
//! at the last build (then two boxes that did not overlap may have come into contact); the
//! world checks that every step. Candidates come out per shape in index order, each shape's
//! sorted by the other index, so the list is sorted by pair key without a global sort, and
//! every order is fixed.

use crate::real::{m, Real, Vec3};

/// One shape's box in the grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BroadEntry {
    /// Lower corner, m.
    pub lo: Vec3,
    /// Upper corner, m.
    pub hi: Vec3,
    /// Shape index.
    pub shape: u32,
    /// Cell of the lower corner (ordinary shapes), or `[i32::MIN; 3]` (big shapes).
    pub cell: [i32; 3],
}

impl BroadEntry {
    /// An unused storage slot.
    pub const EMPTY: BroadEntry = BroadEntry {
        lo: Vec3::ZERO,
        hi: Vec3::ZERO,
        shape: 0,
        cell: [0; 3],
    };

    /// True if the boxes overlap (touching counts).
    #[inline(always)]
    pub fn overlaps(&self, o: &BroadEntry) -> bool {
        self.lo.x <= o.hi.x
            && o.lo.x <= self.hi.x
            && self.lo.y <= o.hi.y
            && o.lo.y <= self.hi.y
            && self.lo.z <= o.hi.z
            && o.lo.z <= self.hi.z
    }

    #[inline(always)]
    fn is_big(&self) -> bool {
        self.cell[0] == i32::MIN
    }
}

/// A bonded node pair, for excluding bonded neighbours from contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BondKey {
    /// `min(a, b) << 32 | max(a, b)`.
    pub key: u64,
    /// Bond index.
    pub bond: u32,
}

impl BondKey {
    /// An unused storage slot.
    pub const EMPTY: BondKey = BondKey { key: 0, bond: 0 };

    /// The key of a node pair.
    #[inline]
    pub fn of(a: u32, b: u32) -> u64 {
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        ((lo as u64) << 32) | hi as u64
    }
}

/// The grid over `entries` (in shape order), borrowing its tables.
pub struct Grid<'a> {
    entries: &'a [BroadEntry],
    /// Entry indices sorted by bucket.
    order: &'a [u32],
    /// `buckets[k]..buckets[k + 1]` is bucket k's part of `order`.
    buckets: &'a [u32],
    /// Bucket count minus one (a power of two minus one).
    mask: u32,
    /// Indices of the big entries, ascending.
    big: &'a [u32],
}

/// The bucket of a cell.
#[inline(always)]
fn hash(c: [i32; 3], mask: u32) -> u32 {
    let h = (c[0] as u32).wrapping_mul(0x9E37_79B1)
        ^ (c[1] as u32).wrapping_mul(0x85EB_CA77)
        ^ (c[2] as u32).wrapping_mul(0xC2B2_AE3D);
    (h ^ (h >> 15)) & mask
}

impl<'a> Grid<'a> {
    /// Sorts `entries` into cells. `order` holds at least `entries.len()` values and
    /// `buckets` at least 2 if there are entries (its length less one, rounded down to a
    /// power of two, is the table size); `big` receives the big entries (at least
    /// `entries.len()` long).
    pub fn build(
        entries: &'a mut [BroadEntry],
        order: &'a mut [u32],
        buckets: &'a mut [u32],
        big: &'a mut [u32],
    ) -> Grid<'a> {
        let n = entries.len();
        if n == 0 || buckets.len() < 2 {
            return Grid {
                entries,
                order,
                buckets: &[],
                mask: 0,
                big: &[],
            };
        }
        let extent = |e: &BroadEntry| {
            let d = e.hi - e.lo;
            d.x.max(d.y).max(d.z)
        };
        let mut mean: Real = 0.0;
        for e in entries.iter() {
            mean += extent(e);
        }
        mean /= n.max(1) as Real;
        let limit = 2.0 * mean;
        let mut h: Real = 0.0;
        let mut origin = Vec3::splat(Real::INFINITY);
        for e in entries.iter() {
            let x = extent(e);
            if x <= limit {
                h = h.max(x);
                origin = origin.min(e.lo);
            }
        }
        let h = if h > 0.0 { h } else { 1.0 };
        let inv_h = 1.0 / h;
        let table = buckets.len() - 1;
        let size = 1usize << (usize::BITS - 1 - table.leading_zeros());
        let mask = (size - 1) as u32;
        let mut nbig = 0usize;
        for (k, e) in entries.iter_mut().enumerate() {
            if extent(e) <= limit {
                let c = (e.lo - origin) * inv_h;
                let cell = |v: Real| m::floor_clamped(v);
                e.cell = [cell(c.x), cell(c.y), cell(c.z)];
            } else {
                e.cell = [i32::MIN; 3];
                big[nbig] = k as u32;
                nbig += 1;
            }
        }
        // Counting sort of the ordinary entries by bucket.
        let buckets = &mut buckets[..size + 1];
        buckets.fill(0);
        for e in entries.iter().filter(|e| !e.is_big()) {
            buckets[hash(e.cell, mask) as usize + 1] += 1;
        }
        for k in 1..=size {
            buckets[k] += buckets[k - 1];
        }
        // Place each entry at the running end of its bucket (then shift back by one bucket).
        for (k, e) in entries.iter().enumerate().filter(|(_, e)| !e.is_big()) {
            let b = hash(e.cell, mask) as usize;
            order[buckets[b] as usize] = k as u32;
            buckets[b] += 1;
        }
        for k in (1..=size).rev() {
            buckets[k] = buckets[k - 1];
        }
        buckets[0] = 0;
        Grid {
            entries,
            order,
            buckets,
            mask,
            big: &big[..nbig],
        }
    }

    /// Entry `i`.
    #[inline(always)]
    pub fn entry(&self, i: usize) -> &BroadEntry {
        &self.entries[i]
    }

    /// Calls `visit(j)` for every entry `j > i` whose box overlaps entry `i`'s, in no
    /// particular order, each once.
    #[inline]
    pub fn neighbours(&self, i: usize, mut visit: impl FnMut(usize)) {
        let e = &self.entries[i];
        if e.is_big() {
            for (j, o) in self.entries.iter().enumerate().skip(i + 1) {
                if e.overlaps(o) {
                    visit(j);
                }
            }
            return;
        }
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let c = [
                        e.cell[0].wrapping_add(dx),
                        e.cell[1].wrapping_add(dy),
                        e.cell[2].wrapping_add(dz),
                    ];
                    let b = hash(c, self.mask) as usize;
                    for &j in &self.order[self.buckets[b] as usize..self.buckets[b + 1] as usize] {
                        let j = j as usize;
                        let o = &self.entries[j];
                        if j > i && o.cell == c && e.overlaps(o) {
                            visit(j);
                        }
                    }
                }
            }
        }
        for &j in self.big {
            let j = j as usize;
            if j > i && e.overlaps(&self.entries[j]) {
                visit(j);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The grid finds exactly the overlapping pairs a brute-force test finds, with big boxes
    /// among small ones.
    #[test]
    fn grid_finds_every_overlap_once() {
        let mut seed: u64 = 99;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as Real / (1u64 << 53) as Real
        };
        let mut entries = [BroadEntry::EMPTY; 300];
        for (k, e) in entries.iter_mut().enumerate() {
            let c = Vec3::new(rnd(), rnd() * 0.3, rnd() * 0.1) * 2.0;
            let r = if k % 97 == 5 {
                0.4
            } else {
                0.01 + 0.03 * rnd()
            };
            *e = BroadEntry {
                lo: c - Vec3::splat(r),
                hi: c + Vec3::splat(r),
                shape: k as u32,
                cell: [0; 3],
            };
        }
        let want: usize = (0..300)
            .map(|i| {
                (i + 1..300)
                    .filter(|&j| entries[i].overlaps(&entries[j]))
                    .count()
            })
            .sum();
        let (mut order, mut buckets, mut big) = ([0u32; 300], [0u32; 257], [0u32; 300]);
        let grid = Grid::build(&mut entries, &mut order, &mut buckets, &mut big);
        let mut got = 0usize;
        for i in 0..300 {
            let mut seen = [false; 300];
            grid.neighbours(i, |j| {
                assert!(!seen[j], "pair ({i}, {j}) twice");
                seen[j] = true;
                got += 1;
            });
        }
        assert!(want > 300, "the test must have overlaps: {want}");
        assert_eq!(got, want);
    }
}
