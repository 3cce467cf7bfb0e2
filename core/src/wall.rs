//! Walls: infinite planes (flume base, side walls) and bounded rectangles (plates, posts faces).
//!
//! Walls are rigid and may translate at a prescribed velocity (a plate in a quasi-static test).
//! Nodes touch them as spheres. Each wall sums the contact force it receives in a step, which
//! is what a load cell under it would read.

use crate::real::{Real, Vec3};

/// The geometry of a wall.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum WallShape {
    /// Half-space `{x : (x − point)·normal < 0}` is solid; contact on the `normal` side.
    Plane,
    /// A thin rectangle centred at `point` with unit `normal`, in-plane unit axis `axis_u`
    /// (the other axis is `normal × axis_u`) and half extents; touched from both sides and at
    /// its edges.
    Rect {
        /// In-plane unit axis.
        axis_u: [Real; 3],
        /// Half extent along `axis_u`, m.
        half_u: Real,
        /// Half extent along `normal × axis_u`, m.
        half_v: Real,
    },
}

/// A rigid wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wall {
    /// A point of the wall (centre for a rectangle), m.
    pub point: Vec3,
    /// Unit normal.
    pub normal: Vec3,
    /// Geometry.
    pub shape: WallShape,
    /// Prescribed velocity, m/s.
    pub velocity: Vec3,
    /// Contact material index.
    pub material: u8,
    /// Total contact force exerted *on the wall* by the nodes in the last force pass, N.
    pub force: Vec3,
    /// Position at the last neighbour-list build (the broad phase's skin check), m.
    pub anchor: Vec3,
}

impl Wall {
    /// An unused storage slot.
    pub const EMPTY: Wall = Wall {
        point: Vec3::ZERO,
        normal: Vec3::Z,
        shape: WallShape::Plane,
        velocity: Vec3::ZERO,
        material: 0,
        force: Vec3::ZERO,
        anchor: Vec3::ZERO,
    };

    /// An infinite plane through `point` with the given normal (normalised here).
    pub fn plane(point: Vec3, normal: Vec3) -> Self {
        Wall {
            point,
            normal: normal.normalize(),
            ..Wall::EMPTY
        }
    }

    /// A rectangle centred at `center`.
    pub fn rect(center: Vec3, normal: Vec3, axis_u: Vec3, half_u: Real, half_v: Real) -> Self {
        let n = normal.normalize();
        let u = (axis_u - n * axis_u.dot(n)).normalize();
        Wall {
            point: center,
            normal: n,
            shape: WallShape::Rect {
                axis_u: u.to_array(),
                half_u,
                half_v,
            },
            ..Wall::EMPTY
        }
    }

    /// Sets the material.
    pub fn with_material(mut self, material: u8) -> Self {
        self.material = material;
        self
    }
    /// Sets the prescribed velocity.
    pub fn with_velocity(mut self, velocity: Vec3) -> Self {
        self.velocity = velocity;
        self
    }

    /// Closest point of the wall to `x` and the unit normal pointing from the wall to `x`,
    /// with the signed distance along it (negative: `x` is inside a plane's solid side).
    #[inline]
    pub fn closest(&self, x: Vec3) -> (Vec3, Vec3, Real) {
        match self.shape {
            WallShape::Plane => {
                let d = (x - self.point).dot(self.normal);
                (x - self.normal * d, self.normal, d)
            }
            WallShape::Rect {
                axis_u,
                half_u,
                half_v,
            } => {
                let u = Vec3::from_array(axis_u);
                let v = self.normal.cross(u);
                let rel = x - self.point;
                let cu = rel.dot(u).clamp(-half_u, half_u);
                let cv = rel.dot(v).clamp(-half_v, half_v);
                let q = self.point + u * cu + v * cv;
                let diff = x - q;
                let dist = diff.length();
                if dist > 0.0 {
                    (q, diff / dist, dist)
                } else {
                    (q, self.normal, 0.0)
                }
            }
        }
    }
}
