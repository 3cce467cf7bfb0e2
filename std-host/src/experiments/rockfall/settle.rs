//! Phase 1, the settle: the net, rope and shackles hang under gravity with global damping
//! until their kinetic energy stays low; the boulder is parked at its release point. Owns
//! the settled state that elongation and the instruments' zero are measured against.

use super::super::{core_err, Ticker};
use super::refuse_initial_overlap;
use crate::record::Control;
use anyhow::Result;
use ringnet_core::model::flume::{Procedure, RockfallLayout};
use ringnet_core::{Vec3, World};

/// The net at rest, before the boulder rolls.
pub(super) struct Settled {
    /// Simulated time the settle took, s.
    pub(super) time_s: f64,
    /// Kinetic energy left at its end, J.
    pub(super) kinetic_j: f64,
    /// Largest utilisation of a ring bond in the hanging net.
    pub(super) bond_utilisation: f64,
    /// The net's node positions, the reference for elongation.
    pub(super) net_positions: Vec<Vec3>,
}

/// Checks in a row, 10 ms apart, that the kinetic energy must pass for the net to count as
/// settled.
const CALM_CHECKS: u32 = 5;

/// Steps the built model until its kinetic energy has stayed below
/// `procedure.settle_kinetic_j` for [`CALM_CHECKS`] checks 10 ms apart, or until
/// `settle_max_s` (with a warning); `None` if interrupted.
pub(super) fn settle(
    world: &mut World<'_>,
    layout: &RockfallLayout,
    proc_: &Procedure,
    dt: f64,
    ctl: &mut Control<'_>,
    ticker: &mut Ticker,
    end_guess: f64,
) -> Result<Option<Settled>> {
    let check_every = (0.01 / dt).round().max(1.0) as u64;
    let mut calm = 0;
    // The prepared world's contact forces show whether parts were built into each other.
    refuse_initial_overlap(world)?;
    // The first step is not counted for the calm check or the progress ticker.
    world.step_with(ctl.executor).map_err(core_err)?;
    while world.time() < proc_.settle_max_s {
        world.step_with(ctl.executor).map_err(core_err)?;
        if world.steps() % check_every == 0 {
            calm = if world.kinetic_energy() < proc_.settle_kinetic_j {
                calm + 1
            } else {
                0
            };
            if calm >= CALM_CHECKS {
                break;
            }
        }
        if ticker.tick(ctl, world.time(), end_guess) {
            return Ok(None);
        }
    }
    if calm < CALM_CHECKS {
        log::warn!(
            "the net did not settle within procedure.settle_max_s = {} s: its kinetic energy \
             is {:.3e} J, above procedure.settle_kinetic_j = {:.1e} J, so elongation and the \
             transducers' zero are taken from a net still moving (raise settle_max_s)",
            proc_.settle_max_s,
            world.kinetic_energy(),
            proc_.settle_kinetic_j
        );
    }
    let net_nodes = layout.net.nodes().start as usize..layout.net.nodes().end as usize;
    Ok(Some(Settled {
        time_s: world.time(),
        kinetic_j: world.kinetic_energy(),
        bond_utilisation: super::ring_bonds(layout)
            .filter_map(|i| world.bond_utilisation(i))
            .fold(0.0, f64::max),
        net_positions: net_nodes.map(|i| world.position(i)).collect(),
    }))
}
