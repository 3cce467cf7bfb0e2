//! Four f64 lanes in one AVX register, for the AVX2 build of the step's stages
//! ([`crate::simd`]): the same operations as [`super::Lanes`], lane by lane, so the same bits,
//! but spelt as AVX instructions, so that the compiler cannot split the lanes over
//! narrower registers or mix them with a vector's components.
//!
//! Safety: every operation here is an AVX instruction. [`Avx4`] is crate-private and is
//! instantiated only inside the `#[target_feature(enable = "avx2")]` builds that
//! [`crate::simd`] runs after `std`'s run-time detection found AVX2 (`bond::lanes`,
//! `world::step`, `world::nodepass`), so whenever one of these blocks runs, the processor has
//! the instructions; the blocks take and return register values only, no pointers but the
//! arrays they load from and store to, which are references to four valid values.
#![allow(unsafe_code)]

use super::{Num, Wide, LANES};
use core::arch::x86_64::*;
use core::ops::{Add, Div, Mul, Neg, Sub};

/// Four f64 lanes in an AVX register.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx4(__m256d);

macro_rules! op {
    ($trait:ident, $f:ident, $intr:ident) => {
        impl $trait for Avx4 {
            type Output = Avx4;
            #[inline(always)]
            fn $f(self, o: Avx4) -> Avx4 {
                // SAFETY: see the module doc (AVX is present where Avx4 is used).
                Avx4(unsafe { $intr(self.0, o.0) })
            }
        }
    };
}
op!(Add, add, _mm256_add_pd);
op!(Sub, sub, _mm256_sub_pd);
op!(Mul, mul, _mm256_mul_pd);
op!(Div, div, _mm256_div_pd);

impl Neg for Avx4 {
    type Output = Avx4;
    #[inline(always)]
    fn neg(self) -> Avx4 {
        // SAFETY: see the module doc. Flips the sign bit, as scalar negation does.
        Avx4(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
    }
}

impl Num for Avx4 {
    type Mask = __m256d;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        // SAFETY: see the module doc.
        Avx4(unsafe { _mm256_set1_pd(x) })
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        // SAFETY: see the module doc. IEEE square root, correctly rounded, as `sqrtsd`.
        Avx4(unsafe { _mm256_sqrt_pd(self.0) })
    }
    #[inline(always)]
    fn lt(self, o: Self) -> __m256d {
        // SAFETY: see the module doc. Ordered, non-signalling: false with a NaN, as `<`.
        unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, o.0) }
    }
    #[inline(always)]
    fn le(self, o: Self) -> __m256d {
        // SAFETY: see the module doc.
        unsafe { _mm256_cmp_pd::<_CMP_LE_OQ>(self.0, o.0) }
    }
    #[inline(always)]
    fn select(mask: __m256d, a: Self, b: Self) -> Self {
        // SAFETY: see the module doc. Takes `a` where the mask's sign bit is set (the
        // compares set all bits or none).
        Avx4(unsafe { _mm256_blendv_pd(b.0, a.0, mask) })
    }
    #[inline(always)]
    fn any(mask: __m256d) -> bool {
        // SAFETY: see the module doc.
        unsafe { _mm256_movemask_pd(mask) != 0 }
    }
    #[inline(always)]
    fn all_of(mask: __m256d) -> bool {
        // SAFETY: see the module doc.
        unsafe { _mm256_movemask_pd(mask) == 0b1111 }
    }
    #[inline(always)]
    fn or(a: __m256d, b: __m256d) -> __m256d {
        // SAFETY: see the module doc.
        unsafe { _mm256_or_pd(a, b) }
    }
    #[inline(always)]
    fn and(a: __m256d, b: __m256d) -> __m256d {
        // SAFETY: see the module doc.
        unsafe { _mm256_and_pd(a, b) }
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        Self::select(self.lt(o), o, self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        // SAFETY: see the module doc. Clears the sign bit, as `f64::abs`.
        Avx4(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
    }
}

impl Wide for Avx4 {
    #[inline(always)]
    fn from_array(a: [f64; LANES]) -> Self {
        // SAFETY: see the module doc; `a` is four valid f64 (unaligned load).
        Avx4(unsafe { _mm256_loadu_pd(a.as_ptr()) })
    }
    #[inline(always)]
    fn to_array(self) -> [f64; LANES] {
        let mut out = [0.0; LANES];
        // SAFETY: see the module doc; `out` has room for four f64 (unaligned store).
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0) };
        out
    }
    #[inline(always)]
    fn all(m: __m256d) -> bool {
        // SAFETY: see the module doc.
        unsafe { _mm256_movemask_pd(m) == 0b1111 }
    }
    #[inline(always)]
    fn set(a: f64, b: f64, c: f64, d: f64) -> Self {
        // SAFETY: see the module doc.
        Avx4(unsafe { _mm256_set_pd(d, c, b, a) })
    }
    #[inline(always)]
    fn window(lo: &[f64; LANES], hi: &[f64; LANES], r: usize) -> Self {
        // SAFETY: see the module doc; `lo` and `hi` are four valid f64 each. Blend the low
        // `r` lanes of `hi` into `lo`, then rotate the lanes down by `r`.
        unsafe {
            let (a, b) = (_mm256_loadu_pd(lo.as_ptr()), _mm256_loadu_pd(hi.as_ptr()));
            Avx4(match r {
                0 => a,
                1 => _mm256_permute4x64_pd::<0b00_11_10_01>(_mm256_blend_pd::<0b0001>(a, b)),
                2 => _mm256_permute4x64_pd::<0b01_00_11_10>(_mm256_blend_pd::<0b0011>(a, b)),
                _ => _mm256_permute4x64_pd::<0b10_01_00_11>(_mm256_blend_pd::<0b0111>(a, b)),
            })
        }
    }
    #[inline(always)]
    fn with_last(self, x: f64) -> Self {
        // SAFETY: see the module doc.
        Avx4(unsafe { _mm256_blend_pd::<0b1000>(self.0, _mm256_set1_pd(x)) })
    }
    #[inline(always)]
    fn mask_lane(m: __m256d, k: usize) -> bool {
        // SAFETY: see the module doc.
        unsafe { _mm256_movemask_pd(m) >> k & 1 == 1 }
    }
}
