//! The mesh wire: a two-node wire piece of a double-twisted wire mesh (issue 20).
//!
//! Axially the wire is elasto-plastic with linear hardening to a plateau, and tension-only:
//! * elastic `N = k·(u − u_p)` with `k = E·A/L0` up to the yield force `F_y`;
//! * then hardening: the yield force is `F_y + H·u_p` with `H = k·k_h/(k − k_h)`, so the slope
//!   against the total elongation is `k_h = h·k` (`h` the hardening ratio), until
//! * the plateau `F_max` (5 kN for the paper's wires): perfectly plastic above it;
//! * unloading is elastic with `k`; below zero elastic elongation the wire is slack
//!   (`N = 0`): a wire does not carry compression, it buckles.
//!
//! The return mapping is the brake's ([`super::brake`]) with the plateau as a cap. The plastic
//! work of an update is the midpoint of the force path over the plastic increment.
//!
//! A wire also has a small, elastic bending (and torsion) stiffness: the beam's
//! (`bending_scale`·E·πr⁴/4, [`super::beam`]), without any axial part. A pin-jointed
//! hexagonal mesh is a mechanism in shear; the wires' bending is what gives the mesh its
//! (small) in-plane shear stiffness, so the shear calibration sets `bending_scale`. The
//! bending is not plastic and carries no breakage criterion: the wire's strength is axial.
//! There is no breaking criterion (the plateau is the strength; a run reports the highest
//! tension so that a user can see whether a real wire would have broken).

use super::beam::{update as beam_update, BeamUpdate, Deformation, Stiffness, Strength};
use super::frame::Frame;
use super::BondLoads;
use crate::num::V3;
use crate::real::{m, Real, PI};

/// Parameters of a mesh wire.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshWireParams {
    /// Young's modulus of the wire, Pa.
    pub young: Real,
    /// Wire radius, m (a double-twisted segment is one element with twice the area).
    pub radius: Real,
    /// How many wires the element stands for (1: single wire; 2: a double twist).
    pub strands: Real,
    /// Axial yield force of the element, N.
    pub yield_force: Real,
    /// Hardening slope after yield over the elastic slope, `k_h/k` (0 ≤ h < 1).
    pub hardening_ratio: Real,
    /// Plateau force of the element, N (≥ the yield force): perfectly plastic above it.
    pub plateau_force: Real,
    /// Factor on the wire's second moment of area for bending and torsion (0: none).
    pub bending_scale: Real,
    /// Damping ratio of the axial mode (stiffness-proportional, on bending too).
    pub damping_ratio: Real,
}

impl MeshWireParams {
    /// A wire of no stiffness worth counting (1 Pa on a 1 mm radius: 3e-6 N of force per unit
    /// strain), no bending, never yielding: a contact capsule along a segment whose loads
    /// another element carries (a ring loop's, `crate::ring_loop`).
    pub fn contact_only() -> Self {
        MeshWireParams {
            young: 1.0,
            radius: 1e-3,
            strands: 1.0,
            yield_force: 1e12,
            hardening_ratio: 0.0,
            plateau_force: 1e12,
            bending_scale: 0.0,
            damping_ratio: 0.0,
        }
    }

    /// Steel wire of radius `r` (E 200 GPa), yield at 80 % of a 5 kN plateau, hardening 5 %,
    /// no bending, undamped.
    pub fn steel(radius: Real) -> Self {
        MeshWireParams {
            young: 2.0e11,
            radius,
            strands: 1.0,
            yield_force: 4000.0,
            hardening_ratio: 0.05,
            plateau_force: 5000.0,
            bending_scale: 0.0,
            damping_ratio: 0.0,
        }
    }
    /// The element of `n` such wires side by side (a double twist: `n = 2`): area, forces
    /// and bending stiffness times `n`.
    pub fn times(mut self, n: Real) -> Self {
        self.strands *= n;
        self.yield_force *= n;
        self.plateau_force *= n;
        self
    }
    /// Area of the element (all its strands), m².
    pub fn area(&self) -> Real {
        self.strands * PI * self.radius * self.radius
    }
    /// Second moment of area of the element for bending (strands bend on their own), m⁴.
    pub fn inertia(&self) -> Real {
        self.bending_scale
            * self.strands
            * PI
            * (self.radius * self.radius)
            * (self.radius * self.radius)
            / 4.0
    }
}

/// A mesh wire with its stiffness for its rest length, and its plastic state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshWireBond {
    /// Parameters.
    pub params: MeshWireParams,
    /// Elastic axial stiffness EA/L0, N/m.
    pub k_axial: Real,
    /// Torsional stiffness GJ/L0 (G = E/2.6), N·m/rad.
    pub k_twist: Real,
    /// Direct bending stiffness 4EI/L0, N·m/rad (Euler–Bernoulli: the wire is slender).
    pub k_direct: Real,
    /// Carry-over bending stiffness 2EI/L0, N·m/rad.
    pub k_carry: Real,
    /// Stiffness-proportional damping coefficient β, s.
    pub beta: Real,
    /// Accumulated plastic elongation, m.
    pub plastic_elongation: Real,
}

impl MeshWireBond {
    /// A virgin wire of rest length `l0` and reduced mass `m_red` (for damping).
    pub fn new(params: MeshWireParams, l0: Real, m_red: Real) -> Self {
        let k_axial = params.young * params.area() / l0;
        let ei = params.young * params.inertia();
        MeshWireBond {
            params,
            k_axial,
            k_twist: ei * 2.0 / (2.6 * l0),
            k_direct: 4.0 * ei / l0,
            k_carry: 2.0 * ei / l0,
            beta: 2.0 * params.damping_ratio * m::sqrt(m_red / k_axial),
            plastic_elongation: 0.0,
        }
    }

    /// The bending and torsion stiffness (no axial part: the axial force is the wire law's).
    pub(crate) fn bending(&self) -> Stiffness<Real> {
        Stiffness {
            axial: 0.0,
            twist: self.k_twist,
            direct: self.k_direct,
            carry: self.k_carry,
        }
    }

    /// The axial force for a stretch `u` with plastic elongation `u_p` (no flow).
    fn force(&self, stretch: Real) -> Real {
        (self.k_axial * (stretch - self.plastic_elongation)).max(0.0)
    }

    /// The axial return mapping: advances the plastic elongation for stretch `u`; returns the
    /// axial force and the plastic work of this update.
    pub(crate) fn flow(&mut self, stretch: Real) -> (Real, Real) {
        let p = self.params;
        let k = self.k_axial;
        let h = p.hardening_ratio * k;
        let hardening = k * h / (k - h);
        let trial = k * (stretch - self.plastic_elongation);
        let yield_force =
            (p.yield_force + hardening * self.plastic_elongation).min(p.plateau_force);
        if trial <= yield_force {
            return (trial.max(0.0), 0.0);
        }
        // Hardening flow, capped at the plateau.
        let mut dup = (trial - yield_force) / (k + hardening);
        let mut n = trial - k * dup;
        if n > p.plateau_force {
            n = p.plateau_force;
            dup = (trial - n) / k;
        }
        self.plastic_elongation += dup;
        (n, 0.5 * (yield_force + n) * dup)
    }

    /// One update; advances the plastic state. `beta_dt` is β/dt (0: no damping rate).
    /// Returns the loads and the plastic work of the update.
    pub(crate) fn update(
        &mut self,
        fr: &Frame<Real>,
        now: &Deformation<Real>,
        prev: &Deformation<Real>,
        beta_dt: Real,
    ) -> (BeamUpdate<Real>, Real) {
        let (n, work) = self.flow(now.stretch);
        let none = Strength {
            inv_area: 0.0,
            r_over_inertia: 0.0,
            inv_tensile: 0.0,
            inv_shear: 0.0,
        };
        let mut up = beam_update(
            fr,
            &self.bending(),
            &none,
            now,
            (now.theta_a, now.theta_b),
            prev,
            beta_dt,
        );
        // The axial force along the chord (−x on b in the frame), with axial damping while
        // taut (a slack wire has no axial stiffness to damp).
        let du = now.stretch - prev.stretch;
        let damp = if n > 0.0 {
            beta_dt * self.k_axial * du
        } else {
            0.0
        };
        up.force_b = up.force_b + fr.rot.mul(V3::new(-(n + damp), 0.0, 0.0));
        up.axial = n;
        up.dissipated += damp * du;
        (up, work)
    }

    /// The elastic resultants and strain energy of a deformation (present plastic state).
    pub(crate) fn resultants(&self, now: &Deformation<Real>) -> BondLoads {
        let n = self.force(now.stretch);
        let elastic = n / self.k_axial;
        let k = self.bending();
        BondLoads {
            axial: n,
            strain_energy: 0.5 * n * elastic + k.energy(0.0, now.theta_a, now.theta_b),
            ..BondLoads::default()
        }
    }
}
