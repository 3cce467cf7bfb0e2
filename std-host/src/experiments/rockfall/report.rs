//! The report of a rockfall run: the keys of `summary.json` (the run, the peaks, the net, the
//! energy balance, the wall clock) and the plots of its time series.

use super::impact::Impact;
use super::part_of;
use super::settle::Settled;
use crate::record::{Curve, PlotSpec};
use ringnet_core::model::flume::RockfallLayout;
use ringnet_core::World;
use serde_json::{json, Map, Value};
use std::time::Instant;

/// Energy drift, as a fraction of the boulder's kinetic energy at impact, above which a run
/// is reported as suspect. Sound runs stay below 0.1 % (test 2 measured: 5.1 J of 7.9 kJ
/// with its broken bond, 0.3 J with hinges); the fault of the broken wire ends (fixed)
/// moved it by 34 MJ, 4,000 times the impact energy.
const ENERGY_DRIFT_WARNING: f64 = 0.05;

/// What the phases before the impact left for the report.
pub(super) struct Phases<'a> {
    /// Time step, s.
    pub(super) dt: f64,
    pub(super) settled: &'a Settled,
    /// Simulated time of the approach, s.
    pub(super) approach_s: f64,
    /// The world's time at the boulder's release, s.
    pub(super) release_time: f64,
    /// The boulder's speed at the hand-over, m/s.
    pub(super) impact_speed: f64,
}

/// Wall-clock marks of the run.
pub(super) struct WallClock {
    /// When the run started.
    pub(super) start: Instant,
    /// Seconds the settle took.
    pub(super) settle_s: f64,
}

/// The summary of a finished (or interrupted) run; `transducers` as (id, ring a, ring b).
pub(super) fn summary(
    world: &World<'_>,
    layout: &RockfallLayout,
    transducers: &[(u32, u32, u32)],
    phases: &Phases<'_>,
    impact: &Impact,
    wall: &WallClock,
) -> Map<String, Value> {
    let run = Finished {
        world,
        layout,
        phases,
        impact,
    };
    let mut s = Map::new();
    run.run_keys(&mut s);
    peak_keys(&mut s, transducers, impact);
    run.net_keys(&mut s);
    run.energy_keys(&mut s);
    model_and_wall_keys(&mut s, world, impact, wall);
    s
}

/// A finished run, what the summary keys are taken from.
struct Finished<'a> {
    world: &'a World<'a>,
    layout: &'a RockfallLayout,
    phases: &'a Phases<'a>,
    impact: &'a Impact,
}

impl Finished<'_> {
    /// The run's digest and size, and the times and speeds of its phases.
    fn run_keys(&self, s: &mut Map<String, Value>) {
        let boulder = self.layout.boulder as usize;
        s.insert(
            "digest".into(),
            json!(format!("{:#018x}", self.world.digest())),
        );
        s.insert("steps".into(), json!(self.world.steps()));
        s.insert(
            "simulated_s".into(),
            json!(self.world.time() + self.phases.approach_s),
        );
        s.insert("dt_s".into(), json!(self.phases.dt));
        s.insert("settle_s".into(), json!(self.phases.settled.time_s));
        s.insert(
            "settle_kinetic_j".into(),
            json!(self.phases.settled.kinetic_j),
        );
        s.insert("approach_s".into(), json!(self.phases.approach_s));
        s.insert(
            "first_contact_s".into(),
            self.impact
                .first_contact
                .map(|t| json!(t - self.phases.release_time))
                .unwrap_or(Value::Null),
        );
        s.insert("impact_speed_mps".into(), json!(self.phases.impact_speed));
        s.insert(
            "boulder_mass_kg".into(),
            json!(self.world.node(boulder).mass),
        );
    }

    /// The net's elongation, the rope's tension and how near the ring bonds came to breaking.
    fn net_keys(&self, s: &mut Map<String, Value>) {
        let (max_el, max_el_t, vz_at_max) = self.impact.max_elongation;
        s.insert("max_elongation_m".into(), json!(max_el));
        s.insert("max_elongation_time_s".into(), json!(max_el_t));
        s.insert("boulder_vz_at_max_elongation_mps".into(), json!(vz_at_max));
        s.insert("peak_rope_tension_n".into(), json!(self.impact.peak_rope_n));
        s.insert("rope_slack_m".into(), json!(self.layout.rope_slack_m));
        s.insert("bonds_broken".into(), json!(self.world.bonds_broken()));
        // A link net's rings are ring loops (their wires and diameters), not bonds.
        let loops = self.world.ring_loops().iter();
        let loops_broken = loops.filter(|l| l.is_broken()).count();
        s.insert("ring_loops_broken".into(), json!(loops_broken));
        // How near the intact ring bonds came to SPEC's strength criterion (1 breaks a bond): the
        // margin behind "no broken bonds".
        let (use_max, use_bond, use_t) = self.impact.peak_use;
        s.insert(
            "settled_bond_utilisation".into(),
            json!(self.phases.settled.bond_utilisation),
        );
        s.insert("peak_bond_utilisation".into(), json!(use_max));
        s.insert(
            "peak_bond_utilisation_ring".into(),
            json!(self.world.tag(self.world.bonds()[use_bond].a as usize)),
        );
        s.insert("peak_bond_utilisation_bond".into(), json!(use_bond));
        s.insert("peak_bond_utilisation_time_s".into(), json!(use_t));
        // The link tier's margin: its wires are ring loops, not bonds.
        let (loop_max, loop_i, loop_t) = self.impact.peak_loop_use;
        s.insert("peak_loop_utilisation".into(), json!(loop_max));
        s.insert("peak_loop_utilisation_loop".into(), json!(loop_i));
        s.insert("peak_loop_utilisation_time_s".into(), json!(loop_t));
    }

    /// The energy balance's drift and the energy the contacts created, against the boulder's
    /// kinetic energy at impact; warns when the run is suspect.
    fn energy_keys(&self, s: &mut Map<String, Value>) {
        let e = &self.impact.energy;
        // A conserved balance that moves by more than a few per cent of the impact energy means
        // the run is not to be trusted (a time step near the limit or a fault in the model): say so.
        let (mass, speed) = (
            self.world.node(self.layout.boulder as usize).mass,
            self.phases.impact_speed,
        );
        let impact_energy = 0.5 * mass * speed * speed;
        let drift_ratio = e.drift_j / impact_energy;
        s.insert("energy_drift_j".into(), json!(e.drift_j));
        s.insert("energy_drift_ratio".into(), json!(drift_ratio));
        s.insert("contact_energy_created_j".into(), json!(e.created_rows_j));
        s.insert(
            "contact_energy_created_ratio".into(),
            json!(e.created_rows_j / impact_energy),
        );
        s.insert(
            "contact_energy_created_step_j".into(),
            json!(e.created_steps_j),
        );
        if drift_ratio > ENERGY_DRIFT_WARNING {
            log::warn!(
                "the energy balance moved by {:.0} J, {:.1} % of the boulder's {impact_energy:.0} J \
                 at impact (more than {:.0} %): the run's figures are suspect",
                e.drift_j,
                100.0 * drift_ratio,
                100.0 * ENERGY_DRIFT_WARNING
            );
        }
    }
}

/// The impact force's and the transducers' peaks, over instrument windows and single steps.
fn peak_keys(s: &mut Map<String, Value>, transducers: &[(u32, u32, u32)], impact: &Impact) {
    let n_tr = transducers.len();
    let (win, step) = (&impact.instrument.window_peak, &impact.instrument.step_peak);
    s.insert("peak_impact_force_n".into(), json!(win[0].0));
    s.insert("peak_impact_force_time_s".into(), json!(win[0].1));
    s.insert("peak_impact_force_step_n".into(), json!(step[0].0));
    s.insert("peak_impact_force_step_time_s".into(), json!(step[0].1));
    let list: Vec<Value> = transducers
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
}

/// The broken bonds, the model's size and the wall-clock figures (left out of sweep tables):
/// the whole run, the settle, and the impact phase from the first contact to the end of the
/// run with its real-time factor.
fn model_and_wall_keys(
    s: &mut Map<String, Value>,
    world: &World<'_>,
    impact: &Impact,
    wall: &WallClock,
) {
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
        json!(wall.start.elapsed().as_secs_f64()),
    );
    s.insert("settle_wall_s".into(), json!(wall.settle_s));
    if let (Some(t0), Some(w0)) = (impact.first_contact, impact.contact_wall) {
        let wall = w0.elapsed().as_secs_f64();
        s.insert("impact_wall_s".into(), json!(wall));
        s.insert(
            "impact_realtime_factor".into(),
            json!((world.time() - t0) / wall.max(1e-9)),
        );
    }
}

/// The run's plots: transducer forces, impact force, boulder velocity, elongation, energy,
/// from the `timeseries` table; `transducers` as (id, ring a, ring b).
pub(super) fn plots(transducers: &[(u32, u32, u32)]) -> Vec<PlotSpec> {
    let mut out = Vec::new();
    let curve = |y: &str, label: &str| Curve {
        table: "timeseries".into(),
        x: "time_s".into(),
        y: y.into(),
        label: label.into(),
        band: None,
    };
    out.push(PlotSpec {
        file: "transducer_forces.png".into(),
        title: "Tension-link transducers (ground truth)".into(),
        x_label: "time since release (s)".into(),
        y_label: "force (N)".into(),
        curves: transducers
            .iter()
            .map(|(id, _, _)| curve(&format!("transducer_{id}_n"), &format!("TL{id:02}")))
            .collect(),
    });
    out.push(PlotSpec {
        file: "impact_force.png".into(),
        title: "Total boulder–barrier force".into(),
        x_label: "time since release (s)".into(),
        y_label: "force (N)".into(),
        curves: vec![curve("impact_force_n", "impact force")],
    });
    out.push(PlotSpec {
        file: "boulder_velocity.png".into(),
        title: "Boulder velocity".into(),
        x_label: "time since release (s)".into(),
        y_label: "velocity (m/s)".into(),
        curves: vec![
            curve("boulder_speed_mps", "speed"),
            curve("boulder_vx_mps", "vx"),
            curve("boulder_vz_mps", "vz (up)"),
        ],
    });
    out.push(PlotSpec {
        file: "net_elongation.png".into(),
        title: "Net elongation along the flume".into(),
        x_label: "time since release (s)".into(),
        y_label: "elongation (m)".into(),
        curves: vec![curve("net_elongation_m", "largest ring-node displacement")],
    });
    out.push(PlotSpec {
        file: "energy.png".into(),
        title: "Energy budget".into(),
        x_label: "time since release (s)".into(),
        y_label: "energy (J)".into(),
        curves: vec![
            curve("kinetic_j", "kinetic"),
            curve("bond_strain_j", "bond strain"),
            curve("contact_strain_j", "contact strain"),
            curve("gravitational_j", "gravitational (potential)"),
            curve("dissipated_j", "dissipated"),
            curve("energy_balance_j", "sum of all terms (conserved)"),
        ],
    });
    out
}
