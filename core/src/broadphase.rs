//! Broad phase: sweep and prune over shape bounding boxes, building a Verlet neighbour list
//! with a skin distance.
//!
//! The list is rebuilt only when some node (or wall) has moved more than half the skin since
//! the last build, so between builds the narrow phase runs over a fixed candidate list. Boxes
//! are sorted along the axis of largest spread with a total order (`total_cmp`, then shape
//! index), candidates are sorted by pair key, and history is carried from the old list by a
//! merge of two sorted lists: every order is fixed, and memory is the caller's.

use crate::real::{Real, Vec3};

/// One shape's box in the sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepEntry {
    /// Lower corner, m.
    pub lo: Vec3,
    /// Upper corner, m.
    pub hi: Vec3,
    /// Shape index.
    pub shape: u32,
}

impl SweepEntry {
    /// An unused storage slot.
    pub const EMPTY: SweepEntry = SweepEntry {
        lo: Vec3::ZERO,
        hi: Vec3::ZERO,
        shape: 0,
    };

    /// True if the boxes overlap on the two axes other than `axis`.
    #[inline]
    pub fn overlaps_across(&self, other: &SweepEntry, axis: usize) -> bool {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        self.lo[u] <= other.hi[u]
            && other.lo[u] <= self.hi[u]
            && self.lo[v] <= other.hi[v]
            && other.lo[v] <= self.hi[v]
    }
}

/// Sorts sweep entries along `axis` (total order: lower bound, then shape index).
pub fn sort_entries(entries: &mut [SweepEntry], axis: usize) {
    entries.sort_unstable_by(|a, b| {
        a.lo[axis]
            .total_cmp(&b.lo[axis])
            .then(a.shape.cmp(&b.shape))
    });
}

/// The axis (0, 1, 2) along which the box centres spread most.
pub fn widest_axis(entries: &[SweepEntry]) -> usize {
    let mut lo = Vec3::splat(Real::INFINITY);
    let mut hi = Vec3::splat(Real::NEG_INFINITY);
    for e in entries {
        let c = (e.lo + e.hi) * 0.5;
        lo = lo.min(c);
        hi = hi.max(c);
    }
    let ext = hi - lo;
    if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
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
