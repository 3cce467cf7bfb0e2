//! The link-ring net (`ring.model = "link"`, `ringnet_core::model::link_net`): its lattice
//! (neighbours share one node, the perimeter has its own), its mass and loops, and the link
//! force a transducer reads (the force the two rings' loops exchange through their node).

use ringnet_core::model::link_net::{self, add_link_net, EAST, NORTH, SOUTH, WEST};
use ringnet_core::model::link_ring::CALIBRATED;
use ringnet_core::model::net::NetIndex;
use ringnet_core::model::{Axes, NetParams, RingParams};
use ringnet_core::ring_loop::RingLoopStorage;
use ringnet_core::{Capacity, Material, Params, Vec3, VecStorage, World};
use std::f64::consts::PI;

/// Builds a link net of `rows` × `columns` rings (no edge wrap) and hands it to `check`.
fn with_net(rows: u32, columns: u32, check: impl FnOnce(&mut World<'_>, &NetIndex)) {
    let rings = (rows * columns) as usize;
    let nodes = link_net::node_count(rows, columns) as usize;
    let mut st = VecStorage::new(Capacity {
        nodes,
        bonds: 4 * rings,
        walls: 0,
        shapes: 4 * rings,
        pairs: 64 * nodes,
    });
    let mut loops = RingLoopStorage::new(link_net::LOOPS_PER_RING as usize * rings);
    let mut w = World::new(st.buffers(), Params::new(1e-6)).unwrap();
    w.attach_ring_loops(loops.buffers()).unwrap();
    w.add_material(Material::hertz(2.1e11, 0.3, 0.2, 0.6))
        .unwrap();
    let p = NetParams {
        rows,
        columns,
        ..NetParams::default()
    };
    let ring = RingParams::default();
    let net = add_link_net(
        &mut w,
        Vec3::ZERO,
        &Axes::WORLD,
        &p,
        &ring,
        &CALIBRATED,
        0,
        0,
        |_, _, _| 0.0,
    )
    .unwrap();
    check(&mut w, &net);
}

/// Neighbours share their node on the side between them and nothing else; the perimeter
/// nodes are each one ring's; every node is some ring's; the rings' wire mass is all there;
/// each ring has its four loops (wire, two diameters, shape element), and an inner ring's
/// wire is slack as built (the net's slack).
#[test]
fn neighbours_share_one_node_and_the_mass_is_the_rings() {
    with_net(4, 7, |w, net| {
        assert_eq!(net.node_count, 4 * 8 + 5 * 7);
        assert_eq!(w.node_count() as u32, net.node_count);
        let id = |r, c| net.ring_id(r, c);
        assert_eq!(net.side_node(id(1, 2), EAST), net.side_node(id(1, 3), WEST));
        assert_eq!(
            net.side_node(id(1, 2), NORTH),
            net.side_node(id(2, 2), SOUTH)
        );
        let shared = link_net::shared_node(net, id(1, 2), id(1, 3));
        assert_eq!(shared, Some(net.side_node(id(1, 2), EAST)));
        assert_eq!(
            link_net::shared_node(net, id(1, 2), id(2, 3)),
            None,
            "diagonal"
        );
        assert_eq!(
            link_net::shared_node(net, id(1, 2), id(1, 2)),
            None,
            "itself"
        );
        let mut uses = vec![0; net.node_count as usize];
        for ring in 0..net.rings() {
            for side in 0..4 {
                uses[(net.side_node(ring, side) - net.first_node) as usize] += 1;
            }
        }
        // 45 links (6·4 + 7·3) are shared, 22 perimeter nodes are one ring's.
        assert_eq!(uses.iter().filter(|&&u| u == 2).count(), 45);
        assert_eq!(uses.iter().filter(|&&u| u == 1).count(), 22);
        assert!(uses.iter().all(|&u| u == 1 || u == 2));
        let ring = RingParams::default();
        let ring_mass = ring.linear_density() * PI * ring.diameter_m;
        let mass: f64 = net.nodes().map(|i| w.node(i as usize).mass).sum();
        assert!((mass / (28.0 * ring_mass) - 1.0).abs() < 1e-12, "{mass} kg");
        let per = link_net::LOOPS_PER_RING;
        assert_eq!(w.ring_loops().len() as u32, per * 28);
        let wire = &w.ring_loops()[(per * id(1, 2)) as usize];
        // The fourth of a ring's loops is its shape element.
        assert!(w.ring_loops()[(per * id(1, 2) + 3) as usize]
            .shape_law()
            .is_some());
        assert!(
            wire.length() < wire.rest,
            "{} ≥ {}",
            wire.length(),
            wire.rest
        );
        let want = 2.0 * CALIBRATED.free_half() - 8.0 * CALIBRATED.link_loss;
        let (rest, _) = CALIBRATED.wire_loop(&[CALIBRATED.link_loss; 4]).unwrap();
        assert!((wire.rest - rest).abs() < 1e-12 && (rest - want).abs() < 0.05);
    });
}

/// Two rings in a row pulled out straight (their outer nodes drawn apart, their N and S
/// nodes 1 mm off the line): the link force is each ring's pull on the shared node, twice
/// its wire's tension and twice its pulled diameter's, and the two rings' pulls balance.
#[test]
fn the_link_force_is_the_pull_the_rings_exchange() {
    with_net(1, 2, |w, net| {
        let (a, b) = (net.ring_id(0, 0), net.ring_id(0, 1));
        let node = link_net::shared_node(net, a, b).unwrap();
        // Each ring 1 mm longer than its wire's rest allows when straight.
        let wire = w.ring_loops()[0].rest;
        let half = 0.25 * wire + 0.0005;
        let place = |w: &mut World<'_>, i: u32, x: f64, y: f64| {
            w.edit_node(i as usize, |n| n.pos = Vec3::new(x, y, 0.0))
                .unwrap();
        };
        place(w, net.side_node(a, WEST), -half, 0.0);
        place(w, node, half, 0.0);
        place(w, net.side_node(b, EAST), 3.0 * half, 0.0);
        for (ring, x) in [(a, 0.0), (b, 2.0 * half)] {
            place(w, net.side_node(ring, NORTH), x, 0.001);
            place(w, net.side_node(ring, SOUTH), x, -0.001);
        }
        w.prepare().unwrap();
        let loops = w.ring_loops();
        let t_wire = loops[0].tension();
        let t_pull = loops[1].tension();
        assert!(t_wire > 1e3, "the wire is taut: {t_wire} N");
        let pull = 2.0 * t_wire + 2.0 * t_pull;
        let fa = link_net::ring_force_on(w, net, a, node);
        let fb = link_net::ring_force_on(w, net, b, node);
        assert!((fa + fb).length() < 1e-9 * pull, "{fa:?} against {fb:?}");
        let reading = link_net::link_force(w, net, a, b);
        // The N and S nodes 1 mm off a 0.24 m strand tilt it by 4e-3 rad: cos is 1 − 1e-5.
        assert!(
            (reading / pull - 1.0).abs() < 1e-4,
            "{reading} N against {pull} N"
        );
        assert_eq!(link_net::link_force(w, net, a, a), 0.0);
    });
}

/// The bead-ring builder refuses a link ring by name (a link net is `add_link_net`'s).
#[test]
fn the_bead_net_builder_refuses_a_link_ring() {
    let mut st = VecStorage::new(Capacity {
        nodes: 64,
        bonds: 64,
        walls: 0,
        shapes: 64,
        pairs: 64,
    });
    let mut w = World::new(st.buffers(), Params::new(1e-6)).unwrap();
    let ring = RingParams {
        model: ringnet_core::model::RingModel::Link,
        ..RingParams::default()
    };
    let p = NetParams::default();
    let e = ringnet_core::model::net::add_net(&mut w, Vec3::ZERO, &Axes::WORLD, &p, &ring, 0, 0);
    match e {
        Err(ringnet_core::Error::InvalidParameter { name, .. }) => assert_eq!(name, "ring.model"),
        other => panic!("{other:?}"),
    }
    assert_eq!(w.node_count(), 0, "nothing was built");
}
