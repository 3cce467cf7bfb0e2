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
pub mod packing;

use super::{core_err, RunSettings, Ticker};
use crate::record::{Control, Curve, Frame, PlotSpec, PolyBody, RunOutput, Table};
use anyhow::{bail, Result};
use instruments::FlumeInstruments;
use measures::{Grains as GrainView, Sizes};
use ringnet_core::model::granular_flume::{
    add_grain, build_rig, capacity, gate_velocity, lattice_height, BarrierKind, FlumeLayout,
    SmallFlumeParams,
};
use ringnet_core::{Vec3, VecStorage, World};
use serde_json::{json, Map};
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
    let top = lattice_height(p, grains.len());
    if top > p.reservoir.gate_height_m {
        bail!(
            "the loose lattice of {} grains stands {top:.3} m high, above the gate \
             (model.reservoir.gate_height_m = {}): raise the gate to at least {:.3} m or \
             lengthen the reservoir (model.reservoir.length_m)",
            grains.len(),
            p.reservoir.gate_height_m,
            top
        );
    }
    let shortest = instruments::TARE_S.max(p.reservoir.gate_open_s);
    if run.duration_s <= shortest {
        bail!(
            "run.duration_s = {} must exceed the gate's opening and the load cell's zero \
             balance ({shortest} s)",
            run.duration_s
        );
    }
    let mut storage = VecStorage::new(capacity(grains.len()));
    let (mut world, _) = flow_world(&mut storage, p, &grains)?;
    packing::flume_time_step(&mut world, p, packing::params(p), run)
}

/// The flow's world: the rig and the grains at `grains`, at rest.
fn flow_world<'a>(
    storage: &'a mut VecStorage,
    p: &SmallFlumeParams,
    grains: &[packing::PackedGrain],
) -> Result<(World<'a>, FlumeLayout)> {
    let mut world = World::new(storage.buffers(), packing::params(p)).map_err(core_err)?;
    let layout = build_rig(&mut world, p).map_err(core_err)?;
    for g in grains {
        add_grain(
            &mut world,
            p,
            &layout,
            Vec3::from_array(g.pos),
            g.diameter,
            g.class,
        )
        .map_err(core_err)?;
    }
    Ok((world, layout))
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
    let mut storage = VecStorage::new(capacity(packed.grains.len()));
    let (mut world, layout) = flow_world(&mut storage, p, &packed.grains)?;
    let dt = packing::flume_time_step(&mut world, p, packing::params(p), run)?;
    let (width, gate_x) = (p.flume.width_m, p.reservoir.length_m);
    let face = layout.barrier_x_m;
    let mut inst = FlumeInstruments::new(face, width, p.release.seed)?;
    let beams = inst.laser_points();
    let sizes = Sizes::of(&world);
    let total_mass = GrainView::of(&world, &sizes).mass();
    let grains = world.node_count();
    let every = (run.output_interval_s / dt).round().max(1.0) as u64;
    let frame_every = run
        .frame_interval_s
        .map(|f| (f / dt).round().max(1.0) as u64);
    let mut series = Table::new(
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
    );
    let mut out = RunOutput::default();
    let mut ticker = Ticker::new(2000);
    let (mut ke_peak, mut arrival, mut peak_true) = (0.0f64, None::<f64>, 0.0f64);
    let mut gate_v = Vec3::ZERO;
    let total_steps = (run.duration_s / dt).ceil() as u64;
    let mut step = 0u64;
    let mut rest = false;
    while step < total_steps {
        let t = world.time();
        let v = gate_velocity(p, t);
        if v != gate_v {
            gate_v = v;
            world.walls_mut()[layout.gate as usize].velocity = v;
        }
        world.step_with(ctl.executor).map_err(core_err)?;
        step += 1;
        let t = world.time();
        let (first, count) = layout.barrier_walls;
        let force: f64 = world.walls()[first as usize..(first + count) as usize]
            .iter()
            .map(|w| w.force.x)
            .sum();
        peak_true = peak_true.max(force);
        let view = GrainView::of(&world, &sizes);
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
            if arrival.is_none() && front >= face - ARRIVAL_M {
                arrival = Some(t);
            }
            series.push(vec![
                t,
                force,
                front,
                ke,
                heights[0],
                heights[1],
                view.mass_beyond(gate_x),
            ]);
            if arrival.is_some_and(|a| t >= a + FINAL_WINDOW_S) && ke < REST_FRACTION * ke_peak {
                rest = true;
                break;
            }
        }
        if frame_every.is_some_and(|f| step.is_multiple_of(f)) {
            out.frames.push(frame(&world));
        }
        if ticker.tick(ctl, t, run.duration_s) {
            out.interrupted = true;
            break;
        }
    }
    let flow_wall_s = started.elapsed().as_secs_f64();
    out.frames.push(frame(&world));
    let view = GrainView::of(&world, &sizes);
    let logged = inst.finish(0, world.digest())?;
    // Truth-side figures.
    let end_t = world.time();
    let true_front: Vec<(f64, f64)> = series.rows.iter().map(|r| (r[0], r[2])).collect();
    let fit = |track: &[(f64, f64)]| front_velocity(track, face);
    let (t_arrive_1, t_impact) = (
        true_front
            .iter()
            .find(|(_, x)| *x >= beams[0].0)
            .map(|(t, _)| *t),
        arrival,
    );
    let flow_depth = match (t_arrive_1, t_impact) {
        (Some(a), Some(b)) => mean_in(&logged.depths[0], a, b),
        _ => f64::NAN,
    };
    let flow_depth_true = match (t_arrive_1, t_impact) {
        (Some(a), Some(b)) => {
            let pts: Vec<(f64, f64)> = series.rows.iter().map(|r| (r[0], r[4])).collect();
            mean_in(&pts, a, b)
        }
        _ => f64::NAN,
    };
    let load = logged
        .tables
        .iter()
        .find(|t| t.name == "load_cell")
        .map(|t| t.rows.iter().map(|r| (r[0], r[1])).collect::<Vec<_>>())
        .unwrap_or_default();
    let peak = load.iter().map(|r| r.1).fold(f64::NEG_INFINITY, f64::max);
    let final_force = mean_in(&load, end_t - FINAL_WINDOW_S, end_t + 1.0);
    let final_true = {
        let pts: Vec<(f64, f64)> = series.rows.iter().map(|r| (r[0], r[1])).collect();
        mean_in(&pts, end_t - FINAL_WINDOW_S, end_t + 1.0)
    };
    let escaped = view.escaped(width);
    let mut s = Map::new();
    s.insert("digest".into(), json!(format!("{:#018x}", world.digest())));
    s.insert("barrier".into(), json!(p.barrier.kind));
    s.insert("front_velocity_mps".into(), json!(fit(&logged.front_track)));
    s.insert("front_velocity_true_mps".into(), json!(fit(&true_front)));
    s.insert("flow_depth_m".into(), json!(flow_depth));
    s.insert("flow_depth_true_m".into(), json!(flow_depth_true));
    s.insert("peak_force_n".into(), json!(peak));
    s.insert("peak_force_true_n".into(), json!(peak_true));
    s.insert("final_force_n".into(), json!(final_force));
    s.insert("final_force_true_n".into(), json!(final_true));
    s.insert("peak_over_final".into(), json!(peak / final_force));
    s.insert("deposit_height_m".into(), json!(view.deposit_height(face)));
    s.insert("barrier_deflection_m".into(), json!(0.0));
    s.insert("net_strain".into(), json!(null));
    s.insert("released_mass_kg".into(), json!(view.mass_beyond(gate_x)));
    s.insert("total_mass_kg".into(), json!(total_mass));
    s.insert(
        "overtopped_mass_kg".into(),
        json!(view.mass_beyond(p.flume.length_m)),
    );
    s.insert("grains_escaped".into(), json!(escaped));
    s.insert("front_arrival_s".into(), json!(arrival));
    s.insert("at_rest".into(), json!(rest));
    s.insert("grains".into(), json!(grains));
    s.insert("dt_s".into(), json!(dt));
    s.insert("steps".into(), json!(world.steps()));
    s.insert("simulated_s".into(), json!(end_t));
    s.insert("stiffness_n_per_m".into(), json!(layout.stiffness_n_per_m));
    s.insert("sand_lambda".into(), json!(p.release.sand_lambda));
    s.insert("gravel_lambda".into(), json!(p.release.gravel_lambda));
    s.insert(
        "packed_from_checkpoint".into(),
        json!(packed.from_checkpoint),
    );
    s.insert("packing_simulated_s".into(), json!(packed.simulated_s));
    s.insert("packing_wall_s".into(), json!(packed.wall_s));
    s.insert(
        "packing_rms_speed_mps".into(),
        json!(packed.final_speed_mps),
    );
    s.insert("flow_wall_s".into(), json!(flow_wall_s));
    s.insert(
        "particle_steps_per_s".into(),
        json!(grains as f64 * world.steps() as f64 / flow_wall_s),
    );
    if escaped > 0 {
        eprintln!("warning: {escaped} grains left the flume through a wall (summary.json: grains_escaped)");
    }
    out.summary = s;
    out.plots = plots(p);
    let front_table = {
        let mut t = Table::new("front_measured", &["time_s", "front_m"]);
        for (time, x) in &logged.front_track {
            t.push(vec![*time, *x]);
        }
        t
    };
    out.tables.push(series);
    out.tables.extend(logged.tables);
    out.tables.push(front_table);
    out.recording = Some(logged.recording);
    Ok(out)
}

/// Front velocity: least-squares slope of the front positions between the fit bounds
/// upstream of the face; NaN with fewer than three points.
fn front_velocity(track: &[(f64, f64)], face: f64) -> f64 {
    let [far, near] = FRONT_FIT_UPSTREAM_M;
    let pts: Vec<(f64, f64)> = track
        .iter()
        .copied()
        .filter(|(_, x)| *x >= face - far && *x <= face - near)
        .collect();
    if pts.len() < 3 {
        return f64::NAN;
    }
    let n = pts.len() as f64;
    let (mt, mx) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (t, x) in &pts {
        sxy += (t - mt) * (x - mx);
        sxx += (t - mt) * (t - mt);
    }
    if sxx > 0.0 {
        sxy / sxx
    } else {
        f64::NAN
    }
}

/// Mean of the values at times in `[a, b]`; NaN if none.
fn mean_in(pts: &[(f64, f64)], a: f64, b: f64) -> f64 {
    let v: Vec<f64> = pts
        .iter()
        .filter(|(t, v)| *t >= a && *t <= b && v.is_finite())
        .map(|p| p.1)
        .collect();
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

fn plots(p: &SmallFlumeParams) -> Vec<PlotSpec> {
    let kind = match p.barrier.kind {
        BarrierKind::Rigid => "rigid barrier",
        BarrierKind::Embankment => "embankment",
    };
    let curve = |table: &str, x: &str, y: &str, label: &str| Curve {
        table: table.into(),
        x: x.into(),
        y: y.into(),
        label: label.into(),
        band: None,
    };
    vec![
        PlotSpec {
            file: "load_cell.png".into(),
            title: format!("Small flume, {kind}: force on the load cell"),
            x_label: "time since the gate opened (s)".into(),
            y_label: "force along the flume (N)".into(),
            curves: vec![
                curve("load_cell", "time_s", "measured_n", "load cell (tared)"),
                curve("load_cell", "time_s", "true_n", "true force on the barrier"),
            ],
        },
        PlotSpec {
            file: "flow_depth.png".into(),
            title: format!("Small flume, {kind}: flow depth under the lasers"),
            x_label: "time since the gate opened (s)".into(),
            y_label: "flow depth (m)".into(),
            curves: vec![
                curve(
                    "lasers",
                    "time_s",
                    "laser_1_measured_m",
                    "laser 1 (1.0 m upstream)",
                ),
                curve(
                    "lasers",
                    "time_s",
                    "laser_2_measured_m",
                    "laser 2 (0.5 m upstream)",
                ),
            ],
        },
        PlotSpec {
            file: "front.png".into(),
            title: format!("Small flume, {kind}: flow front"),
            x_label: "time since the gate opened (s)".into(),
            y_label: "front position along the flume (m)".into(),
            curves: vec![
                curve("timeseries", "time_s", "front_m", "true front"),
                curve("front_measured", "time_s", "front_m", "camera tracking"),
            ],
        },
    ]
}

/// A ParaView frame: the grains as points with their radius and speed.
fn frame(w: &World<'_>) -> Frame {
    let n = w.node_count();
    Frame {
        time_s: w.time(),
        bodies: vec![PolyBody {
            name: "grains".into(),
            points: (0..n).map(|i| w.position(i).to_array()).collect(),
            lines: vec![],
            point_data: vec![
                (
                    "radius_m".into(),
                    (0..n).map(|i| w.node(i).radius).collect(),
                ),
                (
                    "speed_mps".into(),
                    (0..n).map(|i| w.velocity(i).length()).collect(),
                ),
            ],
            cell_data: vec![],
        }],
    }
}
