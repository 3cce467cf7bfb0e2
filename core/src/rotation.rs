//! Rotation vectors and their quaternions: the exact logarithm for analyses, and the
//! exponential the integrator turns a node by each step.

use crate::num::{Num, Q4, V3};
use crate::real::{m, Quat, Real, Vec3};

/// The smallest rotation taking unit vector `from` to unit vector `to`:
/// `normalize(from × to, 1 + from·to)`, which keeps full relative precision at small angles
/// (glam's `Quat::from_rotation_arc` returns the identity below about √(4ε)).
pub fn rotation_arc(from: Vec3, to: Vec3) -> Quat {
    let w = 1.0 + from.dot(to);
    if w < 1e-6 {
        // Nearly opposite: turn by π about any axis normal to `from`.
        let axis = from.any_orthonormal_vector();
        return Quat::from_xyzw(axis.x, axis.y, axis.z, 0.0);
    }
    let c = from.cross(to);
    Quat::from_xyzw(c.x, c.y, c.z, w).normalize()
}

/// The frame of a wire segment from `from` to `to`: the smallest rotation taking x onto it.
/// Model builders give each wire node the frame of its outgoing segment (its inertia is
/// isotropic, so any body frame will do), so that the bond's frame relative to the node is
/// the identity.
pub fn segment_frame(from: Vec3, to: Vec3) -> Quat {
    rotation_arc(Vec3::X, (to - from).normalize())
}

/// Rotation vector of a unit quaternion (its logarithm times two), taking the short way
/// round: `2·atan2(|v|, w)·v/|v|`.
pub fn rotation_vector(q: Quat) -> Vec3 {
    let (v, w) = if q.w < 0.0 {
        (-q.xyz(), -q.w)
    } else {
        (q.xyz(), q.w)
    };
    let s = v.length();
    if s == 0.0 {
        return Vec3::ZERO;
    }
    v * (2.0 * m::atan2(s, w) / s)
}

/// The unit quaternion of a rotation vector `r` (`exp(r/2)`) by the Taylor series of cos and
/// sin of `x = |r|/2`, valid where the mask it returns is set (`x ≤ 0.1`, far more than a node
/// turns in a step); [`exp_libm`] for the others.
///
/// Below `x² = 1e-6` (a node turning less than 2 mrad in a step, the usual case) the series to
/// x⁴ are exact to rounding (the next terms are below 2e-21); above it the series to x¹⁰
/// (truncation below 3e-21 at x = 0.1), both summed by Estrin's scheme, whose independent
/// products keep the dependency chain short. The choice is made per lane, so four nodes at
/// once get the bits of one at a time.
#[inline(always)]
pub(crate) fn exp_series<T: Num>(r: V3<T>) -> (Q4<T>, T::Mask) {
    let x2 = T::splat(0.25) * r.dot(r);
    let x4 = x2 * x2;
    let one = T::splat(1.0);
    // cos x = Σ (−1)ⁿ x²ⁿ/(2n)!, sin x / x = Σ (−1)ⁿ x²ⁿ/(2n+1)!.
    let cos_low = one - x2 * T::splat(1.0 / 2.0);
    let sinc_low = one - x2 * T::splat(1.0 / 6.0);
    let cos_short = cos_low + x4 * T::splat(1.0 / 24.0);
    let sinc_short = sinc_low + x4 * T::splat(1.0 / 120.0);
    let small = x2.lt(T::splat(1e-6));
    let (cos, sinc) = if T::all_of(small) {
        (cos_short, sinc_short)
    } else {
        let x8 = x4 * x4;
        let cos_long = cos_low
            + x4 * (T::splat(1.0 / 24.0) - x2 * T::splat(1.0 / 720.0))
            + x8 * (T::splat(1.0 / 40320.0) - x2 * T::splat(1.0 / 3628800.0));
        let sinc_long = sinc_low
            + x4 * (T::splat(1.0 / 120.0) - x2 * T::splat(1.0 / 5040.0))
            + x8 * (T::splat(1.0 / 362880.0) - x2 * T::splat(1.0 / 39916800.0));
        (
            T::select(small, cos_short, cos_long),
            T::select(small, sinc_short, sinc_long),
        )
    };
    let h = r.scale(T::splat(0.5) * sinc);
    (Q4::from_parts(h, cos), x2.le(T::splat(0.01)))
}

/// `exp(r/2)` with libm's sine and cosine (any angle).
pub(crate) fn exp_libm(r: V3<Real>) -> Q4<Real> {
    let a = 0.5 * m::sqrt(r.dot(r));
    if a == 0.0 {
        return Q4::new(0.0, 0.0, 0.0, 1.0);
    }
    let h = r.scale(0.5 * m::sin(a) / a);
    Q4::from_parts(h, m::cos(a))
}

/// `q` renormalised by one Newton step for `1/√|q|²` from 1: `q·(3 − |q|²)/2`, exact to
/// rounding for a quaternion that is unit to a few ulps (as a product of two is).
#[inline(always)]
pub(crate) fn renormalise<T: Num>(q: Q4<T>) -> Q4<T> {
    q.scale(T::splat(1.5) - T::splat(0.5) * q.norm2())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_match_libm_and_log_inverts_exp() {
        for k in 0..200 {
            let a = k as Real * 0.001;
            let axis = Vec3::new(0.3, -0.8, 0.5).normalize();
            let r = V3::from_vec(axis * a);
            let (q, ok) = exp_series::<Real>(r);
            assert!(ok);
            let want = exp_libm(r);
            for (x, y) in [(q.x, want.x), (q.y, want.y), (q.z, want.z), (q.w, want.w)] {
                assert!((x - y).abs() < 1e-6, "exp at {a}");
            }
            let back = rotation_vector(q.quat());
            assert!((back - axis * a).length() < 1e-5 * (1.0 + a), "log at {a}");
        }
        let q = Quat::from_scaled_axis(Vec3::new(0.3, -0.2, 0.9));
        assert!((rotation_vector(-q) - Vec3::new(0.3, -0.2, 0.9)).length() < 1e-5);
    }
}
