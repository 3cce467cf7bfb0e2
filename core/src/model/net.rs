//! The ring net: rows × columns of rings, each interlocked with its four neighbours.
//!
//! All rings have the same saddle shape (SPEC §4); on a square pitch of 0.25 m a ring's wire
//! passes over its neighbour's at one crossing of their outlines and under it at the other,
//! which is a Gauss linking number of 1 with each of the four neighbours and 0 with the
//! diagonal ones (which do not even overlap). The row pitch is `d·(1 − ψ)` for the initial
//! slack ψ: linked rings overlap by h = ψ·d up the net.

use super::ring::{add_ring, RingIndex};
use super::{Axes, NetParams, RingParams};
use crate::error::{Error, Result};
use crate::real::{Real, Vec3};
use crate::world::World;

/// Where the rings of a net are.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NetIndex {
    /// First node of ring 0.
    pub first_node: u32,
    /// First bond of ring 0.
    pub first_bond: u32,
    /// Rows.
    pub rows: u32,
    /// Columns.
    pub columns: u32,
    /// Nodes per ring.
    pub nodes_per_ring: u32,
    /// Centre of ring (0, 0), m.
    pub origin: Vec3,
    /// Net axes (x across, y up the net, z the normal).
    pub axes: Axes,
    /// Column pitch, m.
    pub column_pitch: Real,
    /// Row pitch, m.
    pub row_pitch: Real,
    /// Nodes of the net (from `first_node`).
    pub node_count: u32,
    /// Bonds of the net (from `first_bond`): ring bonds, or a link net's capsules.
    pub bond_count: u32,
    /// The first ring loop of a link net ([`super::link_net`]: ring `id`'s wire is loop
    /// `first_loop + 4·id`, its E–W and N–S diameters and its shape element the next three);
    /// `None` for bead rings.
    pub first_loop: Option<u32>,
}

impl NetIndex {
    /// Ring number of (row, column).
    pub fn ring_id(&self, row: u32, column: u32) -> u32 {
        row * self.columns + column
    }
    /// Node and bond ranges of bead ring `id` (fine or coarse; a link net's rings share
    /// their nodes: [`NetIndex::side_node`]).
    pub fn ring(&self, id: u32) -> RingIndex {
        RingIndex {
            first_node: self.first_node + id * self.nodes_per_ring,
            first_bond: self.first_bond + id * self.nodes_per_ring,
            count: self.nodes_per_ring,
        }
    }
    /// Number of rings.
    pub fn rings(&self) -> u32 {
        self.rows * self.columns
    }
    /// All net nodes.
    pub fn nodes(&self) -> core::ops::Range<u32> {
        self.first_node..self.first_node + self.node_count
    }
    /// Bond range of all rings (each ring's bonds follow its nodes).
    pub fn bonds(&self) -> core::ops::Range<u32> {
        self.first_bond..self.first_bond + self.bond_count
    }
    /// The node of ring `id` on side `side` (0 E, 1 N, 2 W, 3 S, along the net's axes): a
    /// link ring's node there, or a bead ring's node at φ = side·90°.
    pub fn side_node(&self, id: u32, side: u32) -> u32 {
        match self.first_loop {
            Some(_) => super::link_net::side_node(self, id, side),
            None => {
                let r = self.ring(id);
                r.first_node + (side % 4) * r.count / 4
            }
        }
    }
    /// Centre of ring (row, column) as built, m.
    pub fn center(&self, row: u32, column: u32) -> Vec3 {
        self.origin
            + self.axes.at(
                column as Real * self.column_pitch,
                row as Real * self.row_pitch,
                0.0,
            )
    }
    /// True if (row, column) is on the perimeter.
    pub fn is_perimeter(&self, row: u32, column: u32) -> bool {
        row == 0 || column == 0 || row + 1 == self.rows || column + 1 == self.columns
    }
}

/// Closest distance between the centre lines of two rings whose centres are `offset` apart
/// (sampled at 96 points each).
fn closest_approach(ring: &RingParams, offset: Vec3) -> Real {
    let axes = super::Axes::WORLD;
    let samples = 96;
    let mut pts = [Vec3::ZERO; 96];
    for (i, p) in pts.iter_mut().enumerate() {
        *p = super::ring::point(
            Vec3::ZERO,
            &axes,
            ring,
            2.0 * crate::real::PI * i as Real / samples as Real,
        );
    }
    let mut closest = Real::INFINITY;
    for a in pts.iter() {
        for b in pts.iter() {
            closest = closest.min((*a - (*b + offset)).length());
        }
    }
    closest
}

/// The column pitch actually used: `column_pitch_m`, widened in 1 mm steps while diagonal
/// neighbours' wires would start closer than 1 mm (a slack above ~0.44 brings the outlines of
/// diagonal rings over each other at 0.25 m pitch).
pub fn column_pitch(p: &NetParams, ring: &RingParams) -> Real {
    let row_pitch = ring.diameter_m * (1.0 - p.slack);
    let mut pitch = p.column_pitch_m;
    if p.rows < 2 || p.columns < 2 {
        return pitch;
    }
    let clear = 2.0 * ring.capsule_radius() + 0.001;
    for _ in 0..200 {
        if closest_approach(ring, Vec3::new(pitch, row_pitch, 0.0)) >= clear {
            break;
        }
        pitch += 0.001;
    }
    pitch
}

/// Checks net parameters.
pub fn check(p: &NetParams, ring: &RingParams) -> Result<()> {
    let bad = |name, value, constraint| {
        Err(Error::InvalidParameter {
            name,
            value,
            constraint,
        })
    };
    if p.rows < 1 {
        return bad("net.rows", p.rows as Real, "must be at least 1");
    }
    if p.columns < 1 {
        return bad("net.columns", p.columns as Real, "must be at least 1");
    }
    if !(p.slack >= 0.0 && p.slack < 0.6) {
        return bad("net.slack", p.slack, "must be ≥ 0 and below 0.6");
    }
    // Linked rings must overlap, and diagonal neighbours must not.
    let d = ring.diameter_m;
    let row_pitch = d * (1.0 - p.slack);
    if !(p.column_pitch_m > 0.5 * d && p.column_pitch_m < d) {
        return bad(
            "net.column_pitch_m",
            p.column_pitch_m,
            "must be between half the ring diameter and the ring diameter (ring.diameter_m), so that neighbours link",
        );
    }
    // Rings two rows apart must stay clear of each other (they do not link).
    if p.rows > 2 && !(2.0 * row_pitch > d + 2.0 * ring.capsule_radius() + 0.001) {
        return bad(
            "net.slack",
            p.slack,
            "must be smaller, or rings two rows apart touch (below 0.487 for 300 mm rings)",
        );
    }
    // Horizontal neighbours must still overlap (and so link) at the widened pitch.
    let pitch = column_pitch(p, ring);
    if !(pitch < d - 2.0 * ring.capsule_radius()) {
        return bad(
            "net.slack",
            p.slack,
            "must be smaller (no column pitch keeps diagonal rings apart and neighbours linked)",
        );
    }
    if p.rows.saturating_mul(p.columns) > 10_000 {
        return bad(
            "net.rows",
            p.rows as Real,
            "must keep net.rows × net.columns at most 10000 rings",
        );
    }
    Ok(())
}

/// Adds a net whose ring (0, 0) is centred at `origin`, columns along `axes.x`, rows along
/// `axes.y`. Ring number `row·columns + column` is stored as the node tag plus `tag0`.
pub fn add_net(
    world: &mut World<'_>,
    origin: Vec3,
    axes: &Axes,
    p: &NetParams,
    ring: &RingParams,
    material: u8,
    tag0: u32,
) -> Result<NetIndex> {
    check(p, ring)?;
    if ring.is_link() {
        // A link net is its own builder's (super::link_net), which only the rockfall barrier
        // and the ring rig call.
        return Err(Error::InvalidParameter {
            name: "ring.model",
            value: 2.0,
            constraint: "must be \"fine\" or \"coarse\" for this model: \"link\" builds the \
                         rockfall barrier and the ring tensile rig only",
        });
    }
    let index = NetIndex {
        first_node: world.node_count() as u32,
        first_bond: world.bonds().len() as u32,
        rows: p.rows,
        columns: p.columns,
        nodes_per_ring: ring.node_count(),
        origin,
        axes: *axes,
        column_pitch: column_pitch(p, ring),
        row_pitch: ring.diameter_m * (1.0 - p.slack),
        node_count: p.rows * p.columns * ring.node_count(),
        bond_count: p.rows * p.columns * ring.node_count(),
        first_loop: None,
    };
    for row in 0..p.rows {
        for column in 0..p.columns {
            let id = index.ring_id(row, column);
            add_ring(
                world,
                index.center(row, column),
                axes,
                ring,
                material,
                tag0 + id,
            )?;
        }
    }
    Ok(index)
}
