//! The small-scale granular flume of SPEC §6: an inclined flume, a reservoir closed by a gate,
//! a coarse-grained sand–gravel release, and a barrier at the flume's end that pushes on a
//! load cell: a rigid plate, a rigid embankment, or a flexible net (a membrane panel clamped at
//! the side walls and the base).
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

mod grains;
mod rig;

pub use grains::{grain_count_estimate, lattice_height, lattice_site, GrainClass, Grains};
pub use rig::{add_grain, add_net, build, capacity, gate_velocity, net_panel, FlumeLayout};

use super::radians;
use crate::error::{Error, Result};
use crate::real::{m, Real, Vec3, PI};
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
            sand_lambda: 16.0,
            gravel_lambda: 2.0,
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
    /// A flexible membrane net normal to the base, clamped at its lateral edges and bottom.
    Net,
}

/// The flexible net (SPEC §6: a shell 3 mm thick, Nets I–III of moduli 2.75e6, 3.0e5 and
/// 1.5e5 N/m², Poisson 0.4, joint damping η = 0.2): corotational membrane triangles with
/// bending hinges ([`crate::membrane`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NetMembrane {
    /// Young's modulus, N/m².
    pub modulus_pa: Real,
    /// Poisson's ratio.
    pub poisson: Real,
    /// Thickness, m.
    pub thickness_m: Real,
    /// Areal density, kg/m² (SPEC gives none: a 3 mm sheet of a rubber-like fabric,
    /// 1100 kg/m³).
    pub areal_density_kg_m2: Real,
    /// Damping ratio η.
    pub damping_ratio: Real,
    /// Target element edge, m (the mesh takes the nearest whole number of cells).
    pub element_m: Real,
    /// Restitution grain–net.
    pub restitution: Real,
}

impl Default for NetMembrane {
    fn default() -> Self {
        NetMembrane {
            modulus_pa: 2.75e6,
            poisson: 0.4,
            thickness_m: 0.003,
            areal_density_kg_m2: 3.3,
            damping_ratio: 0.2,
            element_m: 0.015,
            restitution: 0.2,
        }
    }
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
    /// The net (kind `net`).
    pub net: NetMembrane,
}

impl Default for Barrier {
    fn default() -> Self {
        Barrier {
            kind: BarrierKind::Rigid,
            height_m: 0.3,
            crown_m: 0.06,
            face_deg: 70.0,
            net: NetMembrane::default(),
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
    /// A node of the net.
    pub const NET: u32 = 1 << 21;
}

impl SmallFlumeParams {
    /// Checks the values the types cannot express.
    pub fn check(&self) -> Result<()> {
        let bad = |name, value, constraint| {
            Err(Error::InvalidParameter {
                name,
                value,
                constraint,
            })
        };
        let pos = |x: Real| x.is_finite() && x > 0.0;
        let f = &self.flume;
        if !pos(f.length_m) {
            return bad("flume.length_m", f.length_m, "must be finite and > 0");
        }
        if !pos(f.width_m) {
            return bad("flume.width_m", f.width_m, "must be finite and > 0");
        }
        if !(f.slope_deg > 0.0 && f.slope_deg < 80.0) {
            return bad(
                "flume.slope_deg",
                f.slope_deg,
                "must be between 0 and 80 (both excluded)",
            );
        }
        let r = &self.reservoir;
        if !(pos(r.length_m) && r.length_m < 0.5 * f.length_m) {
            return bad(
                "reservoir.length_m",
                r.length_m,
                "must be > 0 and below flume.length_m / 2",
            );
        }
        if !pos(r.gate_height_m) {
            return bad(
                "reservoir.gate_height_m",
                r.gate_height_m,
                "must be finite and > 0",
            );
        }
        if !pos(r.opening_m) {
            return bad("reservoir.opening_m", r.opening_m, "must be finite and > 0");
        }
        if !pos(r.gate_open_s) {
            return bad(
                "reservoir.gate_open_s",
                r.gate_open_s,
                "must be finite and > 0",
            );
        }
        let g = &self.release;
        if !pos(g.mass_kg) {
            return bad("release.mass_kg", g.mass_kg, "must be finite and > 0");
        }
        if !(0.0..=1.0).contains(&g.sand_fraction) {
            return bad("release.sand_fraction", g.sand_fraction, "must be 0 to 1");
        }
        for (name, d, constraint) in [
            ("release.sand_diameter_m", g.sand_diameter_m, "must be [smallest, largest] with 0 < smallest ≤ largest (the value is the smallest)"),
            ("release.gravel_diameter_m", g.gravel_diameter_m, "must be [smallest, largest] with 0 < smallest ≤ largest (the value is the smallest)"),
        ] {
            if !(pos(d[0]) && d[1].is_finite() && d[1] >= d[0]) {
                return bad(name, d[0], constraint);
            }
        }
        if !pos(g.density_kg_m3) {
            return bad(
                "release.density_kg_m3",
                g.density_kg_m3,
                "must be finite and > 0",
            );
        }
        if !(g.sand_lambda >= 1.0 && g.sand_lambda.is_finite()) {
            return bad(
                "release.sand_lambda",
                g.sand_lambda,
                "must be finite and ≥ 1",
            );
        }
        if !(g.gravel_lambda >= 1.0 && g.gravel_lambda.is_finite()) {
            return bad(
                "release.gravel_lambda",
                g.gravel_lambda,
                "must be finite and ≥ 1",
            );
        }
        let c = &self.contact;
        if !(c.max_overlap > 0.0 && c.max_overlap <= 0.1) {
            return bad(
                "contact.max_overlap",
                c.max_overlap,
                "must be > 0 and at most 0.1 (overlap / diameter)",
            );
        }
        if !pos(c.design_speed_mps) {
            return bad(
                "contact.design_speed_mps",
                c.design_speed_mps,
                "must be finite and > 0",
            );
        }
        if !pos(c.tangential_ratio) {
            return bad(
                "contact.tangential_ratio",
                c.tangential_ratio,
                "must be finite and > 0",
            );
        }
        for (name, v, constraint) in [
            ("contact.rolling", c.rolling, "must be finite and ≥ 0"),
            (
                "contact.friction_grain",
                c.friction_grain,
                "must be finite and ≥ 0",
            ),
            (
                "contact.friction_wall",
                c.friction_wall,
                "must be finite and ≥ 0",
            ),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, v, constraint);
            }
        }
        for (name, e, constraint) in [
            (
                "contact.restitution_grain",
                c.restitution_grain,
                "must be > 0 and at most 1",
            ),
            (
                "contact.restitution_base",
                c.restitution_base,
                "must be > 0 and at most 1",
            ),
            (
                "contact.restitution_rigid",
                c.restitution_rigid,
                "must be > 0 and at most 1",
            ),
            (
                "contact.restitution_embankment",
                c.restitution_embankment,
                "must be > 0 and at most 1",
            ),
        ] {
            if !(e > 0.0 && e <= 1.0) {
                return bad(name, e, constraint);
            }
        }
        let b = &self.barrier;
        if !pos(b.height_m) {
            return bad("barrier.height_m", b.height_m, "must be finite and > 0");
        }
        if b.kind == BarrierKind::Net {
            let n = &b.net;
            if !pos(n.modulus_pa) {
                return bad(
                    "barrier.net.modulus_pa",
                    n.modulus_pa,
                    "must be finite and > 0",
                );
            }
            if !(n.poisson > -1.0 && n.poisson < 0.5) {
                return bad(
                    "barrier.net.poisson",
                    n.poisson,
                    "must be between −1 and 0.5 (both excluded)",
                );
            }
            if !pos(n.thickness_m) {
                return bad(
                    "barrier.net.thickness_m",
                    n.thickness_m,
                    "must be finite and > 0",
                );
            }
            if !pos(n.areal_density_kg_m2) {
                return bad(
                    "barrier.net.areal_density_kg_m2",
                    n.areal_density_kg_m2,
                    "must be finite and > 0",
                );
            }
            if !(n.damping_ratio.is_finite() && n.damping_ratio >= 0.0) {
                return bad(
                    "barrier.net.damping_ratio",
                    n.damping_ratio,
                    "must be finite and ≥ 0",
                );
            }
            if !(n.element_m > 0.0 && n.element_m <= 0.5 * b.height_m.min(f.width_m)) {
                return bad("barrier.net.element_m", n.element_m, "must be > 0 and at most half of the smaller of barrier.height_m and flume.width_m");
            }
            if !(n.restitution > 0.0 && n.restitution <= 1.0) {
                return bad(
                    "barrier.net.restitution",
                    n.restitution,
                    "must be > 0 and at most 1",
                );
            }
        }
        if b.kind == BarrierKind::Embankment {
            if !(b.crown_m >= 0.0 && b.crown_m.is_finite()) {
                return bad("barrier.crown_m", b.crown_m, "must be finite and ≥ 0");
            }
            if !(b.face_deg > 10.0 && b.face_deg <= 90.0) {
                return bad(
                    "barrier.face_deg",
                    b.face_deg,
                    "must be above 10 and at most 90",
                );
            }
        }
        let p = &self.packing;
        if !(p.spacing >= 1.0 && p.spacing <= 3.0) {
            return bad("packing.spacing", p.spacing, "must be 1 to 3");
        }
        if !(p.damping_per_s.is_finite() && p.damping_per_s >= 0.0) {
            return bad(
                "packing.damping_per_s",
                p.damping_per_s,
                "must be finite and ≥ 0",
            );
        }
        if !pos(p.rest_speed_mps) {
            return bad(
                "packing.rest_speed_mps",
                p.rest_speed_mps,
                "must be finite and > 0",
            );
        }
        if !pos(p.max_s) {
            return bad("packing.max_s", p.max_s, "must be finite and > 0");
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

#[cfg(test)]
mod tests {
    use super::*;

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
