//! A feasibility measurement for issue 19's next formulation: rings as shared link nodes.
//!
//! The peer net (28 rings, 4 × 7 at 0.25 m pitch, the four corner rings held at their outer
//! corner, a 0.6 m granite sphere striking its middle at 8 m/s) built two ways and run
//! through the same 0.35 s:
//!
//! * **fine**: the benchmark's 24-node elastic rings with wire-on-wire contact
//!   ([`CornerHeldNet::peer`]);
//! * **link nodes**: each ring is four nodes where it hooks its neighbours (E, N, W, S; a
//!   node where two rings hook is shared by both, a ring without a neighbour on a side keeps
//!   an edge node there, and a corner ring a fifth node at its held corner), joined by
//!   tension-only chords (four quarter chords round the ring and its two diameters) with the
//!   ring's calibrated section (E_b = 160 GPa, r_b = 2 mm, SPEC §4), the ring's wire mass
//!   shared out over its nodes. Rings pass their load through the shared node, so there is no
//!   ring–ring contact; the sphere touches the chords' capsules.
//!
//! The chords are not calibrated (no bending domain: a chord is as stiff as the straightened
//! wire from the start). What this measures is the formulation's cost: the time step the
//! stability estimate allows, the wall time per step and the real-time factor, beside the
//! fine net's in the same run, with the step allowed at zero impact speed (for a Hertz
//! contact that is the bonds' own bound, so a reader sees whether the bonds or the sphere's
//! impact bound the step) and the contact pairs the run ends with. A third net is the link
//! one with a linear contact, which takes the impact speed out of the bound. It also prints how far and when the sphere pushed each net, so a reader can see
//! that the coarse net does stop the sphere (its figures are not a validation).
//!
//! ```sh
//! cargo run --release -p ringnet-examples --example link_node_net
//! ```

use ringnet_core::bond::MeshWireParams;
use ringnet_core::demo::CornerHeldNet;
use ringnet_core::model::{RingLaw, RingParams};
use ringnet_core::storage::Capacity;
use ringnet_core::{BondSpec, Motion, Node, Params, Real, Vec3, VecStorage, World};
use std::collections::BTreeMap;
use std::time::Instant;

/// Rows and columns of rings, and their pitch (m): the peer net.
const ROWS: i32 = 4;
const COLUMNS: i32 = 7;
const PITCH: Real = 0.25;
/// Simulated time of each run, s.
const DURATION_S: Real = 0.35;
/// Repeats of the (fast) link-node runs, for a median.
const REPEATS: usize = 5;
/// The linear pair stiffness of the variant without the Hertz contact bound, N/m (the
/// octagon tier's soft setting, docs/barrier-model.md; not calibrated).
const LINEAR_CONTACT_N_PER_M: Real = 1e7;

fn main() -> Result<(), ringnet_core::Error> {
    let ring = RingParams {
        nodes: 24,
        law: RingLaw::Elastic,
        ..RingParams::default()
    };
    let fine_net = CornerHeldNet::peer(ring);
    let fine = run("fine, 24-node rings", fine_net.capacity(), |w| {
        fine_net.build(w)
    })?;
    // The link net with the peer's Hertz contact, then with a linear one; the medians of
    // each, and whether every repeat gave the same bits.
    let mut summaries = Vec::new();
    for (name, linear_contact) in [
        ("link nodes", 0.0),
        ("link nodes, linear contact 1e7 N/m", LINEAR_CONTACT_N_PER_M),
    ] {
        let mut runs = Vec::new();
        for _ in 0..REPEATS {
            runs.push(run(name, link_capacity(), |w| {
                build_link_net(w, &ring, &fine_net, linear_contact)
            })?);
        }
        let median = median_of(&mut runs);
        let same_bits = runs.iter().all(|r| r.digest == median.digest);
        summaries.push((name, median, same_bits));
    }
    println!();
    for (name, m, same_bits) in summaries {
        println!(
            "{name} over fine (median of {REPEATS} runs): {:.1}× the time step, \
             {:.1}× the real-time factor ({:.2}); the digests all equal: {same_bits}",
            m.dt / fine.dt,
            m.realtime / fine.realtime,
            m.realtime,
        );
    }
    Ok(())
}

/// The median run by wall time (sorts `runs`).
fn median_of(runs: &mut [Measured]) -> Measured {
    runs.sort_by(|a, b| a.wall_s.total_cmp(&b.wall_s));
    runs[runs.len() / 2]
}

/// What one run measured.
#[derive(Clone, Copy)]
struct Measured {
    dt: Real,
    wall_s: Real,
    realtime: Real,
    digest: u64,
}

/// Builds a model with `build`, sets the time step to the stability estimate and runs it
/// for [`DURATION_S`], printing its figures.
fn run(
    name: &str,
    cap: Capacity,
    build: impl FnOnce(&mut World<'_>) -> Result<(), ringnet_core::Error>,
) -> Result<Measured, ringnet_core::Error> {
    let mut storage = VecStorage::new(cap);
    let mut world = World::new(storage.buffers(), Params::new(1e-6))?;
    build(&mut world)?;
    let mut p = *world.params();
    // The bound at zero impact speed (a Hertz contact then adds no stiffness, a linear one
    // does), then the bound with the sphere's impact at 10 m/s, which is the step used.
    p.max_contact_speed = 0.0;
    world.set_params(p);
    let dt_at_rest = world.critical_dt();
    p.max_contact_speed = 10.0;
    world.set_params(p);
    let dt = world.critical_dt();
    p.dt = dt;
    world.set_params(p);
    world.prepare()?;
    let ball = world.node_count() - 1;
    let z0 = world.position(ball).z;
    let steps = (DURATION_S / dt).round() as u32;
    let (mut deepest, mut deepest_t) = (0.0, 0.0);
    let start = Instant::now();
    for _ in 0..steps {
        world.step()?;
        let travel = z0 - world.position(ball).z;
        if travel > deepest {
            (deepest, deepest_t) = (travel, world.time());
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    let realtime = world.time() / wall_s;
    println!(
        "{name}: {} nodes, {} bonds, dt {:.1} µs, {steps} steps in {wall_s:.3} s \
         ({:.2} µs a step), real-time factor {realtime:.2}; at zero impact speed dt \
         {:.1} µs; {} contact pairs at the end; the sphere pushed the net {deepest:.3} m at \
         {deepest_t:.4} s; digest {:#018x}",
        world.node_count(),
        world.bonds().len(),
        dt * 1e6,
        wall_s / steps as Real * 1e6,
        dt_at_rest * 1e6,
        world.pairs().len(),
        world.digest()
    );
    Ok(Measured {
        dt,
        wall_s,
        realtime,
        digest: world.digest(),
    })
}

/// Capacity of the link-node net (ample: 5 nodes and 7 chords a ring at most).
fn link_capacity() -> Capacity {
    let rings = (ROWS * COLUMNS) as usize;
    let nodes = 5 * rings + 1;
    Capacity {
        nodes,
        bonds: 7 * rings,
        walls: 0,
        shapes: 7 * rings + 1,
        // Every pair of shapes (the chords of a flat net all lie near each other).
        pairs: (7 * rings + 1) * (7 * rings + 2) / 2,
    }
}

/// Builds the link-node net of the peer model, and the peer's sphere, into `w` (empty), with
/// the peer's Hertz contact or, if `linear_contact` (N/m) is above 0, a linear one.
fn build_link_net(
    w: &mut World<'_>,
    ring: &RingParams,
    peer: &CornerHeldNet,
    linear_contact: Real,
) -> Result<(), ringnet_core::Error> {
    let net = peer.net_material.with_linear_pair_stiffness(linear_contact);
    let ball = peer.ball_material.unwrap_or(peer.net_material);
    let net_material = w.add_material(net)?;
    let ball_material = w.add_material(ball.with_linear_pair_stiffness(linear_contact))?;
    // The chords: the ring's calibrated section, elastic (yield far above any load here).
    let chord = MeshWireParams {
        young: ring.bond_young_pa,
        radius: ring.bond_radius_m,
        strands: 1.0,
        yield_force: 1e7,
        hardening_ratio: 0.0,
        plateau_force: 1e7,
        bending_scale: 0.0,
        damping_ratio: 0.02,
    };
    let wire_area =
        ring.windings as Real * core::f64::consts::PI * 0.25 * ring.wire_diameter_m.powi(2);
    let ring_mass = wire_area * core::f64::consts::PI * ring.diameter_m * ring.density_kg_m3;
    let half = 0.5 * PITCH;
    // Node positions on a half-pitch lattice: ring (r, c) is centred on (2c, 2r); its link
    // points are the four lattice neighbours of its centre.
    let mut lattice: BTreeMap<(i32, i32), u32> = BTreeMap::new();
    let mut mass: BTreeMap<u32, Real> = BTreeMap::new();
    let corner = |r: i32, c: i32| -> Option<(i32, i32)> {
        match (r, c) {
            (0, 0) => Some((-1, -1)),
            (0, c) if c == COLUMNS - 1 => Some((1, -1)),
            (r, 0) if r == ROWS - 1 => Some((-1, 1)),
            (r, c) if r == ROWS - 1 && c == COLUMNS - 1 => Some((1, 1)),
            _ => None,
        }
    };
    let capsule = ring.capsule_radius();
    for r in 0..ROWS {
        for c in 0..COLUMNS {
            let (cx, cy) = (2 * c, 2 * r);
            let mut ids = Vec::new();
            // E, N, W, S, in order round the ring.
            for (dx, dy) in [(1, 0), (0, 1), (-1, 0), (0, -1)] {
                let key = (cx + dx, cy + dy);
                let id = match lattice.get(&key) {
                    Some(&id) => id,
                    None => {
                        let pos = Vec3::new(key.0 as Real * half, key.1 as Real * half, 0.0);
                        let id = w.add_node(
                            Node::new(pos, capsule, 1.0, 1.0).with_material(net_material),
                        )?;
                        lattice.insert(key, id);
                        id
                    }
                };
                ids.push(id);
            }
            // The held corner: a fifth node between the two edge nodes it replaces the chord
            // of (the corner at 45° on the ring's link circle).
            let mut round: Vec<u32> = ids.clone();
            if let Some((sx, sy)) = corner(r, c) {
                let s = half * core::f64::consts::FRAC_1_SQRT_2;
                let pos = Vec3::new(
                    cx as Real * half + sx as Real * s,
                    cy as Real * half + sy as Real * s,
                    0.0,
                );
                let mut n = Node::new(pos, capsule, 1.0, 1.0).with_material(net_material);
                n.motion = Motion::Fixed;
                let id = w.add_node(n)?;
                // Insert it between the edge nodes on its side (E/W by sx, N/S by sy).
                let (i_x, i_y) = (if sx > 0 { 0 } else { 2 }, if sy > 0 { 1 } else { 3 });
                let at = if (i_x + 1) % 4 == i_y {
                    i_x + 1
                } else {
                    i_y + 1
                };
                round.insert(at, id);
            }
            let share = ring_mass / round.len() as Real;
            for &id in &round {
                *mass.entry(id).or_insert(0.0) += share;
            }
            for k in 0..round.len() {
                let (a, b) = (round[k], round[(k + 1) % round.len()]);
                w.add_bond(a, b, BondSpec::MeshWire(chord), capsule, net_material)?;
            }
            // The two diameters carry the ring's load straight across it.
            for (a, b) in [(ids[0], ids[2]), (ids[1], ids[3])] {
                w.add_bond(a, b, BondSpec::MeshWire(chord), capsule, net_material)?;
            }
        }
    }
    let chord_len = half * core::f64::consts::SQRT_2;
    for (&id, &m) in &mass {
        w.edit_node(id as usize, |n| {
            n.mass = m;
            n.inertia = m * chord_len * chord_len / 12.0;
        })?;
    }
    // The peer's sphere 1 mm above the chords.
    let net = (ROWS, COLUMNS, PITCH);
    ringnet_examples::add_peer_sphere(w, peer, net, capsule + 0.001, ball_material)?;
    Ok(())
}
