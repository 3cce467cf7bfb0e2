//! The brake element: a two-node axial link with piecewise-linear plasticity.
//!
//! Stiffness `k1` up to the activation force `F_a`, then `k2` beyond it (energy is dissipated
//! by plastic elongation); unloading is elastic with `k1`. Compression is elastic. The force
//! acts along the chord only: a brake carries no moment.
//!
//! Return mapping: with plastic elongation `u_p` and hardening `H = k1·k2/(k1 − k2)`, the yield
//! force is `F_a + H·u_p`; a trial force `k1·(u − u_p)` above it flows by
//! `Δu_p = (F_trial − F_y)/(k1 + H)`, which gives slope `k2` against total elongation.

use super::beam::{BeamUpdate, Deformation};
use super::frame::Frame;
use super::BondLoads;
use crate::num::V3;
use crate::real::{m, Real};

/// Parameters of a brake element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrakeParams {
    /// Elastic stiffness k1, N/m.
    pub k1: Real,
    /// Post-activation stiffness k2 (< k1), N/m.
    pub k2: Real,
    /// Activation force, N.
    pub activation_force: Real,
    /// Damping ratio of the elastic axial mode.
    pub damping_ratio: Real,
}

/// A brake element and its plastic state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrakeBond {
    /// Parameters.
    pub params: BrakeParams,
    /// Accumulated plastic elongation, m.
    pub plastic_elongation: Real,
    /// Damping coefficient c, N·s/m.
    pub damping: Real,
}

impl BrakeBond {
    /// An inert brake (storage filler).
    pub const EMPTY: BrakeBond = BrakeBond {
        params: BrakeParams {
            k1: 0.0,
            k2: 0.0,
            activation_force: 0.0,
            damping_ratio: 0.0,
        },
        plastic_elongation: 0.0,
        damping: 0.0,
    };

    /// A virgin brake for reduced mass `m_red`.
    pub fn new(params: BrakeParams, m_red: Real) -> Self {
        BrakeBond {
            params,
            plastic_elongation: 0.0,
            damping: 2.0 * params.damping_ratio * m::sqrt(m_red * params.k1),
        }
    }

    /// The elastic resultants and strain energy of a deformation (with the present plastic
    /// elongation).
    pub(crate) fn resultants(&self, now: &Deformation<Real>) -> BondLoads {
        let elastic = now.stretch - self.plastic_elongation;
        BondLoads {
            axial: self.params.k1 * elastic,
            strain_energy: 0.5 * self.params.k1 * elastic * elastic,
            ..BondLoads::default()
        }
    }

    /// One update; advances the plastic state (call once per step). `c_dt` is the damping
    /// coefficient over the time step, `c/dt` (0: no damping rate). Returns the loads and the
    /// plastic work of the update.
    pub(crate) fn update(
        &mut self,
        fr: &Frame<Real>,
        now: &Deformation<Real>,
        prev: &Deformation<Real>,
        c_dt: Real,
    ) -> (BeamUpdate<Real>, Real) {
        let p = self.params;
        let hardening = p.k1 * p.k2 / (p.k1 - p.k2);
        let trial = p.k1 * (now.stretch - self.plastic_elongation);
        let yield_force = p.activation_force + hardening * self.plastic_elongation;
        let mut n = trial;
        let mut work = 0.0;
        if trial > yield_force {
            let flow = (trial - yield_force) / (p.k1 + hardening);
            self.plastic_elongation += flow;
            n = trial - p.k1 * flow;
            // Work of the force over the plastic increment (midpoint of the force path).
            work = 0.5 * (yield_force + n) * flow;
        }
        let du = now.stretch - prev.stretch;
        let damp = c_dt * du;
        let zero = V3::zero();
        (
            BeamUpdate {
                force_b: fr.rot.mul(V3::new(-(n + damp), 0.0, 0.0)),
                torque_a: zero,
                torque_b: zero,
                axial: n,
                dissipated: damp * du,
                utilisation: 0.0,
                breaks: false,
            },
            work,
        )
    }
}
