//! The membrane's bending: a discrete-shell hinge on each edge that two triangles share
//! (Grinspun et al., *Discrete shells*, 2003).
//!
//! A hinge joins the edge `x₀ x₁` and the two wing vertices `x₂` (of the first triangle) and
//! `x₃` (of the second). Its energy is `½·k·(θ − θ₀)²` in the dihedral angle `θ` between the two
//! triangles, `θ₀` the angle at build, with `k = D·L²/(A₁ + A₂)` (`L` the edge length, `A₁`,
//! `A₂` the triangle areas, `D = E·h³/(12(1 − ν²))`): the discrete-shell form, its factor set so
//! that a panel of [`crate::model::membrane`] bent into a cylinder about one of its grid axes
//! stores a plate's `½·D·κ²` per area exactly (an edge across the bending turns by
//! `κ·(distance between the faces' chords)`; a test checks it). About the grid's diagonal the
//! same mesh stores 1.49 times as much: discrete hinges are not isotropic on a right-triangle
//! mesh (on an equilateral one the factor would be 2 in every direction). The gradient of
//! `θ` is the classical one (Bridson et al. 2003): `n₁/h₂` and `n₂/h₃` on the wings (`h` the
//! wing's height over the edge line), and minus their barycentric split along the edge on the
//! edge vertices, so the forces have no resultant and no moment.
//!
//! Damping: a rate `c·θ̇` with `c = 2η·√(m·k_t)/|∇θ|²`, `k_t = k·|∇θ|²` the hinge's stiffness
//! along its own mode at the reference, `m` the mass of one vertex.

use crate::real::{m, Real, Vec3};

/// The dihedral angle of the hinge `x` (edge `x[0] x[1]`, wings `x[2]`, `x[3]`) and its gradient.
/// `None` if a triangle is degenerate.
#[inline]
pub fn angle(x: [Vec3; 4]) -> Option<(Real, [Vec3; 4])> {
    let e = x[1] - x[0];
    let len2 = e.length_squared();
    // Triangle 1 (x0, x1, x2) and triangle 2 (x1, x0, x3): one orientation for a flat sheet.
    let n1 = e.cross(x[2] - x[0]);
    let n2 = (x[0] - x[1]).cross(x[3] - x[1]);
    let (a1, a2) = (n1.length_squared(), n2.length_squared());
    if !(len2 > 0.0) || !(a1 > 1e-24 * len2 * len2) || !(a2 > 1e-24 * len2 * len2) {
        return None;
    }
    let len = m::sqrt(len2);
    let (u1, u2) = (n1 / m::sqrt(a1), n2 / m::sqrt(a2));
    let theta = m::atan2(u1.cross(u2).dot(e / len), u1.dot(u2));
    // Wing gradients: |e|·n/|n|² (= n̂/h); the edge vertices take minus their split.
    let g2 = n1 * (-len / a1);
    let g3 = n2 * (-len / a2);
    let s2 = (x[2] - x[0]).dot(e) / len2;
    let s3 = (x[3] - x[0]).dot(e) / len2;
    let g0 = -(g2 * (1.0 - s2) + g3 * (1.0 - s3));
    let g1 = -(g2 * s2 + g3 * s3);
    Some((theta, [g0, g1, g2, g3]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_matches_finite_differences() {
        let x = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.1, 0.0),
            Vec3::new(0.4, 0.8, 0.1),
            Vec3::new(0.6, -0.7, 0.3),
        ];
        let (_, g) = angle(x).unwrap();
        // Single precision needs a larger difference step and bound.
        let (eps, tol) = if cfg!(feature = "f32") {
            (1e-3, 2e-3)
        } else {
            (1e-6, 1e-5)
        };
        for k in 0..4 {
            for d in 0..3 {
                let (mut p, mut q) = (x, x);
                p[k][d] += eps;
                q[k][d] -= eps;
                let fd = (angle(p).unwrap().0 - angle(q).unwrap().0) / (2.0 * eps);
                assert!((fd - g[k][d]).abs() < tol, "{k} {d}: {fd} vs {}", g[k][d]);
            }
        }
    }

    #[test]
    fn flat_sheet_is_zero() {
        let x = [
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(0.5, 1.0, 0.0),
            Vec3::new(0.5, -1.0, 0.0),
        ];
        let tol = if cfg!(feature = "f32") { 1e-6 } else { 1e-12 };
        assert!(angle(x).unwrap().0.abs() < tol);
    }
}
