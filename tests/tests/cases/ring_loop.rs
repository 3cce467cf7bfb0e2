// Ring loops (`ring_loop`) against closed forms: the two-strand oscillator, the frictionless
// pulley on a clothesline, energy and momentum of a free nonlinear loop, a break, bad input.
// Compiled once per precision (`rc`, `IS_F32`); `include!`d, so lines are wrapped by hand.

use rc::ring_loop::{LoopLaw, RingLoopStorage};
use rc::{Motion, Store};

/// A world on `st` (nodes only: no bonds, shapes or pairs) with the loops of `ls` attached
/// and one material (the nodes' contact radius is 0: nothing touches).
fn loop_world<'a>(
    st: &'a mut rc::VecStorage,
    ls: &'a mut RingLoopStorage,
    params: Params,
) -> World<'a> {
    let mut w = World::new(st.buffers(), params).unwrap();
    w.attach_ring_loops(ls.buffers()).unwrap();
    w.add_material(steel(0.0, 0.5)).unwrap();
    w
}

fn v3(x: f64, y: f64, z: f64) -> Vec3 {
    Vec3::new(x as Real, y as Real, z as Real)
}

/// A linear law of stiffness `k` (N/m) up to an extension of 1 m.
fn linear(k: f64) -> LoopLaw {
    LoopLaw::new(&[(1.0, k as Real)], false).unwrap()
}

/// A node held by a loop round a fixed node, pulled away by a constant force: the loop's
/// two strands both stretch by the node's motion, so `L = 2d`, the force on the node is
/// `2T = 4k·δd` and it oscillates at `ω = √(4k/m)` about `2T = F`. The period is measured
/// from up-crossings over five periods; velocity Verlet's period error is `(ω·dt)²/24`, under
/// 1e-6 at `dt = T/1400`, so 1e-4 is what crossing interpolation leaves. The critical step
/// must be a true bound (below `2/ω`) and not a wasteful one (above a tenth of it).
#[test]
fn a_loop_round_a_fixed_node_oscillates_on_both_strands() {
    let (k, mass, pull, rest) = (1000.0, 2.0, 200.0, 1.0);
    let omega = (4.0 * k / mass as f64).sqrt();
    let period = 2.0 * std::f64::consts::PI / omega;
    let d_eq = 0.5 * (rest + 0.5 * pull / k);
    let mut st = storage(2, 0, 0, 0, 0);
    let mut ls = RingLoopStorage::new(1);
    let mut w = loop_world(&mut st, &mut ls, params_no_gravity(period / 1400.0));
    w.add_node(Node::new(v3(0.0, 0.0, 0.0), 0.0, 1.0, 1.0).with_motion(Motion::Fixed))
        .unwrap();
    w.add_node(Node::new(v3(d_eq + 0.02, 0.0, 0.0), 0.0, mass as Real, 1.0)).unwrap();
    w.set_applied_force(1, v3(pull, 0.0, 0.0)).unwrap();
    w.add_ring_loop(&[0, 1], rest as Real, linear(k)).unwrap();
    let bound = w.critical_dt() as f64;
    assert!(bound < 2.0 / omega && bound > 0.2 / omega, "critical dt {bound}");
    let mut ups = Vec::new();
    let mut last = 0.02;
    for _ in 0..(6.0 * 1400.0) as usize {
        w.step().unwrap();
        let x = w.position(1).x as f64 - d_eq;
        if last < 0.0 && x >= 0.0 {
            ups.push(w.time() as f64 - w.params().dt as f64 * x / (x - last));
        }
        last = x;
    }
    assert!(ups.len() >= 6, "{} up-crossings", ups.len());
    let measured = (ups[5] - ups[0]) / 5.0;
    assert!(rel(measured, period) < 1e-4, "period {measured} s, closed form {period} s");
    let t = w.ring_loops()[0].tension() as f64;
    assert!(t > 0.5 * pull - 2.0 * k * 0.02 && t < 0.5 * pull + 2.0 * k * 0.02 + 1.0);
}

/// The frictionless pulley on a clothesline: a free node P of weight W on a loop through two
/// fixed anchors A and B (B higher by h, a span w away). One tension on both strands means
/// equal angles α to the horizontal, `cos α = w/S` (S the strands' length, `L − |AB|`),
/// `2T·sin α = W`, and `T = k·(L − rest)`: solved by fixed point. P settles (global damping)
/// where the closed form puts it; the damping force vanishes at rest, so the equilibrium is
/// exact and the tolerance is the settling's residue and rounding.
#[test]
fn a_pulley_on_a_loop_settles_where_its_strands_make_equal_angles() {
    let (k, mass, g, span, h, rest_strands) = (1.0e4, 1.0, 9.81, 1.0, 0.3, 1.5);
    let ab = (span * span + h * h as f64).sqrt();
    let weight = mass * g;
    let (mut s, mut t, mut alpha) = (rest_strands, 0.0, 0.0);
    for _ in 0..100 {
        alpha = (span / s as f64).acos();
        t = weight / (2.0 * alpha.sin());
        s = rest_strands + t / k;
    }
    let l_a = 0.5 * (s - h / alpha.sin());
    let (x_p, z_p) = (l_a * alpha.cos(), -l_a * alpha.sin());
    let mut p = Params::new(2e-4);
    p.gravity = v3(0.0, 0.0, -g);
    p.global_damping = 6.0;
    let mut st = storage(3, 0, 0, 0, 0);
    let mut ls = RingLoopStorage::new(1);
    let mut w = loop_world(&mut st, &mut ls, p);
    let fixed = |x: f64, z: f64| Node::new(v3(x, 0.0, z), 0.0, 1.0, 1.0).with_motion(Motion::Fixed);
    w.add_node(fixed(0.0, 0.0)).unwrap();
    w.add_node(Node::new(v3(0.3, 0.0, -0.6), 0.0, mass as Real, 1.0)).unwrap();
    w.add_node(fixed(span, h)).unwrap();
    w.add_ring_loop(&[0, 1, 2], (ab + rest_strands) as Real, linear(k)).unwrap();
    let mut p = *w.params();
    p.dt = 0.5 * w.critical_dt();
    w.set_params(p);
    let steps = (12.0 / p.dt as f64) as u32;
    w.run(steps).unwrap();
    let at = w.position(1);
    let tol_x = tol(1e-6, 1e-4);
    assert!((at.x as f64 - x_p).abs() < tol_x, "x {} m, closed form {x_p} m", at.x);
    assert!((at.z as f64 - z_p).abs() < tol_x, "z {} m, closed form {z_p} m", at.z);
    let got = w.ring_loops()[0].tension() as f64;
    assert!(rel(got, t) < tol(1e-5, 1e-3), "tension {got} N, closed form {t} N");
}

/// Four free nodes on a loop with a stiffening-then-softening law, flung apart and spinning,
/// no damping: nothing but the loop acts, so momentum is conserved to rounding (its forces
/// sum to zero) and energy up to velocity Verlet's bounded error, of order `(ω·dt)²/8` of the
/// energy exchanged (5e-4 at `dt` a twentieth of the critical step): 1 % of the largest
/// loop potential, which must pass the law's first knee.
#[test]
fn a_free_loop_conserves_energy_and_momentum() {
    let law = LoopLaw::new(&[(0.05, 100.0), (0.1, 400.0), (0.3, 1000.0)], false).unwrap();
    let mut st = storage(4, 0, 0, 0, 0);
    let mut ls = RingLoopStorage::new(1);
    let mut w = loop_world(&mut st, &mut ls, params_no_gravity(1.0));
    let corners = [(0.25, 0.0), (0.0, 0.25), (-0.25, 0.0), (0.0, -0.25)];
    for (i, &(x, y)) in corners.iter().enumerate() {
        let vel = v3(8.0 * x - 12.0 * y, 8.0 * y + 12.0 * x, 0.4 * i as f64);
        let node = Node::new(v3(x, y, 0.0), 0.0, 0.5 + 0.25 * i as Real, 1.0).with_velocity(vel);
        w.add_node(node).unwrap();
    }
    let side = (2.0 * 0.25f64 * 0.25).sqrt();
    w.add_ring_loop(&[0, 1, 2, 3], (4.0 * side - 0.01) as Real, law).unwrap();
    let mut p = *w.params();
    p.dt = w.critical_dt() / 20.0;
    w.set_params(p);
    w.prepare().unwrap();
    let momentum = |w: &World<'_>| {
        (0..4).fold(Vec3::ZERO, |acc, i| acc + w.node(i).vel * w.node(i).mass)
    };
    let (e0, p0) = (w.energy().balance() as f64, momentum(&w));
    let (mut worst, mut most_strain) = (0.0f64, 0.0f64);
    for _ in 0..4000 {
        w.step().unwrap();
        let e = w.energy();
        most_strain = most_strain.max(e.loop_strain as f64);
        worst = worst.max((e.balance() as f64 - e0).abs());
    }
    let knee = law.at(0.05).1 as f64;
    assert!(most_strain > knee, "the loop stored {most_strain} J: it never passed its knee");
    assert!(worst < 0.01 * most_strain, "balance moved {worst} J of {most_strain} J");
    let dp = (momentum(&w) - p0).length() as f64;
    // f32: 4000 steps of rounding at 6e-8 of momenta of a few kg·m/s.
    assert!(dp < tol(1e-12, 1e-4), "momentum moved {dp} kg·m/s");
}

/// A node thrown out from a fixed node on a plastic two-node loop (`L = 2d`), no damping: it
/// stops where the envelope's integral has taken its kinetic energy K₀ (`∫₀^e_max T = K₀`),
/// comes back along the unloading line with what that line stores, `T(e_max)²/2k_u`, flies
/// through the slack loop and back and forth on that line for good. Closed form for the
/// largest tension and the kinetic energy in the slack; 0.1 % for velocity Verlet's step
/// error and the trapezoidal work at 1400 steps a period of the unloading line (both are
/// second order: about 1e-6 here), and the balance (the plastic work counted) within 0.1 %
/// of K₀.
#[test]
fn a_plastic_loop_keeps_what_its_unloading_line_stores() {
    let law = LoopLaw::new(&[(1.0, 10.0), (2.0, 40.0)], false).unwrap();
    let law = law.plastic(2.0).unwrap();
    let (mass, k0) = (1.0, 20.0);
    // 5 + 10x + 15x² = K₀ past the first knot; the unloading slope 2 × 30 N/m.
    let x = (-10.0 + (100.0f64 + 60.0 * (k0 - 5.0)).sqrt()) / 30.0;
    let (t_max, k_u) = (10.0 + 30.0 * x, 60.0);
    let stored = t_max * t_max / (2.0 * k_u);
    let period = 2.0 * std::f64::consts::PI * (mass / (4.0 * k_u)).sqrt();
    let mut st = storage(2, 0, 0, 0, 0);
    let mut ls = RingLoopStorage::new(1);
    let mut w = loop_world(&mut st, &mut ls, params_no_gravity(period / 1400.0));
    w.add_node(Node::new(v3(0.0, 0.0, 0.0), 0.0, 1.0, 1.0).with_motion(Motion::Fixed))
        .unwrap();
    let v0 = (2.0 * k0 / mass).sqrt();
    w.add_node(Node::new(v3(0.5, 0.0, 0.0), 0.0, mass as Real, 1.0).with_velocity(v3(v0, 0.0, 0.0)))
        .unwrap();
    w.add_ring_loop(&[0, 1], 1.0, law).unwrap();
    w.prepare().unwrap();
    let e0 = w.energy().balance() as f64;
    let (mut most_tension, mut slack_kinetic, mut worst) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..20000 {
        w.step().unwrap();
        let lp = w.ring_loops()[0];
        most_tension = most_tension.max(lp.tension() as f64);
        if lp.length() < 1.0 && most_tension > 0.0 {
            slack_kinetic = w.energy().kinetic as f64;
        }
        worst = worst.max((w.energy().balance() as f64 - e0).abs());
    }
    assert!(rel(most_tension, t_max) < 1e-3, "largest tension {most_tension} N, want {t_max} N");
    assert!(rel(slack_kinetic, stored) < 1e-3, "kinetic {slack_kinetic} J, want {stored} J");
    assert!(worst < 1e-3 * k0, "balance moved {worst} J");
    let plastic = w.energy().dissipated_plastic as f64;
    assert!(rel(plastic, k0 - stored) < 1e-3, "dissipated {plastic} J, want {} J", k0 - stored);
}

/// A breaking loop pulled past its last knot by a force it cannot hold: it breaks once, its
/// tension and forces are zero from then, the potential it held is released as fracture
/// energy (between the law's potential at its last knot and that plus the last tension over
/// one step's stretch), and the balance holds: to rounding and Verlet's error before and
/// after, and at the break to the `T·ΔL` that a force switched off within a step costs the
/// scheme (a half kick at the old force, none at the new).
#[test]
fn a_breaking_loop_breaks_past_its_last_knot_and_releases_what_it_held() {
    let law = LoopLaw::new(&[(0.01, 50.0), (0.02, 100.0)], true).unwrap();
    let mut st = storage(2, 0, 0, 0, 0);
    let mut ls = RingLoopStorage::new(1);
    let mut w = loop_world(&mut st, &mut ls, params_no_gravity(1e-5));
    w.add_node(Node::new(v3(0.0, 0.0, 0.0), 0.0, 1.0, 1.0).with_motion(Motion::Fixed))
        .unwrap();
    w.add_node(Node::new(v3(0.5, 0.0, 0.0), 0.0, 1.0, 1.0)).unwrap();
    w.set_applied_force(1, v3(300.0, 0.0, 0.0)).unwrap();
    w.add_ring_loop(&[0, 1], 1.0, law).unwrap();
    let mut before = w.energy().balance() as f64;
    let mut broke_at = None;
    for step in 0..3000 {
        let stretch_before = w.ring_loops()[0].length() as f64;
        w.step().unwrap();
        let lp = w.ring_loops()[0];
        let e = w.energy();
        let jump = (e.balance() as f64 - before).abs();
        before = e.balance() as f64;
        // The last tension over this step's stretch.
        let over = 100.0 * (lp.length() as f64 - stretch_before).abs();
        if lp.is_broken() && broke_at.is_none() {
            broke_at = Some(step);
            assert!(jump < over + 1e-9, "balance jumped {jump} J at the break, bound {over} J");
            let held = law.at(law.break_extension()).1 as f64;
            let released = e.dissipated_fracture as f64;
            assert!(released >= held && released <= held + over + 1e-9, "released {released} J");
        } else {
            assert!(jump < tol(1e-6, 1e-3), "balance jumped {jump} J at step {step}");
        }
        if lp.is_broken() {
            assert_eq!((lp.tension(), lp.strain_energy()), (0.0, 0.0));
            assert!(lp.forces().iter().all(|f| *f == Vec3::ZERO));
        }
    }
    assert!(broke_at.is_some(), "the loop never broke");
}

/// Bad loops are errors naming the field and the value, and a full buffer is a capacity error.
#[test]
fn bad_ring_loops_are_errors_that_name_the_field() {
    let mut st = storage(3, 0, 0, 0, 0);
    let mut ls = RingLoopStorage::new(1);
    let mut w = loop_world(&mut st, &mut ls, params_no_gravity(1e-4));
    for x in [0.0, 1.0, 2.0] {
        w.add_node(Node::new(v3(x, 0.0, 0.0), 0.0, 1.0, 1.0)).unwrap();
    }
    let name = |e: rc::Error| match e {
        rc::Error::InvalidParameter { name, value, .. } => (name, value as f64),
        rc::Error::InvalidIndex { what, index } => (what, index as f64),
        other => panic!("unexpected {other:?}"),
    };
    let law = linear(10.0);
    assert_eq!(name(w.add_ring_loop(&[0, 1, 0], 1.0, law).unwrap_err()), ("ring_loop.nodes", 0.0));
    assert_eq!(name(w.add_ring_loop(&[0, 7], 1.0, law).unwrap_err()), ("ring loop node", 7.0));
    assert_eq!(name(w.add_ring_loop(&[0], 1.0, law).unwrap_err()), ("ring_loop.nodes", 1.0));
    assert_eq!(name(w.add_ring_loop(&[0, 1], -1.0, law).unwrap_err()), ("ring_loop.rest", -1.0));
    let bad = LoopLaw::new(&[(0.1, 5.0), (0.05, 6.0)], false).unwrap_err();
    assert_eq!(name(bad), ("ring_loop.law", 1.0));
    w.add_ring_loop(&[0, 1, 2], 1.0, law).unwrap();
    assert!(matches!(
        w.add_ring_loop(&[1, 2], 1.0, law),
        Err(rc::Error::CapacityFull { store: Store::Buffer, capacity: 1 })
    ));
    let mut more = RingLoopStorage::new(2);
    assert!(w.attach_ring_loops(more.buffers()).is_err(), "attached after adding a loop");
}
