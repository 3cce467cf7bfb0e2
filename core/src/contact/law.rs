//! The contact force laws: normal (Hertz or linear) with restitution damping, tangential
//! spring with Coulomb limit and history, and rolling resistance (elastic–plastic spring).

use super::material::{NormalKind, PairLaw};
use crate::num::{Num, V3};
use crate::real::{Real, Vec3};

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

/// [`law`]'s normal law: Hertz–Mindlin.
pub(crate) const HERTZ: u8 = 0;
/// [`law`]'s normal law: linear, clamped.
pub(crate) const LINEAR: u8 = 1;
/// [`law`]'s normal law: the classic spring–dashpot.
pub(crate) const DASHPOT: u8 = 2;

/// The normal law's code for [`law`].
pub(crate) fn normal_code(kind: NormalKind) -> u8 {
    match kind {
        NormalKind::Hertz => HERTZ,
        NormalKind::Linear => LINEAR,
        NormalKind::SpringDashpot => DASHPOT,
    }
}

/// The contact law's constants for one pair of materials (or four lanes of them).
#[derive(Clone, Copy, Debug)]
pub(crate) struct LawParams<T> {
    /// Hertz: E*. Linear: k_n.
    pub stiffness: T,
    /// Hertz: G*. Linear: k_t/k_n.
    pub tangential: T,
    /// Dashpot coefficient α.
    pub alpha: T,
    /// √(k_t/k_n).
    pub damping_ratio: T,
    /// Coulomb friction coefficient.
    pub friction: T,
    /// Rolling resistance coefficient.
    pub rolling: T,
}

impl LawParams<Real> {
    /// The constants of a pair law.
    pub(crate) fn of(law: &PairLaw) -> Self {
        LawParams {
            stiffness: law.stiffness,
            tangential: law.tangential,
            alpha: law.alpha,
            damping_ratio: law.tangential_damping_ratio,
            friction: law.friction,
            rolling: law.rolling,
        }
    }
}

/// A contact point (or four lanes of them), as [`ContactPoint`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Point<T> {
    pub normal: V3<T>,
    pub overlap: T,
    pub lever_1: V3<T>,
    pub lever_2: V3<T>,
    pub rel_velocity: V3<T>,
    pub rel_angvel: V3<T>,
    pub inv_mass: T,
    pub radius: T,
}

/// A contact's history (or four lanes of them), as [`History`], with its last force.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Hist<T> {
    pub tangential: V3<T>,
    pub rolling: V3<T>,
    pub energy: T,
    pub rolling_torque: V3<T>,
    pub last_force: V3<T>,
}

/// A contact's result (or four lanes of them): force on body 1, torques, normal force, and
/// the energy dissipated in the step.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Out<T> {
    pub force: V3<T>,
    pub torque_1: V3<T>,
    pub torque_2: V3<T>,
    pub normal_force: T,
    pub dissipated: T,
}

/// Keeps a history vector in the tangent plane of `n`, with its length unchanged (zero if it
/// was zero or normal to the plane).
#[inline(always)]
fn rotate_into_plane<T: Num>(h: V3<T>, n: V3<T>) -> V3<T> {
    let zero = T::splat(0.0);
    let len2 = h.dot(h);
    let p = h - n.scale(h.dot(n));
    let p2 = p.dot(p);
    let keep = zero.lt(p2);
    // A zero or normal `h` gives 0; `len2/p2` is only used where p2 > 0.
    let scale = T::select(
        keep,
        (len2 / T::select(keep, p2, T::splat(1.0))).sqrt(),
        zero,
    );
    p.scale(scale)
}

/// The contact law for one contact point over a step `dt` (or four side by side): normal
/// (`NORMAL`: [`HERTZ`], [`LINEAR`] or [`DASHPOT`]) with its dashpot, tangential spring with Coulomb limit
/// and history, rolling resistance if `ROLLING`. Updates `hist`; returns the loads and the
/// energy dissipated in this step: the work the contact's forces took from the bodies (the
/// mean of last step's and this step's loads over this step's motion, as velocity Verlet's
/// kinetic energy change does) minus the change of its stored energy, so that damping,
/// sliding, rolling slip and the Mindlin stiffness change all land there and the energy
/// balance closes by construction.
#[inline(always)]
pub(crate) fn law<T: Num, const NORMAL: u8, const ROLLING: bool>(
    law: &LawParams<T>,
    cp: &Point<T>,
    hist: &mut Hist<T>,
    dt: T,
) -> Out<T> {
    let zero = T::splat(0.0);
    let half = T::splat(0.5);
    let n = cp.normal;
    let delta = cp.overlap;
    // Normal: elastic force, tangent stiffness, stored energy.
    let (f_el, k_tan, e_n, k_t) = if NORMAL == HERTZ {
        let sd = (cp.radius * delta).sqrt();
        let f = T::splat(4.0 / 3.0) * law.stiffness * sd * delta;
        (
            f,
            T::splat(2.0) * law.stiffness * sd,
            T::splat(0.4) * f * delta,
            T::splat(8.0) * law.tangential * sd,
        )
    } else {
        let k = law.stiffness;
        (k * delta, k, half * k * delta * delta, law.tangential * k)
    };
    let vn = cp.rel_velocity.dot(n);
    // Dashpots α·√(m*·k): the tangential one from the normal one by √(k_t/k_n).
    let c_n = law.alpha * (k_tan / cp.inv_mass).sqrt();
    let c_t = c_n * law.damping_ratio;
    let f_n = if NORMAL == DASHPOT {
        f_el - c_n * vn
    } else {
        (f_el - c_n * vn).max(zero)
    };

    // Tangential spring with Coulomb limit.
    let vt = cp.rel_velocity - n.scale(vn);
    let xi = rotate_into_plane(hist.tangential, n) + vt.scale(dt);
    let f_t = -(xi.scale(k_t)) - vt.scale(c_t);
    let limit = law.friction * if NORMAL == DASHPOT { f_n.abs() } else { f_n };
    let ft2 = f_t.dot(f_t);
    let slides = (limit * limit).lt(ft2);
    let grip = zero.lt(limit);
    // Sliding: scaled back onto the cone (or zero without friction), and the spring set so
    // that it holds the sliding force.
    let shrink = T::select(
        grip,
        limit / T::select(slides, ft2, T::splat(1.0)).sqrt(),
        zero,
    );
    let f_t = V3::select(slides, f_t.scale(shrink), f_t);
    let held = (f_t + vt.scale(c_t)).scale(-(T::splat(1.0) / k_t));
    let xi = V3::select(slides, V3::select(grip, held, V3::zero()), xi);
    let e_t = half * k_t * xi.dot(xi);
    hist.tangential = xi;

    // Rolling resistance: elastic–plastic spring, k_r = 2.25·k_n·μ_r²·R*² (Ai et al. 2011),
    // limited to μ_r·R*·F_n.
    let (m_r, e_r) = if ROLLING {
        let w = cp.rel_angvel - n.scale(cp.rel_angvel.dot(n));
        let k_r = T::splat(2.25) * k_tan * law.rolling * law.rolling * cp.radius * cp.radius;
        let th = rotate_into_plane(hist.rolling, n) + w.scale(dt);
        let m_r = -(th.scale(k_r));
        let lim = law.rolling * cp.radius * f_n;
        let mr2 = m_r.dot(m_r);
        let over = (lim * lim).lt(mr2);
        let grip = zero.lt(lim);
        let shrink = T::select(grip, lim / T::select(over, mr2, T::splat(1.0)).sqrt(), zero);
        let m_r = V3::select(over, m_r.scale(shrink), m_r);
        let th = V3::select(over, m_r.scale(-(T::splat(1.0) / k_r)), th);
        hist.rolling = th;
        (m_r, half * k_r * th.dot(th))
    } else {
        (V3::zero(), zero)
    };

    let force = n.scale(f_n) + f_t;
    let energy = e_n + e_t + e_r;
    let mut power = (force + hist.last_force).dot(cp.rel_velocity) * half;
    if ROLLING {
        power = power + (m_r + hist.rolling_torque).dot(cp.rel_angvel) * half;
    }
    let dissipated = -(power * dt) - (energy - hist.energy);
    hist.energy = energy;
    hist.rolling_torque = m_r;
    hist.last_force = force;
    Out {
        force,
        torque_1: cp.lever_1.cross(f_t) + m_r,
        torque_2: cp.lever_2.cross(-f_t) - m_r,
        normal_force: f_n,
        dissipated,
    }
}

/// Evaluates the contact law for one contact point over a step `dt`, updating `hist`;
/// `last_force` is the force of the last step (zero for a new contact). Returns the loads
/// and the energy dissipated in this step ([`law`]).
#[inline]
pub fn resolve(
    pair_law: &PairLaw,
    cp: &ContactPoint,
    hist: &mut History,
    last_force: Vec3,
    dt: Real,
) -> (ContactLoads, Real) {
    let v = V3::from_vec;
    let p = Point {
        normal: v(cp.normal),
        overlap: cp.overlap,
        lever_1: v(cp.lever_1),
        lever_2: v(cp.lever_2),
        rel_velocity: v(cp.rel_velocity),
        rel_angvel: v(cp.rel_angvel),
        inv_mass: cp.inv_mass,
        radius: cp.radius,
    };
    let mut h = Hist {
        tangential: v(hist.tangential),
        rolling: v(hist.rolling),
        energy: hist.energy,
        rolling_torque: v(hist.rolling_torque),
        last_force: v(last_force),
    };
    let lp = LawParams::of(pair_law);
    let out = match (pair_law.kind, pair_law.rolling > 0.0) {
        (NormalKind::Hertz, false) => law::<Real, HERTZ, false>(&lp, &p, &mut h, dt),
        (NormalKind::Hertz, true) => law::<Real, HERTZ, true>(&lp, &p, &mut h, dt),
        (NormalKind::Linear, false) => law::<Real, LINEAR, false>(&lp, &p, &mut h, dt),
        (NormalKind::Linear, true) => law::<Real, LINEAR, true>(&lp, &p, &mut h, dt),
        (NormalKind::SpringDashpot, false) => law::<Real, DASHPOT, false>(&lp, &p, &mut h, dt),
        (NormalKind::SpringDashpot, true) => law::<Real, DASHPOT, true>(&lp, &p, &mut h, dt),
    };
    *hist = History {
        tangential: h.tangential.vec(),
        rolling: h.rolling.vec(),
        energy: h.energy,
        rolling_torque: h.rolling_torque.vec(),
    };
    (
        ContactLoads {
            force: out.force.vec(),
            torque_1: out.torque_1.vec(),
            torque_2: out.torque_2.vec(),
            normal_force: out.normal_force,
        },
        out.dissipated,
    )
}
