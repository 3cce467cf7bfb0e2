//! Building the flume into a world: its materials, walls, gate and barrier, the grains, the
//! net, and the gate's schedule.

use super::{tags, BarrierKind, GrainClass, SmallFlumeParams};
use crate::contact::{Material, NormalLaw, PairOverride};
use crate::error::Result;
use crate::membrane::TriangleSpec;
use crate::model::membrane::{add_panel, Edges, PanelCapacity, PanelIndex, PanelParams};
use crate::model::{radians, Axes};
use crate::node::{Motion, Node};
use crate::real::{m, Real, Vec3};
use crate::storage::Capacity;
use crate::wall::Wall;
use crate::world::World;

/// Where things are in a built flume.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlumeLayout {
    /// The gate wall.
    pub gate: u32,
    /// The barrier's walls (`first..first + count`): what the load cell carries.
    pub barrier_walls: (u32, u32),
    /// x of the barrier's upstream face at the base, m.
    pub barrier_x_m: Real,
    /// The grains' material.
    pub grain_material: u8,
    /// The net's material.
    pub net_material: u8,
    /// The grain–grain contact stiffness, N/m.
    pub stiffness_n_per_m: Real,
}

/// Storage for the flume with `grains` grains (and its net, if it has one); the net's
/// triangles go to the membrane storage ([`net_panel`]`.capacity().triangles`).
pub fn capacity(p: &SmallFlumeParams, grains: usize) -> Capacity {
    let net = match p.barrier.kind {
        BarrierKind::Net => net_panel(p, 0).capacity(),
        _ => PanelCapacity {
            nodes: 0,
            triangles: 0,
            shapes: 0,
        },
    };
    Capacity {
        nodes: grains + net.nodes,
        bonds: 0,
        walls: 9,
        shapes: grains + net.shapes,
        pairs: 24 * grains + 4 * net.shapes + 64,
    }
}

/// The net's panel: the flume's width by the barrier's height, cells of about
/// `net.element_m`, clamped at the lateral edges and the bottom; `material` its contact
/// material.
pub fn net_panel(p: &SmallFlumeParams, material: u8) -> PanelParams {
    let n = &p.barrier.net;
    let (w, h) = (p.flume.width_m, p.barrier.height_m);
    let cells = |len: Real| ((len / n.element_m + 0.5) as u32).max(2);
    PanelParams {
        width: w,
        height: h,
        nodes_x: cells(w) + 1,
        nodes_y: cells(h) + 1,
        spec: TriangleSpec {
            young: n.modulus_pa,
            poisson: n.poisson,
            thickness: n.thickness_m,
            areal_density: n.areal_density_kg_m2,
            damping_ratio: n.damping_ratio,
            material,
        },
        clamp: Edges::SIDES_AND_BOTTOM,
    }
}

/// Adds the net (kind `net`) across the flume's end: in the plane x = `flume.length_m`, its
/// panel x along the flume's width, y up the base normal, so that its deflection (panel z)
/// is positive downstream. Call after the grains; the world needs membrane memory for the
/// panel's triangles ([`World::attach_membranes`]).
pub fn add_net(
    world: &mut World<'_>,
    p: &SmallFlumeParams,
    layout: &FlumeLayout,
) -> Result<PanelIndex> {
    let axes = Axes {
        x: Vec3::Y,
        y: Vec3::Z,
        z: Vec3::X,
    };
    let origin = Vec3::new(p.flume.length_m, 0.0, 0.0);
    add_panel(
        world,
        origin,
        &axes,
        &net_panel(p, layout.net_material),
        tags::NET,
    )
}

/// Adds the flume's materials and walls (base, side walls, back wall, gate, barrier) to an
/// empty world. The grains come after ([`add_grain`]).
pub fn build(world: &mut World<'_>, p: &SmallFlumeParams) -> Result<FlumeLayout> {
    p.check()?;
    let c = &p.contact;
    let k = p.stiffness_n_per_m();
    // Every material carries 2k: two in series give k (grain–grain and grain–wall alike).
    let mat = |friction, restitution| Material {
        law: NormalLaw::SpringDashpot {
            normal_stiffness: 2.0 * k,
            tangential_ratio: c.tangential_ratio,
        },
        young: 1.0e9,
        poisson: 0.3,
        friction,
        restitution,
        rolling: c.rolling,
    };
    let grain = world.add_material(mat(c.friction_grain, c.restitution_grain))?;
    let flume = world.add_material(mat(c.friction_wall, c.restitution_base))?;
    let rigid = world.add_material(mat(c.friction_wall, c.restitution_rigid))?;
    let bank = world.add_material(mat(c.friction_wall, c.restitution_embankment))?;
    let e_net = p.barrier.net.restitution;
    let net = world.add_material(mat(c.friction_wall, e_net))?;
    for (other, friction, restitution) in [
        (grain, c.friction_grain, c.restitution_grain),
        (flume, c.friction_wall, c.restitution_base),
        (rigid, c.friction_wall, c.restitution_rigid),
        (bank, c.friction_wall, c.restitution_embankment),
        (net, c.friction_wall, e_net),
    ] {
        world.set_pair(PairOverride {
            a: grain,
            b: other,
            friction,
            restitution,
            rolling: c.rolling,
        })?;
    }
    let (l, w) = (p.flume.length_m, p.flume.width_m);
    for (point, normal) in [
        (Vec3::ZERO, Vec3::Z),
        (Vec3::ZERO, Vec3::Y),
        (Vec3::new(0.0, w, 0.0), -Vec3::Y),
        (Vec3::ZERO, Vec3::X),
    ] {
        world.add_wall(Wall::plane(point, normal).with_material(flume))?;
    }
    let r = &p.reservoir;
    let gate = world.add_wall(
        Wall::rect(
            Vec3::new(r.length_m, 0.5 * w, 0.5 * r.gate_height_m),
            -Vec3::X,
            Vec3::Y,
            0.5 * w + 0.01,
            0.5 * r.gate_height_m,
        )
        .with_material(flume),
    )?;
    let b = &p.barrier;
    let half_w = 0.5 * w + 0.01;
    let first = world.walls().len() as u32;
    let barrier_x_m = match b.kind {
        BarrierKind::Rigid => {
            world.add_wall(
                Wall::rect(
                    Vec3::new(l, 0.5 * w, 0.5 * b.height_m),
                    -Vec3::X,
                    Vec3::Y,
                    half_w,
                    0.5 * b.height_m,
                )
                .with_material(rigid),
            )?;
            l
        }
        BarrierKind::Embankment => {
            let a = radians(b.face_deg);
            let run = b.height_m * m::cos(a) / m::sin(a);
            let toe = l - b.crown_m - 2.0 * run;
            let slant = 0.5 * b.height_m / m::sin(a);
            let h = b.height_m;
            // Upstream face, crown, downstream face.
            for (centre, normal) in [
                (
                    Vec3::new(toe + 0.5 * run, 0.5 * w, 0.5 * h),
                    Vec3::new(-m::sin(a), 0.0, m::cos(a)),
                ),
                (Vec3::new(toe + run + 0.5 * b.crown_m, 0.5 * w, h), Vec3::Z),
                (
                    Vec3::new(l - 0.5 * run, 0.5 * w, 0.5 * h),
                    Vec3::new(m::sin(a), 0.0, m::cos(a)),
                ),
            ] {
                let half_v = if normal == Vec3::Z {
                    0.5 * b.crown_m
                } else {
                    slant
                };
                world.add_wall(
                    Wall::rect(centre, normal, Vec3::Y, half_w, half_v).with_material(bank),
                )?;
            }
            toe
        }
        // The net itself is added after the grains ([`add_net`]).
        BarrierKind::Net => l,
    };
    let count = world.walls().len() as u32 - first;
    Ok(FlumeLayout {
        gate,
        barrier_walls: (first, count),
        barrier_x_m,
        grain_material: grain,
        net_material: net,
        stiffness_n_per_m: k,
    })
}

/// Adds a grain of diameter `d` at `pos`, at rest.
pub fn add_grain(
    world: &mut World<'_>,
    p: &SmallFlumeParams,
    layout: &FlumeLayout,
    pos: Vec3,
    d: Real,
    class: GrainClass,
) -> Result<u32> {
    let tag = tags::GRAIN
        | match class {
            GrainClass::Sand => 0,
            GrainClass::Gravel => tags::GRAVEL,
        };
    world.add_node(
        Node::sphere(pos, 0.5 * d, p.release.density_kg_m3)
            .with_material(layout.grain_material)
            .with_motion(Motion::Free)
            .with_tag(tag),
    )
}

/// The gate's velocity at time `t` after the start of the opening: it lifts along z at
/// `opening_m / gate_open_s` until it has risen by its own height, then stops.
pub fn gate_velocity(p: &SmallFlumeParams, t: Real) -> Vec3 {
    let r = &p.reservoir;
    let speed = r.opening_m / r.gate_open_s;
    if t >= 0.0 && t * speed < r.gate_height_m {
        Vec3::Z * speed
    } else {
        Vec3::ZERO
    }
}
