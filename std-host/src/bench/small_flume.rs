//! The small flume's grains as a benchmark (`small_flume_2000`): the shipped coarse-grained
//! mixture (polydisperse, rolling resistance, spring–dashpot with per-pair restitution), 4 kg
//! of it (about 2,000 grains) rained from its loose lattice into the reservoir for 0.15 s
//! untimed, then timed while it settles, at the flume's own time step (a tenth of the shortest
//! contact): the particle-steps per second of the flume's law.

use crate::experiments::core_err;
use crate::experiments::small_flume::packing::{lattice, params};
use anyhow::Result;
use ringnet_core::model::granular_flume::{add_grain, build, capacity, SmallFlumeParams};
use ringnet_core::{Capacity, Vec3, World};

/// The benchmark's name.
pub(super) const NAME: &str = "small_flume_2000";

/// The model's storage and its builder.
pub(super) fn model() -> (Capacity, impl Fn(&mut World<'_>) -> Result<()>) {
    let mut p = SmallFlumeParams::default();
    p.release.mass_kg = 4.0;
    p.reservoir.length_m = 0.2;
    let grains = lattice(&p);
    let cap = capacity(&p, grains.len());
    let build = move |w: &mut World<'_>| {
        let layout = build(w, &p).map_err(core_err)?;
        for g in &grains {
            let pos = Vec3::from_array(g.pos);
            add_grain(w, &p, &layout, pos, g.diameter, g.class).map_err(core_err)?;
        }
        let mut prm = params(&p);
        prm.dt = p.granular_dt_s();
        w.set_params(prm);
        Ok(())
    };
    (cap, build)
}
