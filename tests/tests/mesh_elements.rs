//! The wire-mesh barrier's elements against closed forms (issue 20): the mesh wire's axial law
//! (elastic, hardening, plateau, slack, unloading), a fence post's tip stiffness against
//! 3EI/L³, and the hardening plastic hinge's moment–rotation curve of a post in pure bending.

use ringnet_core::bond::{BondLaw, MeshWireParams};
use ringnet_core::model::post::{add_post, PostCase, PostModel, PostParams, POST_HARDENING};
use ringnet_core::model::post::{POST_YIELD, POST_YOUNG};
use ringnet_core::{BondSpec, Capacity, Material, Motion, Node, Params, Vec3, VecStorage, World};

fn rel(got: f64, want: f64) -> f64 {
    ((got - want) / want).abs()
}

fn no_gravity(dt: f64, damping: f64) -> Params {
    let mut p = Params::new(dt);
    p.gravity = Vec3::ZERO;
    p.global_damping = damping;
    p
}

fn cap(nodes: usize) -> Capacity {
    Capacity {
        nodes,
        bonds: nodes,
        walls: 0,
        shapes: nodes,
        pairs: 4 * nodes,
    }
}

/// One wire piece through the bond probe ([`ringnet_core::bond::Bond::compute`], the step's
/// arithmetic): the force against the stretch follows the trilinear closed form, elastic
/// `k·u` to the yield force, then `F_y + k_h·(u − u_y)` to the plateau, then the plateau;
/// unloading is elastic with `k` from the plastic set; below it the wire is slack (N = 0).
/// The closed form is the same arithmetic as the law, so the tolerance is rounding (1e-9).
#[test]
fn wire_law_follows_its_trilinear_closed_form() {
    let l0 = 0.05;
    let p = MeshWireParams::steel(0.00135);
    let mut st = VecStorage::new(cap(2));
    let mut w = World::new(st.buffers(), no_gravity(1e-6, 0.0)).unwrap();
    w.add_material(Material::hertz(2e11, 0.3, 0.2, 0.5))
        .unwrap();
    let a = w
        .add_node(Node::new(Vec3::ZERO, 0.001, 1e-3, 1e-9))
        .unwrap();
    let b = w
        .add_node(Node::new(Vec3::new(l0, 0.0, 0.0), 0.001, 1e-3, 1e-9))
        .unwrap();
    w.add_bond(a, b, BondSpec::MeshWire(p), 0.0, 0).unwrap();
    let mut bond = w.bonds()[0];
    let (na, mut nb) = (w.node(0), w.node(1));
    let k = p.young * p.area() / l0;
    let kh = p.hardening_ratio * k;
    let uy = p.yield_force / k;
    let up = uy + (p.plateau_force - p.yield_force) / kh;
    let closed = |u: f64| {
        if u <= uy {
            k * u
        } else if u <= up {
            p.yield_force + kh * (u - uy)
        } else {
            p.plateau_force
        }
    };
    // Monotonic loading to 1.5 × the plateau's stretch, in 300 increments.
    let mut last = 0.0;
    for i in 1..=300 {
        let u = 1.5 * up * i as f64 / 300.0;
        nb.pos = Vec3::new(l0 + u, 0.0, 0.0);
        let n = bond.compute(&na, &nb).axial;
        let want = closed(u);
        assert!(
            (n - want).abs() <= 1e-9 * p.plateau_force,
            "u = {u:e}: N = {n}, closed form {want}"
        );
        last = n;
    }
    // The plateau (5 kN) within 1 % (here within rounding).
    assert!(rel(last, 5000.0) < 0.01, "plateau {last} N");
    // Elastic unloading by 1 mm: N drops by k·1 mm; unloading past the set: slack.
    let set = 1.5 * up - p.plateau_force / k;
    nb.pos = Vec3::new(l0 + 1.5 * up - 1e-4, 0.0, 0.0);
    let n = bond.compute(&na, &nb).axial;
    assert!(
        (n - (p.plateau_force - k * 1e-4)).abs() < 1e-6,
        "unloading: N = {n}"
    );
    nb.pos = Vec3::new(l0 + 0.5 * set, 0.0, 0.0);
    let loads = bond.compute(&na, &nb);
    assert!(
        loads.axial == 0.0 && loads.force_b.length() == 0.0,
        "slack wire carries {}",
        loads.axial
    );
    match bond.law {
        BondLaw::MeshWire(mw) => assert!(rel(mw.plastic_elongation, set) < 1e-9),
        _ => unreachable!(),
    }
}

/// A 1 m wire of ten pieces, one end fixed, the other pulled at 20 mm/s in the world (step,
/// damping, the scalar bond path): the reaction at the fixed end reaches the 5 kN plateau
/// within 1 % (SPEC §6: near-perfect plasticity at 5 kN) and never exceeds it by more than
/// 1 %: the dynamic overshoot of a quasi-static pull (kinetic energy over strain energy below
/// 1e-3 here) is far below that.
#[test]
fn pulled_wire_reaches_its_plateau() {
    let n = 10;
    let l = 1.0;
    let p = MeshWireParams {
        damping_ratio: 0.2,
        ..MeshWireParams::steel(0.00135)
    };
    let le = l / n as f64;
    let m = 7850.0 * p.area() * le;
    let mut st = VecStorage::new(cap(n + 1));
    let mut w = World::new(st.buffers(), no_gravity(1e-6, 0.0)).unwrap();
    w.add_material(Material::hertz(2e11, 0.3, 0.2, 0.5))
        .unwrap();
    for i in 0..=n {
        let mut node = Node::new(
            Vec3::new(le * i as f64, 0.0, 0.0),
            0.001,
            m,
            m * le * le / 12.0,
        );
        if i == 0 {
            node = node.with_motion(Motion::Fixed);
        }
        if i == n {
            node = node.with_motion(Motion::Prescribed {
                velocity: [0.02, 0.0, 0.0],
                angular_velocity: [0.0; 3],
            });
        }
        w.add_node(node).unwrap();
    }
    for i in 0..n as u32 {
        w.add_bond(i, i + 1, BondSpec::MeshWire(p), 0.0, 0).unwrap();
    }
    let dt = 0.5 * w.critical_dt();
    w.set_params(no_gravity(dt, 0.0));
    w.prepare().unwrap();
    let steps = (1.5 / dt) as usize; // 30 mm: past the plateau's 21 mm
    let mut peak: f64 = 0.0;
    for _ in 0..steps {
        w.step().unwrap();
        peak = peak.max(w.node(0).force.x);
    }
    let end = w.node(0).force.x;
    eprintln!("wire reaction {end} N (peak {peak} N), plateau 5000 N");
    assert!(
        rel(end, 5000.0) < 0.01,
        "reaction at the end {end} N, plateau 5000 N"
    );
    assert!(peak < 5050.0, "reaction overshoots the plateau: {peak} N");
}

/// Runs a post in the world and returns its head node after each of the `loads` (a force and
/// a torque on the head): each is reached by a linear ramp from the last over `ramp_s`, then
/// held for `hold_s` (damped) so that the post comes to rest.
fn settle_post(loads: &[(Vec3, Vec3)], ramp_s: f64, hold_s: f64, damping: f64) -> Vec<Node> {
    let section = PostCase::A1.section().unwrap();
    let elements = 10;
    let p = PostParams {
        section,
        length: 3.0,
        elements,
        model: PostModel::Beams,
        mass_scale: 1.0,
        damping_ratio: 0.0,
    };
    let mut st = VecStorage::new(cap(elements as usize + 1));
    let mut w = World::new(st.buffers(), no_gravity(1e-6, damping)).unwrap();
    w.add_material(Material::hertz(2e11, 0.3, 0.2, 0.5))
        .unwrap();
    let post = add_post(&mut w, Vec3::ZERO, Vec3::Z, &p, 0).unwrap();
    let dt = 0.5 * w.critical_dt();
    w.set_params(no_gravity(dt, damping));
    w.prepare().unwrap();
    let mut out = Vec::new();
    let mut last = (Vec3::ZERO, Vec3::ZERO);
    let (ramp, hold) = ((ramp_s / dt) as usize, (hold_s / dt) as usize);
    for &(f, t) in loads {
        for k in 1..=ramp + hold {
            let s = (k.min(ramp) as f64) / ramp as f64;
            w.edit_node(post.head as usize, |n| {
                n.applied_force = last.0 + (f - last.0) * s;
                n.applied_torque = last.1 + (t - last.1) * s;
            })
            .unwrap();
            w.step().unwrap();
        }
        last = (f, t);
        out.push(w.node(post.head as usize));
    }
    out
}

/// Cantilever post (case A1, tube 100 × 5, ten beam elements, fixed base), a 1 kN force at
/// the head across the post, elastic (base moment 3 kN·m < M_p = 16 kN·m): the head's
/// stiffness is 3EI/L³ within 2 % (issue 20). The differences from Euler–Bernoulli are the
/// Timoshenko shear compliance (3EI/(κGAL²) ≈ 0.1 %), the geometric nonlinearity of a
/// deflection of 0.8 % of the length (order 1e-4) and what is left of the damped motion
/// after the hold (2 s at 150/s, nearly critical for the first mode: some 60 time constants).
#[test]
fn cantilever_post_head_stiffness_is_3ei_over_l3() {
    let ei = PostCase::A1.section().unwrap().ei;
    let f = 1000.0;
    let heads = settle_post(&[(Vec3::new(f, 0.0, 0.0), Vec3::ZERO)], 0.5, 2.0, 150.0);
    let k = f / heads[0].pos.x;
    let want = 3.0 * ei / 27.0;
    eprintln!(
        "post head stiffness {k:e} N/m, 3EI/L³ {want:e}: error {:.3} %",
        100.0 * rel(k, want)
    );
    assert!(
        rel(k, want) < 0.02,
        "head stiffness {k:e} N/m, 3EI/L³ = {want:e}"
    );
}

/// The hardening hinge in pure bending: post A1 (ten elements) with a moment M at its head,
/// in monotonic stages, each ramped over 1 s and held for 3 s at 30/s of damping (about twice
/// critical for the first mode once the hinges flow, so the settling is monotonic). Every bond end carries M, so the closed form of the
/// section's bilinear moment–curvature law holds along the whole post: the head rotation is
/// `M·L/EI` up to `M_p = f_y·Z`, then `M_p·L/EI + (M − M_p)·L/(E_t·I)` (each end hinge
/// stands for half an element, [`ringnet_core::model::post`]). The rotations of a pure moment
/// are exact in the co-rotated beam (a circular arc), so the 2 % of issue 20 covers the
/// rotation measure (2·sin(φ/2) per end, φ ≤ 0.03 rad: below 1e-4), the two-round return
/// mapping (whatever a step leaves the next step takes up; settled, nothing) and the
/// settling of the overdamped motion.
#[test]
fn hardening_hinge_moment_rotation_closed_form() {
    let s = PostCase::A1.section().unwrap();
    let mp = POST_YIELD * s.plastic_modulus;
    let i = s.ei / POST_YOUNG;
    let l = 3.0;
    let stages = [0.5, 0.9, 1.005, 1.01, 1.02];
    let loads: Vec<(Vec3, Vec3)> = stages
        .iter()
        .map(|f| (Vec3::ZERO, Vec3::new(0.0, f * mp, 0.0)))
        .collect();
    let heads = settle_post(&loads, 1.0, 3.0, 30.0);
    for (f, head) in stages.iter().zip(&heads) {
        let m = f * mp;
        let closed = if m <= mp {
            m * l / s.ei
        } else {
            mp * l / s.ei + (m - mp) * l / (POST_HARDENING * i)
        };
        let (axis, angle) = head.rot.to_axis_angle();
        let got = angle * axis.y.signum();
        eprintln!(
            "M = {f} M_p: rotation {got:.5} rad, closed form {closed:.5}: error {:.3} %",
            100.0 * rel(got, closed)
        );
        assert!(
            rel(got, closed) < 0.02,
            "M = {f} M_p: head rotation {got} rad, closed form {closed} rad"
        );
    }
}
