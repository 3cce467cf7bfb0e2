//! Butterworth low-pass of order 1–4, the anti-aliasing stage of the analogue sensor chains.
//!
//! The analogue filter `H(s)` is a cascade of second-order sections (and one first-order
//! section for odd orders) with the Butterworth pole angles; it is discretised by the bilinear
//! (trapezoidal) transform **at the solver's actual step** `dt`, with the cut-off pre-warped
//! (`g = tan(π f_c dt)`) so that the digital response is exactly −3 dB at `f_c`. The sections are
//! realised in the topology-preserving trapezoidal state-variable form (Zavalishin; Simper),
//! which has the same transfer function as a direct-form bilinear biquad but stays well
//! conditioned when `f_c · dt` is tiny (250 Hz at dt = 1 µs is `g ≈ 8e-4`; a direct-form biquad
//! in f32 would lose the pole positions to rounding). Its DC gain is exactly one: a constant
//! input is reproduced bit for bit. If `dt` changes between calls the coefficients are
//! recomputed (a few libm calls) and the states carried over.

use crate::error::{Error, Result};
use crate::real::{m, Real, PI};
use crate::sensors::mathx;

/// Highest supported order.
pub const MAX_ORDER: u8 = 4;

/// State of one trapezoidal section.
#[derive(Clone, Copy, Debug, Default)]
struct Section {
    /// 1/Q of a second-order section, or `None` for a first-order one.
    k: Option<Real>,
    s1: Real,
    s2: Real,
}

/// A Butterworth low-pass filter of order 1–4 (order 0 is a pass-through).
#[derive(Clone, Copy, Debug)]
pub struct LowPass {
    order: u8,
    cutoff_hz: Real,
    sections: [Section; 2],
    n_sections: usize,
    /// `dt` of the cached coefficient `g`, and `g = tan(π f_c dt)`.
    dt: Real,
    g: Real,
}

impl LowPass {
    /// A Butterworth low-pass of `order` (0 = none, 1..=4) with −3 dB at `cutoff_hz`.
    pub fn new(order: u8, cutoff_hz: Real) -> Result<Self> {
        if order > MAX_ORDER {
            return Err(Error::InvalidParameter {
                name: "filter_order",
                value: order as Real,
                constraint: "must be 0 to 4",
            });
        }
        if order > 0 && !(cutoff_hz.is_finite() && cutoff_hz > 0.0) {
            return Err(Error::InvalidParameter {
                name: "cutoff_hz",
                value: cutoff_hz,
                constraint: "must be finite and > 0 when filter_order is above 0",
            });
        }
        let mut sections = [Section::default(); 2];
        let n = order as usize;
        let pairs = n / 2;
        for (i, s) in sections.iter_mut().enumerate().take(pairs) {
            // Butterworth pole pair at angle ψ = (2i+1)π/(2n) from the imaginary axis:
            // 1/Q = 2 sin ψ (order 2: √2; order 3: 1 and a real pole; order 4: 0.765, 1.848).
            let psi = (2 * i + 1) as Real * PI / (2 * n) as Real;
            s.k = Some(2.0 * m::sin(psi));
        }
        let mut n_sections = pairs;
        if n % 2 == 1 {
            sections[pairs].k = None;
            n_sections += 1;
        }
        Ok(LowPass {
            order,
            cutoff_hz,
            sections,
            n_sections,
            dt: 0.0,
            g: 0.0,
        })
    }

    /// The filter order.
    pub fn order(&self) -> u8 {
        self.order
    }

    /// Sets every state to the steady state of a constant input `x`.
    pub fn reset(&mut self, x: Real) {
        for s in self.sections.iter_mut() {
            match s.k {
                Some(_) => {
                    s.s1 = 0.0;
                    s.s2 = x;
                }
                None => {
                    s.s1 = x;
                    s.s2 = 0.0;
                }
            }
        }
    }

    /// Advances the filter by `dt` seconds to the input `x` at the end of the step and returns
    /// the output there.
    pub fn step(&mut self, dt: Real, x: Real) -> Real {
        if self.order == 0 {
            return x;
        }
        if dt.to_bits() != self.dt.to_bits() {
            self.dt = dt;
            // Pre-warped; clamp below Nyquist of the solver step (never reached in practice).
            let w = (PI * self.cutoff_hz * dt).min(0.49 * PI);
            self.g = mathx::tan(w);
        }
        let g = self.g;
        let mut y = x;
        for s in self.sections.iter_mut().take(self.n_sections) {
            y = match s.k {
                Some(k) => {
                    // Trapezoidal SVF (Simper 2013), low-pass output.
                    let a1 = 1.0 / (1.0 + g * (g + k));
                    let a2 = g * a1;
                    let a3 = g * a2;
                    let v3 = y - s.s2;
                    let v1 = a1 * s.s1 + a2 * v3;
                    let v2 = s.s2 + a2 * s.s1 + a3 * v3;
                    s.s1 = 2.0 * v1 - s.s1;
                    s.s2 = 2.0 * v2 - s.s2;
                    v2
                }
                None => {
                    let v = (y - s.s1) * (g / (1.0 + g));
                    let out = v + s.s1;
                    s.s1 = out + v;
                    out
                }
            };
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steady-state amplitude of a unit sine at `f` through the filter at step `dt`.
    fn gain(order: u8, fc: Real, f: Real, dt: Real) -> Real {
        let mut lp = LowPass::new(order, fc).unwrap();
        lp.reset(0.0);
        let n = (20.0 / (f * dt)) as usize; // 20 periods, keep the last 5
        let mut peak: Real = 0.0;
        for i in 1..=n {
            let t = i as Real * dt;
            let y = lp.step(dt, m::sin(2.0 * PI * f * t));
            if i > n * 3 / 4 {
                peak = peak.max(y.abs());
            }
        }
        peak
    }

    #[test]
    fn minus_3db_at_cutoff_every_order() {
        for order in 1..=4 {
            let g = gain(order, 250.0, 250.0, 2e-5);
            assert!(
                (g - core::f64::consts::FRAC_1_SQRT_2 as Real).abs() < 3e-3,
                "order {order}: {g}"
            );
        }
    }

    #[test]
    fn butterworth_rolloff() {
        // |H| = 1/sqrt(1 + (f/fc)^(2n)) for the analogue prototype; at f = 4 fc, order 2: 1/sqrt(257).
        let g = gain(2, 100.0, 400.0, 1e-5);
        let want = 1.0 / m::sqrt(257.0);
        assert!((g - want).abs() < 0.05 * want, "{g} vs {want}");
    }

    #[test]
    fn dc_exact() {
        let mut lp = LowPass::new(4, 250.0).unwrap();
        lp.reset(3.25);
        for _ in 0..1000 {
            assert_eq!(lp.step(1e-6, 3.25), 3.25);
        }
    }

    #[test]
    fn rejects_bad_parameters() {
        assert!(LowPass::new(5, 100.0).is_err());
        assert!(LowPass::new(2, 0.0).is_err());
        assert!(LowPass::new(0, 0.0).is_ok());
    }
}
