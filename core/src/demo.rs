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
//!
//! Both are a [`CornerHeldNet`], the fixture of a ring net held at its corners and hit by a
//! ball, which the host's peer benchmark and the thread-count test build too.

use crate::contact::Material;
use crate::error::Result;
use crate::model::net::add_net;
use crate::model::{Axes, NetParams, RingParams};
use crate::node::{Motion, Node};
use crate::real::{Real, Vec3};
use crate::storage::{Buffers, Capacity, StaticStorage};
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
    CornerHeldNet::reference(ring, 0.08).build(world)
}

/// Which of the two nodes nearest a corner holds a ring when the corner lies halfway
/// between them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tie {
    /// The node of the lower index (the smaller angle).
    Lower,
    /// The node of the higher index.
    Upper,
}

/// Where the ball starts, over the middle of the net.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BallStart {
    /// Its surface this far (m) from the nearest wire segment (the height found by bisection
    /// on the clearance to the net's segments).
    Clearance(Real),
    /// Its centre `radius + saddle + capsule radius + gap` above the middle of the net, the
    /// gap in m.
    Gap(Real),
}

/// A corner-held net hit by a ball: a ring net (linked rings at 0.25 m pitch both ways) held
/// at each of its four corner rings by the node nearest the net's outer corner, and a sphere
/// over the net's middle falling onto it. The reference model, the coarse twin, the peer
/// benchmark and the thread-count test are each one of these.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CornerHeldNet {
    /// Rows of rings.
    pub rows: u32,
    /// Columns of rings.
    pub columns: u32,
    /// The rings.
    pub ring: RingParams,
    /// Which node holds a corner ring on a tie.
    pub tie: Tie,
    /// Contact material of the rings.
    pub net_material: Material,
    /// Contact material of the ball (`None`: the rings').
    pub ball_material: Option<Material>,
    /// Ball radius, m.
    pub ball_radius_m: Real,
    /// Ball density, kg/m³.
    pub ball_density: Real,
    /// Ball speed, down (−z), m/s.
    pub ball_speed_mps: Real,
    /// Where the ball starts.
    pub ball_start: BallStart,
}

impl CornerHeldNet {
    /// The 2 × 2 net of `ring`s of the reference model and the coarse twin, and a steel ball of
    /// radius `ball_r` 0.5 mm above the wire, falling at 2 m/s; one steel for all.
    pub fn reference(ring: RingParams, ball_r: Real) -> Self {
        CornerHeldNet {
            rows: 2,
            columns: 2,
            ring,
            tie: Tie::Lower,
            net_material: Material::hertz(2.0e11, 0.3, 0.3, 0.6),
            ball_material: None,
            ball_radius_m: ball_r,
            ball_density: 7850.0,
            ball_speed_mps: 2.0,
            ball_start: BallStart::Clearance(0.0005),
        }
    }

    /// The net of the peer benchmark (`../shared/peers/`: Yade, LAMMPS): 28 `ring`s in a 4 × 7
    /// net, steel of E = 160 GPa, and a 0.6 m granite sphere 1 mm above the net moving at
    /// 8 m/s into it.
    pub fn peer(ring: RingParams) -> Self {
        CornerHeldNet {
            rows: 4,
            columns: 7,
            ring,
            tie: Tie::Upper,
            net_material: Material::hertz(1.6e11, 0.3, 0.3, 0.6),
            ball_material: Some(Material::hertz(5.0e10, 0.25, 0.3, 0.6)),
            ball_radius_m: 0.3,
            ball_density: 2650.0,
            ball_speed_mps: 8.0,
            ball_start: BallStart::Gap(0.001),
        }
    }

    /// Capacity that fits the model (the rings, the ball, 16 candidate pairs a node).
    pub fn capacity(&self) -> Capacity {
        let nodes = (self.rows * self.columns * self.ring.node_count()) as usize + 1;
        Capacity {
            nodes,
            bonds: nodes,
            walls: 0,
            shapes: nodes,
            pairs: 16 * nodes,
        }
    }

    /// Builds the model into `world` (empty).
    pub fn build(&self, world: &mut World<'_>) -> Result<()> {
        let ring = &self.ring;
        let net_material = world.add_material(self.net_material)?;
        let ball_material = match self.ball_material {
            Some(m) => world.add_material(m)?,
            None => net_material,
        };
        let nodes = ring.node_count() as usize;
        let net = NetParams {
            rows: self.rows,
            columns: self.columns,
            column_pitch_m: 0.25,
            slack: 1.0 - 0.25 / 0.3,
        };
        let idx = add_net(world, Vec3::ZERO, &Axes::WORLD, &net, ring, net_material, 0)?;
        // Hold each corner ring by its node nearest the net's outer corner (φ = 225°, 315°,
        // 135°, 45°: node k·N/8 for the eighth k, rounded as `tie` says).
        let n = nodes as u32;
        let bias = match self.tie {
            Tie::Lower => 0,
            Tie::Upper => 4,
        };
        let (last_row, last_col) = (self.rows - 1, self.columns - 1);
        for (row, col, eighth) in [
            (0u32, 0u32, 5u32),
            (0, last_col, 7),
            (last_row, 0, 3),
            (last_row, last_col, 1),
        ] {
            let r = idx.ring(idx.ring_id(row, col));
            let k = ((eighth * n + bias) / 8) % n;
            world.edit_node((r.first_node + k) as usize, |n| n.motion = Motion::Fixed)?;
        }
        // The net's middle: halfway between the two middle rings on its diagonal.
        let centre = (idx.center(last_row / 2, last_col / 2)
            + idx.center(self.rows / 2, self.columns / 2))
            * 0.5;
        let ball_r = self.ball_radius_m;
        let position = match self.ball_start {
            BallStart::Clearance(gap) => {
                let cap_r = ring.capsule_radius();
                let first = idx.nodes().start as usize;
                let rings = (self.rows * self.columns) as usize;
                let clearance = |z: Real| {
                    let c = Vec3::new(centre.x, centre.y, z);
                    let mut d = Real::INFINITY;
                    for r in 0..rings {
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
                    if clearance(mid) < gap {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                Vec3::new(centre.x, centre.y, hi)
            }
            BallStart::Gap(gap) => {
                centre
                    + Vec3::new(
                        0.0,
                        0.0,
                        ball_r + ring.saddle_m + ring.capsule_radius() + gap,
                    )
            }
        };
        world.add_node(
            Node::sphere(position, ball_r, self.ball_density)
                .with_velocity(Vec3::new(0.0, 0.0, -self.ball_speed_mps))
                .with_material(ball_material),
        )?;
        Ok(())
    }
}

/// Time step of the reference run, s.
pub const DT: Real = 2.0e-6;

/// Runs the reference model for `steps` steps and returns its digest.
pub fn reference_digest(steps: u32) -> Result<u64> {
    digest_after(DemoStorage::new().buffers(), DT, build, steps)
}

/// Builds a model by `build` into a world of `buffers` stepped at `dt`, runs it for `steps`
/// steps and returns its digest.
fn digest_after(
    buffers: Buffers<'_>,
    dt: Real,
    build: fn(&mut World<'_>) -> Result<()>,
    steps: u32,
) -> Result<u64> {
    let mut world = World::new(buffers, Params::new(dt))?;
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
    CornerHeldNet::reference(ring, COARSE_BALL_RADIUS_M).build(world)
}

/// Radius of the coarse twin's ball, m: larger than the net's middle opening, so that the net
/// catches it.
pub const COARSE_BALL_RADIUS_M: Real = 0.15;

/// Runs the coarse twin for `steps` steps and returns its digest.
pub fn coarse_digest(steps: u32) -> Result<u64> {
    digest_after(
        CoarseStorage::new().buffers(),
        COARSE_DT,
        build_coarse,
        steps,
    )
}
