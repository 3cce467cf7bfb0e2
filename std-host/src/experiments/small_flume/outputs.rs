//! What the flume run draws: its plots (load cell, flow depth, deposit, front) and its
//! ParaView frames (the grains with their radius and speed, the net's triangle edges).

use crate::record::{Curve, Frame, PlotSpec, PolyBody};
use ringnet_core::model::granular_flume::{BarrierKind, SmallFlumeParams};
use ringnet_core::World;

/// The plots of a run.
pub(super) fn plots(p: &SmallFlumeParams) -> Vec<PlotSpec> {
    let kind = match p.barrier.kind {
        BarrierKind::Rigid => "rigid barrier",
        BarrierKind::Embankment => "embankment",
        BarrierKind::Net => "flexible net",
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
            file: "deposit.png".into(),
            title: format!("Small flume, {kind}: the deposit at the end, side view"),
            x_label: "distance along the flume from its head (m)".into(),
            y_label: "highest grain top above the base (m)".into(),
            curves: vec![curve(
                "deposit_profile",
                "x_m",
                "height_m",
                "deposit surface",
            )],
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

/// A ParaView frame: the grains (nodes `0..n`) as points with their radius and speed, and the
/// net's triangles as their edges.
pub(super) fn frame(w: &World<'_>, n: usize) -> Frame {
    let mut bodies = vec![grains_body(w, n)];
    if !w.triangles().is_empty() {
        let first = n as u32;
        let points = (n..w.node_count())
            .map(|i| w.position(i).to_array())
            .collect();
        let mut lines = Vec::new();
        for t in w.triangles() {
            let [a, b, c] = t.nodes.map(|k| k - first);
            lines.extend([[a, b], [b, c], [c, a]]);
        }
        bodies.push(PolyBody {
            name: "net".into(),
            points,
            lines,
            point_data: vec![],
            cell_data: vec![],
        });
    }
    Frame {
        time_s: w.time(),
        bodies,
    }
}

fn grains_body(w: &World<'_>, n: usize) -> PolyBody {
    {
        PolyBody {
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
        }
    }
}
