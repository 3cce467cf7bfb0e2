//! The flume's summary and its derived tables: how each figure of `summary.json` is read from
//! the run's truth and from what the instruments logged (the definitions are in the parent
//! module's doc and in docs/flume.md).

use super::instruments::Logged;
use super::measures::Grains as GrainView;
use super::packing::{self, Packed};
use super::{Flow, Rig, FINAL_WINDOW_S, FRONT_FIT_UPSTREAM_M};
use crate::record::Table;
use ringnet_core::World;
use serde_json::{json, Map, Value};

/// The run's mass and cost figures that are not read from the flow's records.
pub(super) struct Cost<'a> {
    /// The mass of all grains in the model, kg.
    pub total_mass: f64,
    /// The net's sag under its own weight before the gate opened, m.
    pub sag: Option<f64>,
    /// The packing the flow started from.
    pub packed: &'a Packed,
    /// Wall-clock time of the flow phase, s.
    pub flow_wall_s: f64,
}

/// The summary figures of a finished flow (`world` at its end, `view` its grains).
pub(super) fn summary(
    world: &World<'_>,
    view: &GrainView<'_, '_>,
    rig: &Rig<'_>,
    flow: &Flow,
    logged: &Logged,
    beams: [(f64, f64); 2],
    cost: &Cost<'_>,
) -> Map<String, Value> {
    let p = rig.p;
    let face = rig.layout.barrier_x_m;
    let end_t = world.time();
    let column =
        |k: usize| -> Vec<(f64, f64)> { flow.series.rows.iter().map(|r| (r[0], r[k])).collect() };
    let true_front = column(2);
    let fit = |track: &[(f64, f64)]| front_velocity(track, face);
    let t_arrive_1 = true_front
        .iter()
        .find(|(_, x)| *x >= beams[0].0)
        .map(|(t, _)| *t);
    let (flow_depth, flow_depth_true) = match (t_arrive_1, flow.arrival) {
        (Some(a), Some(b)) => (mean_in(&logged.depths[0], a, b), mean_in(&column(4), a, b)),
        _ => (f64::NAN, f64::NAN),
    };
    let load = logged
        .tables
        .iter()
        .find(|t| t.name == "load_cell")
        .map(|t| t.rows.iter().map(|r| (r[0], r[1])).collect::<Vec<_>>())
        .unwrap_or_default();
    let peak = load.iter().map(|r| r.1).fold(f64::NEG_INFINITY, f64::max);
    let final_force = mean_in(&load, end_t - FINAL_WINDOW_S, end_t + 1.0);
    let final_true = mean_in(&column(1), end_t - FINAL_WINDOW_S, end_t + 1.0);
    let grains = rig.sizes.count();
    let mut s = Map::new();
    s.insert("digest".into(), json!(format!("{:#018x}", world.digest())));
    s.insert("barrier".into(), json!(p.barrier.kind));
    s.insert("front_velocity_mps".into(), json!(fit(&logged.front_track)));
    s.insert("front_velocity_true_mps".into(), json!(fit(&true_front)));
    s.insert("flow_depth_m".into(), json!(flow_depth));
    s.insert("flow_depth_true_m".into(), json!(flow_depth_true));
    s.insert("peak_force_n".into(), json!(peak));
    s.insert("peak_force_true_n".into(), json!(flow.peak_true));
    s.insert("final_force_n".into(), json!(final_force));
    s.insert("final_force_true_n".into(), json!(final_true));
    s.insert("peak_over_final".into(), json!(peak / final_force));
    s.insert("deposit_height_m".into(), json!(view.deposit_height(face)));
    match rig.net {
        Some(net) => {
            let now = net.max_deflection(world).0;
            s.insert("barrier_deflection_m".into(), json!(now));
            s.insert(
                "barrier_deflection_max_m".into(),
                json!(flow.max_deflection),
            );
            s.insert("net_sag_before_m".into(), json!(cost.sag));
            s.insert("net_strain".into(), json!(area_strain(world)));
        }
        None => {
            s.insert("barrier_deflection_m".into(), json!(0.0));
            s.insert("barrier_deflection_max_m".into(), json!(0.0));
            s.insert("net_sag_before_m".into(), json!(null));
            s.insert("net_strain".into(), json!(null));
        }
    }
    let released = view.mass_beyond(p.reservoir.length_m);
    s.insert("released_mass_kg".into(), json!(released));
    s.insert("total_mass_kg".into(), json!(cost.total_mass));
    let overtopped = view.mass_beyond(p.flume.length_m);
    s.insert("overtopped_mass_kg".into(), json!(overtopped));
    s.insert(
        "grains_escaped".into(),
        json!(view.escaped(p.flume.width_m)),
    );
    s.insert("front_arrival_s".into(), json!(flow.arrival));
    s.insert("at_rest".into(), json!(flow.rest));
    s.insert("grains".into(), json!(grains));
    s.insert("dt_s".into(), json!(rig.dt));
    s.insert("steps".into(), json!(world.steps()));
    s.insert("simulated_s".into(), json!(end_t));
    let stiffness = rig.layout.stiffness_n_per_m;
    s.insert("stiffness_n_per_m".into(), json!(stiffness));
    s.insert("sand_lambda".into(), json!(p.release.sand_lambda));
    s.insert("gravel_lambda".into(), json!(p.release.gravel_lambda));
    let packed = cost.packed;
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
    let bulk = packing::bulk_density(p, &packed.grains);
    s.insert("packed_bulk_density_kg_m3".into(), json!(bulk));
    s.insert("flow_wall_s".into(), json!(cost.flow_wall_s));
    let rate = grains as f64 * world.steps() as f64 / cost.flow_wall_s;
    s.insert("particle_steps_per_s".into(), json!(rate));
    s
}

/// `front_measured.csv`: the front the cameras tracked.
pub(super) fn front_table(track: &[(f64, f64)]) -> Table {
    let mut t = Table::new("front_measured", &["time_s", "front_m"]);
    for (time, x) in track {
        t.push(vec![*time, *x]);
    }
    t
}

/// `deposit_profile.csv`: the deposit's side view, the highest grain top every centimetre
/// from the reservoir's back wall to 0.3 m past the flume's end.
pub(super) fn deposit_profile(view: &GrainView<'_, '_>, flume_length_m: f64) -> Table {
    let mut profile = Table::new("deposit_profile", &["x_m", "height_m"]);
    for (x, h) in view.profile(0.0, flume_length_m + 0.3, 0.01) {
        profile.push(vec![x, h]);
    }
    profile
}

/// The net's area strain: its triangles' present area over their reference area, less 1.
fn area_strain(w: &World<'_>) -> f64 {
    let (mut now, mut reference) = (0.0, 0.0);
    for t in w.triangles() {
        let [a, b, c] = t.nodes.map(|n| w.position(n as usize));
        now += 0.5 * (b - a).cross(c - a).length();
        reference += t.area();
    }
    if reference > 0.0 {
        now / reference - 1.0
    } else {
        f64::NAN
    }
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
