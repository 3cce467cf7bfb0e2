//! A small reference model that runs on every target, used to compare digests across them
//! (host f32 against the Cortex-M4F firmware under QEMU) and as a golden-digest regression.
//!
//! A closed ring of 12 beam-bonded wire nodes (capsule contact along its segments) lands on
//! a Hertzian plane with friction while a steel ball lands on the wire, all within the first
//! thousand steps: beam bonds, the co-rotated
//! frame, sphere–segment, sphere–plane and node–plane contacts, friction history, damping and
//! the broad phase all take part.

use crate::body::{flags, Node};
use crate::bond::BeamParams;
use crate::contact::Material;
use crate::error::Result;
use crate::real::{m, Real, Vec3, PI};
use crate::storage::StaticStorage;
use crate::wall::Wall;
use crate::world::{BondSpec, Params, World};

/// Nodes in the reference ring.
pub const RING_NODES: usize = 12;

/// Storage that fits the reference model.
pub type DemoStorage = StaticStorage<16, 16, 2, 32, 128>;

/// Builds the reference model into `world` (empty).
pub fn build(world: &mut World<'_>) -> Result<()> {
    let steel = world.add_material(Material::hertz(2.0e11, 0.3, 0.3, 0.6))?;
    world.add_wall(Wall::plane(Vec3::ZERO, Vec3::Z).with_material(steel))?;
    let radius: Real = 0.15;
    let wire_mass: Real = 0.366;
    let n = RING_NODES as u32;
    let seg = 2.0 * radius * m::sin(PI / RING_NODES as Real);
    let mass = wire_mass / RING_NODES as Real;
    let inertia = mass * seg * seg / 12.0;
    let first = world.nodes().len() as u32;
    for k in 0..n {
        let phi = 2.0 * PI * k as Real / n as Real;
        // Tilted ring, falling at 1 m/s, 0.2 mm above the plane at its low side.
        let p = Vec3::new(
            radius * m::cos(phi),
            radius * m::sin(phi),
            0.0042 + 0.3 * radius * (1.0 + m::cos(phi)),
        );
        world.add_node(
            Node::new(p, 0.004, mass, inertia)
                .with_flags(flags::WALLS)
                .with_material(steel)
                .with_velocity(Vec3::new(0.0, 0.0, -1.0)),
        )?;
    }
    let mut beam = BeamParams::elastic(1.6e11, 0.3, 0.002);
    beam.damping_ratio = 0.02;
    for k in 0..n {
        world.add_bond(
            first + k,
            first + (k + 1) % n,
            BondSpec::Beam(beam),
            0.004,
            steel,
        )?;
    }
    // A steel ball 1 mm above the wire near φ = −90°, falling at 2 m/s: its height is found
    // by bisection on the clearance to the ring's segments.
    let (ball_r, cap_r): (Real, Real) = (0.03, 0.004);
    let clearance = |z: Real, nodes: &[Node]| {
        let c = Vec3::new(0.01, -radius, z);
        let mut d = Real::INFINITY;
        for k in 0..RING_NODES {
            let (a, b) = (nodes[k].pos, nodes[(k + 1) % RING_NODES].pos);
            let s = crate::contact::geometry::closest_on_segment(c, a, b);
            d = d.min((c - (a + (b - a) * s)).length());
        }
        d - ball_r - cap_r
    };
    let (mut lo, mut hi): (Real, Real) = (0.0, 0.3);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if clearance(mid, &world.nodes()[first as usize..]) < 0.001 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    world.add_node(
        Node::sphere(Vec3::new(0.01, -radius, hi), ball_r, 7850.0)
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
