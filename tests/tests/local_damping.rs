//! Cundall's local (non-viscous) damping, `Params::local_damping` (issue 20): each component
//! of a free node's force gets `−α·|F_i|·sign(v_i)`. What it must do: take the share α of a
//! force that accelerates a node, leave a node carried at a steady velocity alone, count its
//! work as dissipated so that the energy balance still closes, refuse α outside [0, 1), and
//! keep the thread count from changing a bit.

use ringnet::parallel::Pool;
use ringnet_core::demo::CornerHeldNet;
use ringnet_core::model::RingParams;
use ringnet_core::{BeamParams, BondSpec, Error, Executor, Material, Motion, Node, Params};
use ringnet_core::{Vec3, VecStorage, World};

/// Storage for one ball, and the ball (a 5 cm granite sphere at z = 1 m) at `vel`.
fn one_ball(vel: Vec3) -> (VecStorage, Node) {
    let st = VecStorage::new(ringnet_core::Capacity {
        nodes: 1,
        bonds: 0,
        walls: 0,
        shapes: 1,
        pairs: 4,
    });
    (
        st,
        Node::sphere(Vec3::new(0.0, 0.0, 1.0), 0.05, 2650.0).with_velocity(vel),
    )
}

/// A ball falling from rest under gravity accelerates at (1 − α)·g: the damping takes α of
/// the unbalanced force while the node moves with it (the first half step, from rest, is
/// undamped: sign(0) = 0). The energy the ball loses to the damping is counted, so the
/// balance holds to the integration error.
#[test]
fn a_falling_ball_accelerates_at_one_minus_alpha_g() {
    let alpha = 0.7;
    let mut p = Params::new(1e-5);
    p.local_damping = alpha;
    let (mut st, ball) = one_ball(Vec3::ZERO);
    let mut w = World::new(st.buffers(), p).unwrap();
    w.add_material(Material::hertz(2e11, 0.3, 0.3, 0.5))
        .unwrap();
    w.add_node(ball).unwrap();
    w.prepare().unwrap();
    let (e0, g0) = (w.energy().balance(), w.energy().gravitational);
    w.run(10_000).unwrap();
    let t = w.time();
    let g = 9.81;
    // v = −(1 − α)·g·t, plus the undamped first half step's α·g·dt/2.
    let want = -(1.0 - alpha) * g * t - alpha * g * 0.5 * p.dt;
    let got = w.velocity(0).z;
    assert!(((got - want) / want).abs() < 1e-9, "v {got} against {want}");
    let e = w.energy();
    assert!(e.dissipated_local > 0.0 && e.dissipated_global == 0.0);
    // The damping took α of the potential energy released (to the integration error).
    let released = g0 - e.gravitational;
    let share = e.dissipated_local / released;
    assert!((share - alpha).abs() < 1e-3, "damping's share {share}");
    let drift = (e.balance() - e0).abs();
    assert!(
        drift < 1e-3 * released,
        "balance drift {drift} of {released} J"
    );
}

/// A ball coasting at 2 m/s with no force on it keeps its velocity to the bit: there is no
/// unbalanced force to damp (mass-proportional damping would brake it).
#[test]
fn a_coasting_ball_is_not_braked() {
    let mut p = Params::new(1e-5);
    p.gravity = Vec3::ZERO;
    p.local_damping = 0.9;
    let v = Vec3::new(2.0, -0.5, 0.25);
    let (mut st, ball) = one_ball(v);
    let mut w = World::new(st.buffers(), p).unwrap();
    w.add_material(Material::hertz(2e11, 0.3, 0.3, 0.5))
        .unwrap();
    w.add_node(ball).unwrap();
    w.run(5_000).unwrap();
    assert_eq!(w.velocity(0), v);
    assert_eq!(w.energy().dissipated_local, 0.0);
}

/// A pendulum of three beam-bonded nodes (the pivot pinned: its rotation integrated, its
/// torque damped) released horizontally: with α = 0.3 it loses energy in the swing, and the
/// kinetic, strain and gravitational energies plus the local damping's work stay constant to
/// a small share of that work.
#[test]
fn a_damped_pendulum_closes_its_energy_balance() {
    let mut p = Params::new(1e-5);
    p.local_damping = 0.3;
    let mut st = VecStorage::new(ringnet_core::Capacity {
        nodes: 3,
        bonds: 2,
        walls: 0,
        shapes: 0,
        pairs: 0,
    });
    let mut w = World::new(st.buffers(), p).unwrap();
    w.add_material(Material::hertz(2e11, 0.3, 0.3, 0.5))
        .unwrap();
    let (m, l) = (0.5, 0.25);
    for k in 0..3 {
        let mut n = Node::new(Vec3::new(l * k as f64, 0.0, 0.0), 0.01, m, m * l * l / 12.0);
        if k == 0 {
            n = n.with_motion(Motion::Pinned);
        }
        w.add_node(n).unwrap();
    }
    let beam = BeamParams::elastic(2.0e11, 0.3, 0.002);
    w.add_bond(0, 1, BondSpec::Beam(beam), 0.0, 0).unwrap();
    w.add_bond(1, 2, BondSpec::Beam(beam), 0.0, 0).unwrap();
    w.prepare().unwrap();
    let e0 = w.energy().balance();
    let mut worst: f64 = 0.0;
    for _ in 0..400 {
        w.run(100).unwrap();
        worst = worst.max((w.energy().balance() - e0).abs());
    }
    let e = w.energy();
    let drop = m * 9.81 * (l + 2.0 * l);
    assert!(
        e.dissipated_local > 0.05 * drop,
        "damping took {} J of {drop} J",
        e.dissipated_local
    );
    assert!(
        worst < 1e-3 * e.dissipated_local,
        "balance drift {worst:e} J against {} J damped",
        e.dissipated_local
    );
}

/// α outside [0, 1) (and NaN) is refused with the parameter's name; α = 0 is the default.
#[test]
fn local_damping_out_of_range_is_refused() {
    assert_eq!(Params::new(1e-4).local_damping, 0.0);
    for alpha in [-0.1, 1.0, 1.5, f64::NAN] {
        let mut p = Params::new(1e-4);
        p.local_damping = alpha;
        let (mut st, ball) = one_ball(Vec3::ZERO);
        let mut w = World::new(st.buffers(), p).unwrap();
        w.add_material(Material::hertz(2e11, 0.3, 0.3, 0.5))
            .unwrap();
        w.add_node(ball).unwrap();
        match w.prepare() {
            Err(Error::InvalidParameter { name, .. }) => {
                assert!(name.starts_with("local_damping"), "{name}")
            }
            other => panic!("α = {alpha} gave {other:?}"),
        }
    }
}

/// The peer net of `tests/threads.rs` (ring chain nodes on the lane path, the ball on the
/// single path), hit by the ball with α = 0.7: the same digests on 1, 2 and 3 threads.
fn damped_net_digests<E: Executor>(ex: &E) -> (Vec<u64>, f64) {
    let net = CornerHeldNet {
        ball_speed_mps: 12.0,
        ..CornerHeldNet::peer(RingParams {
            nodes: 12,
            ..RingParams::default()
        })
    };
    let mut storage = VecStorage::new(net.capacity());
    let mut w = World::new(storage.buffers(), Params::new(1.0)).unwrap();
    net.build(&mut w).unwrap();
    let mut p = *w.params();
    p.max_contact_speed = 14.0;
    p.local_damping = 0.7;
    w.set_params(p);
    p.dt = w.critical_dt();
    w.set_params(p);
    let mut digests = Vec::new();
    for _ in 0..4 {
        for _ in 0..1000 {
            w.step_with(ex).unwrap();
        }
        digests.push(w.digest());
    }
    (digests, w.energy().dissipated_local)
}

#[test]
fn local_damping_is_the_same_on_1_2_and_3_threads() {
    let (serial, damped) = damped_net_digests(&ringnet_core::Serial);
    assert!(damped > 0.0, "the damping took nothing");
    for threads in [1, 2, 3] {
        let (par, _) = damped_net_digests(&Pool::new(threads).unwrap());
        assert_eq!(serial, par, "{threads} threads");
    }
}
