//! Stepping allocates nothing: a counting global allocator sees zero allocations over a
//! thousand steps of a model with bonds, contacts, walls and broad-phase rebuilds, and does see
//! the allocation of a `Vec` (so the counter works).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static COUNT: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator unchanged; only counts calls on this thread.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        COUNT.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    COUNT.with(|c| c.get())
}

#[test]
fn stepping_allocates_nothing() {
    let mut storage = ringnet_core::demo::DemoStorage::new();
    let mut w = ringnet_core::World::new(
        storage.buffers(),
        ringnet_core::Params::new(ringnet_core::demo::DT),
    )
    .unwrap();
    ringnet_core::demo::build(&mut w).unwrap();
    w.prepare().unwrap();
    let before = allocations();
    let mut rebuilt = 0;
    let mut touching = 0;
    for _ in 0..3000 {
        let s = w.step().unwrap();
        rebuilt += s.rebuilt as u32;
        touching += s.active_contacts;
    }
    let after = allocations();
    assert!(
        rebuilt > 0 && touching > 0,
        "the run must rebuild and touch to be a test"
    );
    assert_eq!(
        after - before,
        0,
        "stepping allocated {} times",
        after - before
    );
}

#[test]
fn the_counter_sees_an_allocation() {
    let before = allocations();
    let v: Vec<u64> = std::hint::black_box(vec![1, 2, 3]);
    assert!(allocations() > before);
    drop(v);
}
