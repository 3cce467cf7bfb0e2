//! The stability bound of the explicit step: the critical time step from the stiffest bond
//! and contact each node feels.

use super::{World, MAX_MATERIALS};
use crate::bond::BondLaw;
use crate::node::flags;
use crate::real::{m, Real};

impl World<'_> {
    /// Estimated critical time step, s: `dt_safety · 2/ω_max`, with `ω_max²` bounded by
    /// Gershgorin's theorem on the mass-normalised bond stiffness of each node plus the
    /// stiffest contact it can make at `max_contact_speed`; a wire node is counted with two
    /// at once, one with a node like itself and one under the model's largest sphere (a
    /// boulder pressing a wire into another).
    pub fn critical_dt(&mut self) -> Real {
        if !self.prepared {
            self.build_laws();
            // Vertex owners tell which nodes make wire contact; a full capacity is reported by
            // `prepare`, here it only leaves the estimate without those nodes' contacts.
            let _ = self.build_shapes();
            // The hinges too (made once, from the build positions, as prepare makes them).
            let _ = self.prepare_membranes();
        }
        let info = &mut self.info[..self.n_nodes];
        for n in info.iter_mut() {
            n.stiffness = [0.0; 2];
        }
        let inv = |n: &crate::node::NodeInfo| {
            (
                if n.is_free() { 1.0 / n.mass } else { 0.0 },
                if n.rotates() { 1.0 / n.inertia } else { 0.0 },
            )
        };
        for b in self.bonds[..self.n_bonds].iter() {
            let (ia, ib) = (b.a as usize, b.b as usize);
            let ((ma, ja), (mb, jb)) = (inv(&info[ia]), inv(&info[ib]));
            // (axial k, transverse k, trans–rot coupling, direct rot, carry rot, twist)
            let (ka, kv, kc, kd, ko, kt) = match b.law {
                BondLaw::Beam(ref bb) => (
                    bb.k_axial,
                    2.0 * bb.k_couple / b.rest_length,
                    bb.k_couple,
                    bb.k_direct,
                    bb.k_carry.abs(),
                    bb.k_twist,
                ),
                BondLaw::Parallel(ref pb) => {
                    let r2 = pb.radius * pb.radius;
                    let area = crate::real::PI * r2;
                    let i = area * r2 / 4.0;
                    let ks = pb.params.shear_stiffness * area;
                    let h = pb.half_length;
                    let kb = pb.params.normal_stiffness * i;
                    (
                        pb.params.normal_stiffness * area,
                        ks,
                        ks * h,
                        ks * h * h + kb,
                        ks * h * h + kb,
                        pb.params.shear_stiffness * 2.0 * i,
                    )
                }
                BondLaw::Brake(ref br) => (br.params.k1, 0.0, 0.0, 0.0, 0.0, 0.0),
                BondLaw::MeshWire(ref w) => {
                    let l = b.rest_length;
                    // 6EI/L² = 1.5·k_d/L, 12EI/L³ = 2·(6EI/L²)/L (Euler–Bernoulli).
                    let kc = 1.5 * w.k_direct / l;
                    (
                        w.k_axial,
                        2.0 * kc / l,
                        kc,
                        w.k_direct,
                        w.k_carry,
                        w.k_twist,
                    )
                }
            };
            for (me, je, mo, jo, idx) in [(ma, ja, mb, jb, ia), (mb, jb, ma, ja, ib)] {
                let sq = |x: Real| m::sqrt(x);
                let axial = ka * (me + sq(me * mo));
                let trans = kv * (me + sq(me * mo)) + kc * (sq(me * je) + sq(me * jo));
                let bend = kd * je + ko * sq(je * jo) + kc * (sq(je * me) + sq(je * mo));
                let twist = kt * (je + sq(je * jo));
                let node = &mut info[idx];
                node.stiffness[0] += axial.max(trans);
                node.stiffness[1] += bend.max(twist);
            }
        }
        self.membrane_stiffness();
        self.loop_stiffness();
        let info = &mut self.info[..self.n_nodes];
        let v = self.params.max_contact_speed;
        // The largest sphere (the boulder): a wire node can touch it and another wire at once.
        let big_sphere = info
            .iter()
            .filter(|n| n.flags & flags::SPHERE != 0)
            .map(|n| n.radius)
            .fold(0.0, Real::max);
        let mut lam: Real = 0.0;
        for n in info.iter() {
            if !n.rotates() {
                continue;
            }
            let mut contact: Real = 0.0;
            if n.flags != 0 || n.vertex_owner != u32::MAX {
                let owner = self.shapes.get(n.vertex_owner as usize);
                let r = if n.flags & flags::SPHERE != 0 || n.vertex_owner == u32::MAX {
                    n.radius
                } else if owner.is_some_and(|s| s.is_triangle()) {
                    // A sphere on a membrane: a plane to it.
                    big_sphere.max(owner.map_or(0.0, |s| s.radius))
                } else {
                    self.shapes[n.vertex_owner as usize].radius
                };
                let mat = n.material as usize;
                let wire = n.flags & flags::SPHERE == 0 && n.vertex_owner != u32::MAX;
                let mut sphere_on_wire: Real = 0.0;
                for other in 0..self.materials.len() {
                    let law = &self.laws[mat * MAX_MATERIALS + other];
                    if !(law.stiffness > 0.0) {
                        continue;
                    }
                    // Tangent stiffness of an impact at `v` on Hertz radius `radius`.
                    let k_at = |radius: Real, m_eff: Real| {
                        if law.kind == crate::contact::NormalKind::Hertz {
                            let kk = (4.0 / 3.0) * law.stiffness * m::sqrt(radius);
                            let delta = m::pow(2.5 * 0.5 * m_eff * v * v / kk, 0.4);
                            2.0 * law.stiffness * m::sqrt(radius * delta)
                        } else {
                            law.stiffness
                        }
                    };
                    // Against a node like itself (two wires crossed, two spheres).
                    let m_eff = 0.5 * n.mass;
                    contact = contact.max(k_at(r, m_eff) / m_eff);
                    // A wire under the largest sphere, a body far heavier than the node.
                    if wire && big_sphere > 0.0 {
                        let radius = crate::contact::curvature::sphere_on_cylinder(big_sphere, r);
                        sphere_on_wire = sphere_on_wire.max(k_at(radius, n.mass) / n.mass);
                    }
                }
                contact += sphere_on_wire;
            }
            let trans = if n.is_free() {
                n.stiffness[0] + contact
            } else {
                0.0
            };
            let rot = n.stiffness[1];
            lam = lam.max(trans).max(rot);
        }
        if lam <= 0.0 {
            return Real::INFINITY;
        }
        self.params.dt_safety * 2.0 / m::sqrt(lam)
    }
}
