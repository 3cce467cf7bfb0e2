//! Membrane barriers (`ringnet_core::membrane`): a clamped circular membrane under pressure
//! against Hencky's closed form, sphere–triangle contact (restitution, static overlap, no
//! doubled force at a shared edge), the load a loaded panel passes to its clamps, the energy
//! account, and the same bits on 1 and 2 threads.

// `as f64` on `Real` reads the same in an f32 build of these cases.
#![allow(clippy::unnecessary_cast)]

use ringnet::parallel::Pool;
use ringnet_core::membrane::{MembraneStorage, TriangleSpec};
use ringnet_core::model::membrane::PanelIndex;
use ringnet_core::model::membrane::{add_panel, Edges, PanelParams};
use ringnet_core::model::Axes;
use ringnet_core::{
    Capacity, Executor, Material, Motion, Node, Params, Real, Serial, Vec3, VecStorage, World,
};

fn rel(got: f64, want: f64) -> f64 {
    ((got - want) / want).abs()
}

fn storage(nodes: usize, shapes: usize, pairs: usize) -> VecStorage {
    VecStorage::new(Capacity {
        nodes,
        bonds: 0,
        walls: 0,
        shapes,
        pairs,
    })
}

/// A rubber-like membrane (Net II of SPEC §6: E 3.0e5 N/m², 3 mm; ν as given).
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

/// A disk of radius `a` meshed in `rings` concentric rings (ring k: 6k nodes at radius
/// k·a/rings, the triangles between rings by angle), rim fixed; returns the node count.
fn add_disk(w: &mut World<'_>, a: f64, rings: usize, spec: TriangleSpec) -> usize {
    use std::f64::consts::TAU;
    let mut first = vec![0usize; rings + 1];
    let count = |k: usize| if k == 0 { 1 } else { 6 * k };
    for (k, start) in first.iter_mut().enumerate() {
        *start = w.node_count();
        for i in 0..count(k) {
            let (r, th) = (
                a * k as f64 / rings as f64,
                TAU * i as f64 / count(k) as f64,
            );
            let motion = if k == rings {
                Motion::Fixed
            } else {
                Motion::Free
            };
            let pos = Vec3::new((r * th.cos()) as Real, (r * th.sin()) as Real, 0.0);
            w.add_node(Node::new(pos, 0.0, 1.0, 1.0).with_motion(motion))
                .unwrap();
        }
    }
    for k in 1..=rings {
        let (n_in, n_out) = (count(k - 1), count(k));
        let inner = |i: usize| (first[k - 1] + i % n_in) as u32;
        let outer = |j: usize| (first[k] + j % n_out) as u32;
        let (mut i, mut j) = (0usize, 0usize);
        while j < n_out || (n_in > 1 && i < n_in) {
            // Advance on the ring whose next node comes first in angle.
            let next_in = (i + 1) as f64 / n_in as f64;
            let next_out = (j + 1) as f64 / n_out as f64;
            if n_in > 1 && i < n_in && (next_in < next_out || j == n_out) {
                w.add_triangle([inner(i), inner(i + 1), outer(j)], spec)
                    .unwrap();
                i += 1;
            } else {
                w.add_triangle([inner(i), outer(j + 1), outer(j)], spec)
                    .unwrap();
                j += 1;
            }
        }
    }
    // Lumped masses: a third of each triangle's to each vertex.
    let mut mass = vec![0.0 as Real; w.node_count()];
    for t in w.triangles() {
        for v in t.nodes {
            mass[v as usize] += spec.areal_density * t.area() / 3.0;
        }
    }
    for (i, &m) in mass.iter().enumerate() {
        w.edit_node(i, |n| {
            n.mass = m;
            n.inertia = m * 1e-4;
        })
        .unwrap();
    }
    w.node_count()
}

/// Follower pressure `p` on every triangle: p·(area vector)/3 on each vertex, along the
/// current normal.
fn apply_pressure(w: &mut World<'_>, p: f64, load: &mut [Vec3]) {
    load.iter_mut().for_each(|f| *f = Vec3::ZERO);
    for t in w.triangles() {
        let x = t.nodes.map(|v| w.position(v as usize));
        let area = (x[1] - x[0]).cross(x[2] - x[0]) * 0.5;
        for v in t.nodes {
            load[v as usize] += area * (p / 3.0) as Real;
        }
    }
    for (i, &f) in load.iter().enumerate() {
        w.set_applied_force(i, f).unwrap();
    }
}

/// Hencky's solution of a clamped circular membrane under uniform pressure,
/// w₀ = K(ν)·a·(p·a/(E·h))^{1/3} (Hencky 1915; Chien 1948; Fichter, NASA TP-3658, 1997):
/// returns `(b₀, K)`, b₀ in Hencky's scaling.
///
/// With the radial force N_r = ½(E·h·p²·a²)^{1/3}·S(ρ), ρ = r/a, Föppl's membrane equations
/// (vertical equilibrium N_r·w' = −p·r/2 and compatibility) become ρ·S'' + 3·S' + ρ/S² = 0,
/// S'(0) = 0; the clamped edge (no hoop strain, ε_θ = (N_θ − ν·N_r)/(E·h) = 0 with
/// N_θ = (r·N_r)') is (1 − ν)·S(1) + S'(1) = 0, and K = ∫₀¹ ρ/S dρ. Hencky writes
/// N_r = ¼(E·h·p²·a²)^{1/3}·Σ b₂ₙρ²ⁿ, so b₀ = 2·S(0). Solved here by shooting on S(0):
/// Hencky's power series S = S(0) − ρ²/(8·S(0)²) + … to start at ρ = 10⁻³, RK4 in 20 000
/// steps (trapezoid for K), bisection on S(0).
fn hencky(nu: f64) -> (f64, f64) {
    // (edge residual, K) for a given S(0).
    let shoot = |s0: f64| -> (f64, f64) {
        let (rho0, n) = (1e-3, 20_000);
        let h = (1.0 - rho0) / n as f64;
        let b2 = -1.0 / (8.0 * s0 * s0);
        let (mut r, mut s, mut ds) = (rho0, s0 + b2 * rho0 * rho0, 2.0 * b2 * rho0);
        let mut k = rho0 * rho0 / (2.0 * s0);
        let f = |r: f64, s: f64, ds: f64| (ds, -(3.0 * ds + r / (s * s)) / r);
        for _ in 0..n {
            let k1 = f(r, s, ds);
            let k2 = f(r + 0.5 * h, s + 0.5 * h * k1.0, ds + 0.5 * h * k1.1);
            let k3 = f(r + 0.5 * h, s + 0.5 * h * k2.0, ds + 0.5 * h * k2.1);
            let k4 = f(r + h, s + h * k3.0, ds + h * k3.1);
            let s1 = s + h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
            k += 0.5 * h * (r / s + (r + h) / s1);
            ds += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
            s = s1;
            r += h;
        }
        ((1.0 - nu) * s + ds, k)
    };
    let (mut lo, mut hi) = (0.75, 3.0);
    assert!(shoot(lo).0 < 0.0 && shoot(hi).0 > 0.0);
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if shoot(mid).0 < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let s0 = 0.5 * (lo + hi);
    (2.0 * s0, shoot(s0).1)
}

/// The Hencky solution as computed reproduces the tabulated one for ν = 0.3: b₀ = 1.7244
/// and K = 0.653 (Hencky's series as corrected by Chien 1948; Fichter, NASA TP-3658, 1997).
/// The 0.662 sometimes quoted for ν = 0.3 (Timoshenko & Woinowsky-Krieger, *Theory of
/// Plates and Shells*, 2nd ed., 1959, ch. 13) is, as far as this test can tell, the
/// approximate energy-method value, 1.3 % above Hencky's.
#[test]
fn hencky_coefficient_matches_the_tables() {
    let (b0, k) = hencky(0.3);
    let (b04, k4) = hencky(0.4);
    println!("Hencky: nu 0.3: b0 {b0:.5}, K {k:.5}; nu 0.4: b0 {b04:.5}, K {k4:.5}");
    assert!((b0 - 1.7244).abs() < 5e-4, "b0 = {b0}");
    assert!((k - 0.653).abs() < 1e-3, "K(0.3) = {k}");
}

/// A clamped circular membrane (Net II: E 3.0e5 N/m², h 3 mm, ν 0.4 as the flume's nets)
/// under a uniform follower pressure, damped to rest: its centre deflection against
/// Hencky's, K(0.4) from [`hencky`].
///
/// Meshes: 8 rings (217 nodes, 384 triangles, element size a/8) and 16 rings (817 nodes,
/// 1536 triangles, a/16; a 96-sided rim). Measured errors: 0.51 % on both (the mesh has
/// converged; what is left is the theory's order: Föppl–Hencky is a small-strain theory,
/// and the corotated linear strain of the element differs from its membrane strain at order
/// strain, here ~1 % — a Green-strain element measured 0.2 % —, and the pressure here
/// follows the surface's normal where Hencky's stays vertical, a difference of order
/// slope², the slope being below 0.3). The bound is the brief's 5 %: it is not needed by
/// these meshes, and settling is not part of the error (the kinetic energy is driven below
/// 1e-9 of the strain energy; the bending hinges, D/(N·a²) ~ 1e-4 here, are negligible).
#[test]
fn hencky_circular_membrane() {
    let (a, p, nu) = (0.5, 6.0, 0.4);
    let want = hencky(nu).1 * a * (p * a / (3.0e5 * 0.003)).powf(1.0 / 3.0);
    for rings in [8, 16] {
        let w0 = hencky_disk(a, p, nu, rings);
        println!("Hencky, {rings} rings ({} triangles): w0 = {w0:.5} m, closed form {want:.5} m, error {:.2} %", 6 * rings * rings, 100.0 * rel(w0, want));
        assert!(rel(w0, want) < 0.05, "{rings} rings: w0 {w0} vs {want}");
    }
}

/// The centre deflection of the disk of [`hencky_circular_membrane`] in `rings` rings.
fn hencky_disk(a: f64, p: f64, nu: f64, rings: usize) -> f64 {
    let spec = net_ii(nu as Real, 0);
    let nodes = 1 + 3 * rings * (rings + 1);
    let mut st = storage(nodes, 6 * rings * rings, 16);
    let mut ms = MembraneStorage::new(6 * rings * rings);
    let mut params = Params::new(1.0);
    params.gravity = Vec3::ZERO;
    params.global_damping = 15.0;
    let mut w = World::new(st.buffers(), params).unwrap();
    w.attach_membranes(ms.buffers()).unwrap();
    w.add_material(Material::hertz(1e7, 0.4, 0.3, 0.2)).unwrap();
    add_disk(&mut w, a, rings, spec);
    params.dt = 1.0;
    w.set_params(params);
    params.dt = w.critical_dt();
    w.set_params(params);
    let mut load = vec![Vec3::ZERO; nodes];
    let steps = (4.0 / params.dt) as usize;
    for _ in 0..steps {
        apply_pressure(&mut w, p, &mut load);
        w.step().unwrap();
    }
    let e = w.energy();
    assert!(e.kinetic < 1e-9 * e.membrane_strain, "not at rest: {e:?}");
    // The disk's winding makes the pressure push towards −z: the deflection's size.
    (w.position(0).z as f64).abs()
}

/// A 2 × 2 fixed patch of triangles in z = 0 (half-thickness 1.5 mm); a steel sphere of
/// radius 1 cm at `(x, y)` dropped at `v` (no gravity) with restitution `e`, 2000 steps per
/// contact as the wall test. Returns (rebound / impact speed, peak contact force).
fn bounce_on_patch(x: f64, y: f64, v: f64, e: f64) -> (f64, f64) {
    let mut st = storage(10, 9, 16);
    let mut ms = MembraneStorage::new(8);
    let r = 0.01;
    let mut w = World::new(st.buffers(), Params::new(1.0)).unwrap();
    w.attach_membranes(ms.buffers()).unwrap();
    let mat = w
        .add_material(Material::hertz(2.0e11, 0.3, 0.0, e as Real))
        .unwrap();
    let panel = PanelParams {
        width: 0.1,
        height: 0.1,
        nodes_x: 3,
        nodes_y: 3,
        spec: TriangleSpec {
            young: 2.0e11,
            ..net_ii(0.3, mat)
        },
        clamp: Edges::ALL,
    };
    let origin = Vec3::new(-0.05, -0.05, 0.0);
    let idx = add_panel(&mut w, origin, &Axes::WORLD, &panel, 0).unwrap();
    // The centre node too: a rigid patch.
    w.edit_node(idx.node(1, 1) as usize, |n| n.motion = Motion::Fixed)
        .unwrap();
    let reach = r + 0.0015;
    let mass = 7850.0 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let e_star = 2.0e11 / (2.0 * (1.0 - 0.09));
    let delta = (15.0 * mass * v * v / (16.0 * e_star * r.sqrt())).powf(0.4);
    let dt = 2.9432 * delta / v / 2000.0;
    let mut p = Params::new(dt as Real);
    p.gravity = Vec3::ZERO;
    w.set_params(p);
    let ball = Node::sphere(
        Vec3::new(x as Real, y as Real, (reach + 0.2 * v * dt) as Real),
        r as Real,
        7850.0,
    )
    .with_material(mat)
    .with_velocity(Vec3::new(0.0, 0.0, -(v as Real)))
    .with_flags(ringnet_core::flags::SPHERE);
    let b = w.add_node(ball).unwrap() as usize;
    let mut peak: f64 = 0.0;
    for _ in 0..6000 {
        w.step().unwrap();
        peak = peak.max(w.node(b).force.length() as f64);
    }
    (w.velocity(b).z as f64 / v, peak)
}

/// Restitution on a face and on the shared diagonal edge of two triangles (the patch's cell
/// (0, 0) has its diagonal from (−5, −5) cm to (0, 0)): the same rebound and the same peak
/// force (the edge is counted once, not by both triangles), and Hertz's peak force on a
/// plane (Johnson §11.4) within 3 %.
#[test]
fn sphere_bounces_on_triangles_with_the_configured_restitution() {
    let (v, e) = (1.0, 0.5);
    let (face, peak_face) = bounce_on_patch(-0.035, -0.015, v, e);
    let (edge, peak_edge) = bounce_on_patch(-0.025, -0.025, v, e);
    let (vertex, peak_vertex) = bounce_on_patch(0.0, 0.0, v, e);
    println!("restitution: face {face:.4}, edge {edge:.4}, vertex {vertex:.4}; peak force face {peak_face:.1} N, edge {peak_edge:.1} N, vertex {peak_vertex:.1} N");
    for got in [face, edge, vertex] {
        assert!(rel(got, e) < 0.02, "rebound {got} vs {e}");
    }
    assert!(rel(peak_edge, peak_face) < 0.01 && rel(peak_vertex, peak_face) < 0.01);
    let (_, peak_elastic) = bounce_on_patch(-0.035, -0.015, v, 1.0);
    let r: f64 = 0.01;
    let mass = 7850.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let e_star = 2.0e11 / (2.0 * (1.0 - 0.09));
    let delta = (15.0 * mass * v * v / (16.0 * e_star * r.sqrt())).powf(0.4);
    let f_max = 4.0 / 3.0 * e_star * r.sqrt() * delta.powf(1.5);
    println!("elastic peak {peak_elastic:.1} N vs Hertz {f_max:.1} N");
    assert!(rel(peak_elastic, f_max) < 0.03);
}

/// A steel sphere (radius 1 cm) resting under gravity on a rigid triangle patch of a soft
/// contact material (E 10 MPa, Hertz): it comes to rest at Hertz's static overlap
/// δ = (3·m·g/(4·E*·√R))^{2/3} (Johnson §4.2) within 2 %.
#[test]
fn sphere_rests_on_triangles_at_the_static_overlap() {
    let mut st = storage(10, 9, 16);
    let mut ms = MembraneStorage::new(8);
    let (r, young): (f64, f64) = (0.01, 1.0e7);
    let mut p = Params::new(1e-5);
    p.global_damping = 20.0;
    let mut w = World::new(st.buffers(), p).unwrap();
    w.attach_membranes(ms.buffers()).unwrap();
    let mat = w
        .add_material(Material::hertz(young as Real, 0.3, 0.3, 0.5))
        .unwrap();
    let panel = PanelParams {
        width: 0.1,
        height: 0.1,
        nodes_x: 3,
        nodes_y: 3,
        spec: net_ii(0.3, mat),
        clamp: Edges::ALL,
    };
    let idx = add_panel(
        &mut w,
        Vec3::new(-0.05, -0.05, 0.0),
        &Axes::WORLD,
        &panel,
        0,
    )
    .unwrap();
    w.edit_node(idx.node(1, 1) as usize, |n| n.motion = Motion::Fixed)
        .unwrap();
    let ball = Node::sphere(
        Vec3::new(-0.02, -0.03, (r + 0.0015 + 1e-4) as Real),
        r as Real,
        7850.0,
    )
    .with_material(mat);
    let b = w.add_node(ball).unwrap() as usize;
    w.run(60_000).unwrap();
    let mass = w.node(b).mass as f64;
    let e_star = young / (2.0 * (1.0 - 0.09));
    let want = (3.0 * mass * 9.81 / (4.0 * e_star * r.sqrt())).powf(2.0 / 3.0);
    let got = r + 0.0015 - w.position(b).z as f64;
    println!(
        "static overlap {got:.4e} m, Hertz {want:.4e} m, error {:.3} %, speed {:.1e} m/s",
        100.0 * rel(got, want),
        w.velocity(b).length()
    );
    assert!(rel(got, want) < 0.02, "overlap {got} vs {want}");
}

/// A sphere of 0.3 kg on a horizontal Net II panel (0.4 m square, 17 × 17 nodes, clamped all
/// round), settled with global damping: the load on the clamps is the weight of the sphere
/// and of the panel's free nodes (0.5 %: the residual motion after settling).
#[test]
fn clamped_membrane_carries_a_resting_sphere() {
    let (mut w_store, mut ms) = (
        storage(17 * 17 + 1, 512 + 1, 1024),
        MembraneStorage::new(512),
    );
    let mut p = Params::new(1.0);
    p.global_damping = 10.0;
    let mut w = World::new(w_store.buffers(), p).unwrap();
    w.attach_membranes(ms.buffers()).unwrap();
    let mat = w
        .add_material(Material::hertz(1.0e7, 0.3, 0.3, 0.2))
        .unwrap();
    let panel = PanelParams {
        width: 0.4,
        height: 0.4,
        nodes_x: 17,
        nodes_y: 17,
        spec: net_ii(0.4, mat),
        clamp: Edges::ALL,
    };
    assert_eq!(panel.capacity().triangles, 512);
    let idx = add_panel(&mut w, Vec3::new(-0.2, -0.2, 0.0), &Axes::WORLD, &panel, 0).unwrap();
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

/// The energy account balances with membranes: a sphere dropped at 2 m/s on a clamped
/// panel (membrane damping, no global damping): the balance drifts by less than 1 % of the
/// energy the membrane and the contact dissipated.
#[test]
fn membrane_energy_balances() {
    let (mut w_store, mut ms) = (
        storage(13 * 13 + 1, 288 + 1, 1024),
        MembraneStorage::new(288),
    );
    let mut w = World::new(w_store.buffers(), Params::new(1.0)).unwrap();
    w.attach_membranes(ms.buffers()).unwrap();
    let mat = w
        .add_material(Material::hertz(1.0e7, 0.3, 0.3, 0.2))
        .unwrap();
    let panel = PanelParams {
        width: 0.3,
        height: 0.3,
        nodes_x: 13,
        nodes_y: 13,
        spec: net_ii(0.4, mat),
        clamp: Edges::SIDES_AND_BOTTOM,
    };
    add_panel(
        &mut w,
        Vec3::new(-0.15, -0.15, 0.0),
        &Axes::WORLD,
        &panel,
        0,
    )
    .unwrap();
    let ball = Node::sphere(Vec3::new(0.01, 0.02, 0.025), 0.02, 2650.0)
        .with_material(mat)
        .with_velocity(Vec3::new(0.0, 0.0, -2.0));
    w.add_node(ball).unwrap();
    let mut p = *w.params();
    p.dt = 0.5 * w.critical_dt();
    w.set_params(p);
    w.prepare().unwrap();
    let e0 = w.energy();
    w.run((0.3 / p.dt) as u32).unwrap();
    let e = w.energy();
    let drift = (e.balance() - e0.balance()) as f64;
    let lost = (e.dissipated() - e0.dissipated()) as f64;
    println!("energy: drift {drift:.3e} J, dissipated {lost:.3e} J (membrane {:.3e}, contact {:.3e}), strain {:.3e} J", e.dissipated_membrane, e.dissipated_contact, e.membrane_strain);
    assert!(e.dissipated_membrane > 0.0 && lost > 0.0);
    assert!(drift.abs() < 0.01 * lost, "drift {drift} of {lost}");
}

/// A 20 × 20 panel (clamped at its sides and bottom, tilted) under 150 falling grains.
fn panel_and_grains(w: &mut World<'_>) -> PanelIndex {
    let mat = w
        .add_material(Material::hertz(1.0e7, 0.3, 0.4, 0.2))
        .unwrap();
    let panel = PanelParams {
        width: 0.4,
        height: 0.4,
        nodes_x: 20,
        nodes_y: 20,
        spec: TriangleSpec {
            young: 2.75e6,
            ..net_ii(0.4, mat)
        },
        clamp: Edges::SIDES_AND_BOTTOM,
    };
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
    let (mut st, mut ms) = (
        storage(400 + 150, 722 + 150, 8192),
        MembraneStorage::new(722),
    );
    let mut w = World::new(st.buffers(), Params::new(1.0)).unwrap();
    w.attach_membranes(ms.buffers()).unwrap();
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
    let (mut st, mut ms) = (
        storage((n * n) as usize + 2000, tris + 2000, 40_000),
        MembraneStorage::new(tris),
    );
    let mut w = World::new(st.buffers(), Params::new(1.0)).unwrap();
    w.attach_membranes(ms.buffers()).unwrap();
    let mat = w
        .add_material(Material::hertz(1.0e7, 0.3, 0.4, 0.2))
        .unwrap();
    let panel = PanelParams {
        width: 2.0,
        height: 2.0,
        nodes_x: n,
        nodes_y: n,
        spec: net_ii(0.4, mat),
        clamp: Edges::ALL,
    };
    add_panel(&mut w, Vec3::new(-1.0, -1.0, 0.0), &Axes::WORLD, &panel, 0).unwrap();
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

/// The force on a sphere (radius 1 cm, steel on a soft material) held with its centre at `c`
/// over a rigid patch of 3 × 3 cells (18 triangles, 9 cm square, 1.5 mm half-thickness);
/// `lift` raises the patch's four inner nodes (a tent: convex edges and vertices).
fn held_force(c: Vec3, lift: f64) -> Vec3 {
    let mut st = storage(17, 19, 64);
    let mut ms = MembraneStorage::new(18);
    let mut p = Params::new(1e-6);
    p.gravity = Vec3::ZERO;
    let mut w = World::new(st.buffers(), p).unwrap();
    w.attach_membranes(ms.buffers()).unwrap();
    let mat = w
        .add_material(Material::hertz(1.0e7, 0.3, 0.3, 0.5))
        .unwrap();
    let panel = PanelParams {
        width: 0.09,
        height: 0.09,
        nodes_x: 4,
        nodes_y: 4,
        spec: net_ii(0.3, mat),
        clamp: Edges::ALL,
    };
    let idx = add_panel(
        &mut w,
        Vec3::new(-0.045, -0.045, 0.0),
        &Axes::WORLD,
        &panel,
        0,
    )
    .unwrap();
    for (i, j) in [(1, 1), (1, 2), (2, 1), (2, 2)] {
        w.edit_node(idx.node(i, j) as usize, |n| {
            n.motion = Motion::Fixed;
            n.pos.z += lift as Real;
        })
        .unwrap();
    }
    let ball = Node::sphere(c, 0.01, 7850.0).with_material(mat);
    let b = w.add_node(ball).unwrap() as usize;
    w.prepare().unwrap();
    w.node(b).force
}

/// Over a flat patch every position (random, and exactly over vertices and edges) feels
/// exactly one contact: Hertz's force of a plane for its overlap, along the normal (to 1e-9).
/// Over a tent's apex and ridge (the convex side: the vertex and edge regions are where the
/// sphere's centre projects outside every face) there is one contact too.
#[test]
fn each_contact_with_a_mesh_is_counted_once() {
    let delta: f64 = 2e-5;
    let e_star = 1.0e7 / (2.0 * (1.0 - 0.09));
    let hertz = 4.0 / 3.0 * e_star * 0.01f64.sqrt() * delta.powf(1.5);
    let mut seed: u64 = 7;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut spots: Vec<(f64, f64)> = (0..200)
        .map(|_| (0.06 * rnd() - 0.03, 0.06 * rnd() - 0.03))
        .collect();
    for i in 0..4 {
        for j in 0..4 {
            let (x, y) = (-0.045 + 0.03 * i as f64, -0.045 + 0.03 * j as f64);
            spots.push((x, y)); // vertices
            spots.push((x + 0.015, y)); // edges along x
            spots.push((x, y + 0.015)); // edges along y
            spots.push((x + 0.015, y + 0.015)); // diagonals
        }
    }
    let mut worst: f64 = 0.0;
    for &(x, y) in &spots {
        // Stay over the patch: a sphere past its outer edge touches the rim's edges.
        if x.abs() > 0.04 || y.abs() > 0.04 {
            continue;
        }
        let f = held_force(
            Vec3::new(x as Real, y as Real, (0.0115 - delta) as Real),
            0.0,
        );
        worst = worst
            .max(rel(f.z as f64, hertz))
            .max((f.x.abs() + f.y.abs()) as f64 / hertz);
    }
    println!(
        "flat patch: {} spots, worst relative force error {worst:.2e} (Hertz {hertz:.4} N)",
        spots.len()
    );
    assert!(worst < 1e-9, "worst {worst}");
    // Tent: inner nodes 1 cm up, slopes of α = atan(1/3) down to the rim. A sphere over the
    // flat top (a face), in the wedge of a ridge (an edge: between the normals of the top and
    // of the slope) and in the cone of a top corner (a vertex), at overlap δ from it.
    let (alpha, reach) = ((1.0f64 / 3.0).atan(), 0.0115 - delta);
    let ridge = Vec3::new(0.015, 0.0, 0.01);
    let corner = Vec3::new(0.015, 0.015, 0.01);
    let wedge = Vec3::new(
        (0.5 * alpha).sin() as Real,
        0.0,
        (0.5 * alpha).cos() as Real,
    );
    let cone = Vec3::new(0.1, 0.1, 1.0).normalize();
    for (c, what) in [
        (Vec3::new(0.0, 0.003, (0.01 + reach) as Real), "top face"),
        (ridge + wedge * reach as Real, "ridge"),
        (corner + cone * reach as Real, "corner"),
    ] {
        let f = held_force(c, 0.01);
        println!("tent {what}: force {f:?}");
        assert!(rel(f.length() as f64, hertz) < 1e-9, "{what}: {f:?}");
    }
}

/// A flume-like impact: 300 grains (radius 3 mm, 2650 kg/m³, a stiff contact of 1 GPa) at
/// 3.4 m/s against a vertical Net I panel (0.2 × 0.15 m, 3 mm, clamped at its sides and
/// bottom; grain–net restitution 0.2): none passes through the membrane, the panel stays
/// finite, it bulges downstream and the load on the clamps along the flow peaks at a positive
/// value (a smoke test of the flume's case, no reference value).
#[test]
fn grains_do_not_pass_through_a_net() {
    let (nx, ny) = (21u32, 16u32);
    let tris = 2 * (nx as usize - 1) * (ny as usize - 1);
    let (mut st, mut ms) = (
        storage((nx * ny) as usize + 300, tris + 300, 20_000),
        MembraneStorage::new(tris),
    );
    let mut w = World::new(st.buffers(), Params::new(1.0)).unwrap();
    w.attach_membranes(ms.buffers()).unwrap();
    let grain = w
        .add_material(Material::hertz(1.0e9, 0.25, 0.5, 0.5))
        .unwrap();
    let net = w
        .add_material(Material::hertz(1.0e9, 0.4, 0.5, 0.5))
        .unwrap();
    w.set_pair(ringnet_core::PairOverride {
        a: grain,
        b: net,
        friction: 0.4,
        restitution: 0.2,
        rolling: 0.0,
    })
    .unwrap();
    let panel = PanelParams {
        width: 0.2,
        height: 0.15,
        nodes_x: nx,
        nodes_y: ny,
        spec: TriangleSpec {
            young: 2.75e6,
            ..net_ii(0.4, net)
        },
        clamp: Edges::SIDES_AND_BOTTOM,
    };
    // The panel in the plane x = 0, facing the flow along +x.
    let axes = Axes {
        x: Vec3::Y,
        y: Vec3::Z,
        z: Vec3::X,
    };
    let idx = add_panel(&mut w, Vec3::new(0.0, -0.1, 0.0), &axes, &panel, 0).unwrap();
    let first = w.node_count();
    for k in 0..300 {
        let (i, j, l) = (k % 10, (k / 10) % 6, k / 60);
        let pos = Vec3::new(
            -0.01 - 0.008 * l as Real,
            -0.045 + 0.01 * i as Real,
            0.02 + 0.01 * j as Real,
        );
        w.add_node(
            Node::sphere(pos, 0.003, 2650.0)
                .with_material(grain)
                .with_velocity(Vec3::new(3.4, 0.0, 0.0)),
        )
        .unwrap();
    }
    let mut p = *w.params();
    p.max_contact_speed = 4.0;
    p.dt = 1.0;
    w.set_params(p);
    p.dt = w.critical_dt();
    w.set_params(p);
    let (mut peak, mut touching, mut f_max): (f64, u32, f64) = (0.0, 0, 0.0);
    let steps = (0.05 / p.dt) as u32;
    for s in 0..steps {
        touching = touching.max(w.step().unwrap().active_contacts);
        peak = peak.max(idx.support_load(&w).x as f64);
        if s % 50 == 0 {
            f_max = f_max.max(idx.max_deflection(&w).0 as f64);
        }
    }
    // Through the net: a grain centre downstream of the deflected panel where it stands.
    let through = (first..w.node_count())
        .filter(|&g| {
            let c = w.position(g);
            let (i, j) = (
                (((c.y + 0.1) / 0.01).round() as i64).clamp(0, nx as i64 - 1) as u32,
                ((c.z / 0.01).round() as i64).clamp(0, ny as i64 - 1) as u32,
            );
            c.z < 0.15 && c.y.abs() < 0.1 && c.x > idx.deflection(&w, i, j) + 0.003
        })
        .count();
    println!("net impact: dt {:.2e} s, {steps} steps, peak clamp load along the flow {peak:.2} N, most touching {touching}, largest downstream deflection {f_max:.4} m, {through} grains through", p.dt);
    assert!(touching > 0 && peak > 0.0 && f_max > 0.0);
    assert_eq!(through, 0);
}

/// Bending: a 21 × 21 panel bent onto a cylinder of curvature κ about its y axis (arc length
/// kept) stores in its hinges a plate's ½·D·κ² per area of the strips the interior edges
/// across the bending span: (n − 2)/(n − 1) of the panel (the edges at the rim have one
/// triangle). Each such edge turns by κ·dx exactly (the faces are chords).
#[test]
fn bent_panel_stores_the_plate_bending_energy() {
    let n = 21u32;
    let (mut st, mut ms) = (
        storage((n * n) as usize, 800, 16),
        MembraneStorage::new(800),
    );
    let mut p = Params::new(1e-6);
    p.gravity = Vec3::ZERO;
    let mut w = World::new(st.buffers(), p).unwrap();
    w.attach_membranes(ms.buffers()).unwrap();
    w.add_material(Material::hertz(1e7, 0.3, 0.3, 0.5)).unwrap();
    let spec = TriangleSpec {
        young: 2.75e6,
        ..net_ii(0.4, 0)
    };
    let side = 0.2;
    let panel = PanelParams {
        width: side,
        height: side,
        nodes_x: n,
        nodes_y: n,
        spec,
        clamp: Edges::default(),
    };
    let idx = add_panel(&mut w, Vec3::ZERO, &Axes::WORLD, &panel, 0).unwrap();
    let kappa = 2.0f64;
    for k in 0..idx.node_count() {
        w.edit_node((idx.first_node + k) as usize, |node| {
            let s = node.pos.x as f64 - 0.5 * side;
            node.pos.x = (0.5 * side + (kappa * s).sin() / kappa) as Real;
            node.pos.z = ((1.0 - (kappa * s).cos()) / kappa) as Real;
        })
        .unwrap();
    }
    w.prepare().unwrap();
    let bending: f64 = w.hinges().iter().map(|h| h.strain_energy() as f64).sum();
    let d = 2.75e6 * 0.003f64.powi(3) / (12.0 * (1.0 - 0.16));
    let want = 0.5 * d * kappa * kappa * side * side * (n - 2) as f64 / (n - 1) as f64;
    println!(
        "bent panel: hinge energy {bending:.6e} J, plate {want:.6e} J, ratio {:.6}",
        bending / want
    );
    assert!(rel(bending, want) < 1e-6, "{bending} vs {want}");
}
