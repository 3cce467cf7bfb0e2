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
//!   settle phase; `rockfall_test2_coarse` the same in the coarse ring tier (octagons, not
//!   calibrated: docs/barrier-model.md); `rockfall_test2_link` in the link ring tier.
//!
//! Every scenario first runs a warm-up (0.15 s simulated for the chains, so that every link
//! has engaged; 0.01 s for the barrier); then `repeats` timed runs of `steps` steps each, from the same warmed-up state
//! (the digest printed is that of the state after one timed run, identical across repeats).

mod granular;
mod models;
mod small_flume;

use crate::parallel::Pool;
use anyhow::Result;
use models::{large_net, large_net_capacity, peer_model, peer_net, ring_chain, sphere_pack};
use ringnet_core::model::flume::{self, capacity, RockfallParams};
use ringnet_core::ring_loop::RingLoopStorage;
use ringnet_core::VecStorage;
use ringnet_core::{Capacity, Params, World};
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
    /// Neighbour-list rebuilds in one timed run.
    pub rebuilds: u64,
    /// Candidate contact pairs at the end of one timed run.
    pub candidate_pairs: usize,
    /// Mean speed of the nodes at the end of the timed run, m/s (the granular chute).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_speed_mps: Option<f64>,
}

pub(crate) fn peak_rss() -> u64 {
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

pub(crate) fn median(mut v: Vec<f64>) -> f64 {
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
    time_world_with_loops(name, (cap, 0), build, warmup_s, steps, opts)
}

/// [`time_world`] for a model with `cap.1` ring loops.
fn time_world_with_loops(
    name: &str,
    (cap, loops): (Capacity, usize),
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
    let (mut rebuilds, mut candidate_pairs) = (0, 0);
    for _ in 0..repeats {
        let mut storage = VecStorage::new(cap);
        let mut loop_storage = RingLoopStorage::new(loops);
        let mut w = World::new(storage.buffers(), Params::new(1.0))
            .map_err(super::experiments::core_err)?;
        (w.attach_ring_loops(loop_storage.buffers())).map_err(super::experiments::core_err)?;
        build(&mut w)?;
        let mut p = *w.params();
        // The critical step, or the builder's own if it set a smaller one.
        p.dt = w.critical_dt().min(p.dt);
        w.set_params(p);
        w.prepare().map_err(super::experiments::core_err)?;
        w.run_with((warmup_s / p.dt).ceil() as u32, pool)
            .map_err(super::experiments::core_err)?;
        let mut active = 0u64;
        rebuilds = 0;
        let t = Instant::now();
        for _ in 0..steps {
            let stats = w.step_with(pool).map_err(super::experiments::core_err)?;
            active += stats.active_contacts as u64;
            rebuilds += stats.rebuilt as u64;
        }
        secs.push(t.elapsed().as_secs_f64());
        contacts.push(active as f64 / steps as f64);
        digest = w.digest();
        candidate_pairs = w.pairs().len();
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
        rebuilds,
        candidate_pairs,
        mean_speed_mps: None,
    })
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
pub const SCENARIOS: [&str; 14] = [
    "ring_chain_bonds",
    "ring_chain_contacts",
    "sphere_pack",
    "peer_n12",
    "peer_n24",
    "peer_n36",
    "rockfall_test2",
    "rockfall_test2_coarse",
    "rockfall_test2_link",
    "large_net",
    "granular_chute_5000",
    "granular_chute_20000",
    "granular_chute_40000",
    small_flume::NAME,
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
    let mut out = Vec::new();
    ring_chains(opts, &wanted, &mut out)?;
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
            small_model_steps(opts),
            opts,
        )?);
    }
    peers(opts, &wanted, &mut out)?;
    rockfalls(opts, &wanted, &mut out)?;
    for (name, n) in granular::SIZES {
        if wanted(name) {
            out.push(granular::bench(name, n, opts)?);
        }
    }
    if wanted(small_flume::NAME) {
        let (cap, build) = small_flume::model();
        let fs = if quick { 200 } else { 2000 };
        out.push(time_world(small_flume::NAME, cap, &build, 0.15, fs, opts)?);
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

/// Timed steps of the chains, the sphere pack and the peer models.
fn small_model_steps(opts: &BenchOptions) -> u32 {
    if opts.quick {
        2000
    } else {
        20_000
    }
}

/// `ring_chain_bonds` and `ring_chain_contacts`, those of them `wanted`.
fn ring_chains(
    opts: &BenchOptions,
    wanted: &dyn Fn(&str) -> bool,
    out: &mut Vec<BenchResult>,
) -> Result<()> {
    let rings = 40u32;
    let n = (rings * 24) as usize;
    let cap = Capacity {
        nodes: n,
        bonds: n,
        walls: 0,
        shapes: n,
        pairs: 16 * n,
    };
    for (name, capsules) in [("ring_chain_bonds", false), ("ring_chain_contacts", true)] {
        if wanted(name) {
            out.push(time_world(
                name,
                cap,
                &|w| ring_chain(w, rings, capsules),
                0.15,
                small_model_steps(opts),
                opts,
            )?);
        }
    }
    Ok(())
}

/// `peer_n12`, `peer_n24` and `peer_n36`, those of them `wanted`.
fn peers(
    opts: &BenchOptions,
    wanted: &dyn Fn(&str) -> bool,
    out: &mut Vec<BenchResult>,
) -> Result<()> {
    for n in [12u32, 24, 36] {
        let name = format!("peer_n{n}");
        if !wanted(&name) {
            continue;
        }
        out.push(time_world(
            &name,
            peer_net(n).capacity(),
            &|w| peer_model(w, n),
            0.0,
            small_model_steps(opts),
            opts,
        )?);
    }
    Ok(())
}

/// `rockfall_test2` in the fine, coarse and link tiers, those of them `wanted`.
fn rockfalls(
    opts: &BenchOptions,
    wanted: &dyn Fn(&str) -> bool,
    out: &mut Vec<BenchResult>,
) -> Result<()> {
    use ringnet_core::model::RingModel;
    for (name, model) in [
        ("rockfall_test2", RingModel::Fine),
        ("rockfall_test2_coarse", RingModel::Coarse),
        ("rockfall_test2_link", RingModel::Link),
    ] {
        if !wanted(name) {
            continue;
        }
        let mut p = RockfallParams::default();
        p.ring.model = model;
        if model == RingModel::Fine {
            // Rings of 24 nodes (the scenario's default is 36), so that this bench's figures
            // stay comparable with those recorded in docs/performance.md.
            p.ring.nodes = 24;
        }
        let rs = if opts.quick { 500 } else { 4000 };
        out.push(time_world_with_loops(
            name,
            (capacity(&p), flume::loop_capacity(&p)),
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
