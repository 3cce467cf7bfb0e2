//! The ring tensile test in the link ring tier (`ring.model = "link"`): the group's link
//! rings ([`crate::model::link_ring`]) with their bar nodes, the rig the tier's law was
//! calibrated in.
//!
//! A link ring wraps a bar at a node of its own, so the bars are nodes: each bottom-row
//! ring's S node is held (the fixed bar) and each top-row ring's N node moves at the pull
//! speed (the moving bar); the wire loses a bar's wrap there. Rows are built taut (linked
//! rings' wires touching, bars touching the wire) and the reported displacement adds the
//! fine rig's slack at the start ([`slack`]: 1 mm at each bar and, for each link in a
//! column, the difference between the taut pitch and the fine rig's, where linked rings
//! overlap by 0.1·d), so the curves compare with the fine rig's at the same displacement.
//! Columns stand at the fine rig's pitch (0.25·d/0.3), so an across link sits where the fine
//! rings' wires cross. Each node carries a quarter of each of its rings' wire mass.

use super::ring::RingTensileParams;
use crate::error::Result;
use crate::model::link_ring::LinkRingLaw;
use crate::model::link_shape::LinkShape;
use crate::model::RingParams;
use crate::node::{Motion, Node};
use crate::real::{Real, Vec3, PI};
use crate::world::World;

/// Rows × columns of a rig group, at most.
pub const MAX_RINGS: usize = 4;
/// Each fine rig's bar starts this far clear of the wire, m.
pub const BAR_GAP_M: Real = 0.001;

/// A link node of a ring: its id, what the wire loses in straight length there (m), and
/// whether it is a link to another ring (not a bar or a free edge).
pub type LinkPoint = (u32, Real, bool);

/// A rig group's link nodes: each ring's E, N, W and S points, and the moving bar's nodes.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkGroup {
    /// Per ring (row-major), its four points in order round it.
    pub rounds: heapless::Vec<[LinkPoint; 4], MAX_RINGS>,
    /// The moving bar's nodes (top row's N).
    pub top: heapless::Vec<u32, 2>,
}

/// Centre distance of two linked rings pulled taut (their wires touching), m.
pub fn taut_pitch(ring: &RingParams) -> Real {
    ring.diameter_m - 2.0 * ring.capsule_radius()
}

/// Where a bar touching the wire sits from the ring centre, m.
pub fn bar_offset(ring: &RingParams, bar_radius: Real) -> Real {
    0.5 * ring.diameter_m - ring.capsule_radius() - bar_radius
}

/// The fine rig's slack on a taut group of `rows`: 1 mm at each bar, and each link in a
/// column built at the fine rig's row pitch (linked rings overlapping by 0.1·d), m.
pub fn slack(ring: &RingParams, rows: u32) -> Real {
    2.0 * BAR_GAP_M + rows.saturating_sub(1) as Real * (taut_pitch(ring) - 0.9 * ring.diameter_m)
}

/// Adds the link nodes of `rows` × `cols` rings (at most [`MAX_RINGS`]) for bars of radius
/// `bar_radius` (the bottom ones fixed, the top ones pulled at `speed` up y), with what
/// `law` says each node's wire loses.
///
/// A ring's E and W nodes are [`link_width`] apart, its N and S nodes a taut pitch.
pub fn add_link_group(
    world: &mut World<'_>,
    ring: &RingParams,
    law: &LinkRingLaw,
    (rows, cols): (u32, u32),
    bar_radius: Real,
    speed: Real,
) -> Result<LinkGroup> {
    let (c, pitch, bar) = (
        ring.capsule_radius(),
        taut_pitch(ring),
        bar_offset(ring, bar_radius),
    );
    let across = link_width(ring);
    let bar_loss = LinkRingLaw::rod_loss(ring, bar_radius);
    let quarter_mass = 0.25 * ring.linear_density() * PI * ring.diameter_m;
    let mut group = LinkGroup {
        rounds: heapless::Vec::new(),
        top: heapless::Vec::new(),
    };
    // Lattice points (2j + dx, 2i + dy) of ring (i, j)'s sides, and their node ids.
    let mut ids = heapless::Vec::<((i32, i32), u32), { 4 * MAX_RINGS }>::new();
    let full = || crate::error::Error::CapacityFull {
        store: crate::error::Store::Buffer,
        capacity: MAX_RINGS as u32,
    };
    for i in 0..rows as i32 {
        for j in 0..cols as i32 {
            let mut round = [(0, 0.0, false); 4];
            for (k, (dx, dy)) in [(1, 0), (0, 1), (-1, 0), (0, -1)].into_iter().enumerate() {
                let key = (2 * j + dx, 2 * i + dy);
                let (bottom_bar, top_bar) = (dy == -1 && i == 0, dy == 1 && i == rows as i32 - 1);
                let id = match ids.iter().find(|e| e.0 == key) {
                    Some(e) => {
                        world.edit_node(e.1 as usize, |n| {
                            n.mass += quarter_mass;
                            n.inertia = 0.01 * n.mass;
                        })?;
                        e.1
                    }
                    None => {
                        let reach = if bottom_bar || top_bar {
                            bar
                        } else {
                            0.5 * pitch
                        };
                        let pos = Vec3::new(
                            (2 * j + dx) as Real * 0.5 * across,
                            2.0 * i as Real * 0.5 * pitch + dy as Real * reach,
                            0.0,
                        );
                        let mut n = Node::new(pos, c, quarter_mass, 0.01 * quarter_mass);
                        if bottom_bar {
                            n.motion = Motion::Fixed;
                        }
                        if top_bar {
                            n.motion = Motion::Prescribed {
                                velocity: [0.0, speed, 0.0],
                                angular_velocity: [0.0; 3],
                            };
                        }
                        let id = world.add_node(n)?;
                        if top_bar {
                            group.top.push(id).map_err(|_| full())?;
                        }
                        ids.push((key, id)).map_err(|_| full())?;
                        id
                    }
                };
                // An edge node (no ring beside it, no bar) holds nothing: no wrap.
                let edge = dy == 0 && !(0..cols as i32).contains(&(j + dx));
                let loss = match (edge, bottom_bar || top_bar) {
                    (true, _) => 0.0,
                    (false, true) => bar_loss,
                    (false, false) => law.link_loss,
                };
                round[k] = (id, loss, !(edge || bottom_bar || top_bar));
            }
            group.rounds.push(round).map_err(|_| full())?;
        }
    }
    Ok(group)
}

/// The distance of a link ring's E and W nodes as built, m: the fine net's column pitch
/// for the default ring (0.25 m for 0.3 m).
pub fn link_width(ring: &RingParams) -> Real {
    0.25 / 0.3 * ring.diameter_m
}

/// Adds each ring's wire loop, its two diameters and its shape element
/// ([`LinkRingLaw::wire_loop`], [`LinkRingLaw::diameter`],
/// [`crate::model::link_shape::add_ring_shape`]).
pub fn add_ring_loops(
    world: &mut World<'_>,
    law: &LinkRingLaw,
    shape: &LinkShape,
    group: &LinkGroup,
) -> Result<()> {
    for round in &group.rounds {
        let nodes = round.map(|p| p.0);
        let (rest, wire) = law.wire_loop(&round.map(|p| p.1))?;
        world.add_ring_loop(&nodes, rest, wire)?;
        for (a, b) in [(0, 2), (1, 3)] {
            let (pa, pb) = (round[a], round[b]);
            let (rest, bend) = law.diameter((pa.1, pb.1), (pa.2, pb.2))?;
            world.add_ring_loop(&[pa.0, pb.0], rest, bend)?;
        }
        crate::model::link_shape::add_ring_shape(world, shape, nodes)?;
    }
    Ok(())
}

/// Builds the link tier's tensile rig of `p` (its group `(rows, cols)`) with the tier's
/// calibrated law: returns the group.
pub fn build(
    world: &mut World<'_>,
    p: &RingTensileParams,
    rows: u32,
    cols: u32,
) -> Result<LinkGroup> {
    crate::model::link_ring::check(&p.ring)?;
    let law = &crate::model::link_ring::CALIBRATED;
    let group = add_link_group(
        world,
        &p.ring,
        law,
        (rows, cols),
        p.bar_radius_m,
        p.pull_speed_mps,
    )?;
    add_ring_loops(
        world,
        law,
        &crate::model::link_shape::CALIBRATED_SHAPE,
        &group,
    )?;
    Ok(group)
}
