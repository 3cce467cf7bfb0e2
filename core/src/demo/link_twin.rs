//! The link twin: a 2 × 2 net of link rings ([`crate::ring_loop`]) struck by a steel ball, the
//! coarse link-node ring of the `link_ring` study on every target.
//!
//! Each ring is four nodes on the half-pitch lattice round its centre (E, N, W, S), shared
//! where two rings hook; its wire is one ring loop through them (tensile, breaking at the
//! ring's break load), its bending a plastic two-node loop on each diameter, and a capsule of
//! the wire's radius on each loop segment, all the net's capsules in one contact group (only
//! the ball touches them). The eight edge nodes are held; the four link nodes are free. The
//! laws have the shape of the study's calibrated ones (a soft plastic bending stroke, then a
//! stiff tensile line to 2·F_b) but are set here in round figures: the twin is for the
//! firmware's bits (its digest equals the host's f32 digest), not a calibration.

use crate::bond::MeshWireParams;
use crate::contact::Material;
use crate::error::Result;
use crate::model::RingParams;
use crate::node::{Motion, Node};
use crate::real::{Real, Vec3};
use crate::ring_loop::{LoopBuffers, LoopLaw, RingLoop};
use crate::storage::StaticStorage;
use crate::world::{Params, World};
use crate::BondSpec;

/// Storage of the link twin: 12 net nodes and the ball (node capacity a multiple of 4), 16
/// capsules, their shapes and the ball's, candidate pairs.
pub type LinkTwinStorage = StaticStorage<16, 16, 0, 32, 128>;

/// Ring loops of the link twin: four wires and eight diameters.
pub const LINK_TWIN_LOOPS: usize = 12;

/// The link twin's loop memory.
pub struct LinkTwinLoops {
    loops: [RingLoop; LINK_TWIN_LOOPS],
    incidence: [u32; crate::ring_loop::incidence_for(LINK_TWIN_LOOPS)],
}

impl LinkTwinLoops {
    /// Empty loop memory.
    pub const fn new() -> Self {
        LinkTwinLoops {
            loops: [RingLoop::EMPTY; LINK_TWIN_LOOPS],
            incidence: [0; crate::ring_loop::incidence_for(LINK_TWIN_LOOPS)],
        }
    }

    /// Borrows the buffers for [`World::attach_ring_loops`].
    pub fn buffers(&mut self) -> LoopBuffers<'_> {
        LoopBuffers {
            loops: &mut self.loops,
            incidence: &mut self.incidence,
        }
    }
}

impl Default for LinkTwinLoops {
    fn default() -> Self {
        Self::new()
    }
}

/// Ring pitch of the link twin, m (the peer net's).
pub const LINK_TWIN_PITCH_M: Real = 0.25;
/// Radius of the link twin's ball, m: it covers the four rings (a smaller one, 0.15 m, goes
/// through the middle opening, which the floppy link rings let widen).
pub const LINK_TWIN_BALL_RADIUS_M: Real = 0.25;
/// Speed of the link twin's ball at the start (1 mm above the wire), m/s.
pub const LINK_TWIN_BALL_SPEED_MPS: Real = 5.0;
/// Steps of the link twin: 0.12 s at [`LINK_TWIN_DT`], the ball's strike, its stop (about
/// 0.04 s) and its rebound.
pub const LINK_TWIN_STEPS: u32 = 8_000;
/// Time step of the link twin, s (under its `critical_dt`, checked by a unit test).
pub const LINK_TWIN_DT: Real = 1.5e-5;

/// Run parameters of the link twin (gravity along −z).
pub fn link_twin_params() -> Params {
    Params::new(LINK_TWIN_DT)
}

/// The tensile law of a link ring's wire, on its perimeter past straight: the tensile line
/// of a ring pulled straight (7 MN/m of ring force, 1.75 MN/m of tension on the perimeter)
/// bending over to the ring's break load, `2·F_b` (`F_b` a strand's), where it breaks.
fn wire_law(ring: &RingParams) -> Result<LoopLaw> {
    let t_break = ring.break_force();
    LoopLaw::new(
        &[
            (0.02, 0.4 * t_break),
            (0.05, 0.85 * t_break),
            (0.08, t_break),
        ],
        true,
    )
}

/// The bending law of a diameter as a two-node loop (two strands: perimeter `2d`, node force
/// `2T`), on twice the stretch past its built length: stiffening over a 0.18 m stroke to
/// 1.5 kN, then steeply to 15 kN (the ring nearly straight); plastic, unloading 20 times
/// steeper.
fn bending_law() -> Result<LoopLaw> {
    LoopLaw::new(
        &[(0.1, 50.0), (0.2, 200.0), (0.36, 750.0), (0.4, 7500.0)],
        false,
    )?
    .plastic(20.0)
}

/// Builds the link twin into `world` (empty, its loop memory attached: [`LinkTwinLoops`]).
pub fn build_link_twin(world: &mut World<'_>) -> Result<()> {
    let ring = RingParams::default();
    // Frictionless: the wire slides through its link nodes, and friction on the capsules
    // along the loop segments created energy (2.6 % of the ball's at this step, 4.6 % at
    // half of it: docs/hil.md).
    let steel = world.add_material(Material::hertz(2.1e11, 0.3, 0.0, 0.5))?;
    let h = 0.5 * LINK_TWIN_PITCH_M;
    let c = ring.capsule_radius();
    // The lattice nodes of the 2 × 2 rings, centred at (0, 0), (2, 0), (0, 2), (2, 2) in
    // half pitches: E, N, W, S of each; link nodes (shared) are free, edge nodes held.
    let lattice: [(i32, i32); 12] = [
        (1, 0),
        (0, 1),
        (2, 1),
        (1, 2),
        (-1, 0),
        (0, -1),
        (3, 0),
        (2, -1),
        (-1, 2),
        (0, 3),
        (3, 2),
        (2, 3),
    ];
    let node_mass = 0.25 * ring.linear_density() * crate::real::PI * ring.diameter_m;
    for (k, &(x, y)) in lattice.iter().enumerate() {
        let link = k < 4;
        let pos = Vec3::new(x as Real * h, y as Real * h, 0.0);
        let mass = if link { 2.0 * node_mass } else { node_mass };
        let motion = if link { Motion::Free } else { Motion::Fixed };
        let node = Node::new(pos, c, mass, 0.01 * mass).with_material(steel);
        world.add_node(node.with_motion(motion))?;
    }
    let at = |x: i32, y: i32| {
        lattice
            .iter()
            .position(|&p| p == (x, y))
            .map_or(0, |i| i as u32)
    };
    let (wire, bending) = (wire_law(&ring)?, bending_law()?);
    for (cx, cy) in [(0, 0), (2, 0), (0, 2), (2, 2)] {
        let round = [
            at(cx + 1, cy),
            at(cx, cy + 1),
            at(cx - 1, cy),
            at(cx, cy - 1),
        ];
        // Straight, the ring is its half perimeter long from one link point to the other:
        // the loop's rest perimeter is twice that less a wrap of 2 cm at each link point.
        world.add_ring_loop(&round, crate::real::PI * ring.diameter_m - 0.08, wire)?;
        for (a, b) in [(round[0], round[2]), (round[1], round[3])] {
            world.add_ring_loop(&[a, b], 4.0 * h, bending)?;
        }
        for k in 0..4 {
            let capsule = BondSpec::MeshWire(MeshWireParams::contact_only());
            let i = world.add_bond(round[k], round[(k + 1) % 4], capsule, c, steel)?;
            world.bonds_mut()[i as usize].group = 1;
        }
    }
    let mut ball = Node::sphere(
        Vec3::new(h, h, LINK_TWIN_BALL_RADIUS_M + 0.001),
        LINK_TWIN_BALL_RADIUS_M,
        2650.0,
    )
    .with_material(steel);
    ball.vel = Vec3::new(0.0, 0.0, -LINK_TWIN_BALL_SPEED_MPS);
    world.add_node(ball)?;
    Ok(())
}

/// Runs the link twin for `steps` steps and returns its digest.
pub fn link_twin_digest(steps: u32) -> Result<u64> {
    let mut storage = LinkTwinStorage::new();
    let mut loops = LinkTwinLoops::new();
    let mut world = World::new(storage.buffers(), link_twin_params())?;
    world.attach_ring_loops(loops.buffers())?;
    build_link_twin(&mut world)?;
    world.run(steps)?;
    Ok(world.digest())
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;

    /// The twin's step is under its stability estimate, and through its steps the net
    /// catches the ball (it stops within 0.4 m and rises), its wire loops pull, its
    /// diameters yield, and its contacts create under a percent of the ball's energy.
    #[test]
    fn the_link_twin_catches_its_ball_with_loops_that_pull_and_bend() {
        let mut storage = LinkTwinStorage::new();
        let mut loops = LinkTwinLoops::new();
        let mut world = World::new(storage.buffers(), link_twin_params()).unwrap();
        world.attach_ring_loops(loops.buffers()).unwrap();
        build_link_twin(&mut world).unwrap();
        assert!(
            LINK_TWIN_DT < world.critical_dt(),
            "dt over {}",
            world.critical_dt()
        );
        let mut p = *world.params();
        p.dt = LINK_TWIN_DT;
        world.set_params(p);
        let ball = world.node_count() - 1;
        let kinetic = 0.5 * world.node(ball).mass * LINK_TWIN_BALL_SPEED_MPS.powi(2);
        let start = world.node(ball).pos.z;
        let (mut lowest, mut most_tension, mut risen): (Real, Real, bool) = (start, 0.0, false);
        for _ in 0..LINK_TWIN_STEPS {
            world.step().unwrap();
            let n = world.node(ball);
            lowest = lowest.min(n.pos.z);
            risen |= n.vel.z > 0.0;
            for lp in world.ring_loops().iter().filter(|l| l.nodes().len() == 4) {
                most_tension = most_tension.max(lp.tension());
            }
        }
        let e = world.energy();
        std::println!(
            "travel {} m, most tension {most_tension} N, created {} J of {kinetic} J",
            start - lowest,
            e.created_contact
        );
        assert!(
            risen && start - lowest < 0.4,
            "ball travel {} m, risen {risen}",
            start - lowest
        );
        assert!(
            most_tension > 1e3,
            "the wires never pulled: {most_tension} N"
        );
        assert!(e.dissipated_plastic > 0.0, "no diameter yielded");
        assert!(
            e.created_contact < 0.01 * kinetic,
            "created {} J",
            e.created_contact
        );
    }
}
