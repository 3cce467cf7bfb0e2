//! Fence posts of the wire-mesh panel punch test (SPEC §6, issue 20): steel cantilevers as
//! chains of beam bonds with hardening plastic hinges, or as one elastic element (a spring).
//!
//! The cases of SPEC §6 give the bending stiffness EI in MN·m²; the sections they name agree
//! with that unit: the tube 100 × 5 mm has I = π(100⁴ − 90⁴)/64 mm⁴ = 1.688e6 mm⁴, so
//! EI = 210 GPa × 1.688e-6 m⁴ = 0.354 MN·m² (table: A1 0.35). The other tubes agree to the
//! table's rounding (R2 0.789, R3 1.69, A2 1.26, A3 3.18, A4 11.42). R1 (H 160 × 150 × 8)
//! does not: 0.47 MN·m² is one 150 × 8 flange about the weak axis (8·150³/12 mm⁴ = 2.25e6 mm⁴,
//! 0.4725 MN·m²); the whole section is 0.95 (weak) or 3.33 (strong). The table's EI is used as
//! given, and for R1 its plastic modulus is halved to match (the weak-axis modulus of one
//! flange and half the web).
//!
//! The beam bond's section is a circle; a post's is given by its A and I
//! ([`BeamParams::section`]), the same for both bending axes (the R1 H section's two axes are
//! not distinguished). The hinges yield at the plastic moment `M_p = f_y·Z` (plastic section
//! modulus Z; the gradual plastification between the first yield `f_y·I/c` and `M_p` is not
//! modelled) and harden with the modulus E_t = 2 GPa: each bond end stands for half of its
//! bond's length, so `H = E·E_t·I/((E − E_t)·L_e/2)` ([`BeamParams::hardening_for`]).

use crate::bond::BeamParams;
use crate::error::Result;
use crate::node::{Motion, Node};
use crate::real::{Real, Vec3, PI};
use crate::world::{BondSpec, World};
use serde::{Deserialize, Serialize};

/// The post cases of SPEC §6.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum PostCase {
    /// H 160 × 150 × 8, EI 0.47 MN·m².
    R1,
    /// Tube 133 × 4.5, EI 0.79 MN·m².
    R2,
    /// Tube 165 × 5, EI 1.69 MN·m².
    R3,
    /// Tube 100 × 5, EI 0.35 MN·m².
    A1,
    /// Tube 150 × 5, EI 1.26 MN·m².
    A2,
    /// Tube 180 × 7.5, EI 3.18 MN·m².
    A3,
    /// Tube 250 × 10, EI 11.42 MN·m².
    A4,
    /// Fixed edges: no posts, the panel's edges are held.
    F,
}

/// Steel S355 and a post's section.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PostSection {
    /// Bending stiffness E·I, N·m².
    pub ei: Real,
    /// Area, m².
    pub area: Real,
    /// Plastic section modulus, m³.
    pub plastic_modulus: Real,
}

/// Young's modulus of S355, Pa.
pub const POST_YOUNG: Real = 2.1e11;
/// Yield stress of S355, Pa.
pub const POST_YIELD: Real = 3.55e8;
/// Plastic hardening modulus of S355, Pa.
pub const POST_HARDENING: Real = 2.0e9;
/// Density of steel, kg/m³.
pub const STEEL_DENSITY: Real = 7850.0;

fn tube(d: Real, t: Real, ei_mn: Real) -> PostSection {
    let di = d - 2.0 * t;
    PostSection {
        ei: ei_mn * 1e6,
        area: PI * (d - t) * t,
        plastic_modulus: (d * d * d - di * di * di) / 6.0,
    }
}

impl PostCase {
    /// All cases, in the table's order.
    pub const ALL: [PostCase; 8] = [
        PostCase::R1,
        PostCase::R2,
        PostCase::R3,
        PostCase::A1,
        PostCase::A2,
        PostCase::A3,
        PostCase::A4,
        PostCase::F,
    ];

    /// The section of the case (`None` for fixed edges).
    pub fn section(self) -> Option<PostSection> {
        Some(match self {
            PostCase::R1 => {
                // h 160, b 150, t 8 (web and flanges): weak-axis Z = 2·t·b²/4 + (h − 2t)·t²/4,
                // halved as the table's EI is (module doc).
                let (h, b, t) = (0.160, 0.150, 0.008);
                PostSection {
                    ei: 0.47e6,
                    area: 2.0 * b * t + (h - 2.0 * t) * t,
                    plastic_modulus: 0.5 * (2.0 * t * b * b / 4.0 + (h - 2.0 * t) * t * t / 4.0),
                }
            }
            PostCase::R2 => tube(0.133, 0.0045, 0.79),
            PostCase::R3 => tube(0.165, 0.005, 1.69),
            PostCase::A1 => tube(0.100, 0.005, 0.35),
            PostCase::A2 => tube(0.150, 0.005, 1.26),
            PostCase::A3 => tube(0.180, 0.0075, 3.18),
            PostCase::A4 => tube(0.250, 0.010, 11.42),
            PostCase::F => return None,
        })
    }
}

/// How a post is modelled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PostModel {
    /// A chain of beam bonds with hardening plastic hinges.
    Beams,
    /// One elastic beam element: for a force at the head (the selvedge carries no moment)
    /// its condensed stiffness is the cantilever's 3EI/L³ (Euler–Bernoulli; the Timoshenko
    /// element adds the shear compliance, 0.1 % here): the paper's post spring.
    Springs,
}

/// A post to build.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PostParams {
    /// The section.
    pub section: PostSection,
    /// Length, m.
    pub length: Real,
    /// Beam elements along it (`Springs`: 1).
    pub elements: u32,
    /// Beams or spring.
    pub model: PostModel,
    /// Density scaling of the post's nodes (mass and inertia times this).
    pub mass_scale: Real,
    /// Damping ratio of the bonds.
    pub damping_ratio: Real,
}

/// The nodes and bonds of a post.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PostIndex {
    /// The base node (fixed).
    pub base: u32,
    /// The head node.
    pub head: u32,
    /// The first bond.
    pub first_bond: u32,
    /// Bonds.
    pub bonds: u32,
}

/// The beam bond parameters of a post with elements of length `le`.
pub fn post_beam(p: &PostParams, le: Real) -> BeamParams {
    let s = p.section;
    let inertia = s.ei / POST_YOUNG;
    let mut beam = BeamParams::section(POST_YOUNG, 0.3, s.area, inertia);
    beam.damping_ratio = p.damping_ratio;
    if p.model == PostModel::Beams {
        beam.plastic_moment = POST_YIELD * s.plastic_modulus;
        beam.hinge_hardening =
            BeamParams::hardening_for(s.ei, POST_YOUNG, POST_HARDENING, 0.5 * le);
    }
    beam
}

/// Builds a post from `base` along the unit vector `axis`: the base node fixed, the others
/// free, each node with the mass of its share of the post (times the mass scale) and the
/// inertia `m·L_e²/12`.
pub fn add_post(
    world: &mut World<'_>,
    base: Vec3,
    axis: Vec3,
    p: &PostParams,
    material: u8,
) -> Result<PostIndex> {
    build(world, base, axis, None, p, material)
}

/// Builds a post whose head is the existing node `head` (a panel's corner), standing on its
/// base at `head − axis·L`; the head node gets the mass and inertia of the post's top half
/// element on top of its own (a wire node's inertia alone would make the post's bending at
/// the head the stiffest mode of the model).
pub fn add_post_to(
    world: &mut World<'_>,
    head: u32,
    axis: Vec3,
    p: &PostParams,
    material: u8,
) -> Result<PostIndex> {
    let top = world.position(head as usize);
    build(world, top - axis * p.length, axis, Some(head), p, material)
}

fn build(
    world: &mut World<'_>,
    base: Vec3,
    axis: Vec3,
    head: Option<u32>,
    p: &PostParams,
    material: u8,
) -> Result<PostIndex> {
    let n = match p.model {
        PostModel::Beams => p.elements.max(1),
        PostModel::Springs => 1,
    };
    let le = p.length / n as Real;
    let m_el = STEEL_DENSITY * p.section.area * le * p.mass_scale;
    let mut first = 0;
    let built = if head.is_some() { n } else { n + 1 };
    for i in 0..built {
        let share = if i == 0 || i == n { 0.5 } else { 1.0 };
        let mass = m_el * share;
        let node = Node::new(
            base + axis * (le * i as Real),
            0.05,
            mass,
            mass * le * le / 12.0,
        )
        .with_material(material);
        let node = if i == 0 {
            node.with_motion(Motion::Fixed)
        } else {
            node
        };
        let idx = world.add_node(node)?;
        if i == 0 {
            first = idx;
        }
    }
    let top = head.unwrap_or(first + n);
    if let Some(h) = head {
        let mass = 0.5 * m_el;
        world.edit_node(h as usize, |node| {
            node.mass += mass;
            node.inertia += mass * le * le / 12.0;
        })?;
    }
    let beam = post_beam(p, le);
    let mut first_bond = 0;
    for i in 0..n {
        let b = if i + 1 == n { top } else { first + i + 1 };
        let bond = world.add_bond(first + i, b, BondSpec::Beam(beam), 0.0, material)?;
        if i == 0 {
            first_bond = bond;
        }
    }
    Ok(PostIndex {
        base: first,
        head: top,
        first_bond,
        bonds: n,
    })
}
