//! Who runs the per-item stages of a step: on the calling thread ([`Serial`]), or split over
//! threads by a host ([`Executor`] is implemented by `ringnet::parallel::Pool`).
//!
//! A step has four stages whose items are independent: the drift of each node, the update
//! of each bond (a pure function of its two nodes that writes the bond's own loads), the
//! resolution of each candidate contact pair (reads the nodes, writes the pair's own loads
//! and history) and each node's gather of its loads and second kick (reads the bonds and
//! pairs, writes the node). The world hands each stage its items as contiguous blocks, as
//! many as [`Executor::threads`]. An executor may run the items of a stage in
//! any order and on any thread. An item's energy is accumulated in the item itself; what a
//! stage combines over its items (the farthest a node moved, whether a bond broke, the
//! number of contacts) it combines with [`Reduce`] accumulators whose merging is exact
//! (maxima, flags, counts), so the parts taken on different threads give the bits of the
//! whole; the few things that must happen in index order (a bond breaking, the walls'
//! forces, the energy sums) run on the calling thread. So the bits of every step do not
//! depend on the executor or on the number of threads.

/// Runs a function on every item of a slice, possibly on several threads at once.
pub trait Executor {
    /// How many threads may share a stage: the world cuts each stage into this many blocks
    /// (the blocks change how the work is shared, never a bit of the result).
    fn threads(&self) -> usize {
        1
    }

    /// Calls `f` once on every item of `items`, in any order, on any threads; returns when
    /// all calls have returned. `f` reads only shared data and the item it is given.
    fn for_each<T: Send>(&self, items: &mut [T], f: &(dyn Fn(&mut T) + Sync));

    /// Calls `f` once on every item of `items` with an accumulator, in any order, on any
    /// threads, and returns the accumulators merged. Each thread starts from
    /// `R::default()`; since [`Reduce::merge`] is exact, the result is that of one
    /// accumulator taken through all items in index order.
    fn reduce<T: Send, R: Reduce>(&self, items: &mut [T], f: &(dyn Fn(&mut T, &mut R) + Sync))
        -> R;
}

/// An accumulator of a stage's per-item results whose merge is exact: merging the
/// accumulators of two parts gives the accumulator of the whole, bit for bit (integer
/// counts, maxima, flags; never a floating-point sum).
pub trait Reduce: Default + Send {
    /// Adds the results of another part.
    fn merge(&mut self, other: Self);
}

/// Nothing to sum.
impl Reduce for () {
    fn merge(&mut self, _: Self) {}
}

/// Runs every item on the calling thread, in index order (the firmware's executor, and what
/// [`crate::World::step`] uses).
#[derive(Clone, Copy, Debug, Default)]
pub struct Serial;

impl Executor for Serial {
    #[inline]
    fn for_each<T: Send>(&self, items: &mut [T], f: &(dyn Fn(&mut T) + Sync)) {
        for item in items.iter_mut() {
            f(item);
        }
    }

    #[inline]
    fn reduce<T: Send, R: Reduce>(
        &self,
        items: &mut [T],
        f: &(dyn Fn(&mut T, &mut R) + Sync),
    ) -> R {
        let mut acc = R::default();
        for item in items.iter_mut() {
            f(item, &mut acc);
        }
        acc
    }
}
