// Energy conservation of the integrator, without damping. Included once per precision.

use rc::{BeamParams, BondSpec, Motion};

/// Free flight of a spinning sphere under gravity: velocity Verlet integrates a constant
/// force exactly, so the energy error is pure rounding. Bound: 1e-6 of the kinetic energy
/// over 1e5 steps in f64 (the bound). In f32 each position increment v·dt ≈ 3e-5 m is
/// rounded to the ulp of |x| ≈ 3 m (2.4e-7 m), a relative error of up to 4e-3 per step that
/// does not average out for a smooth trajectory: the f32 bound is 5e-3.
#[test]
fn free_flight_conserves_energy() {
    let mut st = storage(1, 0, 0, 1, 4);
    let mut w = World::new(st.buffers(), Params::new(1e-5)).unwrap();
    w.add_material(steel(0.3, 0.5)).unwrap();
    let mut ball = Node::sphere(Vec3::new(0.0, 0.0, 1.0), 0.05, 2650.0).with_velocity(Vec3::new(3.0, 1.0, 8.0));
    ball.angvel = Vec3::new(5.0, -2.0, 1.0);
    w.add_node(ball).unwrap();
    w.prepare().unwrap();
    let e0 = w.energy().balance() as f64;
    let scale = w.energy().kinetic as f64;
    let mut worst: f64 = 0.0;
    for _ in 0..100 {
        w.run(1000).unwrap();
        worst = worst.max((w.energy().balance() as f64 - e0).abs());
    }
    assert!(worst < tol(1e-6, 5e-3) * scale, "energy drift {worst:e} of {scale:e}");
}

/// A pendulum of three beam-bonded nodes (pivot pinned: fixed in place, free to turn), released horizontally, no damping.
/// The bonds' fast axial and bending modes are resolved (dt ≈ 1/20 of the fastest period), so
/// velocity Verlet's shadow-energy error is (ω·dt)²-small in them and ~1e-9 in the swing.
/// Bound: 1e-6 of the largest kinetic energy over 1e5 steps (f64); f32 5e-3 (position
/// increments rounded to the ulp of 0.5 m positions, as in free flight).
#[test]
fn bonded_pendulum_conserves_energy() {
    let mut st = storage(3, 2, 0, 0, 0);
    let mut w = World::new(st.buffers(), Params::new(1e-5)).unwrap();
    w.add_material(steel(0.3, 0.5)).unwrap();
    let m: Real = 0.5;
    let l: Real = 0.25;
    for k in 0..3 {
        let mut n = Node::new(Vec3::new(l * k as Real, 0.0, 0.0), 0.01, m, m * l * l / 12.0);
        if k == 0 {
            n = n.with_motion(Motion::Pinned);
        }
        w.add_node(n).unwrap();
    }
    let beam = BeamParams::elastic(2.0e11, 0.3, 0.002);
    w.add_bond(0, 1, BondSpec::Beam(beam), 0.0, 0).unwrap();
    w.add_bond(1, 2, BondSpec::Beam(beam), 0.0, 0).unwrap();
    let crit = w.critical_dt();
    assert!(1e-5 < crit as f64, "dt above critical {crit}");
    w.prepare().unwrap();
    let e0 = w.energy().balance() as f64;
    let (mut worst, mut ke_max): (f64, f64) = (0.0, 0.0);
    for _ in 0..1000 {
        w.run(100).unwrap();
        worst = worst.max((w.energy().balance() as f64 - e0).abs());
        ke_max = ke_max.max(w.energy().kinetic as f64);
    }
    // It really swung: the lowest point was passed (0.1 s would not get there).
    assert!(ke_max > 0.5 * (m as f64) * 9.81 * 0.75, "pendulum did not swing: KE {ke_max}");
    assert!(worst < tol(1e-6, 5e-3) * ke_max, "energy drift {worst:e} of {ke_max:e}");
}
