//! The co-rotated frame of a two-node bond and the bond's deformation measured in it, written
//! once over [`Num`] so that one bond ([`Real`]) and four bonds side by side ([`Lanes`]) run
//! the same operations.
//!
//! Each bond remembers, from the moment it was made, the orientation of its frame relative to
//! each end node (`ref_a`, `ref_b`); at any later time each node carries the end frame
//! `F_a = q_a·ref_a`, `F_b = q_b·ref_b`. With `r = F_a⁻¹·F_b` (taken the short way round), the
//! mean frame is `M = F_a·√r`, and the co-rotated frame `C` is `M` turned by the smallest
//! rotation that lays its x axis on the chord from node a to node b. In `C`:
//! * the transverse displacement of the ends is zero by construction;
//! * the axial displacement is `|x_b − x_a| − L0`;
//! * the end rotations are measured by `θ = 2·vec(C⁻¹·F)` (the doubled vector part of each
//!   end's rotation relative to the frame, `2·sin(φ/2)` about its axis): `θ_x` is twist, `θ_y`,
//!   `θ_z` bending. It equals the rotation vector to third order, so the 12×12 Timoshenko
//!   stiffness at small strain is unchanged; its moment map is exact and cheap (below).
//!
//! A rigid motion of the whole bond moves `F_a`, `F_b` and `C` alike and leaves every
//! deformation exactly zero: stored loads are carried with the bond's frame (SPEC §3).
//!
//! **Moment map.** An infinitesimal rotation `δφ` of an end node (in `C`'s axes) changes that
//! end's `q = C⁻¹·F = (v, w)` by `δθ = (w·I − [v]×)·δφ`, so the moment conjugate to the
//! energy gradient `g = ∂E/∂θ` is `m = w·g + v × g`: no series, no division.
//!
//! **Cost.** Everything follows from unnormalised quaternions whose norms are known in
//! closed form: `H = (r_v, 1 + r_w)` is `√r` up to `|H|² = 2(1 + r_w)`; the chord in `H`'s
//! frame, `D = H⁻¹·d_a·H`, is `|H|²` times the chord in `M`; the arc from `M`'s x axis to it
//! is `A = (0, −D_z, D_y; |D| + D_x)` up to `|A|²`; and the end rotations are
//! `q_a = A⁻¹·H⁻¹`, `q_b = A⁻¹·H` up to `√(|A|²|H|²)`. One square root gives the chord
//! length, a second the norm of `q_a`, `q_b`, and one division both inverses.

use crate::num::{Num, M3, Q4, V3};

/// The deformation of a bond in its co-rotated frame, and that frame.
#[derive(Clone, Copy, Debug)]
pub struct Frame<T> {
    /// Chord length, m.
    pub length: T,
    /// `1 / length`, 1/m.
    pub inv_length: T,
    /// Vector part of end a's rotation relative to the frame (`θ_a / 2`).
    pub half_a: V3<T>,
    /// Scalar part of end a's rotation relative to the frame (≥ 0).
    pub w_a: T,
    /// Vector part of end b's rotation relative to the frame (`θ_b / 2`).
    pub half_b: V3<T>,
    /// Scalar part of end b's rotation relative to the frame (≥ 0).
    pub w_b: T,
    /// The co-rotated frame (local to world).
    pub rot: M3<T>,
}

impl<T: Num> Frame<T> {
    /// End a's rotation measure `θ_a = 2·vec(C⁻¹·F_a)`.
    #[inline(always)]
    pub fn theta_a(&self) -> V3<T> {
        self.half_a + self.half_a
    }
    /// End b's rotation measure.
    #[inline(always)]
    pub fn theta_b(&self) -> V3<T> {
        self.half_b + self.half_b
    }
}

/// The frame and deformation of a bond from its end positions and end frames.
///
/// `fa`, `fb` are the end frames (`q·ref`, unit). A chord that points back along the mean
/// frame's x axis (a bond folded onto itself, never reached by an intact bond) takes the
/// half turn about z as its arc instead of dividing by zero.
#[inline(always)]
pub fn measure<T: Num>(pa: V3<T>, pb: V3<T>, fa: Q4<T>, fb: Q4<T>) -> Frame<T> {
    let zero = T::splat(0.0);
    let one = T::splat(1.0);
    let d = pb - pa;
    let length = d.dot(d).sqrt();
    // Relative rotation of the end frames, in frame a, the short way round.
    let r0 = fa.conj_mul(fb);
    let r = Q4::select(r0.w.lt(zero), -r0, r0);
    let rv = r.vector();
    // H = (r_v, 1 + r_w): the half rotation √r times |H|.
    let hw = one + r.w;
    let rvv = rv.dot(rv);
    let s_h = rvv + hw * hw;
    // Chord in frame a, then in H's frame: D = |H|²·(chord in the mean frame).
    let da = fa.rotate_inv(d);
    let two = T::splat(2.0);
    let hd = rv.dot(da);
    let dd = da.scale(hw * hw - rvv) + rv.scale(two * hd) - rv.cross(da).scale(two * hw);
    // Arc from x to D: A = (0, −D_z, D_y; |D| + D_x), |D| = |H|²·length.
    let norm_d = s_h * length;
    let aw0 = norm_d + dd.x;
    let folded = aw0.le(T::splat(1e-9) * norm_d);
    let (ay, az, aw) = (
        T::select(folded, zero, -dd.z),
        T::select(folded, one, dd.y),
        T::select(folded, zero, aw0),
    );
    let s_a = ay * ay + az * az + aw * aw;
    // e = −vec(A) = (0, −ay, −az); c = e × r_v; s = e·r_v.
    let (ey, ez) = (-ay, -az);
    let c = V3::new(ey * rv.z - ez * rv.y, ez * rv.x, -(ey * rv.x));
    let s = ey * rv.y + ez * rv.z;
    // q_a ∝ A⁻¹·H⁻¹ = (−aw·r_v + hw·e − c; aw·hw + s), q_b ∝ A⁻¹·H = (aw·r_v + hw·e + c; aw·hw − s).
    let awr = rv.scale(aw);
    let he = V3::new(zero, hw * ey, hw * ez);
    let pa_v = he - awr - c;
    let pb_v = he + awr + c;
    let awhw = aw * hw;
    let (pa_w, pb_w) = (awhw + s, awhw - s);
    // One square root for |q|, one division for 1/length and 1/|q|.
    let root = (s_a * s_h).sqrt();
    let g = one / (length * root);
    let inv_length = g * root;
    let k = g * length;
    let (sa, sb) = (
        T::select(pa_w.lt(zero), -k, k),
        T::select(pb_w.lt(zero), -k, k),
    );
    let half_a = pa_v.scale(sa);
    let w_a = pa_w * sa;
    let half_b = pb_v.scale(sb);
    let w_b = pb_w * sb;
    // C = F_a·conj(q_a).
    let frame = fa.times(Q4::from_parts(-half_a, w_a));
    Frame {
        length,
        inv_length,
        half_a,
        w_a,
        half_b,
        w_b,
        rot: M3::from_quat(frame),
    }
}

/// The moment on the frame conjugate to the energy gradient `g = ∂E/∂θ` at an end whose
/// relative rotation is `(v, w)`: `w·g + v × g` (module doc).
#[inline(always)]
pub fn moment<T: Num>(half: V3<T>, w: T, g: V3<T>) -> V3<T> {
    g.scale(w) + half.cross(g)
}

/// Local loads `(F_b, M_a, M_b)` (with `F_a = −F_b`) of a bond whose energy has axial
/// derivative `n` (tension positive) and end moments `m_a`, `m_b` from [`moment`].
///
/// The frame's twist follows the mean twist of the ends, so half the sum of the twisting
/// moments is removed from each; the transverse forces follow from the moments over the
/// chord, `F_b = (m_a + m_b) × x̂ / L`. The loads therefore balance exactly (ΣF = 0, ΣM = 0
/// about any point).
#[inline(always)]
pub fn end_loads<T: Num>(n: T, m_a: V3<T>, m_b: V3<T>, inv_length: T) -> [V3<T>; 3] {
    let half = T::splat(0.5);
    let excess = half * (m_a.x + m_b.x);
    let ma = V3::new(m_a.x - excess, m_a.y, m_a.z);
    let mb = V3::new(m_b.x - excess, m_b.y, m_b.z);
    let sum = ma + mb;
    // (m_a + m_b) × x̂ = (0, sum_z, −sum_y).
    let fb = V3::new(-n, sum.z * inv_length, -(sum.y * inv_length));
    [fb, -ma, -mb]
}
