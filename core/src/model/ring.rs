//! A ring: a closed loop of beam-bonded wire nodes with contact capsules along the wire.
//!
//! Node k sits at angle φ_k = 2πk/N on the saddle `c + R·(cos φ·x + sin φ·y) − a·sin 2φ·z`.
//! Each node carries the wire mass of its share of the loop and the inertia `m·L²/12` of a
//! wire piece of one segment length across its axis (SPEC §3). Bonds use the calibrated
//! beam of SPEC §4 with the ring law's strength: plastic hinges and an axial break force
//! (the default), or the seed's elastic bond.

use super::{Axes, RingLaw, RingParams};
use crate::bond::BeamParams;
use crate::error::{Error, Result};
use crate::node::{flags, Node};
use crate::real::{m, Real, Vec3, PI};
use crate::rotation::segment_frame;
use crate::world::{BondSpec, World};

/// Node and bond index ranges of a ring.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RingIndex {
    /// First node.
    pub first_node: u32,
    /// First bond (bond k joins node k and k+1 mod N).
    pub first_bond: u32,
    /// Nodes (= bonds).
    pub count: u32,
}

impl RingIndex {
    /// Node indices.
    pub fn nodes(&self) -> core::ops::Range<u32> {
        self.first_node..self.first_node + self.count
    }
}

/// Position of the ring's centre line at angle `phi`.
pub fn point(center: Vec3, axes: &Axes, p: &RingParams, phi: Real) -> Vec3 {
    let r = p.node_circle_radius();
    center
        + axes.at(
            r * m::cos(phi),
            r * m::sin(phi),
            -p.saddle_m * m::sin(2.0 * phi),
        )
}

/// The bond of a ring: SPEC §4's calibrated stiffness, with the strength and plasticity of
/// its law.
pub fn beam(p: &RingParams) -> BeamParams {
    let mut b = BeamParams::elastic(p.bond_young_pa, p.bond_poisson, p.bond_radius_m);
    b.damping_ratio = p.bond_damping_ratio;
    match p.law {
        RingLaw::Hinged => {
            b.plastic_moment = p.plastic_moment();
            // The break force of the bundle, as a stress on the bond's section.
            b.axial_failure_only = true;
            b.tensile_strength = p.break_force() / b.area();
        }
        RingLaw::Elastic => {
            b.tensile_strength = p.tensile_strength_pa;
            b.shear_strength = p.shear_strength_pa;
        }
    }
    if p.is_coarse() {
        // E·A by `axial_scale`, E·I by `bending_scale`: the modulus carries the first, the
        // second-moment factor the ratio. The section is unchanged, so the strengths stay the
        // bundle's forces.
        let c = &p.coarse;
        b.young *= c.axial_scale;
        b.shear_modulus *= c.axial_scale;
        b.bending_scale = c.bending_scale / c.axial_scale;
        b.plastic_moment *= c.moment_scale;
        if b.plastic_moment.is_finite() {
            b.hinge_hardening = c.hinge_hardening * b.plastic_moment;
        }
    }
    b
}

/// Checks ring parameters.
pub fn check(p: &RingParams) -> Result<()> {
    let c = &p.coarse;
    let factor = |x: Real| x > 0.0 && x.is_finite();
    const POSITIVE: &str = "must be finite and > 0";
    let checks: [(&'static str, Real, bool, &'static str); 15] = [
        (
            "ring.nodes",
            p.nodes as Real,
            p.nodes >= 6 && p.nodes <= 1000,
            "must be 6 to 1000",
        ),
        (
            "ring.coarse.nodes",
            c.nodes as Real,
            c.nodes >= 6 && c.nodes <= 12,
            "must be 6 to 12",
        ),
        (
            "ring.coarse.radius_scale",
            c.radius_scale,
            (0.9..=1.2).contains(&c.radius_scale),
            "must be 0.9 to 1.2",
        ),
        (
            "ring.coarse.axial_scale",
            c.axial_scale,
            factor(c.axial_scale),
            POSITIVE,
        ),
        (
            "ring.coarse.bending_scale",
            c.bending_scale,
            factor(c.bending_scale),
            POSITIVE,
        ),
        (
            "ring.coarse.hinge_hardening",
            c.hinge_hardening,
            c.hinge_hardening >= 0.0 && c.hinge_hardening.is_finite(),
            "must be finite and ≥ 0",
        ),
        (
            "ring.coarse.moment_scale",
            c.moment_scale,
            factor(c.moment_scale),
            POSITIVE,
        ),
        (
            "ring.diameter_m",
            p.diameter_m,
            p.diameter_m > 0.0,
            POSITIVE,
        ),
        (
            "ring.coarse.contact_stiffness_n_per_m",
            c.contact_stiffness_n_per_m,
            c.contact_stiffness_n_per_m >= 0.0 && c.contact_stiffness_n_per_m.is_finite(),
            "must be finite and ≥ 0",
        ),
        (
            "ring.wire_diameter_m",
            p.wire_diameter_m,
            p.wire_diameter_m > 0.0,
            POSITIVE,
        ),
        (
            "ring.bond_radius_m",
            p.bond_radius_m,
            p.bond_radius_m > 0.0,
            POSITIVE,
        ),
        (
            "ring.bond_young_pa",
            p.bond_young_pa,
            p.bond_young_pa > 0.0,
            POSITIVE,
        ),
        (
            "ring.windings",
            p.windings as Real,
            p.windings >= 1,
            "must be at least 1",
        ),
        (
            "ring.wire_yield_strength_pa",
            p.wire_yield_strength_pa,
            p.wire_yield_strength_pa > 0.0,
            POSITIVE,
        ),
        (
            "ring.wire_tensile_strength_pa",
            p.wire_tensile_strength_pa,
            p.wire_tensile_strength_pa > 0.0,
            POSITIVE,
        ),
    ];
    for (name, value, ok, constraint) in checks {
        if !ok || !value.is_finite() {
            return Err(Error::InvalidParameter {
                name,
                value,
                constraint,
            });
        }
    }
    Ok(())
}

/// Adds a ring centred at `center` in the plane of `axes.x`, `axes.y`; `tag` is stored in its
/// nodes (the ring number).
pub fn add_ring(
    world: &mut World<'_>,
    center: Vec3,
    axes: &Axes,
    p: &RingParams,
    material: u8,
    tag: u32,
) -> Result<RingIndex> {
    check(p)?;
    let n = p.node_count();
    let mut length: Real = 0.0;
    for k in 0..n {
        let a = point(center, axes, p, 2.0 * PI * k as Real / n as Real);
        let b = point(center, axes, p, 2.0 * PI * (k + 1) as Real / n as Real);
        length += (b - a).length();
    }
    let seg = length / n as Real;
    let mass = p.linear_density() * seg;
    let inertia = mass * seg * seg / 12.0;
    let radius = p.capsule_radius();
    let first_node = world.node_count() as u32;
    for k in 0..n {
        let pos = point(center, axes, p, 2.0 * PI * k as Real / n as Real);
        let next = point(center, axes, p, 2.0 * PI * (k + 1) as Real / n as Real);
        world.add_node(
            Node::new(pos, radius, mass, inertia)
                .with_rotation(segment_frame(pos, next))
                .with_flags(flags::WALLS)
                .with_material(material)
                .with_tag(tag),
        )?;
    }
    let first_bond = world.bonds().len() as u32;
    let spec = BondSpec::Beam(beam(p));
    for k in 0..n {
        world.add_bond(
            first_node + k,
            first_node + (k + 1) % n,
            spec,
            radius,
            material,
        )?;
    }
    Ok(RingIndex {
        first_node,
        first_bond,
        count: n,
    })
}
