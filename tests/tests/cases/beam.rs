// Closed-form verification of the beam bond. Included once per precision.

use rc::{BeamParams, BondSpec, Motion};

const E: f64 = 2.0e11;
const NU: f64 = 0.3;
const R_B: f64 = 0.002;

/// A straight chain along +x of `n` bonds of length `l`, node 0 fixed; returns the tip index.
fn chain(world: &mut World<'_>, n: usize, l: f64, mass: f64, inertia: f64, beam: BeamParams) -> u32 {
    world.add_material(steel(0.3, 0.5)).unwrap();
    for k in 0..=n {
        let mut node = Node::new(Vec3::new((k as f64 * l) as Real, 0.0, 0.0), 0.001, mass as Real, inertia as Real);
        if k == 0 {
            node = node.with_motion(Motion::Fixed);
        }
        world.add_node(node).unwrap();
    }
    for k in 0..n as u32 {
        world.add_bond(k, k + 1, BondSpec::Beam(beam), 0.0, 0).unwrap();
    }
    n as u32
}

/// Dynamic relaxation: mass-proportional damping `c` near critical for the first mode, run
/// until the tip displacement from its start changes by less than 1e-9 (f32: 1e-6) of itself
/// over 500 steps, three checks in a row (so a turning point of an oscillation does not pass).
fn relax(world: &mut World<'_>, tip: u32) -> Vec3 {
    let start = world.nodes()[tip as usize].pos;
    let mut last = Vec3::ZERO;
    let mut calm = 0;
    for _ in 0..4000 {
        world.run(500).unwrap();
        let now = world.nodes()[tip as usize].pos - start;
        let moved = (now - last).length() as f64;
        last = now;
        calm = if moved < tol(1e-9, 1e-6) * (now.length() as f64).max(1e-15) { calm + 1 } else { 0 };
        if calm == 3 {
            break;
        }
    }
    start + last
}

fn setup_dt(world: &mut World<'_>, damping: f64) {
    let crit = world.critical_dt();
    let mut p = params_no_gravity((0.5 * crit) as f64);
    p.global_damping = damping as Real;
    world.set_params(p);
}

/// Cantilever of 10 bonds under a tip load. The Timoshenko element's stiffness is exact for
/// a tip-loaded cantilever in linear theory, so nodal deflection and section rotation are
/// exact; the remaining errors are geometric non-linearity (deflection 1e-3 of the length:
/// relative effect ~1e-6) and the relaxation residual (1e-9). 1 % (the bound) is
/// therefore a loose bound in f64 and also holds in f32 (rounding of 2 mm bond lengths to
/// ~1e-10 m against ~2e-6 m of stretch). The beam is stubby (L = 10 r_b), so the shear term
/// is 2.2 % of the deflection: a pure Euler–Bernoulli answer would fail the 1 % bound.
#[test]
fn cantilever_tip_deflection_and_rotation() {
    let n = 10;
    let total: f64 = 0.02;
    let l = total / n as f64;
    let beam = BeamParams::elastic(E as Real, NU as Real, R_B as Real);
    let (a, i) = (beam.area() as f64, beam.inertia() as f64);
    let g = beam.shear_modulus as f64;
    let kappa = beam.shear_coefficient as f64;
    let compliance = total.powi(3) / (3.0 * E * i) + total / (kappa * g * a);
    let p = 1e-3 * total / compliance;
    let mut st = VecStorage::new(n + 1, n, 0, 0, 0);
    let mut w = World::new(st.buffers(), params_no_gravity(1e-9)).unwrap();
    let tip = chain(&mut w, n, l, 1e-3, 1e-8, beam);
    w.nodes_mut()[tip as usize].applied_force = Vec3::new(0.0, -(p as Real), 0.0);
    // First bending mode ω ≈ √(k_tip / (0.25 M)); damping c = 2ω is critical for it.
    let omega = (1.0 / compliance / (0.25 * 1e-3 * n as f64)).sqrt();
    setup_dt(&mut w, 2.0 * omega);
    let end = relax(&mut w, tip);
    let deflection = -(end.y as f64);
    let want = p * compliance;
    assert!(rel(deflection, want) < 0.01, "deflection {deflection:e} vs {want:e}");
    // Shear really matters here (it would fail without it).
    assert!(rel(deflection, p * total.powi(3) / (3.0 * E * i)) > 0.015);
    let rot = rotvec(w.nodes()[tip as usize].rot);
    let want_rot = p * total * total / (2.0 * E * i);
    assert!(rel(-rot[2], want_rot) < 0.01, "rotation {} vs {want_rot:e}", -rot[2]);
}

/// Axial bar: the bond's axial law is F = EA/L·(|d| − L0) with no approximation, so the
/// bar's stiffness is exact up to relaxation residual and rounding; 0.5 % is the bound.
#[test]
fn axial_bar_stiffness() {
    let n = 10;
    let total: f64 = 0.5;
    let beam = BeamParams::elastic(E as Real, NU as Real, R_B as Real);
    let k = E * beam.area() as f64 / total;
    let p = 1e-4 * total * k;
    let mut st = VecStorage::new(n + 1, n, 0, 0, 0);
    let mut w = World::new(st.buffers(), params_no_gravity(1e-9)).unwrap();
    let tip = chain(&mut w, n, total / n as f64, 0.01, 1e-6, beam);
    w.nodes_mut()[tip as usize].applied_force = Vec3::new(p as Real, 0.0, 0.0);
    let omega = (k / (0.4 * 0.01 * n as f64)).sqrt();
    setup_dt(&mut w, 2.0 * omega);
    let end = relax(&mut w, tip);
    let stretch = (end.x - w.nodes()[0].pos.x) as f64 - total;
    assert!(rel(p / stretch, k) < 0.005, "axial stiffness {} vs {k}", p / stretch);
}

/// Torsion bar: twist T = GJ/L·Δθ_x with Δθ from the exact quaternion logarithm; 0.5 %.
#[test]
fn torsion_bar_stiffness() {
    let n = 10;
    let total: f64 = 0.5;
    let beam = BeamParams::elastic(E as Real, NU as Real, R_B as Real);
    let k = beam.shear_modulus as f64 * 2.0 * beam.inertia() as f64 / total;
    let torque = 1e-3 * k;
    let mut st = VecStorage::new(n + 1, n, 0, 0, 0);
    let mut w = World::new(st.buffers(), params_no_gravity(1e-9)).unwrap();
    let tip = chain(&mut w, n, total / n as f64, 0.01, 1e-6, beam);
    w.nodes_mut()[tip as usize].applied_torque = Vec3::new(torque as Real, 0.0, 0.0);
    let omega = (k / (0.4 * 1e-6 * n as f64)).sqrt();
    setup_dt(&mut w, 2.0 * omega);
    let mut last = 0.0;
    for _ in 0..4000 {
        w.run(500).unwrap();
        let now = rotvec(w.nodes()[tip as usize].rot)[0];
        if (now - last).abs() < tol(1e-10, 1e-6) * now.abs() {
            break;
        }
        last = now;
    }
    let twist = rotvec(w.nodes()[tip as usize].rot)[0];
    assert!(rel(torque / twist, k) < 0.005, "torsional stiffness {} vs {k}", torque / twist);
}

/// A chain turned rigidly by 90° (about a skew axis, with a translation) over 1000 steps must
/// carry no load: the co-rotated frame removes rigid motion exactly. Bound: 1e-6 of the force
/// of 1 mm of stretch and of the moment of 1 mrad of bending (the bound) in f64. In
/// f32 the positions themselves carry ~1.2e-7 relative rounding: at |x| ≈ 0.3 m that is
/// 4e-8 m, i.e. a chord-angle error of ~7e-7 rad on 5 cm bonds, 7e-4 of 1 mrad: the f32
/// bound is 5e-3.
#[test]
fn rigid_rotation_carries_no_load() {
    let n = 5;
    let l: f64 = 0.05;
    let beam = BeamParams::elastic(1.6e11, NU as Real, R_B as Real);
    let mut st = VecStorage::new(n + 1, n, 0, 0, 0);
    let mut w = World::new(st.buffers(), params_no_gravity(1e-5)).unwrap();
    chain(&mut w, n, l, 0.01, 1e-5, beam);
    for node in w.nodes_mut() {
        node.motion = Motion::Fixed;
    }
    let start: Vec<Vec3> = w.nodes().iter().map(|n| n.pos).collect();
    let axis = Vec3::new(0.3, -0.5, 0.8).normalize();
    let (k_axial, k_bend) = match w.bonds()[0].law {
        rc::BondLaw::Beam(b) => (b.k_axial as f64, b.k_direct as f64),
        _ => unreachable!(),
    };
    let f_ref = k_axial * 1e-3;
    let m_ref = k_bend * 1e-3;
    let bound = tol(1e-6, 5e-3);
    for step in 1..=1000 {
        let angle = core::f64::consts::FRAC_PI_2 * step as f64 / 1000.0;
        let q = Quat::from_axis_angle(axis, angle as Real);
        let shift = Vec3::new(0.1, 0.2, -0.3) * (step as Real / 1000.0);
        for (node, p0) in w.nodes_mut().iter_mut().zip(&start) {
            node.pos = q * *p0 + shift;
            node.rot = q;
        }
        w.step().unwrap();
        for b in w.bonds() {
            let l = &b.loads;
            let f = l.force_a.length().max(l.force_b.length()) as f64;
            let m = l.torque_a.length().max(l.torque_b.length()) as f64;
            assert!(f < bound * f_ref, "step {step}: force {f:e} vs {:e}", bound * f_ref);
            assert!(m < bound * m_ref, "step {step}: moment {m:e} vs {:e}", bound * m_ref);
        }
    }
}

/// Every bond's end loads balance: ΣF = 0 and ΣM = 0 about node a, for arbitrary large
/// deformations (the check that catches the wrong eighth row of the original EBPM matrix).
/// Tolerance: rounding of the sums relative to the load scale.
#[test]
fn beam_end_loads_balance() {
    let beam = BeamParams::elastic(1.6e11, NU as Real, R_B as Real);
    let mut st = VecStorage::new(2, 1, 0, 0, 0);
    let mut w = World::new(st.buffers(), params_no_gravity(1e-6)).unwrap();
    chain(&mut w, 1, 0.04, 0.01, 1e-5, beam);
    let mut seed: u64 = 12345;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) as Real
    };
    for _ in 0..200 {
        let (pa, pb) = (Vec3::new(rnd(), rnd(), rnd()) * 0.002, Vec3::new(0.04, 0.0, 0.0) + Vec3::new(rnd(), rnd(), rnd()) * 0.004);
        let (qa, qb) = (Quat::from_scaled_axis(Vec3::new(rnd(), rnd(), rnd()) * 0.6), Quat::from_scaled_axis(Vec3::new(rnd(), rnd(), rnd()) * 0.6));
        let bond = &w.bonds()[0];
        let mut b = *bond;
        let mut na = w.nodes()[0];
        let mut nb = w.nodes()[1];
        na.pos = pa;
        nb.pos = pb;
        na.rot = qa;
        nb.rot = qb;
        b.compute(&na, &nb);
        let l = b.loads;
        let fscale = l.force_a.length().max(1e-30) as f64;
        let sum_f = (l.force_a + l.force_b).length() as f64;
        let sum_m = (l.torque_a + l.torque_b + (pb - pa).cross(l.force_b)).length() as f64;
        let mscale = (l.torque_a.length() + (pb - pa).length() * l.force_b.length()) as f64;
        assert!(sum_f < tol(1e-12, 1e-5) * fscale, "ΣF = {sum_f:e} of {fscale:e}");
        assert!(sum_m < tol(1e-11, 1e-4) * mscale, "ΣM = {sum_m:e} of {mscale:e}");
    }
}
