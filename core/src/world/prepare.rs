//! Preparing a world for stepping: checks, the pair laws, the contact shapes, the bonded-pair
//! index, the bonds' hot columns, the incidence lists, the time step against the critical
//! one, the neighbour list and the initial forces.

use super::build::{check_material, check_non_negative, check_positive, check_range};
use super::{full, World, MAX_MATERIALS};
use crate::bond::{param, BondLaw};
use crate::broadphase::BondKey;
use crate::columns::cut;
use crate::contact::{PairLaw, Shape};
use crate::error::{Error, Result, Store};
use crate::executor::Serial;
use crate::node::{col, flags, Node};
use crate::real::{Quat, Real};

/// Checks a node description.
pub(super) fn check_node(node: &Node) -> Result<()> {
    check_positive("node.mass", node.mass)?;
    check_positive("node.inertia", node.inertia)?;
    check_non_negative("node.radius", node.radius)?;
    if !node.pos.is_finite() || !node.vel.is_finite() || !node.angvel.is_finite() {
        return Err(Error::InvalidParameter {
            name: "node.position",
            value: Real::NAN,
            constraint: "must be finite, as must the velocity and angular velocity",
        });
    }
    if !node.rot.is_finite() || !((node.rot.length_squared() - 1.0).abs() < 1e-4) {
        return Err(Error::InvalidParameter {
            name: "node.rotation",
            value: node.rot.length_squared(),
            constraint: "must be a unit quaternion (the value is its squared length)",
        });
    }
    Ok(())
}

impl World<'_> {
    /// Checks the model, builds the contact shapes and the pair laws, checks the time step
    /// against the critical one, builds the neighbour list and computes the initial forces.
    /// Called by the first [`World::step`] if not called before.
    pub fn prepare(&mut self) -> Result<()> {
        let p = self.params;
        check_positive("dt", p.dt)?;
        check_non_negative("skin", p.skin)?;
        check_range("margin_steps", p.margin_steps, 0.0, 1e6, "must be 0 to 1e6")?;
        check_non_negative("global_damping", p.global_damping)?;
        if !(p.local_damping >= 0.0 && p.local_damping < 1.0) {
            return Err(Error::InvalidParameter {
                name: "local_damping",
                value: p.local_damping,
                constraint: "must be 0 ≤ α < 1",
            });
        }
        check_positive("max_contact_speed", p.max_contact_speed)?;
        check_range(
            "dt_safety",
            p.dt_safety,
            1e-6,
            1.0,
            "must be 1e-6 to 1 (a fraction of the critical step)",
        )?;
        if !p.gravity.is_finite() {
            return Err(Error::InvalidParameter {
                name: "gravity",
                value: Real::NAN,
                constraint: "must be finite",
            });
        }
        let nm = self.materials.len();
        if nm == 0 {
            return Err(Error::InvalidIndex {
                what: "material (none defined)",
                index: 0,
            });
        }
        for n in self.info[..self.n_nodes].iter() {
            check_material(n.material, nm)?;
        }
        for b in self.bonds[..self.n_bonds].iter() {
            check_material(b.material, nm)?;
        }
        for w in self.walls[..self.n_walls].iter() {
            check_material(w.material, nm)?;
        }
        self.build_laws();
        self.build_shapes()?;
        self.build_bond_keys();
        self.fill_bond_columns();
        super::nodepass::build_bond_incidence(
            &mut self.info[..self.n_nodes],
            &self.ends[..self.n_bonds],
            self.bond_incidence,
        );
        self.prepare_membranes()?;
        self.build_loop_incidence();
        for i in 0..self.n_nodes {
            let (chain, next) = super::nodepass::chain_of(&self.info[i], self.bond_incidence);
            self.nodes.set(col::CHAIN, i, chain);
            self.nodes.set(col::NEXT, i, next);
        }
        let crit = self.critical_dt();
        if p.dt > crit {
            return Err(Error::TimeStepTooLarge {
                dt: p.dt,
                critical: crit,
            });
        }
        for p in self.pairs[..self.n_pairs].iter() {
            self.contact_work_banked += p.dissipated;
        }
        self.n_pairs = 0;
        self.cuts.parts = 0;
        self.rebuild_pairs()?;
        self.force_pass(0.0, &Serial, false)?;
        self.prepared = true;
        Ok(())
    }

    pub(super) fn build_laws(&mut self) {
        // The restitution solve is costly (~1 ms a pair): only redo it when materials or
        // overrides were added.
        let key = self.materials.len() * 1000 + self.overrides.len() + 1;
        if self.laws_key == key {
            return;
        }
        self.laws_key = key;
        let nm = self.materials.len();
        // The combination is symmetric to the bit (sums and products commute), so each
        // unordered pair is solved once.
        for i in 0..nm {
            for j in i..nm {
                let over = self.overrides.iter().rev().find(|o| {
                    (o.a as usize, o.b as usize) == (i, j) || (o.b as usize, o.a as usize) == (i, j)
                });
                let law = PairLaw::combine(&self.materials[i], &self.materials[j], over);
                self.laws[i * MAX_MATERIALS + j] = law;
                self.laws[j * MAX_MATERIALS + i] = law;
            }
        }
    }

    pub(super) fn build_shapes(&mut self) -> Result<()> {
        let cap = self.shapes.len();
        let mut k = 0usize;
        for n in self.info[..self.n_nodes].iter_mut() {
            n.vertex_owner = u32::MAX;
        }
        for (i, n) in self.info[..self.n_nodes].iter().enumerate() {
            if n.flags & flags::SPHERE != 0 {
                let slot = self.shapes.get_mut(k).ok_or(full(Store::Shapes, cap))?;
                *slot = Shape {
                    a: i as u32,
                    b: i as u32,
                    radius: n.radius,
                    material: n.material,
                    bond: u32::MAX,
                    c: u32::MAX,
                };
                k += 1;
            }
        }
        for (bi, b) in self.bonds[..self.n_bonds].iter().enumerate() {
            if b.capsule_radius > 0.0 {
                let slot = self.shapes.get_mut(k).ok_or(full(Store::Shapes, cap))?;
                *slot = Shape {
                    a: b.a,
                    b: b.b,
                    radius: b.capsule_radius,
                    material: b.material,
                    bond: bi as u32,
                    c: u32::MAX,
                };
                for v in [b.a, b.b] {
                    let node = &mut self.info[v as usize];
                    // A broken capsule owns nothing (as `hand_over_vertices` leaves it).
                    if node.vertex_owner == u32::MAX && !b.broken {
                        node.vertex_owner = k as u32;
                    }
                }
                k += 1;
            }
        }
        self.n_shapes = self.build_triangle_shapes(k)?;
        Ok(())
    }

    /// Bond `bond` has just broken: each of its end nodes whose vertex its capsule owned is
    /// handed to the first intact segment (in shape order) that still ends there, or to none.
    ///
    /// Without this the node where a wire now ends would keep a dead owner, and the surviving
    /// segment's contacts at that end would be dropped: another wire could sink into the free
    /// end unopposed and be thrown out by the whole overlap at once when the contact point
    /// left the vertex (a one-step force of 10⁸ N was seen on rockfall test 2).
    pub(super) fn hand_over_vertices(&mut self, bond: u32) {
        let shapes = &self.shapes[..self.n_shapes];
        let Some(dead) = shapes.iter().position(|sh| sh.bond == bond) else {
            return;
        };
        let b = &self.bonds[bond as usize];
        for v in [b.a, b.b] {
            if self.info[v as usize].vertex_owner != dead as u32 {
                continue;
            }
            let heir = shapes.iter().position(|sh| {
                sh.is_segment() && (sh.a == v || sh.b == v) && !self.bonds[sh.bond as usize].broken
            });
            self.info[v as usize].vertex_owner = heir.map_or(u32::MAX, |k| k as u32);
        }
    }

    fn build_bond_keys(&mut self) {
        for (i, b) in self.bonds[..self.n_bonds].iter().enumerate() {
            self.bond_keys[i] = BondKey {
                key: BondKey::of(b.a, b.b),
                bond: i as u32,
            };
        }
        self.bond_keys[..self.n_bonds]
            .sort_unstable_by(|x, y| x.key.cmp(&y.key).then(x.bond.cmp(&y.bond)));
    }

    /// The bonds' ends and constants from their records (damping over the present dt).
    fn fill_bond_columns(&mut self) {
        let dt = self.params.dt;
        let c = &mut self.bond_params;
        for (i, b) in self.bonds[..self.n_bonds].iter().enumerate() {
            self.ends[i] = [b.a, b.b];
            c.set4(param::REF_A, i, b.ref_a.to_array());
            c.set4(param::REF_B, i, b.ref_b.to_array());
            c.set(param::REST_LENGTH, i, b.rest_length);
            c.set(param::KIND, i, b.kind());
            c.set(param::ALIGNED, i, (b.ref_a == Quat::IDENTITY) as u8 as Real);
            let beta = match &b.law {
                BondLaw::Beam(beam) => {
                    let k = beam.stiffness();
                    let s = beam.strength();
                    c.set(param::K_AXIAL, i, k.axial);
                    c.set(param::K_TWIST, i, k.twist);
                    c.set(param::K_DIRECT, i, k.direct);
                    c.set(param::K_CARRY, i, k.carry);
                    c.set(param::INV_AREA, i, s.inv_area);
                    c.set(param::R_OVER_I, i, s.r_over_inertia);
                    c.set(param::INV_TENSILE, i, s.inv_tensile);
                    c.set(param::INV_SHEAR, i, s.inv_shear);
                    beam.beta
                }
                BondLaw::Parallel(pb) => pb.beta,
                BondLaw::Brake(br) => br.damping,
                BondLaw::MeshWire(w) => {
                    // The lane kernel's: the bending part's stiffness and the wire's axial
                    // stiffness (for its damping); it has no strength to read.
                    let k = w.bending();
                    c.set(param::K_AXIAL, i, w.k_axial);
                    c.set(param::K_TWIST, i, k.twist);
                    c.set(param::K_DIRECT, i, k.direct);
                    c.set(param::K_CARRY, i, k.carry);
                    w.beta
                }
            };
            c.set(param::BETA_DT, i, beta / dt);
        }
    }

    /// Cuts the nodes, bonds and pairs into `parts` blocks of about equal cost (bonds in
    /// whole lane groups), if not already cut so.
    pub(super) fn cut_blocks(&mut self, threads: usize) {
        // Blocks of fewer than this many nodes cost more to hand out than they save.
        const MIN_NODES_PER_BLOCK: usize = 256;
        let parts = threads.min(self.n_nodes / MIN_NODES_PER_BLOCK).max(1);
        if self.cuts.parts == parts {
            return;
        }
        // Node pass cost: one unit a node and one a contact end (cumulative by prefix sums
        // of the incidence ranges, which are consecutive).
        let prefix = |i: usize| -> u64 {
            if i == 0 {
                0
            } else {
                i as u64 * 4 + self.info[i - 1].incidence.contacts[1] as u64
            }
        };
        self.cuts.nodes = cut(self.n_nodes, parts, crate::num::LANES, prefix);
        self.cuts.bonds = cut(self.n_bonds, parts, crate::num::LANES, |i| i as u64);
        self.cuts.pairs = cut(self.n_pairs, parts, 1, |i| i as u64);
        self.cuts.parts = parts;
    }

    /// The rebuild margin of every node: half the skin (times the margin scale), or the
    /// distance it covers in `margin_steps` steps at its present speed if that is more (at
    /// most 20 skins).
    pub(super) fn set_margins(&mut self) {
        let p = self.params;
        let base = 0.5 * p.skin * self.margin_scale;
        let reach = p.margin_steps * p.dt;
        let c = &mut self.nodes;
        for i in 0..self.n_nodes {
            let v = c.get3(col::VEL, i);
            let speed = crate::real::m::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            let margin = (speed * reach).clamp(base, 20.0 * p.skin.max(base));
            c.set(
                col::MARGIN,
                i,
                if margin.is_finite() { margin } else { base },
            );
        }
    }
}
