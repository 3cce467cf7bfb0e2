//! The numbers the step's kernels are written over: one value ([`Real`]) or four values side
//! by side ([`Lanes`]), behind one small trait ([`Num`]), with the 3-vectors, quaternions and
//! rotation matrices built on it ([`V3`], [`Q4`], [`M3`]).
//!
//! A kernel (the beam law, node drift) is written once, generic over `T: Num`. Instantiated
//! with `Real` it is the scalar code that runs on the firmware and for single items; with
//! `Lanes` it processes four independent items at once, and the compiler packs the lanes into
//! SIMD registers. Every `Lanes` operation is the scalar IEEE operation applied lane by lane
//! (no fused multiply–add, no reordering), so each lane's result is bit for bit the scalar
//! instantiation's: the two paths cannot drift apart, because they are the same source.

#[cfg(all(feature = "std", target_arch = "x86_64", not(feature = "f32")))]
pub(crate) mod avx;
mod lanes;
mod vec;

pub use lanes::{lane, Lanes, Mask, LANES};

/// Four lanes in some representation: an array ([`Lanes`]) or a SIMD register (the AVX2
/// build's `avx::Avx4`), with the same operations and the same bits.
pub trait Wide: Num {
    /// From four values.
    fn from_array(a: [Real; LANES]) -> Self;
    /// To four values.
    fn to_array(self) -> [Real; LANES];
    /// Lane `k` of a mask.
    fn mask_lane(m: Self::Mask, k: usize) -> bool;
    /// True if the mask is set in every lane.
    fn all(m: Self::Mask) -> bool;
    /// Four scattered values.
    fn set(a: Real, b: Real, c: Real, d: Real) -> Self;
    /// Lanes `r..4` of `lo` followed by lanes `0..r` of `hi` (four consecutive items that
    /// straddle two groups), `r < 4`.
    fn window(lo: &[Real; LANES], hi: &[Real; LANES], r: usize) -> Self;
    /// `self` with lane 3 replaced by `x`.
    fn with_last(self, x: Real) -> Self;
}

impl Wide for Lanes {
    #[inline(always)]
    fn from_array(a: [Real; LANES]) -> Self {
        Lanes(a)
    }
    #[inline(always)]
    fn to_array(self) -> [Real; LANES] {
        self.0
    }
    #[inline(always)]
    fn mask_lane(m: Mask, k: usize) -> bool {
        m[k] != 0
    }
    #[inline(always)]
    fn all(m: Mask) -> bool {
        (m[0] & m[1] & m[2] & m[3]) != 0
    }
    #[inline(always)]
    fn set(a: Real, b: Real, c: Real, d: Real) -> Self {
        Lanes([a, b, c, d])
    }
    #[inline(always)]
    fn window(a: &[Real; LANES], b: &[Real; LANES], r: usize) -> Self {
        Lanes(match r {
            0 => *a,
            1 => [a[1], a[2], a[3], b[0]],
            2 => [a[2], a[3], b[0], b[1]],
            _ => [a[3], b[0], b[1], b[2]],
        })
    }
    #[inline(always)]
    fn with_last(self, x: Real) -> Self {
        let a = self.0;
        Lanes([a[0], a[1], a[2], x])
    }
}
pub use vec::{M3, Q4, V3};

use crate::real::{m, Real};
use core::ops::{Add, Div, Mul, Neg, Sub};

/// A number of the kernels: IEEE arithmetic, square root, comparisons and selection.
pub trait Num:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The result of a comparison (`bool` per lane).
    type Mask: Copy;
    /// The same value in every lane.
    fn splat(x: Real) -> Self;
    /// IEEE square root (correctly rounded on every target).
    fn sqrt(self) -> Self;
    /// `self < o`.
    fn lt(self, o: Self) -> Self::Mask;
    /// `self <= o`.
    fn le(self, o: Self) -> Self::Mask;
    /// `if mask { a } else { b }`.
    fn select(mask: Self::Mask, a: Self, b: Self) -> Self;
    /// True if the mask is set in any lane.
    fn any(mask: Self::Mask) -> bool;
    /// True if the mask is set in every lane.
    fn all_of(mask: Self::Mask) -> bool;
    /// Lane-wise `a || b`.
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Lane-wise `a && b`.
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// The larger: `if self < o { o } else { self }` (so a NaN `o` gives `self`, a NaN
    /// `self` gives NaN; the same rule in every instantiation).
    fn max(self, o: Self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
}

impl Num for Real {
    type Mask = bool;
    #[inline(always)]
    fn splat(x: Real) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        m::sqrt(self)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn select(mask: bool, a: Self, b: Self) -> Self {
        if mask {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn any(mask: bool) -> bool {
        mask
    }
    #[inline(always)]
    fn all_of(mask: bool) -> bool {
        mask
    }
    #[inline(always)]
    fn or(a: bool, b: bool) -> bool {
        a || b
    }
    #[inline(always)]
    fn and(a: bool, b: bool) -> bool {
        a && b
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        if self < o {
            o
        } else {
            self
        }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Real::abs(self)
    }
}
