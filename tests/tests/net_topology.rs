//! The ring net is genuinely interlocked: every ring links each of its four neighbours once
//! (Gauss linking number ±1) and no other ring (0), for slacks from 0.3 to 0.45 (SPEC §4's
//! study goes to 0.5; from 0.487 on, rings two rows apart would overlap). A linking number of 1 is a topological fact: the two closed wires
//! cannot be separated without cutting one (a broken bond), given that segment contact keeps
//! them from passing through each other (rings_and_breakage.rs). The rope round the net
//! follows the post frame: on SPEC's 2.48 m × 1.48 m frame (the default) with its hoops where
//! the frame puts them and the slack the summary reports, and straight, without slack, on a
//! frame of 0.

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
        let mut st = storage(n, n, 0, n, 0);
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

    use rc::model::flume::{self, RockfallParams};

    /// Builds the rockfall model with the given post frame; returns the corner hoops' centres
    /// as (across, up) in the net's axes, the rope's nodes and the layout's slack.
    fn rope_layout(width: f64, height: f64) -> (Vec<[f64; 2]>, Vec<[f64; 3]>, f64) {
        let mut p = RockfallParams::default();
        p.flume.post_frame_width_m = width;
        p.flume.post_frame_height_m = height;
        let c = flume::capacity(&p);
        let mut st = rc::VecStorage::new(c);
        let mut w = World::new(st.buffers(), Params::new(1e-6)).unwrap();
        let l = flume::build(&mut w, &p).unwrap();
        let hoops = l
            .hoops
            .iter()
            .map(|h| {
                let pts = positions(&w, h.first_node as usize..(h.first_node + h.count) as usize);
                let mut c = Vec3::ZERO;
                for q in &pts {
                    c += Vec3::new(q[0], q[1], q[2]) / pts.len() as f64;
                }
                [c.dot(l.frame.net.x), c.dot(l.frame.net.y)]
            })
            .collect();
        let r = l.rope;
        let rope = positions(&w, r.first_node as usize..(r.first_node + r.nodes) as usize);
        (hoops, rope, l.rope_slack_m)
    }

    /// The rope's slack recomputed from its nodes: over the closed chain, the length between
    /// consecutive nodes that sit at hoop centres less the straight distance between them.
    fn slack_from_nodes(hoops: &[[f64; 2]], rope: &[[f64; 3]]) -> f64 {
        let ax = flume::RigFrame::new(&RockfallParams::default().flume).net;
        let at_hoop = |q: &[f64; 3]| {
            let v = Vec3::new(q[0], q[1], q[2]);
            hoops
                .iter()
                .any(|h| (v.dot(ax.x) - h[0]).abs() < 1e-9 && (v.dot(ax.y) - h[1]).abs() < 1e-9)
        };
        let start = rope
            .iter()
            .position(at_hoop)
            .expect("a rope node at a hoop");
        let n = rope.len();
        let v = |k: usize| {
            let q = rope[(start + k) % n];
            Vec3::new(q[0], q[1], q[2])
        };
        let (mut slack, mut path, mut from, mut corners) = (0.0, 0.0, v(0), 0);
        for k in 1..=n {
            path += (v(k) - v(k - 1)).length();
            if at_hoop(&rope[(start + k) % n]) {
                slack += path - (v(k) - from).length();
                (path, from) = (0.0, v(k));
                corners += 1;
            }
        }
        assert_eq!(corners, 4, "the rope passes through four hoop centres");
        slack
    }

    /// On a frame of 0 the rope runs straight round the net (no slack, hoops at the
    /// rectangle's corners); on SPEC's 2.48 m × 1.48 m post frame (the default) the hoops
    /// stand where the frame says and the slack the summary reports is the one the rope's
    /// nodes have. A frame narrower than the rope's rectangle is refused.
    #[test]
    fn rope_layout_follows_the_post_frame() {
        let (straight, rope, slack) = rope_layout(0.0, 0.0);
        assert!(slack.abs() < 1e-9, "straight rope has slack {slack}");
        assert!(slack_from_nodes(&straight, &rope).abs() < 1e-9);
        // The rope's rectangle: its half width (side shackles) and the top rope's height.
        let (half_w, y_top) = (straight[1][0], straight[2][1]);
        assert!((straight[0][0] + half_w).abs() < 1e-9 && half_w > 0.9 && half_w < 0.95);

        let spec = RockfallParams::default().flume;
        assert_eq!(
            (spec.post_frame_width_m, spec.post_frame_height_m),
            (2.48, 1.48)
        );
        let (hoops, rope, slack) = rope_layout(2.48, 1.48);
        for (h, want) in hoops.iter().zip([-1.24, 1.24, 1.24, -1.24]) {
            assert!(
                (h[0] - want).abs() < 1e-9,
                "hoop across at {} m, want {want}",
                h[0]
            );
        }
        // The bottom hoops sit at the bottom rope (0.05 m above the plate, the default).
        for (h, want) in hoops.iter().zip([0.05, 0.05, 1.53, 1.53]) {
            assert!(
                (h[1] - want).abs() < 1e-9,
                "hoop up at {} m, want {want}",
                h[1]
            );
        }
        let again = slack_from_nodes(&hoops, &rope);
        assert!(
            (slack - again).abs() < 1e-9,
            "summary {slack} m, nodes {again} m"
        );
        // Closed-form lower bound: the top side must dip from its hoops down to the top
        // shackles (at y_top) and each side in to the side shackles (at ±half_w); the
        // shortest such path is two straight legs to the middle of that line.
        let top = 2.0 * (1.24f64.hypot(1.53 - y_top)) - 2.48;
        let side = 2.0 * (0.74f64.hypot(1.24 - half_w)) - 1.48;
        assert!(
            slack >= top + 2.0 * side - 1e-9 && top + 2.0 * side > 0.4,
            "slack {slack} m below the bound {} m",
            top + 2.0 * side
        );

        let mut p = RockfallParams::default();
        p.flume.post_frame_width_m = 1.0;
        let c = flume::capacity(&p);
        let mut st = rc::VecStorage::new(c);
        let mut w = World::new(st.buffers(), Params::new(1e-6)).unwrap();
        assert!(
            flume::build(&mut w, &p).is_err(),
            "a 1 m frame round a 1.87 m net"
        );
    }
}
