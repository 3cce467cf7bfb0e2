//! The Timoshenko beam bond (Edinburgh Bonded Particle Model, SPEC §3).
//!
//! Stiffness of a circular section of radius `r_b`: axial `E·A/L`, torsion `G·J/L` (J = 2I),
//! bending and shear `12EI/(L³(1+Φ))`, `6EI/(L²(1+Φ))`, `(4+Φ)EI/(L(1+Φ))`,
//! `(2−Φ)EI/(L(1+Φ))` with `Φ = 12EI/(κ·G·A·L²)`. In the co-rotated frame the transverse end
//! displacements are zero, so the energy is a function of the stretch and the end rotations
//! alone; the loads are its gradient ([`super::corotated::end_loads`]) and every bond's end
//! loads balance exactly (ΣF = 0 and ΣM = 0 about any point), which is the check that
//! catches the wrong eighth row of the original EBPM matrix (Chen et al. 2022).
//!
//! Breakage at either end δ: tension `σ_T ≤ F_x/A + r_b·|M_bend|/I`, shear
//! `τ ≤ |M_x|·r_b/(2I) + 4·|F_shear|/(3A)`.
//!
//! SPEC §3's bond is linear elastic until it breaks, and that is the default. An optional
//! plastic moment `M_p` turns an end into an elastic–perfectly plastic hinge in bending: the
//! energy is `E(θ − θ_p)` with a plastic end rotation `θ_p` (local y and z), and when the
//! bending moment `∂E/∂θ` at an end exceeds `M_p`, `θ_p` grows along it until the moment is
//! `M_p` again (a return mapping with the other end held, alternated over the two ends a fixed
//! number of times). Unloading is elastic and leaves the plastic set; the work `M_p·|Δθ_p|` is
//! reported as plastic work, so the energy balance closes.

use super::corotated::{end_loads, Deformation, Rates};
use super::{BondLoads, LocalLoads};
use crate::real::{m, Real, Vec3, PI};

/// Material and strength of a beam bond.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamParams {
    /// Young's modulus E_b, Pa.
    pub young: Real,
    /// Shear modulus G_b, Pa.
    pub shear_modulus: Real,
    /// Bond radius r_b, m.
    pub radius: Real,
    /// Timoshenko shear coefficient κ (circle: 6(1+ν)/(7+6ν) ≈ 0.886 for ν = 0.3).
    pub shear_coefficient: Real,
    /// Tensile strength σ_T, Pa (`Real::INFINITY`: unbreakable).
    pub tensile_strength: Real,
    /// Shear strength τ, Pa.
    pub shear_strength: Real,
    /// Damping ratio of the bond's axial mode (stiffness-proportional damping on all modes).
    pub damping_ratio: Real,
    /// Factor on the second moment of area for bending and torsion stiffness (1 for a solid
    /// bar; a wire rope's strands slide on each other, so it bends far more easily). The
    /// strength criteria use the full section.
    pub bending_scale: Real,
    /// Breakage by the axial force alone (`F_x/A ≥ σ_T`): a wire rope's breaking strength is
    /// an axial force; its wires bend individually and the beam's bending stress does not
    /// apply to them.
    pub axial_failure_only: bool,
    /// Plastic moment M_p of the section in bending, N·m: the bending moment at which an end
    /// yields as a hinge (`Real::INFINITY`: elastic until it breaks, SPEC §3).
    pub plastic_moment: Real,
}

impl BeamParams {
    /// Steel-like parameters from E, Poisson's ratio and radius; unbreakable, undamped.
    pub fn elastic(young: Real, poisson: Real, radius: Real) -> Self {
        BeamParams {
            young,
            shear_modulus: young / (2.0 * (1.0 + poisson)),
            radius,
            shear_coefficient: 6.0 * (1.0 + poisson) / (7.0 + 6.0 * poisson),
            tensile_strength: Real::INFINITY,
            shear_strength: Real::INFINITY,
            damping_ratio: 0.0,
            bending_scale: 1.0,
            axial_failure_only: false,
            plastic_moment: Real::INFINITY,
        }
    }
    /// Section area, m².
    pub fn area(&self) -> Real {
        PI * self.radius * self.radius
    }
    /// Second moment of area, m⁴.
    pub fn inertia(&self) -> Real {
        PI * self.radius * self.radius * self.radius * self.radius / 4.0
    }
}

/// A beam bond with its stiffness precomputed for its rest length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamBond {
    /// Parameters.
    pub params: BeamParams,
    /// Axial stiffness EA/L, N/m.
    pub k_axial: Real,
    /// Torsional stiffness GJ/L, N·m/rad.
    pub k_twist: Real,
    /// Shear–rotation coupling 6EI/(L²(1+Φ)), N/rad.
    pub k_couple: Real,
    /// Direct bending (4+Φ)EI/(L(1+Φ)), N·m/rad.
    pub k_direct: Real,
    /// Carry-over bending (2−Φ)EI/(L(1+Φ)), N·m/rad.
    pub k_carry: Real,
    /// Stiffness-proportional damping coefficient β (s).
    pub beta: Real,
    /// `1 / A` of the full section, 1/m² (strength criteria).
    pub inv_area: Real,
    /// `r_b / I` of the full section, 1/m³ (strength criteria).
    pub r_over_inertia: Real,
    /// Plastic bending rotation of end a, local (x is always 0), rad.
    pub plastic_a: Vec3,
    /// Plastic bending rotation of end b, local, rad.
    pub plastic_b: Vec3,
}

impl BeamBond {
    /// Precomputes the stiffness for rest length `l0` and reduced mass `m_red` (for damping).
    pub fn new(params: BeamParams, l0: Real, m_red: Real) -> Self {
        let a = params.area();
        let i = params.inertia() * params.bending_scale;
        let e = params.young;
        let g = params.shear_modulus;
        let phi = 12.0 * e * i / (params.shear_coefficient * g * a * l0 * l0);
        let k_axial = e * a / l0;
        BeamBond {
            params,
            k_axial,
            k_twist: g * 2.0 * i / l0,
            k_couple: 6.0 * e * i / (l0 * l0 * (1.0 + phi)),
            k_direct: (4.0 + phi) * e * i / (l0 * (1.0 + phi)),
            k_carry: (2.0 - phi) * e * i / (l0 * (1.0 + phi)),
            beta: 2.0 * params.damping_ratio * m::sqrt(m_red / k_axial),
            inv_area: 1.0 / a,
            r_over_inertia: params.radius / params.inertia(),
            plastic_a: Vec3::ZERO,
            plastic_b: Vec3::ZERO,
        }
    }

    /// Axial force and the energy gradients `(n, ∂E/∂θ_a, ∂E/∂θ_b)` for a stretch `u` and
    /// end rotations `ta`, `tb` (the 12×12 Timoshenko matrix with zero transverse end
    /// displacements, which the co-rotated frame guarantees).
    #[inline]
    fn gradients(&self, u: Real, ta: Vec3, tb: Vec3) -> (Real, Vec3, Vec3) {
        let t = self.k_twist * (tb.x - ta.x);
        let (kd, ko) = (self.k_direct, self.k_carry);
        (
            self.k_axial * u,
            Vec3::new(-t, kd * ta.y + ko * tb.y, kd * ta.z + ko * tb.z),
            Vec3::new(t, ko * ta.y + kd * tb.y, ko * ta.z + kd * tb.z),
        )
    }

    /// The stresses of the breakage criterion (module doc) for loads `out`: the largest tensile
    /// stress `F_x/A + r_b·|M_bend|/I` of the two ends and the shear stress
    /// `|M_x|·r_b/(2I) + 4·|F_shear|/(3A)`, Pa.
    #[inline]
    fn stresses(&self, out: &BondLoads) -> (Real, Real) {
        let (inv_a, r_i) = (self.inv_area, self.r_over_inertia);
        let sigma = out.axial * inv_a + out.bending_a.max(out.bending_b) * r_i;
        let tau = out.twist.abs() * (0.5 * r_i) + out.shear * (4.0 / 3.0 * inv_a);
        (sigma, tau)
    }

    /// How near loads `out` (this bond's last result) bring it to breaking: the larger of
    /// `σ/σ_T` and `τ/τ` of the breakage criterion (the axial stress alone for a bond that
    /// fails axially only); 1 or more breaks it, 0 for an unbreakable bond.
    pub fn utilisation(&self, out: &BondLoads) -> Real {
        let p = &self.params;
        if p.axial_failure_only {
            return out.axial * self.inv_area / p.tensile_strength;
        }
        let (sigma, tau) = self.stresses(out);
        (sigma / p.tensile_strength).max(tau / p.shear_strength)
    }

    /// Plastic flow at the hinges: returns the elastic end rotations after the flow and the
    /// energy it dissipated (J). `ta`, `tb` are the trial elastic rotations.
    ///
    /// The dissipation is the yield moment times the plastic increment, `M_p·|Δθ_p|`, the
    /// work of perfect plasticity. (The strain energy the return releases, `(M_trial² −
    /// M_p²)/2k_d`, is larger by half the overshoot; velocity Verlet's trapezoid of the end
    /// moments, `½(M_n + M_p)·Δθ`, matches `M_p·|Δθ_p|` while an end keeps flowing, so booking
    /// the released energy instead would drift the balance by O(dt).)
    pub(crate) fn flow(&mut self, mut ta: Vec3, mut tb: Vec3) -> (Vec3, Vec3, Real) {
        let (mp, kd) = (self.params.plastic_moment, self.k_direct);
        // The plastic increment that brings an end's bending moment (the y, z of its energy
        // gradient) back to M_p, with the other end held, if the moment exceeds M_p.
        let hinge_return = |g: Vec3| {
            let bending = Vec3::new(0.0, g.y, g.z);
            let excess = bending.length() - mp;
            (excess > 0.0).then(|| bending * (excess / (bending.length() * kd)))
        };
        let mut work = 0.0;
        // Each return leaves its end at M_p and moves the other end's moment by k_o/k_d
        // (|k_o/k_d| ≤ 1/2) of the excess it removed; two rounds over both ends leave at most
        // a small part of an excess, which the next step's return takes up.
        for _ in 0..2 {
            let (_, ga, _) = self.gradients(0.0, ta, tb);
            let da = hinge_return(ga);
            if let Some(d) = da {
                self.plastic_a += d;
                ta -= d;
                work += mp * d.length();
            }
            let (_, _, gb) = self.gradients(0.0, ta, tb);
            let db = hinge_return(gb);
            if let Some(d) = db {
                self.plastic_b += d;
                tb -= d;
                work += mp * d.length();
            }
            if da.is_none() && db.is_none() {
                break;
            }
        }
        (ta, tb, work)
    }

    /// Loads for a deformation and its rates (local frame); advances the plastic state of the
    /// hinges, if the bond has them (call once per step).
    #[inline]
    pub(crate) fn loads(&mut self, def: &Deformation, rates: &Rates) -> LocalLoads {
        let (mut ta, mut tb) = (def.theta_a, def.theta_b);
        let mut plastic_work = 0.0;
        if self.params.plastic_moment < Real::INFINITY {
            (ta, tb, plastic_work) = self.flow(ta - self.plastic_a, tb - self.plastic_b);
        }
        let (n, ga, gb) = self.gradients(def.stretch, ta, tb);
        let el = end_loads(n, ga, gb, def);
        let mut out = BondLoads {
            axial: el[0].x,
            shear: m::sqrt(el[0].y * el[0].y + el[0].z * el[0].z),
            twist: el[1].x,
            bending_a: m::sqrt(el[1].y * el[1].y + el[1].z * el[1].z),
            bending_b: m::sqrt(el[3].y * el[3].y + el[3].z * el[3].z),
            plastic_work,
            ..BondLoads::default()
        };
        let dtw = tb.x - ta.x;
        let (kd, ko) = (self.k_direct, self.k_carry);
        let bend = |a: Real, b: Real| kd * (a * a + b * b) + 2.0 * ko * a * b;
        out.strain_energy = 0.5
            * (self.k_axial * def.stretch * def.stretch
                + self.k_twist * dtw * dtw
                + bend(ta.y, tb.y)
                + bend(ta.z, tb.z));
        let mut damping = [Vec3::ZERO; 4];
        if self.beta > 0.0 {
            // Damping: β·K applied to the deformation rates, mapped to moments at the current
            // end rotations.
            let b = self.beta;
            let (n, ga, gb) =
                self.gradients(b * rates.stretch, rates.theta_a * b, rates.theta_b * b);
            damping = end_loads(n, ga, gb, def);
        }
        let p = &self.params;
        out.breaks = if p.axial_failure_only {
            out.axial * self.inv_area >= p.tensile_strength
        } else {
            let (sigma, tau) = self.stresses(&out);
            sigma >= p.tensile_strength || tau >= p.shear_strength
        };
        LocalLoads {
            elastic: el,
            damping,
            out,
        }
    }
}
