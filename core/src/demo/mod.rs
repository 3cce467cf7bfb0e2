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
//! * The **mesh-panel twin** of the wire-mesh barrier: a 1 m × 1 m DT wire-mesh panel (the
//!   calibrated mesh of `model::mesh`, no selvedge) in the constant-width tensile rig of
//!   `model::mesh_rigs`, stretched across the pattern at 1 m/s from a uniform stretch rate
//!   ([`MESH_TWIN_STEPS`]: 15 mm, 1.5 % strain; the single wires yield at about 1.05 % and
//!   harden): the wire law's elastic, plastic and hardening branches take part
//!   (`docs/hil.md`, "The mesh-panel twin").
//!
//! * The **link twin** ([`link_twin`]): a 2 × 2 net of link rings (ring loops through shared
//!   link nodes) struck by a steel ball: the ring loop's elastic, plastic and breaking laws
//!   on the firmware.
//!
//! The first two are a [`CornerHeldNet`], the fixture of a ring net held at its corners and
//! hit by a ball, which the host's peer benchmark and the thread-count test build too.

mod link_twin;

pub use link_twin::*;

use crate::contact::Material;
use crate::error::Result;
use crate::model::mesh_rigs::{self, MeshRig, MeshRigParams};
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
    digest_after(DemoStorage::new().buffers(), Params::new(DT), build, steps)
}

/// Builds a model by `build` into a world of `buffers` run with `params`, runs it for `steps`
/// steps and returns its digest.
fn digest_after(
    buffers: Buffers<'_>,
    params: Params,
    build: fn(&mut World<'_>) -> Result<()>,
    steps: u32,
) -> Result<u64> {
    let mut world = World::new(buffers, params)?;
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
        Params::new(COARSE_DT),
        build_coarse,
        steps,
    )
}

/// Storage that fits the mesh-panel twin: exactly [`mesh_rigs::capacity`] of
/// [`mesh_twin_rig`] (352 nodes; 1056 bonds and shapes, 2816 candidate pairs), checked by a
/// unit test.
pub type MeshTwinStorage = StaticStorage<352, 1056, 0, 1056, 2816>;

/// Time step of the mesh-panel twin, s: 0.54 of the world's `critical_dt` (9.2 µs, itself 0.8
/// of the stability limit of the stiffest wire).
pub const MESH_TWIN_DT: Real = 5.0e-6;

/// Speed of the mesh-panel twin's moving clamp, m/s (a stretch rate of about 1/s: the mesh's
/// in-plane wave crosses the panel in under a millisecond, so the stretch stays uniform).
pub const MESH_TWIN_PULL_SPEED_MPS: Real = 1.0;

/// Steps of the mesh-panel twin: 15 ms, 15 mm of clamp travel (1.44 % strain over the 1.04 m
/// gauge). In f32 the first single wire yields at step 2,077 (1.0 % strain), all 312 of them
/// by step 2,129; the last 870 steps harden them (largest tension 4.12 kN at the end, the
/// yield force 4 kN, the plateau 5 kN). About 13 s on QEMU (`docs/hil.md`).
pub const MESH_TWIN_STEPS: u32 = 3_000;

/// The mesh-panel twin's rig: the calibration rig of [`mesh_rigs`] on its default specimen
/// (a 1 m × 1 m DT mesh, the calibrated wire, no selvedge), pulled across the pattern.
///
/// Across, not along: the stretch across the pattern loads the single wires nearly along
/// their axis, so they yield at about 1 % strain (along the pattern it takes about 2 %,
/// twice the steps). No selvedge: the rig prescribes the motion of every edge node, so a
/// selvedge would only stretch between prescribed nodes (cost, no response).
pub fn mesh_twin_rig() -> MeshRigParams {
    MeshRigParams {
        direction: MeshRig::Across,
        pull_speed_mps: MESH_TWIN_PULL_SPEED_MPS,
        pull_m: MESH_TWIN_PULL_SPEED_MPS * MESH_TWIN_DT * MESH_TWIN_STEPS as Real,
        ..MeshRigParams::default()
    }
}

/// Run parameters of the mesh-panel twin: the rig's ([`mesh_rigs::params`]) at
/// [`MESH_TWIN_DT`].
pub fn mesh_twin_params() -> Params {
    mesh_rigs::params(&mesh_twin_rig(), MESH_TWIN_DT)
}

/// Builds the mesh-panel twin into `world` (empty): the rig of [`mesh_twin_rig`], every free
/// node starting at the rig's affine velocity field (the uniform stretch rate), so that the
/// run is the load and not the start-up wave of a clamp jerked to its full speed.
pub fn build_mesh_twin(world: &mut World<'_>) -> Result<()> {
    let rig = mesh_rigs::build(world, &mesh_twin_rig())?;
    let v = rig.direction * MESH_TWIN_PULL_SPEED_MPS;
    let first = rig.mesh.first_node as usize;
    for i in first..first + rig.mesh.geometry.nodes() as usize {
        let s = world.position(i).dot(rig.gauge_axis) / rig.gauge;
        world.edit_node(i, |n| {
            if matches!(n.motion, Motion::Free) {
                n.vel = v * s;
            }
        })?;
    }
    Ok(())
}

/// Runs the mesh-panel twin for `steps` steps and returns its digest.
pub fn mesh_twin_digest(steps: u32) -> Result<u64> {
    digest_after(
        MeshTwinStorage::new().buffers(),
        mesh_twin_params(),
        build_mesh_twin,
        steps,
    )
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::bond::BondLaw;

    /// Runs `f` on a thread with room for a [`MeshTwinStorage`] on its stack (1.3 MB in f32,
    /// more in f64: above a test thread's default 2 MiB).
    fn with_big_stack(f: impl FnOnce() + Send + 'static) {
        std::thread::Builder::new()
            .stack_size(64 << 20)
            .spawn(f)
            .expect("spawn the test thread")
            .join()
            .expect("the test thread panicked");
    }

    #[test]
    fn mesh_twin_storage_is_its_rigs_capacity() {
        let cap = mesh_rigs::capacity(&mesh_twin_rig()).expect("the rig's capacity");
        with_big_stack(move || {
            let mut storage = MeshTwinStorage::new();
            let b = storage.buffers();
            let held = Capacity {
                nodes: b.nodes.len(),
                bonds: b.bonds.len(),
                walls: b.walls.len(),
                shapes: b.shapes.len(),
                pairs: b.pairs.len(),
            };
            assert_eq!(held, cap);
        });
    }

    /// The twin's load case: the wires stay elastic for most of the run, then yield (every
    /// single wire: the stretch across the pattern is uniform) and harden, well below their
    /// plateau; no contact.
    #[test]
    fn mesh_twin_stretches_its_wires_past_yield() {
        with_big_stack(|| {
            let mut storage = MeshTwinStorage::new();
            let mut world = World::new(storage.buffers(), mesh_twin_params()).expect("world");
            build_mesh_twin(&mut world).expect("build the twin");
            let yielded = |w: &World<'_>| {
                w.bonds()
                    .iter()
                    .filter(
                        |b| matches!(&b.law, BondLaw::MeshWire(m) if m.plastic_elongation > 0.0),
                    )
                    .count()
            };
            let mut first_yield = None;
            let mut contacts = 0;
            for k in 1..=MESH_TWIN_STEPS {
                contacts += world.step().expect("step").active_contacts;
                if first_yield.is_none() && yielded(&world) > 0 {
                    first_yield = Some(k);
                }
            }
            let first = first_yield.expect("some wire yields within the twin's steps");
            assert!(
                (MESH_TWIN_STEPS / 2..MESH_TWIN_STEPS * 9 / 10).contains(&first),
                "first yield at step {first}"
            );
            let p = mesh_twin_rig().mesh;
            let g = crate::model::mesh::MeshGeometry::of(&p).expect("the lattice");
            let twists: u32 = (0..=g.columns).map(|k| g.twists(k)).sum();
            assert_eq!(yielded(&world), world.bonds().len() - twists as usize);
            let max_tension = (0..world.bonds().len())
                .map(|b| world.bond_axial(b))
                .fold(0.0, Real::max);
            assert!(
                max_tension > p.wire_yield_n && max_tension < p.wire_plateau_n,
                "max tension {max_tension} N"
            );
            assert_eq!(contacts, 0);
        });
    }
}
