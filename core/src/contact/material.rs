//! Contact materials and the per-pair contact parameters derived from them.
//!
//! A material gives its normal law, elastic constants, friction, restitution and rolling
//! resistance. A pair of materials combines them: Hertz `E* = 1/((1−ν₁²)/E₁ + (1−ν₂²)/E₂)`,
//! `G* = 1/((2−ν₁)/G₁ + (2−ν₂)/G₂)`; linear springs in series; friction, restitution and
//! rolling resistance the smaller of the two unless a pair override sets measured values.
//!
//! Damping from restitution: the damping force is `α·√(m*·k)·v_n` with `k` the tangent
//! normal stiffness (Tsuji et al. 1992 for Hertz, the classic dashpot for the linear law).
//! The coefficient `α(e)` is found by bisection on the dimensionless contact ODE, integrated
//! with the same "no attraction" clamp the solver applies, so the restitution a collision
//! shows is the configured one (not the approximation of the linear-model formula).
//!
//! The spring–dashpot law ([`NormalLaw::SpringDashpot`]) is the classic linear contact of
//! LAMMPS's `hooke` and Yade's Cundall–Strack laws, for comparisons with them: no clamp (the
//! normal force may pull at the end of a contact), `α = 2β` with `β = −ln e/√(π² + ln² e)`
//! (exact for that unclamped oscillator), no tangential dashpot, the Coulomb limit on
//! `μ·|F_n|`.

use crate::real::{m, Real};

/// Normal force law.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum NormalLaw {
    /// Hertz: `F = 4/3·E*·√R*·δ^{3/2}`, Mindlin tangential stiffness `8·G*·√(R*δ)`.
    Hertz,
    /// Linear spring: `F = k_n·δ`, tangential stiffness `k_t = ratio·k_n`.
    Linear {
        /// Normal stiffness, N/m.
        normal_stiffness: Real,
        /// k_t / k_n.
        tangential_ratio: Real,
    },
    /// The classic linear spring–dashpot (module doc): as [`NormalLaw::Linear`], unclamped,
    /// without a tangential dashpot.
    SpringDashpot {
        /// Normal stiffness, N/m.
        normal_stiffness: Real,
        /// k_t / k_n.
        tangential_ratio: Real,
    },
}

/// The normal law of a pair of materials.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum NormalKind {
    /// Hertz–Mindlin.
    Hertz,
    /// Linear, clamped at zero, tangential dashpot.
    Linear,
    /// The classic spring–dashpot.
    SpringDashpot,
}

/// A contact material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Normal law.
    pub law: NormalLaw,
    /// Young's modulus, Pa.
    pub young: Real,
    /// Poisson's ratio.
    pub poisson: Real,
    /// Coulomb friction coefficient.
    pub friction: Real,
    /// Coefficient of restitution (0, 1].
    pub restitution: Real,
    /// Rolling resistance coefficient (dimensionless, 0 = none).
    pub rolling: Real,
}

impl Material {
    /// A Hertzian material.
    pub const fn hertz(young: Real, poisson: Real, friction: Real, restitution: Real) -> Self {
        Material {
            law: NormalLaw::Hertz,
            young,
            poisson,
            friction,
            restitution,
            rolling: 0.0,
        }
    }
    /// This material with a linear spring whose pairs of two such materials have stiffness
    /// `pair_stiffness`, N/m (two springs of 2k in series make k; k_t = k_n), or with its
    /// own law if `pair_stiffness` is 0.
    pub const fn with_linear_pair_stiffness(mut self, pair_stiffness: Real) -> Self {
        if pair_stiffness > 0.0 {
            self.law = NormalLaw::Linear {
                normal_stiffness: 2.0 * pair_stiffness,
                tangential_ratio: 1.0,
            };
        }
        self
    }
    /// Sets the rolling resistance.
    pub const fn with_rolling(mut self, rolling: Real) -> Self {
        self.rolling = rolling;
        self
    }
    fn shear_modulus(&self) -> Real {
        self.young / (2.0 * (1.0 + self.poisson))
    }
}

/// Measured values for one pair of materials that replace the combination rules.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairOverride {
    /// First material.
    pub a: u8,
    /// Second material.
    pub b: u8,
    /// Friction coefficient.
    pub friction: Real,
    /// Restitution.
    pub restitution: Real,
    /// Rolling resistance.
    pub rolling: Real,
}

/// Contact parameters of one pair of materials.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairLaw {
    /// The normal law.
    pub kind: NormalKind,
    /// Hertz: E*, Pa. Linear: k_n, N/m.
    pub stiffness: Real,
    /// Hertz: G*, Pa. Linear: k_t/k_n.
    pub tangential: Real,
    /// Friction coefficient.
    pub friction: Real,
    /// Rolling resistance coefficient.
    pub rolling: Real,
    /// Restitution.
    pub restitution: Real,
    /// Damping coefficient α of the normal and tangential dashpots.
    pub alpha: Real,
    /// `√(k_t/k_n)`: the tangential dashpot `α·√(m*·k_t)` is the normal one times this.
    pub tangential_damping_ratio: Real,
}

impl PairLaw {
    /// An inert pair (storage filler).
    pub const EMPTY: PairLaw = PairLaw {
        kind: NormalKind::Hertz,
        stiffness: 0.0,
        tangential: 0.0,
        friction: 0.0,
        rolling: 0.0,
        restitution: 1.0,
        alpha: 0.0,
        tangential_damping_ratio: 0.0,
    };

    /// Combines two materials, with an optional override of the measured pair values.
    pub fn combine(a: &Material, b: &Material, over: Option<&PairOverride>) -> Self {
        let (friction, restitution, rolling) = match over {
            Some(o) => (o.friction, o.restitution, o.rolling),
            None => (
                a.friction.min(b.friction),
                a.restitution.min(b.restitution),
                a.rolling.min(b.rolling),
            ),
        };
        let linear = |law: NormalLaw| match law {
            NormalLaw::Linear {
                normal_stiffness,
                tangential_ratio,
            } => Some((NormalKind::Linear, normal_stiffness, tangential_ratio)),
            NormalLaw::SpringDashpot {
                normal_stiffness,
                tangential_ratio,
            } => Some((
                NormalKind::SpringDashpot,
                normal_stiffness,
                tangential_ratio,
            )),
            NormalLaw::Hertz => None,
        };
        let (kind, stiffness, tangential) = match (linear(a.law), linear(b.law)) {
            (Some((ka_kind, ka, ra)), Some((kb_kind, kb, rb))) => {
                // Springs in series; the spring–dashpot only between two spring–dashpots.
                let kind = if ka_kind == kb_kind {
                    ka_kind
                } else {
                    NormalKind::Linear
                };
                (kind, ka * kb / (ka + kb), ra.min(rb))
            }
            _ => {
                let es = 1.0
                    / ((1.0 - a.poisson * a.poisson) / a.young
                        + (1.0 - b.poisson * b.poisson) / b.young);
                let gs = 1.0
                    / ((2.0 - a.poisson) / a.shear_modulus()
                        + (2.0 - b.poisson) / b.shear_modulus());
                (NormalKind::Hertz, es, gs)
            }
        };
        // k_t/k_n: Mindlin 8G*√(Rδ) over the tangent 2E*√(Rδ), or the linear ratio.
        let kt_over_kn = match kind {
            NormalKind::Hertz => 4.0 * tangential / stiffness,
            _ => tangential,
        };
        let alpha = match kind {
            NormalKind::SpringDashpot => {
                let ln = m::ln(restitution);
                2.0 * (-ln) / m::sqrt(crate::real::PI * crate::real::PI + ln * ln)
            }
            _ => damping_for_restitution(kind == NormalKind::Hertz, restitution),
        };
        PairLaw {
            kind,
            stiffness,
            tangential,
            friction,
            rolling,
            restitution,
            alpha,
            tangential_damping_ratio: match kind {
                NormalKind::SpringDashpot => 0.0,
                _ => m::sqrt(kt_over_kn),
            },
        }
    }
}

/// Restitution of the dimensionless contact `x'' = −f(x) − α·√(f'(x))·x'`, `x(0) = 0`,
/// `x'(0) = 1`, with the force clamped at zero (no attraction): `f = x^{3/2}` (Hertz, where
/// f' is taken as 3/2·x^{1/2}) or `f = x` (linear). Velocity-independent for both laws.
pub fn restitution_of(hertz: bool, alpha: Real) -> Real {
    // Semi-implicit Euler with a fine fixed step: error far below the 2 % the tests allow.
    let h: Real = if hertz { 2.0e-4 } else { 1.0e-4 };
    let (mut x, mut v): (Real, Real) = (0.0, 1.0);
    let mut steps = 0u32;
    loop {
        let (f, k) = if hertz {
            let s = m::sqrt(x.max(0.0));
            (x.max(0.0) * s, 1.5 * s)
        } else {
            (x.max(0.0), 1.0)
        };
        let force = (-f - alpha * m::sqrt(k) * v).min(0.0);
        v += force * h;
        x += v * h;
        steps += 1;
        if x <= 0.0 || steps > 2_000_000 {
            return (-v).max(0.0);
        }
    }
}

/// The damping coefficient α that gives restitution `e` (bisection on [`restitution_of`]).
pub fn damping_for_restitution(hertz: bool, e: Real) -> Real {
    if e >= 1.0 {
        return 0.0;
    }
    let (mut lo, mut hi): (Real, Real) = (0.0, 8.0);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if restitution_of(hertz, mid) > e {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restitution_round_trip_and_clamp_effect() {
        // Linear dashpot without the clamp has e = exp(−ζπ/√(1−ζ²)) at α = 2ζ. The clamp
        // removes the attractive tail of the force, so at that α the clamped contact must give
        // back more than e, and the bisection must find a larger α.
        let e: Real = 0.5;
        let ln = m::ln(e);
        let zeta = -ln / m::sqrt(ln * ln + crate::real::PI * crate::real::PI);
        assert!(restitution_of(false, 2.0 * zeta) > e);
        let alpha = damping_for_restitution(false, e);
        assert!(alpha > 2.0 * zeta);
        assert!((restitution_of(false, alpha) - e).abs() < 1e-3);
        assert!((restitution_of(true, damping_for_restitution(true, 0.7)) - 0.7).abs() < 1e-3);
        assert_eq!(damping_for_restitution(true, 1.0), 0.0);
    }
}
