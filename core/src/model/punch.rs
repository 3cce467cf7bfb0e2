//! The wire-mesh panel punch test of SPEC §6 (issue 20): a DT mesh panel with its selvedge,
//! hung between two fence posts (or with its edges fixed, case F), pushed out of its plane
//! at its centre by a rigid platter.
//!
//! Layout: the panel stands in the plane x = 0, the pattern (the twists) along y, centred on
//! the origin; the platter moves along +x. SPEC §6 gives no drawing; it says the posts are
//! 3 m tall (the panel's height), fixed at their bases, and that the selvedge is tied to the
//! base and head of the posts. So the panel hangs as a fence between two vertical posts
//! standing at its edges y = ±L/2: its two bottom corners are tied to the posts' (fixed)
//! bases, its two top corners are the posts' heads, and its selvedges run free between the
//! corners. Pushed at its centre, the mesh pulls its corners along its diagonals (θ = 45°,
//! the paper's analytical model): the bases hold, the heads bend the posts as cantilevers
//! (3EI/L³ in the paper's series spring). This reading is an assumption, stated in
//! docs/wire-mesh.md.
//!
//! The platter is a prescribed rigid body: a sphere node of diameter D (the semi-spheroid of
//! SPEC with equal semi-axes; the mesh touches only its leading half, so the sphere and the
//! hemisphere are the same body here) that moves along +x at the push speed, in frictional
//! Hertz contact with the wire capsules. Its reaction is the contact force on its node.

use super::mesh::{add_mesh, MeshIndex, MeshParams};
use super::post::{add_post_to, PostCase, PostIndex, PostModel, PostParams};
use super::Axes;
use crate::contact::Material;
use crate::error::{Error, Result};
use crate::node::{flags, Motion, Node};
use crate::real::{Real, Vec3};
use crate::storage::Capacity;
use crate::world::World;
use serde::{Deserialize, Serialize};

/// Parameters of a punch test.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PunchParams {
    /// The panel.
    pub mesh: MeshParams,
    /// The post case (R1–R3, A1–A4, or F: fixed edges).
    pub post_case: PostCase,
    /// How the posts are modelled: `"beams"` (beam chains with hardening hinges) or
    /// `"springs"` (one elastic element each: a head spring 3EI/L³).
    pub posts: PostModel,
    /// Post length, m.
    pub post_length_m: Real,
    /// Beam elements per post.
    pub post_elements: u32,
    /// Platter diameter over the panel's nominal length, D/L.
    pub platter_ratio: Real,
    /// Friction between the platter and the wires.
    pub platter_friction: Real,
    /// Stiffness of a linear contact spring between the platter and a wire (and between two
    /// wires), N/m; 0: Hertz contact of steel. A linear spring, as the paper's PFC3D model
    /// has, keeps the contact's stiffness at the platter's static loads, where Hertz at the
    /// stability estimate's impact speed is far stiffer than the wires (and so sets the step).
    pub contact_stiffness_n_per_m: Real,
    /// Platter travel, m.
    pub push_m: Real,
    /// Platter speed, m/s.
    pub push_speed_mps: Real,
    /// The platter's speed ramps up (smoothly) over this much travel from rest, m (to the
    /// push speed, or to `min_push_speed_mps` for a paced push).
    pub ramp_m: Real,
    /// A paced push: after the ramp the platter's speed is steered so that the model's
    /// kinetic energy stays near this share of the external work, between
    /// `min_push_speed_mps` and `push_speed_mps` (0: no pacing, the push speed throughout).
    pub pace_kinetic_ratio: Real,
    /// The slowest speed of a paced push, and its speed after the ramp when it has no
    /// approach, m/s.
    pub min_push_speed_mps: Real,
    /// A paced push's approach speed, m/s: the ramp leads to it and the platter holds it
    /// until it has travelled `approach_m`, where the pacer takes over (0: no approach).
    /// While the panel is slack and the work near zero the pacer would hold the slowest
    /// speed; the approach picks the slack panel up faster.
    pub approach_speed_mps: Real,
    /// Travel of the approach, m.
    pub approach_m: Real,
    /// Global damping, 1/s.
    pub global_damping_per_s: Real,
    /// Cundall's local damping coefficient α, 0 ≤ α < 1 ([`crate::world::Params::local_damping`]):
    /// damps the panel's vibration without braking its steady motion with the platter.
    pub local_damping: Real,
}

impl Default for PunchParams {
    fn default() -> Self {
        PunchParams {
            mesh: MeshParams::default(),
            post_case: PostCase::A1,
            posts: PostModel::Beams,
            post_length_m: 3.0,
            post_elements: 10,
            platter_ratio: 1.0 / 6.0,
            platter_friction: 0.3,
            contact_stiffness_n_per_m: 0.0,
            push_m: 0.5,
            push_speed_mps: 0.25,
            ramp_m: 0.02,
            pace_kinetic_ratio: 0.0,
            min_push_speed_mps: 0.002,
            approach_speed_mps: 0.0,
            approach_m: 0.0,
            global_damping_per_s: 0.0,
            local_damping: 0.0,
        }
    }
}

impl PunchParams {
    /// Platter diameter, m.
    pub fn platter_diameter(&self) -> Real {
        self.platter_ratio * self.mesh.length_m
    }
    /// Whether the push is paced.
    pub fn paced(&self) -> bool {
        self.pace_kinetic_ratio > 0.0
    }
    /// Whether a paced push starts with an approach at a held speed.
    pub fn approaches(&self) -> bool {
        self.paced() && self.approach_speed_mps > 0.0 && self.approach_m > 0.0
    }
    /// The speed the ramp leads to, m/s: the push speed, or a paced push's approach speed,
    /// or its slowest speed.
    pub fn ramp_speed(&self) -> Real {
        if self.approaches() {
            self.approach_speed_mps
        } else if self.paced() {
            self.min_push_speed_mps
        } else {
            self.push_speed_mps
        }
    }
}

/// Where the parts of a punch test are.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PunchLayout {
    /// The panel.
    pub mesh: MeshIndex,
    /// The platter node.
    pub platter: u32,
    /// The posts (none for case F): at the top corners (u, v) = (0, L) and (L, L).
    pub posts: [Option<PostIndex>; 2],
}

/// Capacity that fits a punch test.
pub fn capacity(p: &PunchParams) -> Result<Capacity> {
    let g = super::mesh::MeshGeometry::of(&p.mesh)?;
    let mesh_nodes = g.nodes() as usize;
    let post_nodes = 2 * (p.post_elements as usize + 1);
    let nodes = mesh_nodes + post_nodes + 1;
    // Twists, two single wires a twist end at most, the selvedge, the posts.
    let bonds = 3 * mesh_nodes + 2 * (g.rows as usize + g.columns as usize + 4) + post_nodes;
    Ok(Capacity {
        nodes,
        bonds,
        walls: 0,
        shapes: bonds + 1,
        pairs: 32 * bonds,
    })
}

/// Builds the punch test.
pub fn build(world: &mut World<'_>, p: &PunchParams) -> Result<PunchLayout> {
    let bad = |name, value, constraint| {
        Err(Error::InvalidParameter {
            name,
            value,
            constraint,
        })
    };
    if !(p.platter_ratio > 0.0) || p.platter_ratio > 1.0 {
        return bad(
            "platter_ratio",
            p.platter_ratio,
            "must be > 0 and at most 1 (platter diameter / panel side)",
        );
    }
    if !(p.push_m > 0.0) {
        return bad("push_m", p.push_m, "must be > 0");
    }
    if !(p.pace_kinetic_ratio >= 0.0) || !(p.pace_kinetic_ratio < 1.0) {
        return bad(
            "pace_kinetic_ratio",
            p.pace_kinetic_ratio,
            "must be 0 ≤ ratio < 1",
        );
    }
    if p.paced() && !(p.min_push_speed_mps > 0.0 && p.min_push_speed_mps <= p.push_speed_mps) {
        return bad(
            "min_push_speed_mps",
            p.min_push_speed_mps,
            "must be > 0 and at most push_speed_mps",
        );
    }
    if !(p.approach_speed_mps >= 0.0 && p.approach_speed_mps <= p.push_speed_mps) {
        return bad(
            "approach_speed_mps",
            p.approach_speed_mps,
            "must be ≥ 0 (0: no approach) and at most push_speed_mps",
        );
    }
    if !(p.approach_m >= 0.0) || (p.approaches() && p.approach_m >= p.push_m) {
        return bad(
            "approach_m",
            p.approach_m,
            "must be ≥ 0, and less than push_m for a paced push",
        );
    }
    if !(p.contact_stiffness_n_per_m >= 0.0) {
        return bad(
            "contact_stiffness_n_per_m",
            p.contact_stiffness_n_per_m,
            "must be ≥ 0 (0: Hertz contact)",
        );
    }
    if !(p.local_damping >= 0.0 && p.local_damping < 1.0) {
        return bad("local_damping", p.local_damping, "must be 0 ≤ α < 1");
    }
    if !(p.push_speed_mps > 0.0) {
        return bad("push_speed_mps", p.push_speed_mps, "must be > 0");
    }
    if !(p.ramp_m >= 0.0) {
        return bad("ramp_m", p.ramp_m, "must be ≥ 0");
    }
    if !(p.post_length_m > 0.0) {
        return bad("post_length_m", p.post_length_m, "must be > 0");
    }
    if p.post_elements == 0 {
        return bad("post_elements", 0.0, "must be at least 1");
    }
    let steel = world.add_material(
        Material::hertz(2.1e11, 0.3, p.platter_friction, 0.5)
            .with_linear_pair_stiffness(p.contact_stiffness_n_per_m),
    )?;
    let g = super::mesh::MeshGeometry::of(&p.mesh)?;
    let axes = Axes {
        x: Vec3::Y,
        y: Vec3::Z,
        z: Vec3::X,
    };
    let origin = Vec3::new(0.0, -0.5 * g.length(), -0.5 * g.width());
    let mesh = add_mesh(world, origin, &axes, &p.mesh, steel)?;
    let mut posts = [None; 2];
    match p.post_case.section() {
        None => {
            for edge in 0..4 {
                let mut err = Ok(());
                mesh.geometry.edge(edge, |n| {
                    if err.is_ok() {
                        err = world.edit_node((mesh.first_node + n) as usize, |node| {
                            node.motion = Motion::Fixed
                        });
                    }
                });
                err?;
            }
        }
        Some(section) => {
            let post = PostParams {
                section,
                length: p.post_length_m,
                elements: p.post_elements,
                model: p.posts,
                mass_scale: p.mesh.mass_scale,
                damping_ratio: p.mesh.damping_ratio,
            };
            // v runs up the posts (axes.y = z): the corners v = 0 are tied to the bases, the
            // corners v = L_v are the heads.
            for (slot, far_end) in posts.iter_mut().zip([false, true]) {
                let base = mesh.corner(far_end, false);
                world.edit_node(base as usize, |node| node.motion = Motion::Fixed)?;
                let head = mesh.corner(far_end, true);
                *slot = Some(add_post_to(world, head, Vec3::Z, &post, steel)?);
            }
        }
    }
    let r = 0.5 * p.platter_diameter();
    let gap = 0.5 * p.mesh.wire_diameter_m + 1e-4;
    let platter = Node {
        flags: flags::SPHERE,
        ..Node::sphere(Vec3::new(-r - gap, 0.0, 0.0), r, 7850.0)
    }
    .with_material(steel)
    .with_motion(Motion::Prescribed {
        velocity: [0.0; 3],
        angular_velocity: [0.0; 3],
    });
    let platter = world.add_node(platter)?;
    Ok(PunchLayout {
        mesh,
        platter,
        posts,
    })
}

/// The time the platter's speed ramp takes, s: a cosine ramp from rest whose travel is
/// `ramp_m` (its mean speed is half the speed it leads to, [`PunchParams::ramp_speed`]).
pub fn ramp_time(p: &PunchParams) -> Real {
    2.0 * p.ramp_m / p.ramp_speed()
}

/// The platter's speed at time `t` in the ramp: the cosine ramp from rest over
/// [`ramp_time`], then [`PunchParams::ramp_speed`].
pub fn platter_speed(p: &PunchParams, t: Real) -> Real {
    let tr = ramp_time(p);
    let v = p.ramp_speed();
    if t >= tr || tr <= 0.0 {
        v
    } else {
        v * 0.5 * (1.0 - crate::real::m::cos(crate::real::PI * t / tr))
    }
}

/// The time the push takes (ramp included) at the push speed, s: a paced push, slower,
/// takes longer.
pub fn push_time(p: &PunchParams) -> Real {
    (p.push_m + p.ramp_m) / p.push_speed_mps
}

#[cfg(all(test, feature = "alloc"))]
mod tests {
    use super::*;
    use crate::contact::{NormalKind, PairLaw};
    use crate::storage::VecStorage;
    use crate::world::Params;

    /// The platter–wire pair is a linear spring of the set stiffness (Hertz when it is 0).
    #[test]
    fn the_contact_stiffness_sets_a_linear_platter_wire_law() {
        for (k, want) in [(5.0e6, Some(5.0e6)), (0.0, None)] {
            let p = PunchParams {
                contact_stiffness_n_per_m: k,
                ..PunchParams::default()
            };
            let mut storage = VecStorage::new(capacity(&p).unwrap());
            let mut w = World::new(storage.buffers(), Params::new(1e-5)).unwrap();
            let layout = build(&mut w, &p).unwrap();
            let m = w.materials();
            let platter = w.node(layout.platter as usize).material as usize;
            let wire = w.node(layout.mesh.first_node as usize).material as usize;
            let law = PairLaw::combine(&m[platter], &m[wire], None);
            match want {
                Some(k) => {
                    assert_eq!(law.kind, NormalKind::Linear);
                    assert!((law.stiffness - k).abs() <= 1e-9 * k, "{}", law.stiffness);
                }
                None => assert_eq!(law.kind, NormalKind::Hertz),
            }
        }
    }
}
