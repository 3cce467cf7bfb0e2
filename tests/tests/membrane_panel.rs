//! Loaded membrane panels (`ringnet_core::model::membrane`): the load a panel passes to its
//! clamps under a resting sphere, the same bits on the serial executor and on 1 and 2 threads,
//! and (ignored) the membrane's cost.

// `as f64` on `Real` reads the same in an f32 build of these cases.
#![allow(clippy::unnecessary_cast)]

use ringnet::parallel::Pool;
use ringnet_core::{Executor, Serial};

include!("support/membrane.rs");

/// A sphere of 0.3 kg on a horizontal Net II panel (0.4 m square, 17 × 17 nodes, clamped all
/// round), settled with global damping: the load on the clamps is the weight of the sphere
/// and of the panel's free nodes (0.5 %: the residual motion after settling).
#[test]
fn clamped_membrane_carries_a_resting_sphere() {
    let (mut w_store, mut ms) = panel_storage(17, 17, 1, 1024);
    let mut p = Params::new(1.0);
    p.global_damping = 10.0;
    let mut w = membrane_world(&mut w_store, &mut ms, p);
    let mat = hertz(&mut w, 1.0e7, 0.3, 0.3, 0.2);
    let panel = panel_params((0.4, 0.4), (17, 17), net_ii(0.4, mat), Edges::ALL);
    assert_eq!(panel.capacity().triangles, 512);
    let idx = add_flat_panel(&mut w, Vec3::new(-0.2, -0.2, 0.0), &panel);
    let r = 0.03;
    let ball = Node::sphere(
        Vec3::new(0.003, -0.002, (r + 0.0016) as Real),
        r as Real,
        2650.0,
    )
    .with_material(mat);
    let b = w.add_node(ball).unwrap() as usize;
    p.dt = 0.9 * w.critical_dt();
    w.set_params(p);
    let steps = (6.0 / p.dt) as u32;
    w.run(steps).unwrap();
    let free: f64 = (0..idx.node_count())
        .map(|k| w.node((idx.first_node + k) as usize))
        .filter(|n| n.motion == Motion::Free)
        .map(|n| n.mass as f64)
        .sum();
    let weight = (w.node(b).mass as f64 + free) * 9.81;
    let load = idx.support_load(&w);
    let (sag, at) = idx.max_deflection(&w);
    println!("support load {:.4} N (x {:.1e}, y {:.1e}) vs weight {weight:.4} N, error {:.3} %; sag {sag:.4} m at {at:?}; dt {:.2e} s, {steps} steps, ball speed {:.1e}",
        -load.z, load.x, load.y, 100.0 * rel(-load.z as f64, weight), p.dt, w.velocity(b).length());
    assert!(rel(-load.z as f64, weight) < 0.005);
    assert!(sag < -0.01, "sag {sag}");
}

/// A 20 × 20 panel (clamped at its sides and bottom, tilted) under 150 falling grains.
fn panel_and_grains(w: &mut World<'_>) -> PanelIndex {
    let mat = hertz(w, 1.0e7, 0.3, 0.4, 0.2);
    let panel = panel_params(
        (0.4, 0.4),
        (20, 20),
        net_ii_with_young(2.75e6, 0.4, mat),
        Edges::SIDES_AND_BOTTOM,
    );
    let tilt = 0.3 as Real;
    let axes = Axes {
        x: Vec3::X,
        y: Vec3::new(0.0, tilt.cos(), tilt.sin()),
        z: Vec3::new(0.0, -tilt.sin(), tilt.cos()),
    };
    let idx = add_panel(w, Vec3::new(-0.2, -0.2, 0.0), &axes, &panel, 0).unwrap();
    for k in 0..150 {
        let (i, j) = (k % 15, k / 15);
        let pos = Vec3::new(-0.16 + 0.022 * i as Real, -0.12 + 0.022 * j as Real, 0.09);
        w.add_node(
            Node::sphere(pos, 0.008, 2650.0)
                .with_material(mat)
                .with_velocity(Vec3::new(0.0, 0.0, -1.0)),
        )
        .unwrap();
    }
    let mut p = *w.params();
    p.dt = 0.9 * w.critical_dt();
    w.set_params(p);
    idx
}

fn membrane_digests<E: Executor>(ex: &E) -> (Vec<u64>, u32, usize) {
    let (mut st, mut ms) = panel_storage(20, 20, 150, 8192);
    let mut w = membrane_world(&mut st, &mut ms, Params::new(1.0));
    panel_and_grains(&mut w);
    let (mut out, mut touching, mut pairs) = (Vec::new(), 0, 0);
    for _ in 0..6 {
        for _ in 0..300 {
            let s = w.step_with(ex).unwrap();
            touching = touching.max(s.active_contacts);
            pairs = pairs.max(w.pairs().len());
        }
        out.push(w.digest());
    }
    (out, touching, pairs)
}

/// The same bits on the serial executor and on 1 and 2 threads (550 nodes: two node blocks;
/// grain–triangle and grain–grain contacts, rebuilds).
#[test]
fn membrane_same_digest_on_1_and_2_threads() {
    let (serial, touching, pairs) = membrane_digests(&Serial);
    println!("membrane digests {serial:x?}, most touching {touching}, most pairs {pairs}");
    assert!(touching > 50 && pairs >= 128);
    assert_eq!(serial, membrane_digests(&Pool::new(1).unwrap()).0);
    assert_eq!(
        serial,
        membrane_digests(&Pool::new(2).unwrap()).0,
        "2 threads changed the bits"
    );
}

/// Cost of the membrane (not a check): a 101 × 101 panel (20 000 triangles, ~30 000 hinges)
/// alone, then under a layer of 2 000 grains touching it, on the serial executor.
#[test]
#[ignore = "timing; run with --ignored --nocapture"]
fn membrane_cost() {
    let n = 101u32;
    let tris = 2 * (n as usize - 1) * (n as usize - 1);
    let (mut st, mut ms) = panel_storage(n, n, 2000, 40_000);
    let mut w = membrane_world(&mut st, &mut ms, Params::new(1.0));
    let mat = hertz(&mut w, 1.0e7, 0.3, 0.4, 0.2);
    let panel = panel_params((2.0, 2.0), (n, n), net_ii(0.4, mat), Edges::ALL);
    add_flat_panel(&mut w, Vec3::new(-1.0, -1.0, 0.0), &panel);
    let mut p = *w.params();
    p.dt = 0.9 * w.critical_dt();
    w.set_params(p);
    w.prepare().unwrap();
    let t0 = std::time::Instant::now();
    w.run(200).unwrap();
    let per = t0.elapsed().as_secs_f64() / 200.0;
    println!(
        "panel alone: {:.2} ms/step, {:.1} ns per triangle (hinges included), {} hinges",
        per * 1e3,
        per * 1e9 / tris as f64,
        w.hinges().len()
    );
    for k in 0..2000 {
        let (i, j) = (k % 50, k / 50);
        // Over node (2i + 1, 2j + 1) of the panel as it has sagged.
        let under = w.position(((2 * j + 1) * n as usize + 2 * i + 1) as usize);
        let pos = under + Vec3::new(0.0, 0.0, 0.0149);
        w.add_node(Node::sphere(pos, 0.0135, 2650.0).with_material(mat))
            .unwrap();
    }
    p.dt = 0.9 * w.critical_dt();
    w.set_params(p);
    w.prepare().unwrap();
    let shapes = w.shapes();
    let tri_pairs = w
        .pairs()
        .iter()
        .filter(|q| shapes[q.j as usize].is_triangle())
        .count();

    println!(
        "after prepare: {} pairs, {tri_pairs} sphere-triangle, {} shapes, dt {:e}",
        w.pairs().len(),
        shapes.len(),
        p.dt
    );
    let t0 = std::time::Instant::now();
    let mut touching = 0;
    for _ in 0..200 {
        touching = touching.max(w.step().unwrap().active_contacts);
    }
    let per2 = t0.elapsed().as_secs_f64() / 200.0;
    println!(
        "with 2000 grains: {:.2} ms/step, {touching} touching, {} candidate pairs",
        per2 * 1e3,
        w.pairs().len()
    );
}
