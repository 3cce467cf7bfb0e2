//! Membrane barriers (`ringnet_core::membrane`) against closed forms: Hencky's clamped circular
//! membrane under pressure (the coefficient as tabulated, the centre deflection), the plate
//! bending energy a bent panel stores in its hinges, and the energy account of a loaded panel.

// `as f64` on `Real` reads the same in an f32 build of these cases.
#![allow(clippy::unnecessary_cast)]

include!("support/membrane.rs");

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
    let mut params = params_no_gravity(1.0);
    params.global_damping = 15.0;
    let mut w = membrane_world(&mut st, &mut ms, params);
    hertz(&mut w, 1e7, 0.4, 0.3, 0.2);
    add_disk(&mut w, a, rings, spec);
    let params = set_critical_dt(&mut w, params);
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

/// The energy account balances with membranes: a sphere dropped at 2 m/s on a clamped
/// panel (membrane damping, no global damping): the balance drifts by less than 1 % of the
/// energy the membrane and the contact dissipated.
#[test]
fn membrane_energy_balances() {
    let (mut w_store, mut ms) = panel_storage(13, 13, 1, 1024);
    let mut w = membrane_world(&mut w_store, &mut ms, Params::new(1.0));
    let mat = hertz(&mut w, 1.0e7, 0.3, 0.3, 0.2);
    let panel = panel_params(
        (0.3, 0.3),
        (13, 13),
        net_ii(0.4, mat),
        Edges::SIDES_AND_BOTTOM,
    );
    add_flat_panel(&mut w, Vec3::new(-0.15, -0.15, 0.0), &panel);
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

/// Bending: a 21 × 21 panel bent onto a cylinder of curvature κ about its y axis (arc length
/// kept) stores in its hinges a plate's ½·D·κ² per area of the strips the interior edges
/// across the bending span: (n − 2)/(n − 1) of the panel (the edges at the rim have one
/// triangle). Each such edge turns by κ·dx exactly (the faces are chords).
#[test]
fn bent_panel_stores_the_plate_bending_energy() {
    let n = 21u32;
    let (mut st, mut ms) = panel_storage(n, n, 0, 16);
    let mut w = membrane_world(&mut st, &mut ms, params_no_gravity(1e-6));
    hertz(&mut w, 1e7, 0.3, 0.3, 0.5);
    let spec = net_ii_with_young(2.75e6, 0.4, 0);
    let side = 0.2;
    let panel = panel_params((side, side), (n, n), spec, Edges::default());
    let idx = add_flat_panel(&mut w, Vec3::ZERO, &panel);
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
