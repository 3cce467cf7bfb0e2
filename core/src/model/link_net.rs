//! The link-ring net (`ring.model = "link"`): rows × columns of link rings
//! ([`super::link_ring`]) on a lattice of link nodes, each node shared by the two rings that
//! hook there.
//!
//! Ring (row, col) has four nodes, E, N, W and S. Where it has a neighbour the node is the one it
//! shares with it, half way between their centres: a ring's wire and its neighbour's pass through
//! one point and exchange their force there, so the net has no ring–ring contact. Where it has none
//! (the perimeter) the node is its own, on the ring's circle, where a shackle holds it or the wire
//! hangs free. Each ring carries its wire as a sliding loop, its two diameters as plastic loops and
//! its shape element ([`super::link_shape`]; four ring loops), its wire mass shared over its four
//! nodes, and four contact capsules round it, all of the net's in one contact group: the boulder,
//! shackles and rope touch them, the net's own do not touch each other.
//!
//! The lattice: H nodes (between rings of one row, and the E/W edges), `(C + 1)` a row, then
//! V nodes (between rings of one column, and the N/S edges), `C` a lattice row, `R + 1` of
//! them. The net's pitches are the bead net's ([`super::net`]), so a row's slack shows as
//! the loops' slack.

use super::link_ring::LinkRingLaw;
use super::link_shape::CALIBRATED_SHAPE;
use super::net::{column_pitch, NetIndex};
use super::{ring, Axes, NetParams, RingParams};
use crate::bond::MeshWireParams;
use crate::error::Result;
use crate::node::{flags, Node};
use crate::real::{Real, Vec3, PI};
use crate::world::{BondSpec, World};

/// Contact group of a link net's capsules.
pub const LINK_GROUP: u32 = 1;
/// Ring loops a link ring uses (its wire, its two diameters, its shape element).
pub const LOOPS_PER_RING: u32 = 4;
/// Sides of a ring, in order round it.
pub const EAST: u32 = 0;
/// North (up the net).
pub const NORTH: u32 = 1;
/// West.
pub const WEST: u32 = 2;
/// South (down the net).
pub const SOUTH: u32 = 3;

/// Nodes of a link net of `rows` × `columns` rings.
pub fn node_count(rows: u32, columns: u32) -> u32 {
    rows * (columns + 1) + (rows + 1) * columns
}

/// H node `j` (0 ..= columns) of row `r`.
fn h_node(net: &NetIndex, r: u32, j: u32) -> u32 {
    net.first_node + r * (net.columns + 1) + j
}

/// V node of lattice row `i` (0 ..= rows), column `c`.
fn v_node(net: &NetIndex, i: u32, c: u32) -> u32 {
    net.first_node + net.rows * (net.columns + 1) + i * net.columns + c
}

/// The node of ring `id` on `side` ([`EAST`] … [`SOUTH`]).
pub fn side_node(net: &NetIndex, id: u32, side: u32) -> u32 {
    let (r, c) = (id / net.columns, id % net.columns);
    match side % 4 {
        EAST => h_node(net, r, c + 1),
        NORTH => v_node(net, r + 1, c),
        WEST => h_node(net, r, c),
        _ => v_node(net, r, c),
    }
}

/// Whether ring (row, col) has a neighbour on `side`.
fn has_neighbour(net: &NetIndex, row: u32, col: u32, side: u32) -> bool {
    match side {
        EAST => col + 1 < net.columns,
        NORTH => row + 1 < net.rows,
        WEST => col > 0,
        _ => row > 0,
    }
}

/// The node rings `a` and `b` share, if they are neighbours.
pub fn shared_node(net: &NetIndex, a: u32, b: u32) -> Option<u32> {
    (0..4)
        .map(|side| side_node(net, a, side))
        .find(|n| (0..4).any(|side| side_node(net, b, side) == *n))
        .filter(|_| a != b)
}

/// The force ring `id`'s four loops put on `node` (zero if it is not one of its nodes), N.
pub fn ring_force_on(world: &World<'_>, net: &NetIndex, id: u32, node: u32) -> Vec3 {
    let Some(first) = net.first_loop else {
        return Vec3::ZERO;
    };
    let loops = world.ring_loops();
    let from = (first + LOOPS_PER_RING * id) as usize;
    let mut f = Vec3::ZERO;
    for l in loops.iter().skip(from).take(LOOPS_PER_RING as usize) {
        for (k, &n) in l.nodes().iter().enumerate() {
            if n == node {
                f += l.forces()[k];
            }
        }
    }
    f
}

/// The force the link between neighbours `a` and `b` transmits, N: half the difference of
/// the two rings' loop forces on their shared node (each ring's pull, less what the node's
/// own inertia and contacts take), 0 if they are not neighbours.
pub fn link_force(world: &World<'_>, net: &NetIndex, a: u32, b: u32) -> Real {
    match shared_node(net, a, b) {
        Some(n) => {
            (0.5 * (ring_force_on(world, net, a, n) - ring_force_on(world, net, b, n))).length()
        }
        None => 0.0,
    }
}

/// Adds a link net whose ring (0, 0) is centred at `origin`, columns along `axes.x`, rows
/// along `axes.y` (the bead net's pitches), with `law`. `edge_wrap(row, col, side)` is what
/// the wire loses at a perimeter node (a shackle's rod, or 0 where it hangs free), m. A
/// node's tag is its first ring's number plus `tag0`.
#[allow(clippy::too_many_arguments)]
pub fn add_link_net(
    world: &mut World<'_>,
    origin: Vec3,
    axes: &Axes,
    p: &NetParams,
    ring_p: &RingParams,
    law: &LinkRingLaw,
    material: u8,
    tag0: u32,
    edge_wrap: impl Fn(u32, u32, u32) -> Real,
) -> Result<NetIndex> {
    super::net::check(p, ring_p)?;
    super::link_ring::check(ring_p)?;
    let (rows, cols) = (p.rows, p.columns);
    let net = NetIndex {
        first_node: world.node_count() as u32,
        first_bond: world.bonds().len() as u32,
        rows,
        columns: cols,
        nodes_per_ring: 4,
        origin,
        axes: *axes,
        column_pitch: column_pitch(p, ring_p),
        row_pitch: ring_p.diameter_m * (1.0 - p.slack),
        node_count: node_count(rows, cols),
        bond_count: 4 * rows * cols,
        first_loop: Some(world.ring_loops().len() as u32),
    };
    let c = ring_p.capsule_radius();
    let quarter_mass = 0.25 * ring_p.linear_density() * PI * ring_p.diameter_m;
    let node = |pos: Vec3, rings: u32, id: u32| {
        let m = quarter_mass * rings as Real;
        // The study's node inertia (nothing in the link net turns a node but friction).
        Node::new(pos, c, m, 0.01 * m)
            .with_flags(flags::WALLS)
            .with_material(material)
            .with_tag(tag0 + id)
    };
    let edge = |r: u32, col: u32, phi_deg: Real| {
        ring::point(net.center(r, col), axes, ring_p, phi_deg * PI / 180.0)
    };
    for r in 0..rows {
        for j in 0..=cols {
            let (pos, rings, id) = match j {
                0 => (edge(r, 0, 180.0), 1, net.ring_id(r, 0)),
                j if j == cols => (edge(r, cols - 1, 0.0), 1, net.ring_id(r, cols - 1)),
                j => (
                    0.5 * (net.center(r, j - 1) + net.center(r, j)),
                    2,
                    net.ring_id(r, j - 1),
                ),
            };
            world.add_node(node(pos, rings, id))?;
        }
    }
    for i in 0..=rows {
        for col in 0..cols {
            let (pos, rings, id) = match i {
                0 => (edge(0, col, 270.0), 1, net.ring_id(0, col)),
                i if i == rows => (edge(rows - 1, col, 90.0), 1, net.ring_id(rows - 1, col)),
                i => (
                    0.5 * (net.center(i - 1, col) + net.center(i, col)),
                    2,
                    net.ring_id(i - 1, col),
                ),
            };
            world.add_node(node(pos, rings, id))?;
        }
    }
    let wire = BondSpec::MeshWire(MeshWireParams::contact_only());
    for r in 0..rows {
        for col in 0..cols {
            let id = net.ring_id(r, col);
            let mut nodes = [0u32; 4];
            let mut wraps = [0.0; 4];
            let mut links = [false; 4];
            for side in 0..4 {
                nodes[side as usize] = side_node(&net, id, side);
                links[side as usize] = has_neighbour(&net, r, col, side);
                wraps[side as usize] = if links[side as usize] {
                    law.link_loss
                } else {
                    edge_wrap(r, col, side)
                };
            }
            for k in 0..4 {
                let b = world.add_bond(nodes[k], nodes[(k + 1) % 4], wire, c, material)?;
                world.bonds_mut()[b as usize].group = LINK_GROUP;
            }
            let (rest, wire_law) = law.wire_loop(&wraps)?;
            world.add_ring_loop(&nodes, rest, wire_law)?;
            for (a, b) in [(0, 2), (1, 3)] {
                let (rest, bend) = law.diameter((wraps[a], wraps[b]), (links[a], links[b]))?;
                world.add_ring_loop(&[nodes[a], nodes[b]], rest, bend)?;
            }
            super::link_shape::add_ring_shape(world, &CALIBRATED_SHAPE, nodes)?;
        }
    }
    Ok(net)
}
