//! Who runs the per-item stages of a step: on the calling thread ([`Serial`]), or split over
//! threads by a host ([`Executor`] is implemented by `ringnet::parallel::Pool` on rayon).
//!
//! A step has three stages whose items are independent: integrating each node
//! (`kick_drift`), updating each bond ([`crate::Bond::compute`], a pure function of its two
//! nodes that writes the bond's own loads) and resolving each candidate contact pair (reads the
//! nodes, writes the pair's own loads and history). An executor may run the items of a stage
//! in any order and on any thread; everything that combines items (adding loads to nodes,
//! summing energies) runs afterwards on the calling thread in index order. So the bits of
//! every step do not depend on the executor or on the number of threads.

/// Runs a function on every item of a slice, possibly on several threads at once.
pub trait Executor {
    /// Calls `f` once on every item of `items`, in any order, on any threads; returns when
    /// all calls have returned. `f` reads only shared data and the item it is given.
    fn for_each<T: Send>(&self, items: &mut [T], f: &(dyn Fn(&mut T) + Sync));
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
}
