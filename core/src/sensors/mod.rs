//! Instrument models: what a real test barrier's instruments would have recorded.
//!
//! Each model is fed the *true* physical quantity at every solver step and emits wire frames
//! ([`crate::wire::Sample`], [`crate::wire::CameraFrame`]) at its own rate, through a callback,
//! so that the run loop can stream, buffer or discard them without allocating (the same
//! source builds as two crates, so this runs in `tests/tests/sensors.rs`, not as a doctest):
//!
//! ```ignore
//! use ringnet_core::sensors::{AnalogConfig, AnalogSensor};
//! let mut tl = AnalogSensor::new(1, AnalogConfig::tension_link_20kn(), 42).unwrap();
//! let mut n = 0;
//! for i in 0..=2000u32 {
//!     let t = i as ringnet_core::Real * 5e-6; // solver dt = 5 µs
//!     tl.update(t, 1000.0, |_sample| n += 1).unwrap();
//! }
//! assert_eq!(n, 11); // 1 kHz: samples at 0, 1, ..., 10 ms
//! ```
//!
//! ## Sample instants
//! A sensor with rate `fs` (integer Hz) samples at the exact instants `t_k = k / fs` of simulated
//! time (k = 0, 1, …), so that all instruments with rates that are multiples of each other are
//! synchronous, as on the real barrier (transducers and cameras share one sync clock). The
//! solver step need not divide `1 / fs`: a sample is taken at the first solver step with
//! `t >= t_k`, by linear interpolation of the (filtered) signal between the previous and the
//! current step. Its timestamp is `floor(k · 10⁶ / fs)` µs, exact for every rate dividing 1 MHz.
//!
//! ## Randomness
//! Noise comes from [`prng::Rng`], a counter-based generator keyed by (seed, sensor id,
//! purpose): the same seed gives the same bits, whatever else the run does, and two sensors
//! never share a noise sequence.
//!
//! ## Modules
//! * [`prng`]: counter-based PRNG, uniform and Gaussian draws.
//! * [`filter`]: Butterworth low-pass (order 1–4) integrated at the solver's actual dt.
//! * [`transducer`]: the analogue chain of a strain-gauge sensor and its ADC ([`AnalogSensor`]),
//!   with the defaults of a 20 kN tension link.
//! * [`load_cell`]: the same chain with the defaults of the flume's load cell.
//! * [`laser`]: laser distance sensor (flow height).
//! * [`camera`]: pinhole high-speed camera with motion blur, centroid noise and sub-pixel
//!   quantisation.
//! * [`trigger`]: data-logger trigger with a pre-trigger ring buffer.

pub mod camera;
pub mod filter;
pub mod laser;
pub mod load_cell;
pub mod prng;
pub mod transducer;
pub mod trigger;

pub use camera::{Camera, CameraConfig, Sphere};
pub use filter::LowPass;
pub use laser::{Laser, LaserConfig};
pub use load_cell::LoadCell;
pub use prng::Rng;
pub use transducer::{AnalogConfig, AnalogSensor, Transducer};
pub use trigger::{Edge, Stamped, Trigger, TriggerConfig, TriggerState};

use crate::error::{Error, Result};
use crate::real::Real;

/// Microseconds per second.
const US_PER_S: u64 = 1_000_000;

/// Rounding and trigonometric helpers that `real::m` does not provide (libm, never inherent
/// float methods, for determinism across targets).
pub(crate) mod mathx {
    use crate::real::Real;

    /// Largest integer not greater than `x`.
    #[inline]
    pub fn floor(x: Real) -> Real {
        #[cfg(not(feature = "f32"))]
        {
            libm::floor(x)
        }
        #[cfg(feature = "f32")]
        {
            libm::floorf(x)
        }
    }
    /// Smallest integer not less than `x`.
    #[inline]
    pub fn ceil(x: Real) -> Real {
        #[cfg(not(feature = "f32"))]
        {
            libm::ceil(x)
        }
        #[cfg(feature = "f32")]
        {
            libm::ceilf(x)
        }
    }
    /// Tangent.
    #[inline]
    pub fn tan(x: Real) -> Real {
        #[cfg(not(feature = "f32"))]
        {
            libm::tan(x)
        }
        #[cfg(feature = "f32")]
        {
            libm::tanf(x)
        }
    }
    /// Round half up (`floor(x + 0.5)`), the rounding of the ADC and of the centroid quantiser.
    #[inline]
    pub fn round(x: Real) -> Real {
        floor(x + 0.5)
    }
}

/// The sample clock shared by every instrument: instants `k / rate`, their µs timestamps, and
/// the index of the next sample to take.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SampleClock {
    rate_hz: u32,
    /// Index k of the next sample instant.
    next_k: u64,
    /// Samples emitted so far (the wire's sample counter).
    emitted: u32,
}

impl SampleClock {
    pub(crate) fn new(rate_hz: u32) -> Result<Self> {
        if rate_hz == 0 {
            return Err(Error::InvalidParameter {
                name: "rate_hz",
                value: 0.0,
                constraint: "must be at least 1",
            });
        }
        Ok(SampleClock {
            rate_hz,
            next_k: 0,
            emitted: 0,
        })
    }
    /// Starts the clock at time `t0`: the first sample is the first instant `>= t0`.
    pub(crate) fn start(&mut self, t0: Real) {
        let k = mathx::ceil(t0 * self.rate_hz as Real);
        self.next_k = if k > 0.0 { k as u64 } else { 0 };
    }
    /// Time of the next sample instant in seconds.
    pub(crate) fn next_t(&self) -> Real {
        self.next_k as Real / self.rate_hz as Real
    }
    /// Timestamp of the next sample instant in µs.
    pub(crate) fn next_us(&self) -> u64 {
        // k < 2^64 / 10^6 for any run shorter than ~ 5800 years at 1 MHz.
        self.next_k.saturating_mul(US_PER_S) / self.rate_hz as u64
    }
    /// Counter value for the next sample.
    pub(crate) fn counter(&self) -> u32 {
        self.emitted
    }
    /// Moves to the next sample instant.
    pub(crate) fn advance(&mut self) {
        self.next_k += 1;
        self.emitted = self.emitted.wrapping_add(1);
    }
}

/// `x` as the `f32` of the wire format (a no-op in the f32 build).
#[allow(clippy::unnecessary_cast)]
#[inline]
pub(crate) fn wire_f32(x: Real) -> f32 {
    x as f32
}

/// Checks a solver time: finite, non-negative and strictly after `prev` (if any).
pub(crate) fn check_time(t_s: Real, prev: Option<Real>) -> Result<()> {
    let ok = t_s.is_finite() && t_s >= 0.0 && prev.is_none_or(|p| t_s > p);
    if ok {
        Ok(())
    } else {
        Err(Error::InvalidParameter {
            name: "t_s",
            value: t_s,
            constraint: "must be finite, ≥ 0 and after the previous sample's time",
        })
    }
}
