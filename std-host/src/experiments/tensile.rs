//! The quasi-static calibration tests: a ring (or a group of rings) pulled between two bars,
//! and a rope pulled at one end (SPEC §4). Writes the force–displacement curve.

use super::{build_world, build_world_with_loops, contact_normal, core_err, RunSettings, Ticker};
use crate::record::{Control, Curve, PlotSpec, RunOutput, Table};
use anyhow::Result;
use ringnet_core::contact::PairKind;
use ringnet_core::model::net::NetIndex;
use ringnet_core::model::tensile::ring::{self, contact_speed_bound, RingTensileParams};
use ringnet_core::model::tensile::rope::{self, RopeTensileParams};
use ringnet_core::ring_loop::RingLoopStorage;
use ringnet_core::VecStorage;
use ringnet_core::{BondLaw, Energy, Params, Vec3, World};
use serde_json::{json, Map, Value};
use std::collections::BTreeMap;

fn params(damping: f64, contact_speed: f64) -> Params {
    let mut p = Params::new(1e-6);
    // The calibration rigs hold the rings in a frame; gravity (0.37 kg of ring) is negligible
    // against forces of kN and is left out.
    p.gravity = Vec3::ZERO;
    p.global_damping = damping;
    p.max_contact_speed = contact_speed;
    p
}

/// Run parameters of the ring rig: its time step covers the contacts of wires pressed by
/// the break load ([`contact_speed_bound`]).
fn ring_params(p: &RingTensileParams) -> Params {
    params(p.global_damping_per_s, contact_speed_bound(p))
}

/// Run parameters of the rope rig.
fn rope_params(p: &RopeTensileParams) -> Params {
    params(p.global_damping_per_s, 1.0)
}

/// Factor on `run.dt_safety` for coarse rings in the rig. At the full safety the octagons'
/// loaded links go unstable once they carry about 30 kN (kinetic energy growing tenfold every
/// 1.5 mm of pull, then bonds breaking at 25–65 % of the fine ring's load), a mode the
/// stability estimate misses (not found yet); at 0.5 of it every coarse pull ran stably and
/// broke within 1 % of the fine load (single ring, chain of three). Fine rings: 1.
const COARSE_RIG_DT_FACTOR: f64 = 0.5;

/// `run` with the time-step safety the rig uses for `p`'s rings.
fn rig_run(p: &RingTensileParams, run: &RunSettings) -> RunSettings {
    let mut run = run.clone();
    if p.ring.is_coarse() {
        run.dt_safety *= COARSE_RIG_DT_FACTOR;
    }
    run
}

/// Builds the ring test in scratch storage and checks it (parameters, time step).
pub fn prepare_ring(p: &RingTensileParams, run: &RunSettings) -> Result<f64> {
    let mut storage = VecStorage::new(ring::capacity(p));
    let mut loops = RingLoopStorage::new(ring::loop_capacity(p));
    let (_, _, dt) = build_rig(&mut storage, &mut loops, p, run)?;
    Ok(dt)
}

/// Builds the ring rig of `p` into `storage` and `loops` (the link tier's ring loops).
fn build_rig<'a>(
    storage: &'a mut VecStorage,
    loops: &'a mut RingLoopStorage,
    p: &RingTensileParams,
    run: &RunSettings,
) -> crate::Result<(World<'a>, ring::TensileLayout, f64)> {
    let params = ring_params(p);
    build_world_with_loops(storage, loops.buffers(), params, &rig_run(p, run), |w| {
        ring::build(w, p)
    })
}

/// Slope of `y` against `x` by least squares over the rows with `lo ≤ x ≤ hi`.
pub fn slope(x: &[f64], y: &[f64], lo: f64, hi: f64) -> Option<f64> {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, _)| **a >= lo && **a <= hi)
        .map(|(a, b)| (*a, *b))
        .collect();
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Runs a ring tensile test.
pub fn run_ring(
    p: &RingTensileParams,
    run: &RunSettings,
    ctl: &mut Control<'_>,
) -> Result<RunOutput> {
    let mut storage = VecStorage::new(ring::capacity(p));
    let mut loops = RingLoopStorage::new(ring::loop_capacity(p));
    let (mut world, layout, dt) = build_rig(&mut storage, &mut loops, p, run)?;
    let top: Vec<usize> = layout.top_bars.iter().map(|&i| i as usize).collect();
    // The link tier's taut group starts at the fine rig's displacement of its slack.
    let y0 = world.position(top[0]).y - layout.displacement_offset;
    let mut curve = Table::new("force_displacement", &["displacement_m", "force_n"]);
    let mut series = Table::new(
        "timeseries",
        &[
            "time_s",
            "displacement_m",
            "force_n",
            "kinetic_j",
            "strain_energy_j",
            "bonds_broken",
            "width_m",
        ],
    );
    let every = (run.output_interval_s / dt).round().max(1.0) as u64;
    let mut ticker = Ticker::new(2000);
    let mut out = RunOutput::default();
    let mut pull = Pull::default();
    let total_steps = (run.duration_s / dt).ceil() as u64;
    for step in 1..=total_steps {
        world.step_with(ctl.executor).map_err(core_err)?;
        let disp = world.position(top[0]).y - y0;
        let force = -top.iter().map(|&i| world.node(i).force.y).sum::<f64>();
        let e = world.energy();
        pull.observe(&world, layout.net.as_ref(), disp, force, &e);
        if step % every == 0 {
            curve.push(vec![disp, force]);
            series.push(vec![
                world.time(),
                disp,
                force,
                e.kinetic,
                e.bond_strain + e.loop_strain,
                world.bonds_broken() as f64,
                group_width(&world, layout.net.as_ref()),
            ]);
        }
        if let Some((t, _, _)) = pull.broke {
            if world.time() > t + 20.0 * run.output_interval_s {
                break;
            }
        }
        if ticker.tick(ctl, world.time(), run.duration_s) {
            out.interrupted = true;
            break;
        }
    }
    out.summary = ring_summary(&world, p, dt, &pull, &curve);
    out.plots.push(PlotSpec {
        file: "force_displacement.png".into(),
        title: "Ring tensile test".into(),
        x_label: "displacement (m)".into(),
        y_label: "force (N)".into(),
        curves: vec![Curve {
            table: "force_displacement".into(),
            x: "displacement_m".into(),
            y: "force_n".into(),
            label: "force on the moving bar".into(),
            band: None,
        }],
    });
    out.tables.push(curve);
    out.tables.push(series);
    Ok(out)
}

/// The group's width across the pull (x), m: the extent of its ring nodes' centres (a bead
/// net's nodes; in the link tier every node is a ring's).
fn group_width(world: &World<'_>, net: Option<&NetIndex>) -> f64 {
    let nodes = match net {
        Some(n) => n.first_node as usize..(n.first_node + n.node_count) as usize,
        None => 0..world.node_count(),
    };
    let (lo, hi) = nodes.fold((f64::MAX, f64::MIN), |(lo, hi), i| {
        let x = world.position(i).x;
        (lo.min(x), hi.max(x))
    });
    hi - lo
}

/// What a ring pull tracks from step to step.
#[derive(Default)]
struct Pull {
    /// The highest bar force, N, and the displacement there, m.
    peak: f64,
    peak_disp: f64,
    /// The largest ratio of kinetic to strain energy while the rings carry load, unbroken.
    max_ratio: f64,
    /// (time, displacement, force) when the first bond broke.
    broke: Option<(f64, f64, f64)>,
    /// The breaking bonds' combined stress (the seed's criterion) and axial force (the
    /// hinged law's).
    break_stress: f64,
    break_axial: f64,
    /// The links at the highest bar force before any bond broke, and that force.
    links_at_peak: Vec<LinkForces>,
    link_peak: f64,
    /// The last step's (displacement, force).
    last: (f64, f64),
}

impl Pull {
    /// Tracks one step: the bar `force` at displacement `disp`, the energies `e`.
    fn observe(
        &mut self,
        world: &World<'_>,
        net: Option<&NetIndex>,
        disp: f64,
        force: f64,
        e: &Energy,
    ) {
        if force > self.peak {
            self.peak = force;
            self.peak_disp = disp;
            if let Some(net) = net.filter(|n| self.broke.is_none() && n.rings() > 1) {
                self.links_at_peak = link_forces(world, net);
                self.link_peak = force;
            }
        }
        // A bond (bead rings) or a ring loop (the link tier's wires) broke.
        let loop_broke = world.ring_loops().iter().any(|l| l.is_broken());
        if (world.stats().bonds_broken > 0 || loop_broke) && self.broke.is_none() {
            // A loop lets go within its step (the step's force is already without it): its
            // break is at the step before.
            let (d, f) = if loop_broke { self.last } else { (disp, force) };
            self.broke = Some((world.time(), d, f));
            for (k, b) in world.bonds().iter().enumerate() {
                if b.broken {
                    if let BondLaw::Beam(beam) = b.law {
                        let (a, i, r) = (
                            beam.params.area(),
                            beam.params.inertia(),
                            beam.params.radius,
                        );
                        let l = world.bond_loads(k);
                        self.break_stress = self
                            .break_stress
                            .max(l.axial / a + r * l.bending_a.max(l.bending_b) / i);
                        self.break_axial = self.break_axial.max(l.axial);
                    }
                }
            }
        }
        // Quasi-static check once the ring carries load (strain energy above 10 mJ: before
        // that the ring only swings into place and kinetic energy of its carried motion
        // dominates any ratio).
        // (A link ring's strain is its loops'.)
        let strain = e.bond_strain + e.loop_strain;
        if self.broke.is_none() && strain > 1e-2 {
            self.max_ratio = self.max_ratio.max(e.kinetic / strain);
        }
        self.last = (disp, force);
    }
}

/// The summary of a ring pull: peak and breaking loads, the stiffnesses from the
/// force–displacement `curve`, the quasi-static check, the links at the peak.
fn ring_summary(
    world: &World<'_>,
    p: &RingTensileParams,
    dt: f64,
    pull: &Pull,
    curve: &Table,
) -> Map<String, Value> {
    let xs: Vec<f64> = curve.rows.iter().map(|r| r[0]).collect();
    let ys: Vec<f64> = curve.rows.iter().map(|r| r[1]).collect();
    let broke = pull.broke;
    let end = broke.map(|b| b.1).unwrap_or(pull.peak_disp);
    let soft = slope(&xs, &ys, 0.05 * end, 0.3 * end);
    let stiff = slope(&xs, &ys, 0.9 * end, 0.995 * end);
    let if_broken = |x: f64| {
        if broke.is_some() {
            json!(x)
        } else {
            Value::Null
        }
    };
    let mut s = Map::new();
    s.insert("digest".into(), json!(format!("{:#018x}", world.digest())));
    s.insert("steps".into(), json!(world.steps()));
    s.insert("simulated_s".into(), json!(world.time()));
    s.insert("dt_s".into(), json!(dt));
    s.insert("peak_force_n".into(), json!(pull.peak));
    s.insert("displacement_at_peak_m".into(), json!(pull.peak_disp));
    s.insert("bonds_broken".into(), json!(world.bonds_broken()));
    let loops_broken = world.ring_loops().iter().filter(|l| l.is_broken()).count();
    s.insert("ring_loops_broken".into(), json!(loops_broken));
    s.insert(
        "breaking_force_n".into(),
        broke.map(|b| json!(b.2)).unwrap_or(Value::Null),
    );
    s.insert(
        "breaking_displacement_m".into(),
        broke.map(|b| json!(b.1)).unwrap_or(Value::Null),
    );
    s.insert("breaking_stress_pa".into(), if_broken(pull.break_stress));
    s.insert("breaking_axial_force_n".into(), if_broken(pull.break_axial));
    s.insert("ring_law".into(), json!(p.ring.law));
    s.insert(
        "tensile_strength_pa".into(),
        json!(p.ring.tensile_strength_pa),
    );
    s.insert("bundle_break_force_n".into(), json!(p.ring.break_force()));
    s.insert(
        "bending_stiffness_n_per_m".into(),
        soft.map(|v| json!(v)).unwrap_or(Value::Null),
    );
    s.insert(
        "tensile_stiffness_n_per_m".into(),
        stiff.map(|v| json!(v)).unwrap_or(Value::Null),
    );
    s.insert(
        "stiffness_ratio".into(),
        match (soft, stiff) {
            (Some(a), Some(b)) if a > 0.0 => json!(b / a),
            _ => Value::Null,
        },
    );
    s.insert("max_kinetic_to_strain".into(), json!(pull.max_ratio));
    let links: Vec<Value> = pull
        .links_at_peak
        .iter()
        .map(|l| {
            json!({
                "rings": [l.rings.0, l.rings.1],
                "normal_resultant_n": l.normal_resultant,
                "total_resultant_n": l.total_resultant,
                "normal_sum_n": l.normal_sum,
            })
        })
        .collect();
    s.insert("links_at_peak".into(), Value::Array(links));
    s.insert("links_at_peak_force_n".into(), json!(pull.link_peak));
    s
}

/// The forces between two linked rings of a group at one step: what a transducer reads (the
/// magnitude of the resultant of their normal contact forces), the magnitude of the resultant
/// of their whole contact forces (normal and friction: in quasi-static equilibrium the force
/// the link transmits), and the plain sum of the normal forces' magnitudes.
#[derive(Clone, Copy, Debug)]
struct LinkForces {
    rings: (u32, u32),
    normal_resultant: f64,
    total_resultant: f64,
    normal_sum: f64,
}

/// [`LinkForces`] of every pair of rings in contact, in ring order.
fn link_forces(world: &World<'_>, net: &NetIndex) -> Vec<LinkForces> {
    let shapes = world.shapes();
    let ring_of = |shape: u32| {
        let node = shapes[shape as usize].a;
        net.nodes()
            .contains(&node)
            .then(|| (node - net.first_node) / net.nodes_per_ring)
    };
    let mut links: BTreeMap<(u32, u32), (Vec3, Vec3, f64)> = BTreeMap::new();
    for p in world.pairs() {
        if !p.touching || p.kind != PairKind::Shapes {
            continue;
        }
        let (Some(ra), Some(rb)) = (ring_of(p.i), ring_of(p.j)) else {
            continue;
        };
        if ra == rb {
            continue;
        }
        // Forces on the lower-numbered ring.
        let sign = if ra < rb { 1.0 } else { -1.0 };
        let e = links.entry((ra.min(rb), ra.max(rb))).or_default();
        e.0 += contact_normal(world, shapes, p) * (sign * p.loads.normal_force);
        e.1 += p.loads.force * sign;
        e.2 += p.loads.normal_force;
    }
    links
        .into_iter()
        .map(|(rings, (n, t, sum))| LinkForces {
            rings,
            normal_resultant: n.length(),
            total_resultant: t.length(),
            normal_sum: sum,
        })
        .collect()
}

/// Builds the rope test in scratch storage and checks it.
pub fn prepare_rope(p: &RopeTensileParams, run: &RunSettings) -> Result<f64> {
    let mut storage = VecStorage::new(rope::capacity(p));
    let (_, _, dt) = build_world(&mut storage, rope_params(p), run, |w| rope::build(w, p))?;
    Ok(dt)
}

/// Runs the rope tensile test; back-calculates the modulus from the force–strain slope.
pub fn run_rope(
    p: &RopeTensileParams,
    run: &RunSettings,
    ctl: &mut Control<'_>,
) -> Result<RunOutput> {
    let mut storage = VecStorage::new(rope::capacity(p));
    let (mut world, rope, dt) =
        build_world(&mut storage, rope_params(p), run, |w| rope::build(w, p))?;
    let last = (rope.first_node + rope.nodes - 1) as usize;
    let x0 = world.position(last).x;
    let mut curve = Table::new("force_displacement", &["displacement_m", "force_n"]);
    let every = (run.output_interval_s / dt).round().max(1.0) as u64;
    let total_steps = (run.duration_s / dt).ceil() as u64;
    let mut ticker = Ticker::new(2000);
    let mut out = RunOutput::default();
    for step in 1..=total_steps {
        world.step_with(ctl.executor).map_err(core_err)?;
        if step % every == 0 {
            let n = world.node(last);
            curve.push(vec![n.pos.x - x0, -n.force.x]);
        }
        if ticker.tick(ctl, world.time(), run.duration_s) {
            out.interrupted = true;
            break;
        }
    }
    let xs: Vec<f64> = curve.rows.iter().map(|r| r[0]).collect();
    let ys: Vec<f64> = curve.rows.iter().map(|r| r[1]).collect();
    let end = xs.last().copied().unwrap_or(0.0);
    let k = slope(&xs, &ys, 0.2 * end, end);
    let area = std::f64::consts::PI * 0.25 * p.rope.diameter_m * p.rope.diameter_m;
    let mut s = Map::new();
    s.insert("digest".into(), json!(format!("{:#018x}", world.digest())));
    s.insert("steps".into(), json!(world.steps()));
    s.insert("simulated_s".into(), json!(world.time()));
    s.insert("dt_s".into(), json!(dt));
    s.insert(
        "modulus_pa".into(),
        k.map(|k| json!(k * p.length_m / area))
            .unwrap_or(Value::Null),
    );
    s.insert("configured_modulus_pa".into(), json!(p.rope.young_pa));
    s.insert(
        "peak_force_n".into(),
        json!(ys.iter().cloned().fold(0.0, f64::max)),
    );
    out.summary = s;
    out.plots.push(PlotSpec {
        file: "force_displacement.png".into(),
        title: "Rope tensile test".into(),
        x_label: "elongation (m)".into(),
        y_label: "force (N)".into(),
        curves: vec![Curve {
            table: "force_displacement".into(),
            x: "displacement_m".into(),
            y: "force_n".into(),
            label: "force on the pulled end".into(),
            band: None,
        }],
    });
    out.tables.push(curve);
    Ok(out)
}
