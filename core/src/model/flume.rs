//! The rockfall test rig of SPEC §4: flume (inclined base plate, glass side walls), the ring
//! net with rope, shackles and corner hoops at the posts, and the boulder.
//!
//! Frame: z up, the flume descends towards +x at `slope_deg`, y across. The barrier stands at
//! the origin (the foot of the flume, on the base plane). Its plane contains y and the
//! direction `up = cos α·(−downslope) + sin α·(slope normal)`, α the barrier-to-slope angle
//! measured on the upslope side (90°: normal to the slope; 90° − slope: vertical).
//!
//! Layout (what SPEC leaves open, and why):
//! * The rope runs through the perimeter rings' shackles and turns at four fixed hoops on
//!   the posts: the rings of SPEC §4 that attach it to the posts and let it slide and turn.
//!   The posts and their arms to the hoops are rigid, so only the hoops are modelled. SPEC
//!   gives the net with its rope as 2.48 m × 1.48 m, but linked 300 mm rings at 0.25 m pitch
//!   with their shackles span only 1.87 m × 0.90 m (ψ = 0.4). So the hoops stand on SPEC's
//!   frame (`post_frame_width_m`, `post_frame_height_m`), the rope runs straight along each
//!   side's shackles and diagonally out to the hoops, making a hairpin in each, and
//!   holds slack (1.15 m, `RockfallLayout::rope_slack_m`). A frame of 0 puts the hoops at
//!   the rectangle's corners: the rope runs straight, without slack (the layout before
//!   2026-12-15). What either gives: docs/barrier-model.md.
//! * One shackle per perimeter ring (18 for 7 × 4): top row at the ring's top, bottom row at
//!   its bottom, side rings at their outer side.
//! * The bottom rope lies `bottom_rope_height_m` above the base plate.
//! * The side walls end `side_wall_gap_m` upslope of the barrier so that they do not cut the
//!   1.9 m wide net (the flume is 1.5 m wide). The base plate ends at the barrier: "the
//!   barrier stands at the foot of the flume", and a plate running on under the net would
//!   pinch the net between boulder and plate, a contact the real rig does not have.

use super::link_net::add_link_net;
use super::link_ring::LinkRingLaw;
use super::net::{add_net, NetIndex};
pub use super::procedure::Procedure;
use super::ring;
use super::rope::{
    add_corner_hoops, add_rope, add_shackle, rope_offset, LoopIndex, RopeIndex, MAX_WAYPOINTS,
};
use super::{
    default_transducers, radians, Axes, BoulderParams, FlumeParams, Materials, NetParams,
    RingParams, RopeParams, ShackleParams, TransducerSite,
};
use crate::contact::{Material, PairOverride};
use crate::error::{Error, Result, Store};
use crate::node::{Motion, Node};
use crate::real::{m, Real, Vec3};
use crate::storage::Capacity;
use crate::wall::Wall;
use crate::world::World;
use serde::{Deserialize, Serialize};

/// Most transducers a rockfall model can carry.
pub const MAX_TRANSDUCERS: usize = 32;

/// Everything that defines the rockfall test model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RockfallParams {
    /// Rings.
    pub ring: RingParams,
    /// Net.
    pub net: NetParams,
    /// Rope.
    pub rope: RopeParams,
    /// Shackles.
    pub shackle: ShackleParams,
    /// Flume and posts.
    pub flume: FlumeParams,
    /// Boulder.
    pub boulder: BoulderParams,
    /// Contact materials.
    pub materials: Materials,
    /// Transducer sites (empty: the ten default sites).
    pub transducers: heapless::Vec<TransducerSite, MAX_TRANSDUCERS>,
    /// How the run brings the net to rest and how long it follows the impact.
    pub procedure: Procedure,
}

impl Default for RockfallParams {
    fn default() -> Self {
        RockfallParams {
            ring: RingParams::default(),
            net: NetParams::default(),
            rope: RopeParams::default(),
            shackle: ShackleParams::default(),
            flume: FlumeParams::default(),
            boulder: BoulderParams::default(),
            materials: Materials::default(),
            transducers: heapless::Vec::new(),
            procedure: Procedure::default(),
        }
    }
}

/// The directions of the rig.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigFrame {
    /// Down the flume, along the base plate.
    pub downslope: Vec3,
    /// Normal of the base plate (up out of it).
    pub slope_normal: Vec3,
    /// Net axes: x across (world y), y up the barrier, z the barrier normal (downslope side).
    pub net: Axes,
}

impl RigFrame {
    /// The frame for a flume.
    pub fn new(f: &FlumeParams) -> Self {
        let s = radians(f.slope_deg);
        let downslope = Vec3::new(m::cos(s), 0.0, -m::sin(s));
        let slope_normal = Vec3::new(m::sin(s), 0.0, m::cos(s));
        let a = radians(f.barrier_angle_deg);
        let up = -downslope * m::cos(a) + slope_normal * m::sin(a);
        let across = Vec3::Y;
        RigFrame {
            downslope,
            slope_normal,
            net: Axes {
                x: across,
                y: up,
                z: across.cross(up),
            },
        }
    }
}

/// Where everything of the rockfall model is.
#[derive(Clone, Debug, PartialEq)]
pub struct RockfallLayout {
    /// Directions.
    pub frame: RigFrame,
    /// The net.
    pub net: NetIndex,
    /// Shackles, one per perimeter ring.
    pub shackles: heapless::Vec<LoopIndex, MAX_WAYPOINTS>,
    /// Corner hoops (bottom-left, bottom-right, top-right, top-left).
    pub hoops: [LoopIndex; 4],
    /// The rope.
    pub rope: RopeIndex,
    /// The rope's slack: over its four sides, how much longer its path through the shackles
    /// is than the straight line between the side's two corner hoops, m (0 for a straight
    /// rope; the net can bag out this much before the rope must stretch).
    pub rope_slack_m: Real,
    /// The boulder node (parked: fixed at its release point until released).
    pub boulder: u32,
    /// Transducers: (id, ring a, ring b) by ring number.
    pub transducers: heapless::Vec<(u32, u32, u32), MAX_TRANSDUCERS>,
    /// Material indices: steel, granite.
    pub steel: u8,
    /// Granite.
    pub granite: u8,
    /// Wall indices: base plate, side walls.
    pub base_wall: u32,
}

/// Node tags: rings use their ring number; these mark the other parts.
pub mod tags {
    /// Shackles.
    pub const SHACKLE: u32 = 1 << 20;
    /// Corner hoops.
    pub const HOOP: u32 = 2 << 20;
    /// Rope.
    pub const ROPE: u32 = 3 << 20;
    /// Boulder.
    pub const BOULDER: u32 = 4 << 20;
}

/// Capacities that fit a rockfall model with these parameters.
pub fn capacity(p: &RockfallParams) -> Capacity {
    // Saturating: this may run on unchecked parameters (check() refuses them afterwards).
    let rings = (p.net.rows.min(10_000) as usize) * (p.net.columns.min(10_000) as usize);
    // A link net's nodes are shared: fewer than 4 a ring but for the perimeter's.
    let ring_nodes = rings.min(10_000) * p.ring.node_count().min(1000) as usize
        + if p.ring.is_link() {
            2 * perimeter_count(&p.net)
        } else {
            0
        };
    let perimeter = perimeter_count(&p.net);
    let loops = (perimeter + 4) * 8;
    // Rope: perimeter legs plus the corner legs, generously.
    let w = (p.net.columns as Real * p.net.column_pitch_m)
        .max(p.flume.post_frame_width_m.min(100.0))
        + 1.0;
    let h =
        (p.net.rows as Real * p.ring.diameter_m).max(p.flume.post_frame_height_m.min(100.0)) + 1.0;
    let rope = (2.0 * (w + h) / p.rope.segment_m.max(1e-3)).min(1e6) as usize + perimeter + 16;
    let nodes = ring_nodes + loops + rope + 1;
    let bonds = ring_nodes + loops + rope;
    Capacity {
        nodes,
        bonds,
        walls: 4,
        shapes: bonds + 1,
        pairs: 24 * nodes + 1024,
    }
}

/// The side ([`super::link_net::EAST`] … `SOUTH`) where perimeter ring (row, col) holds its
/// shackle: the bottom row at its bottom, the top row at its top, the side rings at their
/// outer side (a net of at least two rows).
pub fn shackle_side(net: &NetParams, row: u32, col: u32) -> Option<u32> {
    use super::link_net::{EAST, NORTH, SOUTH, WEST};
    match (row, col) {
        (0, _) => Some(SOUTH),
        (r, _) if r + 1 == net.rows => Some(NORTH),
        (_, c) if c + 1 == net.columns => Some(EAST),
        (_, 0) => Some(WEST),
        _ => None,
    }
}

/// Ring loops a rockfall model needs (those of a link net; 0 for bead rings).
pub fn loop_capacity(p: &RockfallParams) -> usize {
    if p.ring.is_link() {
        let rings = (p.net.rows.min(10_000) as usize) * (p.net.columns.min(10_000) as usize);
        super::link_net::LOOPS_PER_RING as usize * rings
    } else {
        0
    }
}

fn perimeter_count(net: &NetParams) -> usize {
    if net.rows < 2 {
        return net.columns as usize;
    }
    (2 * net.columns + 2 * net.rows.saturating_sub(2)) as usize
}

/// Adds the contact materials and the pair overrides; returns (steel, granite).
pub fn add_materials(
    world: &mut World<'_>,
    mats: &Materials,
    linear_stiffness: Real,
) -> Result<(u8, u8)> {
    // Hertz, or a linear spring of the pair stiffness.
    let material = |m: &super::params::MaterialParams, pair: &super::params::PairParams| {
        Material::hertz(m.young_pa, m.poisson, pair.friction, pair.restitution)
            .with_linear_pair_stiffness(linear_stiffness)
            .with_rolling(pair.rolling)
    };
    let steel = world.add_material(material(&mats.steel, &mats.steel_steel))?;
    let gs = mats.granite_steel;
    let granite = world.add_material(material(&mats.granite, &gs))?;
    world.set_pair(PairOverride {
        a: steel,
        b: granite,
        friction: gs.friction,
        restitution: gs.restitution,
        rolling: gs.rolling,
    })?;
    Ok((steel, granite))
}

/// Adds the flume walls: the base plate (a rectangle `length` long up the slope from the
/// barrier, which stands at its lower end: the flume ends at the barrier and the net hangs
/// free beyond it) and the two side walls (from the top of the flume to `side_wall_gap_m`
/// upslope of the barrier). Returns the base plate's wall index.
pub fn add_flume(
    world: &mut World<'_>,
    f: &FlumeParams,
    frame: &RigFrame,
    steel: u8,
    length: Real,
) -> Result<u32> {
    let base = world.add_wall(
        Wall::rect(
            -frame.downslope * (0.5 * length),
            frame.slope_normal,
            frame.downslope,
            0.5 * length,
            0.5 * f.width_m,
        )
        .with_material(steel),
    )?;
    let wall_len = (length - f.side_wall_gap_m).max(0.1);
    let mid = -frame.downslope * (f.side_wall_gap_m + 0.5 * wall_len) + frame.slope_normal * 0.5;
    for side in [-1.0, 1.0] {
        let c = mid + Vec3::Y * (side * 0.5 * f.width_m);
        world.add_wall(
            Wall::rect(c, Vec3::Y, frame.downslope, 0.5 * wall_len, 0.5).with_material(steel),
        )?;
    }
    Ok(base)
}

/// The boulder as a free node at rest at its release point.
pub fn boulder_node(b: &BoulderParams, frame: &RigFrame, granite: u8) -> Node {
    let r = 0.5 * b.diameter_m;
    let pos =
        -frame.downslope * b.release_distance_m + frame.slope_normal * r + Vec3::Y * b.offset_m;
    Node::sphere(pos, r, b.density_kg_m3)
        .with_material(granite)
        .with_tag(tags::BOULDER)
}

/// Checks the parameters that the core's own checks do not see.
pub fn check(p: &RockfallParams) -> Result<()> {
    ring::check(&p.ring)?;
    if p.ring.is_link() {
        super::link_ring::check(&p.ring)?;
    }
    p.procedure.check()?;
    super::net::check(&p.net, &p.ring)?;
    let bad = |name: &'static str, value: Real, constraint: &'static str| {
        Err(Error::InvalidParameter {
            name,
            value,
            constraint,
        })
    };
    if !(p.boulder.diameter_m > 0.0) {
        return bad("boulder.diameter_m", p.boulder.diameter_m, "must be > 0");
    }
    // Its own range first, so that an absurd diameter is not reported as a bad release point.
    if !(p.boulder.diameter_m <= p.flume.width_m) {
        return bad(
            "boulder.diameter_m",
            p.boulder.diameter_m,
            "must be at most flume.width_m, so that the boulder fits between the side walls",
        );
    }
    if !(p.boulder.release_distance_m > 0.5 * p.boulder.diameter_m + 0.1) {
        return bad(
            "boulder.release_distance_m",
            p.boulder.release_distance_m,
            "must exceed half boulder.diameter_m by more than 0.1 m, so that the boulder starts clear of the net",
        );
    }
    if !(p.flume.slope_deg > 0.0 && p.flume.slope_deg < 80.0) {
        return bad(
            "flume.slope_deg",
            p.flume.slope_deg,
            "must be between 0 and 80 (both excluded)",
        );
    }
    let vertical = 90.0 - p.flume.slope_deg;
    if !(p.flume.barrier_angle_deg >= vertical - 1e-6 && p.flume.barrier_angle_deg <= 135.0) {
        return bad(
            "flume.barrier_angle_deg",
            p.flume.barrier_angle_deg,
            "must be from 90 − flume.slope_deg (vertical) to 135",
        );
    }
    if p.net.rows < 2 {
        return bad(
            "net.rows",
            p.net.rows as Real,
            "must be at least 2 for a barrier",
        );
    }
    if p.boulder.offset_m.abs() > 0.5 * p.flume.width_m - 0.5 * p.boulder.diameter_m {
        return bad(
            "boulder.offset_m",
            p.boulder.offset_m,
            "must be at most (flume.width_m − boulder.diameter_m) / 2 either way, so that the boulder fits between the side walls",
        );
    }
    for t in p.transducers.iter() {
        for rc in [t.ring_a, t.ring_b] {
            if rc[0] >= p.net.rows || rc[1] >= p.net.columns {
                return bad(
                    "transducers",
                    rc[0].max(rc[1]) as Real,
                    "must name rings in the net (a ring_a or ring_b [row, column] is out of the net)",
                );
            }
        }
    }
    Ok(())
}

/// How far the corner hoops sit outside the rope's rectangle round the net (half width
/// `half_w`, height `height`): across, and (top hoops) upwards, m.
fn post_offsets(f: &FlumeParams, half_w: Real, height: Real) -> Result<(Real, Real)> {
    let offset = |frame: Real, rect: Real, name: &'static str, constraint: &'static str| {
        if frame == 0.0 {
            Ok(0.0)
        } else if frame >= rect - 1e-9 && frame <= 20.0 {
            Ok((frame - rect).max(0.0))
        } else {
            Err(Error::InvalidParameter {
                name,
                value: frame,
                constraint,
            })
        }
    };
    Ok((
        0.5 * offset(
            f.post_frame_width_m,
            2.0 * half_w,
            "flume.post_frame_width_m",
            "must be 0, or at least the width of the rope's rectangle round the net (1.87 m for the default 4 × 7 net) and at most 20",
        )?,
        offset(
            f.post_frame_height_m,
            height,
            "flume.post_frame_height_m",
            "must be 0, or at least the height of the rope's rectangle round the net (0.90 m for the default 4 × 7 net) and at most 20",
        )?,
    ))
}

/// Over the sides of a closed rope path (`waypoints`, which pass through the `corners`), the
/// length of the path between consecutive corners less the straight distance between them, m.
fn rope_slack(waypoints: &[Vec3], corners: &[Vec3; 4]) -> Real {
    let n = waypoints.len();
    let Some(start) = waypoints.iter().position(|q| corners.contains(q)) else {
        return 0.0;
    };
    let at = |k: usize| waypoints[(start + k) % n];
    let mut slack: Real = 0.0;
    let (mut path, mut from) = (0.0, at(0));
    for k in 1..=n {
        path += (at(k) - at(k - 1)).length();
        if corners.contains(&at(k)) {
            slack += (path - (at(k) - from).length()).max(0.0);
            path = 0.0;
            from = at(k);
        }
    }
    slack
}

/// Builds the whole rockfall model into an empty `world`.
pub fn build(world: &mut World<'_>, p: &RockfallParams) -> Result<RockfallLayout> {
    check(p)?;
    let frame = RigFrame::new(&p.flume);
    let (steel, granite) = add_materials(world, &p.materials, p.ring.linear_contact())?;
    let base_wall = add_flume(world, &p.flume, &frame, steel, 7.0)?;
    let ax = frame.net;
    let r = 0.5 * p.ring.diameter_m;
    let offset = rope_offset(&p.shackle, &p.ring);
    let (rows, cols) = (p.net.rows, p.net.columns);
    let row0 = p.flume.bottom_rope_height_m + offset + r;
    let pitch = super::net::column_pitch(&p.net, &p.ring);
    let origin = ax.at(-0.5 * (cols - 1) as Real * pitch, row0, 0.0);
    let net = if p.ring.is_link() {
        // The wire loses a shackle rod's wrap where a shackle holds a perimeter ring.
        let rod = LinkRingLaw::rod_loss(&p.ring, p.shackle.rod_radius_m);
        let wrap = |row, col, side| {
            let held = shackle_side(&p.net, row, col) == Some(side);
            if held {
                rod
            } else {
                0.0
            }
        };
        let law = &super::link_ring::CALIBRATED;
        add_link_net(world, origin, &ax, &p.net, &p.ring, law, steel, 0, wrap)?
    } else {
        add_net(world, origin, &ax, &p.net, &p.ring, steel, 0)?
    };

    // Shackles, in rope order: bottom row left to right, right side upwards, top row right to
    // left, left side downwards; corner hoops between the sides.
    let mut shackles = heapless::Vec::<LoopIndex, MAX_WAYPOINTS>::new();
    let mut waypoints = heapless::Vec::<Vec3, MAX_WAYPOINTS>::new();
    let half_w = 0.5 * (cols - 1) as Real * pitch + r + offset;
    let y_bottom = p.flume.bottom_rope_height_m;
    let y_top = row0 + (rows - 1) as Real * net.row_pitch + r + offset;
    let (post, rise) = post_offsets(&p.flume, half_w, y_top - y_bottom)?;
    let corners = [
        ax.at(-half_w - post, y_bottom, 0.0),
        ax.at(half_w + post, y_bottom, 0.0),
        ax.at(half_w + post, y_top + rise, 0.0),
        ax.at(-half_w - post, y_top + rise, 0.0),
    ];
    let full = |_| Error::CapacityFull {
        store: Store::Buffer,
        capacity: MAX_WAYPOINTS as u32,
    };
    let mut shackle = |world: &mut World<'_>,
                       waypoints: &mut heapless::Vec<Vec3, MAX_WAYPOINTS>,
                       row: u32,
                       col: u32,
                       phi_deg: Real,
                       outward: Vec3|
     -> Result<()> {
        let id = net.ring_id(row, col);
        let at = if p.ring.is_link() {
            // The shackle's inner rod sits in the wedge the ring's two capsules make at its
            // edge node: as far in as clears both (a bead ring's round wire needs only the
            // rod's and the wire's radii and the clearance).
            let side = (phi_deg / 90.0) as u32;
            let node = world.position(net.side_node(id, side) as usize);
            let need = p.ring.capsule_radius() + p.shackle.rod_radius_m + super::rope::CLEARANCE_M;
            let sin_min = [1, 3]
                .map(|k| world.position(net.side_node(id, side + k) as usize) - node)
                .iter()
                .map(|d| d.normalize().cross(outward).length())
                .fold(1.0, Real::min);
            node - outward * (need / sin_min - need)
        } else {
            ring::point(net.center(row, col), &ax, &p.ring, radians(phi_deg))
        };
        let (idx, rope_point) = add_shackle(
            world,
            at,
            outward,
            ax.z,
            &p.shackle,
            &p.ring,
            &p.rope,
            steel,
            tags::SHACKLE + id,
        )?;
        shackles.push(idx).map_err(|_| Error::CapacityFull {
            store: Store::Buffer,
            capacity: MAX_WAYPOINTS as u32,
        })?;
        waypoints.push(rope_point).map_err(full)?;
        Ok(())
    };
    waypoints.push(corners[0]).map_err(full)?;
    for col in 0..cols {
        shackle(world, &mut waypoints, 0, col, 270.0, -ax.y)?;
    }
    waypoints.push(corners[1]).map_err(full)?;
    for row in 1..rows - 1 {
        shackle(world, &mut waypoints, row, cols - 1, 0.0, ax.x)?;
    }
    waypoints.push(corners[2]).map_err(full)?;
    for col in (0..cols).rev() {
        shackle(world, &mut waypoints, rows - 1, col, 90.0, ax.y)?;
    }
    waypoints.push(corners[3]).map_err(full)?;
    for row in (1..rows - 1).rev() {
        shackle(world, &mut waypoints, row, 0, 180.0, -ax.x)?;
    }
    let (waypoints, hoops) = add_corner_hoops(
        world,
        &waypoints,
        &corners,
        (&p.rope, &p.shackle),
        steel,
        tags::HOOP,
    )?;
    let rope = add_rope(world, &waypoints, true, &p.rope, steel, tags::ROPE)?;
    let rope_slack_m = rope_slack(&waypoints, &corners);
    let boulder =
        world.add_node(boulder_node(&p.boulder, &frame, granite).with_motion(Motion::Fixed))?;

    let mut transducers = heapless::Vec::new();
    let defaults = default_transducers(&p.net);
    let sites: &[TransducerSite] = if p.transducers.is_empty() {
        &defaults
    } else {
        &p.transducers
    };
    for t in sites {
        let a = net.ring_id(t.ring_a[0], t.ring_a[1]);
        let b = net.ring_id(t.ring_b[0], t.ring_b[1]);
        transducers
            .push((t.id, a, b))
            .map_err(|_| Error::CapacityFull {
                store: Store::Buffer,
                capacity: MAX_TRANSDUCERS as u32,
            })?;
    }
    Ok(RockfallLayout {
        frame,
        net,
        shackles,
        hoops,
        rope,
        rope_slack_m,
        boulder,
        transducers,
        steel,
        granite,
        base_wall,
    })
}
