//! 3-vectors, quaternions and rotation matrices over any [`Num`], with the formulas written
//! out once (so the scalar and the lane instantiation do the same operations).

use super::{Lanes, Num, LANES};
use crate::real::{Quat, Real, Vec3};
use core::ops::{Add, Neg, Sub};

/// A 3-vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V3<T> {
    /// x.
    pub x: T,
    /// y.
    pub y: T,
    /// z.
    pub z: T,
}

impl<T: Num> V3<T> {
    /// A vector from its components.
    #[inline(always)]
    pub fn new(x: T, y: T, z: T) -> Self {
        V3 { x, y, z }
    }
    /// The zero vector.
    #[inline(always)]
    pub fn zero() -> Self {
        let z = T::splat(0.0);
        V3::new(z, z, z)
    }
    /// Dot product.
    #[inline(always)]
    pub fn dot(self, o: Self) -> T {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// Cross product.
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        V3::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }
    /// Times a scalar.
    #[inline(always)]
    pub fn scale(self, s: T) -> Self {
        V3::new(self.x * s, self.y * s, self.z * s)
    }
    /// Lane-wise choice.
    #[inline(always)]
    pub fn select(mask: T::Mask, a: Self, b: Self) -> Self {
        V3::new(
            T::select(mask, a.x, b.x),
            T::select(mask, a.y, b.y),
            T::select(mask, a.z, b.z),
        )
    }
}

impl<T: Num> Add for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        V3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}
impl<T: Num> Sub for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        V3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}
impl<T: Num> Neg for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        V3::new(-self.x, -self.y, -self.z)
    }
}

impl V3<Real> {
    /// From an array.
    #[inline(always)]
    pub fn from_array(a: [Real; 3]) -> Self {
        V3::new(a[0], a[1], a[2])
    }
    /// From a glam vector.
    #[inline(always)]
    pub fn from_vec(v: Vec3) -> Self {
        V3::new(v.x, v.y, v.z)
    }
    /// To a glam vector.
    #[inline(always)]
    pub fn vec(self) -> Vec3 {
        Vec3::new(self.x, self.y, self.z)
    }
}

impl V3<Lanes> {
    /// Lanes of vectors.
    #[inline(always)]
    pub fn gather(f: impl Fn(usize) -> V3<Real>) -> Self {
        let vs: [V3<Real>; LANES] = [f(0), f(1), f(2), f(3)];
        V3::new(
            Lanes::from_fn(|k| vs[k].x),
            Lanes::from_fn(|k| vs[k].y),
            Lanes::from_fn(|k| vs[k].z),
        )
    }
    /// Lane `k`.
    #[inline(always)]
    pub fn lane(&self, k: usize) -> V3<Real> {
        V3::new(self.x.0[k], self.y.0[k], self.z.0[k])
    }
}

/// A quaternion `(x, y, z; w)`, Hamilton's product.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Q4<T> {
    /// Vector part x.
    pub x: T,
    /// Vector part y.
    pub y: T,
    /// Vector part z.
    pub z: T,
    /// Scalar part.
    pub w: T,
}

impl<T: Num> Q4<T> {
    /// A quaternion from its components.
    #[inline(always)]
    pub fn new(x: T, y: T, z: T, w: T) -> Self {
        Q4 { x, y, z, w }
    }
    /// From a vector part and a scalar part.
    #[inline(always)]
    pub fn from_parts(v: V3<T>, w: T) -> Self {
        Q4::new(v.x, v.y, v.z, w)
    }
    /// The vector part.
    #[inline(always)]
    pub fn vector(self) -> V3<T> {
        V3::new(self.x, self.y, self.z)
    }
    /// Hamilton product `self ⊗ o`.
    #[inline(always)]
    pub fn times(self, o: Self) -> Self {
        let (x0, y0, z0, w0) = (self.x, self.y, self.z, self.w);
        let (x1, y1, z1, w1) = (o.x, o.y, o.z, o.w);
        Q4::new(
            w0 * x1 + x0 * w1 + y0 * z1 - z0 * y1,
            w0 * y1 - x0 * z1 + y0 * w1 + z0 * x1,
            w0 * z1 + x0 * y1 - y0 * x1 + z0 * w1,
            w0 * w1 - x0 * x1 - y0 * y1 - z0 * z1,
        )
    }
    /// `conj(self) ⊗ o`, without forming the conjugate.
    #[inline(always)]
    pub fn conj_mul(self, o: Self) -> Self {
        let (x0, y0, z0, w0) = (self.x, self.y, self.z, self.w);
        let (x1, y1, z1, w1) = (o.x, o.y, o.z, o.w);
        Q4::new(
            w0 * x1 - x0 * w1 - y0 * z1 + z0 * y1,
            w0 * y1 + x0 * z1 - y0 * w1 - z0 * x1,
            w0 * z1 - x0 * y1 + y0 * x1 - z0 * w1,
            w0 * w1 + x0 * x1 + y0 * y1 + z0 * z1,
        )
    }
    /// Squared norm.
    #[inline(always)]
    pub fn norm2(self) -> T {
        self.x * self.x + self.y * self.y + self.z * self.z + self.w * self.w
    }
    /// Times a scalar.
    #[inline(always)]
    pub fn scale(self, s: T) -> Self {
        Q4::new(self.x * s, self.y * s, self.z * s, self.w * s)
    }
    /// `R(q)ᵀ·v` for a unit quaternion: `v` expressed in the frame `q` (the rotation by the
    /// conjugate), as `v + w·t + t × u` with `u` the vector part and `t = 2·v × u`.
    #[inline(always)]
    pub fn rotate_inv(self, v: V3<T>) -> V3<T> {
        let u = self.vector();
        let t = v.cross(u);
        let t = t + t;
        v + t.scale(self.w) + t.cross(u)
    }
    /// `R(q)·v` for a unit quaternion, as `v + w·t + u × t` with `t = 2·u × v`.
    #[inline(always)]
    pub fn rotate(self, v: V3<T>) -> V3<T> {
        let u = self.vector();
        let t = u.cross(v);
        let t = t + t;
        v + t.scale(self.w) + u.cross(t)
    }
    /// Lane-wise choice.
    #[inline(always)]
    pub fn select(mask: T::Mask, a: Self, b: Self) -> Self {
        Q4::new(
            T::select(mask, a.x, b.x),
            T::select(mask, a.y, b.y),
            T::select(mask, a.z, b.z),
            T::select(mask, a.w, b.w),
        )
    }
}

impl<T: Num> Neg for Q4<T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Q4::new(-self.x, -self.y, -self.z, -self.w)
    }
}

impl Q4<Real> {
    /// From a glam quaternion.
    #[inline(always)]
    pub fn from_quat(q: Quat) -> Self {
        Q4::new(q.x, q.y, q.z, q.w)
    }
    /// To a glam quaternion.
    #[inline(always)]
    pub fn quat(self) -> Quat {
        Quat::from_xyzw(self.x, self.y, self.z, self.w)
    }
}

impl Q4<Lanes> {
    /// Lanes of quaternions.
    #[inline(always)]
    pub fn gather(f: impl Fn(usize) -> Q4<Real>) -> Self {
        let qs: [Q4<Real>; LANES] = [f(0), f(1), f(2), f(3)];
        Q4::new(
            Lanes::from_fn(|k| qs[k].x),
            Lanes::from_fn(|k| qs[k].y),
            Lanes::from_fn(|k| qs[k].z),
            Lanes::from_fn(|k| qs[k].w),
        )
    }
    /// Lane `k`.
    #[inline(always)]
    pub fn lane(&self, k: usize) -> Q4<Real> {
        Q4::new(self.x.0[k], self.y.0[k], self.z.0[k], self.w.0[k])
    }
}

/// A rotation matrix by its columns (the images of the frame's x, y and z axes).
#[derive(Clone, Copy, Debug)]
pub struct M3<T> {
    /// First column.
    pub x: V3<T>,
    /// Second column.
    pub y: V3<T>,
    /// Third column.
    pub z: V3<T>,
}

impl<T: Num> M3<T> {
    /// The rotation matrix of a unit quaternion.
    #[inline(always)]
    pub fn from_quat(q: Q4<T>) -> Self {
        let (x2, y2, z2) = (q.x + q.x, q.y + q.y, q.z + q.z);
        let (xx, xy, xz) = (q.x * x2, q.x * y2, q.x * z2);
        let (yy, yz, zz) = (q.y * y2, q.y * z2, q.z * z2);
        let (wx, wy, wz) = (q.w * x2, q.w * y2, q.w * z2);
        let one = T::splat(1.0);
        M3 {
            x: V3::new(one - (yy + zz), xy + wz, xz - wy),
            y: V3::new(xy - wz, one - (xx + zz), yz + wx),
            z: V3::new(xz + wy, yz - wx, one - (xx + yy)),
        }
    }
    /// `M·v` (local to world).
    #[inline(always)]
    pub fn mul(&self, v: V3<T>) -> V3<T> {
        self.x.scale(v.x) + self.y.scale(v.y) + self.z.scale(v.z)
    }
    /// `Mᵀ·v` (world to local).
    #[inline(always)]
    pub fn mul_transpose(&self, v: V3<T>) -> V3<T> {
        V3::new(self.x.dot(v), self.y.dot(v), self.z.dot(v))
    }
}
