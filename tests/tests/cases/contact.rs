// Contact laws against closed forms. Included once per precision.

use rc::{Motion, Wall};

const E_STEEL: f64 = 2.0e11;
const NU: f64 = 0.3;

/// Drops a steel ball of radius `r` on a steel plane at `v` (no gravity) with restitution
/// `e`; returns (peak force, contact duration, rebound speed / impact speed).
fn bounce(r: f64, v: f64, e: f64, steps_per_contact: f64) -> (f64, f64, f64) {
    let mut st = VecStorage::new(1, 0, 1, 1, 4);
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
    let mut st = VecStorage::new(1, 0, 1, 1, 4);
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
    let mut st = VecStorage::new(1, 0, 1, 1, 4);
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
