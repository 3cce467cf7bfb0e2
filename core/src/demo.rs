//! Small reference models that run on every target, used to compare digests across them
//! (host f32 against the Cortex-M4F firmware under QEMU) and as golden-digest regressions.
//!
//! * The **reference model**: a 2 × 2 ring net (four interlocked 12-node rings of the barrier
//!   ring, capsule contact along the wire) held at its four outer corners, hit at its centre
//!   by a falling steel ball, within the first thousand steps: beam bonds, the co-rotated
//!   frame, ring–ring (segment–segment) and ball–ring contacts with friction history, bond
//!   damping and the broad phase all take part.
//! * The **coarse twin**, the monitoring unit's digital twin: the same net of coarse
//!   (octagon) rings and a ball larger than the net's middle opening, stepped through the
//!   whole impact ([`COARSE_STEPS`]: the ball strikes, the net stops it and throws it back
//!   up, staying draped over it). The firmware times each of its steps
//!   (`docs/hil.md`, "The twin's worst case").

use crate::contact::Material;
use crate::error::Result;
use crate::model::net::add_net;
use crate::model::{Axes, NetParams, RingParams};
use crate::node::{Motion, Node};
use crate::real::{Real, Vec3};
use crate::storage::StaticStorage;
use crate::world::{Params, World};

/// Nodes in each ring of the reference net.
pub const RING_NODES: usize = 12;

/// Storage that fits the reference model (4 rings, the ball, candidate pairs).
pub type DemoStorage = StaticStorage<64, 64, 1, 64, 256>;

/// Builds the reference model into `world` (empty).
pub fn build(world: &mut World<'_>) -> Result<()> {
    let ring = RingParams {
        nodes: RING_NODES as u32,
        ..RingParams::default()
    };
    build_net(world, &ring, 0.08)
}

/// The 2 × 2 net of `ring`s held at its outer corners, and a steel ball of radius `ball_r`
/// over its centre.
fn build_net(world: &mut World<'_>, ring: &RingParams, ball_r: Real) -> Result<()> {
    let steel = world.add_material(Material::hertz(2.0e11, 0.3, 0.3, 0.6))?;
    let nodes = ring.node_count() as usize;
    let net = NetParams {
        rows: 2,
        columns: 2,
        column_pitch_m: 0.25,
        slack: 1.0 - 0.25 / 0.3,
    };
    let idx = add_net(world, Vec3::ZERO, &Axes::WORLD, &net, ring, steel, 0)?;
    // Hold each ring by its node nearest the net's outer corner (φ = 225°, 315°, 135°, 45°).
    let n = nodes as u32;
    for (row, col, eighth) in [(0u32, 0u32, 5u32), (0, 1, 7), (1, 0, 3), (1, 1, 1)] {
        let r = idx.ring(idx.ring_id(row, col));
        let k = (eighth * n / 8) % n;
        world.edit_node((r.first_node + k) as usize, |n| n.motion = Motion::Fixed)?;
    }
    // A steel ball over the net's centre, 0.5 mm above the wire (the height found by
    // bisection on the clearance to the net's segments), falling at 2 m/s.
    let cap_r = ring.capsule_radius();
    let centre = (idx.center(0, 0) + idx.center(1, 1)) * 0.5;
    let first = idx.nodes().start as usize;
    let clearance = |z: Real| {
        let c = Vec3::new(centre.x, centre.y, z);
        let mut d = Real::INFINITY;
        for r in 0..4 {
            let ring = first + r * nodes;
            for k in 0..nodes {
                let (a, b) = (
                    world.position(ring + k),
                    world.position(ring + (k + 1) % nodes),
                );
                let s = crate::contact::geometry::closest_on_segment(c, a, b);
                d = d.min((c - (a + (b - a) * s)).length());
            }
        }
        d - ball_r - cap_r
    };
    let (mut lo, mut hi): (Real, Real) = (centre.z, centre.z + 0.5);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if clearance(mid) < 0.0005 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    world.add_node(
        Node::sphere(Vec3::new(centre.x, centre.y, hi), ball_r, 7850.0)
            .with_velocity(Vec3::new(0.0, 0.0, -2.0))
            .with_material(steel),
    )?;
    Ok(())
}

/// Time step of the reference run, s.
pub const DT: Real = 2.0e-6;

/// Runs the reference model for `steps` steps and returns its digest.
pub fn reference_digest(steps: u32) -> Result<u64> {
    let mut storage = DemoStorage::new();
    let mut world = World::new(storage.buffers(), Params::new(DT))?;
    build(&mut world)?;
    world.run(steps)?;
    Ok(world.digest())
}

/// Storage that fits the coarse twin (4 octagons, the ball, candidate pairs).
pub type CoarseStorage = StaticStorage<40, 40, 1, 40, 192>;

/// Time step of the coarse twin, s.
pub const COARSE_DT: Real = 1.0e-5;

/// Steps of the coarse twin's whole impact: 0.2 s, from the first touch (the ball starts 0.5 mm
/// above the wire) until the net has stopped the ball (0.155 s) and thrown it back up at its
/// full rebound speed.
pub const COARSE_STEPS: u32 = 20_000;

/// Builds the coarse twin into `world` (empty).
pub fn build_coarse(world: &mut World<'_>) -> Result<()> {
    let ring = RingParams {
        model: crate::model::RingModel::Coarse,
        ..RingParams::default()
    };
    build_net(world, &ring, COARSE_BALL_RADIUS_M)
}

/// Radius of the coarse twin's ball, m: larger than the net's middle opening, so that the net
/// catches it.
pub const COARSE_BALL_RADIUS_M: Real = 0.15;

/// Runs the coarse twin for `steps` steps and returns its digest.
pub fn coarse_digest(steps: u32) -> Result<u64> {
    let mut storage = CoarseStorage::new();
    let mut world = World::new(storage.buffers(), Params::new(COARSE_DT))?;
    build_coarse(&mut world)?;
    world.run(steps)?;
    Ok(world.digest())
}
