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
        pub use libm::{acos, asin, atan2, ceil, cos, exp, log, pow, sin, sqrt};
    }
    #[cfg(feature = "f32")]
    mod imp {
        pub use libm::{
            acosf as acos, asinf as asin, atan2f as atan2, ceilf as ceil, cosf as cos, expf as exp,
            logf as log, powf as pow, sinf as sin, sqrtf as sqrt,
        };
    }

    /// Square root (IEEE exact, same on every target).
    #[inline]
    pub fn sqrt(x: Real) -> Real {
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
    /// Power `x^y`.
    #[inline]
    pub fn pow(x: Real, y: Real) -> Real {
        imp::pow(x, y)
    }
}

/// Converts an `f64` literal or parameter into [`Real`] (a no-op in the f64 build).
#[inline]
pub const fn r(x: f64) -> Real {
    x as Real
}
