//! Structure-of-arrays storage in groups of four: `K` fields of [`Real`] per item, stored
//! four items at a time (all of a group's values of field 0, then of field 1, …), in one
//! caller-supplied slice; and its split into blocks of whole groups, so that the stages of a
//! step can hand each thread the items of its own part.
//!
//! A lane kernel reads a field of four consecutive items with one plain load, and the whole
//! state of a group of four lies together in memory (one bounds check, one base address,
//! fixed offsets). Items four apart in index are a group apart: item `i` is lane `i % 4` of
//! group `i / 4`.

use crate::num::{Lanes, Wide, LANES, Q4, V3};
use crate::real::Real;

/// Most blocks a stage is cut into.
pub const MAX_BLOCKS: usize = 16;

/// Values a store of `capacity` items with `fields` fields needs (whole groups).
pub const fn values(fields: usize, capacity: usize) -> usize {
    fields * capacity.div_ceil(LANES) * LANES
}

/// One group: four lanes of each of `K` fields.
pub type Group<const K: usize> = [[Real; LANES]; K];

#[inline(always)]
fn index<const K: usize>(c: usize, i: usize) -> usize {
    (i / LANES * K + c) * LANES + i % LANES
}

/// `K` fields of `len` items, borrowed from caller storage.
pub struct Columns<'a, const K: usize> {
    data: &'a mut [Real],
    len: usize,
}

impl<'a, const K: usize> Columns<'a, K> {
    /// `capacity` items in `data` (at least [`values`]`(K, capacity)` long).
    pub fn new(data: &'a mut [Real], capacity: usize) -> Self {
        let n = values(K, capacity);
        Columns {
            data: &mut data[..n],
            len: capacity,
        }
    }

    /// Items.
    #[inline(always)]
    pub fn len(&self) -> usize {
        self.len
    }

    /// True if there are no items.
    #[inline(always)]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Field `c` of item `i`.
    #[inline(always)]
    pub fn get(&self, c: usize, i: usize) -> Real {
        self.data[index::<K>(c, i)]
    }

    /// Sets field `c` of item `i`.
    #[inline(always)]
    pub fn set(&mut self, c: usize, i: usize, v: Real) {
        self.data[index::<K>(c, i)] = v;
    }

    /// Fields `c..c + 3` of item `i` (a vector's components).
    #[inline(always)]
    pub fn get3(&self, c: usize, i: usize) -> [Real; 3] {
        [self.get(c, i), self.get(c + 1, i), self.get(c + 2, i)]
    }

    /// Sets fields `c..c + 3` of item `i`.
    #[inline(always)]
    pub fn set3(&mut self, c: usize, i: usize, v: [Real; 3]) {
        for (k, x) in v.into_iter().enumerate() {
            self.set(c + k, i, x);
        }
    }

    /// Fields `c..c + 4` of item `i` (a quaternion's components).
    #[inline(always)]
    pub fn get4(&self, c: usize, i: usize) -> [Real; 4] {
        [
            self.get(c, i),
            self.get(c + 1, i),
            self.get(c + 2, i),
            self.get(c + 3, i),
        ]
    }

    /// Sets fields `c..c + 4` of item `i`.
    #[inline(always)]
    pub fn set4(&mut self, c: usize, i: usize, v: [Real; 4]) {
        for (k, x) in v.into_iter().enumerate() {
            self.set(c + k, i, x);
        }
    }

    /// Group `g` (items `4g..4g + 4`).
    #[inline(always)]
    pub fn group(&self, g: usize) -> &Group<K> {
        let s = &self.data[g * K * LANES..(g + 1) * K * LANES];
        s.as_chunks::<LANES>().0.try_into().expect("a whole group")
    }

    /// Group `g`, mutable.
    #[inline(always)]
    pub fn group_mut(&mut self, g: usize) -> &mut Group<K> {
        let s = &mut self.data[g * K * LANES..(g + 1) * K * LANES];
        s.as_chunks_mut::<LANES>()
            .0
            .try_into()
            .expect("a whole group")
    }

    /// The same storage, shared.
    pub fn view(&self) -> ColumnsRef<'_, K> {
        ColumnsRef {
            data: self.data,
            len: self.len,
        }
    }

    /// Items `0..len` cut at `bounds` (ascending from 0 to `len`, every bound but the last a
    /// multiple of four) into blocks of whole groups.
    pub fn blocks(&mut self, bounds: &[usize]) -> heapless::Vec<Block<'_, K>, MAX_BLOCKS> {
        let mut out = heapless::Vec::new();
        let mut rest: &mut [Real] = self.data;
        for w in bounds.windows(2) {
            let groups = w[1].div_ceil(LANES) - w[0] / LANES;
            let (head, tail) = core::mem::take(&mut rest).split_at_mut(groups * K * LANES);
            rest = tail;
            if out
                .push(Block {
                    start: w[0],
                    cols: Columns {
                        data: head,
                        len: w[1] - w[0],
                    },
                })
                .is_err()
            {
                break;
            }
        }
        out
    }
}

/// Shared grouped storage.
#[derive(Clone, Copy)]
pub struct ColumnsRef<'a, const K: usize> {
    data: &'a [Real],
    len: usize,
}

impl<'a, const K: usize> ColumnsRef<'a, K> {
    /// Items.
    #[inline(always)]
    pub fn len(&self) -> usize {
        self.len
    }
    /// True if there are no items.
    #[inline(always)]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Field `c` of item `i`.
    #[inline(always)]
    pub fn get(&self, c: usize, i: usize) -> Real {
        self.data[index::<K>(c, i)]
    }
    /// Fields `c..c + 3` of item `i`.
    #[inline(always)]
    pub fn get3(&self, c: usize, i: usize) -> [Real; 3] {
        [self.get(c, i), self.get(c + 1, i), self.get(c + 2, i)]
    }
    /// Fields `c..c + 4` of item `i`.
    #[inline(always)]
    pub fn get4(&self, c: usize, i: usize) -> [Real; 4] {
        [
            self.get(c, i),
            self.get(c + 1, i),
            self.get(c + 2, i),
            self.get(c + 3, i),
        ]
    }
    /// Group `g`.
    #[inline(always)]
    pub fn group(&self, g: usize) -> &'a Group<K> {
        let s = &self.data[g * K * LANES..(g + 1) * K * LANES];
        s.as_chunks::<LANES>().0.try_into().expect("a whole group")
    }
    /// Items `i..i + 4` for reading several fields ([`Window::lanes`]); lanes past the last
    /// group read the last group again (their values are not items).
    #[inline(always)]
    pub fn window(&self, i: usize) -> Window<'a, K> {
        let g = i / LANES;
        let r = i % LANES;
        let groups = self.data.len() / (K * LANES);
        let next = if r == 0 { g } else { (g + 1).min(groups - 1) };
        Window {
            a: self.group(g),
            b: self.group(next),
            r,
        }
    }
    /// Field `c` of items `i..i + 4`, whatever `i`'s place in its group (two groups are read
    /// where the four straddle them).
    #[inline(always)]
    pub fn lanes(&self, c: usize, i: usize) -> Lanes {
        let g = self.group(i / LANES);
        let r = i % LANES;
        if r == 0 {
            return Lanes(g[c]);
        }
        let h = self.group(i / LANES + 1);
        let (a, b) = (g[c], h[c]);
        Lanes(match r {
            1 => [a[1], a[2], a[3], b[0]],
            2 => [a[2], a[3], b[0], b[1]],
            _ => [a[3], b[0], b[1], b[2]],
        })
    }
}

/// Field `c` of a group's four items.
#[inline(always)]
pub fn lanes<W: Wide, const K: usize>(g: &Group<K>, c: usize) -> W {
    W::from_array(g[c])
}

/// Fields `c..c + 3` of a group's four items (a vector per item).
#[inline(always)]
pub fn vec3<W: Wide, const K: usize>(g: &Group<K>, c: usize) -> V3<W> {
    V3::new(lanes(g, c), lanes(g, c + 1), lanes(g, c + 2))
}

/// Fields `c..c + 4` of a group's four items (a quaternion per item).
#[inline(always)]
pub fn quat<W: Wide, const K: usize>(g: &Group<K>, c: usize) -> Q4<W> {
    Q4::new(
        lanes(g, c),
        lanes(g, c + 1),
        lanes(g, c + 2),
        lanes(g, c + 3),
    )
}

/// Stores a vector per item into fields `c..c + 3` of a group.
#[inline(always)]
pub fn put3<W: Wide, const K: usize>(g: &mut Group<K>, c: usize, v: V3<W>) {
    g[c] = v.x.to_array();
    g[c + 1] = v.y.to_array();
    g[c + 2] = v.z.to_array();
}

/// Four consecutive items, read field by field, whatever their place in their groups.
#[derive(Clone, Copy)]
pub struct Window<'a, const K: usize> {
    a: &'a Group<K>,
    b: &'a Group<K>,
    r: usize,
}

impl<const K: usize> Window<'_, K> {
    /// Field `c` of the four items, as any lane type.
    #[inline(always)]
    pub fn wide<W: Wide>(&self, c: usize) -> W {
        W::window(&self.a[c], &self.b[c], self.r)
    }

    /// Field `c` of the four items.
    #[inline(always)]
    pub fn lanes(&self, c: usize) -> Lanes {
        let (a, b) = (self.a[c], self.b[c]);
        Lanes(match self.r {
            0 => a,
            1 => [a[1], a[2], a[3], b[0]],
            2 => [a[2], a[3], b[0], b[1]],
            _ => [a[3], b[0], b[1], b[2]],
        })
    }
}

/// A block of whole groups: items `start..start + cols.len()` of the whole (`start` a
/// multiple of four).
pub struct Block<'a, const K: usize> {
    /// Index of the block's first item in the whole.
    pub start: usize,
    /// The block's items (index 0 is item `start`).
    pub cols: Columns<'a, K>,
}

/// Block bounds `[0, b1, …, len]` that cut `len` items into `parts` contiguous blocks of
/// about equal `cost` (a cumulative cost function: `cost(i)` is the cost of items `0..i`),
/// every bound but the last a multiple of `align`.
pub fn cut(
    len: usize,
    parts: usize,
    align: usize,
    cost: impl Fn(usize) -> u64,
) -> heapless::Vec<usize, { MAX_BLOCKS + 1 }> {
    let parts = parts.clamp(1, MAX_BLOCKS);
    let mut out = heapless::Vec::new();
    let _ = out.push(0);
    let total = cost(len);
    let mut last = 0usize;
    for k in 1..parts {
        let want = total * k as u64 / parts as u64;
        // The first index (multiple of `align`) whose cumulative cost reaches `want`.
        let (mut lo, mut hi) = (last, len);
        while lo < hi {
            let mid = (lo + hi) / 2;
            if cost(mid) < want {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        let b = (lo / align * align).clamp(last, len);
        let _ = out.push(b);
        last = b;
    }
    let _ = out.push(len);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_cover_every_item_once_and_lanes_straddle_groups() {
        let mut data = [0.0 as Real; 3 * 12];
        let mut cols: Columns<'_, 3> = Columns::new(&mut data, 10);
        for i in 0..10 {
            cols.set(1, i, i as Real);
        }
        for i in 0..7 {
            let l = cols.view().lanes(1, i);
            assert_eq!(
                l.0,
                [i as Real, (i + 1) as Real, (i + 2) as Real, (i + 3) as Real]
            );
        }
        let bounds = cut(10, 3, 4, |i| i as u64);
        assert_eq!(&bounds[..], &[0, 0, 4, 10]);
        let blocks = cols.blocks(&bounds);
        let mut seen = 0;
        for b in blocks.iter() {
            for k in 0..b.cols.len() {
                assert_eq!(b.cols.get(1, k), (b.start + k) as Real);
                seen += 1;
            }
        }
        assert_eq!(seen, 10);
    }
}
