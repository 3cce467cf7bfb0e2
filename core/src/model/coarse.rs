//! The coarse ring tier (`ring.model = "coarse"`): a ring of few nodes whose bond is
//! calibrated in the tensile rig to behave as the fine ring does, so that a whole barrier
//! runs several times faster.
//!
//! A polygon of N = 8 beam bonds is stiffer in bending and shorter round its perimeter than
//! the fine ring's 36-node loop, and it wraps a pin or another ring's wire with one corner
//! instead of an arc. Five factors make up for that, each with one job:
//!
//! * `radius_scale`: the nodes sit on a circle of `radius_scale · D/2`. It sets the loop's
//!   length, so the displacement at which the ring straightens (where the tensile domain
//!   begins);
//! * `bending_scale`: a factor on the bond's E·I (the bending domain's stiffness);
//! * `moment_scale`: a factor on the plastic moment M_p (the bending domain's plateau);
//! * `axial_scale`: a factor on the bond's E·A (the tensile domain's stiffness);
//! * `hinge_hardening`: the hinges' hardening, in plastic moments per radian (a corner of
//!   the polygon folds round a linked ring's wire through far more than a fine hinge does).
//!
//! The break force of the bundle (the ring law's F_b) and the ring's mass are the fine
//! ring's: a ring breaks when both legs carry F_b whatever its node count. The defaults were
//! calibrated against the fine model's single ring, chain of three and 2 × 2 group in the
//! tensile rig, never against an impact test (`docs/barrier-model.md`, "The coarse tier").

use crate::real::Real;
use serde::{Deserialize, Serialize};

/// Which ring model a scenario uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RingModel {
    /// The fine ring: `ring.nodes` beam-bonded nodes with the bundle's own section (the
    /// default).
    #[default]
    Fine,
    /// The octagon of [`CoarseRing`] (its factors not calibrated yet).
    Coarse,
    /// The link ring of [`super::link_ring`]: four link nodes shared where rings hook, its
    /// wire and diameters as ring loops with the law calibrated in the tensile rig.
    Link,
}

/// The coarse ring's node count and calibration factors.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CoarseRing {
    /// Nodes per ring (6 to 12).
    pub nodes: u32,
    /// Radius of the node circle over the ring's nominal radius.
    pub radius_scale: Real,
    /// Factor on the bond's axial stiffness E·A.
    pub axial_scale: Real,
    /// Factor on the bond's bending and torsion stiffness E·I.
    pub bending_scale: Real,
    /// Factor on the bundle's plastic moment.
    pub moment_scale: Real,
    /// Hardening of the coarse ring's hinges, in plastic moments per radian of plastic
    /// rotation (a corner node folds through far more than a fine ring's hinge does).
    pub hinge_hardening: Real,
    /// Linear contact stiffness of every wire contact (ring, rope, shackle, boulder), N/m;
    /// 0 keeps the Hertz contact of the fine tier.
    pub contact_stiffness_n_per_m: Real,
}

impl Default for CoarseRing {
    fn default() -> Self {
        CoarseRing {
            nodes: 8,
            // (π/8)/sin(π/8): the octagon's perimeter is the circle's, so the ring keeps its
            // wire length and mass. Geometry, not a fit.
            radius_scale: 1.026_172_2,
            axial_scale: 1.0,
            bending_scale: 1.0,
            moment_scale: 1.0,
            hinge_hardening: 0.0,
            contact_stiffness_n_per_m: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ring, RingParams};

    fn coarse(c: CoarseRing) -> RingParams {
        RingParams {
            model: RingModel::Coarse,
            coarse: c,
            ..RingParams::default()
        }
    }

    /// Each factor scales its own stiffness or strength and nothing else; the break force of
    /// the bundle is the fine ring's.
    #[test]
    fn each_factor_scales_its_own_property() {
        let fine = ring::beam(&RingParams::default());
        let b = ring::beam(&coarse(CoarseRing {
            axial_scale: 2.0,
            bending_scale: 3.0,
            moment_scale: 1.5,
            hinge_hardening: 4.0,
            ..CoarseRing::default()
        }));
        let ea = |p: &crate::bond::BeamParams| p.young * p.area();
        let ei = |p: &crate::bond::BeamParams| p.young * p.inertia() * p.bending_scale;
        // A few roundings of the precision in use (f64 or the firmware's f32).
        let close = |a: Real, b: Real| (a - b).abs() <= 8.0 * Real::EPSILON * b.abs();
        assert!(close(ea(&b), 2.0 * ea(&fine)));
        assert!(close(ei(&b), 3.0 * ei(&fine)));
        assert!(close(b.plastic_moment, 1.5 * fine.plastic_moment));
        assert!(close(b.hinge_hardening, 4.0 * b.plastic_moment));
        assert!(close(
            b.tensile_strength * b.area(),
            fine.tensile_strength * fine.area()
        ));
    }

    /// The default node circle gives the octagon the circle's perimeter (so the fine ring's
    /// wire length and mass).
    #[test]
    fn the_default_octagon_keeps_the_ring_perimeter() {
        let p = coarse(CoarseRing::default());
        let n = p.node_count() as Real;
        let perimeter = n * 2.0 * p.node_circle_radius() * crate::real::m::sin(crate::real::PI / n);
        let circle = crate::real::PI * p.diameter_m;
        assert!(
            (perimeter / circle - 1.0).abs() < 1e-6,
            "{perimeter} vs {circle}"
        );
    }

    /// `contact_stiffness_n_per_m` makes every barrier contact (steel on steel, granite on
    /// steel) a linear one of exactly that stiffness, in the coarse tier only.
    #[test]
    fn the_linear_contact_has_the_set_stiffness_in_the_coarse_tier_only() {
        use crate::contact::{NormalKind, PairLaw};
        use crate::model::flume::add_materials;
        use crate::model::params::Materials;
        use crate::storage::StaticStorage;
        use crate::world::{Params, World};
        let mut p = coarse(CoarseRing {
            contact_stiffness_n_per_m: 2.0e7,
            ..CoarseRing::default()
        });
        for (model, want) in [(RingModel::Coarse, Some(2.0e7)), (RingModel::Fine, None)] {
            p.model = model;
            let mut st = StaticStorage::<4, 4, 1, 4, 4>::new();
            let mut w = World::new(st.buffers(), Params::new(1e-6)).unwrap();
            let (steel, granite) =
                add_materials(&mut w, &Materials::default(), p.linear_contact()).unwrap();
            let m = w.materials();
            for (a, b) in [(steel, steel), (granite, steel)] {
                let law = PairLaw::combine(&m[a as usize], &m[b as usize], None);
                match want {
                    Some(k) => {
                        assert_eq!(law.kind, NormalKind::Linear);
                        assert!((law.stiffness - k).abs() <= 1e-6 * k, "{}", law.stiffness);
                    }
                    None => assert_eq!(law.kind, NormalKind::Hertz),
                }
            }
        }
    }
}
