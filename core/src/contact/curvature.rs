//! Hertz equivalent radii of the narrow phase's shape pairs.
//!
//! Hertz's normal law for two bodies of principal relative curvatures `A ≤ B` is that of a
//! sphere of radius `R_e = 1/√(A·B)` on a plane, times a correction for the contact
//! ellipse's eccentricity (Johnson, *Contact Mechanics*, §4.2 and fig. 4.4). The law of
//! [`super::law`] takes a single radius, so each pair's radius here is the one that gives
//! the elliptical contact's force–overlap curve `F = 4/3·E*·√R·δ^{3/2}` exactly:
//! `R = R_e / F₂³`, with `F₂ = 1 − ((B/A)^0.0602 − 1)^1.456` (Greenwood's fit to Johnson's
//! F₂, within 2 % for B/A up to 10⁴).
//!
//! - Two spheres: `A = B`, `R = r₁r₂/(r₁ + r₂)`.
//! - A sphere on a straight wire (the boulder on a ring, a rope, a shackle): `A = 1/r_s`
//!   along the wire, `B = 1/r_s + 1/r_c` across it. A 0.3 m boulder on a 3.97 mm wire bundle
//!   has `R_e` = 34 mm and `R` = 60 mm, against 3.9 mm for two spheres of those radii.
//! - Two wires crossed at right angles (interlaced rings): `A = B`, `R = √(r₁r₂)`. The
//!   angle between the wires is not followed: crossings in a ring net are close to square,
//!   and the radius of near-parallel wires (a line contact) has no finite limit.

use crate::real::{m, Real};

/// Two spheres of radii `r1`, `r2`.
#[inline(always)]
pub fn spheres(r1: Real, r2: Real) -> Real {
    r1 * r2 / (r1 + r2)
}

/// A sphere of radius `r_sphere` on a straight cylinder of radius `r_cylinder`.
#[inline]
pub fn sphere_on_cylinder(r_sphere: Real, r_cylinder: Real) -> Real {
    let a = 1.0 / r_sphere;
    let b = a + 1.0 / r_cylinder;
    let r_e = 1.0 / m::sqrt(a * b);
    let f2 = 1.0 - m::pow(m::pow(b / a, 0.0602) - 1.0, 1.456);
    r_e / (f2 * f2 * f2)
}

/// Two cylinders of radii `r1`, `r2` crossed at right angles.
#[inline(always)]
pub fn crossed_cylinders(r1: Real, r2: Real) -> Real {
    m::sqrt(r1 * r2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_curvatures_need_no_correction() {
        // A sphere on a cylinder of infinite radius is a sphere on a plane: R = r_s.
        let r = sphere_on_cylinder(0.3, 1e12);
        assert!((r - 0.3).abs() < 1e-6 * 0.3, "{r}");
        assert_eq!(spheres(0.004, 0.004), 0.002);
        assert_eq!(crossed_cylinders(0.004, 0.004), 0.004);
    }

    #[test]
    fn the_boulder_on_a_wire_is_tens_of_millimetres() {
        // B/A = 1 + 0.3/0.00397 = 76.6: R_e = 34.3 mm; Johnson's fig. 4.4 reads
        // F₂ ≈ 0.83 there (the fit gives 0.828), so R = R_e/F₂³ ≈ 60 mm.
        let (rs, rc) = (0.3, 0.00397);
        let r_e = 1.0 / m::sqrt((1.0 / rs) * (1.0 / rs + 1.0 / rc));
        assert!((r_e - 0.0343).abs() < 0.0005, "{r_e}");
        let r = sphere_on_cylinder(rs, rc);
        let f2 = m::pow(r_e / r, 1.0 / 3.0);
        assert!((f2 - 0.83).abs() < 0.01, "F2 = {f2}");
        assert!(r > 10.0 * spheres(rs, rc));
    }
}
