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
