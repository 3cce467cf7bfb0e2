//! The ring tensile test: a single ring, a chain of three rings or a 2 × 2 group pulled
//! between two loading bars (the bars: [`super`]).

use crate::bond::BeamParams;
use crate::contact::Material;
use crate::error::{Error, Result};
use crate::model::net::{add_net, NetIndex};
use crate::model::{Axes, NetParams, RingParams};
use crate::node::{Motion, Node};
use crate::real::{m, Real, Vec3, PI};
use crate::storage::Capacity;
use crate::world::{BondSpec, World};
use serde::{Deserialize, Serialize};

/// Which rings are pulled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RingGroup {
    /// One ring.
    Single,
    /// Three rings in a vertical chain.
    Chain3,
    /// Two by two rings.
    Square2x2,
}

/// Parameters of a ring tensile test.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RingTensileParams {
    /// The rings.
    pub ring: RingParams,
    /// Which group.
    pub group: RingGroup,
    /// Speed of the top bar, m/s.
    pub pull_speed_mps: Real,
    /// Loading bar radius, m.
    pub bar_radius_m: Real,
    /// Contact material of rings and bars: steel, E (Pa), ν, μ, e.
    pub young_pa: Real,
    /// Friction between ring and bars and between rings.
    pub friction: Real,
    /// Restitution.
    pub restitution: Real,
    /// Global damping, 1/s (quasi-static runs are damped; it acts on absolute velocity,
    /// which stays small).
    pub global_damping_per_s: Real,
}

impl Default for RingTensileParams {
    fn default() -> Self {
        RingTensileParams {
            ring: RingParams {
                saddle_m: 0.0,
                ..RingParams::default()
            },
            group: RingGroup::Single,
            pull_speed_mps: 0.05,
            bar_radius_m: 0.01,
            young_pa: 2.1e11,
            friction: 0.2,
            restitution: 0.6,
            global_damping_per_s: 20.0,
        }
    }
}

/// Where the parts of a tensile test are.
#[derive(Clone, Debug, PartialEq)]
pub struct TensileLayout {
    /// The rings (bead rings; `None` in the link tier, whose rig is [`super::link`]).
    pub net: Option<NetIndex>,
    /// The nodes of the top (moving) bars: two a column (a bar's ends), or a link ring's N
    /// node.
    pub top_bars: heapless::Vec<u32, 4>,
    /// The displacement the rig adds to the bars' travel, m: 0, or in the link tier the
    /// fine rig's slack on its taut group ([`super::link::slack`]).
    pub displacement_offset: Real,
}

/// Rows and columns of a group.
pub fn rows_and_columns(group: RingGroup) -> (u32, u32) {
    match group {
        RingGroup::Single => (1, 1),
        RingGroup::Chain3 => (3, 1),
        RingGroup::Square2x2 => (2, 2),
    }
}

/// Ring loops a tensile test needs (the link tier's four a ring; else 0).
pub fn loop_capacity(p: &RingTensileParams) -> usize {
    let (rows, cols) = rows_and_columns(p.group);
    if p.ring.is_link() {
        crate::model::link_net::LOOPS_PER_RING as usize * (rows * cols) as usize
    } else {
        0
    }
}

/// Capacity that fits a ring tensile test.
pub fn capacity(p: &RingTensileParams) -> Capacity {
    let (rows, cols) = rows_and_columns(p.group);
    let nodes = (rows * cols) as usize * p.ring.node_count() as usize + 8;
    Capacity {
        nodes,
        bonds: nodes,
        walls: 0,
        shapes: nodes,
        pairs: 32 * nodes,
    }
}

/// The contact speed the rig's time step must cover, m/s: the impact speed of a ring node
/// on another ring's wire whose Hertz overlap equals the overlap of two wires pressed
/// together by twice the bundle's break force (the most a link can carry before its rings
/// break).
///
/// A quasi-static pull presses the wires far harder than any impact in the rig: at the
/// default bundle (87.6 kN break force) two 3.97 mm capsules of steel overlap by about 0.8 mm,
/// as a ~125 m/s impact would. A time step sized for slow contact speeds is unstable there
/// (a chain of three blew up at 16 kN with 1 m/s).
pub fn contact_speed_bound(p: &RingTensileParams) -> Real {
    let nu: Real = 0.3;
    let e_star = p.young_pa / (2.0 * (1.0 - nu * nu));
    let r = p.ring.capsule_radius();
    let r_eff = crate::contact::curvature::crossed_cylinders(r, r);
    let force = 2.0 * p.ring.break_force();
    let k_hertz = 4.0 / 3.0 * e_star * m::sqrt(r_eff);
    let overlap = m::pow(force / k_hertz, 2.0 / 3.0);
    // Node mass of the ring, and half of it for two equal nodes.
    let length = PI * p.ring.diameter_m;
    let m_eff = 0.5 * p.ring.linear_density() * length / p.ring.node_count() as Real;
    // ½·m·v² = (2/5)·k·δ^{5/2}
    m::sqrt(0.8 * k_hertz * m::pow(overlap, 2.5) / m_eff)
}

/// Builds a ring tensile test: rings in the xy plane (rows up y), bars along z.
pub fn build(world: &mut World<'_>, p: &RingTensileParams) -> Result<TensileLayout> {
    for (name, value) in [
        ("pull_speed_mps", p.pull_speed_mps),
        ("bar_radius_m", p.bar_radius_m),
    ] {
        if !(value > 0.0) {
            return Err(Error::InvalidParameter {
                name,
                value,
                constraint: "must be > 0",
            });
        }
    }
    let steel = world.add_material(Material::hertz(p.young_pa, 0.3, p.friction, p.restitution))?;
    let (rows, cols) = rows_and_columns(p.group);
    if p.ring.is_link() {
        let group = super::link::build(world, p, rows, cols)?;
        let mut top_bars = heapless::Vec::new();
        for &n in &group.top {
            let _ = top_bars.push(n);
        }
        return Ok(TensileLayout {
            net: None,
            top_bars,
            displacement_offset: super::link::slack(&p.ring, rows),
        });
    }
    // Linked neighbours overlap by 0.1·d, rings one pitch apart across.
    let net_p = NetParams {
        rows,
        columns: cols,
        column_pitch_m: 0.25 * p.ring.diameter_m / 0.3,
        slack: 0.1,
    };
    let mut ring = p.ring;
    if rows * cols > 1 && ring.saddle_m == 0.0 {
        // Linked rings need the saddle to pass each other.
        ring.saddle_m = 0.035 * p.ring.diameter_m / 0.3;
    }
    let net = add_net(world, Vec3::ZERO, &Axes::WORLD, &net_p, &ring, steel, 0)?;
    // The bars start 1 mm clear of the wire (of the coarse ring's node circle in that tier).
    let r = ring.node_circle_radius();
    let gap = ring.capsule_radius() + p.bar_radius_m + 0.001;
    // One bar per column, along z (across the rings' plane), 0.1 m long.
    let bar = |world: &mut World<'_>, x: Real, y: Real, motion: Motion| -> Result<[u32; 2]> {
        let mut ends = [0u32; 2];
        for (k, z) in [-0.05, 0.05].iter().enumerate() {
            ends[k] = world.add_node(
                Node::new(Vec3::new(x, y, *z), p.bar_radius_m, 1.0, 1.0)
                    .with_motion(motion)
                    .with_material(steel),
            )?;
        }
        let stiff = BeamParams::elastic(2.1e11, 0.3, p.bar_radius_m);
        world.add_bond(
            ends[0],
            ends[1],
            BondSpec::Beam(stiff),
            p.bar_radius_m,
            steel,
        )?;
        Ok(ends)
    };
    let top_y = (rows - 1) as Real * net.row_pitch + r - gap;
    let pull = Motion::Prescribed {
        velocity: [0.0, p.pull_speed_mps, 0.0],
        angular_velocity: [0.0; 3],
    };
    let mut top_bars = heapless::Vec::new();
    for c in 0..cols {
        let x = c as Real * net_p.column_pitch_m;
        for end in bar(world, x, top_y, pull)? {
            // Two columns at most: four ends.
            let _ = top_bars.push(end);
        }
        bar(world, x, -r + gap, Motion::Fixed)?;
    }
    Ok(TensileLayout {
        net: Some(net),
        top_bars,
        displacement_offset: 0.0,
    })
}
