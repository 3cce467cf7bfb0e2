//! `ringnet bench`: fixed benchmark models, timed over repeats; prints medians.
//!
//! * `ring_chain_bonds`: a vertical chain of 40 interlocked 24-node rings (960 beam bonds)
//!   with its contact capsules switched off, falling under gravity: the cost of a beam-bond
//!   step (node integration included, which is per node = per bond here).
//! * `ring_chain_contacts`: the same chain with its capsules on, hanging from its top ring.
//! * `sphere_pack`: 1000 steel spheres in a cubic packing on a plane, ~1,000 touching
//!   contacts and no bonds: step time over active contacts is the cost of an active contact
//!   step (node integration and broad phase included: an upper bound).
//! * `peer_n12`, `peer_n24`, `peer_n36`: the peer benchmark model of `../shared/peers/`
//!   (4 × 7 net, corners held, 0.6 m granite sphere at 8 m/s), 20,000 steps from the start.
//! * `rockfall_test2`: the full barrier model of test 2 (net, rope, shackles, hoops) in its
//!   settle phase.
//!
//! Every scenario first runs a warm-up (0.15 s simulated for the chains, so that every link
//! has engaged; 0.01 s for the barrier); then `repeats` timed runs of `steps` steps each, from the same warmed-up state
//! (the digest printed is that of the state after one timed run, identical across repeats).

use crate::parallel::Pool;
use anyhow::Result;
use ringnet_core::model::flume::{self, capacity, RockfallParams};
use ringnet_core::model::net::add_net;
use ringnet_core::model::{Axes, NetParams, RingParams};
use ringnet_core::VecStorage;
use ringnet_core::{Capacity, Material, Motion, Params, Vec3, World};
use serde::Serialize;
use std::time::Instant;

/// One benchmark result (medians over repeats).
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    /// Scenario name.
    pub scenario: String,
    /// Threads of the step stages.
    pub threads: usize,
    /// Steps per second.
    pub steps_per_s: f64,
    /// Simulated seconds per wall second.
    pub realtime_factor: f64,
    /// Node-steps per second.
    pub node_steps_per_s: f64,
    /// Bond-steps per second.
    pub bond_steps_per_s: f64,
    /// Active-contact-steps per second.
    pub contact_steps_per_s: f64,
    /// (Bonds + active contacts)-steps per second.
    pub interaction_steps_per_s: f64,
    /// Nanoseconds per step.
    pub ns_per_step: f64,
    /// Mean touching contacts during the timed steps.
    pub active_contacts: f64,
    /// Peak resident set size of the process so far, bytes (Linux; 0 elsewhere).
    pub peak_rss_bytes: u64,
    /// State digest after one timed run.
    pub digest: String,
}

fn peak_rss() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|v| v.parse::<u64>().ok())
            })
        })
        .map(|kb| kb * 1024)
        .unwrap_or(0)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Times `steps` steps `repeats` times on copies of a warmed-up world built by `build`.
fn time_world(
    name: &str,
    cap: Capacity,
    build: &dyn Fn(&mut World<'_>) -> Result<()>,
    warmup_s: f64,
    steps: u32,
    opts: &BenchOptions,
) -> Result<BenchResult> {
    let (repeats, pool) = (opts.repeats, &opts.pool);
    let mut secs = Vec::new();
    let mut contacts = Vec::new();
    let mut digest = 0;
    let (mut nodes, mut bonds, mut dt) = (0, 0, 0.0);
    for _ in 0..repeats {
        let mut storage = VecStorage::new(cap);
        let mut w = World::new(storage.buffers(), Params::new(1.0))
            .map_err(super::experiments::core_err)?;
        build(&mut w)?;
        let mut p = *w.params();
        p.dt = w.critical_dt();
        w.set_params(p);
        w.prepare().map_err(super::experiments::core_err)?;
        w.run_with((warmup_s / p.dt).ceil() as u32, pool)
            .map_err(super::experiments::core_err)?;
        let mut active = 0u64;
        let t = Instant::now();
        for _ in 0..steps {
            active += w
                .step_with(pool)
                .map_err(super::experiments::core_err)?
                .active_contacts as u64;
        }
        secs.push(t.elapsed().as_secs_f64());
        contacts.push(active as f64 / steps as f64);
        digest = w.digest();
        nodes = w.node_count();
        bonds = w.bonds().iter().filter(|b| !b.broken).count();
        dt = p.dt;
    }
    let s = median(secs);
    let c = median(contacts);
    let sps = steps as f64 / s;
    Ok(BenchResult {
        scenario: name.to_string(),
        threads: pool.threads(),
        steps_per_s: sps,
        realtime_factor: sps * dt,
        node_steps_per_s: sps * nodes as f64,
        bond_steps_per_s: sps * bonds as f64,
        contact_steps_per_s: sps * c,
        interaction_steps_per_s: sps * (bonds as f64 + c),
        ns_per_step: 1e9 / sps,
        active_contacts: c,
        peak_rss_bytes: peak_rss(),
        digest: format!("{digest:#018x}"),
    })
}

/// A vertical chain of `rings` linked rings (5 % slack, so the links engage at once) hanging
/// from its top ring's top node under gravity; `capsules` switches wire contact on.
fn ring_chain(w: &mut World<'_>, rings: u32, capsules: bool) -> Result<()> {
    w.add_material(Material::hertz(2.1e11, 0.3, 0.2, 0.6))
        .map_err(super::experiments::core_err)?;
    let ring = RingParams::default();
    let net = NetParams {
        rows: rings,
        columns: 1,
        slack: 0.05,
        ..NetParams::default()
    };
    let idx = add_net(w, Vec3::ZERO, &Axes::WORLD, &net, &ring, 0, 0)
        .map_err(super::experiments::core_err)?;
    // Node N/4 is at φ = 90°: the top of the top ring.
    let top = idx.ring(rings - 1);
    w.edit_node((top.first_node + ring.nodes / 4) as usize, |n| {
        n.motion = Motion::Pinned
    })
    .map_err(super::experiments::core_err)?;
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

/// The peer benchmark model of `../shared/peers/` (Yade, LAMMPS): 28 rings in a 4 × 7 net at
/// 0.25 m pitch both ways, `n` nodes a ring, the four corner rings held by their node nearest
/// the net's corner, calibrated steel bonds (E = 160 GPa, r_b = 2 mm), lumped wire mass
/// (the peers' `--mass wire`), and a 0.6 m granite sphere 1 mm above the centre moving at
/// 8 m/s into the net, gravity on.
fn peer_model(w: &mut World<'_>, n: u32) -> Result<()> {
    let steel = w
        .add_material(Material::hertz(1.6e11, 0.3, 0.3, 0.6))
        .map_err(super::experiments::core_err)?;
    let granite = w
        .add_material(Material::hertz(5.0e10, 0.25, 0.3, 0.6))
        .map_err(super::experiments::core_err)?;
    let ring = RingParams {
        nodes: n,
        ..RingParams::default()
    };
    let net = NetParams {
        rows: 4,
        columns: 7,
        column_pitch_m: 0.25,
        slack: 1.0 - 0.25 / 0.3,
    };
    let idx = add_net(w, Vec3::ZERO, &Axes::WORLD, &net, &ring, steel, 0)
        .map_err(super::experiments::core_err)?;
    for (row, col, phi) in [
        (0u32, 0u32, 225.0f64),
        (0, 6, 315.0),
        (3, 0, 135.0),
        (3, 6, 45.0),
    ] {
        let r = idx.ring(idx.ring_id(row, col));
        let k = ((phi / 360.0 * n as f64).round() as u32) % n;
        w.edit_node((r.first_node + k) as usize, |n| n.motion = Motion::Fixed)
            .map_err(super::experiments::core_err)?;
    }
    let centre = (idx.center(1, 3) + idx.center(2, 3)) * 0.5;
    let radius = 0.3;
    let ball = ringnet_core::Node::sphere(
        centre
            + Vec3::new(
                0.0,
                0.0,
                radius + ring.saddle_m + ring.capsule_radius() + 0.001,
            ),
        radius,
        2650.0,
    )
    .with_material(granite)
    .with_velocity(Vec3::new(0.0, 0.0, -8.0));
    w.add_node(ball).map_err(super::experiments::core_err)?;
    let mut p = *w.params();
    p.max_contact_speed = 10.0;
    w.set_params(p);
    Ok(())
}

/// A cubic packing of 10 × 10 × 10 steel spheres (10 mm radius) pressed 0.2 µm into each other
/// (about their overlap under the pack's own weight) on a steel plane under gravity: about
/// 2,800 touching contacts, no bonds.
fn sphere_pack(w: &mut World<'_>) -> Result<()> {
    let steel = w
        .add_material(Material::hertz(2.1e11, 0.3, 0.3, 0.6))
        .map_err(super::experiments::core_err)?;
    w.add_wall(ringnet_core::Wall::plane(Vec3::ZERO, Vec3::Z).with_material(steel))
        .map_err(super::experiments::core_err)?;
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
                    .map_err(super::experiments::core_err)?;
            }
        }
    }
    let mut p = *w.params();
    p.max_contact_speed = 1.0;
    p.skin = 0.001;
    w.set_params(p);
    Ok(())
}

/// How `ringnet bench` was asked to run.
pub struct BenchOptions {
    /// Timed repeats per scenario (the median is reported).
    pub repeats: usize,
    /// Short runs (a smoke test).
    pub quick: bool,
    /// Scenarios to run (empty: all).
    pub only: Vec<String>,
    /// Threads for the step stages.
    pub pool: Pool,
}

/// Names of the benchmark scenarios, in the order they run.
pub const SCENARIOS: [&str; 8] = [
    "ring_chain_bonds",
    "ring_chain_contacts",
    "sphere_pack",
    "peer_n12",
    "peer_n24",
    "peer_n36",
    "rockfall_test2",
    "large_net",
];

/// Runs the selected benchmarks (all by default).
pub fn run_all(opts: &BenchOptions) -> Result<Vec<BenchResult>> {
    for name in &opts.only {
        if !SCENARIOS.contains(&name.as_str()) {
            anyhow::bail!(
                "unknown benchmark scenario {name:?}: choose from {}",
                SCENARIOS.join(", ")
            );
        }
    }
    let wanted = |name: &str| opts.only.is_empty() || opts.only.iter().any(|o| o == name);
    let quick = opts.quick;
    let rings: u32 = std::env::var("RINGS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(40);
    let n = (rings * 24) as usize;
    let cap = Capacity {
        nodes: n,
        bonds: n,
        walls: 0,
        shapes: n,
        pairs: 16 * n,
    };
    let steps = if quick { 2000 } else { 20_000 };
    let mut out = Vec::new();
    for (name, capsules) in [("ring_chain_bonds", false), ("ring_chain_contacts", true)] {
        if wanted(name) {
            out.push(time_world(
                name,
                cap,
                &|w| ring_chain(w, rings, capsules),
                0.15,
                steps,
                opts,
            )?);
        }
    }
    if wanted("sphere_pack") {
        out.push(time_world(
            "sphere_pack",
            Capacity {
                nodes: 1000,
                bonds: 0,
                walls: 1,
                shapes: 1000,
                pairs: 16_000,
            },
            &sphere_pack,
            0.0,
            steps,
            opts,
        )?);
    }
    for n in [12u32, 24, 36] {
        let name = format!("peer_n{n}");
        if !wanted(&name) {
            continue;
        }
        let nodes = (28 * n + 1) as usize;
        let cap = Capacity {
            nodes,
            bonds: nodes,
            walls: 0,
            shapes: nodes,
            pairs: 16 * nodes,
        };
        out.push(time_world(
            &name,
            cap,
            &|w| peer_model(w, n),
            0.0,
            steps,
            opts,
        )?);
    }
    if wanted("rockfall_test2") {
        let p = RockfallParams::default();
        let rs = if quick { 500 } else { 4000 };
        out.push(time_world(
            "rockfall_test2",
            capacity(&p),
            &|w| {
                flume::build(w, &p).map_err(super::experiments::core_err)?;
                let mut prm = *w.params();
                prm.global_damping = p.procedure.settle_damping_per_s;
                prm.max_contact_speed = 12.0;
                w.set_params(prm);
                Ok(())
            },
            0.01,
            rs,
            opts,
        )?);
    }
    if wanted("large_net") {
        let ls = if quick { 50 } else { 500 };
        out.push(time_world(
            "large_net",
            large_net_capacity(),
            &large_net,
            0.0,
            ls,
            opts,
        )?);
    }
    Ok(out)
}

/// Rings a side of the large net.
const LARGE_NET_RINGS: u32 = 20;
/// Spheres of the granular block on the large net: columns × rows × layers.
const LARGE_NET_BLOCK: (u32, u32, u32) = (50, 50, 4);

fn large_net_capacity() -> Capacity {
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
fn large_net(w: &mut World<'_>) -> Result<()> {
    let steel = w
        .add_material(Material::hertz(1.6e11, 0.3, 0.3, 0.6))
        .map_err(super::experiments::core_err)?;
    let granite = w
        .add_material(Material::hertz(5.0e10, 0.25, 0.5, 0.6))
        .map_err(super::experiments::core_err)?;
    let ring = RingParams {
        nodes: 12,
        ..RingParams::default()
    };
    let side = LARGE_NET_RINGS;
    let net = NetParams {
        rows: side,
        columns: side,
        column_pitch_m: 0.25,
        slack: 1.0 - 0.25 / 0.3,
    };
    let idx = add_net(w, Vec3::ZERO, &Axes::WORLD, &net, &ring, steel, 0)
        .map_err(super::experiments::core_err)?;
    for (row, col) in [(0, 0), (0, side - 1), (side - 1, 0), (side - 1, side - 1)] {
        let r = idx.ring(idx.ring_id(row, col));
        for k in 0..ring.nodes {
            w.edit_node((r.first_node + k) as usize, |n| n.motion = Motion::Fixed)
                .map_err(super::experiments::core_err)?;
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
                    .map_err(super::experiments::core_err)?;
            }
        }
    }
    let mut p = *w.params();
    p.max_contact_speed = 2.0;
    w.set_params(p);
    Ok(())
}

/// The per-interaction figures of the solver-core issue: ns per beam-bond step (ring chain
/// without contacts: one node per bond, so node integration is included) and ns per active
/// contact step (sphere pack: 1000 nodes' integration and the non-touching candidates
/// included, so an upper bound).
pub fn per_interaction(results: &[BenchResult]) -> Option<(f64, f64)> {
    let bonds = results.iter().find(|r| r.scenario == "ring_chain_bonds")?;
    let pack = results.iter().find(|r| r.scenario == "sphere_pack")?;
    let per_bond = bonds.ns_per_step / (bonds.bond_steps_per_s / bonds.steps_per_s);
    let per_contact = if pack.active_contacts > 0.0 {
        pack.ns_per_step / pack.active_contacts
    } else {
        f64::NAN
    };
    Some((per_bond, per_contact))
}
