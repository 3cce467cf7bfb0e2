// Contact laws against closed forms. Included once per precision.

use rc::{Motion, Wall};

const E_STEEL: f64 = 2.0e11;
const NU: f64 = 0.3;

/// Drops a steel ball of radius `r` on a steel plane at `v` (no gravity) with restitution
/// `e`; returns (peak force, contact duration, rebound speed / impact speed).
fn bounce(r: f64, v: f64, e: f64, steps_per_contact: f64) -> (f64, f64, f64) {
    let mut st = storage(1, 0, 1, 1, 4);
    let e_star = E_STEEL / (2.0 * (1.0 - NU * NU));
    let mass = 7850.0 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let delta = (15.0 * mass * v * v / (16.0 * e_star * r.sqrt())).powf(0.4);
    let t_c = 2.9432 * delta / v;
    let dt = t_c / steps_per_contact;
    let mut w = World::new(st.buffers(), params_no_gravity(dt)).unwrap();
    let mat = w.add_material(steel(0.0, e)).unwrap();
    w.add_wall(Wall::plane(Vec3::ZERO, Vec3::Z).with_material(mat)).unwrap();
    w.add_node(Node::sphere(Vec3::new(0.0, 0.0, (r + 0.2 * v * dt) as Real), r as Real, 7850.0).with_velocity(Vec3::new(0.0, 0.0, -(v as Real)))).unwrap();
    let (mut peak, mut first, mut last): (f64, f64, f64) = (0.0, -1.0, -1.0);
    for _ in 0..(3.0 * steps_per_contact) as usize {
        w.step().unwrap();
        let f = w.walls()[0].force.length() as f64;
        if f > 0.0 {
            if first < 0.0 {
                first = w.time() as f64;
            }
            last = w.time() as f64;
        }
        peak = peak.max(f);
    }
    let rebound = w.node(0).vel.z as f64 / v;
    (peak, last - first + dt, rebound)
}

/// Hertz sphere on plane at 1 m/s, elastic: peak force 4/3·E*·√R·δ_max^{3/2} with
/// δ_max = (15 m v²/(16 E* √R))^{2/5} and duration 2.9432·δ_max/v (Johnson, Contact
/// Mechanics §11.4). With 2000 steps per contact the sampling error of both is ~1e-3, far
/// inside the 3 %.
#[test]
fn hertz_impact_peak_force_and_duration() {
    let (r, v): (f64, f64) = (0.01, 1.0);
    let e_star = E_STEEL / (2.0 * (1.0 - NU * NU));
    let mass = 7850.0 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let delta = (15.0 * mass * v * v / (16.0 * e_star * f64::sqrt(r))).powf(0.4);
    let f_max = 4.0 / 3.0 * e_star * r.sqrt() * delta.powf(1.5);
    let t_c = 2.9432 * delta / v;
    let (peak, duration, rebound) = bounce(r, v, 1.0, 2000.0);
    assert!(rel(peak, f_max) < 0.03, "peak {peak} vs {f_max}");
    assert!(rel(duration, t_c) < 0.03, "duration {duration:e} vs {t_c:e}");
    assert!(rel(rebound, 1.0) < tol(1e-3, 1e-2), "elastic rebound {rebound}");
}

/// Restitution: the damping coefficient is solved from the same dimensionless contact ODE
/// the solver integrates, so the measured restitution differs from the configured one only
/// by the time discretisation (~1e-3 at 2000 steps per contact). Bound 2 % (the issue's), at
/// two speeds a decade apart (the Tsuji law is speed-independent) and two restitutions.
#[test]
fn configured_restitution_is_measured() {
    for &e in &[0.5, 0.8] {
        for &v in &[0.1, 1.0] {
            let (_, _, rebound) = bounce(0.01, v, e, 2000.0);
            assert!(rel(rebound, e) < 0.02, "e = {e}, v = {v}: measured {rebound}");
        }
    }
}

/// A ball on an incline, its rotation locked (huge inertia) so that it behaves as the block
/// of the textbook: it sticks when tan θ < μ and otherwise slides at g(sin θ − μ cos θ).
/// The acceleration is measured between 0.05 s and 0.25 s, after the normal contact settles;
/// 1 % is the bound (the residual normal oscillation adds ~1e-4).
fn incline(theta_deg: f64, mu: f64) -> (f64, f64) {
    let theta = theta_deg.to_radians();
    let r: f64 = 0.02;
    let mut st = storage(1, 0, 1, 1, 4);
    let mut w = World::new(st.buffers(), Params::new(2e-6)).unwrap();
    let mat = w.add_material(steel(mu, 0.3)).unwrap();
    let n = Vec3::new(-(theta.sin() as Real), 0.0, theta.cos() as Real);
    w.add_wall(Wall::plane(Vec3::ZERO, n).with_material(mat)).unwrap();
    let mut ball = Node::sphere(n * (r as Real), r as Real, 7850.0);
    ball.inertia = 1e9;
    // Start at the static Hertz overlap to avoid a drop.
    let e_star = E_STEEL / (2.0 * (1.0 - NU * NU));
    let fn_static = ball.mass as f64 * 9.81 * theta.cos();
    let delta = (fn_static / (4.0 / 3.0 * e_star * r.sqrt())).powf(2.0 / 3.0);
    ball.pos = n * ((r - delta) as Real);
    let down = Vec3::new(theta.cos() as Real, 0.0, theta.sin() as Real) * -1.0;
    w.add_node(ball).unwrap();
    let speed = |w: &World<'_>| w.node(0).vel.dot(down) as f64;
    w.run(25_000).unwrap();
    let (t1, v1) = (w.time() as f64, speed(&w));
    w.run(100_000).unwrap();
    let (t2, v2) = (w.time() as f64, speed(&w));
    ((v2 - v1) / (t2 - t1), v2)
}

#[test]
fn incline_sticks_below_friction_angle() {
    let (a, v) = incline(20.0, 0.5);
    assert!(v.abs() < 1e-4 && a.abs() < 1e-3, "tan 20° < 0.5 must stick: a = {a}, v = {v}");
}

#[test]
fn incline_slides_at_coulomb_acceleration() {
    let (theta, mu) = (35.0f64, 0.5);
    let want = 9.81 * (theta.to_radians().sin() - mu * theta.to_radians().cos());
    let (a, _) = incline(theta, mu);
    assert!(rel(a, want) < 0.01, "a = {a} vs {want}");
}

/// Rolling resistance: a ball rolling on a plane with rolling coefficient μ_r decelerates;
/// with the constant-torque limit M = μ_r·R·F_n the closed form for a solid sphere rolling
/// without slip is a = −(5/7)·μ_r·g. Bound 3 % (the elastic–plastic spring takes a few steps
/// to reach its limit, and the Hertz overlap shortens the lever by δ/R ~ 1e-4).
#[test]
fn rolling_resistance_decelerates_at_closed_form() {
    let r: f64 = 0.02;
    let mu_r = 0.05;
    let mut st = storage(1, 0, 1, 1, 4);
    let mut w = World::new(st.buffers(), Params::new(2e-6)).unwrap();
    let mat = w.add_material(steel(0.8, 0.3).with_rolling(mu_r as Real)).unwrap();
    w.add_wall(Wall::plane(Vec3::ZERO, Vec3::Z).with_material(mat)).unwrap();
    let e_star = E_STEEL / (2.0 * (1.0 - NU * NU));
    let mut ball = Node::sphere(Vec3::ZERO, r as Real, 7850.0);
    let delta = (ball.mass as f64 * 9.81 / (4.0 / 3.0 * e_star * r.sqrt())).powf(2.0 / 3.0);
    ball.pos = Vec3::new(0.0, 0.0, (r - delta) as Real);
    let v0 = 1.0;
    ball.vel = Vec3::new(v0 as Real, 0.0, 0.0);
    ball.angvel = Vec3::new(0.0, (v0 / r) as Real, 0.0);
    w.add_node(ball).unwrap();
    w.run(25_000).unwrap();
    let (t1, v1) = (w.time() as f64, w.node(0).vel.x as f64);
    w.run(100_000).unwrap();
    let (t2, v2) = (w.time() as f64, w.node(0).vel.x as f64);
    let a = (v2 - v1) / (t2 - t1);
    let want = -5.0 / 7.0 * mu_r * 9.81;
    assert!(rel(a, want) < 0.03, "a = {a} vs {want}");
    let _ = Motion::Free;
}

/// The linear spring–dashpot of the granular flume (SPEC §6), two equal spheres head on (no
/// gravity, no friction): returns (restitution, contact duration). The contact is the
/// damped oscillator m*·δ̈ + 2β√(m*k)·δ̇ + k·δ = 0, whose closed form gives the restitution
/// e exactly (β = −ln e/√(π² + ln² e)) and the duration π/(ω₀√(1 − β²)), ω₀ = √(k/m*).
fn linear_pair(e: f64, steps_per_contact: f64) -> (f64, f64, f64) {
    let (r, rho, v, k) = (0.003f64, 2650.0, 1.0, 2.0e5);
    let mass = rho * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let m_eff = 0.5 * mass;
    let ln = e.ln();
    let beta = -ln / (std::f64::consts::PI.powi(2) + ln * ln).sqrt();
    let t_c = std::f64::consts::PI / ((k / m_eff).sqrt() * (1.0 - beta * beta).sqrt());
    let dt = t_c / steps_per_contact;
    let mut st = storage(2, 0, 0, 2, 8);
    let mut w = World::new(st.buffers(), params_no_gravity(dt)).unwrap();
    let mat = w
        .add_material(Material {
            law: rc::NormalLaw::SpringDashpot {
                normal_stiffness: (2.0 * k) as Real,
                tangential_ratio: 1.0,
            },
            young: 1.0e9,
            poisson: 0.3,
            friction: 0.0,
            restitution: e as Real,
            rolling: 0.0,
        })
        .unwrap();
    let gap = 0.5 * v * dt;
    for (x, u) in [(-(r + gap), 0.5 * v), (r + gap, -0.5 * v)] {
        let ball = Node::sphere(Vec3::new(x as Real, 0.0, 0.0), r as Real, rho as Real)
            .with_material(mat)
            .with_velocity(Vec3::new(u as Real, 0.0, 0.0));
        w.add_node(ball).unwrap();
    }
    let (mut first, mut last) = (-1.0f64, -1.0f64);
    for _ in 0..(3.0 * steps_per_contact) as usize {
        w.step().unwrap();
        let touching = (w.position(1).x - w.position(0).x) < (2.0 * r) as Real;
        if touching {
            if first < 0.0 {
                first = w.time() as f64;
            }
            last = w.time() as f64;
        }
    }
    let rebound = (w.node(1).vel.x - w.node(0).vel.x) as f64 / v;
    (rebound, last - first + dt, t_c)
}

/// The flume's restitutions (0.15 grain–grain, 0.55 grain–base) measured within 2 % and the
/// contact duration within 3 % of the closed form (the bounds). At 400 steps per
/// contact the duration is resolved to 0.25 % (one step) and the integration error of
/// velocity Verlet with a velocity-dependent force is of order (ω dt)² ~ 1e-4.
#[test]
fn linear_spring_dashpot_restitution_and_duration_are_the_closed_form() {
    for e in [0.15, 0.3, 0.55] {
        let (rebound, duration, t_c) = linear_pair(e, 400.0);
        assert!(rel(rebound, e) < 0.02, "e = {e}: measured {rebound}");
        assert!(rel(duration, t_c) < 0.03, "e = {e}: duration {duration} s vs {t_c} s");
    }
}

/// Rolling resistance on an incline (the flume's μ_r = 0.45 against a grain–base friction of
/// 0.48): a ball rolling down a 15° slope with the rolling torque limited to μ_r·R·F_n
/// decelerates, as tan 15° < μ_r, at a = (5/7)·g·(sin θ − μ_r cos θ) (rolling without slip:
/// the friction it needs, (2/7)(tan θ − μ_r) + μ_r = 0.40 of the normal force, is below
/// 0.48), so it stops after v₀²/(2|a|) and stays. Bound 3 % on the distance (the
/// elastic–plastic rolling spring takes a few steps to reach its limit).
#[test]
fn rolling_resistance_stops_a_ball_on_an_incline_at_the_closed_form_distance() {
    let (theta, mu_r, v0, r) = (15f64.to_radians(), 0.45f64, 0.5f64, 0.01f64);
    let mut st = storage(1, 0, 1, 1, 4);
    let mut w = World::new(st.buffers(), Params::new(2e-6)).unwrap();
    let mat = w.add_material(steel(0.48, 0.3).with_rolling(mu_r as Real)).unwrap();
    let n = Vec3::new(-(theta.sin() as Real), 0.0, theta.cos() as Real);
    w.add_wall(Wall::plane(Vec3::ZERO, n).with_material(mat)).unwrap();
    let down = Vec3::new(theta.cos() as Real, 0.0, theta.sin() as Real) * -1.0;
    let mut ball = Node::sphere(Vec3::ZERO, r as Real, 7850.0);
    let e_star = E_STEEL / (2.0 * (1.0 - NU * NU));
    let fn_static = ball.mass as f64 * 9.81 * theta.cos();
    let delta = (fn_static / (4.0 / 3.0 * e_star * r.sqrt())).powf(2.0 / 3.0);
    ball.pos = n * ((r - delta) as Real);
    ball.vel = down * (v0 as Real);
    // Rolling without slip down the slope: ω = v/r about n × down.
    ball.angvel = n.cross(down) * ((v0 / r) as Real);
    let start = ball.pos;
    w.add_node(ball).unwrap();
    let a = 5.0 / 7.0 * 9.81 * (theta.sin() - mu_r * theta.cos());
    let want = v0 * v0 / (2.0 * a.abs());
    let t_stop = v0 / a.abs();
    w.run((1.5 * t_stop / 2e-6) as u32).unwrap();
    let travelled = (w.node(0).pos - start).dot(down) as f64;
    let speed = w.node(0).vel.length() as f64;
    assert!(rel(travelled, want) < 0.03, "stopped after {travelled} m, closed form {want} m");
    assert!(speed < 1e-3, "still moving at {speed} m/s after 1.5× the stopping time");
}

/// The broad phase keeps a pair of wire segments only if they come within their margins,
/// not because their boxes overlap: a long segment across the axes has a box far larger
/// than its capsule. A diagonal segment from (0, 0, 0) to (1, 1, 0) and a 5 cm
/// segment parallel to it, inside its box but 0.141 m from its line, make no candidate pair;
/// moved next to the line (a 1 mm gap between the 5 mm capsules, within the two 1 mm margins
/// of the default 2 mm skin) they make one, and they touch when moved onto it. Before the
/// exact test the far pair was a candidate that the narrow phase rejected every step.
#[test]
fn far_segments_in_overlapping_boxes_are_not_candidates() {
    use rc::BondSpec;
    let candidates = |short_at: [f64; 2]| -> (usize, bool) {
        let mut st = storage(4, 2, 0, 2, 8);
        let mut w = World::new(st.buffers(), params_no_gravity(1e-6)).unwrap();
        w.add_material(steel(0.0, 0.5)).unwrap();
        // Free nodes (a pair of four immovable nodes is never a candidate); nothing moves them.
        let node = |x: f64, y: f64| Node::new(Vec3::new(x as Real, y as Real, 0.0), 0.005, 0.01, 1e-6);
        for (x, y) in [(0.0, 0.0), (1.0, 1.0)] {
            w.add_node(node(x, y)).unwrap();
        }
        // The short segment: parallel to the diagonal, 0.05 m long, centred at `short_at`.
        let [cx, cy] = short_at;
        let h = 0.025 / 2f64.sqrt();
        w.add_node(node(cx - h, cy - h)).unwrap();
        w.add_node(node(cx + h, cy + h)).unwrap();
        let bar = || BondSpec::Beam(rc::BeamParams::elastic(2.0e11, 0.3, 0.005));
        w.add_bond(0, 1, bar(), 0.005, 0).unwrap();
        w.add_bond(2, 3, bar(), 0.005, 0).unwrap();
        w.step().unwrap();
        (w.pairs().len(), w.pairs().iter().any(|p| p.touching))
    };
    // Far: the short segment parallel to the diagonal, 0.2/√2 = 0.141 m off it (its box is
    // inside the diagonal's).
    assert_eq!(candidates([0.9, 0.7]), (0, false), "a far segment inside the box");
    // Near: 11 mm between the lines, 1 mm between the capsules (r = 5 mm each).
    let off = 0.011 / 2f64.sqrt();
    assert_eq!(candidates([0.5 + off, 0.5 - off]), (1, false), "a segment within the margins");
    // Touching: 9 mm between the lines.
    let off = 0.009 / 2f64.sqrt();
    assert_eq!(candidates([0.5 + off, 0.5 - off]), (1, true), "a touching segment");
}

/// Capsules of one non-zero contact group never touch each other (`Bond::group`: the
/// strands of one coarse ring, whose contact is the ring law's own geometry); capsules of
/// two groups, or of none, do. Two 5 mm capsules crossing at right angles, 6 mm between
/// their lines (overlapping by 4 mm), with each pair of groups.
#[test]
fn capsules_of_one_contact_group_never_touch() {
    use rc::BondSpec;
    let touching = |groups: [u32; 2]| -> (usize, bool) {
        let mut st = storage(4, 2, 0, 2, 8);
        let mut w = World::new(st.buffers(), params_no_gravity(1e-6)).unwrap();
        w.add_material(steel(0.0, 0.5)).unwrap();
        let node = |x: f64, y: f64, z: f64| {
            Node::new(Vec3::new(x as Real, y as Real, z as Real), 0.005, 0.01, 1e-6)
        };
        // One capsule along x, the other along y 6 mm above it.
        let ends = [(-0.1, 0.0, 0.0), (0.1, 0.0, 0.0), (0.0, -0.1, 0.006), (0.0, 0.1, 0.006)];
        for (x, y, z) in ends {
            w.add_node(node(x, y, z)).unwrap();
        }
        let bar = || BondSpec::Beam(rc::BeamParams::elastic(2.0e11, 0.3, 0.005));
        w.add_bond(0, 1, bar(), 0.005, 0).unwrap();
        w.add_bond(2, 3, bar(), 0.005, 0).unwrap();
        for (b, g) in w.bonds_mut().iter_mut().zip(groups) {
            b.group = g;
        }
        w.step().unwrap();
        (w.pairs().len(), w.pairs().iter().any(|p| p.touching))
    };
    assert_eq!(touching([0, 0]), (1, true), "no groups");
    assert_eq!(touching([1, 2]), (1, true), "two groups");
    assert_eq!(touching([1, 0]), (1, true), "a group and none");
    assert_eq!(touching([3, 3]), (0, false), "one group");
}
