//! The ParaView frames of a rockfall run: net, rope, shackles and corner hoops, and boulder.

use crate::record::{Frame, PolyBody};
use ringnet_core::model::flume::RockfallLayout;
use ringnet_core::World;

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
    let net_bonds = l.net.bonds().start as usize..l.net.bonds().end as usize;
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
