//! Parameters of the barrier models with the defaults of SPEC §4, and the reasoning behind
//! every value SPEC leaves open. Field names carry their units; the host reads them straight
//! from scenario files (serde, unknown keys refused).

use crate::real::{Real, PI};
use serde::{Deserialize, Serialize};

/// Contact material parameters (Hertz–Mindlin).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialParams {
    /// Young's modulus, Pa.
    pub young_pa: Real,
    /// Poisson's ratio.
    pub poisson: Real,
}

/// Friction and restitution of one pair of materials.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairParams {
    /// Coulomb friction coefficient.
    pub friction: Real,
    /// Coefficient of restitution.
    pub restitution: Real,
    /// Rolling resistance coefficient.
    #[serde(default)]
    pub rolling: Real,
}

/// Contact materials of the rockfall test.
///
/// * Steel (rings, rope, shackles, posts, flume base): E = 210 GPa, ν = 0.3.
/// * Granite (boulder): E = 50 GPa, ν = 0.25 (intact granite, 40–70 GPa).
/// * Steel–steel: μ = 0.2 (dry galvanised wire on wire, 0.15–0.3 in wire-rope practice),
///   e = 0.6 (steel impacts at a few m/s).
/// * Granite–steel: μ = 0.4 (dry rock on steel, 0.35–0.5), e = 0.5 (normal restitution of
///   rock blocks on steel plates in rockfall tests, 0.4–0.6).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Materials {
    /// Steel.
    pub steel: MaterialParams,
    /// Granite.
    pub granite: MaterialParams,
    /// Steel against steel.
    pub steel_steel: PairParams,
    /// Granite against steel.
    pub granite_steel: PairParams,
}

impl Default for Materials {
    fn default() -> Self {
        Materials {
            steel: MaterialParams {
                young_pa: 2.1e11,
                poisson: 0.3,
            },
            granite: MaterialParams {
                young_pa: 5.0e10,
                poisson: 0.25,
            },
            steel_steel: PairParams {
                friction: 0.2,
                restitution: 0.6,
                rolling: 0.0,
            },
            granite_steel: PairParams {
                friction: 0.4,
                restitution: 0.5,
                rolling: 0.0,
            },
        }
    }
}

/// The law of a ring's bonds (SPEC §3, "Ring law").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RingLaw {
    /// Elasto-plastic in bending: each bond end yields as a plastic hinge at the wire
    /// bundle's plastic moment ([`RingParams::plastic_moment`]) and the bond breaks when its
    /// axial force reaches the bundle's tensile capacity ([`RingParams::break_force`]). The
    /// default.
    Hinged,
    /// The seed's model: SPEC §3's bond, linear elastic until its combined criterion at σ_T
    /// (or τ) is met. It cannot converge in the ring discretisation (docs/barrier-model.md).
    Elastic,
}

/// One steel ring (SPEC §4: 300 mm, 7 windings of 3 mm wire, the calibrated bond).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RingParams {
    /// Ring (centre-line) diameter, m.
    pub diameter_m: Real,
    /// Nodes per ring (see the convergence study in docs/barrier-model.md).
    pub nodes: u32,
    /// Wire diameter, m (lumped mass).
    pub wire_diameter_m: Real,
    /// Windings of wire in the bundle.
    pub windings: u32,
    /// Steel density, kg/m³.
    pub density_kg_m3: Real,
    /// Calibrated bond radius r_b, m.
    pub bond_radius_m: Real,
    /// Calibrated bond modulus E_b, Pa.
    pub bond_young_pa: Real,
    /// Poisson's ratio of the bond (G = E/(2(1+ν))).
    pub bond_poisson: Real,
    /// The bonds' law: `"hinged"` (the default) or `"elastic"` (the seed's).
    pub law: RingLaw,
    /// Yield (0.2 % proof) strength of the wire, Pa: sets the plastic moment of the hinged
    /// law.
    pub wire_yield_strength_pa: Real,
    /// Tensile strength of the wire, Pa: sets the break force of the hinged law.
    pub wire_tensile_strength_pa: Real,
    /// The seed's calibrated tensile strength σ_T, Pa (elastic law only).
    pub tensile_strength_pa: Real,
    /// The seed's shear strength τ, Pa (elastic law only; SPEC gives none: σ_T/√3, the von
    /// Mises ratio).
    pub shear_strength_pa: Real,
    /// Damping ratio of each bond's axial mode.
    pub bond_damping_ratio: Real,
    /// Saddle amplitude a of the ring shape z = −a·sin 2φ, m (SPEC: 0.035).
    pub saddle_m: Real,
    /// Contact capsule radius of the wire bundle, m; 0 = `r_w·√n_w` (the radius of a circle of
    /// the bundle's wire area: 3.97 mm for 7 × 3 mm).
    pub capsule_radius_m: Real,
    /// `"fine"` (the default: `nodes` nodes), `"coarse"` (the octagon of `coarse`) or
    /// `"link"` (the calibrated link ring: four link nodes and four ring loops).
    pub model: super::RingModel,
    /// The coarse ring's node count and calibration (used when `model = "coarse"`).
    pub coarse: super::CoarseRing,
}

impl Default for RingParams {
    fn default() -> Self {
        RingParams {
            diameter_m: 0.3,
            nodes: 36,
            wire_diameter_m: 0.003,
            windings: 7,
            density_kg_m3: 7850.0,
            bond_radius_m: 0.002,
            bond_young_pa: 1.6e11,
            bond_poisson: 0.3,
            law: RingLaw::Hinged,
            // Ring-net wire is high-tensile steel wire of the 1770 MPa grade (EN 10264-2
            // grades for rope wire: 1570–1960 MPa; SPEC says "high-grade"); its 0.2 % proof
            // strength is taken as 0.85 of it, the usual ratio for cold-drawn patented wire.
            // Neither is fitted to a test.
            wire_yield_strength_pa: 1.5e9,
            wire_tensile_strength_pa: 1.77e9,
            tensile_strength_pa: 2.1e10,
            shear_strength_pa: 2.1e10 / 1.732_050_8,
            bond_damping_ratio: 0.02,
            saddle_m: 0.035,
            capsule_radius_m: 0.0,
            model: super::RingModel::Fine,
            coarse: super::CoarseRing::default(),
        }
    }
}

impl RingParams {
    /// True for the coarse tier.
    pub fn is_coarse(&self) -> bool {
        self.model == super::RingModel::Coarse
    }
    /// The linear contact stiffness of the coarse tier, N/m (0: Hertz).
    pub fn linear_contact(&self) -> Real {
        if self.is_coarse() {
            self.coarse.contact_stiffness_n_per_m
        } else {
            0.0
        }
    }
    /// True for the link ring tier.
    pub fn is_link(&self) -> bool {
        self.model == super::RingModel::Link
    }
    /// Nodes per ring of the model in use (a link ring's four are shared with its
    /// neighbours).
    pub fn node_count(&self) -> u32 {
        match self.model {
            super::RingModel::Fine => self.nodes,
            super::RingModel::Coarse => self.coarse.nodes,
            super::RingModel::Link => 4,
        }
    }
    /// Radius of the circle the ring's nodes sit on, m.
    pub fn node_circle_radius(&self) -> Real {
        let scale = if self.is_coarse() {
            self.coarse.radius_scale
        } else {
            1.0
        };
        0.5 * self.diameter_m * scale
    }
    /// Contact capsule radius, m.
    pub fn capsule_radius(&self) -> Real {
        if self.capsule_radius_m > 0.0 {
            self.capsule_radius_m
        } else {
            0.5 * self.wire_diameter_m * crate::real::m::sqrt(self.windings as Real)
        }
    }
    /// Fully plastic moment of the wire bundle, N·m: the wires bend each about its own axis
    /// (they slide on each other), so it is `n_w` times a solid wire's `σ_y·d³/6` (the
    /// plastic section modulus of a circle of diameter d): 47.25 N·m for 7 × 3 mm at 1.5 GPa.
    pub fn plastic_moment(&self) -> Real {
        let d = self.wire_diameter_m;
        self.windings as Real * self.wire_yield_strength_pa * d * d * d / 6.0
    }
    /// Tensile capacity of the wire bundle, N: `n_w·π d²/4·σ_u`, 87.6 kN for 7 × 3 mm at
    /// 1770 MPa; a ring pulled straight between two pins carries twice that.
    pub fn break_force(&self) -> Real {
        let d = self.wire_diameter_m;
        self.windings as Real * PI * 0.25 * d * d * self.wire_tensile_strength_pa
    }
    /// Mass of wire per metre of ring centre line, kg/m.
    pub fn linear_density(&self) -> Real {
        self.density_kg_m3
            * PI
            * 0.25
            * self.wire_diameter_m
            * self.wire_diameter_m
            * self.windings as Real
    }
}

/// The steel wire rope (SPEC §4: 20 mm filler-wire strand, E = 138 GPa).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RopeParams {
    /// Strand diameter, m (axial section π d²/4 and contact radius d/2).
    pub diameter_m: Real,
    /// Young's modulus on that section, Pa.
    pub young_pa: Real,
    /// Metallic fill factor of the section (mass only): 0.6 for a filler-wire strand.
    pub fill_factor: Real,
    /// Density of steel, kg/m³.
    pub density_kg_m3: Real,
    /// Bending and torsion stiffness as a fraction of the solid section's: a strand's wires
    /// slide on each other, so it bends far more easily than a bar (0.05).
    pub bending_fraction: Real,
    /// Segment length, m.
    pub segment_m: Real,
    /// Breaking force, N (SPEC: 265 kN; as σ_T = F/A on the full section).
    pub breaking_force_n: Real,
    /// Damping ratio of each bond's axial mode.
    pub bond_damping_ratio: Real,
}

impl Default for RopeParams {
    fn default() -> Self {
        RopeParams {
            diameter_m: 0.02,
            young_pa: 1.38e11,
            fill_factor: 0.6,
            density_kg_m3: 7850.0,
            bending_fraction: 0.05,
            segment_m: 0.05,
            breaking_force_n: 2.65e5,
            bond_damping_ratio: 0.02,
        }
    }
}

/// The shackles: stiff rectangular hoops that join a perimeter ring to the rope.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ShackleParams {
    /// Long side of the centre-line rectangle (from ring to rope), m.
    pub length_m: Real,
    /// Short side (across the net), m.
    pub width_m: Real,
    /// Rod radius, m (a 2 t working-load-limit shackle has a 13 mm body and a 16 mm pin).
    pub rod_radius_m: Real,
    /// Mass, kg (a 2 t bow shackle weighs about 0.35 kg).
    pub mass_kg: Real,
    /// Young's modulus of the rod, Pa.
    pub young_pa: Real,
}

impl Default for ShackleParams {
    fn default() -> Self {
        ShackleParams {
            length_m: 0.08,
            width_m: 0.06,
            rod_radius_m: 0.007,
            mass_kg: 0.35,
            young_pa: 2.1e11,
        }
    }
}

/// The ring net.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NetParams {
    /// Rows of rings (up the barrier).
    pub rows: u32,
    /// Columns of rings (across the flume).
    pub columns: u32,
    /// Horizontal pitch between ring centres, m (SPEC's linking geometry: 0.25); widened in
    /// 1 mm steps where a large slack would bring diagonal rings into each other
    /// (`net::column_pitch`).
    pub column_pitch_m: Real,
    /// Initial slack ψ = h/d: the vertical overlap h of two linked rings over their diameter;
    /// the row pitch is d·(1 − ψ).
    pub slack: Real,
}

impl Default for NetParams {
    fn default() -> Self {
        NetParams {
            rows: 4,
            columns: 7,
            column_pitch_m: 0.25,
            slack: 0.4,
        }
    }
}

/// Flume, posts and barrier placement.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FlumeParams {
    /// Inclination of the base plate, degrees.
    pub slope_deg: Real,
    /// Distance between the glass side walls, m.
    pub width_m: Real,
    /// Angle between barrier and slope (upslope side), degrees: 90 = normal to the slope,
    /// 90 − slope = vertical.
    pub barrier_angle_deg: Real,
    /// Height of the bottom rope above the base plate, m.
    pub bottom_rope_height_m: Real,
    /// The side walls end this far upslope of the barrier, m (they must not cut the net).
    pub side_wall_gap_m: Real,
    /// Distance across the flume between the corner hoops on the posts, which the rope turns
    /// in, m (SPEC §4: the net with its rope is 2.48 m wide). Wider than the rope's
    /// rectangle round the net (1.87 m × 0.90 m at the defaults), so the rope runs
    /// diagonally from each hoop to the nearest shackles and holds slack (`rope_slack_m` in
    /// the summary). 0: the hoops sit at the rectangle's corners and the rope runs straight.
    pub post_frame_width_m: Real,
    /// Height of the two top corner hoops above the two bottom ones (which are level with
    /// the bottom rope), m (SPEC §4: 1.48 m; 0: level with the top rope).
    pub post_frame_height_m: Real,
}

impl Default for FlumeParams {
    fn default() -> Self {
        FlumeParams {
            slope_deg: 35.0,
            width_m: 1.5,
            barrier_angle_deg: 90.0,
            bottom_rope_height_m: 0.05,
            side_wall_gap_m: 0.6,
            post_frame_width_m: 2.48,
            post_frame_height_m: 1.48,
        }
    }
}

/// The boulder.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoulderParams {
    /// Diameter, m (test 1: 0.4, test 2: 0.6).
    pub diameter_m: Real,
    /// Density, kg/m³ (granite: 2650).
    pub density_kg_m3: Real,
    /// Release distance up the flume from the barrier, measured along the slope to the
    /// boulder's centre, m (the container's gate sits at the top of the 7 m flume).
    pub release_distance_m: Real,
    /// Horizontal impact offset across the flume from the net's centre line, m.
    pub offset_m: Real,
}

impl Default for BoulderParams {
    fn default() -> Self {
        BoulderParams {
            diameter_m: 0.6,
            density_kg_m3: 2650.0,
            release_distance_m: 6.5,
            offset_m: 0.0,
        }
    }
}

/// A tension-link transducer between two rings, by (row, column).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransducerSite {
    /// Transducer number (1–10 in the experiment).
    pub id: u32,
    /// First ring `[row, column]`.
    pub ring_a: [u32; 2],
    /// Second ring `[row, column]`.
    pub ring_b: [u32; 2],
}

/// Default transducer sites: ten links in the impact area at two heights, symmetric about
/// the centre column: odd numbers link rows 0 and 1, even numbers rows 1 and 2, each at the
/// five central columns (rows counted from the bottom, columns from the left, from 0). A
/// row of five horizontal links cannot be symmetric about a centre column; five vertical
/// links can.
pub fn default_transducers(net: &NetParams) -> [TransducerSite; 10] {
    let top = net.rows.saturating_sub(1);
    let first = (net.columns / 2).saturating_sub(2);
    let mut out = [TransducerSite {
        id: 0,
        ring_a: [0, 0],
        ring_b: [0, 0],
    }; 10];
    for k in 0..5u32 {
        let c = (first + k).min(net.columns.saturating_sub(1));
        out[(2 * k) as usize] = TransducerSite {
            id: 2 * k + 1,
            ring_a: [0, c],
            ring_b: [1.min(top), c],
        };
        out[(2 * k + 1) as usize] = TransducerSite {
            id: 2 * k + 2,
            ring_a: [1.min(top), c],
            ring_b: [2.min(top), c],
        };
    }
    out
}
