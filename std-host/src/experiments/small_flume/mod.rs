//! The small-scale granular flume (SPEC §6): pack the release behind the gate (or read the
//! packing from its checkpoint), open the gate, follow the flow down the flume onto the
//! barrier until the deposit is at rest; record the load cell, the lasers and the cameras,
//! and summarise the flow and the barrier's load as the experimenter reads them.
//!
//! Time base: every time in the outputs counts from the gate's opening (`t = 0`).
//!
//! The run stops at `run.duration_s`, or once the deposit is at rest: the front has reached
//! the barrier, at least `FINAL_WINDOW_S` has passed since, and the kinetic energy has fallen
//! below `REST_FRACTION` of its peak. Summary figures and how each is read (docs/flume.md):
//! * `front_velocity_mps`: the slope of a least-squares line through the front positions the
//!   cameras tracked between `FRONT_FIT_UPSTREAM_M` (1.0 m and 0.2 m) upstream of the barrier
//!   face (`_true`: the same from the true front);
//! * `flow_depth_m`: the mean depth the upstream laser measured from the front's arrival under
//!   it until the front reached the barrier: the approaching flow before impact (SPEC does not
//!   give the paper's own definition);
//! * `peak_force_n`, `final_force_n` (mean over the last `FINAL_WINDOW_S`), from the tared
//!   load cell; `peak_over_final`;
//! * `deposit_height_m`, `released_mass_kg` (the mass past the gate), `barrier_deflection_m`
//!   (0: the plate and the embankment are rigid), `net_strain` (null: no net);
//! * grains, dt, steps and the particle-steps per second of the flow phase.

pub mod instruments;
pub mod measures;
mod outputs;
pub mod packing;
mod report;

use super::{core_err, RunSettings, Ticker};
use crate::record::{Control, RunOutput, Table};
use anyhow::{bail, Result};
use instruments::FlumeInstruments;
use measures::{Grains as GrainView, Sizes};
use outputs::{frame, plots};
use ringnet_core::membrane::MembraneStorage;
use ringnet_core::model::granular_flume::{
    add_grain, add_net, build, capacity, gate_velocity, net_panel, BarrierKind, FlumeLayout,
    SmallFlumeParams,
};
use ringnet_core::model::membrane::PanelIndex;
use ringnet_core::{Vec3, VecStorage, World};
use std::path::Path;

/// The deposit is at rest below this fraction of the peak kinetic energy.
pub const REST_FRACTION: f64 = 1e-3;
/// The final force is the mean over this last stretch of the run, s.
pub const FINAL_WINDOW_S: f64 = 0.5;
/// The front velocity is fitted between these distances upstream of the barrier face, m.
pub const FRONT_FIT_UPSTREAM_M: [f64; 2] = [1.0, 0.2];
/// The front has reached the barrier within this distance of its face, m.
const ARRIVAL_M: f64 = 0.02;

/// Builds the flume with its grains on the loose lattice in scratch storage and checks it
/// (parameters, capacity, time step, gate height, run length); returns the time step.
pub fn prepare(p: &SmallFlumeParams, run: &RunSettings) -> Result<f64> {
    p.check().map_err(core_err)?;
    let grains = packing::lattice(p);
    packing::check_gate(p, grains.len())?;
    let shortest = instruments::TARE_S.max(p.reservoir.gate_open_s);
    if run.duration_s <= shortest {
        bail!(
            "run.duration_s = {} must exceed the gate's opening and the load cell's zero \
             balance ({shortest} s)",
            run.duration_s
        );
    }
    let mut storage = VecStorage::new(capacity(p, grains.len()));
    let mut membranes = membrane_storage(p);
    let (mut world, _, _) = flow_world(&mut storage, &mut membranes, p, &grains, None)?;
    packing::flume_time_step(&mut world, p, packing::params(p), run)
}

/// Membrane memory for the net, if the barrier is one.
fn membrane_storage(p: &SmallFlumeParams) -> MembraneStorage {
    let triangles = match p.barrier.kind {
        BarrierKind::Net => net_panel(p, 0).capacity().triangles,
        _ => 0,
    };
    MembraneStorage::new(triangles)
}

/// The net hanging under its own weight before the gate opens: the net alone (no grains) in
/// the flume's gravity, damped at `NET_SETTLE_DAMPING` for `NET_SETTLE_S`; returns its node
/// positions. The flow's net keeps its flat reference shape and starts from these positions,
/// at rest, so that the load cell's zero balance sees a still net.
fn settled_net(p: &SmallFlumeParams, run: &RunSettings) -> Result<Vec<Vec3>> {
    let mut storage = VecStorage::new(capacity(p, 0));
    let mut membranes = membrane_storage(p);
    let (mut world, _, net) = flow_world(&mut storage, &mut membranes, p, &[], None)?;
    let mut params = packing::params(p);
    params.global_damping = NET_SETTLE_DAMPING;
    let free = RunSettings {
        dt_s: None,
        ..run.clone()
    };
    let dt = super::set_time_step(&mut world, params, &free)?;
    world
        .run_with(
            (NET_SETTLE_S / dt).ceil() as u32,
            &crate::parallel::Pool::Serial,
        )
        .map_err(core_err)?;
    let net = net.expect("a net");
    Ok((0..net.node_count())
        .map(|k| world.position((net.first_node + k) as usize))
        .collect())
}

/// How long and how strongly the net is damped to rest under its own weight, s and 1/s.
const NET_SETTLE_S: f64 = 0.5;
const NET_SETTLE_DAMPING: f64 = 30.0;

/// The flow's world: the rig, the grains at `grains` (at rest; nodes `0..grains.len()`) and
/// the net, if the barrier is one (at the `net_at` positions, if given).
fn flow_world<'a>(
    storage: &'a mut VecStorage,
    membranes: &'a mut MembraneStorage,
    p: &SmallFlumeParams,
    grains: &[packing::PackedGrain],
    net_at: Option<&[Vec3]>,
) -> Result<(World<'a>, FlumeLayout, Option<PanelIndex>)> {
    let mut world = World::new(storage.buffers(), packing::params(p)).map_err(core_err)?;
    let layout = build(&mut world, p).map_err(core_err)?;
    for g in grains {
        let pos = Vec3::from_array(g.pos);
        add_grain(&mut world, p, &layout, pos, g.diameter, g.class).map_err(core_err)?;
    }
    let net = match p.barrier.kind {
        BarrierKind::Net => {
            world
                .attach_membranes(membranes.buffers())
                .map_err(core_err)?;
            let net = add_net(&mut world, p, &layout).map_err(core_err)?;
            for (k, &at) in net_at.unwrap_or(&[]).iter().enumerate() {
                let i = (net.first_node as usize) + k;
                world.edit_node(i, |n| n.pos = at).map_err(core_err)?;
            }
            Some(net)
        }
        _ => None,
    };
    Ok((world, layout, net))
}

/// Runs the flume; `checkpoint` is the packing file to read or write (`run.checkpoint`).
pub fn run(
    p: &SmallFlumeParams,
    run: &RunSettings,
    checkpoint: Option<&Path>,
    ctl: &mut Control<'_>,
) -> Result<RunOutput> {
    let packed = packing::packed(p, run, checkpoint, ctl.executor)?;
    let started = std::time::Instant::now();
    let mut storage = VecStorage::new(capacity(p, packed.grains.len()));
    let mut membranes = membrane_storage(p);
    let net_at = match p.barrier.kind {
        BarrierKind::Net => Some(settled_net(p, run)?),
        _ => None,
    };
    let (mut world, layout, net) = flow_world(
        &mut storage,
        &mut membranes,
        p,
        &packed.grains,
        net_at.as_deref(),
    )?;
    let sag = net.map(|n| n.max_deflection(&world).0);
    let dt = packing::flume_time_step(&mut world, p, packing::params(p), run)?;
    // The stream header's scenario digest: the flow's world as built, before its first step.
    let model_digest = world.digest();
    let grains = packed.grains.len();
    let sizes = Sizes::of(&world, grains);
    let total_mass = GrainView::of(&world, &sizes).mass();
    let mut inst = FlumeInstruments::new(layout.barrier_x_m, p.flume.width_m, p.release.seed)?;
    let rig = Rig {
        p,
        layout: &layout,
        net: net.as_ref(),
        sizes: &sizes,
        dt,
    };
    let mut out = RunOutput::default();
    let flow = follow_flow(&mut world, &rig, &mut inst, run, ctl, &mut out)?;
    let flow_wall_s = started.elapsed().as_secs_f64();
    if let Some(a) = flow.arrival.filter(|&a| a < instruments::TARE_S) {
        bail!(
            "the flow reached the barrier {a:.3} s after the gate opened, within the load \
             cell's zero balance ({} s): move the barrier down the flume \
             (model.flume.length_m) or shorten the reservoir (model.reservoir.length_m)",
            instruments::TARE_S
        );
    }
    out.frames.push(frame(&world, grains));
    let beams = inst.laser_points();
    let logged = inst.finish(model_digest, world.digest())?;
    let cost = report::Cost {
        total_mass,
        sag,
        packed: &packed,
        flow_wall_s,
    };
    let view = GrainView::of(&world, &sizes);
    out.summary = report::summary(&world, &view, &rig, &flow, &logged, beams, &cost);
    let escaped = out.summary["grains_escaped"].as_u64().unwrap_or(0);
    if escaped > 0 {
        eprintln!("warning: {escaped} grains left the flume through a wall (summary.json: grains_escaped)");
    }
    out.plots = plots(p);
    let profile = report::deposit_profile(&view, p.flume.length_m);
    let front_table = report::front_table(&logged.front_track);
    out.tables.push(flow.series);
    out.tables.push(profile);
    out.tables.extend(logged.tables);
    out.tables.push(front_table);
    out.recording = Some(logged.recording);
    Ok(out)
}

/// The flow's rig as the run loop and the summary read it.
struct Rig<'a> {
    p: &'a SmallFlumeParams,
    layout: &'a FlumeLayout,
    net: Option<&'a PanelIndex>,
    sizes: &'a Sizes,
    dt: f64,
}

/// What the flow phase recorded besides the instruments.
struct Flow {
    /// `timeseries.csv`: the truth every output interval.
    series: Table,
    /// When the front reached the barrier, s.
    arrival: Option<f64>,
    /// The run stopped because the deposit came to rest.
    rest: bool,
    /// The largest true barrier force, N.
    peak_true: f64,
    /// The net's largest deflection over the run, m (0 without a net).
    max_deflection: f64,
}

/// The flow from the gate's opening until the deposit is at rest or the run's duration is
/// up: steps the world, moves the gate, feeds the instruments, records the truth every
/// output interval and the ParaView frames every frame interval.
fn follow_flow(
    world: &mut World<'_>,
    rig: &Rig<'_>,
    inst: &mut FlumeInstruments,
    run: &RunSettings,
    ctl: &mut Control<'_>,
    out: &mut RunOutput,
) -> Result<Flow> {
    let (p, layout, dt) = (rig.p, rig.layout, rig.dt);
    let face = layout.barrier_x_m;
    let beams = inst.laser_points();
    let grains = rig.sizes.count();
    let every = (run.output_interval_s / dt).round().max(1.0) as u64;
    let frame_every = run
        .frame_interval_s
        .map(|f| (f / dt).round().max(1.0) as u64);
    let mut flow = Flow {
        series: Table::new(
            "timeseries",
            &[
                "time_s",
                "barrier_force_n",
                "front_m",
                "kinetic_j",
                "surface_1_m",
                "surface_2_m",
                "released_kg",
            ],
        ),
        arrival: None,
        rest: false,
        peak_true: 0.0,
        max_deflection: 0.0,
    };
    let mut ticker = Ticker::new(2000);
    let mut ke_peak = 0.0f64;
    let mut gate_v = Vec3::ZERO;
    let total_steps = (run.duration_s / dt).ceil() as u64;
    let mut step = 0u64;
    while step < total_steps {
        let v = gate_velocity(p, world.time());
        if v != gate_v {
            gate_v = v;
            world.walls_mut()[layout.gate as usize].velocity = v;
        }
        world.step_with(ctl.executor).map_err(core_err)?;
        step += 1;
        let t = world.time();
        let force = barrier_force(world, layout, rig.net);
        flow.peak_true = flow.peak_true.max(force);
        if let Some(net) = rig.net {
            flow.max_deflection = flow.max_deflection.max(net.max_deflection(world).0);
        }
        let view = GrainView::of(world, rig.sizes);
        let heights = [
            view.surface_height(beams[0].0, beams[0].1),
            view.surface_height(beams[1].0, beams[1].1),
        ];
        inst.step(t, force, heights)?;
        if step.is_multiple_of(every) {
            let front = view.front_x();
            inst.step_cameras(t, front)?;
            let ke = world.kinetic_energy();
            ke_peak = ke_peak.max(ke);
            if flow.arrival.is_none() && front >= face - ARRIVAL_M {
                flow.arrival = Some(t);
            }
            flow.series.push(vec![
                t,
                force,
                front,
                ke,
                heights[0],
                heights[1],
                view.mass_beyond(p.reservoir.length_m),
            ]);
            let settled = flow.arrival.is_some_and(|a| t >= a + FINAL_WINDOW_S);
            if settled && ke < REST_FRACTION * ke_peak {
                flow.rest = true;
                break;
            }
        }
        if frame_every.is_some_and(|f| step.is_multiple_of(f)) {
            out.frames.push(frame(world, grains));
        }
        if ticker.tick(ctl, t, run.duration_s) {
            out.interrupted = true;
            break;
        }
    }
    Ok(flow)
}

/// The true force on the barrier along the flume, N: the walls' contact forces (plate,
/// embankment), or the load the net passes to its clamps.
fn barrier_force(w: &World<'_>, layout: &FlumeLayout, net: Option<&PanelIndex>) -> f64 {
    match net {
        Some(net) => net.support_load(w).x,
        None => {
            let (first, count) = layout.barrier_walls;
            w.walls()[first as usize..(first + count) as usize]
                .iter()
                .map(|wall| wall.force.x)
                .sum()
        }
    }
}
