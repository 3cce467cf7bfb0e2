//! The co-rotated frame of a two-node bond and the bond's deformation measured in it.
//!
//! Each bond remembers, from the moment it was made, the orientation of each end node relative
//! to the bond (`ref_a`, `ref_b`). At any later time each node therefore "carries" a frame
//! `B_a = q_a·ref_a`, `B_b = q_b·ref_b`. The co-rotated frame `B_c` is their mean, turned by the
//! smallest rotation that lays its x axis on the current chord from node a to node b. In `B_c`:
//! * the transverse displacement of the ends is zero by construction (x lies on the chord);
//! * the axial displacement is `|x_b − x_a| − L0`;
//! * the end rotations are the rotation vectors (quaternion logarithms) of `B_c⁻¹·B_a` and
//!   `B_c⁻¹·B_b`: x is twist, y and z are bending.
//!
//! A rigid motion of the whole bond, however large, moves all three frames alike and leaves
//! every deformation exactly zero, so the bond force stays zero: stored forces are, in effect,
//! carried with the bond's frame (SPEC §3 pitfall 2). For an elastic bond this total form is
//! the incremental co-rotational update summed in closed form, without its drift.

use crate::body::Node;
use crate::real::{m, Mat3, Quat, Real, Vec3};

/// Deformation of a bond in its co-rotated frame.
#[derive(Clone, Copy, Debug)]
pub struct Deformation {
    /// Co-rotated frame (local to world).
    pub frame: Quat,
    /// The same frame as a rotation matrix (local to world).
    pub rot: Mat3,
    /// Unit chord from a to b (world), the frame's x axis.
    pub axis: Vec3,
    /// Current length, m.
    pub length: Real,
    /// `1 / length`, 1/m.
    pub inv_length: Real,
    /// Axial stretch `length − L0`, m.
    pub stretch: Real,
    /// Rotation of end a relative to the frame, local rotation vector, rad.
    pub theta_a: Vec3,
    /// Rotation of end b relative to the frame, local rotation vector, rad.
    pub theta_b: Vec3,
    /// Gradient-to-moment map at end a ([`MomentMap`] of `theta_a`).
    pub map_a: MomentMap,
    /// Gradient-to-moment map at end b.
    pub map_b: MomentMap,
}

/// Rates of the deformation (for bond damping), and the end velocities in the local frame.
#[derive(Clone, Copy, Debug)]
pub struct Rates {
    /// d(stretch)/dt, m/s.
    pub stretch: Real,
    /// d(theta_a)/dt, local, rad/s.
    pub theta_a: Vec3,
    /// d(theta_b)/dt, local, rad/s.
    pub theta_b: Vec3,
    /// Velocity of b relative to a, local, m/s.
    pub dv: Vec3,
    /// Angular velocity of a, local, rad/s.
    pub wa: Vec3,
    /// Angular velocity of b, local, rad/s.
    pub wb: Vec3,
}

/// Rotation vector of a unit quaternion (its logarithm times two), taking the short way round.
///
/// `θ = 2·atan2(s, w)·v/s` with `s = |v|`. For `s/w < 1/4` (angles below 28°, which is
/// where bond end rotations live) `atan(t)/t` is summed as its Taylor series to t²⁶
/// (to t¹⁶ below 5.7°; truncation below 1e-17 either way), a fixed sequence of IEEE
/// operations that is exact to rounding and several times cheaper than `atan2`; larger
/// angles use libm's `atan2`.
#[inline]
pub fn rotation_vector(q: Quat) -> Vec3 {
    let (v, w) = if q.w < 0.0 {
        (-q.xyz(), -q.w)
    } else {
        (q.xyz(), q.w)
    };
    let s2 = v.length_squared();
    if s2 < 0.0625 * w * w {
        let iw = 1.0 / w;
        let t2 = s2 * iw * iw;
        v * (2.0 * atan_over_t(t2) * iw)
    } else {
        let s = m::sqrt(s2);
        v * (2.0 * m::atan2(s, w) / s)
    }
}

/// `atan(t)/t` for `t² < 1/16`: its Taylor series `Σ (−1)^k t^{2k}/(2k+1)`, k = 0..13
/// (truncation below 1e-17), evaluated by Estrin's scheme (independent products, so the
/// processor overlaps them, instead of Horner's chain of 13 dependent steps); below
/// `t² = 0.01` the terms from k = 8 on are under 1e-17 and are left out.
#[inline]
fn atan_over_t(x: Real) -> Real {
    let c = |k: i32| -> Real {
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        sign / (2 * k + 1) as Real
    };
    let x2 = x * x;
    let x4 = x2 * x2;
    let x8 = x4 * x4;
    // Pairs (c_k + c_{k+1}·x), then quadruples, then eights.
    let p01 = c(0) + c(1) * x;
    let p23 = c(2) + c(3) * x;
    let p45 = c(4) + c(5) * x;
    let p67 = c(6) + c(7) * x;
    let low = (p01 + p23 * x2) + (p45 + p67 * x2) * x4;
    if x < 0.01 {
        return low;
    }
    let p89 = c(8) + c(9) * x;
    let p1011 = c(10) + c(11) * x;
    let p1213 = c(12) + c(13) * x;
    let high = (p89 + p1011 * x2) + p1213 * x4;
    low + high * x8
}

/// The unit quaternion of a rotation vector `r` (`exp(r/2)`): for |r| < 0.2 rad by the
/// Taylor series of cos and sin (truncation below 1e-17), otherwise with libm's sin and cos.
#[inline]
pub fn quat_from_rotation_vector(r: Vec3) -> Quat {
    let a2 = 0.25 * r.length_squared();
    let (c, s_over) = if a2 < 0.01 {
        // x = |r|/2 ≤ 0.1: cos x and sin(x)/x to x¹⁰.
        let c = 1.0
            - a2 / 2.0
                * (1.0 - a2 / 12.0 * (1.0 - a2 / 30.0 * (1.0 - a2 / 56.0 * (1.0 - a2 / 90.0))));
        let s = 1.0
            - a2 / 6.0
                * (1.0 - a2 / 20.0 * (1.0 - a2 / 42.0 * (1.0 - a2 / 72.0 * (1.0 - a2 / 110.0))));
        (c, s)
    } else {
        let a = m::sqrt(a2);
        (m::cos(a), m::sin(a) / a)
    };
    let h = r * (0.5 * s_over);
    Quat::from_xyzw(h.x, h.y, h.z, c)
}

/// The smallest rotation taking unit vector `from` to unit vector `to`.
///
/// glam's `Quat::from_rotation_arc` returns the identity below an angle of about
/// √(4·ε) (7e-4 rad in f32), which would let the co-rotated frame lag the chord; this form,
/// `normalize(from × to, 1 + from·to)`, keeps full relative precision at small angles.
#[inline]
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

/// The reference orientations of the ends for a bond made now between `a` and `b`
/// (returns `(ref_a, ref_b, L0)`), or `None` if the nodes coincide.
pub fn make_reference(a: &Node, b: &Node) -> Option<(Quat, Quat, Real)> {
    let d = b.pos - a.pos;
    let len = d.length();
    if !(len > 0.0) {
        return None;
    }
    let frame0 = rotation_arc(Vec3::X, d / len);
    Some((a.rot.inverse() * frame0, b.rot.inverse() * frame0, len))
}

/// Measures the deformation of the bond `(ref_a, ref_b, l0)` between nodes `a` and `b`.
#[inline]
pub fn deformation(a: &Node, b: &Node, ref_a: Quat, ref_b: Quat, l0: Real) -> Deformation {
    let d = b.pos - a.pos;
    let length = d.length();
    let inv_length = 1.0 / length;
    let axis = d * inv_length;
    let fa = a.rot * ref_a;
    let mut fb = b.rot * ref_b;
    if fa.dot(fb) < 0.0 {
        fb = -fb;
    }
    let mean = (fa + fb).normalize();
    // x axis of the mean frame: first column of its rotation matrix.
    let (x, y, z, w) = (mean.x, mean.y, mean.z, mean.w);
    let mean_x = Vec3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y + w * z),
        2.0 * (x * z - w * y),
    );
    // A product of unit quaternions is unit to rounding: no normalisation needed.
    let frame = rotation_arc(mean_x, axis) * mean;
    let inv = frame.conjugate();
    let theta_a = rotation_vector(inv * fa);
    let theta_b = rotation_vector(inv * fb);
    Deformation {
        frame,
        rot: Mat3::from_quat(frame),
        axis,
        length,
        inv_length,
        stretch: length - l0,
        theta_a,
        theta_b,
        map_a: MomentMap::new(theta_a),
        map_b: MomentMap::new(theta_b),
    }
}

/// Deformation rates from the node velocities (first order; used for damping only), in the
/// local frame.
#[inline]
pub fn rates(a: &Node, b: &Node, def: &Deformation) -> Rates {
    let rt = def.rot.transpose();
    let dv = rt * (b.vel - a.vel);
    let (wa, wb) = (rt * a.angvel, rt * b.angvel);
    // Spin of the frame: the chord's swing x̂ × Δv / L plus the mean twist of the ends.
    let spin = Vec3::new(
        0.5 * (wa.x + wb.x),
        -dv.z * def.inv_length,
        dv.y * def.inv_length,
    );
    Rates {
        stretch: dv.x,
        theta_a: wa - spin,
        theta_b: wb - spin,
        dv,
        wa,
        wb,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_vector_round_trip() {
        let v = Vec3::new(0.3, -0.2, 0.9);
        let q = Quat::from_scaled_axis(v);
        let back = rotation_vector(q);
        assert!((back - v).length() < 1e-5);
        assert!(rotation_vector(Quat::IDENTITY).length() == 0.0);
        // The short way round: -q is the same rotation.
        assert!((rotation_vector(-q) - v).length() < 1e-5);
    }

    #[test]
    fn rigid_motion_leaves_no_deformation() {
        let mut a = Node::new(Vec3::new(0.0, 0.0, 0.0), 0.01, 1.0, 1.0);
        let mut b = Node::new(Vec3::new(0.1, 0.05, 0.0), 0.01, 1.0, 1.0);
        let (ra, rb, l0) = make_reference(&a, &b).unwrap();
        let q = Quat::from_scaled_axis(Vec3::new(0.4, 1.2, -0.7));
        a.rot = q * a.rot;
        b.rot = q * b.rot;
        a.pos = q * a.pos + Vec3::new(1.0, 2.0, 3.0);
        b.pos = q * b.pos + Vec3::new(1.0, 2.0, 3.0);
        let def = deformation(&a, &b, ra, rb, l0);
        assert!(def.stretch.abs() < 1e-6);
        assert!(def.theta_a.length() < 1e-5 && def.theta_b.length() < 1e-5);
    }
}

/// `J_l⁻ᵀ(θ)·g`: maps the derivative of an energy with respect to a rotation vector `θ`
/// (logarithmic coordinates) to the physical moment conjugate to an infinitesimal rotation of
/// the node, `g + ½·θ×g + c(θ)·θ×(θ×g)` with `c = 1/θ² − (1+cos θ)/(2θ·sin θ)`.
/// Without it the bond's loads are not the gradient of its energy once end rotations reach
/// a few degrees, and the model gains or loses energy.
///
/// The map depends on `θ` alone, so a bond builds it once per end ([`Deformation::map_a`])
/// and applies it to the elastic and the damping gradient.
#[derive(Clone, Copy, Debug)]
pub struct MomentMap {
    theta: Vec3,
    c: Real,
}

impl MomentMap {
    /// The map at rotation vector `theta`.
    #[inline]
    pub fn new(theta: Vec3) -> Self {
        let t2 = theta.length_squared();
        let c = if t2 < 0.25 {
            // Series of c(θ) to θ⁴ (error < 1e-8 for θ < 0.5).
            1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0
        } else {
            let t = m::sqrt(t2);
            1.0 / t2 - (1.0 + m::cos(t)) / (2.0 * t * m::sin(t))
        };
        MomentMap { theta, c }
    }

    /// The moment of gradient `g`.
    #[inline]
    pub fn apply(&self, g: Vec3) -> Vec3 {
        let tg = self.theta.cross(g);
        g + tg * 0.5 + self.theta.cross(tg) * self.c
    }
}

/// [`MomentMap::apply`] of a one-off map.
#[inline]
pub fn moment_from_gradient(theta: Vec3, g: Vec3) -> Vec3 {
    MomentMap::new(theta).apply(g)
}

/// Local end loads `[F_a, M_a, F_b, M_b]` of a bond whose energy has axial derivative `n`
/// (tension positive) and rotational gradients `g_a`, `g_b` (∂E/∂θ_a, ∂E/∂θ_b), in the
/// deformation `def` (its end rotations and current length).
///
/// The gradients become physical moments through [`MomentMap`]; the frame's twist
/// follows the mean twist of the ends, so the twisting moments are balanced by removing half
/// their sum from each; the transverse forces follow from the moments over the current
/// chord, `F_b = (m_a + m_b) × x̂ / L`. The loads therefore balance exactly (ΣF = 0, ΣM = 0)
/// and are the gradient of the energy to second order in the end rotations.
#[inline]
pub fn end_loads(n: Real, g_a: Vec3, g_b: Vec3, def: &Deformation) -> [Vec3; 4] {
    let mut ma = def.map_a.apply(g_a);
    let mut mb = def.map_b.apply(g_b);
    let excess = 0.5 * (ma.x + mb.x);
    ma.x -= excess;
    mb.x -= excess;
    let fb = (ma + mb).cross(Vec3::X) * def.inv_length;
    [
        Vec3::new(n, 0.0, 0.0) - fb,
        -ma,
        Vec3::new(-n, 0.0, 0.0) + fb,
        -mb,
    ]
}

#[cfg(test)]
mod series_tests {
    use super::*;

    #[test]
    fn series_match_libm() {
        for k in 0..200 {
            let a = k as Real * 0.005;
            let axis = Vec3::new(0.3, -0.8, 0.5).normalize();
            let q = quat_from_rotation_vector(axis * a);
            let want = Quat::from_axis_angle(axis, a);
            assert!((q.dot(want) - 1.0).abs() < 1e-6, "exp at {a}");
            let r = rotation_vector(want);
            assert!((r - axis * a).length() < 1e-5 * (1.0 + a), "log at {a}");
        }
    }
}
