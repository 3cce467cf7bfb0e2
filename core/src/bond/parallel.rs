//! The parallel bond of Potyondy and Cundall (2004): a cemented disc of radius
//! `R = λ·min(R_a, R_b)` with normal and shear stiffness per unit area, acting at the middle
//! of the bond.
//!
//! In the co-rotated frame the relative shear displacement at the bond's middle is due to the
//! end rotations alone: `u_s = (L0/2)·(θ_a + θ_b) × x̂`. Energy: normal `½k_n·A·u²`, shear
//! `½k_s·A·|u_s|²`, twist `½k_s·J·Δθ_x²`, bending `½k_n·I·|Δθ_yz|²`; the loads are its
//! gradient, mapped to moments ([`super::frame`]). Damping is stiffness-proportional, as for
//! the beam. Breakage: `σ_c ≤ F_n/A + |M_b|·R/I` or `τ_c ≤ |F_s|/A + |M_t|·R/J`.

use super::beam::{BeamUpdate, Deformation};
use super::frame::{end_loads, moment, Frame};
use super::BondLoads;
use crate::num::V3;
use crate::real::{m, Real, PI};

/// Parameters of a parallel bond.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParallelParams {
    /// Normal stiffness per unit area, Pa/m.
    pub normal_stiffness: Real,
    /// Shear stiffness per unit area, Pa/m.
    pub shear_stiffness: Real,
    /// Radius multiplier λ.
    pub radius_multiplier: Real,
    /// Tensile strength σ_c, Pa.
    pub tensile_strength: Real,
    /// Shear strength τ_c, Pa.
    pub shear_strength: Real,
    /// Damping ratio of the normal mode (stiffness-proportional on all modes).
    pub damping_ratio: Real,
}

/// A parallel bond with its section precomputed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParallelBond {
    /// Parameters.
    pub params: ParallelParams,
    /// Bond radius R, m.
    pub radius: Real,
    /// Half the rest length (the lever of the shear spring), m.
    pub half_length: Real,
    /// Stiffness-proportional damping coefficient β, s.
    pub beta: Real,
}

impl ParallelBond {
    /// Precomputes the section for node radii `ra`, `rb`, rest length `l0`, reduced mass `m_red`.
    pub fn new(params: ParallelParams, ra: Real, rb: Real, l0: Real, m_red: Real) -> Self {
        let radius = params.radius_multiplier * ra.min(rb);
        let kn = params.normal_stiffness * PI * radius * radius;
        ParallelBond {
            params,
            radius,
            half_length: 0.5 * l0,
            beta: 2.0 * params.damping_ratio * m::sqrt(m_red / kn),
        }
    }

    fn section(&self) -> (Real, Real, Real) {
        let r2 = self.radius * self.radius;
        let area = PI * r2;
        let i = PI * r2 * r2 / 4.0;
        (area, i, 2.0 * i)
    }

    /// Axial force, energy gradients `(n, ∂E/∂θ_a, ∂E/∂θ_b)` and the strain energy for
    /// (u, θa, θb). The shear spring sits at the middle of the rest length: its relative
    /// displacement is `h·(θa + θb) × x̂` with `h = L0/2`.
    #[inline]
    fn gradients(&self, u: Real, ta: V3<Real>, tb: V3<Real>) -> (Real, V3<Real>, V3<Real>, Real) {
        let (area, i, j) = self.section();
        let kn = self.params.normal_stiffness;
        let ks = self.params.shear_stiffness;
        let h = self.half_length;
        let rel = tb - ta;
        let sum = ta + tb;
        let shear = ks * area * h * h;
        let ga = V3::new(
            -ks * j * rel.x,
            -kn * i * rel.y + shear * sum.y,
            -kn * i * rel.z + shear * sum.z,
        );
        let gb = V3::new(
            ks * j * rel.x,
            kn * i * rel.y + shear * sum.y,
            kn * i * rel.z + shear * sum.z,
        );
        let energy = 0.5
            * (kn * area * u * u
                + ks * j * rel.x * rel.x
                + kn * i * (rel.y * rel.y + rel.z * rel.z)
                + shear * (sum.y * sum.y + sum.z * sum.z));
        (kn * area * u, ga, gb, energy)
    }

    /// The elastic resultants and strain energy of a deformation.
    pub(crate) fn resultants(&self, now: &Deformation<Real>) -> BondLoads {
        let (n, _, _, energy) = self.gradients(now.stretch, now.theta_a, now.theta_b);
        let (area, i, j) = self.section();
        let rel = now.theta_b - now.theta_a;
        let sum = now.theta_a + now.theta_b;
        let (ks, kn, h) = (
            self.params.shear_stiffness,
            self.params.normal_stiffness,
            self.half_length,
        );
        let bending = kn * i * m::sqrt(rel.y * rel.y + rel.z * rel.z);
        BondLoads {
            axial: n,
            strain_energy: energy,
            shear: ks * area * h * m::sqrt(sum.y * sum.y + sum.z * sum.z),
            twist: ks * j * rel.x,
            bending_a: bending,
            bending_b: bending,
            ..BondLoads::default()
        }
    }

    /// One update (see [`super::beam::update`] for the arguments).
    pub(crate) fn update(
        &self,
        fr: &Frame<Real>,
        now: &Deformation<Real>,
        prev: &Deformation<Real>,
        beta_dt: Real,
    ) -> BeamUpdate<Real> {
        let (n, ga, gb, _) = self.gradients(now.stretch, now.theta_a, now.theta_b);
        let du = now.stretch - prev.stretch;
        let (dta, dtb) = (now.theta_a - prev.theta_a, now.theta_b - prev.theta_b);
        let (nd, gad, gbd, _) =
            self.gradients(du * beta_dt, dta.scale(beta_dt), dtb.scale(beta_dt));
        let r = self.resultants(now);
        let (area, i, j) = self.section();
        let p = &self.params;
        let sigma = r.axial / area + r.bending_a * self.radius / i;
        let tau = r.shear / area + r.twist.abs() * self.radius / j;
        let ma = moment(fr.half_a, fr.w_a, ga + gad);
        let mb = moment(fr.half_b, fr.w_b, gb + gbd);
        let [fb, la, lb] = end_loads(n + nd, ma, mb, fr.inv_length);
        BeamUpdate {
            force_b: fr.rot.mul(fb),
            torque_a: fr.rot.mul(la),
            torque_b: fr.rot.mul(lb),
            axial: n,
            dissipated: nd * du + gad.dot(dta) + gbd.dot(dtb),
            utilisation: (sigma / p.tensile_strength).max(tau / p.shear_strength),
            breaks: sigma >= p.tensile_strength || tau >= p.shear_strength,
        }
    }
}
