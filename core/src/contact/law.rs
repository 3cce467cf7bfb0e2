//! The contact force laws: normal (Hertz or linear) with restitution damping, tangential
//! spring with Coulomb limit and history, and rolling resistance (elastic–plastic spring).

use super::material::PairLaw;
use crate::real::{m, Real, Vec3};

/// Kinematics of one contact point, as the narrow phase sees it.
#[derive(Clone, Copy, Debug)]
pub struct ContactPoint {
    /// Unit normal pointing from body 2 to body 1.
    pub normal: Vec3,
    /// Overlap δ > 0, m.
    pub overlap: Real,
    /// From body 1's reference point (sphere centre or wire-axis point) to the contact point.
    pub lever_1: Vec3,
    /// From body 2's reference point to the contact point.
    pub lever_2: Vec3,
    /// Velocity of body 1's material at the contact point minus body 2's, m/s.
    pub rel_velocity: Vec3,
    /// Angular velocity of body 1 minus body 2, rad/s.
    pub rel_angvel: Vec3,
    /// Inverse effective mass 1/m*, 1/kg.
    pub inv_mass: Real,
    /// Effective radius R*, m.
    pub radius: Real,
}

/// Contact history carried from step to step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct History {
    /// Tangential spring elongation, m.
    pub tangential: Vec3,
    /// Rolling spring rotation, rad.
    pub rolling: Vec3,
    /// Elastic energy stored in the contact at the end of the last step, J.
    pub energy: Real,
    /// Rolling torque on body 1 in the last step (for the trapezoidal work of this step), N·m.
    pub rolling_torque: Vec3,
}

impl History {
    /// No history.
    pub const EMPTY: History = History {
        tangential: Vec3::ZERO,
        rolling: Vec3::ZERO,
        energy: 0.0,
        rolling_torque: Vec3::ZERO,
    };
}

/// Result of one contact evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactLoads {
    /// Force on body 1 (body 2 receives the opposite), N.
    pub force: Vec3,
    /// Torque on body 1 about its reference point, N·m.
    pub torque_1: Vec3,
    /// Torque on body 2 about its reference point, N·m.
    pub torque_2: Vec3,
    /// Normal force magnitude (≥ 0), N.
    pub normal_force: Real,
}

impl ContactLoads {
    /// No loads.
    pub const EMPTY: ContactLoads = ContactLoads {
        force: Vec3::ZERO,
        torque_1: Vec3::ZERO,
        torque_2: Vec3::ZERO,
        normal_force: 0.0,
    };
}

/// Keeps a history vector in the tangent plane of `n`, with its length unchanged.
#[inline]
fn rotate_into_plane(h: Vec3, n: Vec3) -> Vec3 {
    let len2 = h.length_squared();
    if len2 == 0.0 {
        return h;
    }
    let p = h - n * h.dot(n);
    let p2 = p.length_squared();
    if p2 == 0.0 {
        Vec3::ZERO
    } else {
        p * m::sqrt(len2 / p2)
    }
}

/// Evaluates the contact law for one contact point over a step `dt`, updating `hist`;
/// `last_force` is the force of the last step (zero for a new contact). Returns the loads
/// and the energy dissipated in this step: the work the contact's forces took from the
/// bodies (the mean of last step's and this step's loads over this step's motion, as
/// velocity Verlet's kinetic energy change does) minus the change of its stored energy, so
/// that damping, sliding, rolling slip and the Mindlin stiffness change all land there and
/// the energy balance closes by construction.
#[inline]
pub fn resolve(
    law: &PairLaw,
    cp: &ContactPoint,
    hist: &mut History,
    last_force: Vec3,
    dt: Real,
) -> (ContactLoads, Real) {
    let n = cp.normal;
    let delta = cp.overlap;
    let m_eff = 1.0 / cp.inv_mass;
    // Normal: elastic force, tangent stiffness, stored energy.
    let (f_el, k_tan, e_n, k_t) = if law.hertz {
        let sd = m::sqrt(cp.radius * delta);
        let f = (4.0 / 3.0) * law.stiffness * sd * delta;
        (
            f,
            2.0 * law.stiffness * sd,
            0.4 * f * delta,
            8.0 * law.tangential * sd,
        )
    } else {
        let k = law.stiffness;
        (k * delta, k, 0.5 * k * delta * delta, law.tangential * k)
    };
    let vn = cp.rel_velocity.dot(n);
    // Dashpots α·√(m*·k): the tangential one from the normal one by √(k_t/k_n).
    let c_n = law.alpha * m::sqrt(m_eff * k_tan);
    let c_t = c_n * law.tangential_damping_ratio;
    let f_n = (f_el - c_n * vn).max(0.0);

    // Tangential spring with Coulomb limit.
    let vt = cp.rel_velocity - n * vn;
    let mut xi = rotate_into_plane(hist.tangential, n) + vt * dt;
    let mut f_t = -(xi * k_t) - vt * c_t;
    let limit = law.friction * f_n;
    let ft2 = f_t.length_squared();
    if ft2 > limit * limit {
        if limit > 0.0 {
            f_t *= limit / m::sqrt(ft2);
            xi = -(f_t + vt * c_t) / k_t;
        } else {
            f_t = Vec3::ZERO;
            xi = Vec3::ZERO;
        }
    }
    let e_t = 0.5 * k_t * xi.length_squared();
    hist.tangential = xi;

    // Rolling resistance: elastic–plastic spring, k_r = 2.25·k_n·μ_r²·R*² (Ai et al. 2011),
    // limited to μ_r·R*·F_n.
    let mut m_r = Vec3::ZERO;
    let mut e_r = 0.0;
    if law.rolling > 0.0 {
        let w = cp.rel_angvel - n * cp.rel_angvel.dot(n);
        let k_r = 2.25 * k_tan * law.rolling * law.rolling * cp.radius * cp.radius;
        let mut th = rotate_into_plane(hist.rolling, n) + w * dt;
        m_r = -(th * k_r);
        let lim = law.rolling * cp.radius * f_n;
        let mr2 = m_r.length_squared();
        if mr2 > lim * lim {
            if lim > 0.0 {
                m_r *= lim / m::sqrt(mr2);
                th = -m_r / k_r;
            } else {
                m_r = Vec3::ZERO;
                th = Vec3::ZERO;
            }
        }
        e_r = 0.5 * k_r * th.length_squared();
        hist.rolling = th;
    }

    let force = n * f_n + f_t;
    let energy = e_n + e_t + e_r;
    let power = (force + last_force).dot(cp.rel_velocity) * 0.5
        + (m_r + hist.rolling_torque).dot(cp.rel_angvel) * 0.5;
    let dissipated = -power * dt - (energy - hist.energy);
    hist.energy = energy;
    hist.rolling_torque = m_r;
    (
        ContactLoads {
            force,
            torque_1: cp.lever_1.cross(f_t) + m_r,
            torque_2: cp.lever_2.cross(-f_t) - m_r,
            normal_force: f_n,
        },
        dissipated,
    )
}
