//! Values four at a time: a scalar, a 3-vector, a quaternion and a rotation matrix per lane,
//! for the bond update, which processes independent bonds in groups ([`crate::bond::batch`]).
//!
//! Each operation is the scalar one applied lane by lane, with glam's formulas for dot and
//! cross products, quaternion products, normalisation and matrix products spelt out as glam
//! writes them (same order, same association), so a lane computes bit for bit what the
//! scalar code computes on glam's types. The compiler packs the lanes into SIMD registers
//! where the target has them; nothing here depends on that.

use crate::real::{m, Quat, Real, Vec3};
use core::ops::{Add, Mul, Neg, Sub};

/// Items per group.
pub const LANES: usize = 4;

/// One value per lane.
#[derive(Clone, Copy, Debug)]
pub(crate) struct R(pub(crate) [Real; LANES]);

impl R {
    #[inline(always)]
    pub(crate) fn splat(v: Real) -> R {
        R([v; LANES])
    }
    #[inline(always)]
    pub(crate) fn map(self, f: impl Fn(Real) -> Real) -> R {
        let mut out = self.0;
        for v in out.iter_mut() {
            *v = f(*v);
        }
        R(out)
    }
    #[inline(always)]
    pub(crate) fn zip(self, o: R, f: impl Fn(Real, Real) -> Real) -> R {
        let mut out = self.0;
        for (v, w) in out.iter_mut().zip(o.0) {
            *v = f(*v, w);
        }
        R(out)
    }
    #[inline(always)]
    pub(crate) fn div(self, o: R) -> R {
        self.zip(o, |a, b| a / b)
    }
    #[inline(always)]
    pub(crate) fn sqrt(self) -> R {
        #[cfg(all(target_arch = "x86_64", target_feature = "sse2", not(feature = "f32")))]
        {
            let [a, b, c, d] = self.0;
            let ([a, b], [c, d]) = (crate::real::x86::sqrt2(a, b), crate::real::x86::sqrt2(c, d));
            return R([a, b, c, d]);
        }
        #[allow(unreachable_code)]
        self.map(m::sqrt)
    }
    #[inline(always)]
    pub(crate) fn max(self, o: R) -> R {
        self.zip(o, Real::max)
    }
    #[inline(always)]
    pub(crate) fn abs(self) -> R {
        self.map(Real::abs)
    }
    /// Per lane `self < o`.
    #[inline(always)]
    pub(crate) fn lt(self, o: R) -> [bool; LANES] {
        core::array::from_fn(|k| self.0[k] < o.0[k])
    }
    /// Per lane `self >= o`.
    #[inline(always)]
    pub(crate) fn ge(self, o: R) -> [bool; LANES] {
        core::array::from_fn(|k| self.0[k] >= o.0[k])
    }
    /// Per lane `if mask { a } else { b }`.
    #[inline(always)]
    pub(crate) fn select(mask: [bool; LANES], a: R, b: R) -> R {
        R(core::array::from_fn(
            |k| if mask[k] { a.0[k] } else { b.0[k] },
        ))
    }
}

macro_rules! lane_op {
    ($trait:ident, $f:ident, $op:tt) => {
        impl $trait for R {
            type Output = R;
            #[inline(always)]
            fn $f(self, o: R) -> R {
                self.zip(o, |a, b| a $op b)
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);

impl Neg for R {
    type Output = R;
    #[inline(always)]
    fn neg(self) -> R {
        self.map(|a| -a)
    }
}

/// A 3-vector per lane (glam's `Vec3` formulas).
#[derive(Clone, Copy, Debug)]
pub(crate) struct V {
    pub(crate) x: R,
    pub(crate) y: R,
    pub(crate) z: R,
}

impl V {
    #[inline(always)]
    pub(crate) fn new(x: R, y: R, z: R) -> V {
        V { x, y, z }
    }
    #[inline(always)]
    pub(crate) fn splat(v: Vec3) -> V {
        V::new(R::splat(v.x), R::splat(v.y), R::splat(v.z))
    }
    #[inline(always)]
    pub(crate) fn gather(f: impl Fn(usize) -> Vec3) -> V {
        let vs: [Vec3; LANES] = core::array::from_fn(f);
        V::new(
            R(core::array::from_fn(|k| vs[k].x)),
            R(core::array::from_fn(|k| vs[k].y)),
            R(core::array::from_fn(|k| vs[k].z)),
        )
    }
    #[inline(always)]
    pub(crate) fn lane(&self, k: usize) -> Vec3 {
        Vec3::new(self.x.0[k], self.y.0[k], self.z.0[k])
    }
    #[inline(always)]
    pub(crate) fn dot(self, o: V) -> R {
        (self.x * o.x) + (self.y * o.y) + (self.z * o.z)
    }
    #[inline(always)]
    pub(crate) fn cross(self, o: V) -> V {
        V::new(
            self.y * o.z - o.y * self.z,
            self.z * o.x - o.z * self.x,
            self.x * o.y - o.x * self.y,
        )
    }
    #[inline(always)]
    pub(crate) fn scale(self, s: R) -> V {
        V::new(self.x * s, self.y * s, self.z * s)
    }
    #[inline(always)]
    pub(crate) fn select(mask: [bool; LANES], a: V, b: V) -> V {
        V::new(
            R::select(mask, a.x, b.x),
            R::select(mask, a.y, b.y),
            R::select(mask, a.z, b.z),
        )
    }
}

impl Add for V {
    type Output = V;
    #[inline(always)]
    fn add(self, o: V) -> V {
        V::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl Sub for V {
    type Output = V;
    #[inline(always)]
    fn sub(self, o: V) -> V {
        V::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl Neg for V {
    type Output = V;
    #[inline(always)]
    fn neg(self) -> V {
        V::new(-self.x, -self.y, -self.z)
    }
}

/// A quaternion per lane (glam's `Quat` formulas).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Q {
    pub(crate) x: R,
    pub(crate) y: R,
    pub(crate) z: R,
    pub(crate) w: R,
}

impl Q {
    #[inline(always)]
    pub(crate) fn gather(f: impl Fn(usize) -> Quat) -> Q {
        let qs: [Quat; LANES] = core::array::from_fn(f);
        Q {
            x: R(core::array::from_fn(|k| qs[k].x)),
            y: R(core::array::from_fn(|k| qs[k].y)),
            z: R(core::array::from_fn(|k| qs[k].z)),
            w: R(core::array::from_fn(|k| qs[k].w)),
        }
    }
    #[inline(always)]
    pub(crate) fn mul(self, o: Q) -> Q {
        let (x0, y0, z0, w0) = (self.x, self.y, self.z, self.w);
        let (x1, y1, z1, w1) = (o.x, o.y, o.z, o.w);
        Q {
            x: w0 * x1 + x0 * w1 + y0 * z1 - z0 * y1,
            y: w0 * y1 - x0 * z1 + y0 * w1 + z0 * x1,
            z: w0 * z1 + x0 * y1 - y0 * x1 + z0 * w1,
            w: w0 * w1 - x0 * x1 - y0 * y1 - z0 * z1,
        }
    }
    #[inline(always)]
    pub(crate) fn dot(self, o: Q) -> R {
        (self.x * o.x) + (self.y * o.y) + (self.z * o.z) + (self.w * o.w)
    }
    #[inline(always)]
    pub(crate) fn conjugate(self) -> Q {
        Q {
            x: -self.x,
            y: -self.y,
            z: -self.z,
            w: self.w,
        }
    }
    /// `glam`'s `normalize`: times `1 / sqrt(dot)`.
    #[inline(always)]
    pub(crate) fn normalize(self) -> Q {
        let s = R::splat(1.0).div(self.dot(self).sqrt());
        Q {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
            w: self.w * s,
        }
    }
    #[inline(always)]
    pub(crate) fn select(mask: [bool; LANES], a: Q, b: Q) -> Q {
        Q {
            x: R::select(mask, a.x, b.x),
            y: R::select(mask, a.y, b.y),
            z: R::select(mask, a.z, b.z),
            w: R::select(mask, a.w, b.w),
        }
    }
}

impl Add for Q {
    type Output = Q;
    #[inline(always)]
    fn add(self, o: Q) -> Q {
        Q {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
            w: self.w + o.w,
        }
    }
}

impl Neg for Q {
    type Output = Q;
    #[inline(always)]
    fn neg(self) -> Q {
        Q {
            x: -self.x,
            y: -self.y,
            z: -self.z,
            w: -self.w,
        }
    }
}

/// A rotation matrix per lane, by columns (glam's `Mat3::from_quat` and products).
#[derive(Clone, Copy, Debug)]
pub(crate) struct M {
    pub(crate) x_axis: V,
    pub(crate) y_axis: V,
    pub(crate) z_axis: V,
}

impl M {
    #[inline(always)]
    pub(crate) fn from_quat(q: Q) -> M {
        let x2 = q.x + q.x;
        let y2 = q.y + q.y;
        let z2 = q.z + q.z;
        let xx = q.x * x2;
        let xy = q.x * y2;
        let xz = q.x * z2;
        let yy = q.y * y2;
        let yz = q.y * z2;
        let zz = q.z * z2;
        let wx = q.w * x2;
        let wy = q.w * y2;
        let wz = q.w * z2;
        let one = R::splat(1.0);
        M {
            x_axis: V::new(one - (yy + zz), xy + wz, xz - wy),
            y_axis: V::new(xy - wz, one - (xx + zz), yz + wx),
            z_axis: V::new(xz + wy, yz - wx, one - (xx + yy)),
        }
    }
    /// `self · v`.
    #[inline(always)]
    pub(crate) fn mul(&self, v: V) -> V {
        let mut res = self.x_axis.scale(v.x);
        res = res + self.y_axis.scale(v.y);
        res + self.z_axis.scale(v.z)
    }
    /// `selfᵀ · v` (glam's `transpose() * v`: each component is a column's dot product).
    #[inline(always)]
    pub(crate) fn mul_transpose(&self, v: V) -> V {
        V::new(self.x_axis.dot(v), self.y_axis.dot(v), self.z_axis.dot(v))
    }
}
