//! Four values side by side: every operation is the scalar one, lane by lane.

use super::Num;
use crate::real::{m, Real};
use core::ops::{Add, Div, Mul, Neg, Sub};

/// Items per group of a lane kernel (the lane operations are written out for four).
pub const LANES: usize = 4;

/// One value per lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lanes(pub [Real; LANES]);

/// `[f(0), f(1), f(2), f(3)]`, written out (no loop for the optimiser to unroll).
macro_rules! each {
    ($k:ident => $e:expr) => {{
        let f = |$k: usize| $e;
        [f(0), f(1), f(2), f(3)]
    }};
}

impl Lanes {
    /// Lanes from a function of the lane index.
    #[inline(always)]
    pub fn from_fn(f: impl Fn(usize) -> Real) -> Lanes {
        Lanes(each!(k => f(k)))
    }
    /// Four consecutive values of `s` from `at`.
    #[inline(always)]
    pub fn load(s: &[Real], at: usize) -> Lanes {
        let v = &s[at..at + LANES];
        Lanes([v[0], v[1], v[2], v[3]])
    }
    /// Writes the lanes to four consecutive values of `s` from `at`.
    #[inline(always)]
    pub fn store(self, s: &mut [Real], at: usize) {
        let v = &mut s[at..at + LANES];
        v[0] = self.0[0];
        v[1] = self.0[1];
        v[2] = self.0[2];
        v[3] = self.0[3];
    }
    #[inline(always)]
    fn map(self, f: impl Fn(Real) -> Real) -> Lanes {
        let a = self.0;
        Lanes(each!(k => f(a[k])))
    }
}

macro_rules! lane_op {
    ($trait:ident, $f:ident, $op:tt) => {
        impl $trait for Lanes {
            type Output = Lanes;
            #[inline(always)]
            fn $f(self, o: Lanes) -> Lanes {
                let (a, b) = (self.0, o.0);
                Lanes([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl Neg for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn neg(self) -> Lanes {
        let a = self.0;
        Lanes([-a[0], -a[1], -a[2], -a[3]])
    }
}

/// A lane mask: all bits set where true, clear where false (what SIMD compares produce, so
/// that selections are bitwise blends).
pub type Mask = [u64; LANES];

impl Num for Lanes {
    type Mask = Mask;
    #[inline(always)]
    fn splat(x: Real) -> Self {
        Lanes([x; LANES])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(m::sqrt)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> Mask {
        let (a, b) = (self.0, o.0);
        each!(k => if a[k] < b[k] { u64::MAX } else { 0 })
    }
    #[inline(always)]
    fn le(self, o: Self) -> Mask {
        let (a, b) = (self.0, o.0);
        each!(k => if a[k] <= b[k] { u64::MAX } else { 0 })
    }
    #[inline(always)]
    fn select(mask: Mask, a: Self, b: Self) -> Self {
        let (a, b) = (a.0, b.0);
        Lanes(each!(k => from_bits((bits(a[k]) & mask[k]) | (bits(b[k]) & !mask[k]))))
    }
    #[inline(always)]
    fn any(mask: Mask) -> bool {
        (mask[0] | mask[1] | mask[2] | mask[3]) != 0
    }
    #[inline(always)]
    fn all_of(mask: Mask) -> bool {
        (mask[0] & mask[1] & mask[2] & mask[3]) != 0
    }
    #[inline(always)]
    fn or(a: Mask, b: Mask) -> Mask {
        each!(k => a[k] | b[k])
    }
    #[inline(always)]
    fn and(a: Mask, b: Mask) -> Mask {
        each!(k => a[k] & b[k])
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        Self::select(self.lt(o), o, self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(Real::abs)
    }
}

/// The bits of a value, widened to 64 (f32 lanes use the low half).
#[inline(always)]
#[allow(clippy::useless_conversion)] // a widening in the f32 build
fn bits(x: Real) -> u64 {
    u64::from(x.to_bits())
}

/// The value of the low bits of `b`.
#[inline(always)]
fn from_bits(b: u64) -> Real {
    #[cfg(not(feature = "f32"))]
    return Real::from_bits(b);
    #[cfg(feature = "f32")]
    return Real::from_bits(b as u32);
}

/// Lane `k` of a mask.
#[inline(always)]
pub fn lane(mask: Mask, k: usize) -> bool {
    mask[k] != 0
}
