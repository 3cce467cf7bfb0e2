//! The wire-mesh panel punch test (SPEC §6, issue 20): push the platter through the panel's
//! centre quasi-statically, record its reaction against its travel, the wires' tensions, the
//! post heads' deflection and the kinetic energy against the external work.
//!
//! Quasi-static check: the kinetic energy of the model (every free node) must stay below 1 %
//! of the external work (the platter's reaction integrated over its travel, trapezoid rule,
//! every step). The ratio is taken once the platter has travelled 10 % of its push: before
//! that the flat, slack panel is being picked up and the work is near zero, so any ratio is
//! meaningless (the curve of the ratio over the whole run is in `timeseries.csv`). A run whose
//! ratio exceeds 1 % fails its check: `summary.json` has `quasi_static_ok: false` (and the
//! run warns); the outputs are still written, so that one can see where it went wrong.

use super::tensile::slope;
use super::{build_world, core_err, RunSettings, Ticker};
use crate::record::{Control, Curve, Frame, PlotSpec, PolyBody, RunOutput, Table};
use crate::record::{Segment, SegmentPicture};
use anyhow::Result;
use ringnet_core::model::punch::{self, push_time};
use ringnet_core::model::punch::{PunchLayout, PunchParams};
use ringnet_core::{BondLaw, Params, Vec3, VecStorage, World};

pub mod instruments;
mod pace;
use instruments::PunchInstruments;
use pace::Pace;
use serde_json::{json, Map, Value};

/// The instruments' noise seed.
const INSTRUMENT_SEED: u64 = 20;
/// Travel fraction from which the quasi-static ratio is checked.
const CHECK_FROM: f64 = 0.1;
/// Largest kinetic energy over external work.
const KINETIC_LIMIT: f64 = 0.01;
/// Largest wire tension over its element's plateau force (the 5 % over the plateau).
const PLATEAU_LIMIT: f64 = 1.05;
/// The initial stiffness is the least-squares slope of the curve over this travel, m.
const INITIAL_TRAVEL: f64 = 0.1;
/// Points of the uniform travel grid the initial stiffness is fitted on.
const INITIAL_POINTS: usize = 101;

fn params(p: &PunchParams) -> Params {
    let mut q = Params::new(1e-6);
    q.gravity = Vec3::ZERO;
    q.global_damping = p.global_damping_per_s;
    q.local_damping = p.local_damping;
    q.max_contact_speed = 4.0 * p.push_speed_mps;
    q
}

/// Builds the punch test in scratch storage and checks it (parameters, capacity, time step).
pub fn prepare(p: &PunchParams, run: &RunSettings) -> Result<f64> {
    let mut storage = VecStorage::new(punch::capacity(p).map_err(core_err)?);
    let (_, _, dt) = build_world(&mut storage, params(p), run, |w| punch::build(w, p))?;
    let needed = push_time(p);
    if run.duration_s < needed {
        anyhow::bail!(
            "run.duration_s = {} is shorter than the push ({} m at {} m/s after a {} m ramp \
             takes {needed:.3} s): set run.duration_s to at least {:.3}",
            run.duration_s,
            p.push_m,
            p.push_speed_mps,
            p.ramp_m,
            1.05 * needed
        );
    }
    Ok(dt)
}

/// Runs the punch test.
pub fn run(p: &PunchParams, run: &RunSettings, ctl: &mut Control<'_>) -> Result<RunOutput> {
    let started = std::time::Instant::now();
    let mut storage = VecStorage::new(punch::capacity(p).map_err(core_err)?);
    let (mut world, layout, dt) =
        build_world(&mut storage, params(p), run, |w| punch::build(w, p))?;
    let platter = layout.platter as usize;
    let x0 = world.position(platter).x;
    let mut push = Push::new(&world, p, &layout);
    // The stream header's scenario digest: the world as built, before its first step.
    let model_digest = world.digest();
    let starts: Vec<Vec3> = push.heads.iter().map(|h| h.1).collect();
    let mut inst = PunchInstruments::new(&starts, INSTRUMENT_SEED)?;
    let mut deflections = vec![0.0; starts.len()];
    let mut curve = Table::new("force_displacement", &["displacement_m", "force_n"]);
    let mut series = Table::new(
        "timeseries",
        &[
            "time_s",
            "displacement_m",
            "force_n",
            "work_j",
            "kinetic_j",
            "kinetic_over_work",
            "platter_speed_mps",
        ],
    );
    let every = (run.output_interval_s / dt).round().max(1.0) as u64;
    let frame_every = run
        .frame_interval_s
        .map(|f| (f / dt).round().max(1.0) as u64);
    let mut out = RunOutput::default();
    let mut ticker = Ticker::new(2000);
    let mut pace = Pace::new(p);
    let total_steps = (run.duration_s / dt).ceil() as u64;
    let mut step = 0u64;
    while step < total_steps {
        let x = world.position(platter).x - x0;
        if x >= p.push_m {
            break;
        }
        pace.set_speed(&mut world, p, platter)?;
        world.step_with(ctl.executor).map_err(core_err)?;
        step += 1;
        let x = world.position(platter).x - x0;
        let force = -world.node(platter).force.x;
        push.add_work(x, force);
        for (d, (h, at)) in deflections.iter_mut().zip(&push.heads) {
            *d = world.position(*h).x - at.x;
        }
        inst.step(world.time(), force, &deflections)?;
        if step.is_multiple_of(every) {
            let kinetic = world.kinetic_energy();
            let ratio = push.row(&world, p, x, kinetic);
            pace.steer(p, kinetic, push.work, x);
            curve.push(vec![x, force]);
            series.push(vec![
                world.time(),
                x,
                force,
                push.work,
                kinetic,
                ratio,
                pace.set,
            ]);
        }
        if frame_every.is_some_and(|f| step.is_multiple_of(f)) {
            out.frames.push(frame(&world, &layout));
        }
        if ticker.tick(ctl, world.time(), run.duration_s) {
            out.interrupted = true;
            break;
        }
    }
    let last = frame(&world, &layout);
    let travel = world.position(platter).x - x0;
    out.pictures.push(tension_picture(&last, p, travel));
    out.frames.push(last);
    out.summary = punch_summary(&world, p, dt, started, &push, &curve);
    out.plots.push(curve_plot(p));
    out.tables.push(curve);
    out.tables.push(series);
    out.recording = Some(inst.finish(model_digest, world.digest())?);
    warn_failed_checks(&out, p, run, &push);
    Ok(out)
}

/// The plot of the force–displacement curve.
fn curve_plot(p: &PunchParams) -> PlotSpec {
    PlotSpec {
        file: "force_displacement.png".into(),
        title: format!(
            "Punch test, posts {:?}, D/L = {:.3}",
            p.post_case, p.platter_ratio
        ),
        x_label: "platter displacement (m)".into(),
        y_label: "platter force (N)".into(),
        curves: vec![Curve {
            table: "force_displacement".into(),
            x: "displacement_m".into(),
            y: "force_n".into(),
            label: "reaction on the platter".into(),
            band: None,
        }],
    }
}

/// A warning for each of the run's checks that failed (the summary has their flags).
fn warn_failed_checks(out: &RunOutput, p: &PunchParams, run: &RunSettings, push: &Push) {
    if out.summary["push_complete"] != true && !out.interrupted {
        eprintln!(
            "warning: the platter travelled {:.3} m of its {} m in run.duration_s = {} s (a \
             paced push slows down while the work is small): raise run.duration_s",
            out.summary["travel_m"].as_f64().unwrap_or(0.0),
            p.push_m,
            run.duration_s
        );
    }
    if push.ratio_max > KINETIC_LIMIT {
        eprintln!(
            "warning: the punch test was not quasi-static: kinetic energy reached {:.2} % of \
             the external work (limit 1 %; summary.json: quasi_static_ok = false); lower \
             model.push_speed_mps (or pace it: model.pace_kinetic_ratio), or raise \
             model.local_damping",
            100.0 * push.ratio_max
        );
    }
    if push.max_over_plateau > PLATEAU_LIMIT {
        eprintln!(
            "warning: a wire of the punch test carried {:.3} times its plateau force (limit \
             {PLATEAU_LIMIT}; summary.json: plateau_ok = false)",
            push.max_over_plateau
        );
    }
}

/// What a punch tracks from step to step.
struct Push {
    /// The post heads and their first positions.
    heads: Vec<(usize, Vec3)>,
    /// The panel's wire bonds, and each one's plateau force, N (a double twist's is two
    /// wires').
    wires: std::ops::Range<usize>,
    plateaus: Vec<f64>,
    /// External work on the platter, J (trapezoid rule, every step), and the force and
    /// travel of the previous step.
    work: f64,
    last_force: f64,
    last_x: f64,
    /// The largest kinetic energy over work from `CHECK_FROM` of the push on.
    ratio_max: f64,
    /// The largest wire tension, N, the largest over its element's plateau, and the
    /// largest post-head deflection, m, at the output rows.
    max_tension: f64,
    max_over_plateau: f64,
    max_head: f64,
}

impl Push {
    /// Nothing tracked yet, in the punch test built in `world` by `layout`.
    fn new(world: &World<'_>, p: &PunchParams, layout: &PunchLayout) -> Self {
        let first = layout.mesh.first_bond as usize;
        let wires = first..first + layout.mesh.bonds as usize;
        Push {
            heads: layout
                .posts
                .iter()
                .flatten()
                .map(|post| (post.head as usize, world.position(post.head as usize)))
                .collect(),
            plateaus: wires
                .clone()
                .map(|i| element_plateau(world, p, i))
                .collect(),
            wires,
            work: 0.0,
            last_force: 0.0,
            last_x: 0.0,
            ratio_max: 0.0,
            max_tension: 0.0,
            max_over_plateau: 0.0,
            max_head: 0.0,
        }
    }

    /// Adds the work of one step that ended at travel `x` with the platter's reaction `force`.
    fn add_work(&mut self, x: f64, force: f64) {
        self.work += 0.5 * (force + self.last_force) * (x - self.last_x);
        (self.last_force, self.last_x) = (force, x);
    }

    /// Tracks an output row at travel `x`; returns the row's kinetic energy over work.
    fn row(&mut self, world: &World<'_>, p: &PunchParams, x: f64, kinetic: f64) -> f64 {
        let ratio = if self.work > 0.0 {
            kinetic / self.work
        } else {
            0.0
        };
        if x >= CHECK_FROM * p.push_m {
            self.ratio_max = self.ratio_max.max(ratio);
        }
        for (i, cap) in self.wires.clone().zip(&self.plateaus) {
            let n = world.bond_axial(i);
            self.max_tension = self.max_tension.max(n);
            self.max_over_plateau = self.max_over_plateau.max(n / cap);
        }
        for (h, at) in &self.heads {
            self.max_head = self.max_head.max((world.position(*h) - *at).length());
        }
        ratio
    }
}

/// The summary of a punch begun at `started`: the model, the force–travel
/// `curve`'s figures, the wires, the post heads and the quasi-static check.
fn punch_summary(
    world: &World<'_>,
    p: &PunchParams,
    dt: f64,
    started: std::time::Instant,
    push: &Push,
    curve: &Table,
) -> Map<String, Value> {
    let xs: Vec<f64> = curve.rows.iter().map(|r| r[0]).collect();
    let ys: Vec<f64> = curve.rows.iter().map(|r| r[1]).collect();
    let travel = xs.last().copied().unwrap_or(0.0);
    let final_force = ys.last().copied().unwrap_or(0.0);
    let d = p.platter_diameter();
    let wires_over = push
        .wires
        .clone()
        .zip(&push.plateaus)
        .filter(|&(i, cap)| world.bond_axial(i) > PLATEAU_LIMIT * cap)
        .count();
    let energy = world.energy();
    let damped = energy.dissipated_local + energy.dissipated_global;
    let quasi_static_ok = push.ratio_max <= KINETIC_LIMIT;
    let plateau_ok = push.max_over_plateau <= PLATEAU_LIMIT;
    let mut s = Map::new();
    s.insert("digest".into(), json!(format!("{:#018x}", world.digest())));
    s.insert("steps".into(), json!(world.steps()));
    s.insert("simulated_s".into(), json!(world.time()));
    s.insert("dt_s".into(), json!(dt));
    s.insert("wall_s".into(), json!(started.elapsed().as_secs_f64()));
    s.insert("nodes".into(), json!(world.node_count()));
    s.insert("bonds".into(), json!(world.bonds().len()));
    s.insert("post_case".into(), json!(p.post_case));
    s.insert("posts".into(), json!(p.posts));
    s.insert("platter_diameter_m".into(), json!(d));
    s.insert("platter_ratio".into(), json!(p.platter_ratio));
    s.insert("travel_m".into(), json!(travel));
    s.insert("pace_kinetic_ratio".into(), json!(p.pace_kinetic_ratio));
    s.insert(
        "initial_stiffness_n_per_m".into(),
        json!(initial_stiffness(&xs, &ys)),
    );
    s.insert("final_force_n".into(), json!(final_force));
    s.insert(
        "final_force_over_diameter_n_per_m".into(),
        json!(final_force / d),
    );
    s.insert("max_wire_tension_n".into(), json!(push.max_tension));
    s.insert(
        "max_wire_tension_over_plateau".into(),
        json!(push.max_over_plateau),
    );
    s.insert("wires_over_plateau_5pct".into(), json!(wires_over));
    s.insert("plateau_ok".into(), json!(plateau_ok));
    s.insert("max_post_head_deflection_m".into(), json!(push.max_head));
    s.insert("external_work_j".into(), json!(push.work));
    s.insert("local_damping".into(), json!(p.local_damping));
    s.insert("damping_work_j".into(), json!(damped));
    s.insert(
        "damping_over_work".into(),
        json!(if push.work > 0.0 {
            damped / push.work
        } else {
            0.0
        }),
    );
    s.insert("kinetic_over_work_max".into(), json!(push.ratio_max));
    s.insert("quasi_static_ok".into(), json!(quasi_static_ok));
    // The run's checks: quasi-static, and no wire over its plateau by more than 5 %; a count
    // as well, for `sweep.csv` (which takes numbers only).
    // The loop ends at the step that takes the platter past its travel.
    let push_complete = push.last_x >= p.push_m;
    s.insert("push_complete".into(), json!(push_complete));
    let failed = (!quasi_static_ok) as u32 + (!plateau_ok) as u32 + (!push_complete) as u32;
    s.insert("checks_ok".into(), json!(failed == 0));
    s.insert("checks_failed".into(), json!(failed));
    s
}

/// The plateau force of bond `i` of the panel, N: its wire law's (a double twist's is two
/// wires'), a single wire's if it is no mesh wire.
fn element_plateau(world: &World<'_>, p: &PunchParams, i: usize) -> f64 {
    match world.bonds()[i].law {
        BondLaw::MeshWire(w) => w.params.plateau_force,
        _ => p.mesh.wire_plateau_n,
    }
}

/// A ParaView frame: the panel, selvedge and posts as lines with their axial force (the
/// wire tensions) as cell data, and the platter as a point with its radius.
fn frame(w: &World<'_>, layout: &PunchLayout) -> Frame {
    let n = layout.platter as usize;
    let points: Vec<[f64; 3]> = (0..n).map(|i| w.position(i).to_array()).collect();
    let bonds = w.bonds();
    let platter = w.node(n);
    Frame {
        time_s: w.time(),
        bodies: vec![
            PolyBody {
                name: "panel".into(),
                points,
                lines: bonds.iter().map(|b| [b.a, b.b]).collect(),
                point_data: vec![],
                cell_data: vec![(
                    "tension_n".into(),
                    (0..bonds.len()).map(|i| w.bond_axial(i)).collect(),
                )],
            },
            PolyBody {
                name: "platter".into(),
                points: vec![platter.pos.to_array()],
                lines: vec![],
                point_data: vec![("radius_m".into(), vec![platter.radius])],
                cell_data: vec![],
            },
        ],
    }
}

/// The picture of the wire tensions over the panel in a frame `f` (from [`frame`]) at the
/// platter's `travel`, m, seen along the push (+x: y grows to the left, z up): every wire,
/// selvedge and post element coloured by its axial tension, and the platter's outline.
fn tension_picture(f: &Frame, p: &PunchParams, travel: f64) -> SegmentPicture {
    let (panel, platter) = (&f.bodies[0], &f.bodies[1]);
    let yz = |i: u32| {
        let q = panel.points[i as usize];
        (q[1], q[2])
    };
    let tension = &panel.cell_data[0].1;
    let segments = panel
        .lines
        .iter()
        .zip(tension)
        .map(|(&[a, b], &value)| Segment {
            a: yz(a),
            b: yz(b),
            value,
        })
        .collect();
    let c = platter.points[0];
    SegmentPicture {
        file: "wire_tensions.png".into(),
        title: format!(
            "Wire tensions at {:.3} m of push, posts {:?}, D/L = {:.3}",
            travel, p.post_case, p.platter_ratio
        ),
        x_label: "y (m), seen along the push (+x)".into(),
        y_label: "z (m)".into(),
        x_leftwards: true,
        value_label: "axial tension (kN)".into(),
        value_scale: 1e-3,
        segments,
        circles: vec![(c[1], c[2], platter.point_data[0].1[0])],
    }
}

/// The least-squares slope of the force–displacement curve over the first
/// [`INITIAL_TRAVEL`] (or the whole travel, if the push was shorter), N/m, on a uniform grid
/// of travel (the curve interpolated linearly between its rows): the rows are equally
/// spaced in time, so a fit on them would weight each stretch of travel by the time a paced
/// push spent there, and its slope would depend on the pacing. `None` without travel.
fn initial_stiffness(xs: &[f64], ys: &[f64]) -> Option<f64> {
    let reach = xs.last().copied().unwrap_or(0.0).min(INITIAL_TRAVEL);
    if reach.is_nan() || reach <= 0.0 {
        return None;
    }
    let (grid, force): (Vec<f64>, Vec<f64>) = (0..INITIAL_POINTS)
        .map(|i| {
            let x = reach * i as f64 / (INITIAL_POINTS - 1) as f64;
            // The travel never falls: the first row at or past x, and the one before it.
            let k = xs.partition_point(|&v| v < x).min(xs.len() - 1);
            let f = if k == 0 || xs[k] <= x || xs[k] == xs[k - 1] {
                ys[k]
            } else {
                let s = (x - xs[k - 1]) / (xs[k] - xs[k - 1]);
                ys[k - 1] + s * (ys[k] - ys[k - 1])
            };
            (x, f)
        })
        .unzip();
    slope(&grid, &force, 0.0, reach)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fit weights travel, not time: a curve F = 300·x + 2000·x² sampled densely over
    /// its first 2 cm and sparsely after (a paced push's rows) gives the slope of the
    /// uniform grid, 300 + 2000·0.1 = 500 N/m (the least-squares line of a parabola over
    /// [0, X] has the slope of its secant), within 0.1 % (the interpolation's error); a
    /// push short of 0.1 m gives the slope over its own travel, and none without travel.
    #[test]
    fn the_initial_stiffness_weights_travel_not_time() {
        let curve = |x: f64| 300.0 * x + 2000.0 * x * x;
        let mut xs: Vec<f64> = (0..2000).map(|i| 0.02 * i as f64 / 2000.0).collect();
        xs.extend((0..=80).map(|i| 0.02 + 0.1 * i as f64 / 80.0));
        let ys: Vec<f64> = xs.iter().map(|&x| curve(x)).collect();
        let k = initial_stiffness(&xs, &ys).unwrap();
        assert!((k - 500.0).abs() < 0.5, "{k}");
        // On the rows themselves the dense first 2 cm pull the slope down by over 10 %.
        let time_weighted = slope(&xs, &ys, 0.0, INITIAL_TRAVEL).unwrap();
        assert!(time_weighted < 450.0, "{time_weighted}");
        // A 2 cm push: the slope over its travel, 300 + 2000·0.02 = 340 N/m at its last row
        // (0.02 less a step).
        let short = initial_stiffness(&xs[..2000], &ys[..2000]).unwrap();
        assert!((short - 340.0).abs() < 0.5, "{short}");
        assert_eq!(initial_stiffness(&[], &[]), None);
    }
}
