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
    assert_steps_without_allocating(&mut w);
}

#[test]
fn the_counter_sees_an_allocation() {
    let before = allocations();
    let v: Vec<u64> = std::hint::black_box(vec![1, 2, 3]);
    assert!(allocations() > before);
    drop(v);
}

/// The same with a membrane panel under grains: triangles, hinges, sphere–triangle contacts
/// and rebuilds allocate nothing either.
#[test]
fn stepping_a_membrane_allocates_nothing() {
    use ringnet_core::membrane::{MembraneStorage, TriangleSpec};
    use ringnet_core::model::membrane::{add_panel, Edges, PanelParams};
    use ringnet_core::model::Axes;
    use ringnet_core::{Capacity, Material, Node, Params, Vec3, VecStorage, World};
    let mut st = VecStorage::new(Capacity {
        nodes: 121 + 20,
        bonds: 0,
        walls: 0,
        shapes: 200 + 20,
        pairs: 2000,
    });
    let mut ms = MembraneStorage::new(200);
    let mut w = World::new(st.buffers(), Params::new(1.0)).unwrap();
    w.attach_membranes(ms.buffers()).unwrap();
    let mat = w.add_material(Material::hertz(1e7, 0.3, 0.4, 0.2)).unwrap();
    let spec = TriangleSpec {
        young: 3.0e5,
        poisson: 0.4,
        thickness: 0.003,
        areal_density: 3.3,
        damping_ratio: 0.2,
        material: mat,
    };
    let panel = PanelParams {
        width: 0.2,
        height: 0.2,
        nodes_x: 11,
        nodes_y: 11,
        spec,
        clamp: Edges::ALL,
    };
    add_panel(&mut w, Vec3::new(-0.1, -0.1, 0.0), &Axes::WORLD, &panel, 0).unwrap();
    for k in 0..20 {
        let pos = Vec3::new(
            -0.08 + 0.04 * (k % 5) as f64,
            -0.08 + 0.04 * (k / 5) as f64,
            0.02,
        );
        w.add_node(Node::sphere(pos, 0.01, 2650.0).with_material(mat))
            .unwrap();
    }
    let mut p = *w.params();
    p.dt = 0.9 * w.critical_dt();
    w.set_params(p);
    w.prepare().unwrap();
    assert_steps_without_allocating(&mut w);
}

/// Steps `w` 3000 times and asserts that it neither allocated nor stood still (it rebuilt its
/// neighbour list and had touching contacts, so that the hot paths ran).
fn assert_steps_without_allocating(w: &mut ringnet_core::World<'_>) {
    let before = allocations();
    let (mut rebuilt, mut touching) = (0, 0);
    for _ in 0..3000 {
        let s = w.step().unwrap();
        rebuilt += s.rebuilt as u32;
        touching += s.active_contacts;
    }
    let after = allocations();
    assert!(
        rebuilt > 0 && touching > 0,
        "the run must rebuild and touch to be a test: rebuilt {rebuilt}, touching {touching}"
    );
    assert_eq!(
        after - before,
        0,
        "stepping allocated {} times",
        after - before
    );
}
