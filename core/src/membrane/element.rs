//! The membrane triangle's mechanics: a 3-node corotational constant-strain plane-stress
//! element (CST), with Kelvin–Voigt damping of its strain rate.
//!
//! The in-plane deformation gradient is `F = [x₁ − x₀, x₂ − x₀]·D⁻¹` (3 × 2, `D` the reference
//! edges in a 2-D frame of the reference triangle). Its polar decomposition `F = R·U` gives the
//! element's rotation `R` (3 × 2, orthonormal columns) and its stretch `U = √(FᵀF)` (2 × 2,
//! closed form); the strain is the corotated linear one, `ε = U − I` (Biot), so the element is
//! the linear CST in its own rotating frame and a rigid rotation costs nothing. The stress is
//! plane stress `σ = λ·tr(ε)·I + 2μ·ε` (`λ = Eν/(1 − ν²)`, `μ = E/(2(1 + ν))`), the strain
//! energy `A·h·(μ·ε:ε + ½λ·tr(ε)²)`, and the nodal forces its exact gradient (first
//! Piola–Kirchhoff stress `P = R·σ`, the stress being coaxial with `U`), so the elastic forces
//! do no net work over a closed path and the energy account balances.
//!
//! Damping: a viscous stress `τ·(λ·tr(Ė)·I + 2μ·Ė)` of the rate of the Green strain
//! `E = ½(FᵀF − I)` (rotation-free as well; `Ė = ε̇` to first order in the strain),
//! `τ = C/K` with `C = 2η√(m·K)`, i.e. `τ = 2η·√(m/K)`: `m` is the mass one vertex takes from
//! the element (areal density · area / 3) and `K = E·h/(1 − ν²)` the element's membrane
//! stiffness, N/m (the force per unit stretch of a square patch of it, whatever its size).
//! The damping power `A·h·S_v : Ė ≥ 0` is what it dissipates.

use crate::real::{m, Real, Vec3};

/// A triangle's constants, set when it is made (from its reference geometry).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    /// Inverse of the reference edge matrix in the reference frame, row-major 2 × 2.
    pub dm_inv: [Real; 4],
    /// Reference area, m².
    pub area: Real,
}

impl Reference {
    /// The reference of the triangle `x0, x1, x2`; `None` if it is degenerate.
    pub fn of(x0: Vec3, x1: Vec3, x2: Vec3) -> Option<Reference> {
        let (e1, e2) = (x1 - x0, x2 - x0);
        let l1 = e1.length();
        let n = e1.cross(e2);
        let twice = n.length();
        if !(l1 > 0.0) || !(twice > 1e-12 * l1 * l1) {
            return None;
        }
        let u = e1 / l1;
        let v = (n / twice).cross(u);
        // D = [[l1, e2·u], [0, e2·v]] (columns: the two edges in the frame).
        let (a, b, d) = (l1, e2.dot(u), e2.dot(v));
        let det = a * d;
        Some(Reference {
            dm_inv: [d / det, -b / det, 0.0, a / det],
            area: 0.5 * twice,
        })
    }
}

/// Plane-stress elastic constants of a membrane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Elastic {
    /// Lamé's λ for plane stress, `Eν/(1 − ν²)`, Pa.
    pub lambda: Real,
    /// Shear modulus `E/(2(1 + ν))`, Pa.
    pub mu: Real,
}

impl Elastic {
    /// From Young's modulus and Poisson's ratio.
    pub fn new(young: Real, poisson: Real) -> Self {
        Elastic {
            lambda: young * poisson / (1.0 - poisson * poisson),
            mu: young / (2.0 * (1.0 + poisson)),
        }
    }
}

/// A triangle's forces and energy at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Loads {
    /// Force on each vertex, N (elastic and damping).
    pub force: [Vec3; 3],
    /// Strain energy, J.
    pub energy: Real,
    /// Damping power, W (≥ 0).
    pub damping_power: Real,
}

/// `F = [a, b]·M` for 3-vectors `a`, `b` and the 2 × 2 `M` (row-major): its two columns.
#[inline(always)]
fn times(a: Vec3, b: Vec3, m: &[Real; 4]) -> (Vec3, Vec3) {
    (a * m[0] + b * m[2], a * m[1] + b * m[3])
}

/// Symmetric 2 × 2 `(xx, xy, yy)` of a stress from a strain with constants `c`, times `s`.
#[inline(always)]
fn stress(c: &Elastic, e: [Real; 3], s: Real) -> [Real; 3] {
    let tr = c.lambda * (e[0] + e[2]);
    [
        s * (tr + 2.0 * c.mu * e[0]),
        s * 2.0 * c.mu * e[1],
        s * (tr + 2.0 * c.mu * e[2]),
    ]
}

/// Forces and energy of a triangle at positions `x`, velocities `v` (damping time constant
/// `tau`, s; 0 for none), thickness `h`.
#[inline]
pub fn loads(x: [Vec3; 3], v: [Vec3; 3], r: &Reference, c: &Elastic, h: Real, tau: Real) -> Loads {
    let (f0, f1) = times(x[1] - x[0], x[2] - x[0], &r.dm_inv);
    // C = FᵀF (xx, xy, yy) and its square root U = (C + s·I)/t, s = √det C, t = √(tr C + 2s).
    let cm = [f0.dot(f0), f0.dot(f1), f1.dot(f1)];
    let det = cm[0] * cm[2] - cm[1] * cm[1];
    let sq = m::sqrt(det.max(0.0));
    let t = m::sqrt(cm[0] + cm[2] + 2.0 * sq);
    if !(sq > 0.0) || !(t > 0.0) {
        // Collapsed to a line: no stress can be told (the step is far past stability).
        return Loads {
            force: [Vec3::ZERO; 3],
            energy: 0.0,
            damping_power: 0.0,
        };
    }
    let u = [(cm[0] + sq) / t, cm[1] / t, (cm[2] + sq) / t];
    // Biot strain ε = U − I and its stress σ; S = U⁻¹·σ (det U = sq).
    let e = [u[0] - 1.0, u[1], u[2] - 1.0];
    let sb = stress(c, e, 1.0);
    let ui = [u[2] / sq, -u[1] / sq, u[0] / sq];
    // S = U⁻¹·σ: symmetric, σ and U being coaxial.
    let mut sm = [
        ui[0] * sb[0] + ui[1] * sb[1],
        ui[0] * sb[1] + ui[1] * sb[2],
        ui[1] * sb[1] + ui[2] * sb[2],
    ];
    let energy = r.area
        * h
        * (c.mu * (e[0] * e[0] + 2.0 * e[1] * e[1] + e[2] * e[2])
            + 0.5 * c.lambda * (e[0] + e[2]) * (e[0] + e[2]));
    let mut damping_power = 0.0;
    if tau > 0.0 {
        let (g0, g1) = times(v[1] - v[0], v[2] - v[0], &r.dm_inv);
        let rate = [f0.dot(g0), 0.5 * (f0.dot(g1) + f1.dot(g0)), f1.dot(g1)];
        let sv = stress(c, rate, tau);
        damping_power = r.area * h * (sv[0] * rate[0] + 2.0 * sv[1] * rate[1] + sv[2] * rate[2]);
        sm = [sm[0] + sv[0], sm[1] + sv[1], sm[2] + sv[2]];
    }
    // P = F·S (3 × 2); forces on vertices 1, 2: −A·h·P·D⁻ᵀ; vertex 0 balances them.
    let p0 = f0 * sm[0] + f1 * sm[1];
    let p1 = f0 * sm[1] + f1 * sm[2];
    let m = &r.dm_inv;
    let k = -r.area * h;
    let a1 = (p0 * m[0] + p1 * m[1]) * k;
    let a2 = (p0 * m[2] + p1 * m[3]) * k;
    Loads {
        force: [-(a1 + a2), a1, a2],
        energy,
        damping_power,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The checks' precision: the f32 build rounds at 6e-8 relative, so its bounds are those
    /// of single precision (finite differences with a larger step, bounds scaled up).
    const F32: bool = cfg!(feature = "f32");
    const REL: Real = if F32 { 1e-5 } else { 1e-9 };

    fn tri() -> [Vec3; 3] {
        [
            Vec3::new(0.1, -0.2, 0.05),
            Vec3::new(1.1, 0.1, 0.0),
            Vec3::new(0.3, 0.9, 0.2),
        ]
    }

    #[test]
    fn rest_and_rigid_motion_are_free_of_force() {
        let x = tri();
        let r = Reference::of(x[0], x[1], x[2]).unwrap();
        let c = Elastic::new(1e6, 0.3);
        let q = crate::real::Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), 1.1);
        let y = x.map(|p| q * p + Vec3::new(3.0, 1.0, -2.0));
        let l = loads(y, [Vec3::ZERO; 3], &r, &c, 0.01, 0.0);
        // Forces on the scale of E·h = 1e4 N/m.
        let (tol_f, tol_e) = if F32 { (1e-2, 1e-6) } else { (1e-6, 1e-9) };
        for f in l.force {
            assert!(f.length() < tol_f, "{f:?}");
        }
        assert!(l.energy.abs() < tol_e);
    }

    #[test]
    fn forces_are_the_energy_gradient() {
        let x = tri();
        let r = Reference::of(x[0], x[1], x[2]).unwrap();
        let c = Elastic::new(1e6, 0.3);
        let mut y = x;
        y[1] += Vec3::new(0.03, -0.01, 0.02);
        y[2] += Vec3::new(-0.02, 0.04, 0.01);
        let l = loads(y, [Vec3::ZERO; 3], &r, &c, 0.01, 0.0);
        let (eps, tol) = if F32 { (1e-3, 2e-2) } else { (1e-6, 1e-3) };
        for k in 0..3 {
            for d in 0..3 {
                let mut p = y;
                let mut q = y;
                p[k][d] += eps;
                q[k][d] -= eps;
                let ep = loads(p, [Vec3::ZERO; 3], &r, &c, 0.01, 0.0).energy;
                let eq = loads(q, [Vec3::ZERO; 3], &r, &c, 0.01, 0.0).energy;
                let g = -(ep - eq) / (2.0 * eps);
                assert!(
                    (g - l.force[k][d]).abs() < tol * (1.0 + g.abs()),
                    "{k} {d}: {g} vs {}",
                    l.force[k][d]
                );
            }
        }
    }

    /// Corotational: a uniaxial stretch by 20 % of a right triangle (contracted by ν·ε across,
    /// as plane stress lets it) gives the linear stress E·ε, not the Green strain's
    /// E·(ε + ε²/2)·(1 + ε).
    #[test]
    fn stretch_is_linear_in_the_corotated_frame() {
        let x = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let r = Reference::of(x[0], x[1], x[2]).unwrap();
        let (young, nu) = (1e6, 0.3);
        let c = Elastic::new(young, nu);
        let eps = 0.2;
        // Stretched along x, contracted by ν·ε along y (uniaxial plane stress).
        let y = [
            Vec3::ZERO,
            Vec3::X * (1.0 + eps),
            Vec3::Y * (1.0 - nu * eps),
        ];
        let l = loads(y, [Vec3::ZERO; 3], &r, &c, 0.01, 0.0);
        // σ_xx = E·ε (Biot stress, per reference area): the element pulls vertex 1 back with
        // σ_xx·h times half the reference height of the edge opposite vertex 0, E·ε·h/2.
        let want = -young * eps * 0.01 / 2.0;
        assert!(
            (l.force[1].x - want).abs() < REL * want.abs(),
            "{} vs {want}",
            l.force[1].x
        );
        assert!(l.force[2].y.abs() < REL * want.abs(), "{}", l.force[2].y);
    }

    #[test]
    fn damping_dissipates() {
        let x = tri();
        let r = Reference::of(x[0], x[1], x[2]).unwrap();
        let c = Elastic::new(1e6, 0.3);
        let v = [
            Vec3::ZERO,
            Vec3::new(0.5, 0.1, 0.0),
            Vec3::new(0.0, -0.3, 0.2),
        ];
        let l = loads(x, v, &r, &c, 0.01, 1e-3);
        let p: Real = (0..3).map(|k| -l.force[k].dot(v[k])).sum();
        assert!(l.damping_power > 0.0);
        // The power sums products of forces ~1e4 N·s/m that cancel to ~1 W: f32 keeps 1e-4.
        let tol = if F32 { 5e-4 } else { 1e-9 };
        assert!(
            (p - l.damping_power).abs() < tol * (1.0 + p.abs()),
            "{p} vs {}",
            l.damping_power
        );
    }
}
