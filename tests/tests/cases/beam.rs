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
    let start = world.node(tip as usize).pos;
    let mut last = Vec3::ZERO;
    let mut calm = 0;
    for _ in 0..4000 {
        world.run(500).unwrap();
        let now = world.node(tip as usize).pos - start;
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
    let mut st = storage(n + 1, n, 0, 0, 0);
    let mut w = World::new(st.buffers(), params_no_gravity(1e-9)).unwrap();
    let tip = chain(&mut w, n, l, 1e-3, 1e-8, beam);
    w.edit_node(tip as usize, |n| n.applied_force = Vec3::new(0.0, -(p as Real), 0.0)).unwrap();
    // First bending mode ω ≈ √(k_tip / (0.25 M)); damping c = 2ω is critical for it.
    let omega = (1.0 / compliance / (0.25 * 1e-3 * n as f64)).sqrt();
    setup_dt(&mut w, 2.0 * omega);
    let end = relax(&mut w, tip);
    let deflection = -(end.y as f64);
    let want = p * compliance;
    assert!(rel(deflection, want) < 0.01, "deflection {deflection:e} vs {want:e}");
    // Shear really matters here (it would fail without it).
    assert!(rel(deflection, p * total.powi(3) / (3.0 * E * i)) > 0.015);
    let rot = rotvec(w.node(tip as usize).rot);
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
    let mut st = storage(n + 1, n, 0, 0, 0);
    let mut w = World::new(st.buffers(), params_no_gravity(1e-9)).unwrap();
    let tip = chain(&mut w, n, total / n as f64, 0.01, 1e-6, beam);
    w.edit_node(tip as usize, |n| n.applied_force = Vec3::new(p as Real, 0.0, 0.0)).unwrap();
    let omega = (k / (0.4 * 0.01 * n as f64)).sqrt();
    setup_dt(&mut w, 2.0 * omega);
    let end = relax(&mut w, tip);
    let stretch = (end.x - w.node(0).pos.x) as f64 - total;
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
    let mut st = storage(n + 1, n, 0, 0, 0);
    let mut w = World::new(st.buffers(), params_no_gravity(1e-9)).unwrap();
    let tip = chain(&mut w, n, total / n as f64, 0.01, 1e-6, beam);
    w.edit_node(tip as usize, |n| n.applied_torque = Vec3::new(torque as Real, 0.0, 0.0)).unwrap();
    let omega = (k / (0.4 * 1e-6 * n as f64)).sqrt();
    setup_dt(&mut w, 2.0 * omega);
    let mut last = 0.0;
    for _ in 0..4000 {
        w.run(500).unwrap();
        let now = rotvec(w.node(tip as usize).rot)[0];
        if (now - last).abs() < tol(1e-10, 1e-6) * now.abs() {
            break;
        }
        last = now;
    }
    let twist = rotvec(w.node(tip as usize).rot)[0];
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
    let mut st = storage(n + 1, n, 0, 0, 0);
    let mut w = World::new(st.buffers(), params_no_gravity(1e-5)).unwrap();
    chain(&mut w, n, l, 0.01, 1e-5, beam);
    for i in 0..w.node_count() {
        w.edit_node(i, |n| n.motion = Motion::Fixed).unwrap();
    }
    let start: Vec<Vec3> = w.nodes().map(|n| n.pos).collect();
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
        for (i, p0) in start.iter().enumerate() {
            w.edit_node(i, |n| {
                n.pos = q * *p0 + shift;
                n.rot = q;
            })
            .unwrap();
        }
        w.step().unwrap();
        for i in 0..w.bonds().len() {
            let l = w.bond_loads(i);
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
    let mut st = storage(2, 1, 0, 0, 0);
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
        let mut na = w.node(0);
        let mut nb = w.node(1);
        na.pos = pa;
        nb.pos = pb;
        na.rot = qa;
        nb.rot = qb;
        let l = b.compute(&na, &nb);
        let fscale = l.force_a.length().max(1e-30) as f64;
        let sum_f = (l.force_a + l.force_b).length() as f64;
        let sum_m = (l.torque_a + l.torque_b + (pb - pa).cross(l.force_b)).length() as f64;
        let mscale = (l.torque_a.length() + (pb - pa).length() * l.force_b.length()) as f64;
        assert!(sum_f < tol(1e-12, 1e-5) * fscale, "ΣF = {sum_f:e} of {fscale:e}");
        assert!(sum_m < tol(1e-11, 1e-4) * mscale, "ΣM = {sum_m:e} of {mscale:e}");
    }
}

/// The plastic hinge against its closed form, at the bond level. One bond of length L along x,
/// end a held, end b turned about z by φ with the chord fixed: the co-rotated frame stays on
/// the chord, so the trial end rotations are θ_a = 0 and θ_b = 2·sin(φ/2) (the bond's rotation
/// measure, the doubled vector part of end b's rotation; φ to third order), the trial energy
/// gradients are k_d·θ_b at b and k_o·θ_b at a, with k_d and k_o the direct and carry-over
/// bending stiffness of SPEC §3. With M_p = 0.6·k_d·θ(φ₁):
/// * loading to φ₁ yields end b only (k_o/k_d < 1/2, so end a stays below M_p): its plastic
///   rotation is θ(φ₁) − M_p/k_d, and the flow dissipates M_p·(θ(φ₁) − M_p/k_d);
/// * turning back to φ = 0 is elastic (|k_d·(0 − set)| = 0.4·k_d·θ(φ₁) < M_p) and leaves that set;
/// * turning on to −0.7·φ₁ yields end b the other way (trial −1.1·k_d·θ(φ₁); end a's trial
///   k_o·1.1·θ(φ₁) stays below M_p), to a plastic rotation θ(−0.7·φ₁) + M_p/k_d.
///
/// Tolerances: the plastic rotations and the dissipated work are the same arithmetic as the
/// closed form up to rounding (1e-12 relative; f32 1e-5); the reported end moment is the
/// physical moment, the gradient times the scalar part cos(φ/2) of the end's rotation (the
/// moment map of the measure), which differs from the gradient by φ²/8 ≤ 5e-5 here, hence 1e-4.
#[test]
fn plastic_hinge_return_mapping_closed_form() {
    let (l, phi1) = (0.04f64, 0.02f64);
    let measure = |phi: f64| 2.0 * (0.5 * phi).sin();
    let theta1 = measure(phi1);
    let elastic = BeamParams::elastic(1.6e11, NU as Real, R_B as Real);
    // Closed-form stiffness (Timoshenko, SPEC §3), computed here independently of the core.
    let (e, g) = (1.6e11f64, 1.6e11 / (2.0 * (1.0 + NU)));
    let (a, i) = (std::f64::consts::PI * R_B * R_B, std::f64::consts::PI * R_B.powi(4) / 4.0);
    let kappa = 6.0 * (1.0 + NU) / (7.0 + 6.0 * NU);
    let phi = 12.0 * e * i / (kappa * g * a * l * l);
    let kd = (4.0 + phi) * e * i / (l * (1.0 + phi));
    let ko = (2.0 - phi) * e * i / (l * (1.0 + phi));
    let mp = 0.6 * kd * theta1;
    let mut beam = elastic;
    beam.plastic_moment = mp as Real;

    let mut st = storage(2, 1, 0, 0, 0);
    let mut w = World::new(st.buffers(), params_no_gravity(1e-6)).unwrap();
    chain(&mut w, 1, l, 0.01, 1e-5, beam);
    let mut bond = w.bonds()[0];
    let (na, mut nb) = (w.node(0), w.node(1));
    let hinge_b = |b: &rc::Bond| match b.law {
        rc::bond::BondLaw::Beam(bb) => (bb.plastic_a.z as f64, bb.plastic_b.z as f64),
        _ => unreachable!(),
    };
    let t = tol(1e-12, 1e-5);

    // Load to φ₁: end b yields.
    nb.rot = Quat::from_rotation_z(phi1 as Real);
    let loads = bond.compute(&na, &nb);
    let (pa, pb) = hinge_b(&bond);
    let set = theta1 - mp / kd;
    assert!(pa == 0.0, "end a must not yield (k_o θ₁ = {:e} < M_p = {mp:e}): {pa:e}", ko * theta1);
    assert!(rel(pb, set) < t, "plastic rotation {pb:e}, closed form {set:e}");
    let dissipated = mp * set;
    let work = loads.plastic_work as f64;
    assert!(rel(work, dissipated) < tol(1e-10, 1e-4), "plastic work {work:e}, closed form {dissipated:e}");
    let mb = loads.bending_b as f64;
    assert!(rel(mb, mp) < 1e-4, "moment at the hinge {mb:e}, M_p {mp:e}");
    let ma = loads.bending_a as f64;
    assert!(rel(ma, ko * (mp / kd)) < 1e-4, "carry-over moment {ma:e}, closed form {:e}", ko * mp / kd);

    // Back to φ = 0: elastic unloading, the set stays, a residual moment k_d·set remains.
    nb.rot = Quat::IDENTITY;
    let loads = bond.compute(&na, &nb);
    assert!(loads.plastic_work == 0.0, "unloading flowed: {:e}", loads.plastic_work);
    assert!(rel(hinge_b(&bond).1, set) < t, "set changed on unloading: {:e}", hinge_b(&bond).1);
    let residual = loads.bending_b as f64;
    assert!(rel(residual, kd * set) < 1e-4, "residual moment {residual:e}, closed form {:e}", kd * set);

    // On to −0.7·φ₁: reverse yield.
    nb.rot = Quat::from_rotation_z((-0.7 * phi1) as Real);
    let loads = bond.compute(&na, &nb);
    assert!(hinge_b(&bond).0 == 0.0, "end a yielded in reverse: {:e}", hinge_b(&bond).0);
    let back = measure(-0.7 * phi1) + mp / kd;
    assert!(rel(hinge_b(&bond).1, back) < t, "reverse plastic rotation {:e}, closed form {back:e}", hinge_b(&bond).1);
    assert!(rel(loads.bending_b as f64, mp) < 1e-4, "reverse moment {:e}", loads.bending_b);

    // Without a plastic moment the same bond stays elastic: M_b = k_d·θ(φ₁).
    let mut st2 = storage(2, 1, 0, 0, 0);
    let mut w2 = World::new(st2.buffers(), params_no_gravity(1e-6)).unwrap();
    chain(&mut w2, 1, l, 0.01, 1e-5, elastic);
    let mut bond2 = w2.bonds()[0];
    nb.rot = Quat::from_rotation_z(phi1 as Real);
    let loads = bond2.compute(&na, &nb);
    assert!(rel(loads.bending_b as f64, kd * theta1) < 1e-4, "elastic moment {:e}", loads.bending_b);
    assert!(loads.plastic_work == 0.0);
}

/// A two-bond cantilever with hinges, tip struck sideways at 2 m/s, no damping: the hinges
/// yield (the tip's kinetic energy, 20 mJ, is several times the elastic energy the beam can
/// hold at M_p = 1 N·m), leave a permanent set, and the energy balance closes: the plastic
/// work `M_p·|Δθ_p|` is what velocity Verlet's trapezoid of the end moments takes out of the
/// motion while an end flows. Only a step in which an end starts to yield (its moment crosses
/// M_p inside the step) books up to ½(M_p − M_n)·Δθ_p too much, a first-order error in dt;
/// so the test runs the same motion (4 ms) at two time steps and asserts that the error is
/// below 2e-4 of the kinetic energy and halves with dt (ratio < 0.7). f32: rounding of the
/// rotations (1e-7 of ~1e-2 rad increments) dominates, bound 5e-3 as for the pendulum.
#[test]
fn plastic_hinge_dissipates_and_the_energy_balance_closes() {
    let run = |fraction: f64| -> (f64, f64, f64, f64) {
        let mut beam = BeamParams::elastic(1.6e11, NU as Real, R_B as Real);
        beam.plastic_moment = 1.0;
        let (l, m): (f64, f64) = (0.04, 0.01);
        let mut st = storage(3, 2, 0, 0, 0);
        let mut w = World::new(st.buffers(), params_no_gravity(1e-6)).unwrap();
        let tip = chain(&mut w, 2, l, m, m * l * l / 12.0, beam);
        w.edit_node(tip as usize, |n| n.vel = Vec3::new(0.0, 2.0, 0.0)).unwrap();
        let dt = fraction * w.critical_dt() as f64;
        w.set_params(params_no_gravity(dt));
        w.prepare().unwrap();
        let e0 = w.energy().balance() as f64;
        let ke0 = w.energy().kinetic as f64;
        let mut worst: f64 = 0.0;
        let steps = (4e-3 / dt).round() as u32;
        for _ in 0..steps {
            w.step().unwrap();
            worst = worst.max((w.energy().balance() as f64 - e0).abs());
        }
        let set = match w.bonds()[0].law {
            rc::bond::BondLaw::Beam(bb) => bb.plastic_a.length() as f64,
            _ => unreachable!(),
        };
        (worst, ke0, w.energy().dissipated_plastic as f64, set)
    };
    let (err1, ke0, plastic, set) = run(0.25);
    assert!(plastic > 0.1 * ke0, "hinges did not yield: plastic work {plastic:e} of {ke0:e}");
    assert!(set > 1e-3, "no permanent set at the root: {set:e} rad");
    if IS_F32 {
        assert!(err1 < 5e-3 * ke0, "energy balance off by {err1:e} of {ke0:e}");
    } else {
        let (err2, _, _, _) = run(0.125);
        assert!(err1 < 2e-4 * ke0, "energy balance off by {err1:e} of {ke0:e}");
        assert!(err2 < 0.7 * err1, "balance error does not fall with dt: {err1:e} at dt, {err2:e} at dt/2");
    }
}
