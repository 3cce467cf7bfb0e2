//! The thread count cannot change a bit: the same model stepped on 1, 2 and 3 threads gives
//! the same digest after every checkpoint (SPEC's determinism rules; the core combines
//! per-item results in index order, `ringnet_core::executor`).

use ringnet::parallel::Pool;
use ringnet_core::demo::CornerHeldNet;
use ringnet_core::model::RingParams;
use ringnet_core::{Executor, Params, VecStorage, World};

/// The peer benchmark's net ([`CornerHeldNet::peer`]: 4 × 7 rings, corner rings held) of
/// 12-node rings with the default calibrated, breakable bonds (wire contact on), hit at its
/// centre by the 0.6 m granite sphere at 12 m/s: bonds, ring–ring and sphere–ring contacts,
/// neighbour-list rebuilds, all of them in stages big enough to be split over threads
/// (≥ 128 items).
fn net_and_ball() -> CornerHeldNet {
    CornerHeldNet {
        ball_speed_mps: 12.0,
        ..CornerHeldNet::peer(RingParams {
            nodes: 12,
            ..RingParams::default()
        })
    }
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
    let net = net_and_ball();
    let mut storage = VecStorage::new(net.capacity());
    let mut w = World::new(storage.buffers(), Params::new(1.0)).unwrap();
    net.build(&mut w).unwrap();
    let mut p = *w.params();
    p.max_contact_speed = 14.0;
    w.set_params(p);
    p.dt = w.critical_dt();
    w.set_params(p);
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

/// A chain of 1200 ring loops, each sharing two nodes with the next (so a node gathers two
/// loops' forces), flung apart: the loop stage is cut into blocks of at least 256 loops on
/// 2 and 3 threads, and the digests after each checkpoint must match the serial ones.
#[test]
fn ring_loops_give_the_same_digest_on_1_2_and_3_threads() {
    use ringnet_core::ring_loop::{LoopLaw, RingLoopStorage};
    use ringnet_core::{Capacity, Material, Node, Real, Vec3};
    const LOOPS: usize = 1200;
    let run = |ex: &dyn Fn(&mut World<'_>)| -> Vec<u64> {
        let nodes = 2 * LOOPS + 2;
        let mut st = VecStorage::new(Capacity {
            nodes,
            bonds: 0,
            walls: 0,
            shapes: 0,
            pairs: 0,
        });
        let mut ls = RingLoopStorage::new(LOOPS);
        let mut w = World::new(st.buffers(), Params::new(1.0)).unwrap();
        w.attach_ring_loops(ls.buffers()).unwrap();
        w.add_material(Material::hertz(2.0e11, 0.3, 0.0, 0.5))
            .unwrap();
        for i in 0..nodes {
            let (col, side) = ((i / 2) as Real, (i % 2) as Real);
            let vel = Vec3::new(0.3 * (i % 7) as Real, side - 0.5, 0.1 * (i % 3) as Real);
            let pos = Vec3::new(0.2 * col, 0.2 * side, 0.0);
            w.add_node(Node::new(pos, 0.0, 1.0 + 0.1 * (i % 5) as Real, 1.0).with_velocity(vel))
                .unwrap();
        }
        let law = LoopLaw::new(&[(0.02, 500.0), (0.1, 4000.0)], false).unwrap();
        for k in 0..LOOPS as u32 {
            let ring = [2 * k, 2 * k + 2, 2 * k + 3, 2 * k + 1];
            w.add_ring_loop(&ring, 0.78, law).unwrap();
        }
        let mut p = *w.params();
        p.dt = 0.5 * w.critical_dt();
        w.set_params(p);
        (0..4)
            .map(|_| {
                ex(&mut w);
                w.digest()
            })
            .collect()
    };
    let serial = run(&|w| w.run(200).unwrap());
    for threads in [1, 2, 3] {
        let pool = Pool::new(threads).unwrap();
        let par = run(&|w| w.run_with(200, &pool).unwrap());
        assert_eq!(serial, par, "{threads} threads changed the bits");
    }
}

/// The link tier's barrier (`ring.model = "link"`: shared link nodes, ring loops, capsules
/// in one group, shackles, rope, hoops) hanging in its settle phase: the digests after each
/// of three blocks of 1000 steps are the same on 1, 2 and 3 threads (its 350 nodes and 394
/// bonds are cut into blocks; its 84 loops are one).
#[test]
fn the_link_tier_barrier_gives_the_same_digest_on_1_2_and_3_threads() {
    use ringnet_core::model::flume::{self, capacity, loop_capacity, RockfallParams};
    use ringnet_core::model::RingModel;
    use ringnet_core::ring_loop::RingLoopStorage;
    let run = |ex: &dyn Fn(&mut World<'_>)| -> Vec<u64> {
        let mut p = RockfallParams::default();
        p.ring.model = RingModel::Link;
        let mut st = VecStorage::new(capacity(&p));
        let mut loops = RingLoopStorage::new(loop_capacity(&p));
        let mut w = World::new(st.buffers(), Params::new(1.0)).unwrap();
        w.attach_ring_loops(loops.buffers()).unwrap();
        flume::build(&mut w, &p).unwrap();
        let mut prm = *w.params();
        prm.max_contact_speed = 12.0;
        prm.global_damping = p.procedure.settle_damping_per_s;
        w.set_params(prm);
        prm.dt = w.critical_dt();
        w.set_params(prm);
        (0..3)
            .map(|_| {
                ex(&mut w);
                w.digest()
            })
            .collect()
    };
    let serial = run(&|w| w.run(1000).unwrap());
    for threads in [1, 2, 3] {
        let pool = Pool::new(threads).unwrap();
        let par = run(&|w| w.run_with(1000, &pool).unwrap());
        assert_eq!(serial, par, "{threads} threads changed the bits");
    }
}
