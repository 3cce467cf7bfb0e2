// Shared helpers of the membrane tests (`membrane_closed_form.rs`, `membrane_contact.rs`,
// `membrane_panel.rs`): storage and world set-up, materials, the Net II membrane, panels. This
// file is `include!`d at the top of each of them (f64 only, `ringnet_core`).

#[allow(unused_imports)]
use ringnet_core::membrane::{MembraneStorage, TriangleSpec};
#[allow(unused_imports)]
use ringnet_core::model::membrane::{add_panel, Edges, PanelIndex, PanelParams};
#[allow(unused_imports)]
use ringnet_core::model::Axes;
#[allow(unused_imports)]
use ringnet_core::{Capacity, Material, Motion, Node, Params, Real, Vec3, VecStorage, World};

/// Relative error of `got` against `want`.
#[allow(dead_code)]
fn rel(got: f64, want: f64) -> f64 {
    ((got - want) / want).abs()
}

/// Heap storage for a world of `nodes` nodes, `shapes` shapes and `pairs` pairs (no bonds, no
/// walls).
#[allow(dead_code)]
fn storage(nodes: usize, shapes: usize, pairs: usize) -> VecStorage {
    VecStorage::new(Capacity {
        nodes,
        bonds: 0,
        walls: 0,
        shapes,
        pairs,
    })
}

/// Storage for a panel of `nodes_x × nodes_y` nodes (its `2·(nodes_x − 1)·(nodes_y − 1)`
/// triangles) and `extra` more nodes and shapes (grains), with `pairs` pairs.
#[allow(dead_code)]
fn panel_storage(
    nodes_x: u32,
    nodes_y: u32,
    extra: usize,
    pairs: usize,
) -> (VecStorage, MembraneStorage) {
    let (nx, ny) = (nodes_x as usize, nodes_y as usize);
    let tris = 2 * (nx - 1) * (ny - 1);
    (
        storage(nx * ny + extra, tris + extra, pairs),
        MembraneStorage::new(tris),
    )
}

/// A world on `st` with the membranes of `ms` attached.
#[allow(dead_code)]
fn membrane_world<'a>(
    st: &'a mut VecStorage,
    ms: &'a mut MembraneStorage,
    params: Params,
) -> World<'a> {
    let mut w = World::new(st.buffers(), params).unwrap();
    w.attach_membranes(ms.buffers()).unwrap();
    w
}

/// Adds a Hertz contact material; returns its id.
#[allow(dead_code)]
fn hertz(w: &mut World<'_>, young: Real, poisson: Real, friction: Real, restitution: Real) -> u8 {
    w.add_material(Material::hertz(young, poisson, friction, restitution))
        .unwrap()
}

/// A rubber-like membrane (Net II of SPEC §6: E 3.0e5 N/m², 3 mm; ν as given).
#[allow(dead_code)]
fn net_ii(poisson: Real, material: u8) -> TriangleSpec {
    TriangleSpec {
        young: 3.0e5,
        poisson,
        thickness: 0.003,
        areal_density: 3.3,
        damping_ratio: 0.2,
        material,
    }
}

/// The membrane of [`net_ii`] with another Young's modulus (Net I's 2.75e6 N/m², steel's…).
#[allow(dead_code)]
fn net_ii_with_young(young: Real, poisson: Real, material: u8) -> TriangleSpec {
    TriangleSpec {
        young,
        ..net_ii(poisson, material)
    }
}

/// A panel `width × height` m of `nodes_x × nodes_y` nodes of `spec`, clamped at `clamp`.
#[allow(dead_code)]
fn panel_params(
    (width, height): (Real, Real),
    (nodes_x, nodes_y): (u32, u32),
    spec: TriangleSpec,
    clamp: Edges,
) -> PanelParams {
    PanelParams {
        width,
        height,
        nodes_x,
        nodes_y,
        spec,
        clamp,
    }
}

/// Adds `panel` in the world's axes with its corner at `origin` (group 0).
#[allow(dead_code)]
fn add_flat_panel(w: &mut World<'_>, origin: Vec3, panel: &PanelParams) -> PanelIndex {
    add_panel(w, origin, &Axes::WORLD, panel, 0).unwrap()
}

/// A rigid patch in z = 0: a square panel of side `side` and `nodes × nodes` nodes of `spec`
/// centred on the origin, clamped all round, its inner nodes fixed too and raised by `lift`.
#[allow(dead_code)]
fn rigid_patch(
    w: &mut World<'_>,
    side: Real,
    nodes: u32,
    spec: TriangleSpec,
    lift: Real,
) -> PanelIndex {
    let panel = panel_params((side, side), (nodes, nodes), spec, Edges::ALL);
    let corner = -0.5 * side;
    let idx = add_flat_panel(w, Vec3::new(corner, corner, 0.0), &panel);
    for i in 1..nodes - 1 {
        for j in 1..nodes - 1 {
            w.edit_node(idx.node(i, j) as usize, |n| {
                n.motion = Motion::Fixed;
                n.pos.z += lift;
            })
            .unwrap();
        }
    }
    idx
}

/// Parameters of time step `dt` without gravity.
#[allow(dead_code)]
fn params_no_gravity(dt: Real) -> Params {
    let mut p = Params::new(dt);
    p.gravity = Vec3::ZERO;
    p
}

/// Sets `params` with the critical time step of the world's model (found with `dt` set to 1 s
/// first); returns the parameters set.
#[allow(dead_code)]
fn set_critical_dt(w: &mut World<'_>, mut params: Params) -> Params {
    params.dt = 1.0;
    w.set_params(params);
    params.dt = w.critical_dt();
    w.set_params(params);
    params
}
