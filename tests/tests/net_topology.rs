//! The ring net is genuinely interlocked: every ring links each of its four neighbours once
//! (Gauss linking number ±1) and no other ring (0), for slacks from 0.3 to 0.45 (SPEC §4's
//! study goes to 0.5; from 0.487 on, rings two rows apart would overlap). A linking number of 1 is a topological fact: the two closed wires
//! cannot be separated without cutting one (a broken bond), given that segment contact keeps
//! them from passing through each other (rings_and_breakage.rs).

#![allow(clippy::unnecessary_cast)]

mod double {
    use ringnet_core as rc;
    const IS_F32: bool = false;
    include!("support/common.rs");

    use rc::model::net::add_net;
    use rc::model::{Axes, NetParams, RingParams};

    fn linking_table(slack: f64) -> (usize, usize) {
        let ring = RingParams::default();
        let p = NetParams {
            slack,
            ..NetParams::default()
        };
        let n = (p.rows * p.columns * ring.nodes) as usize;
        let mut st = VecStorage::new(n, n, 0, n, 0);
        let mut w = World::new(st.buffers(), Params::new(1e-6)).unwrap();
        w.add_material(steel(0.2, 0.6)).unwrap();
        let net = add_net(&mut w, Vec3::ZERO, &Axes::WORLD, &p, &ring, 0, 0).unwrap();
        let rings: Vec<Vec<[f64; 3]>> = (0..net.rings())
            .map(|id| {
                let r = net.ring(id);
                positions(&w, r.first_node as usize..(r.first_node + r.count) as usize)
            })
            .collect();
        let (mut linked, mut wrong) = (0, 0);
        for a in 0..rings.len() {
            for b in a + 1..rings.len() {
                let (ra, ca) = (a as u32 / p.columns, a as u32 % p.columns);
                let (rb, cb) = (b as u32 / p.columns, b as u32 % p.columns);
                let neighbours = ra.abs_diff(rb) + ca.abs_diff(cb) == 1;
                let lk = linking_number(&rings[a], &rings[b]).abs();
                if neighbours && (lk - 1.0).abs() < 1e-6 {
                    linked += 1;
                } else if neighbours || lk > 1e-6 {
                    wrong += 1;
                }
            }
        }
        (linked, wrong)
    }

    /// 7 × 4 rings have 45 neighbouring pairs (6·4 + 7·3); every one must be linked once and
    /// no other pair at all.
    #[test]
    fn every_ring_links_exactly_its_four_neighbours() {
        // ψ ≥ 0.487 puts rings two rows apart into each other: refused by the builder.
        for slack in [0.5, 0.55] {
            let p = NetParams {
                slack,
                ..NetParams::default()
            };
            assert!(
                rc::model::net::check(&p, &RingParams::default()).is_err(),
                "slack {slack} accepted"
            );
        }
        for slack in [0.3, 0.35, 0.4, 0.45] {
            let (linked, wrong) = linking_table(slack);
            assert_eq!((linked, wrong), (45, 0), "slack {slack}");
        }
    }
}
