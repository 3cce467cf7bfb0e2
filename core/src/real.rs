//! The scalar and vector types of the solver, chosen once by the `f32` feature.
//!
//! Every file of the core spells `Real`, `Vec3` and `Quat` and calls transcendental functions
//! through [`m`], never through inherent float methods: those would use the platform's libm
//! (glibc differs from `libm` on a few percent of inputs), and determinism across targets
//! requires the same `libm` everywhere.

#[cfg(not(feature = "f32"))]
mod types {
    /// Scalar type of the solver (f64 build).
    pub type Real = f64;
    /// 3-vector of [`Real`].
    pub type Vec3 = glam::DVec3;
    /// Unit quaternion of [`Real`].
    pub type Quat = glam::DQuat;
    /// 3×3 matrix of [`Real`].
    pub type Mat3 = glam::DMat3;
    /// Name of the precision, as printed in digests and reports.
    pub const PRECISION: &str = "f64";
}

#[cfg(feature = "f32")]
mod types {
    /// Scalar type of the solver (f32 build).
    pub type Real = f32;
    /// 3-vector of [`Real`].
    pub type Vec3 = glam::Vec3;
    /// Unit quaternion of [`Real`].
    pub type Quat = glam::Quat;
    /// 3×3 matrix of [`Real`].
    pub type Mat3 = glam::Mat3;
    /// Name of the precision, as printed in digests and reports.
    pub const PRECISION: &str = "f32";
}

pub use types::*;

/// Pi in the solver's precision.
#[cfg(not(feature = "f32"))]
pub const PI: Real = core::f64::consts::PI;
/// Pi in the solver's precision.
#[cfg(feature = "f32")]
pub const PI: Real = core::f32::consts::PI;

/// Machine epsilon of [`Real`].
pub const EPS: Real = Real::EPSILON;

/// Transcendental functions from `libm`, in the solver's precision.
pub mod m {
    use super::Real;

    #[cfg(not(feature = "f32"))]
    mod imp {
        pub use libm::{acos, asin, atan2, ceil, cos, exp, floor, log, pow, sin, sqrt};
    }
    #[cfg(feature = "f32")]
    mod imp {
        pub use libm::{
            acosf as acos, asinf as asin, atan2f as atan2, ceilf as ceil, cosf as cos, expf as exp,
            floorf as floor, logf as log, powf as pow, sinf as sin, sqrtf as sqrt,
        };
    }

    /// Square root (IEEE exact, same on every target). On x86-64 in f64 it is the SSE2
    /// instruction by its intrinsic ([`super::x86::sqrt`]); `libm` issues the same
    /// instruction, but from inline assembly, which the optimiser can neither schedule
    /// around nor pair into two-lane square roots.
    #[inline]
    pub fn sqrt(x: Real) -> Real {
        #[cfg(all(target_arch = "x86_64", target_feature = "sse2", not(feature = "f32")))]
        return super::x86::sqrt(x);
        #[allow(unreachable_code)]
        imp::sqrt(x)
    }
    /// Sine.
    #[inline]
    pub fn sin(x: Real) -> Real {
        imp::sin(x)
    }
    /// Cosine.
    #[inline]
    pub fn cos(x: Real) -> Real {
        imp::cos(x)
    }
    /// Two-argument arctangent.
    #[inline]
    pub fn atan2(y: Real, x: Real) -> Real {
        imp::atan2(y, x)
    }
    /// Arc cosine.
    #[inline]
    pub fn acos(x: Real) -> Real {
        imp::acos(x)
    }
    /// Arc sine.
    #[inline]
    pub fn asin(x: Real) -> Real {
        imp::asin(x)
    }
    /// Natural exponential.
    #[inline]
    pub fn exp(x: Real) -> Real {
        imp::exp(x)
    }
    /// Natural logarithm.
    #[inline]
    pub fn ln(x: Real) -> Real {
        imp::log(x)
    }
    /// Ceiling of a non-negative value.
    #[inline]
    pub fn ceil_pos(x: Real) -> Real {
        imp::ceil(x)
    }
    /// The cell index `⌊x⌋` of a coordinate, saturated to the `i32` range (NaN: 0).
    #[inline]
    pub fn floor_clamped(x: Real) -> i32 {
        imp::floor(x) as i32
    }
    /// Power `x^y`.
    #[inline]
    pub fn pow(x: Real, y: Real) -> Real {
        imp::pow(x, y)
    }
}

/// Square roots by the SSE2 instructions (x86-64, f64): the IEEE square root, correctly
/// rounded, so the bits are those of `libm::sqrt` and of every other target's.
#[cfg(all(target_arch = "x86_64", target_feature = "sse2", not(feature = "f32")))]
#[allow(unsafe_code)]
pub(crate) mod x86 {
    use core::arch::x86_64::{_mm_cvtsd_f64, _mm_set_sd, _mm_sqrt_sd};

    /// `√x`.
    #[inline(always)]
    pub fn sqrt(x: f64) -> f64 {
        // SAFETY: these intrinsics are `unsafe` only because the processor might lack SSE2;
        // this module is compiled only when `target_feature = "sse2"` is enabled for the whole
        // build (it is part of the x86-64 baseline), so every processor the code runs on has
        // it. They take and return values, no pointers.
        unsafe {
            let v = _mm_set_sd(x);
            _mm_cvtsd_f64(_mm_sqrt_sd(v, v))
        }
    }
}

#[cfg(all(
    test,
    target_arch = "x86_64",
    target_feature = "sse2",
    not(feature = "f32")
))]
mod x86_tests {
    /// The intrinsics give `libm::sqrt`'s bits on normal, subnormal, huge, zero, negative,
    /// infinite and NaN inputs.
    #[test]
    fn sse2_square_roots_are_libm_square_roots() {
        let mut seed: u64 = 7;
        let mut inputs = [
            0.0,
            -0.0,
            1.0,
            2.0,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            -1.0,
        ]
        .to_vec();
        inputs.extend([f64::INFINITY, f64::NEG_INFINITY, f64::NAN]);
        for _ in 0..100_000 {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            inputs.push(f64::from_bits(seed >> 1)); // any non-negative bit pattern
        }
        // NaN payloads may differ between instructions; any NaN matches a NaN.
        let same = |g: f64, w: f64| g.to_bits() == w.to_bits() || (g.is_nan() && w.is_nan());
        for a in inputs {
            assert!(same(super::x86::sqrt(a), libm::sqrt(a)), "sqrt({a:e})");
        }
    }
}

/// Converts an `f64` literal or parameter into [`Real`] (a no-op in the f64 build).
#[inline]
pub const fn r(x: f64) -> Real {
    x as Real
}
