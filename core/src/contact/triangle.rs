//! Sphere–triangle contact: a node sphere against a membrane triangle of radius half the
//! membrane's thickness.
//!
//! The closest point of the triangle to the sphere's centre (face, edge or vertex: Ericson,
//! *Real-Time Collision Detection* §5.1.5, with the barycentric weights of a clamped point
//! exactly 0 or 1) carries the weights `(w₀, w₁, w₂)` of the vertices: the contact force is
//! shared by them, the velocity and the inverse mass of the contact point are interpolated
//! with them, as a segment does with `(1 − s, s)`. Membrane nodes do not turn: the triangle's
//! side has no spin and takes no torque.
//!
//! In a mesh an edge is found by the two triangles that share it and a vertex by all its
//! triangles; a contact at an edge or a vertex counts once, and only if no neighbouring
//! triangle has a nearer feature (its face, or an edge the point projects on):
//! * an edge contact is dropped if the triangle across the edge finds its closest point off
//!   that edge; it is kept if that triangle finds an end of the edge (a vertex contact, which
//!   it drops), and otherwise (both find the edge) by the lower-indexed of the two;
//! * a vertex contact is dropped if any triangle at the vertex finds its closest point other
//!   than the vertex, and otherwise kept by the vertex's owner (its first triangle).
//!
//! The Hertz radius is the sphere's: the membrane is a plane to it at faces, edges and
//! vertices alike (an edge of a mesh is not a ridge of the body).

use super::law::ContactPoint;
use super::narrow::Narrow;
use super::ContactPair;
use crate::membrane::entry;
use crate::node::col;
use crate::real::{m, Real, Vec3};

/// Barycentric weights `[w₀, w₁, w₂]` of the point of triangle `a b c` closest to `p`.
#[inline]
pub fn closest_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> [Real; 3] {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return [1.0, 0.0, 0.0];
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return [0.0, 1.0, 0.0];
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return [1.0 - v, v, 0.0];
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return [0.0, 0.0, 1.0];
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return [1.0 - w, 0.0, w];
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return [0.0, 1.0 - w, w];
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    [1.0 - v - w, v, w]
}

/// Which feature of the triangle a closest point is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Feature {
    /// Inside the face.
    Face,
    /// On the edge opposite vertex `k` (its weight is 0).
    Edge(usize),
    /// At vertex `k`.
    Vertex(usize),
}

/// The feature of weights `w`.
#[inline]
pub fn feature(w: [Real; 3]) -> Feature {
    if let Some(k) = w.iter().position(|&x| x == 1.0) {
        return Feature::Vertex(k);
    }
    match w.iter().position(|&x| x == 0.0) {
        Some(k) => Feature::Edge(k),
        None => Feature::Face,
    }
}

impl Narrow<'_> {
    /// A sphere and a membrane triangle.
    pub(super) fn sphere_triangle(&self, pair: &mut ContactPair) -> Option<ContactPoint> {
        let [c, n0, n1, n2] = pair.nodes;
        let p = self.v3(col::POS, c);
        let x = [n0, n1, n2].map(|v| self.v3(col::POS, v));
        let w = closest_on_triangle(p, x[0], x[1], x[2]);
        let q = x[0] * w[0] + x[1] * w[1] + x[2] * w[2];
        let d = p - q;
        let dist2 = d.length_squared();
        let (r1, r2) = (pair.radii[0], pair.radii[1]);
        let reach = r1 + r2;
        if !(dist2 < reach * reach) || !self.counts(pair.j - self.first_triangle, p, w) {
            return None;
        }
        let a = self.kin(c);
        let k = [n0, n1, n2].map(|v| self.kin(v));
        let inv_mass = a.inv_mass
            + w[0] * w[0] * k[0].inv_mass
            + w[1] * w[1] * k[1].inv_mass
            + w[2] * w[2] * k[2].inv_mass;
        if !(inv_mass > 0.0) {
            return None;
        }
        let dist = m::sqrt(dist2);
        let overlap = reach - dist;
        let normal = if dist > 0.0 {
            d / dist
        } else {
            (x[1] - x[0]).cross(x[2] - x[0]).normalize_or(Vec3::Z)
        };
        let lever_1 = normal * -(r1 - 0.5 * overlap);
        let lever_2 = normal * (r2 - 0.5 * overlap);
        let v2 = k[0].vel * w[0] + k[1].vel * w[1] + k[2].vel * w[2];
        pair.s = w[1];
        pair.t = w[2];
        Some(ContactPoint {
            normal,
            overlap,
            lever_1,
            lever_2,
            rel_velocity: a.vel + a.spin.cross(lever_1) - v2,
            rel_angvel: a.spin,
            inv_mass,
            radius: r1,
        })
    }

    /// The weights of the point of triangle `t` closest to `p`.
    #[inline]
    fn weights(&self, t: usize, p: Vec3) -> [Real; 3] {
        let x = self.triangles[t].nodes.map(|v| self.v3(col::POS, v));
        closest_on_triangle(p, x[0], x[1], x[2])
    }

    /// Whether triangle `t`'s contact at weights `w` with a sphere centred at `p` counts (the
    /// rules of the module's header).
    fn counts(&self, t: u32, p: Vec3, w: [Real; 3]) -> bool {
        let t = t as usize;
        let tri = &self.triangles[t];
        match feature(w) {
            Feature::Face => true,
            Feature::Edge(k) => {
                let o = tri.across[k];
                if o == u32::MAX {
                    return true;
                }
                let other = &self.triangles[o as usize];
                let edge = [tri.nodes[(k + 1) % 3], tri.nodes[(k + 2) % 3]];
                let wo = self.weights(o as usize, p);
                let off = (0..3).any(|j| !edge.contains(&other.nodes[j]) && wo[j] != 0.0);
                // The neighbour at an end of the edge leaves the contact to this triangle (a
                // vertex contact is dropped where a triangle finds another feature).
                let at_vertex = matches!(feature(wo), Feature::Vertex(_));
                !off && (at_vertex || (t as u32) < o)
            }
            Feature::Vertex(k) => {
                let v = tri.nodes[k];
                let r = self.info[v as usize].incidence.membrane;
                let mut first = None;
                for &e in &self.membrane_incidence[r[0] as usize..r[1] as usize] {
                    if e & entry::HINGE != 0 {
                        continue;
                    }
                    let (o, slot) = ((e >> entry::BITS) as usize, (e & entry::SLOT) as usize);
                    first.get_or_insert(o);
                    if o != t && self.weights(o, p)[slot] != 1.0 {
                        return false;
                    }
                }
                first == Some(t)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regions() {
        let (a, b, c) = (Vec3::ZERO, Vec3::X, Vec3::Y);
        let f = |p: Vec3| feature(closest_on_triangle(p, a, b, c));
        assert_eq!(f(Vec3::new(0.2, 0.2, 1.0)), Feature::Face);
        assert_eq!(f(Vec3::new(-1.0, -1.0, 0.3)), Feature::Vertex(0));
        assert_eq!(f(Vec3::new(2.0, -0.1, 0.3)), Feature::Vertex(1));
        assert_eq!(f(Vec3::new(0.5, -0.5, 0.3)), Feature::Edge(2));
        assert_eq!(f(Vec3::new(0.8, 0.8, 0.3)), Feature::Edge(0));
        assert_eq!(f(Vec3::new(-0.5, 0.5, 0.3)), Feature::Edge(1));
        let w = closest_on_triangle(Vec3::new(0.2, 0.3, 1.0), a, b, c);
        assert!((w[1] - 0.2).abs() < 1e-12 && (w[2] - 0.3).abs() < 1e-12);
    }
}
