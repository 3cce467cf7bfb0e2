//! The small flume's grains as a benchmark (`small_flume_2000`): the shipped coarse-grained
//! mixture (polydisperse, rolling resistance, spring–dashpot with per-pair restitution), 4 kg
//! of it (about 2,000 grains) rained from its loose lattice into the reservoir for 0.15 s
//! untimed, then timed while it settles: the particle-steps per second of the flume's own law.

use super::{median, peak_rss, BenchOptions, BenchResult};
use crate::experiments::core_err;
use crate::experiments::small_flume::packing::{lattice, params};
use anyhow::Result;
use ringnet_core::model::granular_flume::{add_grain, build_rig, capacity, SmallFlumeParams};
use ringnet_core::{Vec3, VecStorage, World};
use std::time::Instant;

/// The benchmark's name.
pub(super) const NAME: &str = "small_flume_2000";

/// Runs it, `opts.repeats` times (`--quick`: 200 timed steps).
pub(super) fn bench(opts: &BenchOptions) -> Result<BenchResult> {
    let mut p = SmallFlumeParams::default();
    p.release.mass_kg = 4.0;
    p.reservoir.length_m = 0.2;
    let grains = lattice(&p);
    let timed = if opts.quick { 200 } else { 2000 };
    let (mut secs, mut contacts) = (Vec::new(), Vec::new());
    let (mut digest, mut rebuilds, mut candidate_pairs, mut dt) = (0, 0, 0, 0.0);
    for _ in 0..opts.repeats {
        let mut storage = VecStorage::new(capacity(&p, grains.len()));
        let mut prm = params(&p);
        prm.dt = p.granular_dt_s();
        let mut w = World::new(storage.buffers(), prm).map_err(core_err)?;
        let layout = build_rig(&mut w, &p).map_err(core_err)?;
        for g in &grains {
            add_grain(
                &mut w,
                &p,
                &layout,
                Vec3::from_array(g.pos),
                g.diameter,
                g.class,
            )
            .map_err(core_err)?;
        }
        w.prepare().map_err(core_err)?;
        dt = prm.dt;
        w.run_with((0.15 / dt).ceil() as u32, &opts.pool)
            .map_err(core_err)?;
        let (mut active, mut rebuilt) = (0u64, 0u64);
        let t = Instant::now();
        for _ in 0..timed {
            let stats = w.step_with(&opts.pool).map_err(core_err)?;
            active += stats.active_contacts as u64;
            rebuilt += stats.rebuilt as u64;
        }
        secs.push(t.elapsed().as_secs_f64());
        contacts.push(active as f64 / timed as f64);
        digest = w.digest();
        rebuilds = rebuilt;
        candidate_pairs = w.pairs().len();
    }
    let s = median(secs);
    let c = median(contacts);
    let sps = timed as f64 / s;
    let n = grains.len() as f64;
    Ok(BenchResult {
        scenario: NAME.to_string(),
        threads: opts.pool.threads(),
        steps_per_s: sps,
        realtime_factor: sps * dt,
        node_steps_per_s: sps * n,
        bond_steps_per_s: 0.0,
        contact_steps_per_s: sps * c,
        interaction_steps_per_s: sps * c,
        ns_per_step: 1e9 / sps,
        active_contacts: c,
        peak_rss_bytes: peak_rss(),
        digest: format!("{digest:#018x}"),
        rebuilds,
        candidate_pairs,
        mean_speed_mps: None,
    })
}
