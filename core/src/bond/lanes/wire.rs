//! The lane kernel of a group of four mesh wires ([`super::super::mesh_wire`]).
//!
//! [`MeshWireBond::update`] is the beam update with the wire's bending stiffness alone and no
//! strength, then the axial law: a return mapping to the wire's force, then that force and
//! its damping along the chord. Here the frame and the bending run over the lanes (the beam
//! kernel's code), the return mapping lane by lane on the bonds' records (where the plastic
//! elongation and the plastic work are kept), and the axial force over the lanes again: the
//! same IEEE operations in the same order as the scalar path, so the same bits. As there,
//! the rate is taken from the last update's deformation, and when preparing (no last update)
//! from this one, which gives none.

use super::{mark_breaking, store, BondBlock, BondStage};
use crate::bond::beam::{self, Deformation, Stiffness, Strength};
use crate::bond::{param, state, Bond, BondLaw};
use crate::columns::{lanes, vec3};
use crate::num::{Wide, LANES, V3};

#[cfg(doc)]
use crate::bond::MeshWireBond;

impl BondStage<'_> {
    /// The lane kernel on the block's group `g` of mesh wires (their nodes lying as `ENDS`
    /// says); true if one breaks (a wire's criterion is never met, as on the scalar path).
    #[inline(always)]
    pub(super) fn wire_group<W: Wide, const ENDS: u8>(
        &self,
        block: &mut BondBlock<'_>,
        g: usize,
    ) -> bool {
        let first = block.state.start + g * LANES;
        let p = self.params.group(first / LANES);
        let ld = |c: usize| -> W { lanes(p, c) };
        let (fr, now) = self.measure::<W, ENDS, false>(first);
        let bonds = &mut block.bonds[g * LANES..(g + 1) * LANES];
        let n = wire_flow::<W>(bonds, now.stretch);
        let st = block.state.cols.group_mut(g);
        let prev = if self.rates {
            Deformation {
                stretch: lanes(st, state::STRETCH),
                theta_a: vec3(st, state::THETA_A),
                theta_b: vec3(st, state::THETA_B),
            }
        } else {
            now
        };
        let beta_dt = ld(param::BETA_DT);
        let zero = W::splat(0.0);
        let bending = Stiffness {
            axial: zero,
            twist: ld(param::K_TWIST),
            direct: ld(param::K_DIRECT),
            carry: ld(param::K_CARRY),
        };
        let none = Strength {
            inv_area: zero,
            r_over_inertia: zero,
            inv_tensile: zero,
            inv_shear: zero,
        };
        let (ta, tb) = (now.theta_a, now.theta_b);
        let mut up = beam::update(&fr, &bending, &none, &now, (ta, tb), &prev, beta_dt);
        // The axial force along the chord, damped while taut.
        let du = now.stretch - prev.stretch;
        let damp = W::select(zero.lt(n), beta_dt * ld(param::K_AXIAL) * du, zero);
        up.force_b = up.force_b + fr.rot.mul(V3::new(-(n + damp), zero, zero));
        up.axial = n;
        up.dissipated = up.dissipated + damp * du;
        store(st, &up, &now);
        mark_breaking::<W>(bonds, up.breaks)
    }
}

/// The axial return mapping of a group's wires at stretches `stretch` (the scalar
/// [`MeshWireBond::flow`], lane by lane): advances their plastic elongation and books its
/// work in their records; returns the axial forces.
#[inline(always)]
fn wire_flow<W: Wide>(bonds: &mut [Bond], stretch: W) -> W {
    let u = stretch.to_array();
    let mut n = [0.0; LANES];
    for (k, bond) in bonds.iter_mut().enumerate() {
        if let BondLaw::MeshWire(wire) = &mut bond.law {
            let (force, work) = wire.flow(u[k]);
            n[k] = force;
            bond.last_plastic_work = work;
            bond.plastic_work += work;
        }
    }
    W::from_array(n)
}

#[cfg(test)]
mod tests {
    extern crate std;
    use crate::bond::{kind, BondLaw, BondLoads, MeshWireParams};
    use crate::real::{Quat, Real, Vec3};
    use crate::{BondSpec, Material, Node, Params, StaticStorage, World};
    use std::boxed::Box;
    use std::vec::Vec;

    /// 23 nodes, 22 wires, 6 placeholder bonds: what both worlds of the test need.
    type Storage = StaticStorage<24, 32, 0, 64, 256>;

    /// The test's wires, as node pairs: a chain of eight (bond k joins nodes k and k + 1:
    /// the groups read their nodes with plain loads), a closed square of four (the last
    /// bond closes it), eight between twist-like pairs (gathered), and two more (the block's
    /// scalar tail). Nodes 21 and 22 hold the placeholder bonds.
    fn wires() -> Vec<[u32; 2]> {
        let mut w: Vec<[u32; 2]> = (0..8).map(|k| [k, k + 1]).collect();
        w.extend([[9, 10], [10, 11], [11, 12], [12, 9]]);
        w.extend([[13, 14], [15, 16], [17, 18], [19, 20]]);
        w.extend([[14, 15], [16, 17], [18, 19], [20, 13]]);
        w.extend([[0, 9], [8, 13]]);
        w
    }

    fn position(i: u32) -> Vec3 {
        let i = i as Real;
        match i as u32 {
            0..=8 => Vec3::new(0.05 * i, 0.0, 0.0),
            9..=12 => {
                let k = i as u32 - 9;
                let (x, y) = [(0.0, 0.0), (0.05, 0.0), (0.05, 0.05), (0.0, 0.05)][k as usize];
                Vec3::new(x, 0.2 + y, 0.0)
            }
            13..=20 => {
                let k = (i as u32 - 13) / 2;
                let up = (i as u32 - 13) % 2;
                Vec3::new(
                    0.06 * k as Real,
                    -0.2,
                    0.03 * up as Real + 0.004 * k as Real,
                )
            }
            _ => Vec3::new(5.0 + 0.05 * (i - 21.0), 5.0, 5.0),
        }
    }

    /// A deterministic sequence in [−1, 1].
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> Real {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) as Real
        }
        fn vec(&mut self, scale: Real) -> Vec3 {
            Vec3::new(self.next(), self.next(), self.next()) * scale
        }
    }

    /// The world: every wire in order, with (if `scalar`) a broken placeholder bond after
    /// every third, so that no group of four is all wires and every wire takes the scalar
    /// path. Returns the world's index of each wire.
    fn build<'a>(storage: &'a mut Storage, scalar: bool) -> (World<'a>, Vec<usize>) {
        let mut params = Params::new(1e-5);
        params.gravity = Vec3::new(0.0, 0.0, -9.81);
        let mut w = World::new(storage.buffers(), params).unwrap();
        w.add_material(Material::hertz(2e11, 0.3, 0.2, 0.5))
            .unwrap();
        for i in 0..23 {
            w.add_node(Node::new(position(i), 0.001, 2.0, 4e-6))
                .unwrap();
        }
        let wire = MeshWireParams {
            bending_scale: 1.0,
            damping_ratio: 0.05,
            ..MeshWireParams::steel(0.00135)
        };
        let mut index = Vec::new();
        for (k, [a, b]) in wires().into_iter().enumerate() {
            index.push(w.add_bond(a, b, BondSpec::MeshWire(wire), 0.0, 0).unwrap() as usize);
            if scalar && k % 3 == 2 {
                w.add_bond(21, 22, BondSpec::MeshWire(wire), 0.0, 0)
                    .unwrap();
            }
        }
        for b in w.bonds_mut() {
            if (b.a, b.b) == (21, 22) {
                b.broken = true;
            }
        }
        // Out of the rest state: every wire nearer or further than its rest length by up to
        // some millimetres (slack, elastic, hardening or at the plateau), bent and twisted,
        // moving.
        let mut r = Lcg(7);
        for i in 0..21 {
            let (d, axis, angle) = (r.vec(6e-3), r.vec(1.0), 0.08 * r.next());
            let (v, spin) = (r.vec(0.6), r.vec(20.0));
            w.edit_node(i, |n| {
                n.pos += d;
                n.rot = Quat::from_axis_angle(axis.normalize(), angle);
                n.vel = v;
                n.angvel = spin;
            })
            .unwrap();
        }
        (w, index)
    }

    /// The bits of a value, widened to 64 (in the f32 build).
    #[allow(clippy::useless_conversion)]
    fn bits(x: Real) -> u64 {
        u64::from(x.to_bits())
    }

    fn loads_bits(l: &BondLoads) -> Vec<u64> {
        let v = |v: Vec3| [v.x, v.y, v.z];
        let mut out: Vec<Real> = [l.force_a, l.torque_a, l.force_b, l.torque_b]
            .into_iter()
            .flat_map(v)
            .collect();
        out.extend([l.axial, l.shear, l.twist, l.bending_a, l.bending_b]);
        out.extend([l.strain_energy, l.plastic_work, l.breaks as u8 as Real]);
        out.into_iter().map(bits).collect()
    }

    fn plastic(w: &World<'_>, i: usize) -> (u64, u64) {
        let b = &w.bonds()[i];
        match b.law {
            BondLaw::MeshWire(m) => (bits(m.plastic_elongation), bits(b.plastic_work)),
            _ => unreachable!("a wire"),
        }
    }

    /// Groups of four mesh wires through the lane kernel give the scalar path's bits: nodes,
    /// every wire's loads, resultants and plastic state, and the energy account, step by step
    /// through slack, elastic, hardening and plateau states and a preparation mid-run.
    #[test]
    fn wire_groups_match_the_scalar_path_bit_for_bit() {
        let (mut sa, mut sb) = (Box::new(Storage::new()), Box::new(Storage::new()));
        let (mut lanes, la) = build(&mut sa, false);
        let (mut scalar, lb) = build(&mut sb, true);
        // The lane world's first twenty wires make five groups of wires; the other's none.
        let wire = kind::MESH_WIRE as Real;
        assert!(lanes.bonds()[..20].iter().all(|b| b.kind() == wire));
        let (mut plateau, mut hardening, mut slack, mut bent) = (false, false, false, false);
        for step in 0..400 {
            if step == 150 {
                // A preparation mid-run (its force pass takes no rate).
                for w in [&mut lanes, &mut scalar] {
                    w.edit_node(4, |n| n.vel.y += 0.3).unwrap();
                }
            }
            lanes.step().unwrap();
            scalar.step().unwrap();
            for i in 0..23 {
                let (a, b) = (lanes.node(i), scalar.node(i));
                let bits = |n: &Node| {
                    [n.pos.to_array(), n.vel.to_array(), n.angvel.to_array()]
                        .concat()
                        .into_iter()
                        .chain(n.rot.to_array())
                        .map(bits)
                        .collect::<Vec<u64>>()
                };
                assert_eq!(bits(&a), bits(&b), "node {i} after step {step}");
            }
            for (k, (&i, &j)) in la.iter().zip(&lb).enumerate() {
                let (a, b) = (lanes.bond_loads(i), scalar.bond_loads(j));
                assert_eq!(loads_bits(&a), loads_bits(&b), "wire {k} after step {step}");
                assert_eq!(plastic(&lanes, i), plastic(&scalar, j), "wire {k}");
                let p = lanes.bonds()[i].law;
                if let BondLaw::MeshWire(m) = p {
                    plateau |= a.axial == m.params.plateau_force;
                    hardening |= a.axial > m.params.yield_force && a.axial < m.params.plateau_force;
                    slack |= a.axial == 0.0;
                }
                bent |= a.torque_a.length() > 0.0;
            }
            let (ea, eb) = (lanes.energy(), scalar.energy());
            let e = |e: &crate::Energy| {
                [
                    e.kinetic,
                    e.bond_strain,
                    e.dissipated_bond,
                    e.dissipated_plastic,
                ]
                .map(bits)
            };
            assert_eq!(e(&ea), e(&eb), "energy after step {step}");
        }
        assert!(plateau && hardening && slack && bent, "the states the test means to cover: plateau {plateau}, hardening {hardening}, slack {slack}, bent {bent}");
        assert!(
            lanes.energy().dissipated_bond > 0.0,
            "the wires' damping took energy"
        );
    }
}
