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
//! This module owns the procedure and the summary; [`probe`] the per-step measurements,
//! [`drawing`] the frames, tracked nodes and plots.

mod drawing;
mod probe;

use super::peaks::WindowPeaks;
use super::{core_err, set_time_step, RunSettings, Ticker};
use crate::instruments::{InstrumentSettings, Recorder};
use crate::record::{Control, GroundTruth, RigGeometry, RunOutput, Table};
use anyhow::Result;
use drawing::{frame, net_centre, plots, tracked_nodes};
use probe::Probe;
use ringnet_core::contact::PairKind;
use ringnet_core::model::flume::{
    self, add_flume, add_materials, boulder_node, capacity, tags, RockfallParams,
};
use ringnet_core::VecStorage;
use ringnet_core::{Capacity, Motion, Params, Vec3, World};
use serde_json::{json, Map, Value};

fn params(damping: f64) -> Params {
    let mut p = Params::new(1e-6);
    p.global_damping = damping;
    p.max_contact_speed = 12.0;
    p
}

/// Builds the model in scratch storage and checks it (parameters, capacity, time step, and
/// one step to see that no parts were built into each other).
pub fn check(p: &RockfallParams, run: &RunSettings) -> Result<()> {
    let mut storage = VecStorage::new(capacity(p));
    let mut world = World::new(storage.buffers(), params(p.procedure.settle_damping_per_s))
        .map_err(core_err)?;
    flume::build(&mut world, p).map_err(core_err)?;
    set_time_step(&mut world, params(p.procedure.settle_damping_per_s), run)?;
    world.step().map_err(core_err)?;
    refuse_initial_overlap(&world)
}

/// Energy drift, as a fraction of the boulder's kinetic energy at impact, above which a run
/// is reported as suspect. Sound runs stay below 0.1 % (test 2 measured: 5.1 J of 7.9 kJ
/// with its broken bond, 0.3 J with hinges); the fault of the broken wire ends (fixed)
/// moved it by 34 MJ, 4,000 times the impact energy.
const ENERGY_DRIFT_WARNING: f64 = 0.05;

/// The window of the instrument peaks, s: a 1 kHz acquisition chain, a 1000 fps camera.
const INSTRUMENT_WINDOW_S: f64 = 1e-3;

/// Largest contact force the parts of the model may press on each other with at its first
/// step, N. The hanging net starts at rest and clear of itself, so its first-step contact
/// forces are those of its weight (below 100 N); parts built into each other push apart with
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

/// Refuses a model whose parts were built into each other (after its first step).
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
                    "force at the first step, limit {:.0} kN): the layout puts them there. On ",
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

/// Rolls the boulder down the flume alone until it is `gap` from the nearest of `targets`
/// (positions and radii); returns its state and the time taken.
fn approach(
    p: &RockfallParams,
    targets: &[(Vec3, f64)],
    gap: f64,
    ctl: &mut Control<'_>,
    each_step: &mut dyn FnMut(f64, &ringnet_core::Node) -> Result<()>,
) -> Result<(ringnet_core::Node, f64)> {
    let cap = Capacity {
        nodes: 1,
        bonds: 0,
        walls: 4,
        shapes: 1,
        pairs: 8,
    };
    let mut storage = VecStorage::new(cap);
    let mut w = World::new(storage.buffers(), params(0.0)).map_err(core_err)?;
    let frame = flume::RigFrame::new(&p.flume);
    let (steel, granite) = add_materials(&mut w, &p.materials).map_err(core_err)?;
    add_flume(
        &mut w,
        &p.flume,
        &frame,
        steel,
        p.boulder.release_distance_m + 1.0,
    )
    .map_err(core_err)?;
    let idx = w
        .add_node(boulder_node(&p.boulder, &frame, granite))
        .map_err(core_err)? as usize;
    let mut prm = params(0.0);
    prm.dt = 1.0;
    w.set_params(prm);
    // Resolve the boulder's contact with the base plate well (the stability limit is ~1 ms).
    prm.dt = (0.1 * w.critical_dt()).min(2e-5);
    w.set_params(prm);
    w.prepare().map_err(core_err)?;
    let r = 0.5 * p.boulder.diameter_m;
    let limit = 20.0;
    let mut ticker = Ticker::new(5000);
    loop {
        w.step().map_err(core_err)?;
        let b = w.node(idx);
        each_step(w.time(), &b)?;
        let clear = targets
            .iter()
            .map(|(x, rr)| (b.pos - *x).length() - rr - r)
            .fold(f64::INFINITY, f64::min);
        if clear < gap {
            return Ok((b, w.time()));
        }
        if w.time() > limit {
            anyhow::bail!("the boulder did not reach the barrier within {limit} s of rolling (is the flume set up so that it rolls into the net?)");
        }
        if ticker.tick(ctl, 0.0, 1.0) {
            anyhow::bail!("interrupted during the approach");
        }
    }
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
    let proc_ = p.procedure;
    let mut world =
        World::new(storage.buffers(), params(proc_.settle_damping_per_s)).map_err(core_err)?;
    let layout = flume::build(&mut world, p).map_err(core_err)?;
    let dt = set_time_step(&mut world, params(proc_.settle_damping_per_s), run)?;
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
    let check_every = (0.01 / dt).round().max(1.0) as u64;
    let mut calm = 0;
    let boulder = layout.boulder as usize;
    // The first step shows whether parts were built into each other.
    world.step_with(ctl.executor).map_err(core_err)?;
    refuse_initial_overlap(&world)?;
    while world.time() < proc_.settle_max_s {
        world.step_with(ctl.executor).map_err(core_err)?;
        if world.steps() % check_every == 0 {
            calm = if world.kinetic_energy() < proc_.settle_kinetic_j {
                calm + 1
            } else {
                0
            };
            if calm >= 5 {
                break;
            }
        }
        if ticker.tick(ctl, world.time(), end_guess) {
            out.interrupted = true;
            return Ok(out);
        }
    }
    let settle_s = world.time();
    let settle_wall_s = wall_start.elapsed().as_secs_f64();
    let settle_ke = world.kinetic_energy();
    let ring_bonds = layout.net.bonds().start as usize..layout.net.bonds().end as usize;
    let settled_use = ring_bonds
        .clone()
        .filter_map(|i| world.bond_utilisation(i))
        .fold(0.0, f64::max);
    let mut prm = *world.params();
    prm.global_damping = proc_.impact_damping_per_s;
    world.set_params(prm);
    let net_nodes = layout.net.nodes().start as usize..layout.net.nodes().end as usize;
    let settled: Vec<Vec3> = net_nodes.clone().map(|i| world.position(i)).collect();

    // Instruments: placed against the settled net, fed from the release on (the logger's
    // zero balance sees the hanging net, its pre-trigger buffer the approach).
    let tracked = tracked_nodes(&layout, p);
    let centre = net_centre(&world, &layout);
    let mut recorder = if instruments.enabled {
        let rig = RigGeometry {
            barrier_centre: centre.to_array(),
            downslope: layout.frame.downslope.to_array(),
            up: layout.frame.net.y.to_array(),
            digest: world.digest(),
        };
        let ids: Vec<u32> = layout.transducers.iter().map(|t| t.0).collect();
        let mut rec = Recorder::new(instruments, &rig, &ids)?;
        if let Some(tap) = ctl.live.take() {
            rec.set_live(tap);
        }
        Some(rec)
    } else {
        None
    };
    let boulder_radius = world.node(boulder).radius;
    // The boulder's sphere shape exists from the first prepare on (parked or not).
    let probe = Probe {
        boulder_shape: world
            .shapes()
            .iter()
            .position(|s| s.a as usize == boulder && s.b as usize == boulder)
            .map(|k| k as u32),
        transducers: layout.transducers.iter().copied().collect(),
        net_nodes: net_nodes.clone(),
        settled,
        downslope: layout.frame.downslope,
    };
    let settled_reading = probe.read(&world);
    let settled_forces: Vec<(u32, f64)> = layout
        .transducers
        .iter()
        .zip(&settled_reading.transducers)
        .map(|(t, f)| (t.0, *f))
        .collect();
    let settled_points: Vec<[f64; 3]> = tracked
        .iter()
        .map(|&i| world.position(i).to_array())
        .collect();

    // 2. Approach, in a world of its own.
    let targets: Vec<(Vec3, f64)> = world
        .nodes()
        .enumerate()
        .filter(|(i, _)| *i != boulder)
        .map(|(_, n)| (n.pos, n.radius))
        .collect();
    let (rolled, approach_s) = {
        let mut feed = |t: f64, b: &ringnet_core::Node| -> Result<()> {
            if let Some(rec) = recorder.as_mut() {
                rec.step(&GroundTruth {
                    time_s: t,
                    transducers: &settled_forces,
                    boulder: b.pos.to_array(),
                    boulder_radius,
                    net_points: &settled_points,
                    impact_force_n: 0.0,
                })?;
            }
            Ok(())
        };
        approach(p, &targets, 0.02, ctl, &mut feed)?
    };
    world
        .edit_node(boulder, |b| {
            b.pos = rolled.pos;
            b.vel = rolled.vel;
            b.rot = rolled.rot;
            b.angvel = rolled.angvel;
            b.motion = Motion::Free;
        })
        .map_err(core_err)?;
    world.prepare().map_err(core_err)?;
    let release_time = world.time() - approach_s;
    let impact_speed = rolled.vel.length();

    // 3. Impact.
    let mut cols: Vec<String> = [
        "time_s",
        "boulder_x_m",
        "boulder_y_m",
        "boulder_z_m",
        "boulder_vx_mps",
        "boulder_vy_mps",
        "boulder_vz_mps",
        "boulder_speed_mps",
        "net_elongation_m",
        "impact_force_n",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for (id, _, _) in &probe.transducers {
        cols.push(format!("transducer_{id}_n"));
    }
    for c in [
        "kinetic_j",
        "bond_strain_j",
        "contact_strain_j",
        "gravitational_j",
        "dissipated_j",
        "energy_balance_j",
        "bonds_broken",
    ] {
        cols.push(c.to_string());
    }
    let col_refs: Vec<&str> = cols.iter().map(|s| s.as_str()).collect();
    let mut series = Table::new("timeseries", &col_refs);
    let every = (run.output_interval_s / dt).round().max(1.0) as u64;
    // Frames on rows: a whole number of output intervals apart.
    let frame_every = run
        .frame_interval_s
        .map(|f| every * (f / (every as f64 * dt)).round().max(1.0) as u64);
    let mut first_contact: Option<f64> = None;
    // Signal 0 is the impact force, 1..=n the transducer readings, n+1..=2n the forces the
    // links transmit: peaks over 1 ms windows from the first contact on (what the 1 kHz
    // transducer chain and the 1000 fps cameras see) beside per-step maxima, and means over
    // each output interval for the time series.
    let n_tr = probe.transducers.len();
    let mut instrument = WindowPeaks::new(1 + 2 * n_tr, INSTRUMENT_WINDOW_S, dt);
    let mut row_means = WindowPeaks::new(1 + n_tr, every as f64 * dt, dt);
    // The energy balance at the first output row, and its largest departure since.
    let (mut balance_ref, mut energy_drift) = (None::<f64>, 0.0f64);
    // Energy the contacts gave back beyond what they stored: the negative increments of
    // their dissipation between output rows, and the core's count of the negative steps.
    let (mut last_contact_dissipation, mut created_rows) = (None::<f64>, 0.0f64);
    let (mut created_ref, mut created_steps) = (None::<f64>, 0.0f64);
    let (mut max_el, mut max_el_t, mut vz_at_max) = (0.0f64, 0.0f64, 0.0f64);
    let rope_bonds =
        layout.rope.first_bond as usize..(layout.rope.first_bond + layout.rope.bonds) as usize;
    let mut peak_rope: f64 = 0.0;
    // The ring bond nearest to breaking after first contact: (utilisation, bond, time).
    let mut peak_use = (0.0f64, 0usize, 0.0f64);
    let t_handoff = world.time();
    // Wall clock at the first contact: the impact phase's real-time factor is timed from it.
    let mut contact_wall: Option<std::time::Instant> = None;
    let mut k: u64 = 0;
    while world.time() - t_handoff < run.duration_s {
        world.step_with(ctl.executor).map_err(core_err)?;
        k += 1;
        let r = probe.read(&world);
        let t = world.time();
        if first_contact.is_none() && r.impact_force > 0.0 {
            first_contact = Some(t);
            contact_wall = Some(std::time::Instant::now());
        }
        let b = world.node(boulder);
        for i in rope_bonds.clone() {
            peak_rope = peak_rope.max(world.bond_axial(i));
        }
        row_means.push(
            t,
            std::iter::once(r.impact_force).chain(r.transducers.iter().copied()),
        );
        if let Some(t0) = first_contact {
            instrument.push(
                t - t0,
                std::iter::once(r.impact_force)
                    .chain(r.transducers.iter().copied())
                    .chain(r.transmitted.iter().copied()),
            );
            for i in ring_bonds.clone() {
                if let Some(u) = world.bond_utilisation(i) {
                    if u > peak_use.0 {
                        peak_use = (u, i, t - t0);
                    }
                }
            }
            if r.elongation > max_el {
                max_el = r.elongation;
                max_el_t = t - t0;
                vz_at_max = b.vel.z;
            }
        }
        if let Some(rec) = recorder.as_mut() {
            let forces: Vec<(u32, f64)> = probe
                .transducers
                .iter()
                .zip(&r.transducers)
                .map(|(t, f)| (t.0, *f))
                .collect();
            let points: Vec<[f64; 3]> = tracked
                .iter()
                .map(|&i| world.position(i).to_array())
                .collect();
            rec.step(&GroundTruth {
                time_s: t - release_time,
                transducers: &forces,
                boulder: b.pos.to_array(),
                boulder_radius,
                net_points: &points,
                impact_force_n: r.impact_force,
            })?;
        }
        if k.is_multiple_of(every) {
            let e = world.energy();
            let reference = *balance_ref.get_or_insert(e.balance());
            energy_drift = energy_drift.max((e.balance() - reference).abs());
            if let Some(last) = last_contact_dissipation {
                created_rows += (last - e.dissipated_contact).max(0.0);
            }
            last_contact_dissipation = Some(e.dissipated_contact);
            created_steps = e.created_contact - *created_ref.get_or_insert(e.created_contact);
            let means = row_means.last_means();
            let mut row = vec![
                t - release_time,
                b.pos.x,
                b.pos.y,
                b.pos.z,
                b.vel.x,
                b.vel.y,
                b.vel.z,
                b.vel.length(),
                r.elongation,
                means[0],
            ];
            row.extend(&means[1..]);
            row.extend([
                e.kinetic,
                e.bond_strain,
                e.contact_strain,
                e.gravitational,
                e.dissipated(),
                e.balance(),
                world.bonds_broken() as f64,
            ]);
            series.push(row);
        }
        if let Some(fe) = frame_every {
            if k.is_multiple_of(fe) {
                out.frames.push(frame(&world, &layout, t - release_time));
            }
        }
        if let Some(t0) = first_contact {
            if t - t0 > proc_.after_contact_s {
                break;
            }
        }
        if ticker.tick(
            ctl,
            world.time() - t_handoff,
            run.duration_s.min(proc_.after_contact_s + 0.05),
        ) {
            out.interrupted = true;
            break;
        }
    }

    if let Some(mut rec) = recorder {
        rec.set_state_digest(world.digest());
        out.recording = Some(rec.finish()?);
    }
    let mut s = Map::new();
    s.insert("digest".into(), json!(format!("{:#018x}", world.digest())));
    s.insert("steps".into(), json!(world.steps()));
    s.insert("simulated_s".into(), json!(world.time() + approach_s));
    s.insert("dt_s".into(), json!(dt));
    s.insert("settle_s".into(), json!(settle_s));
    s.insert("settle_kinetic_j".into(), json!(settle_ke));
    s.insert("approach_s".into(), json!(approach_s));
    s.insert(
        "first_contact_s".into(),
        first_contact
            .map(|t| json!(t - release_time))
            .unwrap_or(Value::Null),
    );
    s.insert("impact_speed_mps".into(), json!(impact_speed));
    s.insert("boulder_mass_kg".into(), json!(world.node(boulder).mass));
    let (win, step) = (&instrument.window_peak, &instrument.step_peak);
    s.insert("peak_impact_force_n".into(), json!(win[0].0));
    s.insert("peak_impact_force_time_s".into(), json!(win[0].1));
    s.insert("peak_impact_force_step_n".into(), json!(step[0].0));
    s.insert("peak_impact_force_step_time_s".into(), json!(step[0].1));
    let list: Vec<Value> = probe
        .transducers
        .iter()
        .enumerate()
        .map(|(k, (id, _, _))| {
            let (reading, full) = (1 + k, 1 + n_tr + k);
            json!({
                "id": id,
                "peak_n": win[reading].0,
                "peak_time_s": win[reading].1,
                "peak_transmitted_n": win[full].0,
                "peak_step_n": step[reading].0,
                "peak_step_time_s": step[reading].1,
                "peak_transmitted_step_n": step[full].0,
            })
        })
        .collect();
    s.insert("transducers".into(), Value::Array(list));
    let largest = |p: &[(f64, f64)]| p[1..=n_tr].iter().map(|p| p.0).fold(0.0, f64::max);
    s.insert("peak_transducer_force_n".into(), json!(largest(win)));
    s.insert("peak_transducer_force_step_n".into(), json!(largest(step)));
    s.insert("max_elongation_m".into(), json!(max_el));
    s.insert("max_elongation_time_s".into(), json!(max_el_t));
    s.insert("boulder_vz_at_max_elongation_mps".into(), json!(vz_at_max));
    s.insert("peak_rope_tension_n".into(), json!(peak_rope));
    s.insert("rope_slack_m".into(), json!(layout.rope_slack_m));
    s.insert("bonds_broken".into(), json!(world.bonds_broken()));
    // How near the intact ring bonds came to SPEC's strength criterion (1 breaks a bond): the
    // margin behind "no broken bonds".
    let (use_max, use_bond, use_t) = peak_use;
    s.insert("settled_bond_utilisation".into(), json!(settled_use));
    s.insert("peak_bond_utilisation".into(), json!(use_max));
    s.insert(
        "peak_bond_utilisation_ring".into(),
        json!(world.tag(world.bonds()[use_bond].a as usize)),
    );
    s.insert("peak_bond_utilisation_bond".into(), json!(use_bond));
    s.insert("peak_bond_utilisation_time_s".into(), json!(use_t));
    // A conserved balance that moves by more than a few per cent of the impact energy means
    // the run is not to be trusted (a time step near the limit or a fault in the model): say so.
    let impact_energy = 0.5 * world.node(boulder).mass * impact_speed * impact_speed;
    let drift_ratio = energy_drift / impact_energy;
    s.insert("energy_drift_j".into(), json!(energy_drift));
    s.insert("energy_drift_ratio".into(), json!(drift_ratio));
    s.insert("contact_energy_created_j".into(), json!(created_rows));
    s.insert(
        "contact_energy_created_ratio".into(),
        json!(created_rows / impact_energy),
    );
    s.insert("contact_energy_created_step_j".into(), json!(created_steps));
    if drift_ratio > ENERGY_DRIFT_WARNING {
        log::warn!(
            "the energy balance moved by {energy_drift:.0} J, {:.1} % of the boulder's {impact_energy:.0} J \
             at impact (more than {:.0} %): the run's figures are suspect",
            100.0 * drift_ratio,
            100.0 * ENERGY_DRIFT_WARNING
        );
    }
    let broken: Vec<Value> = world
        .bonds()
        .iter()
        .enumerate()
        .filter(|(_, b)| b.broken)
        .map(|(i, b)| {
            let (part, tag) = part_of(world.tag(b.a as usize));
            json!({"bond": i, "part": part, "tag": tag})
        })
        .collect();
    s.insert("broken_bonds".into(), Value::Array(broken));
    s.insert("nodes".into(), json!(world.node_count()));
    s.insert("bonds".into(), json!(world.bonds().len()));
    s.insert(
        "compute_s".into(),
        json!(wall_start.elapsed().as_secs_f64()),
    );
    // Wall-clock figures (left out of sweep tables): the settle, and the impact phase from
    // the first contact to the end of the run with its real-time factor.
    s.insert("settle_wall_s".into(), json!(settle_wall_s));
    if let (Some(t0), Some(w0)) = (first_contact, contact_wall) {
        let wall = w0.elapsed().as_secs_f64();
        s.insert("impact_wall_s".into(), json!(wall));
        s.insert(
            "impact_realtime_factor".into(),
            json!((world.time() - t0) / wall.max(1e-9)),
        );
    }
    out.summary = s;
    out.plots = plots(&probe.transducers);
    out.tables.push(series);
    Ok(out)
}
