//! The benchmark models: a ring chain, the peers' ring net, a sphere pack and a large net
//! under a granular block.

use anyhow::Result;
use ringnet_core::demo::CornerHeldNet;
use ringnet_core::model::net::add_net;
use ringnet_core::model::{Axes, NetParams, RingLaw, RingParams};
use ringnet_core::{Capacity, Material, Motion, Vec3, World};

use crate::experiments::core_err;

/// A vertical chain of `rings` linked rings (5 % slack, so the links engage at once) hanging
/// from its top ring's top node under gravity; `capsules` switches wire contact on.
pub(super) fn ring_chain(w: &mut World<'_>, rings: u32, capsules: bool) -> Result<()> {
    w.add_material(Material::hertz(2.1e11, 0.3, 0.2, 0.6))
        .map_err(core_err)?;
    // SPEC §3's elastic beam at 24 nodes: the bond cost the benchmarks follow.
    let ring = RingParams {
        nodes: 24,
        law: RingLaw::Elastic,
        ..RingParams::default()
    };
    let net = NetParams {
        rows: rings,
        columns: 1,
        slack: 0.05,
        ..NetParams::default()
    };
    let idx = add_net(w, Vec3::ZERO, &Axes::WORLD, &net, &ring, 0, 0).map_err(core_err)?;
    // Node N/4 is at φ = 90°: the top of the top ring.
    let top = idx.ring(rings - 1);
    w.edit_node((top.first_node + ring.nodes / 4) as usize, |n| {
        n.motion = Motion::Pinned
    })
    .map_err(core_err)?;
    if !capsules {
        for b in w.bonds_mut() {
            b.capsule_radius = 0.0;
        }
    }
    let mut p = *w.params();
    p.gravity = Vec3::new(0.0, -9.81, 0.0);
    p.global_damping = 2.0;
    w.set_params(p);
    Ok(())
}

/// The peer benchmark model of `../shared/peers/` (Yade, LAMMPS): the core's peer net
/// ([`CornerHeldNet::peer`]: 28 rings in a 4 × 7 net, the four corner rings held by their node
/// nearest the net's corner, a 0.6 m granite sphere 1 mm above the centre moving at 8 m/s
/// into the net, gravity on) of `n`-node elastic rings (the peers' rings are elastic), with
/// calibrated steel bonds (E = 160 GPa, r_b = 2 mm) and lumped wire mass (the peers'
/// `--mass wire`).
pub(super) fn peer_net(n: u32) -> CornerHeldNet {
    CornerHeldNet::peer(RingParams {
        nodes: n,
        law: RingLaw::Elastic,
        ..RingParams::default()
    })
}

/// Builds [`peer_net`]`(n)`.
pub(super) fn peer_model(w: &mut World<'_>, n: u32) -> Result<()> {
    peer_net(n).build(w).map_err(core_err)?;
    let mut p = *w.params();
    p.max_contact_speed = 10.0;
    w.set_params(p);
    Ok(())
}

/// A cubic packing of 10 × 10 × 10 steel spheres (10 mm radius) pressed 0.2 µm into each other
/// (about their overlap under the pack's own weight) on a steel plane under gravity: about
/// 2,800 touching contacts, no bonds.
pub(super) fn sphere_pack(w: &mut World<'_>) -> Result<()> {
    let steel = w
        .add_material(Material::hertz(2.1e11, 0.3, 0.3, 0.6))
        .map_err(core_err)?;
    w.add_wall(ringnet_core::Wall::plane(Vec3::ZERO, Vec3::Z).with_material(steel))
        .map_err(core_err)?;
    let r = 0.01;
    let pitch = 2.0 * r - 2e-7;
    for i in 0..10 {
        for j in 0..10 {
            for k in 0..10 {
                let pos = Vec3::new(
                    i as f64 * pitch,
                    j as f64 * pitch,
                    r - 1e-7 + k as f64 * pitch,
                );
                w.add_node(ringnet_core::Node::sphere(pos, r, 7850.0).with_material(steel))
                    .map_err(core_err)?;
            }
        }
    }
    let mut p = *w.params();
    p.max_contact_speed = 1.0;
    p.skin = 0.001;
    w.set_params(p);
    Ok(())
}

/// Rings a side of the large net.
const LARGE_NET_RINGS: u32 = 20;
/// Spheres of the granular block on the large net: columns × rows × layers.
const LARGE_NET_BLOCK: (u32, u32, u32) = (50, 50, 4);

pub(super) fn large_net_capacity() -> Capacity {
    let ring_nodes = (LARGE_NET_RINGS * LARGE_NET_RINGS * 12) as usize;
    let (a, b, c) = LARGE_NET_BLOCK;
    let nodes = ring_nodes + (a * b * c) as usize;
    Capacity {
        nodes,
        bonds: ring_nodes,
        walls: 0,
        shapes: nodes,
        pairs: 12 * nodes,
    }
}

/// A 20 × 20 ring net (12 nodes a ring, the peer model's rings and pitch, the four corner
/// rings held) under a block of 10,000 granite spheres (r = 5 cm, 50 × 50 × 4, pressed
/// 0.2 µm into each other, so ~27,000 contacts touch from the start) released 5 mm above
/// the net: the cost of a big model, bonds and granular contacts together.
pub(super) fn large_net(w: &mut World<'_>) -> Result<()> {
    let steel = w
        .add_material(Material::hertz(1.6e11, 0.3, 0.3, 0.6))
        .map_err(core_err)?;
    let granite = w
        .add_material(Material::hertz(5.0e10, 0.25, 0.5, 0.6))
        .map_err(core_err)?;
    let ring = RingParams {
        nodes: 12,
        law: RingLaw::Elastic,
        ..RingParams::default()
    };
    let side = LARGE_NET_RINGS;
    let net = NetParams {
        rows: side,
        columns: side,
        column_pitch_m: 0.25,
        slack: 1.0 - 0.25 / 0.3,
    };
    let idx = add_net(w, Vec3::ZERO, &Axes::WORLD, &net, &ring, steel, 0).map_err(core_err)?;
    for (row, col) in [(0, 0), (0, side - 1), (side - 1, 0), (side - 1, side - 1)] {
        let r = idx.ring(idx.ring_id(row, col));
        for k in 0..ring.nodes {
            w.edit_node((r.first_node + k) as usize, |n| n.motion = Motion::Fixed)
                .map_err(core_err)?;
        }
    }
    let (lo, hi) = (idx.center(0, 0), idx.center(side - 1, side - 1));
    let r = 0.05;
    let pitch = 2.0 * r - 2e-7;
    let (nx, ny, nz) = LARGE_NET_BLOCK;
    let span = Vec3::new(nx as f64 - 1.0, ny as f64 - 1.0, 0.0) * pitch;
    let corner = (lo + hi) * 0.5 - span * 0.5
        + Vec3::new(0.0, 0.0, r + ring.saddle_m + ring.capsule_radius() + 0.005);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let pos = corner + Vec3::new(i as f64, j as f64, k as f64) * pitch;
                w.add_node(ringnet_core::Node::sphere(pos, r, 2650.0).with_material(granite))
                    .map_err(core_err)?;
            }
        }
    }
    let mut p = *w.params();
    p.max_contact_speed = 2.0;
    w.set_params(p);
    Ok(())
}
