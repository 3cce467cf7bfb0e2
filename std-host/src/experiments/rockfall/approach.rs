//! Phase 2, the approach: the boulder rolls down the flume in a world of its own (boulder,
//! base plate, side walls), with the time step its own contacts allow, until it is 2 cm from
//! the nearest barrier part; then its state is handed to the full model.

use super::super::{core_err, Ticker};
use super::params;
use crate::record::Control;
use anyhow::Result;
use ringnet_core::model::flume::{self, add_flume, add_materials, boulder_node, RockfallParams};
use ringnet_core::{Capacity, Motion, Node, Vec3, VecStorage, World};

/// Gap to the nearest barrier part at which the boulder is handed to the full model, m.
const HANDOVER_GAP_M: f64 = 0.02;

/// Rolls the boulder (node `boulder` of `world`, parked at its release point) down the flume
/// alone until it nears the barrier, calling `each_step` with the time since the release and
/// its state; then frees it in `world` with the rolled state. Returns the rolled state and the
/// time the approach took.
pub(super) fn approach_and_hand_over(
    p: &RockfallParams,
    world: &mut World<'_>,
    boulder: usize,
    ctl: &mut Control<'_>,
    each_step: &mut dyn FnMut(f64, &Node) -> Result<()>,
) -> Result<(Node, f64)> {
    let targets: Vec<(Vec3, f64)> = world
        .nodes()
        .enumerate()
        .filter(|(i, _)| *i != boulder)
        .map(|(_, n)| (n.pos, n.radius))
        .collect();
    let (rolled, approach_s) = approach(p, &targets, HANDOVER_GAP_M, ctl, each_step)?;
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
    Ok((rolled, approach_s))
}

/// Rolls the boulder down the flume alone until it is `gap` from the nearest of `targets`
/// (positions and radii); returns its state and the time taken.
fn approach(
    p: &RockfallParams,
    targets: &[(Vec3, f64)],
    gap: f64,
    ctl: &mut Control<'_>,
    each_step: &mut dyn FnMut(f64, &Node) -> Result<()>,
) -> Result<(Node, f64)> {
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
    let (steel, granite) =
        add_materials(&mut w, &p.materials, p.ring.linear_contact()).map_err(core_err)?;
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
