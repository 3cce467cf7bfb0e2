//! The rockfall impact test of SPEC §4: settle the hanging net, roll the boulder down the
//! flume, follow the impact; record boulder, net elongation, impact force, every
//! transducer's force and the energies.
//!
//! Phases:
//! 1. **Settle**: the net, rope and shackles hang under gravity with global damping until
//!    their kinetic energy stays below `procedure.settle_kinetic_j`; the boulder is parked
//!    (fixed) at its release point. The settled positions are the reference for elongation.
//! 2. **Approach**: the boulder rolls down the flume in a world of its own (boulder, base
//!    plate, side walls), with the time step its own contacts allow, until it is 2 cm from
//!    the nearest barrier part. Nothing touches the net before then, so this is the same
//!    motion the full model would compute, at a fraction of the cost.
//! 3. **Impact**: the boulder's state is handed to the full model, which runs on for
//!    `procedure.after_contact_s` after the first contact.
//!
//! Ground truth: the force a transducer reads is the normal contact force between the two
//! rings it links (SPEC §4), taken as the magnitude of the resultant of their normal contact
//! forces, since a load link in series between two rings carries the resultant; where one
//! ring's wire is pinched between two segments of the other, the opposing forces cancel
//! instead of adding (docs/barrier-model.md). The impact force is the magnitude of the sum of all
//! contact forces of barrier parts on the boulder; the elongation is the largest displacement
//! of a ring node along the flume (downslope) from its settled position.
//!
//! This module builds the model and runs the phases in turn (modules `settle`, `approach`,
//! `impact`); `probe` takes the per-step measurements, `feed` passes them to the
//! instruments, `series` takes the time series and the ParaView frames on the output grid
//! (`frames` draws a frame), `report` writes the summary and the plots.

mod approach;
mod feed;
mod frames;
mod impact;
mod probe;
mod report;
mod series;
mod settle;

use super::{build_world_with_loops, RunSettings, Ticker};
use crate::instruments::InstrumentSettings;
use crate::record::{Control, RunOutput};
use anyhow::Result;
use approach::approach_and_hand_over;
use feed::InstrumentFeed;
use impact::{impact, Schedule};
use probe::Probe;
use report::{Phases, WallClock};
use ringnet_core::contact::PairKind;
use ringnet_core::model::flume::{
    self, capacity, loop_capacity, tags, RockfallLayout, RockfallParams,
};
use ringnet_core::ring_loop::RingLoopStorage;
use ringnet_core::VecStorage;
use ringnet_core::{Params, World};
use settle::settle;

fn params(damping: f64) -> Params {
    let mut p = Params::new(1e-6);
    p.global_damping = damping;
    p.max_contact_speed = 12.0;
    p
}

/// Builds the model in scratch storage and checks it without stepping it: parameters,
/// capacity, time step (the world's `prepare`), and the initial contact forces that
/// `prepare` computes, to see that no parts were built into each other.
pub fn check(p: &RockfallParams, run: &RunSettings) -> Result<()> {
    let mut storage = VecStorage::new(capacity(p));
    let mut loops = RingLoopStorage::new(loop_capacity(p));
    let damping = p.procedure.settle_damping_per_s;
    let (world, _, _) =
        build_world_with_loops(&mut storage, loops.buffers(), params(damping), run, |w| {
            flume::build(w, p)
        })?;
    refuse_initial_overlap(&world)
}

/// Largest contact force the parts of the model may press on each other with as built, N.
/// The hanging net starts at rest and clear of itself, so its initial contact forces are at
/// most those of its weight (below 100 N); parts built into each other push apart with
/// 100 kN and more and would blow the net apart in the settle phase.
const INITIAL_CONTACT_LIMIT_N: f64 = 1000.0;

/// Which part of the rockfall model a node belongs to, and its number (ring or hoop).
fn part_of(tag: u32) -> (&'static str, u32) {
    let kind = match tag {
        t if t >= tags::BOULDER => "boulder",
        t if t >= tags::ROPE => "rope",
        t if t >= tags::HOOP => "hoop",
        t if t >= tags::SHACKLE => "shackle",
        _ => "ring",
    };
    (kind, tag % (1 << 20))
}

/// The part a node belongs to, for messages.
fn part_name(tag: u32) -> String {
    match part_of(tag) {
        ("ring", n) => format!("ring {n}"),
        ("hoop", n) => format!("corner hoop {n}"),
        ("shackle", n) => format!("the shackle of ring {n}"),
        (kind, _) => format!("the {kind}"),
    }
}

/// Refuses a model whose parts were built into each other: reads the contact forces of the
/// prepared world (its initial force pass, before any step).
fn refuse_initial_overlap(world: &World<'_>) -> Result<()> {
    let shapes = world.shapes();
    let worst = world
        .pairs()
        .iter()
        .filter(|q| q.touching && q.kind == PairKind::Shapes)
        .max_by(|a, b| a.loads.normal_force.total_cmp(&b.loads.normal_force));
    if let Some(q) = worst {
        if q.loads.normal_force > INITIAL_CONTACT_LIMIT_N {
            let a = world.tag(shapes[q.i as usize].a as usize);
            let b = world.tag(shapes[q.j as usize].a as usize);
            anyhow::bail!(
                concat!(
                    "the model starts with {} and {} inside each other ({:.0} kN of contact ",
                    "force as built, limit {:.0} kN): the layout puts them there. On ",
                    "a wide post frame (model.flume.post_frame_width_m, post_frame_height_m) ",
                    "the rope's legs from the corner hoops can pass through a corner ring's ",
                    "shackle: use SPEC's frame (2.48 × 1.48) or 0 (straight rope)"
                ),
                part_name(a),
                part_name(b),
                q.loads.normal_force / 1e3,
                INITIAL_CONTACT_LIMIT_N / 1e3,
            );
        }
    }
    Ok(())
}

/// The net's ring bonds.
fn ring_bonds(layout: &RockfallLayout) -> std::ops::Range<usize> {
    layout.net.bonds().start as usize..layout.net.bonds().end as usize
}

/// Runs the rockfall test; records the instruments of `instruments` (if enabled) from the
/// boulder's release on.
pub fn run(
    p: &RockfallParams,
    run: &RunSettings,
    instruments: &InstrumentSettings,
    ctl: &mut Control<'_>,
) -> Result<RunOutput> {
    let wall_start = std::time::Instant::now();
    let mut storage = VecStorage::new(capacity(p));
    let mut loops = RingLoopStorage::new(loop_capacity(p));
    let proc_ = p.procedure;
    let damping = params(proc_.settle_damping_per_s);
    let (mut world, layout, dt) =
        build_world_with_loops(&mut storage, loops.buffers(), damping, run, |w| {
            flume::build(w, p)
        })?;
    log::info!(
        "{} nodes, {} bonds, time step {:.3} µs",
        world.node_count(),
        world.bonds().len(),
        dt * 1e6
    );
    let mut out = RunOutput::default();
    let end_guess = proc_.settle_max_s + proc_.after_contact_s + 2.0;
    let mut ticker = Ticker::new(2000);

    // 1. Settle.
    let Some(settled) = settle(&mut world, &layout, &proc_, dt, ctl, &mut ticker, end_guess)?
    else {
        out.interrupted = true;
        return Ok(out);
    };
    let settle_wall_s = wall_start.elapsed().as_secs_f64();
    let mut prm = *world.params();
    prm.global_damping = proc_.impact_damping_per_s;
    world.set_params(prm);

    // Instruments: placed against the settled net, fed from the release on (the logger's
    // zero balance sees the hanging net, its pre-trigger buffer the approach).
    let mut feed = InstrumentFeed::new(instruments, &world, &layout, p, ctl)?;
    let probe = Probe::new(&world, &layout, settled.net_positions.clone());
    let settled_forces = probe.forces(&probe.read(&world));
    let settled_points = feed.net_points(&world);

    // 2. Approach, in a world of its own.
    let (rolled, approach_s) =
        approach_and_hand_over(p, &mut world, layout.boulder as usize, ctl, &mut |t, b| {
            feed.push(t, &settled_forces, b.pos, &settled_points, 0.0)
        })?;
    let release_time = world.time() - approach_s;

    // 3. Impact.
    let schedule = Schedule {
        run,
        dt,
        release_time,
        after_contact_s: proc_.after_contact_s,
    };
    let impact = impact(
        &mut world,
        &layout,
        &probe,
        &mut feed,
        &schedule,
        ctl,
        &mut ticker,
    )?;

    out.recording = feed.finish(world.digest())?;
    let phases = Phases {
        dt,
        settled: &settled,
        approach_s,
        release_time,
        impact_speed: rolled.vel.length(),
    };
    let wall = WallClock {
        start: wall_start,
        settle_s: settle_wall_s,
    };
    out.summary = report::summary(&world, &layout, &probe.transducers, &phases, &impact, &wall);
    out.plots = report::plots(&probe.transducers);
    out.interrupted = impact.interrupted;
    out.frames = impact.frames;
    out.tables.push(impact.series);
    Ok(out)
}
