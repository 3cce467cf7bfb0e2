//! The DT mesh's in-plane calibration rigs (issue 20): constant-width tensile tests along
//! and across the pattern and the shear test. Writes the rig's force against the clamp's
//! travel and the stiffness per unit width `K = (F/w)/(δ/L0)`, fitted (least squares) from a
//! quarter of the travel to its end (the first quarter holds the start-up transient of the
//! clamp, which starts at its full speed). `F` is the force work-conjugate to the travel:
//! every boundary node's reaction weighted by its share of the clamp's displacement, so the
//! side edges' reactions count too (the moving clamp's own force is written beside it). The
//! stiffness is the elastic one: the summary says whether every wire stayed below its yield
//! force.

use super::tensile::slope;
use super::{build_world, core_err, RunSettings, Ticker};
use crate::record::{Control, Curve, PlotSpec, RunOutput, Table};
use anyhow::Result;
use ringnet_core::model::mesh_rigs::{self, MeshRig, MeshRigParams, RigLayout};
use ringnet_core::{BondLaw, Params, VecStorage, World};
use serde_json::{json, Map};

/// Where the stiffness fit starts, as a share of the travel.
const FIT_FROM: f64 = 0.25;

/// The rig's run parameters at a placeholder step (the time step is set after the build).
fn params(p: &MeshRigParams) -> Params {
    mesh_rigs::params(p, 1e-6)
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
    let boundary = boundary_weights(&world, &rig);
    let mut moving = Vec::new();
    rig.mesh.geometry.edge(rig.moving_edge, |n| {
        moving.push((rig.mesh.first_node + n) as usize)
    });
    moving.sort_unstable();
    let start = world.position(moving[0]);
    let mut curve = Table::new(
        "force_displacement",
        &["displacement_m", "force_n", "clamp_force_n"],
    );
    let mut max_tension = 0.0f64;
    let every = (run.output_interval_s / dt).round().max(1.0) as u64;
    let steps = ((p.pull_m / p.pull_speed_mps) / dt).ceil() as u64;
    let mut ticker = Ticker::new(2000);
    let mut out = RunOutput::default();
    for step in 1..=steps {
        world.step_with(ctl.executor).map_err(core_err)?;
        if step.is_multiple_of(every) || step == steps {
            let d = (world.position(moving[0]) - start).dot(rig.direction);
            let reaction = |i: usize| -world.node(i).force.dot(rig.direction);
            let work_force: f64 = boundary.iter().map(|&(i, w)| w * reaction(i)).sum();
            let clamp: f64 = moving.iter().map(|&i| reaction(i)).sum();
            curve.push(vec![d, work_force, clamp]);
            for b in wires_of(&rig) {
                max_tension = max_tension.max(world.bond_axial(b));
            }
        }
        if ticker.tick(ctl, world.time(), run.duration_s) {
            out.interrupted = true;
            break;
        }
    }
    let xs: Vec<f64> = curve.rows.iter().map(|r| r[0]).collect();
    let ys: Vec<f64> = curve.rows.iter().map(|r| r[1]).collect();
    let end = xs.last().copied().unwrap_or(0.0);
    let k = slope(&xs, &ys, FIT_FROM * end, end).unwrap_or(f64::NAN);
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
    s.insert("max_wire_tension_n".into(), json!(max_tension));
    let yielded = world.bonds()[wires_of(&rig)]
        .iter()
        .filter(|b| matches!(&b.law, BondLaw::MeshWire(w) if w.plastic_elongation > 0.0))
        .count();
    s.insert("wires_yielded".into(), json!(yielded));
    s.insert("elastic".into(), json!(yielded == 0));
    out.summary = s;
    out.plots.push(PlotSpec {
        file: "force_displacement.png".into(),
        title: format!("Mesh calibration rig: {name}"),
        x_label: "clamp displacement (m)".into(),
        y_label: "rig force (N)".into(),
        curves: vec![Curve {
            table: "force_displacement".into(),
            x: "displacement_m".into(),
            y: "force_n".into(),
            label: "work-conjugate force of the rig".into(),
            band: None,
        }],
    });
    out.tables.push(curve);
    Ok(out)
}

/// The mesh's wire bonds.
fn wires_of(rig: &RigLayout) -> std::ops::Range<usize> {
    let first = rig.mesh.first_bond as usize;
    first..first + rig.mesh.bonds as usize
}

/// Every boundary node with its share of the clamp's displacement (`s/L0`, the affine field
/// the rig imposes): the rig's power is `Σ fᵢ·vᵢ = δ̇ Σ wᵢ fᵢ·d`, so `Σ wᵢ fᵢ·d` is the force
/// work-conjugate to the clamp's travel.
fn boundary_weights(world: &World<'_>, rig: &RigLayout) -> Vec<(usize, f64)> {
    let mut nodes = Vec::new();
    for edge in 0..4 {
        rig.mesh
            .geometry
            .edge(edge, |n| nodes.push((rig.mesh.first_node + n) as usize));
    }
    nodes.sort_unstable();
    nodes.dedup();
    nodes
        .into_iter()
        .map(|i| (i, world.position(i).dot(rig.gauge_axis) / rig.gauge))
        .collect()
}
