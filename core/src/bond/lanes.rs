//! The bond stage of a step: every bond's update from its two nodes, beams and mesh wires
//! four at a time.
//!
//! A group of four consecutive bonds that are all beams goes through the lane kernel
//! ([`super::frame::measure`] and [`super::beam::update`] instantiated over
//! [`Lanes`]); the bonds of a ring or a rope are consecutive and join consecutive nodes, so
//! such a group reads its nodes' columns with plain loads (other groups gather them lane by
//! lane). A hinged beam's plastic flow (a short, branchy return mapping) runs lane by lane on
//! the lanes' rotations. A group of four mesh wires (the mesh builder adds them consecutively)
//! takes the same frame and the beam update with the wires' bending stiffness over the lanes,
//! its axial return mapping lane by lane, and the axial force and its damping over the lanes
//! again ([`wire`]). Any other group (a mixed one, or one with a broken bond), and the tail
//! of a block, takes the scalar instantiation of the same code ([`Bond::update`]), so the
//! lanes change the speed, never a bit.
//!
//! On an x86-64 host with the `std` feature, the stage runs a second build of the same code
//! compiled for AVX2 when the processor has it ([`crate::simd`]): the same IEEE operations
//! lane by lane (no fused multiply–add), so the same bits.

mod wire;

use super::beam::{self, BeamUpdate, Deformation, Stiffness, Strength};
use super::frame::{self, Frame};
use super::{kind, param, state, Bond, BondLaw, Ends};
use crate::columns::{lanes, put3, quat, vec3, Block, ColumnsRef, Group};
use crate::node::col;
use crate::num::{Lanes, Wide, LANES, Q4, V3};
use crate::real::Real;

/// What every bond of the stage reads.
pub(crate) struct BondStage<'a> {
    /// The nodes' hot state.
    pub nodes: ColumnsRef<'a, { col::COUNT }>,
    /// Every bond's constants.
    pub params: ColumnsRef<'a, { param::COUNT }>,
    /// Every bond's end nodes.
    pub ends: &'a [[u32; 2]],
    /// Take the damping rate from the last update (false when preparing).
    pub rates: bool,
}

/// A block of consecutive bonds and their state.
pub(crate) struct BondBlock<'a> {
    /// The block's state columns (item 0 is bond `state.start`).
    pub state: Block<'a, { state::COUNT }>,
    /// The block's records.
    pub bonds: &'a mut [Bond],
}

impl BondStage<'_> {
    /// Updates every bond of `block`; returns true if one meets its breakage criterion.
    pub(crate) fn run(&self, block: &mut BondBlock<'_>) -> bool {
        run_stage(self, block)
    }

    #[inline(always)]
    fn run_inline<W: Wide>(&self, block: &mut BondBlock<'_>) -> bool {
        let n = block.bonds.len();
        let first_group = block.state.start / LANES;
        let lane = kind::HINGED_BEAM as Real;
        let wire = kind::MESH_WIRE as Real;
        let mut breaks = false;
        for g in 0..n.div_ceil(LANES) {
            let i = g * LANES;
            let k = &self.params.group(first_group + g)[param::KIND];
            if i + LANES > n {
                for i in i..n {
                    breaks |= self.single(block, i);
                }
            } else if k[0] == wire && k[1] == wire && k[2] == wire && k[3] == wire {
                breaks |= match self.ends_kind(block.state.start + i) {
                    Ends4::Run => self.wire_group::<W, RUN>(block, g),
                    Ends4::Closing => self.wire_group::<W, CLOSING>(block, g),
                    Ends4::Gather => self.wire_group::<W, GATHER>(block, g),
                };
            } else if k[0] <= lane && k[1] <= lane && k[2] <= lane && k[3] <= lane {
                let hinged = k[0] + k[1] + k[2] + k[3] > 0.0;
                let al = &self.params.group(first_group + g)[param::ALIGNED];
                let aligned = al[0] + al[1] + al[2] + al[3] == 4.0;
                let ends = self.ends_kind(block.state.start + i);
                // One straight-line instantiation per case: no lane is indexed at run time.
                breaks |= match (ends, hinged, aligned) {
                    (Ends4::Run, false, true) => self.group::<W, RUN, false, true>(block, g),
                    (Ends4::Closing, false, true) => {
                        self.group::<W, CLOSING, false, true>(block, g)
                    }
                    (Ends4::Gather, false, true) => self.group::<W, GATHER, false, true>(block, g),
                    (Ends4::Run, false, false) => self.group::<W, RUN, false, false>(block, g),
                    (Ends4::Closing, false, false) => {
                        self.group::<W, CLOSING, false, false>(block, g)
                    }
                    (Ends4::Gather, false, false) => {
                        self.group::<W, GATHER, false, false>(block, g)
                    }
                    (Ends4::Run, true, _) => self.group::<W, RUN, true, false>(block, g),
                    (Ends4::Closing, true, _) => self.group::<W, CLOSING, true, false>(block, g),
                    (Ends4::Gather, true, _) => self.group::<W, GATHER, true, false>(block, g),
                };
            } else {
                for i in i..i + LANES {
                    breaks |= self.single(block, i);
                }
            }
        }
        breaks
    }

    /// How the nodes of bonds `g..g + 4` (global indices) lie.
    #[inline(always)]
    fn ends_kind(&self, g: usize) -> Ends4 {
        let e = &self.ends[g..g + LANES];
        let (a, b) = (
            [e[0][0], e[1][0], e[2][0], e[3][0]],
            [e[0][1], e[1][1], e[2][1], e[3][1]],
        );
        let run3 = |x: &[u32; LANES]| x[1] == x[0] + 1 && x[2] == x[0] + 2;
        if run3(&a) && a[3] == a[0] + 3 && run3(&b) {
            if b[3] == b[0] + 3 {
                Ends4::Run
            } else {
                Ends4::Closing
            }
        } else {
            Ends4::Gather
        }
    }

    /// Node positions and orientations of lanes: `first..first + 4` for [`RUN`], the same
    /// with node `last` in lane 3 for [`CLOSING`], `idx` for [`GATHER`].
    #[inline(always)]
    fn nodes4<W: Wide, const ENDS: u8>(&self, idx: [u32; LANES]) -> (V3<W>, Q4<W>) {
        (
            V3::new(
                self.node_field::<W, ENDS>(col::POS, idx),
                self.node_field::<W, ENDS>(col::POS + 1, idx),
                self.node_field::<W, ENDS>(col::POS + 2, idx),
            ),
            Q4::new(
                self.node_field::<W, ENDS>(col::ROT, idx),
                self.node_field::<W, ENDS>(col::ROT + 1, idx),
                self.node_field::<W, ENDS>(col::ROT + 2, idx),
                self.node_field::<W, ENDS>(col::ROT + 3, idx),
            ),
        )
    }

    /// Node field `column` of lanes `idx` (see [`BondStage::nodes4`]).
    #[inline(always)]
    fn node_field<W: Wide, const ENDS: u8>(&self, column: usize, idx: [u32; LANES]) -> W {
        let c = &self.nodes;
        if ENDS == GATHER {
            return W::set(
                c.get(column, idx[0] as usize),
                c.get(column, idx[1] as usize),
                c.get(column, idx[2] as usize),
                c.get(column, idx[3] as usize),
            );
        }
        let l: W = c.window(idx[0] as usize).wide(column);
        if ENDS == CLOSING {
            l.with_last(c.get(column, idx[3] as usize))
        } else {
            l
        }
    }

    /// The frame and deformation of bonds `first..first + 4` (global indices; their nodes
    /// lying as `ENDS` says, every reference at the identity if `ALIGNED`).
    #[inline(always)]
    fn measure<W: Wide, const ENDS: u8, const ALIGNED: bool>(
        &self,
        first: usize,
    ) -> (Frame<W>, Deformation<W>) {
        let p = self.params.group(first / LANES);
        let e = &self.ends[first..first + LANES];
        let (pa, qa) = self.nodes4::<W, ENDS>([e[0][0], e[1][0], e[2][0], e[3][0]]);
        let (pb, qb) = self.nodes4::<W, ENDS>([e[0][1], e[1][1], e[2][1], e[3][1]]);
        // A lane whose reference at a is the identity takes node a's frame as it is (the
        // scalar path's rule, so the bits are the same however the bonds are grouped).
        let fa = if ALIGNED {
            qa
        } else {
            let aligned = W::splat(0.5).lt(lanes(p, param::ALIGNED));
            Q4::select(
                aligned,
                qa,
                qa.times(quat::<W, { param::COUNT }>(p, param::REF_A)),
            )
        };
        let fb = qb.times(quat::<W, { param::COUNT }>(p, param::REF_B));
        let fr = frame::measure(pa, pb, fa, fb);
        let now = Deformation {
            stretch: fr.length - lanes(p, param::REST_LENGTH),
            theta_a: fr.theta_a(),
            theta_b: fr.theta_b(),
        };
        (fr, now)
    }

    /// The lane kernel on the block's group `g` of beams (their nodes lying as `ENDS` says,
    /// `HINGED` if one has plastic hinges); true if one breaks.
    #[inline(always)]
    fn group<W: Wide, const ENDS: u8, const HINGED: bool, const ALIGNED: bool>(
        &self,
        block: &mut BondBlock<'_>,
        g: usize,
    ) -> bool {
        let first = block.state.start + g * LANES;
        let p = self.params.group(first / LANES);
        let (fr, now) = self.measure::<W, ENDS, ALIGNED>(first);
        let ld = |c: usize| -> W { lanes(p, c) };
        let (ta, tb) = if HINGED {
            hinge_flow(
                &mut block.bonds[g * LANES..(g + 1) * LANES],
                now.theta_a,
                now.theta_b,
            )
        } else {
            (now.theta_a, now.theta_b)
        };
        let st = block.state.cols.group_mut(g);

        // The last update's deformation; when preparing there is none to take a rate from,
        // and β/dt is taken as 0.
        let prev = Deformation {
            stretch: lanes(st, state::STRETCH),
            theta_a: vec3(st, state::THETA_A),
            theta_b: vec3(st, state::THETA_B),
        };
        let beta_dt = if self.rates {
            ld(param::BETA_DT)
        } else {
            W::splat(0.0)
        };
        let k = Stiffness {
            axial: ld(param::K_AXIAL),
            twist: ld(param::K_TWIST),
            direct: ld(param::K_DIRECT),
            carry: ld(param::K_CARRY),
        };
        let strength = Strength {
            inv_area: ld(param::INV_AREA),
            r_over_inertia: ld(param::R_OVER_I),
            inv_tensile: ld(param::INV_TENSILE),
            inv_shear: ld(param::INV_SHEAR),
        };
        let up = beam::update(&fr, &k, &strength, &now, (ta, tb), &prev, beta_dt);
        store(st, &up, &now);
        mark_breaking::<W>(&mut block.bonds[g * LANES..(g + 1) * LANES], up.breaks)
    }

    /// The scalar path on bond `i` of the block; true if it breaks.
    #[inline(always)]
    fn single(&self, block: &mut BondBlock<'_>, i: usize) -> bool {
        let g = block.state.start + i;
        let st = &mut block.state.cols;
        if self.params.get(param::KIND, g) == kind::BROKEN as Real {
            for c in (state::FORCE_B..state::AXIAL + 1).chain([state::UTILISATION]) {
                st.set(c, i, 0.0);
            }
            return false;
        }
        let [a, b] = self.ends[g];
        let c = &self.nodes;
        let node = |n: u32| {
            let n = n as usize;
            (V3::from_array(c.get3(col::POS, n)), {
                let [x, y, z, w] = c.get4(col::ROT, n);
                Q4::new(x, y, z, w)
            })
        };
        let ((pa, qa), (pb, qb)) = (node(a), node(b));
        let prev = Deformation {
            stretch: st.get(state::STRETCH, i),
            theta_a: V3::from_array(st.get3(state::THETA_A, i)),
            theta_b: V3::from_array(st.get3(state::THETA_B, i)),
        };
        let bond = &mut block.bonds[i];
        let up = bond.update(
            &Ends { pa, pb, qa, qb },
            self.rates.then_some(&prev),
            self.params.get(param::BETA_DT, g),
        );
        let l = &up.loads;
        st.set3(state::FORCE_B, i, [l.force_b.x, l.force_b.y, l.force_b.z]);
        st.set3(
            state::TORQUE_A,
            i,
            [l.torque_a.x, l.torque_a.y, l.torque_a.z],
        );
        st.set3(
            state::TORQUE_B,
            i,
            [l.torque_b.x, l.torque_b.y, l.torque_b.z],
        );
        st.set(state::AXIAL, i, l.axial);
        st.set(state::UTILISATION, i, l.utilisation);
        st.set(
            state::DISSIPATED,
            i,
            st.get(state::DISSIPATED, i) + l.dissipated,
        );
        st.set(state::STRETCH, i, up.now.stretch);
        let (ta, tb) = (up.now.theta_a, up.now.theta_b);
        st.set3(state::THETA_A, i, [ta.x, ta.y, ta.z]);
        st.set3(state::THETA_B, i, [tb.x, tb.y, tb.z]);
        bond.last_plastic_work = up.plastic_work;
        bond.plastic_work += up.plastic_work;
        if l.breaks {
            bond.breaking = true;
        }
        l.breaks
    }
}

/// How the nodes of a group of four bonds lie in the node store.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Ends4 {
    /// Bond k joins nodes a₀ + k and b₀ + k.
    Run,
    /// As [`Ends4::Run`] but for the fourth bond's b node (a ring's closing bond).
    Closing,
    /// Anything else.
    Gather,
}

/// `nodes4` reads four consecutive nodes.
const RUN: u8 = 0;
/// `nodes4` reads three consecutive nodes and a fourth one elsewhere.
const CLOSING: u8 = 1;
/// `nodes4` reads four nodes anywhere.
const GATHER: u8 = 2;

/// Stores a group's update `up` and its deformation `now` in its state columns (what
/// [`BondStage::single`] stores for one bond).
#[inline(always)]
fn store<W: Wide>(st: &mut Group<{ state::COUNT }>, up: &BeamUpdate<W>, now: &Deformation<W>) {
    let dissipated: W = lanes(st, state::DISSIPATED);
    put3(st, state::FORCE_B, up.force_b);
    put3(st, state::TORQUE_A, up.torque_a);
    put3(st, state::TORQUE_B, up.torque_b);
    st[state::AXIAL] = up.axial.to_array();
    st[state::UTILISATION] = up.utilisation.to_array();
    st[state::DISSIPATED] = (dissipated + up.dissipated).to_array();
    st[state::STRETCH] = now.stretch.to_array();
    put3(st, state::THETA_A, now.theta_a);
    put3(st, state::THETA_B, now.theta_b);
}

/// Marks the lanes of `breaks` as breaking in their records; true if one is.
#[inline(always)]
fn mark_breaking<W: Wide>(bonds: &mut [Bond], breaks: W::Mask) -> bool {
    if W::any(breaks) {
        for (k, bond) in bonds.iter_mut().enumerate() {
            if W::mask_lane(breaks, k) {
                bond.breaking = true;
            }
        }
        return true;
    }
    false
}

/// The plastic flow of a group's hinged lanes (the scalar return mapping of
/// [`super::BeamBond::flow`], lane by lane), out of line so that the elastic path keeps its
/// lanes in registers; returns the elastic end rotations.
#[inline(never)]
fn hinge_flow<W: Wide>(bonds: &mut [Bond], ta: V3<W>, tb: V3<W>) -> (V3<W>, V3<W>) {
    let arrays = |v: V3<W>| {
        V3::new(
            Lanes(v.x.to_array()),
            Lanes(v.y.to_array()),
            Lanes(v.z.to_array()),
        )
    };
    let (mut ta, mut tb) = (arrays(ta), arrays(tb));
    for (k, bond) in bonds.iter_mut().enumerate() {
        if let BondLaw::Beam(beam) = &mut bond.law {
            if !beam.is_hinged() {
                continue;
            }
            let (a, b, work) = beam.flow(
                ta.lane(k).vec() - beam.plastic_a,
                tb.lane(k).vec() - beam.plastic_b,
            );
            (ta.x.0[k], ta.y.0[k], ta.z.0[k]) = (a.x, a.y, a.z);
            (tb.x.0[k], tb.y.0[k], tb.z.0[k]) = (b.x, b.y, b.z);
            bond.last_plastic_work = work;
            bond.plastic_work += work;
        }
    }
    let wide = |v: V3<Lanes>| {
        V3::new(
            W::from_array(v.x.0),
            W::from_array(v.y.0),
            W::from_array(v.z.0),
        )
    };
    (wide(ta), wide(tb))
}

/// [`BondStage::run_inline`] on lanes of `W`.
#[inline(always)]
fn run_with<W: Wide>(stage: &BondStage<'_>, block: &mut BondBlock<'_>) -> bool {
    stage.run_inline::<W>(block)
}

crate::simd::with_avx2_lanes! {
    /// [`BondStage::run`], built for the baseline and for AVX2 ([`crate::simd`]).
    fn run_stage<'s, 'b, 'c>(stage: &'s BondStage<'c>, block: &'s mut BondBlock<'b>) -> bool = run_with
}
