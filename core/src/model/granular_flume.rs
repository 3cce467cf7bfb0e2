//! The small-scale granular flume of SPEC §6: an inclined flume, a reservoir closed by a gate,
//! a coarse-grained sand–gravel release, and a barrier at the flume's end that pushes on a
//! load cell (a rigid plate or a rigid embankment; the flexible nets are not built yet).
//!
//! Frame: the flume's own. x runs down the slope along the base from the reservoir's back
//! wall, y across the flume (`0 ≤ y ≤ width`), z normal to the base. The flume is not rotated:
//! gravity is tilted, `g·(sin θ, 0, −cos θ)`. Every wall is rigid: the base, the two side walls
//! and the back wall are planes; the gate and the barriers are rectangles.
//!
//! What SPEC leaves open, and the choices made here (docs/flume.md gives the reasons):
//! * the reservoir: the first `reservoir.length_m` of the flume, closed by a gate normal to
//!   the base that lifts along z at constant speed, by `opening_m` (the side walls' height)
//!   in `gate_open_s`;
//! * the barriers stand normal to the base; the rigid plate's face and the embankment's
//!   downstream toe are at the flume's end (`flume.length_m`);
//! * the grains: within each sieve class the mass is spread evenly over the diameters (a
//!   straight grading curve), so the number of grains of diameter d goes as d⁻³;
//! * coarse graining: each class's diameters are scaled by its own λ at the same density,
//!   friction, restitution and rolling resistance, so that each class keeps its mass and the
//!   grain count falls as λ³ ([`grain_count_estimate`]);
//! * the contact stiffness: linear, one value for every grain pair and grain–wall pair, set so
//!   that the smallest coarse-grained grain striking a wall at `design_speed_mps` overlaps it
//!   by at most `max_overlap` of its diameter (undamped bound `δ = v·√(m/k)`).

use super::radians;
use crate::contact::{Material, NormalLaw, PairOverride};
use crate::error::{Error, Result};
use crate::node::{Motion, Node};
use crate::real::{m, Real, Vec3, PI};
use crate::sensors::Rng;
use crate::storage::Capacity;
use crate::wall::Wall;
use crate::world::World;
use serde::{Deserialize, Serialize};

/// Everything that defines the small-scale flume model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct SmallFlumeParams {
    /// The flume.
    pub flume: FlumeGeometry,
    /// The reservoir and its gate.
    pub reservoir: Reservoir,
    /// The released material.
    pub release: Release,
    /// Grain contacts.
    pub contact: GrainContact,
    /// The barrier.
    pub barrier: Barrier,
    /// How the release is packed behind the gate.
    pub packing: Packing,
}

/// The flume (SPEC §6).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FlumeGeometry {
    /// Length along the base, m.
    pub length_m: Real,
    /// Width between the side walls, m.
    pub width_m: Real,
    /// Inclination, degrees.
    pub slope_deg: Real,
}

impl Default for FlumeGeometry {
    fn default() -> Self {
        FlumeGeometry {
            length_m: 3.2,
            width_m: 0.325,
            slope_deg: 30.2,
        }
    }
}

/// The reservoir at the flume's head and its gate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Reservoir {
    /// Distance from the back wall to the gate, m.
    pub length_m: Real,
    /// Gate height, m (it must stand above the loose lattice the release is rained from).
    pub gate_height_m: Real,
    /// Height of the opening that frees the whole release, m (the side walls' height).
    pub opening_m: Real,
    /// Time the gate takes to lift by `opening_m`, s; it goes on at that speed until it has
    /// risen by its own height.
    pub gate_open_s: Real,
}

impl Default for Reservoir {
    fn default() -> Self {
        Reservoir {
            length_m: 0.5,
            gate_height_m: 0.6,
            opening_m: 0.3,
            gate_open_s: 0.2,
        }
    }
}

/// The released sand–gravel mixture and its coarse graining.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Release {
    /// Total mass, kg.
    pub mass_kg: Real,
    /// Mass fraction of sand (the rest is gravel).
    pub sand_fraction: Real,
    /// Sand sieve class, smallest and largest diameter, m.
    pub sand_diameter_m: [Real; 2],
    /// Gravel sieve class, m.
    pub gravel_diameter_m: [Real; 2],
    /// Grain density, kg/m³.
    pub density_kg_m3: Real,
    /// Coarse-graining factor of the sand (diameters × λ).
    pub sand_lambda: Real,
    /// Coarse-graining factor of the gravel.
    pub gravel_lambda: Real,
    /// Seed of the grain sizes and of the loose lattice's jitter.
    pub seed: u64,
}

impl Default for Release {
    fn default() -> Self {
        Release {
            mass_kg: 25.0,
            sand_fraction: 0.5,
            sand_diameter_m: [0.5e-3, 1.0e-3],
            gravel_diameter_m: [4.0e-3, 8.0e-3],
            density_kg_m3: 2650.0,
            sand_lambda: 12.0,
            gravel_lambda: 1.5,
            seed: 1,
        }
    }
}

/// Grain contact parameters (SPEC §6: linear spring–dashpot normal, linear tangential spring
/// of the same stiffness with a Coulomb limit, rolling resistance, restitution per pair).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GrainContact {
    /// Largest overlap of the smallest grain on a wall at `design_speed_mps`, as a fraction of
    /// its diameter: sets the normal stiffness.
    pub max_overlap: Real,
    /// Impact speed the stiffness is designed for, m/s (the flow's front speed).
    pub design_speed_mps: Real,
    /// Tangential over normal stiffness.
    pub tangential_ratio: Real,
    /// Rolling resistance coefficient (every pair).
    pub rolling: Real,
    /// Friction grain–grain.
    pub friction_grain: Real,
    /// Friction grain–flume (base, side walls, gate) and grain–barrier.
    pub friction_wall: Real,
    /// Restitution grain–grain.
    pub restitution_grain: Real,
    /// Restitution grain–flume (base, side walls, gate).
    pub restitution_base: Real,
    /// Restitution grain–rigid barrier.
    pub restitution_rigid: Real,
    /// Restitution grain–embankment.
    pub restitution_embankment: Real,
}

impl Default for GrainContact {
    fn default() -> Self {
        GrainContact {
            max_overlap: 0.02,
            design_speed_mps: 3.4,
            tangential_ratio: 1.0,
            rolling: 0.45,
            friction_grain: 0.66,
            friction_wall: 0.48,
            restitution_grain: 0.15,
            restitution_base: 0.55,
            restitution_rigid: 0.55,
            restitution_embankment: 0.3,
        }
    }
}

/// Which barrier closes the flume.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum BarrierKind {
    /// A steel plate normal to the base.
    #[default]
    Rigid,
    /// A rigid trapezoidal embankment.
    Embankment,
}

/// The barrier at the flume's end.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Barrier {
    /// Kind.
    pub kind: BarrierKind,
    /// Height of the plate or embankment, m.
    pub height_m: Real,
    /// Embankment crown width, m.
    pub crown_m: Real,
    /// Embankment face angle to the base, degrees.
    pub face_deg: Real,
}

impl Default for Barrier {
    fn default() -> Self {
        Barrier {
            kind: BarrierKind::Rigid,
            height_m: 0.3,
            crown_m: 0.06,
            face_deg: 70.0,
        }
    }
}

/// How the release is packed: grains on a loose jittered lattice in the reservoir rain down
/// under gravity with global damping until they are at rest (rms speed below
/// `rest_speed_mps`) or the time is up.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Packing {
    /// Lattice spacing over the largest grain diameter.
    pub spacing: Real,
    /// Global damping while packing, 1/s.
    pub damping_per_s: Real,
    /// Packing stops once the grains' rms speed is below this, m/s.
    pub rest_speed_mps: Real,
    /// Longest packing time, s.
    pub max_s: Real,
}

impl Default for Packing {
    fn default() -> Self {
        Packing {
            spacing: 1.1,
            damping_per_s: 10.0,
            rest_speed_mps: 0.02,
            max_s: 1.0,
        }
    }
}

/// Tags of the flume's nodes (grains carry `GRAIN | class`).
pub mod tags {
    /// A grain.
    pub const GRAIN: u32 = 1 << 20;
    /// Class bit: gravel (absent: sand).
    pub const GRAVEL: u32 = 1;
}

/// A grain size class.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GrainClass {
    /// Sand.
    Sand,
    /// Gravel.
    Gravel,
}

/// Where things are in a built flume.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlumeLayout {
    /// The gate wall.
    pub gate: u32,
    /// The barrier's walls (`first..first + count`): what the load cell carries.
    pub barrier_walls: (u32, u32),
    /// x of the barrier's upstream face at the base, m.
    pub barrier_x_m: Real,
    /// The grains' material.
    pub grain_material: u8,
    /// The grain–grain contact stiffness, N/m.
    pub stiffness_n_per_m: Real,
}

impl SmallFlumeParams {
    /// Checks the values the types cannot express.
    pub fn check(&self) -> Result<()> {
        let bad = |name, value| Err(Error::InvalidParameter { name, value });
        let pos = |x: Real| x.is_finite() && x > 0.0;
        let f = &self.flume;
        if !pos(f.length_m) {
            return bad("flume.length_m (> 0)", f.length_m);
        }
        if !pos(f.width_m) {
            return bad("flume.width_m (> 0)", f.width_m);
        }
        if !(f.slope_deg > 0.0 && f.slope_deg < 80.0) {
            return bad("flume.slope_deg (0 < θ < 80)", f.slope_deg);
        }
        let r = &self.reservoir;
        if !(pos(r.length_m) && r.length_m < 0.5 * f.length_m) {
            return bad(
                "reservoir.length_m (0 < L < flume.length_m / 2)",
                r.length_m,
            );
        }
        if !pos(r.gate_height_m) {
            return bad("reservoir.gate_height_m (> 0)", r.gate_height_m);
        }
        if !pos(r.opening_m) {
            return bad("reservoir.opening_m (> 0)", r.opening_m);
        }
        if !pos(r.gate_open_s) {
            return bad("reservoir.gate_open_s (> 0)", r.gate_open_s);
        }
        let g = &self.release;
        if !pos(g.mass_kg) {
            return bad("release.mass_kg (> 0)", g.mass_kg);
        }
        if !(0.0..=1.0).contains(&g.sand_fraction) {
            return bad("release.sand_fraction (0 to 1)", g.sand_fraction);
        }
        for (name, d) in [
            (
                "release.sand_diameter_m (0 < smallest ≤ largest)",
                g.sand_diameter_m,
            ),
            (
                "release.gravel_diameter_m (0 < smallest ≤ largest)",
                g.gravel_diameter_m,
            ),
        ] {
            if !(pos(d[0]) && d[1].is_finite() && d[1] >= d[0]) {
                return bad(name, d[0]);
            }
        }
        if !pos(g.density_kg_m3) {
            return bad("release.density_kg_m3 (> 0)", g.density_kg_m3);
        }
        if !(g.sand_lambda >= 1.0 && g.sand_lambda.is_finite()) {
            return bad("release.sand_lambda (≥ 1)", g.sand_lambda);
        }
        if !(g.gravel_lambda >= 1.0 && g.gravel_lambda.is_finite()) {
            return bad("release.gravel_lambda (≥ 1)", g.gravel_lambda);
        }
        let c = &self.contact;
        if !(c.max_overlap > 0.0 && c.max_overlap <= 0.1) {
            return bad("contact.max_overlap (0 < δ/d ≤ 0.1)", c.max_overlap);
        }
        if !pos(c.design_speed_mps) {
            return bad("contact.design_speed_mps (> 0)", c.design_speed_mps);
        }
        if !pos(c.tangential_ratio) {
            return bad("contact.tangential_ratio (> 0)", c.tangential_ratio);
        }
        for (name, v) in [
            ("contact.rolling (≥ 0)", c.rolling),
            ("contact.friction_grain (≥ 0)", c.friction_grain),
            ("contact.friction_wall (≥ 0)", c.friction_wall),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, v);
            }
        }
        for (name, e) in [
            ("contact.restitution_grain (0 < e ≤ 1)", c.restitution_grain),
            ("contact.restitution_base (0 < e ≤ 1)", c.restitution_base),
            ("contact.restitution_rigid (0 < e ≤ 1)", c.restitution_rigid),
            (
                "contact.restitution_embankment (0 < e ≤ 1)",
                c.restitution_embankment,
            ),
        ] {
            if !(e > 0.0 && e <= 1.0) {
                return bad(name, e);
            }
        }
        let b = &self.barrier;
        if !pos(b.height_m) {
            return bad("barrier.height_m (> 0)", b.height_m);
        }
        if b.kind == BarrierKind::Embankment {
            if !(b.crown_m >= 0.0 && b.crown_m.is_finite()) {
                return bad("barrier.crown_m (≥ 0)", b.crown_m);
            }
            if !(b.face_deg > 10.0 && b.face_deg <= 90.0) {
                return bad("barrier.face_deg (10 < angle ≤ 90)", b.face_deg);
            }
        }
        let p = &self.packing;
        if !(p.spacing >= 1.0 && p.spacing <= 3.0) {
            return bad("packing.spacing (1 to 3)", p.spacing);
        }
        if !(p.damping_per_s.is_finite() && p.damping_per_s >= 0.0) {
            return bad("packing.damping_per_s (≥ 0)", p.damping_per_s);
        }
        if !pos(p.rest_speed_mps) {
            return bad("packing.rest_speed_mps (> 0)", p.rest_speed_mps);
        }
        if !pos(p.max_s) {
            return bad("packing.max_s (> 0)", p.max_s);
        }
        Ok(())
    }

    /// Gravity in the flume frame, m/s².
    pub fn gravity(&self) -> Vec3 {
        let t = radians(self.flume.slope_deg);
        Vec3::new(9.81 * m::sin(t), 0.0, -9.81 * m::cos(t))
    }

    /// The coarse-grained diameter range of a class, m.
    pub fn class_diameters(&self, class: GrainClass) -> [Real; 2] {
        let g = &self.release;
        match class {
            GrainClass::Sand => [
                g.sand_lambda * g.sand_diameter_m[0],
                g.sand_lambda * g.sand_diameter_m[1],
            ],
            GrainClass::Gravel => [
                g.gravel_lambda * g.gravel_diameter_m[0],
                g.gravel_lambda * g.gravel_diameter_m[1],
            ],
        }
    }

    /// The classes present (a fraction of 0 or 1 leaves one out).
    fn class_masses(&self) -> [(GrainClass, Real); 2] {
        let g = &self.release;
        [
            (GrainClass::Sand, g.mass_kg * g.sand_fraction),
            (GrainClass::Gravel, g.mass_kg * (1.0 - g.sand_fraction)),
        ]
    }

    /// Smallest and largest coarse-grained diameter of the release, m.
    pub fn diameter_range(&self) -> [Real; 2] {
        let mut lo = Real::INFINITY;
        let mut hi: Real = 0.0;
        for (class, mass) in self.class_masses() {
            if mass > 0.0 {
                let d = self.class_diameters(class);
                lo = lo.min(d[0]);
                hi = hi.max(d[1]);
            }
        }
        [lo, hi]
    }

    /// The grain–grain (and grain–wall) normal stiffness, N/m: the smallest grain (mass m)
    /// striking a wall at `v` overlaps it by `v·√(m/k)` undamped; that is set to
    /// `max_overlap · d_min`.
    pub fn stiffness_n_per_m(&self) -> Real {
        let d = self.diameter_range()[0];
        let mass = self.release.density_kg_m3 * PI / 6.0 * d * d * d;
        let v = self.contact.design_speed_mps;
        let delta = self.contact.max_overlap * d;
        mass * v * v / (delta * delta)
    }
}

impl SmallFlumeParams {
    /// The shortest contact: two of the smallest grains, `π·√(m*/k)` (undamped), s.
    pub fn shortest_contact_s(&self) -> Real {
        let d = self.diameter_range()[0];
        let m_eff = 0.5 * self.release.density_kg_m3 * PI / 6.0 * d * d * d;
        PI * m::sqrt(m_eff / self.stiffness_n_per_m())
    }

    /// The time step a dense granular flow takes: a tenth of the shortest contact (the
    /// single-contact stability limit `2/ω` is 0.64 of it, but a grain in a packing is held by
    /// several contacts at once and the dashpot of e = 0.15 is near critical), s.
    pub fn granular_dt_s(&self) -> Real {
        self.shortest_contact_s() / STEPS_PER_CONTACT
    }
}

/// Time steps per shortest contact ([`SmallFlumeParams::granular_dt_s`]).
pub const STEPS_PER_CONTACT: Real = 10.0;

/// Mean grain volume of a class whose mass is spread evenly over `[d0, d1]` (number ∝ d⁻³),
/// m³.
fn mean_volume(d: [Real; 2]) -> Real {
    let [a, b] = d;
    if b - a < 1e-12 * b {
        return PI / 6.0 * a * a * a;
    }
    // ⟨d³⟩ = ∫ d³·d⁻³ / ∫ d⁻³ = (b − a) / ((a⁻² − b⁻²) / 2).
    PI / 6.0 * (b - a) / (0.5 * (1.0 / (a * a) - 1.0 / (b * b)))
}

/// The number of grains the release takes, estimated from the mean grain volumes (the drawn
/// count differs by sampling; [`Grains`] gives the exact one).
pub fn grain_count_estimate(p: &SmallFlumeParams) -> usize {
    let rho = p.release.density_kg_m3;
    let mut n = 0.0;
    for (class, mass) in p.class_masses() {
        if mass > 0.0 {
            n += mass / (rho * mean_volume(p.class_diameters(class)));
        }
    }
    n as usize
}

/// The release's grains, drawn in order from the seed: at each draw the class is chosen with
/// the probability of its share of the mass still to place, and its diameter from the class's
/// distribution (mass spread evenly over the sieve range: inverse transform of the d⁻³ number
/// density). A class stops once its mass is reached; so each class's mass is met to within
/// its last grain.
#[derive(Clone, Debug)]
pub struct Grains {
    left: [Real; 2],
    ranges: [[Real; 2]; 2],
    rho: Real,
    rng: Rng,
}

impl Grains {
    /// The grains of `p`.
    pub fn new(p: &SmallFlumeParams) -> Self {
        let masses = p.class_masses();
        Grains {
            left: [masses[0].1, masses[1].1],
            ranges: [
                p.class_diameters(GrainClass::Sand),
                p.class_diameters(GrainClass::Gravel),
            ],
            rho: p.release.density_kg_m3,
            rng: Rng::new(p.release.seed, 0x6772_6169_6e73),
        }
    }
}

impl Iterator for Grains {
    /// Diameter (m) and class.
    type Item = (Real, GrainClass);

    fn next(&mut self) -> Option<Self::Item> {
        let total = self.left[0].max(0.0) + self.left[1].max(0.0);
        if total <= 0.0 {
            return None;
        }
        let u = self.rng.uniform();
        let k = if self.left[0] > 0.0 && (self.left[1] <= 0.0 || u * total < self.left[0]) {
            0
        } else {
            1
        };
        let [a, b] = self.ranges[k];
        let v = self.rng.uniform();
        let d = if b - a < 1e-12 * b {
            a
        } else {
            let (ia, ib) = (1.0 / (a * a), 1.0 / (b * b));
            1.0 / m::sqrt(ia - v * (ia - ib))
        };
        self.left[k] -= self.rho * PI / 6.0 * d * d * d;
        let class = if k == 0 {
            GrainClass::Sand
        } else {
            GrainClass::Gravel
        };
        Some((d, class))
    }
}

/// Storage for the flume with `grains` grains.
pub fn capacity(grains: usize) -> Capacity {
    Capacity {
        nodes: grains,
        bonds: 0,
        walls: 9,
        shapes: grains,
        pairs: 24 * grains + 64,
    }
}

/// The loose lattice the grains start from: site `i` of a simple cubic lattice of spacing
/// `packing.spacing ×` the largest diameter filling the reservoir floor row by row (y fastest,
/// then x) and layer by layer upwards, each site jittered by up to a tenth of the spacing.
/// Returns the centre of site `i`.
pub fn lattice_site(p: &SmallFlumeParams, i: usize, rng: &mut Rng) -> Vec3 {
    let s = p.packing.spacing * p.diameter_range()[1];
    let ny = ((p.flume.width_m / s) as usize).max(1);
    let nx = ((p.reservoir.length_m / s) as usize).max(1);
    let (j, rest) = (i % ny, i / ny);
    let (k, layer) = (rest % nx, rest / nx);
    let jit = 0.1 * (s - p.diameter_range()[1]);
    let mut r = || (2.0 * rng.uniform() - 1.0) * jit;
    Vec3::new(
        (k as Real + 0.5) * s + r(),
        (j as Real + 0.5) * s + r(),
        (layer as Real + 0.5) * s + r(),
    )
}

/// Height of the lattice of `n` grains, m.
pub fn lattice_height(p: &SmallFlumeParams, n: usize) -> Real {
    let s = p.packing.spacing * p.diameter_range()[1];
    let ny = ((p.flume.width_m / s) as usize).max(1);
    let nx = ((p.reservoir.length_m / s) as usize).max(1);
    n.div_ceil(nx * ny) as Real * s
}

/// Adds the flume's materials and walls (base, side walls, back wall, gate, barrier) to an
/// empty world. The grains come after ([`add_grain`]).
pub fn build_rig(world: &mut World<'_>, p: &SmallFlumeParams) -> Result<FlumeLayout> {
    p.check()?;
    let c = &p.contact;
    let k = p.stiffness_n_per_m();
    // Every material carries 2k: two in series give k (grain–grain and grain–wall alike).
    let mat = |friction, restitution| Material {
        law: NormalLaw::SpringDashpot {
            normal_stiffness: 2.0 * k,
            tangential_ratio: c.tangential_ratio,
        },
        young: 1.0e9,
        poisson: 0.3,
        friction,
        restitution,
        rolling: c.rolling,
    };
    let grain = world.add_material(mat(c.friction_grain, c.restitution_grain))?;
    let flume = world.add_material(mat(c.friction_wall, c.restitution_base))?;
    let rigid = world.add_material(mat(c.friction_wall, c.restitution_rigid))?;
    let bank = world.add_material(mat(c.friction_wall, c.restitution_embankment))?;
    for (other, friction, restitution) in [
        (grain, c.friction_grain, c.restitution_grain),
        (flume, c.friction_wall, c.restitution_base),
        (rigid, c.friction_wall, c.restitution_rigid),
        (bank, c.friction_wall, c.restitution_embankment),
    ] {
        world.set_pair(PairOverride {
            a: grain,
            b: other,
            friction,
            restitution,
            rolling: c.rolling,
        })?;
    }
    let (l, w) = (p.flume.length_m, p.flume.width_m);
    for (point, normal) in [
        (Vec3::ZERO, Vec3::Z),
        (Vec3::ZERO, Vec3::Y),
        (Vec3::new(0.0, w, 0.0), -Vec3::Y),
        (Vec3::ZERO, Vec3::X),
    ] {
        world.add_wall(Wall::plane(point, normal).with_material(flume))?;
    }
    let r = &p.reservoir;
    let gate = world.add_wall(
        Wall::rect(
            Vec3::new(r.length_m, 0.5 * w, 0.5 * r.gate_height_m),
            -Vec3::X,
            Vec3::Y,
            0.5 * w + 0.01,
            0.5 * r.gate_height_m,
        )
        .with_material(flume),
    )?;
    let b = &p.barrier;
    let half_w = 0.5 * w + 0.01;
    let first = world.walls().len() as u32;
    let barrier_x_m = match b.kind {
        BarrierKind::Rigid => {
            world.add_wall(
                Wall::rect(
                    Vec3::new(l, 0.5 * w, 0.5 * b.height_m),
                    -Vec3::X,
                    Vec3::Y,
                    half_w,
                    0.5 * b.height_m,
                )
                .with_material(rigid),
            )?;
            l
        }
        BarrierKind::Embankment => {
            let a = radians(b.face_deg);
            let run = b.height_m * m::cos(a) / m::sin(a);
            let toe = l - b.crown_m - 2.0 * run;
            let slant = 0.5 * b.height_m / m::sin(a);
            let h = b.height_m;
            // Upstream face, crown, downstream face.
            for (centre, normal) in [
                (
                    Vec3::new(toe + 0.5 * run, 0.5 * w, 0.5 * h),
                    Vec3::new(-m::sin(a), 0.0, m::cos(a)),
                ),
                (Vec3::new(toe + run + 0.5 * b.crown_m, 0.5 * w, h), Vec3::Z),
                (
                    Vec3::new(l - 0.5 * run, 0.5 * w, 0.5 * h),
                    Vec3::new(m::sin(a), 0.0, m::cos(a)),
                ),
            ] {
                let half_v = if normal == Vec3::Z {
                    0.5 * b.crown_m
                } else {
                    slant
                };
                world.add_wall(
                    Wall::rect(centre, normal, Vec3::Y, half_w, half_v).with_material(bank),
                )?;
            }
            toe
        }
    };
    let count = world.walls().len() as u32 - first;
    Ok(FlumeLayout {
        gate,
        barrier_walls: (first, count),
        barrier_x_m,
        grain_material: grain,
        stiffness_n_per_m: k,
    })
}

/// Adds a grain of diameter `d` at `pos`, at rest.
pub fn add_grain(
    world: &mut World<'_>,
    p: &SmallFlumeParams,
    layout: &FlumeLayout,
    pos: Vec3,
    d: Real,
    class: GrainClass,
) -> Result<u32> {
    let tag = tags::GRAIN
        | match class {
            GrainClass::Sand => 0,
            GrainClass::Gravel => tags::GRAVEL,
        };
    world.add_node(
        Node::sphere(pos, 0.5 * d, p.release.density_kg_m3)
            .with_material(layout.grain_material)
            .with_motion(Motion::Free)
            .with_tag(tag),
    )
}

/// The gate's velocity at time `t` after the start of the opening: it lifts along z at
/// `opening_m / gate_open_s` until it has risen by its own height, then stops.
pub fn gate_velocity(p: &SmallFlumeParams, t: Real) -> Vec3 {
    let r = &p.reservoir;
    let speed = r.opening_m / r.gate_open_s;
    if t >= 0.0 && t * speed < r.gate_height_m {
        Vec3::Z * speed
    } else {
        Vec3::ZERO
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grains_meet_each_class_mass_within_a_grain() {
        let p = SmallFlumeParams {
            release: Release {
                mass_kg: 2.0,
                ..Release::default()
            },
            ..SmallFlumeParams::default()
        };
        let rho = p.release.density_kg_m3;
        let mut mass = [0.0; 2];
        let mut n = 0;
        for (d, class) in Grains::new(&p) {
            let k = (class == GrainClass::Gravel) as usize;
            let r = p.class_diameters(class);
            assert!(d >= r[0] * (1.0 - 1e-12) && d <= r[1] * (1.0 + 1e-12));
            mass[k] += rho * PI / 6.0 * d * d * d;
            n += 1;
        }
        let largest = rho * PI / 6.0 * {
            let d = p.diameter_range()[1];
            d * d * d
        };
        for m in mass {
            assert!((m - 1.0).abs() <= largest, "class mass {m}");
        }
        // The estimate from the mean volumes is a sampling mean: within 5 % of the draw at
        // this size (thousands of grains).
        let est = grain_count_estimate(&p) as f64;
        assert!(
            (n as f64 - est).abs() < 0.05 * est,
            "{n} grains, {est} estimated"
        );
    }

    #[test]
    fn stiffness_gives_the_stated_overlap() {
        let p = SmallFlumeParams::default();
        let d = p.diameter_range()[0];
        let mass = p.release.density_kg_m3 * PI / 6.0 * d * d * d;
        let k = p.stiffness_n_per_m();
        let delta = p.contact.design_speed_mps * m::sqrt(mass / k);
        assert!((delta / d - p.contact.max_overlap).abs() < 1e-12);
    }
}
