//! The impact's per-step measurements: the boulder's barrier force, each transducer's
//! reading (the resultant of the normal contact forces between its two rings, or in a link
//! net the force their shared node passes) and the force its link transmits, and the net's
//! elongation.

use super::super::contact_normal;
use ringnet_core::contact::PairKind;
use ringnet_core::model::flume::{tags, RockfallLayout};
use ringnet_core::model::link_net;
use ringnet_core::model::net::NetIndex;
use ringnet_core::{Vec3, World};

/// Per-step measurements of the impact.
pub(super) struct Probe {
    pub(super) boulder_shape: Option<u32>,
    /// (id, ring a, ring b).
    pub(super) transducers: Vec<(u32, u32, u32)>,
    pub(super) net_nodes: std::ops::Range<usize>,
    pub(super) settled: Vec<Vec3>,
    pub(super) downslope: Vec3,
    /// A link net (its links read from the rings' loops), or `None` for bead rings.
    pub(super) links: Option<NetIndex>,
}

pub(super) struct Reading {
    pub(super) impact_force: f64,
    pub(super) transducers: Vec<f64>,
    /// Per transducer: the magnitude of the full resultant (normal and friction) of the contact
    /// forces between its rings, the force the link transmits.
    pub(super) transmitted: Vec<f64>,
    pub(super) elongation: f64,
}

impl Probe {
    /// The probe of a built model, its net at rest at `settled` (the reference for elongation).
    pub(super) fn new(w: &World<'_>, l: &RockfallLayout, settled: Vec<Vec3>) -> Self {
        let boulder = l.boulder as usize;
        Probe {
            // The boulder's sphere shape exists from the first prepare on (parked or not).
            boulder_shape: w
                .shapes()
                .iter()
                .position(|s| s.a as usize == boulder && s.b as usize == boulder)
                .map(|k| k as u32),
            transducers: l.transducers.iter().copied().collect(),
            net_nodes: l.net.nodes().start as usize..l.net.nodes().end as usize,
            settled,
            downslope: l.frame.downslope,
            links: l.net.first_loop.map(|_| l.net),
        }
    }

    /// Each transducer's reading of `r` as (id, force in N), as the instruments take them.
    pub(super) fn forces(&self, r: &Reading) -> Vec<(u32, f64)> {
        self.transducers
            .iter()
            .zip(&r.transducers)
            .map(|(t, f)| (t.0, *f))
            .collect()
    }

    pub(super) fn read(&self, w: &World<'_>) -> Reading {
        let mut force = Vec3::ZERO;
        // Per transducer: the resultant of the normal contact forces ring b exerts on ring a.
        let mut link = vec![Vec3::ZERO; self.transducers.len()];
        let mut full = vec![Vec3::ZERO; self.transducers.len()];
        let shapes = w.shapes();
        for p in w.pairs() {
            if !p.touching || p.kind != PairKind::Shapes {
                continue;
            }
            if Some(p.i) == self.boulder_shape {
                force += p.loads.force;
                continue;
            }
            if Some(p.j) == self.boulder_shape {
                force -= p.loads.force;
                continue;
            }
            let ta = w.tag(shapes[p.i as usize].a as usize);
            let tb = w.tag(shapes[p.j as usize].a as usize);
            if ta >= tags::SHACKLE || tb >= tags::SHACKLE || ta == tb {
                continue;
            }
            for (k, &(_, a, b)) in self.transducers.iter().enumerate() {
                if let Some(sign) = link_sign((a, b), (ta, tb)) {
                    link[k] += contact_normal(w, shapes, p) * (sign * p.loads.normal_force);
                    full[k] += p.loads.force * sign;
                }
            }
        }
        let (tf, transmitted) = match self.links {
            // Link rings share a node instead of touching: a link's force is the one its
            // rings' loops exchange through that node, normal and transmitted alike.
            Some(net) => {
                let f: Vec<f64> = (self.transducers.iter())
                    .map(|&(_, a, b)| link_net::link_force(w, &net, a, b))
                    .collect();
                (f.clone(), f)
            }
            None => (
                link.iter().map(|f| f.length()).collect(),
                full.iter().map(|f| f.length()).collect(),
            ),
        };
        let mut elongation: f64 = 0.0;
        for (k, i) in self.net_nodes.clone().enumerate() {
            elongation = elongation.max((w.position(i) - self.settled[k]).dot(self.downslope));
        }
        Reading {
            impact_force: force.length(),
            transducers: tf,
            transmitted,
            elongation,
        }
    }
}

/// How a contact between rings `rings` (its first and second shape's ring) counts for
/// transducer site `site` (ring a, ring b): +1 if its first shape is on ring a, −1 if on
/// ring b (its loads are on the first shape), `None` if it is not between the site's rings.
fn link_sign(site: (u32, u32), rings: (u32, u32)) -> Option<f64> {
    if rings == site {
        Some(1.0)
    } else if rings == (site.1, site.0) {
        Some(-1.0)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The link force of a transducer between rings 3 and 10 from its contacts' shares.
    fn link(contacts: &[((u32, u32), Vec3, f64)]) -> f64 {
        let mut f = Vec3::ZERO;
        for &(rings, n, fn_) in contacts {
            f += link_sign((3, 10), rings).map_or(Vec3::ZERO, |sign| n * (sign * fn_));
        }
        f.length()
    }

    /// A pinch (ring 10's wire pressed from both sides by ring 3) transmits nothing and reads
    /// nothing; two contacts pulling the same way add; a contact listed with the rings the
    /// other way round counts with its force on ring 3; contacts with other rings are left out.
    #[test]
    fn a_transducer_reads_the_resultant_of_its_rings_normal_forces() {
        let up = Vec3::Z;
        assert_eq!(link(&[((3, 10), up, 500.0), ((3, 10), -up, 500.0)]), 0.0);
        assert_eq!(link(&[((3, 10), up, 500.0), ((10, 3), -up, 300.0)]), 800.0);
        let tilted = Vec3::new(0.6, 0.0, 0.8);
        let mirrored = Vec3::new(-0.6, 0.0, 0.8);
        let f = link(&[((3, 10), tilted, 1000.0), ((3, 10), mirrored, 1000.0)]);
        assert!((f - 1600.0).abs() < 1e-9, "{f}");
        assert_eq!(link(&[((3, 4), up, 900.0), ((10, 17), up, 900.0)]), 0.0);
    }
}
