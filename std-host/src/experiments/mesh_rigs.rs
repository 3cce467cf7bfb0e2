//! The DT mesh's in-plane calibration rigs (issue 20): constant-width tensile tests along
//! and across the pattern and the rail shear test. Writes the clamp force against its travel
//! and the stiffness per unit width `K = (F/w)/(δ/L0)`, fitted (least squares) over the
//! second half of the travel: the first half holds the start-up transient of the clamp
//! (which starts at its full speed) and the mesh's take-up of its initial geometry.

use super::tensile::slope;
use super::{build_world, core_err, RunSettings, Ticker};
use crate::record::{Control, Curve, PlotSpec, RunOutput, Table};
use anyhow::Result;
use ringnet_core::model::mesh_rigs::{self, MeshRig, MeshRigParams};
use ringnet_core::{Params, Vec3, VecStorage};
use serde_json::{json, Map};

fn params(p: &MeshRigParams) -> Params {
    let mut q = Params::new(1e-6);
    q.gravity = Vec3::ZERO;
    q.global_damping = p.global_damping_per_s;
    q.max_contact_speed = 1.0;
    q
}

/// Builds the rig in scratch storage and checks it.
pub fn prepare(p: &MeshRigParams, run: &RunSettings) -> Result<f64> {
    let mut storage = VecStorage::new(mesh_rigs::capacity(p).map_err(core_err)?);
    let (_, _, dt) = build_world(&mut storage, params(p), run, |w| mesh_rigs::build(w, p))?;
    let needed = p.pull_m / p.pull_speed_mps;
    if run.duration_s < needed {
        anyhow::bail!(
            "run.duration_s = {} is shorter than the clamp's travel ({} m at {} m/s takes \
             {needed} s): set run.duration_s to at least {needed}",
            run.duration_s,
            p.pull_m,
            p.pull_speed_mps
        );
    }
    Ok(dt)
}

/// Runs a rig.
pub fn run(p: &MeshRigParams, run: &RunSettings, ctl: &mut Control<'_>) -> Result<RunOutput> {
    let mut storage = VecStorage::new(mesh_rigs::capacity(p).map_err(core_err)?);
    let (mut world, rig, dt) =
        build_world(&mut storage, params(p), run, |w| mesh_rigs::build(w, p))?;
    let mut moving = Vec::new();
    rig.mesh.geometry.edge(rig.moving_edge, |n| {
        moving.push((rig.mesh.first_node + n) as usize)
    });
    let start = world.position(moving[0]);
    let mut curve = Table::new("force_displacement", &["displacement_m", "force_n"]);
    let every = (run.output_interval_s / dt).round().max(1.0) as u64;
    let steps = ((p.pull_m / p.pull_speed_mps) / dt).ceil() as u64;
    let mut ticker = Ticker::new(2000);
    let mut out = RunOutput::default();
    for step in 1..=steps {
        world.step_with(ctl.executor).map_err(core_err)?;
        if step.is_multiple_of(every) || step == steps {
            let d = (world.position(moving[0]) - start).dot(rig.direction);
            let f: f64 = -moving
                .iter()
                .map(|&i| world.node(i).force.dot(rig.direction))
                .sum::<f64>();
            curve.push(vec![d, f]);
        }
        if ticker.tick(ctl, world.time(), run.duration_s) {
            out.interrupted = true;
            break;
        }
    }
    let xs: Vec<f64> = curve.rows.iter().map(|r| r[0]).collect();
    let ys: Vec<f64> = curve.rows.iter().map(|r| r[1]).collect();
    let end = xs.last().copied().unwrap_or(0.0);
    let k = slope(&xs, &ys, 0.5 * end, end).unwrap_or(f64::NAN);
    let per_width = k * rig.gauge / rig.clamp_length;
    let name = match p.direction {
        MeshRig::Along => "K1 (along the pattern)",
        MeshRig::Across => "K2 (across the pattern)",
        MeshRig::Shear => "K_shear (rail shear)",
    };
    let mut s = Map::new();
    s.insert("digest".into(), json!(format!("{:#018x}", world.digest())));
    s.insert("steps".into(), json!(world.steps()));
    s.insert("dt_s".into(), json!(dt));
    s.insert("rig".into(), json!(p.direction));
    s.insert("stiffness".into(), json!(name));
    s.insert("clamp_length_m".into(), json!(rig.clamp_length));
    s.insert("gauge_m".into(), json!(rig.gauge));
    s.insert("clamp_stiffness_n_per_m".into(), json!(k));
    s.insert("stiffness_per_width_n_per_m".into(), json!(per_width));
    s.insert(
        "final_force_n".into(),
        json!(ys.last().copied().unwrap_or(0.0)),
    );
    s.insert("kinetic_j".into(), json!(world.kinetic_energy()));
    out.summary = s;
    out.plots.push(PlotSpec {
        file: "force_displacement.png".into(),
        title: format!("Mesh calibration rig: {name}"),
        x_label: "clamp displacement (m)".into(),
        y_label: "clamp force (N)".into(),
        curves: vec![Curve {
            table: "force_displacement".into(),
            x: "displacement_m".into(),
            y: "force_n".into(),
            label: "force on the moving clamp".into(),
            band: None,
        }],
    });
    out.tables.push(curve);
    Ok(out)
}
