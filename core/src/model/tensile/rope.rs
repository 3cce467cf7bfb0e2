//! The rope tensile test: a straight rope, one end fixed, the other pulled.

use crate::contact::Material;
use crate::error::{Error, Result};
use crate::model::rope::{add_rope, RopeIndex};
use crate::model::RopeParams;
use crate::node::Motion;
use crate::real::{m, Real, Vec3};
use crate::storage::Capacity;
use crate::world::World;
use serde::{Deserialize, Serialize};

/// Parameters of the rope tensile test.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RopeTensileParams {
    /// The rope.
    pub rope: RopeParams,
    /// Specimen length, m.
    pub length_m: Real,
    /// Speed of the pulled end, m/s.
    pub pull_speed_mps: Real,
    /// Global damping, 1/s.
    pub global_damping_per_s: Real,
}

impl Default for RopeTensileParams {
    fn default() -> Self {
        RopeTensileParams {
            rope: RopeParams::default(),
            length_m: 1.0,
            pull_speed_mps: 0.01,
            global_damping_per_s: 50.0,
        }
    }
}

/// Capacity that fits a rope tensile test: a node per segment (at most 10⁶ segments of at
/// least 1 mm) and the two ends.
pub fn capacity(p: &RopeTensileParams) -> Capacity {
    let nodes = m::ceil_pos(p.length_m / p.rope.segment_m.max(1e-3)).clamp(0.0, 1e6) as usize + 2;
    Capacity {
        nodes,
        bonds: nodes,
        walls: 0,
        shapes: nodes,
        pairs: 8 * nodes,
    }
}

/// Builds a straight rope along x from the origin, first node fixed, last node pulled at
/// `pull_speed_mps` along +x.
pub fn build(world: &mut World<'_>, p: &RopeTensileParams) -> Result<RopeIndex> {
    for (name, value) in [
        ("length_m", p.length_m),
        ("pull_speed_mps", p.pull_speed_mps),
    ] {
        if !(value > 0.0) {
            return Err(Error::InvalidParameter {
                name,
                value,
                constraint: "must be > 0",
            });
        }
    }
    let steel = world.add_material(Material::hertz(2.1e11, 0.3, 0.2, 0.6))?;
    let rope = add_rope(
        world,
        &[Vec3::ZERO, Vec3::new(p.length_m, 0.0, 0.0)],
        false,
        &p.rope,
        steel,
        0,
    )?;
    world.edit_node(rope.first_node as usize, |n| n.motion = Motion::Fixed)?;
    world.edit_node((rope.first_node + rope.nodes - 1) as usize, |n| {
        n.motion = Motion::Prescribed {
            velocity: [p.pull_speed_mps, 0.0, 0.0],
            angular_velocity: [0.0; 3],
        }
    })?;
    Ok(rope)
}
