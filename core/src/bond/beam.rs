//! The Timoshenko beam bond (Edinburgh Bonded Particle Model, SPEC §3).
//!
//! Stiffness of a circular section of radius `r_b`: axial `E·A/L`, torsion `G·J/L` (J = 2I),
//! bending and shear `12EI/(L³(1+Φ))`, `6EI/(L²(1+Φ))`, `(4+Φ)EI/(L(1+Φ))`,
//! `(2−Φ)EI/(L(1+Φ))` with `Φ = 12EI/(κ·G·A·L²)`. In the co-rotated frame the transverse end
//! displacements are zero, so the energy is a function of the stretch and the end rotations
//! alone ([`super::frame`]); the loads are its gradient, mapped to moments, and every bond's
//! end loads balance exactly (ΣF = 0 and ΣM = 0 about any point), which is the check that
//! catches the wrong eighth row of the original EBPM matrix (Chen et al. 2022).
//!
//! Breakage at either end δ: tension `σ_T ≤ F_x/A + r_b·|M_bend|/I`, shear
//! `τ ≤ |M_x|·r_b/(2I) + 4·|F_shear|/(3A)`, from the elastic loads, compared on squares (no
//! square root in the step).
//!
//! Damping is stiffness-proportional, `β·K` applied to the rate of the deformation, taken as
//! its change over the step (`(q − q_prev)/dt`, the rate at the half step, where velocity
//! Verlet's velocities are): the damping loads are the gradient of `β/dt·½Δqᵀ·K·Δq`, and the
//! energy they take in a step, `β/dt·Δqᵀ·K·Δq ≥ 0`, is exactly what is booked.
//!
//! SPEC §3's bond is linear elastic until it breaks, and that is the default. An optional
//! plastic moment `M_p` turns an end into an elastic–perfectly plastic hinge in bending: the
//! energy is `E(θ − θ_p)` with a plastic end rotation `θ_p` (local y and z), and when the
//! bending moment `∂E/∂θ` at an end exceeds `M_p`, `θ_p` grows along it until the moment is
//! `M_p` again (a return mapping with the other end held, alternated over the two ends a fixed
//! number of times). Unloading is elastic and leaves the plastic set; the work `M_p·|Δθ_p|` is
//! reported as plastic work, so the energy balance closes.
//!
//! Linear hardening (issue 20, the fence posts): with a hinge hardening `H` (N·m/rad, 0 by
//! default) the yield moment of an end grows with its accumulated plastic rotation `ᾱ`,
//! `M_y = M_p + H·ᾱ` (isotropic hardening); the return is `Δθ_p = (M_trial − M_y)/(k_d + H)`
//! and the work `(M_p + H·(ᾱ + ½|Δθ_p|))·|Δθ_p|`. With `H = 0` the arithmetic is the
//! perfectly plastic hinge's, bit for bit (that branch is the old code). For a section of
//! a bilinear material (E, tangent E_t) whose plastic curvature spreads over a hinge length
//! `L_h`, `H = E·E_t·I/((E − E_t)·L_h)`: the tangent of moment against total curvature is
//! then `E_t·I` ([`BeamParams::hardening_for`]).

use super::frame::{end_loads, moment, Frame};
use crate::num::{Num, V3};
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
    /// Hardening of the plastic hinges, N·m/rad: the yield moment grows by this much per
    /// radian of accumulated plastic rotation (0: perfectly plastic).
    pub hinge_hardening: Real,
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
            hinge_hardening: 0.0,
        }
    }
    /// A beam of any cross-section given by its area `A` and second moment `I` (a tube, an H
    /// section), of Young's modulus `young` and Poisson's ratio `poisson`: the bond's circle
    /// is given the radius `2·√(I/A)` and a modulus `E·A/(π·r²)`, which keep `E·A` and `E·I`
    /// (and `E/G`, so the shear parameter Φ is the section's with κ of a circle).
    pub fn section(young: Real, poisson: Real, area: Real, inertia: Real) -> Self {
        let radius = 2.0 * m::sqrt(inertia / area);
        let e = young * area / (PI * radius * radius);
        BeamParams::elastic(e, poisson, radius)
    }
    /// The hinge hardening `E·E_t·I/((E − E_t)·L_h)` of a section with bending stiffness
    /// `ei` = E·I of a bilinear material (modulus `young`, tangent `tangent`) whose plastic
    /// curvature spreads over a hinge length `hinge_length` (module doc).
    pub fn hardening_for(ei: Real, young: Real, tangent: Real, hinge_length: Real) -> Real {
        ei * tangent / ((young - tangent) * hinge_length)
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

/// A beam bond with its stiffness precomputed for its rest length, and its plastic state.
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
    /// Accumulated plastic rotation of end a (the hardening variable), rad.
    pub accumulated_a: Real,
    /// Accumulated plastic rotation of end b, rad.
    pub accumulated_b: Real,
}

/// The stiffness of a beam (or of lanes of beams).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Stiffness<T> {
    pub axial: T,
    pub twist: T,
    pub direct: T,
    pub carry: T,
}

impl<T: Num> Stiffness<T> {
    /// Axial force and energy gradients `(n, ∂E/∂θ_a, ∂E/∂θ_b)` for a stretch `u` and end
    /// rotations `ta`, `tb` (the 12×12 Timoshenko matrix with zero transverse end
    /// displacements, which the co-rotated frame guarantees).
    #[inline(always)]
    pub fn gradients(&self, u: T, ta: V3<T>, tb: V3<T>) -> (T, V3<T>, V3<T>) {
        let t = self.twist * (tb.x - ta.x);
        let (kd, ko) = (self.direct, self.carry);
        (
            self.axial * u,
            V3::new(-t, kd * ta.y + ko * tb.y, kd * ta.z + ko * tb.z),
            V3::new(t, ko * ta.y + kd * tb.y, ko * ta.z + kd * tb.z),
        )
    }
    /// `½ qᵀ·K·q` for `q = (u, ta, tb)`: the strain energy of a deformation (or, of a
    /// deformation increment, the quadratic form damping dissipates).
    #[inline(always)]
    pub fn energy(&self, u: T, ta: V3<T>, tb: V3<T>) -> T {
        let dtw = tb.x - ta.x;
        let (kd, ko) = (self.direct, self.carry);
        let two = T::splat(2.0);
        let bend = |a: T, b: T| kd * (a * a + b * b) + two * ko * a * b;
        T::splat(0.5)
            * (self.axial * u * u + self.twist * dtw * dtw + bend(ta.y, tb.y) + bend(ta.z, tb.z))
    }
}

/// Strength of a beam (or lanes of beams).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Strength<T> {
    /// `1 / A`, 1/m².
    pub inv_area: T,
    /// `r_b / I` in the tension criterion, 1/m³ (0 for a bond that fails axially only).
    pub r_over_inertia: T,
    /// `1 / σ_T`, 1/Pa (0: unbreakable).
    pub inv_tensile: T,
    /// `1 / τ`, 1/Pa (0: unbreakable in shear, and for a bond that fails axially only).
    pub inv_shear: T,
}

impl<T: Num> Strength<T> {
    /// The utilisation of the breakage criterion by elastic loads with axial force `n` and
    /// end moments `ma`, `mb` (from [`moment`], before the twist split): the larger of
    /// `σ/σ_T` with `σ = F_x/A + r/I·|M_bend|` at the more bent end and `τ_eff/τ` with
    /// `τ_eff = |M_x|·r/(2I) + 4/(3A)·|F_s|`; 1 or more breaks the bond.
    #[inline(always)]
    pub fn utilisation(&self, n: T, ma: V3<T>, mb: V3<T>, inv_length: T) -> T {
        let bend2 = (ma.y * ma.y + ma.z * ma.z).max(mb.y * mb.y + mb.z * mb.z);
        let r_i = self.r_over_inertia;
        let sigma = n * self.inv_area + r_i * bend2.sqrt();
        // |M_x| = |m_a,x − m_b,x|/2 after the split; F_s = (m_a + m_b)_yz / L.
        let twist = (T::splat(0.5) * (ma.x - mb.x)).abs();
        let (sy, sz) = (ma.y + mb.y, ma.z + mb.z);
        let shear = (sy * sy + sz * sz).sqrt() * inv_length;
        let tau = twist * (T::splat(0.5) * r_i) + T::splat(4.0 / 3.0) * self.inv_area * shear;
        (sigma * self.inv_tensile).max(tau * self.inv_shear)
    }
}

/// One update of a beam (or lanes of beams): what the step needs from it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BeamUpdate<T: Num> {
    /// Force on node b (world); node a gets the opposite.
    pub force_b: V3<T>,
    /// Torque on node a (world).
    pub torque_a: V3<T>,
    /// Torque on node b (world).
    pub torque_b: V3<T>,
    /// Elastic axial force, tension positive, N.
    pub axial: T,
    /// Energy the bond's damping took in this update, J (≥ 0).
    pub dissipated: T,
    /// The utilisation of the breakage criterion ([`Strength::utilisation`]).
    pub utilisation: T,
    /// The breakage criterion was met (utilisation 1 or more).
    pub breaks: T::Mask,
}

/// The deformation a bond had at its last update (for the damping rate).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Deformation<T> {
    /// Stretch `L − L0`, m.
    pub stretch: T,
    /// End a's rotation measure.
    pub theta_a: V3<T>,
    /// End b's rotation measure.
    pub theta_b: V3<T>,
}

/// The beam update for a measured `frame`: the deformation `now` (total), its elastic part
/// (`ta`, `tb`: `now` less the hinges' plastic rotations), the last update's deformation
/// `prev` and `beta_dt = β/dt` (0 when there is no previous update to take a rate from).
#[inline(always)]
pub(crate) fn update<T: Num>(
    frame: &Frame<T>,
    k: &Stiffness<T>,
    strength: &Strength<T>,
    now: &Deformation<T>,
    (ta, tb): (V3<T>, V3<T>),
    prev: &Deformation<T>,
    beta_dt: T,
) -> BeamUpdate<T> {
    let (n, ga, gb) = k.gradients(now.stretch, ta, tb);
    // Damping: β/dt·K·Δq; the energy it takes is β/dt·Δqᵀ·K·Δq = its gradient · Δq.
    let du = now.stretch - prev.stretch;
    let dta = now.theta_a - prev.theta_a;
    let dtb = now.theta_b - prev.theta_b;
    let (nd, gad, gbd) = k.gradients(du * beta_dt, dta.scale(beta_dt), dtb.scale(beta_dt));
    let dissipated = nd * du + gad.dot(dta) + gbd.dot(dtb);
    let (ha, hb) = (frame.half_a, frame.half_b);
    let ma = moment(ha, frame.w_a, ga);
    let mb = moment(hb, frame.w_b, gb);
    let utilisation = strength.utilisation(n, ma, mb, frame.inv_length);
    let ma_total = ma + moment(ha, frame.w_a, gad);
    let mb_total = mb + moment(hb, frame.w_b, gbd);
    let [fb, la, lb] = end_loads(n + nd, ma_total, mb_total, frame.inv_length);
    BeamUpdate {
        force_b: frame.rot.mul(fb),
        torque_a: frame.rot.mul(la),
        torque_b: frame.rot.mul(lb),
        axial: n,
        dissipated,
        utilisation,
        breaks: T::splat(1.0).le(utilisation),
    }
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
            accumulated_a: 0.0,
            accumulated_b: 0.0,
        }
    }

    /// The stiffness.
    #[inline]
    pub(crate) fn stiffness(&self) -> Stiffness<Real> {
        Stiffness {
            axial: self.k_axial,
            twist: self.k_twist,
            direct: self.k_direct,
            carry: self.k_carry,
        }
    }

    /// The strength for the breakage check.
    #[inline]
    pub(crate) fn strength(&self) -> Strength<Real> {
        let p = &self.params;
        let inv = |x: Real| if x < Real::INFINITY { 1.0 / x } else { 0.0 };
        let axial_only = p.axial_failure_only;
        Strength {
            inv_area: self.inv_area,
            r_over_inertia: if axial_only { 0.0 } else { self.r_over_inertia },
            inv_tensile: inv(p.tensile_strength),
            inv_shear: if axial_only {
                0.0
            } else {
                inv(p.shear_strength)
            },
        }
    }

    /// True if the bond has plastic hinges.
    #[inline]
    pub fn is_hinged(&self) -> bool {
        self.params.plastic_moment < Real::INFINITY
    }

    /// Plastic flow at the hinges: returns the elastic end rotations after the flow and the
    /// energy it dissipated (J). `ta`, `tb` are the trial elastic rotations.
    ///
    /// The dissipation is the yield moment times the plastic increment, `M_p·|Δθ_p|`, the
    /// work of perfect plasticity. (The strain energy the return releases, `(M_trial² −
    /// M_p²)/2k_d`, is larger by half the overshoot; velocity Verlet's trapezoid of the end
    /// moments, `½(M_n + M_p)·Δθ`, matches `M_p·|Δθ_p|` while an end keeps flowing, so booking
    /// the released energy instead would drift the balance by O(dt).)
    pub(crate) fn flow(&mut self, ta: Vec3, tb: Vec3) -> (Vec3, Vec3, Real) {
        if self.params.hinge_hardening > 0.0 {
            return self.flow_hardening(ta, tb);
        }
        self.flow_perfect(ta, tb)
    }

    /// [`Self::flow`] of a perfectly plastic hinge (the original law).
    fn flow_perfect(&mut self, mut ta: Vec3, mut tb: Vec3) -> (Vec3, Vec3, Real) {
        let (mp, kd) = (self.params.plastic_moment, self.k_direct);
        let k = self.stiffness();
        // The plastic increment that brings an end's bending moment (the y, z of its energy
        // gradient) back to M_p, with the other end held, if the moment exceeds M_p.
        let hinge_return = |g: V3<Real>| {
            let bending = Vec3::new(0.0, g.y, g.z);
            let excess = bending.length() - mp;
            (excess > 0.0).then(|| bending * (excess / (bending.length() * kd)))
        };
        let mut work = 0.0;
        // Each return leaves its end at M_p and moves the other end's moment by k_o/k_d
        // (|k_o/k_d| ≤ 1/2) of the excess it removed; two rounds over both ends leave at most
        // a small part of an excess, which the next step's return takes up.
        for _ in 0..2 {
            let (_, ga, _) = k.gradients(0.0, V3::from_vec(ta), V3::from_vec(tb));
            let da = hinge_return(ga);
            if let Some(d) = da {
                self.plastic_a += d;
                ta -= d;
                work += mp * d.length();
            }
            let (_, _, gb) = k.gradients(0.0, V3::from_vec(ta), V3::from_vec(tb));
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

    /// [`Self::flow`] with linear isotropic hardening (module doc): the same alternating
    /// return over the two ends, each against its own yield moment `M_p + H·ᾱ`.
    fn flow_hardening(&mut self, mut ta: Vec3, mut tb: Vec3) -> (Vec3, Vec3, Real) {
        let (mp, kd, h) = (
            self.params.plastic_moment,
            self.k_direct,
            self.params.hinge_hardening,
        );
        let k = self.stiffness();
        // The plastic increment that brings an end's bending moment back to its yield
        // moment `my`, and the increment's length, if the moment exceeds it.
        let hinge_return = |g: V3<Real>, my: Real| {
            let bending = Vec3::new(0.0, g.y, g.z);
            let length = bending.length();
            let excess = length - my;
            (excess > 0.0).then(|| {
                let dp = excess / (kd + h);
                (bending * (dp / length), dp)
            })
        };
        let mut work = 0.0;
        for _ in 0..2 {
            let (_, ga, _) = k.gradients(0.0, V3::from_vec(ta), V3::from_vec(tb));
            let da = hinge_return(ga, mp + h * self.accumulated_a);
            if let Some((d, dp)) = da {
                work += (mp + h * (self.accumulated_a + 0.5 * dp)) * dp;
                self.plastic_a += d;
                self.accumulated_a += dp;
                ta -= d;
            }
            let (_, _, gb) = k.gradients(0.0, V3::from_vec(ta), V3::from_vec(tb));
            let db = hinge_return(gb, mp + h * self.accumulated_b);
            if let Some((d, dp)) = db {
                work += (mp + h * (self.accumulated_b + 0.5 * dp)) * dp;
                self.plastic_b += d;
                self.accumulated_b += dp;
                tb -= d;
            }
            if da.is_none() && db.is_none() {
                break;
            }
        }
        (ta, tb, work)
    }
}
