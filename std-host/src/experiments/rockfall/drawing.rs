//! What a rockfall run draws: the ParaView frames of net, rope, shackles and corner hoops, and
//! boulder, the nodes the cameras track, and the plot specifications of its time series.

use crate::record::{Curve, Frame, PlotSpec, PolyBody};
use ringnet_core::model::flume::{RockfallLayout, RockfallParams};
use ringnet_core::{Vec3, World};

fn body(
    name: &str,
    w: &World<'_>,
    nodes: std::ops::Range<usize>,
    bonds: std::ops::Range<usize>,
) -> PolyBody {
    let first = nodes.start as u32;
    let pts: Vec<[f64; 3]> = nodes.clone().map(|i| w.position(i).to_array()).collect();
    let speed: Vec<f64> = nodes.map(|i| w.velocity(i).length()).collect();
    let bl = &w.bonds()[bonds.clone()];
    PolyBody {
        name: name.to_string(),
        points: pts,
        lines: bl.iter().map(|b| [b.a - first, b.b - first]).collect(),
        point_data: vec![("speed_mps".into(), speed)],
        cell_data: vec![
            (
                "axial_force_n".into(),
                bonds.map(|i| w.bond_axial(i)).collect(),
            ),
            (
                "broken".into(),
                bl.iter().map(|b| b.broken as u8 as f64).collect(),
            ),
        ],
    }
}

/// The shackles and the corner hoops as one body: their rod nodes and the bonds between them.
fn hardware(w: &World<'_>, l: &RockfallLayout) -> PolyBody {
    let loops: Vec<std::ops::Range<u32>> = l
        .shackles
        .iter()
        .chain(l.hoops.iter())
        .map(|x| x.first_node..x.first_node + x.count)
        .collect();
    let mut points = Vec::new();
    let mut speed = Vec::new();
    let mut first_local = Vec::with_capacity(loops.len());
    for r in &loops {
        first_local.push(points.len() as u32);
        for i in r.clone() {
            points.push(w.position(i as usize).to_array());
            speed.push(w.velocity(i as usize).length());
        }
    }
    let local = |n: u32| {
        loops
            .iter()
            .zip(&first_local)
            .find(|(r, _)| r.contains(&n))
            .map(|(r, s)| s + (n - r.start))
    };
    let (mut lines, mut axial, mut broken) = (Vec::new(), Vec::new(), Vec::new());
    for (i, b) in w.bonds().iter().enumerate() {
        if let (Some(a), Some(c)) = (local(b.a), local(b.b)) {
            lines.push([a, c]);
            axial.push(w.bond_axial(i));
            broken.push(b.broken as u8 as f64);
        }
    }
    PolyBody {
        name: "hardware".to_string(),
        points,
        lines,
        point_data: vec![("speed_mps".into(), speed)],
        cell_data: vec![("axial_force_n".into(), axial), ("broken".into(), broken)],
    }
}

/// The ParaView frame of the present state, stamped `time_s` (seconds since the release, the
/// time base of every rockfall output).
pub(super) fn frame(w: &World<'_>, l: &RockfallLayout, time_s: f64) -> Frame {
    let net_nodes = l.net.nodes();
    let net_bonds = l.net.first_bond as usize
        ..(l.net.first_bond + l.net.rings() * l.net.nodes_per_ring) as usize;
    let rope_nodes = l.rope.first_node as usize..(l.rope.first_node + l.rope.nodes) as usize;
    let rope_bonds = l.rope.first_bond as usize..(l.rope.first_bond + l.rope.bonds) as usize;
    let b = w.node(l.boulder as usize);
    Frame {
        time_s,
        bodies: vec![
            body(
                "net",
                w,
                net_nodes.start as usize..net_nodes.end as usize,
                net_bonds,
            ),
            body("rope", w, rope_nodes, rope_bonds),
            hardware(w, l),
            PolyBody {
                name: "boulder".into(),
                points: vec![b.pos.to_array()],
                lines: vec![],
                point_data: vec![
                    ("radius_m".into(), vec![b.radius]),
                    ("speed_mps".into(), vec![b.vel.length()]),
                ],
                cell_data: vec![],
            },
        ],
    }
}

/// Nodes the cameras track: first the node of the centre ring (row 1) nearest the impact
/// line (the elongation target), then the centres-most nodes of three more rings.
pub(super) fn tracked_nodes(l: &RockfallLayout, p: &RockfallParams) -> Vec<usize> {
    let mid = p.net.columns / 2;
    let mut out = Vec::new();
    for (row, col) in [
        (1, mid),
        (2, mid),
        (1, mid.saturating_sub(1)),
        (1, (mid + 1).min(p.net.columns - 1)),
    ] {
        let ring = l.net.ring(l.net.ring_id(row.min(p.net.rows - 1), col));
        // Node at φ = 270° (the ring's lowest point, where the boulder arrives first).
        out.push((ring.first_node + 3 * ring.count / 4) as usize);
    }
    out
}

/// Mean position of the net's nodes.
pub(super) fn net_centre(w: &World<'_>, l: &RockfallLayout) -> Vec3 {
    let r = l.net.nodes();
    let sum = (r.start as usize..r.end as usize).fold(Vec3::ZERO, |a, i| a + w.position(i));
    sum / (r.end - r.start) as f64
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
