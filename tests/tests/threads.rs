//! The thread count cannot change a bit: the same model stepped on 1, 2 and 3 threads gives
//! the same digest after every checkpoint (SPEC's determinism rules; the core combines
//! per-item results in index order, `ringnet_core::executor`).

use ringnet::parallel::Pool;
use ringnet_core::model::net::add_net;
use ringnet_core::model::{Axes, NetParams, RingParams};
use ringnet_core::VecStorage;
use ringnet_core::{Capacity, Executor, Material, Motion, Node, Params, Vec3, World};

/// A 4 × 7 net of 12-node rings (calibrated, breakable bonds; wire contact on), corner rings
/// held, hit at its centre by a 0.6 m granite sphere at 12 m/s: bonds, ring–ring and
/// sphere–ring contacts, neighbour-list rebuilds, all of them in stages big enough to be split
/// over threads (≥ 128 items).
fn net_and_ball(w: &mut World<'_>) {
    let steel = w
        .add_material(Material::hertz(1.6e11, 0.3, 0.3, 0.6))
        .unwrap();
    let granite = w
        .add_material(Material::hertz(5.0e10, 0.25, 0.3, 0.6))
        .unwrap();
    let ring = RingParams {
        nodes: 12,
        ..RingParams::default()
    };
    let net = NetParams {
        rows: 4,
        columns: 7,
        column_pitch_m: 0.25,
        slack: 1.0 - 0.25 / 0.3,
    };
    let idx = add_net(w, Vec3::ZERO, &Axes::WORLD, &net, &ring, steel, 0).unwrap();
    for (row, col) in [(0, 0), (0, 6), (3, 0), (3, 6)] {
        let r = idx.ring(idx.ring_id(row, col));
        w.edit_node(r.first_node as usize, |n| n.motion = Motion::Fixed)
            .unwrap();
    }
    let centre = (idx.center(1, 3) + idx.center(2, 3)) * 0.5;
    let ball = Node::sphere(
        centre
            + Vec3::new(
                0.0,
                0.0,
                0.3 + ring.saddle_m + ring.capsule_radius() + 0.001,
            ),
        0.3,
        2650.0,
    )
    .with_material(granite)
    .with_velocity(Vec3::new(0.0, 0.0, -12.0));
    w.add_node(ball).unwrap();
    let mut p = *w.params();
    p.max_contact_speed = 14.0;
    p.dt = 1.0;
    w.set_params(p);
    p.dt = w.critical_dt();
    w.set_params(p);
}

/// What a run saw: digests after each block of steps, and the largest stage sizes.
struct Seen {
    digests: Vec<u64>,
    bonds: usize,
    most_pairs: usize,
    most_touching: u32,
}

/// Runs `checkpoints` blocks of `steps` steps on `ex`.
fn digests<E: Executor>(ex: &E, checkpoints: usize, steps: u32) -> Seen {
    let nodes = 28 * 12 + 1;
    let cap = Capacity {
        nodes,
        bonds: nodes,
        walls: 0,
        shapes: nodes,
        pairs: 16 * nodes,
    };
    let mut storage = VecStorage::new(cap);
    let mut w = World::new(storage.buffers(), Params::new(1.0)).unwrap();
    net_and_ball(&mut w);
    let mut seen = Seen {
        digests: Vec::new(),
        bonds: w.bonds().len(),
        most_pairs: 0,
        most_touching: 0,
    };
    for _ in 0..checkpoints {
        for _ in 0..steps {
            let st = w.step_with(ex).unwrap();
            seen.most_touching = seen.most_touching.max(st.active_contacts);
            seen.most_pairs = seen.most_pairs.max(w.pairs().len());
        }
        seen.digests.push(w.digest());
    }
    seen
}

#[test]
fn same_digest_on_1_2_and_3_threads() {
    // 8 × 1000 steps at dt ≈ 2.5 µs: 20 ms of impact, the sphere well into the net.
    let serial = digests(&ringnet_core::Serial, 8, 1000);
    // Stages below 128 items are not split (ringnet::parallel): make sure these are.
    assert!(serial.bonds >= 128, "bonds: {}", serial.bonds);
    assert!(
        serial.most_pairs >= 128,
        "candidate pairs: {}",
        serial.most_pairs
    );
    assert!(serial.most_touching > 0, "the sphere never touched the net");
    let one = digests(&Pool::new(1).unwrap(), 8, 1000);
    assert_eq!(serial.digests, one.digests);
    for threads in [2, 3] {
        let pool = Pool::new(threads).unwrap();
        assert_eq!(pool.threads(), threads);
        let par = digests(&pool, 8, 1000);
        assert_eq!(
            serial.digests, par.digests,
            "{threads} threads changed the bits"
        );
    }
}
