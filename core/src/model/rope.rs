//! The rope, the shackles that join perimeter rings to it, and the hoops at the posts that it
//! slides through.
//!
//! * The rope is a chain of beam-bonded segments along a closed polyline of waypoints
//!   (anchor hoops and shackles), each leg cut into equal segments of at least `segment_m`
//!   (the shortest segment sets the time step: `ceil` would leave pieces down to 4.2 cm); its
//!   bending stiffness is a fraction of the solid section's (strands slide on each other).
//! * A shackle is a stiff rectangular hoop of 4 beam-bonded nodes at its corners, in the plane
//!   spanned by the ring's outward direction and the net normal: the ring's wire passes
//!   through its inner end, the rope through its outer end, 2 mm clear of the rod, so it
//!   slides on both. Its sides are straight, so one beam (and one contact capsule) per side
//!   gives the whole hoop; more nodes on a side would only add light, stiff modes that cut
//!   the time step (SPEC §3: stiff small parts should not force a tiny dt): with 8 nodes a
//!   hoop, the barrier's time step would be 4.83 µs instead of 5.78 (at N = 24).
//! * A corner hoop is a fixed circle of 8 nodes around the rope at a post: the rope slides
//!   and turns in it (SPEC §4: "attached to rigid posts … through rings that let it rotate
//!   and slide").

use super::{RingParams, RopeParams, ShackleParams};
use crate::bond::BeamParams;
use crate::error::{Error, Result, Store};
use crate::node::{flags, Motion, Node};
use crate::real::{m, Real, Vec3, PI};
use crate::rotation::segment_frame;
use crate::world::{BondSpec, World};

/// Clearance between a wire and the rod of the hoop it passes through, m.
pub const CLEARANCE_M: Real = 0.002;
/// Most waypoints of a rope.
pub const MAX_WAYPOINTS: usize = 256;

/// Where a shackle puts the ring wire and the rope, along its long axis from its centre:
/// `(ring_wire, rope)` offsets, m. The ring wire sits at the inner end (2 mm clear of the
/// rod); the rope in the middle of the space left, so that it may pass the hoop obliquely
/// (the side legs run diagonally to the posts) without touching it.
pub fn shackle_offsets(s: &ShackleParams, ring: &RingParams) -> (Real, Real) {
    let half = 0.5 * s.length_m;
    let ring_at = -(half - s.rod_radius_m - ring.capsule_radius() - CLEARANCE_M);
    (
        ring_at,
        0.5 * (ring_at + ring.capsule_radius() + half - s.rod_radius_m),
    )
}

/// Distance from a ring's wire to the rope axis through its shackle, m.
pub fn rope_offset(s: &ShackleParams, ring: &RingParams) -> Real {
    let (a, b) = shackle_offsets(s, ring);
    b - a
}

/// Node range of a closed loop of bonded nodes (shackle or hoop).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LoopIndex {
    /// First node.
    pub first_node: u32,
    /// Nodes.
    pub count: u32,
}

/// Adds a closed loop through `points` (≤ 16) with beam bonds of a solid rod.
#[allow(clippy::too_many_arguments)]
fn add_loop(
    world: &mut World<'_>,
    points: &[Vec3],
    rod_radius: Real,
    young: Real,
    mass: Real,
    motion: Motion,
    material: u8,
    tag: u32,
) -> Result<LoopIndex> {
    let n = points.len() as u32;
    let mut length: Real = 0.0;
    for k in 0..points.len() {
        length += (points[(k + 1) % points.len()] - points[k]).length();
    }
    let seg = length / n as Real;
    let node_mass = mass / n as Real;
    let first = world.node_count() as u32;
    for (k, p) in points.iter().enumerate() {
        let next = points[(k + 1) % points.len()];
        world.add_node(
            Node::new(*p, rod_radius, node_mass, node_mass * seg * seg / 12.0)
                .with_rotation(segment_frame(*p, next))
                .with_motion(motion)
                .with_flags(flags::WALLS)
                .with_material(material)
                .with_tag(tag),
        )?;
    }
    let beam = BeamParams::elastic(young, 0.3, rod_radius);
    for k in 0..n {
        world.add_bond(
            first + k,
            first + (k + 1) % n,
            BondSpec::Beam(beam),
            rod_radius,
            material,
        )?;
    }
    Ok(LoopIndex {
        first_node: first,
        count: n,
    })
}

/// Adds a shackle whose inner end holds a ring wire at `ring_point`; `outward` points from
/// the ring to the rope, `across` is the net normal. Returns the loop and the rope point.
#[allow(clippy::too_many_arguments)]
pub fn add_shackle(
    world: &mut World<'_>,
    ring_point: Vec3,
    outward: Vec3,
    across: Vec3,
    s: &ShackleParams,
    ring: &RingParams,
    rope: &RopeParams,
    material: u8,
    tag: u32,
) -> Result<(LoopIndex, Vec3)> {
    let (ring_at, rope_at) = shackle_offsets(s, ring);
    if ring_at >= 0.0
        || rope_at - ring_at < ring.capsule_radius() + 0.5 * rope.diameter_m + CLEARANCE_M
    {
        return Err(Error::InvalidParameter {
            name: "shackle.length_m",
            value: s.length_m,
            constraint: "must be larger, so that the ring wire and the rope fit in the shackle; \
                         a thinner shackle.rod_radius_m, ring wire or rope also helps",
        });
    }
    if 0.5 * s.width_m - s.rod_radius_m <= 0.5 * rope.diameter_m {
        return Err(Error::InvalidParameter {
            name: "shackle.width_m",
            value: s.width_m,
            constraint: "must be larger, so that the rope fits between the shackle's rods; a \
                         thinner shackle.rod_radius_m or rope also helps",
        });
    }
    let center = ring_point - outward * ring_at;
    let (hl, hw) = (0.5 * s.length_m, 0.5 * s.width_m);
    let corner = |a: Real, b: Real| center + outward * a + across * b;
    let points = [
        corner(-hl, -hw),
        corner(hl, -hw),
        corner(hl, hw),
        corner(-hl, hw),
    ];
    let idx = add_loop(
        world,
        &points,
        s.rod_radius_m,
        s.young_pa,
        s.mass_kg,
        Motion::Free,
        material,
        tag,
    )?;
    Ok((idx, center + outward * rope_at))
}

/// Adds a fixed corner hoop at each of `corners` (in order round the rope's closed
/// `waypoints`, where the rope turns at a post) and returns the rope's path through them and
/// the hoops (tags `tag0 + k`). At a corner where the rope turns by 90° (the straight layout)
/// the hoop's axis is along the rope's mean direction and the rope crosses it obliquely. On a
/// wide post frame the rope makes a hairpin in the top (and bottom) hoops: its two legs meet
/// at a sharp angle, and the rope's own segments next to the corner would start inside each
/// other. There it runs through the hoop along the hoop's axis, across the hairpin, for two
/// segments and turns down into its legs at both ends; pulled towards the net it bears on the
/// hoop's inner side, as a rope in a ring at a post does.
pub fn add_corner_hoops(
    world: &mut World<'_>,
    waypoints: &[Vec3],
    corners: &[Vec3; 4],
    (rope, shackle): (&RopeParams, &ShackleParams),
    material: u8,
    tag0: u32,
) -> Result<(heapless::Vec<Vec3, MAX_WAYPOINTS>, [LoopIndex; 4])> {
    let full = |_| Error::CapacityFull {
        store: Store::Buffer,
        capacity: MAX_WAYPOINTS as u32,
    };
    let mut hoops = [LoopIndex {
        first_node: 0,
        count: 0,
    }; 4];
    let n = waypoints.len();
    let mut path = heapless::Vec::<Vec3, MAX_WAYPOINTS>::new();
    let mut corner_slot = 0;
    let free = 0.5 * rope.diameter_m + shackle.rod_radius_m + CLEARANCE_M + 0.005;
    for k in 0..n {
        if corner_slot < 4 && waypoints[k] == corners[corner_slot] {
            let prev = waypoints[(k + n - 1) % n];
            let next = waypoints[(k + 1) % n];
            let (d_in, d_out) = (
                (waypoints[k] - prev).normalize(),
                (next - waypoints[k]).normalize(),
            );
            // Half the angle between the two legs; a node a (short, ≥ half nominal) segment
            // down each leg must stay two rope radii plus clearance from the other leg.
            let half_open = 0.5 * m::acos((-d_in.dot(d_out)).clamp(-1.0, 1.0));
            let hairpin = rope.segment_m * m::sin(half_open) < rope.diameter_m + 2.0 * CLEARANCE_M;
            // Across the hairpin, or the rope's mean direction through the corner.
            let axis = (d_in + d_out).normalize();
            let cos_beta = if hairpin {
                // Half the run along the axis: a full rope segment, so that the hairpin's
                // segments are no shorter (and stiffer, for dt) than the rest of the rope,
                // and at least `free`, so that the legs leave the hoop clear of its rod.
                let half = free.max(rope.segment_m);
                for q in [
                    waypoints[k] - axis * half,
                    waypoints[k],
                    waypoints[k] + axis * half,
                ] {
                    path.push(q).map_err(full)?;
                }
                1.0
            } else {
                path.push(waypoints[k]).map_err(full)?;
                // The rope crosses the hoop's plane at its centre at angle β to its axis;
                // its closest approach to the hoop's segments is R·cos β·cos(π/8) (8-gon),
                // which must leave the rope and rod radii plus 5 mm free.
                d_in.dot(axis).max(0.2)
            };
            let hoop_r = free / (cos_beta * m::cos(PI / 8.0));
            hoops[corner_slot] = add_corner_hoop(
                world,
                waypoints[k],
                axis,
                hoop_r,
                shackle.rod_radius_m,
                material,
                tag0 + corner_slot as u32,
            )?;
            corner_slot += 1;
        } else {
            path.push(waypoints[k]).map_err(full)?;
        }
    }
    Ok((path, hoops))
}

/// Adds a fixed circular hoop of radius `radius` (centre line) and rod `rod_radius` around
/// `center`, its axis along `axis`.
pub fn add_corner_hoop(
    world: &mut World<'_>,
    center: Vec3,
    axis: Vec3,
    radius: Real,
    rod_radius: Real,
    material: u8,
    tag: u32,
) -> Result<LoopIndex> {
    let a = axis.normalize();
    let u = a.any_orthonormal_vector();
    let v = a.cross(u);
    let mut points = [Vec3::ZERO; 8];
    for (k, p) in points.iter_mut().enumerate() {
        let phi = 2.0 * PI * k as Real / 8.0;
        *p = center + u * (radius * m::cos(phi)) + v * (radius * m::sin(phi));
    }
    add_loop(
        world,
        &points,
        rod_radius,
        2.1e11,
        1.0,
        Motion::Fixed,
        material,
        tag,
    )
}

/// Node and bond ranges of a rope.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RopeIndex {
    /// First node.
    pub first_node: u32,
    /// First bond.
    pub first_bond: u32,
    /// Nodes.
    pub nodes: u32,
    /// Bonds (= nodes for a closed rope).
    pub bonds: u32,
}

/// The rope's beam bond.
pub fn rope_beam(p: &RopeParams) -> BeamParams {
    let r = 0.5 * p.diameter_m;
    let mut b = BeamParams::elastic(p.young_pa, 0.3, r);
    b.bending_scale = p.bending_fraction;
    b.damping_ratio = p.bond_damping_ratio;
    b.tensile_strength = p.breaking_force_n / b.area();
    b.axial_failure_only = true;
    b
}

/// Adds a rope along the polyline `waypoints` (closed if `closed`), each leg cut into equal
/// segments of at least `segment_m` (a leg shorter than that is one segment).
pub fn add_rope(
    world: &mut World<'_>,
    waypoints: &[Vec3],
    closed: bool,
    p: &RopeParams,
    material: u8,
    tag: u32,
) -> Result<RopeIndex> {
    let bad = |name, value, constraint| {
        Err(Error::InvalidParameter {
            name,
            value,
            constraint,
        })
    };
    if waypoints.len() < 2 {
        return bad("waypoints", waypoints.len() as Real, "must be at least 2");
    }
    if !(p.segment_m > 0.0) {
        return bad("rope.segment_m", p.segment_m, "must be > 0");
    }
    if !(p.diameter_m > 0.0) {
        return bad("rope.diameter_m", p.diameter_m, "must be > 0");
    }
    let r = 0.5 * p.diameter_m;
    let area = PI * r * r;
    let linear = p.density_kg_m3 * area * p.fill_factor;
    let first_node = world.node_count() as u32;
    let legs = if closed {
        waypoints.len()
    } else {
        waypoints.len() - 1
    };
    for leg in 0..legs {
        let a = waypoints[leg];
        let b = waypoints[(leg + 1) % waypoints.len()];
        let len = (b - a).length();
        // Pieces of at least the nominal length (the shortest piece sets the time step).
        let pieces = m::floor_clamped(len / p.segment_m).max(1) as u32;
        let seg = len / pieces as Real;
        let mass = linear * seg;
        for k in 0..pieces {
            let pos = a + (b - a) * (k as Real / pieces as Real);
            world.add_node(
                Node::new(pos, r, mass, mass * seg * seg / 12.0)
                    .with_rotation(segment_frame(a, b))
                    .with_flags(flags::WALLS)
                    .with_material(material)
                    .with_tag(tag),
            )?;
        }
    }
    if !closed {
        let last = waypoints[waypoints.len() - 1];
        let seg = p
            .segment_m
            .min((last - waypoints[waypoints.len() - 2]).length());
        let mass = linear * seg;
        world.add_node(
            Node::new(last, r, mass, mass * seg * seg / 12.0)
                .with_flags(flags::WALLS)
                .with_material(material)
                .with_tag(tag),
        )?;
    }
    let nodes = world.node_count() as u32 - first_node;
    let first_bond = world.bonds().len() as u32;
    let spec = BondSpec::Beam(rope_beam(p));
    let bonds = if closed { nodes } else { nodes - 1 };
    for k in 0..bonds {
        world.add_bond(
            first_node + k,
            first_node + (k + 1) % nodes,
            spec,
            r,
            material,
        )?;
    }
    Ok(RopeIndex {
        first_node,
        first_bond,
        nodes,
        bonds,
    })
}
