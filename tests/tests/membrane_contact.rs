//! Sphere–triangle contact on membranes (`ringnet_core::membrane`): the configured restitution
//! on a face, an edge and a vertex, Hertz's static overlap, exactly one contact per spot of a
//! mesh (no doubled force at a shared edge or vertex), and grains that do not pass through a
//! net.

// `as f64` on `Real` reads the same in an f32 build of these cases.
#![allow(clippy::unnecessary_cast)]

include!("support/membrane.rs");

/// A 2 × 2 fixed patch of triangles in z = 0 (half-thickness 1.5 mm); a steel sphere of
/// radius 1 cm at `(x, y)` dropped at `v` (no gravity) with restitution `e`, 2000 steps per
/// contact as the wall test. Returns (rebound / impact speed, peak contact force).
fn bounce_on_patch(x: f64, y: f64, v: f64, e: f64) -> (f64, f64) {
    let (mut st, mut ms) = panel_storage(3, 3, 1, 16);
    let r = 0.01;
    let mut w = membrane_world(&mut st, &mut ms, Params::new(1.0));
    let mat = hertz(&mut w, 2.0e11, 0.3, 0.0, e as Real);
    // The centre node fixed too: a rigid patch.
    rigid_patch(&mut w, 0.1, 3, net_ii_with_young(2.0e11, 0.3, mat), 0.0);
    let reach = r + 0.0015;
    let mass = 7850.0 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let e_star = 2.0e11 / (2.0 * (1.0 - 0.09));
    let delta = (15.0 * mass * v * v / (16.0 * e_star * r.sqrt())).powf(0.4);
    let dt = 2.9432 * delta / v / 2000.0;
    w.set_params(params_no_gravity(dt as Real));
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
    let (mut st, mut ms) = panel_storage(3, 3, 1, 16);
    let (r, young): (f64, f64) = (0.01, 1.0e7);
    let mut p = Params::new(1e-5);
    p.global_damping = 20.0;
    let mut w = membrane_world(&mut st, &mut ms, p);
    let mat = hertz(&mut w, young as Real, 0.3, 0.3, 0.5);
    rigid_patch(&mut w, 0.1, 3, net_ii(0.3, mat), 0.0);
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

/// The force on a sphere (radius 1 cm, steel on a soft material) held with its centre at `c`
/// over a rigid patch of 3 × 3 cells (18 triangles, 9 cm square, 1.5 mm half-thickness);
/// `lift` raises the patch's four inner nodes (a tent: convex edges and vertices).
fn held_force(c: Vec3, lift: f64) -> Vec3 {
    let (mut st, mut ms) = panel_storage(4, 4, 1, 64);
    let mut w = membrane_world(&mut st, &mut ms, params_no_gravity(1e-6));
    let mat = hertz(&mut w, 1.0e7, 0.3, 0.3, 0.5);
    rigid_patch(&mut w, 0.09, 4, net_ii(0.3, mat), lift as Real);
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
    let (mut st, mut ms) = panel_storage(nx, ny, 300, 20_000);
    let mut w = membrane_world(&mut st, &mut ms, Params::new(1.0));
    let grain = hertz(&mut w, 1.0e9, 0.25, 0.5, 0.5);
    let net = hertz(&mut w, 1.0e9, 0.4, 0.5, 0.5);
    w.set_pair(ringnet_core::PairOverride {
        a: grain,
        b: net,
        friction: 0.4,
        restitution: 0.2,
        rolling: 0.0,
    })
    .unwrap();
    let panel = panel_params(
        (0.2, 0.15),
        (nx, ny),
        net_ii_with_young(2.75e6, 0.4, net),
        Edges::SIDES_AND_BOTTOM,
    );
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
    let p = set_critical_dt(&mut w, p);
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
