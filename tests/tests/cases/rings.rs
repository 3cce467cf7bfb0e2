// Interlocked rings that must stay linked, and bond breakage. Included once per precision.

use rc::{BeamParams, BondSpec, Motion};

/// A closed ring of `n` beam-bonded nodes with wire capsules (300 mm, the calibrated bond of
/// SPEC §4, 7 × 3 mm lumped wire mass); `place(φ)` gives each node's position.
fn ring(w: &mut World<'_>, n: usize, place: impl Fn(f64) -> [f64; 3], strength: f64, capsules: bool) -> std::ops::Range<usize> {
    let first = w.node_count();
    let mass = 0.366 / n as f64;
    let seg = 2.0 * 0.15 * (std::f64::consts::PI / n as f64).sin();
    for k in 0..n {
        let p = place(2.0 * std::f64::consts::PI * k as f64 / n as f64);
        let node = Node::new(Vec3::new(p[0] as Real, p[1] as Real, p[2] as Real), 0.004, mass as Real, (mass * seg * seg / 12.0) as Real);
        w.add_node(node).unwrap();
    }
    let mut beam = BeamParams::elastic(1.6e11, 0.3, 0.002);
    beam.tensile_strength = strength as Real;
    beam.shear_strength = strength as Real;
    for k in 0..n {
        w.add_bond((first + k) as u32, (first + (k + 1) % n) as u32, BondSpec::Beam(beam), if capsules { 0.004 } else { 0.0 }, 0).unwrap();
    }
    first..first + n
}

/// Ring A lies in the xy plane, fixed; ring B in the xz plane through A's hole. B's far node is
/// pulled away along +x at 10 m/s, so B hooks on A and is dragged through it: the wire must
/// not pass. The run lasts until the pulled node has travelled 0.35 m: B is a taut double
/// strand from A's wire (x ≈ 0.15 m) after about 0.32 m, then stretches by ~3 %. Checks: B really pulled on A (peak bond tension
/// above 10 kN), and the Gauss linking number of the two rings' polylines stays 1 at every
/// check (±0.01 for rounding of the solid-angle sum).
fn pulled_through(n: usize, capsules: bool) -> f64 {
    let mut st = storage(2 * n, 2 * n, 0, 2 * n, 64 * n);
    let mut w = World::new(st.buffers(), params_no_gravity(1e-6)).unwrap();
    w.add_material(steel(0.3, 0.5)).unwrap();
    let a = ring(&mut w, n, |p| [0.15 * p.cos(), 0.15 * p.sin(), 0.0], f64::INFINITY, capsules);
    let b = ring(&mut w, n, |p| [0.15 + 0.15 * p.cos(), 0.0, 0.15 * p.sin()], f64::INFINITY, capsules);
    for k in a.clone() {
        w.edit_node(k, |n| n.motion = Motion::Fixed).unwrap();
    }
    // The node of B at φ = 0 is at x = 0.3, the far side from A.
    w.edit_node(b.start, |n| n.motion = Motion::Prescribed { velocity: [10.0, 0.0, 0.0], angular_velocity: [0.0; 3] }).unwrap();
    let crit = w.critical_dt() as f64;
    w.set_params(params_no_gravity(0.5 * crit));
    let steps = (0.35 / 10.0 / (0.5 * crit)) as usize;
    let mut peak: f64 = 0.0;
    for s in 0..steps {
        w.step().unwrap();
        for i in n..w.bonds().len() {
            peak = peak.max(w.bond_axial(i) as f64);
        }
        if s % 500 == 0 || s + 1 == steps {
            let lk = linking_number(&positions(&w, a.clone()), &positions(&w, b.clone()));
            if !capsules && (lk.abs() - 1.0).abs() > 0.01 {
                return lk;
            }
            assert!((lk.abs() - 1.0).abs() < 0.01, "N = {n}, step {s}: linking number {lk}");
        }
    }
    assert!(peak > 1e4, "N = {n}: ring B never pulled hard on A (peak tension {peak} N)");
    1.0
}

#[test]
fn ring_of_12_pulled_through_ring_stays_linked() {
    pulled_through(12, true);
}

#[test]
fn ring_of_36_pulled_through_ring_stays_linked() {
    pulled_through(36, true);
}

/// The check has teeth: the linking number tells linked rings from unlinked ones, and with
/// no contact at all ring B is pulled straight out of ring A and the check sees it unlink.
#[test]
fn linking_check_sees_unlinking() {
    let circle = |c: [f64; 3], plane: usize| -> Vec<[f64; 3]> {
        (0..24)
            .map(|k| {
                let p = 2.0 * std::f64::consts::PI * k as f64 / 24.0;
                let (u, v) = (0.15 * p.cos(), 0.15 * p.sin());
                if plane == 0 { [c[0] + u, c[1] + v, c[2]] } else { [c[0] + u, c[1], c[2] + v] }
            })
            .collect()
    };
    let a = circle([0.0; 3], 0);
    assert!((linking_number(&a, &circle([0.15, 0.0, 0.0], 1)).abs() - 1.0).abs() < 1e-9);
    assert!(linking_number(&a, &circle([0.4, 0.0, 0.0], 1)).abs() < 1e-9);
    let lk = pulled_through(12, false);
    assert!(lk.abs() < 0.5, "no contact: expected the rings to unlink, linking number {lk}");
}

/// A 10 mm bar (r_b = 2 mm, E = 160 GPa, σ_T = 1 GPa) from a fixed node to one moving at
/// `velocity` and turning at `spin`; returns its beam parameters.
fn pulled_bar(w: &mut World<'_>, velocity: [f64; 3], spin: [f64; 3]) -> BeamParams {
    w.add_material(steel(0.3, 0.5)).unwrap();
    w.add_node(Node::new(Vec3::ZERO, 0.001, 0.01, 1e-6).with_motion(Motion::Fixed)).unwrap();
    let motion = Motion::Prescribed { velocity: velocity.map(|x| x as Real), angular_velocity: spin.map(|x| x as Real) };
    w.add_node(Node::new(Vec3::new(0.01, 0.0, 0.0), 0.001, 0.01, 1e-6).with_motion(motion)).unwrap();
    let mut beam = BeamParams::elastic(1.6e11, 0.3, 0.002);
    beam.tensile_strength = 1.0e9;
    w.add_bond(0, 1, BondSpec::Beam(beam), 0.0, 0).unwrap();
    beam
}

/// A single bond pulled at constant speed breaks when F/A reaches σ_T. The force at the break
/// step exceeds σ_T·A by at most one step's increment k·v·dt (here 2e-4 of it), so 0.5 % (the
/// issue's bound) is met with margin; it must also not break early.
#[test]
fn bar_breaks_in_tension_at_strength() {
    let mut st = storage(2, 1, 0, 0, 0);
    let mut w = World::new(st.buffers(), params_no_gravity(1e-7)).unwrap();
    let beam = pulled_bar(&mut w, [0.5, 0.0, 0.0], [0.0; 3]);
    let f_break = 1.0e9 * beam.area() as f64;
    let mut last = 0.0;
    for _ in 0..100_000 {
        w.step().unwrap();
        let l = w.bond_loads(0);
        if w.bonds()[0].broken {
            let at = l.axial as f64;
            assert!(rel(at, f_break) < 0.005, "broke at {at} N, σ_T·A = {f_break} N");
            assert!(last < f_break, "carried {last} N > σ_T·A before breaking");
            assert_eq!(w.bonds_broken(), 1);
            return;
        }
        last = l.axial as f64;
    }
    panic!("the bar never broke (last force {last} N, σ_T·A = {f_break} N)");
}

/// Combined tension and bending: one end turned at constant spin while pulled slowly. The bond
/// breaks when F/A + r_b·M/I reaches σ_T at the more loaded end; neither term alone reaches it.
/// Bound 0.5 % as for pure tension (one step's increment is ~2e-4 of σ_T).
#[test]
fn bar_breaks_in_bending_at_combined_criterion() {
    let mut st = storage(2, 1, 0, 0, 0);
    let mut w = World::new(st.buffers(), params_no_gravity(1e-7)).unwrap();
    let beam = pulled_bar(&mut w, [0.2, 0.0, 0.0], [0.0, 0.0, 30.0]);
    let (a, i, r) = (beam.area() as f64, beam.inertia() as f64, 0.002);
    let mut last = 0.0;
    for _ in 0..200_000 {
        w.step().unwrap();
        let l = w.bond_loads(0);
        let axial = l.axial as f64 / a;
        let bending = r * (l.bending_a.max(l.bending_b)) as f64 / i;
        if w.bonds()[0].broken {
            assert!(rel(axial + bending, 1.0e9) < 0.005, "broke at σ = {} (axial {axial:e}, bending {bending:e})", axial + bending);
            assert!(axial < 0.9e9 && bending < 0.9e9, "one term alone nearly reached σ_T: axial {axial:e}, bending {bending:e}");
            assert!(last < 1.0e9);
            assert_eq!(w.bond_utilisation(0), None, "a broken bond has no utilisation");
            return;
        }
        // The utilisation is the criterion's σ/σ_T (τ stays small here); 1e-5 covers f32's
        // rounding of the loads it is computed from.
        let u = w.bond_utilisation(0).unwrap() as f64;
        assert!(rel(u, (axial + bending) / 1.0e9) < 1e-5 && u < 1.0, "utilisation {u} at σ = {:e}", axial + bending);
        last = axial + bending;
    }
    panic!("never broke (last σ = {last:e})");
}

/// Where a wire breaks, its new free end must still be solid. Wire n0–n1–n2 along x with
/// capsules (r = 2 mm); bond n0–n1 owns the vertex at n1 and is pulled apart until it breaks.
/// A heavy ball (r = 2 mm) lies against n1's end cap from the side of the broken segment, its
/// closest point on the surviving segment n1–n2 exactly at the vertex (s = 0). In the step the
/// bond breaks and after it the ball must feel the surviving segment's end cap (overlap
/// 4 − |(−1.5, 2.5)| = 1.08 mm, a Hertz force of the order of 10⁵ N for steel, so the 1 N
/// threshold cannot be met by rounding); before the vertex was handed over, that contact was dropped and wire
/// sank into free ends unopposed (rockfall test 2 then threw a node out at 30 km/s).
#[test]
fn a_broken_wire_end_keeps_its_contact() {
    let mut st = storage(4, 2, 0, 4, 16);
    let mut w = World::new(st.buffers(), params_no_gravity(1e-7)).unwrap();
    w.add_material(steel(0.0, 0.5)).unwrap();
    let pull = Motion::Prescribed { velocity: [-0.5, 0.0, 0.0], angular_velocity: [0.0; 3] };
    w.add_node(Node::new(Vec3::ZERO, 0.002, 0.01, 1e-6).with_motion(pull)).unwrap();
    w.add_node(Node::new(Vec3::new(0.01, 0.0, 0.0), 0.002, 0.01, 1e-6).with_motion(Motion::Fixed)).unwrap();
    w.add_node(Node::new(Vec3::new(0.02, 0.0, 0.0), 0.002, 0.01, 1e-6).with_motion(Motion::Fixed)).unwrap();
    let ball = w.add_node(Node::sphere(Vec3::new(0.0085, 0.0025, 0.0), 0.002, 7.85e7)).unwrap() as usize;
    let mut weak = BeamParams::elastic(1.6e11, 0.3, 0.002);
    weak.tensile_strength = 1.0e8;
    w.add_bond(0, 1, BondSpec::Beam(weak), 0.002, 0).unwrap();
    w.add_bond(1, 2, BondSpec::Beam(BeamParams::elastic(1.6e11, 0.3, 0.002)), 0.002, 0).unwrap();
    let end_cap = |w: &World<'_>| -> f64 {
        let surviving = w.shapes().iter().position(|s| s.bond == 1).unwrap() as u32;
        let ball_shape = w.shapes().iter().position(|s| s.a as usize == ball && !s.is_segment()).unwrap() as u32;
        w.pairs()
            .iter()
            .filter(|p| p.touching && ((p.i, p.j) == (ball_shape, surviving) || (p.i, p.j) == (surviving, ball_shape)))
            .map(|p| p.loads.normal_force as f64)
            .sum()
    };
    let mut steps_after = 0;
    for _ in 0..100_000 {
        w.step().unwrap();
        if w.bonds()[0].broken {
            let f = end_cap(&w);
            assert!(f > 1.0, "step {steps_after} after the break: the ball feels {f} N from the wire's free end");
            steps_after += 1;
            if steps_after == 10 {
                return;
            }
        }
    }
    panic!("the weak bond never broke");
}

/// A bond's strain energy does not vanish from the books when it breaks: it is booked as
/// released by fracture. The bar of `bar_breaks_in_tension_at_strength` is pulled until it
/// breaks and for 100 steps after; the energy balance (mechanical energy + dissipated −
/// boundary work) must stay within 1 % of the strain energy the bar held when it broke.
/// Without the fracture account it falls by all of it in the step after the break.
#[test]
fn a_breaking_bond_keeps_the_energy_balance() {
    let mut st = storage(2, 1, 0, 0, 0);
    let mut w = World::new(st.buffers(), params_no_gravity(1e-7)).unwrap();
    pulled_bar(&mut w, [0.5, 0.0, 0.0], [0.0; 3]);
    w.step().unwrap();
    let start = w.energy().balance() as f64;
    let (mut strain_at_break, mut after) = (None, 0);
    let mut worst: f64 = 0.0;
    for _ in 0..100_000 {
        w.step().unwrap();
        let e = w.energy();
        worst = worst.max((e.balance() as f64 - start).abs());
        if w.bonds()[0].broken {
            strain_at_break.get_or_insert(e.bond_strain as f64);
            after += 1;
            if after == 100 {
                break;
            }
        }
    }
    let released = strain_at_break.expect("the bar never broke");
    assert!(released > 0.1, "the bar held only {released} J");
    assert!(rel(w.energy().dissipated_fracture as f64, released) < 1e-9, "fracture {} J, strain at break {released} J", w.energy().dissipated_fracture);
    assert!(worst < 0.01 * released, "balance moved by {worst} J, {:.2} % of the {released} J released", 100.0 * worst / released);
}
