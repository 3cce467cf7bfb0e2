//! The calibrated link ring in an impact: the peer net (28 rings, 4 × 7 at 0.25 m pitch, the
//! four corner rings held at their outer corner, a 0.6 m granite sphere striking its middle
//! at 8 m/s, `../shared/peers/`) built of fine rings (the shipped N = 36 hinged ring) and of
//! link rings with sliding loops, through the same 0.35 s. Not a calibration: nothing here
//! was fitted to the impact.
//!
//! How the sphere touches the link net matters, so the link net runs five ways
//! ([`LinkContact`]): with capsules along the loop segments (when a loop pulls straight its
//! two strands close onto one line, capsules of one ring that share no node lie along each
//! other, and their contacts create energy), the same with each ring's capsules in a contact
//! group of their own (`Bond::group`: they never touch each other; strands of neighbouring
//! rings still do), the same with all the net's capsules in one group (only the sphere
//! touches them: the rings are joined at their shared nodes), and with each node a contact
//! sphere of the wire's capsule radius instead, with the peer's friction and without it
//! (the sphere then falls through between the nodes: it is held by friction, not by the
//! net's geometry). The loops are the core's ring loops, breaking at their cap.

use crate::law::LinkLaw;
use crate::ring_loop::{add_loops, ring_loop, set_time_step, LoopPieces};
use anyhow::Result;
use ringnet_core::bond::MeshWireParams;
use ringnet_core::demo::CornerHeldNet;
use ringnet_core::model::link_shape::{self, LinkShape};
use ringnet_core::model::RingParams;
use ringnet_core::ring_loop::RingLoopStorage;
use ringnet_core::storage::Capacity;
use ringnet_core::{flags, BondSpec, Motion, Node, Params, Real, Vec3, VecStorage, World};
use std::collections::BTreeMap;
use std::f64::consts::{FRAC_1_SQRT_2, PI};
use std::time::Instant;

/// Rows, columns and pitch of the peer net, m.
const ROWS: i32 = 4;
const COLUMNS: i32 = 7;
const PITCH: Real = 0.25;
/// Simulated time, s, and the impact speed the time step covers, m/s.
const DURATION_S: Real = 0.35;
const CONTACT_SPEED_MPS: Real = 10.0;

/// What an impact run measured.
#[derive(Clone, Copy, Debug)]
pub struct Impact {
    pub nodes: usize,
    pub dt: Real,
    pub wall_s: Real,
    /// Deepest travel of the sphere into the net, m, and when, s.
    pub depth: Real,
    pub depth_t: Real,
    /// The sphere's speed at the end (up: rebound), m/s.
    pub end_speed_up: Real,
    /// Bonds and ring loops broken by the end.
    pub broken: u32,
    /// Energy the contacts created, J, and how far the energy balance drifted (without the
    /// loops' strain energy, which is the applied forces' boundary work), J.
    pub created: Real,
    pub drift: Real,
}

/// Runs the peer impact on fine rings and on link rings; prints them.
pub fn compare(ring: &RingParams, law: &LinkLaw, shape: &LinkShape) -> Result<()> {
    let peer = CornerHeldNet::peer(*ring);
    let fine = run(peer.capacity(), |w| {
        peer.build(w)?;
        Ok(Vec::new())
    })?;
    let link = |contact| {
        run(link_capacity(), |w| {
            build_link_net(w, ring, (law, shape), &peer, contact)
        })
    };
    let runs = [
        ("fine N = 36 hinged", fine),
        ("link rings, capsules", link(LinkContact::Capsules)?),
        (
            "link rings, capsules grouped by ring",
            link(LinkContact::GroupedCapsules)?,
        ),
        (
            "link rings, capsules in one group",
            link(LinkContact::NetCapsules)?,
        ),
        ("link rings, node spheres", link(LinkContact::NodeSpheres)?),
        (
            "link rings, frictionless node spheres",
            link(LinkContact::FrictionlessNodeSpheres)?,
        ),
    ];
    println!("\npeer net impact (28 rings, 0.6 m sphere at 8 m/s, 0.35 s, one thread):");
    for (name, r) in runs {
        println!(
            "  {name}: {} nodes, dt {:.1} µs, {:.2} s wall (real-time factor {:.3}); deepest \
             {:.3} m at {:.4} s ({:+.1} % and {:+.1} % on fine); end speed {:+.2} m/s up; {} \
             bonds and loops broken; contacts created {:.1} J, balance drift {:.1} J",
            r.nodes,
            r.dt * 1e6,
            r.wall_s,
            DURATION_S / r.wall_s,
            r.depth,
            r.depth_t,
            100.0 * (r.depth / fine.depth - 1.0),
            100.0 * (r.depth_t / fine.depth_t - 1.0),
            r.end_speed_up,
            r.broken,
            r.created,
            r.drift
        );
    }
    Ok(())
}

/// Builds a model with `build` (which returns the model's loops), steps it at the stability
/// estimate for [`DURATION_S`] and measures the sphere (the last node).
fn run(
    cap: Capacity,
    build: impl FnOnce(&mut World<'_>) -> ringnet_core::Result<Vec<LoopPieces>>,
) -> Result<Impact> {
    let mut storage = VecStorage::new(cap);
    // A ring's loop, its two diameters and its shape element.
    let mut loop_storage = RingLoopStorage::new(4 * (ROWS * COLUMNS) as usize);
    let mut p = Params::new(1e-6);
    p.max_contact_speed = CONTACT_SPEED_MPS;
    let mut w = World::new(storage.buffers(), p)?;
    w.attach_ring_loops(loop_storage.buffers())?;
    let loops = build(&mut w)?;
    add_loops(&mut w, &loops)?;
    p.dt = set_time_step(&mut w, p)?;
    let ball = w.node_count() - 1;
    let z0 = w.position(ball).z;
    let steps = (DURATION_S / p.dt).round() as u64;
    let (mut depth, mut depth_t) = (0.0, 0.0);
    let balance = w.energy().balance();
    let start = Instant::now();
    for _ in 0..steps {
        w.step()?;
        let travel = z0 - w.position(ball).z;
        if travel > depth {
            (depth, depth_t) = (travel, w.time());
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    let e = w.energy();
    Ok(Impact {
        nodes: w.node_count(),
        dt: p.dt,
        wall_s,
        depth,
        depth_t,
        end_speed_up: w.velocity(ball).z,
        broken: w.bonds_broken() + w.ring_loops().iter().filter(|l| l.is_broken()).count() as u32,
        created: e.created_contact,
        drift: e.balance() - balance,
    })
}

/// How the sphere touches the link net.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinkContact {
    /// Capsules of the wire's radius along the loop segments (stiffness-free bonds); one
    /// ring's capsules touch each other.
    Capsules,
    /// The same, each ring's capsules in a contact group of their own (they never touch
    /// each other; other rings' and the sphere they do).
    GroupedCapsules,
    /// The same, all the net's capsules in one group: only the sphere touches them (rings
    /// are joined at their shared link nodes, so ring–ring contact holds nothing the links
    /// do not).
    NetCapsules,
    /// Each node a sphere of the wire's capsule radius, with the peer's friction.
    NodeSpheres,
    /// The same without friction (net and sphere).
    FrictionlessNodeSpheres,
}

/// Capacity of the link net: 5 nodes a ring at most, its capsules, every node a contact
/// shape at most once.
fn link_capacity() -> Capacity {
    let rings = (ROWS * COLUMNS) as usize;
    let nodes = 5 * rings + 1;
    let bonds = rings * 5;
    Capacity {
        nodes,
        bonds,
        walls: 0,
        shapes: nodes + 5 * rings,
        pairs: 64 * nodes,
    }
}

/// Builds the link net of the peer model and its sphere into `w` (empty): link nodes on the
/// half-pitch lattice (shared where two rings hook), a corner ring's fifth node held where
/// the fine ring is held (its wire circle at 45° to the net's outer corner), each ring's
/// loop through its nodes in order round it, its bending law on its two diameters, its shape
/// coupling ([`ringnet_core::model::link_shape`]), and the contact shapes `contact` says.
fn build_link_net(
    w: &mut World<'_>,
    ring: &RingParams,
    (law, shape): (&LinkLaw, &LinkShape),
    peer: &CornerHeldNet,
    contact: LinkContact,
) -> ringnet_core::Result<Vec<LoopPieces>> {
    let (mut net, mut ball) = (
        peer.net_material,
        peer.ball_material.unwrap_or(peer.net_material),
    );
    if contact == LinkContact::FrictionlessNodeSpheres {
        (net.friction, ball.friction) = (0.0, 0.0);
    }
    let net_material = w.add_material(net)?;
    let ball_material = w.add_material(ball)?;
    let capsules = matches!(
        contact,
        LinkContact::Capsules | LinkContact::GroupedCapsules | LinkContact::NetCapsules
    );
    let c = ring.capsule_radius();
    let ring_mass = ring.linear_density() * PI * ring.diameter_m;
    let mut lattice: BTreeMap<(i32, i32), u32> = BTreeMap::new();
    let mut mass: BTreeMap<u32, Real> = BTreeMap::new();
    let mut loops = Vec::new();
    let mut bending = Vec::new();
    let mut shapes = Vec::new();
    let node = |w: &mut World<'_>, pos: Vec3, held: bool| {
        let mut n = Node::new(pos, c, 1.0, 1.0).with_material(net_material);
        if !capsules {
            n.flags |= flags::SPHERE;
        }
        if held {
            n.motion = Motion::Fixed;
        }
        w.add_node(n)
    };
    for r in 0..ROWS {
        for col in 0..COLUMNS {
            let (cx, cy) = (2 * col, 2 * r);
            let centre = Vec3::new(col as Real * PITCH, r as Real * PITCH, 0.0);
            // E, N, W, S: a link node where a neighbour is, an edge node (no wrap) where not.
            let mut round: Vec<(u32, Real, bool)> = Vec::new();
            for (dx, dy) in [(1, 0), (0, 1), (-1, 0), (0, -1)] {
                let key = (cx + dx, cy + dy);
                let id = match lattice.get(&key) {
                    Some(&id) => id,
                    None => {
                        let pos = centre + Vec3::new(dx as Real, dy as Real, 0.0) * (0.5 * PITCH);
                        let id = node(w, pos, false)?;
                        lattice.insert(key, id);
                        id
                    }
                };
                let (nr, nc) = (r + dy, col + dx);
                let linked = (0..ROWS).contains(&nr) && (0..COLUMNS).contains(&nc);
                round.push((id, if linked { law.link_loss } else { 0.0 }, linked));
            }
            let diameters = [(round[0], round[2]), (round[1], round[3])];
            shapes.push([round[0].0, round[1].0, round[2].0, round[3].0]);
            // A corner ring's held node, between the two edge nodes on its outer side; it
            // holds the wire as a link does.
            let corner = match (r, col) {
                (0, 0) => Some((-1, -1)),
                (0, c) if c == COLUMNS - 1 => Some((1, -1)),
                (r, 0) if r == ROWS - 1 => Some((-1, 1)),
                (r, c) if r == ROWS - 1 && c == COLUMNS - 1 => Some((1, 1)),
                _ => None,
            };
            if let Some((sx, sy)) = corner {
                let arm = 0.5 * ring.diameter_m * FRAC_1_SQRT_2;
                let pos = centre + Vec3::new(sx as Real * arm, sy as Real * arm, 0.0);
                let id = node(w, pos, true)?;
                // Round the ring E(0), N(1), W(2), S(3): the corner between its x and y side.
                let (ix, iy) = (if sx > 0 { 0 } else { 2 }, if sy > 0 { 1 } else { 3 });
                let at = if (ix + 1) % 4 == iy { ix + 1 } else { iy + 1 };
                round.insert(at, (id, law.link_loss, true));
            }
            for &(id, _, _) in &round {
                *mass.entry(id).or_insert(0.0) += ring_mass / round.len() as Real;
            }
            loops.push(ring_loop(law, &round)?);
            bending.extend(diameters);
            if capsules {
                for k in 0..round.len() {
                    let (a, b) = (round[k].0, round[(k + 1) % round.len()].0);
                    let wire = BondSpec::MeshWire(MeshWireParams::contact_only());
                    let i = w.add_bond(a, b, wire, c, net_material)?;
                    match contact {
                        LinkContact::GroupedCapsules => {
                            w.bonds_mut()[i as usize].group = loops.len() as u32
                        }
                        LinkContact::NetCapsules => w.bonds_mut()[i as usize].group = 1,
                        _ => {}
                    }
                }
            }
        }
    }
    crate::rig::add_bending(w, law, &bending)?;
    for nodes in shapes {
        link_shape::add_ring_shape(w, shape, nodes)?;
    }
    for (&id, &m) in &mass {
        w.edit_node(id as usize, |n| {
            n.mass = m;
            n.inertia = m * 0.01;
        })?;
    }
    // The sphere 1 mm above the wire.
    ringnet_examples::add_peer_sphere(w, peer, (ROWS, COLUMNS, PITCH), c + 0.001, ball_material)?;
    Ok(loops)
}
