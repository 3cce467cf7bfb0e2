//! Closest-point queries of the narrow phase: point–segment and segment–segment.
//!
//! Parameters returned are exactly `0.0` or `1.0` when clamped to an end, which the narrow
//! phase uses to tell a vertex contact from an edge contact.

use crate::real::{Real, Vec3};

/// Parameter `s ∈ [0, 1]` of the point of segment `a + s·(b − a)` closest to `p`.
#[inline]
pub fn closest_on_segment(p: Vec3, a: Vec3, b: Vec3) -> Real {
    let ab = b - a;
    let len2 = ab.length_squared();
    if len2 <= 0.0 {
        return 0.0;
    }
    let s = (p - a).dot(ab) / len2;
    s.clamp(0.0, 1.0)
}

/// Parameters `(s, t)` of the closest points of segments `p0 + s·(p1 − p0)` and
/// `q0 + t·(q1 − q0)` (Ericson, Real-Time Collision Detection §5.1.9, with the parallel case
/// resolved to a fixed choice).
#[inline]
pub fn closest_between_segments(p0: Vec3, p1: Vec3, q0: Vec3, q1: Vec3) -> (Real, Real) {
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let a = d1.length_squared();
    let e = d2.length_squared();
    let f = d2.dot(r);
    if a <= 0.0 && e <= 0.0 {
        return (0.0, 0.0);
    }
    if a <= 0.0 {
        return (0.0, (f / e).clamp(0.0, 1.0));
    }
    let c = d1.dot(r);
    if e <= 0.0 {
        return ((-c / a).clamp(0.0, 1.0), 0.0);
    }
    let b = d1.dot(d2);
    let denom = a * e - b * b;
    if denom <= a * e * 1e-10 {
        // Parallel: the middle of the overlap of the two segments (projected on segment 1),
        // so the contact force sits at its centre rather than at an arbitrary end.
        let s0 = (-c / a).clamp(0.0, 1.0);
        let s1 = ((d2 - r).dot(d1) / a).clamp(0.0, 1.0);
        let s = 0.5 * (s0 + s1);
        let t = ((p0 + d1 * s - q0).dot(d2) / e).clamp(0.0, 1.0);
        return (s, t);
    }
    let mut s = ((b * f - c * e) / denom).clamp(0.0, 1.0);
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    (s, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_segments() {
        let (s, t) = closest_between_segments(
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, -1.0, 1.0),
            Vec3::new(0.0, 1.0, 1.0),
        );
        assert!((s - 0.5).abs() < 1e-6 && (t - 0.5).abs() < 1e-6);
    }

    #[test]
    fn clamped_ends_are_exact() {
        let (s, t) = closest_between_segments(
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(2.0, -1.0, 0.0),
            Vec3::new(2.0, 1.0, 0.0),
        );
        assert_eq!(s, 1.0);
        assert!((t - 0.5).abs() < 1e-6);
        assert_eq!(
            closest_on_segment(Vec3::new(-3.0, 1.0, 0.0), Vec3::ZERO, Vec3::X),
            0.0
        );
    }
}
