//! Beam bonds four at a time: the scalar update of [`super::Bond::compute`] for an elastic
//! [`super::BeamBond`], written over lanes so that four independent bonds go through the same
//! chain of operations together.
//!
//! A single bond's update is a latency-bound chain (about 700 floating-point operations with
//! a dozen divisions and square roots, each waiting on the last); four bonds side by side give
//! the processor four independent chains and let the compiler pack pairs of lanes into SIMD
//! registers. Every lane performs exactly the operations of the scalar code, in the same
//! order and association (glam's formulas for quaternion products, dot and cross products
//! and matrix products are spelt out here as glam writes them), so each lane's result is
//! bit for bit that of the scalar path; `tests` check it on bonds in every state the fast
//! path accepts, and the golden digests of every model check it end to end.
//!
//! The fast path takes intact beam bonds whose end rotations are small enough for the series
//! of [`super::corotated`] (below 28° in the frame, and below 0.5 rad for the moment map) and
//! whose chord is not nearly opposite the mean end frame. A bond with plastic hinges goes
//! through the lanes too, with its hinges' flow computed per lane by the scalar
//! [`super::BeamBond::flow`] (a branchy return of a few operations) on the lanes' rotations.
//! Any other bond of a group — broken, another law, or a lane that left the small-angle
//! branch — is computed by the scalar path instead, so the batch changes speed, never bits.

use super::{Bond, BondLaw, BondLoads};
use crate::body::Node;
use crate::lanes::{M, Q, R, V};
use crate::real::{Real, Vec3};

pub use crate::lanes::LANES;

/// [`super::corotated::rotation_vector`] on its small-angle branch; the mask marks the lanes that
/// are on it (the others must be computed by the scalar path).
#[inline(always)]
fn rotation_vector(q: Q) -> (V, [bool; LANES]) {
    let flip = q.w.lt(R::splat(0.0));
    let v = V::select(flip, -V::new(q.x, q.y, q.z), V::new(q.x, q.y, q.z));
    let w = R::select(flip, -q.w, q.w);
    let s2 = v.dot(v);
    let fast = s2.lt(R::splat(0.0625) * w * w);
    let iw = R::splat(1.0).div(w);
    let t2 = s2 * iw * iw;
    (v.scale(R::splat(2.0) * atan_over_t(t2) * iw), fast)
}

/// [`super::corotated`]'s `atan(t)/t` series, both of its lengths, chosen per lane.
#[inline(always)]
fn atan_over_t(x: R) -> R {
    let c = |k: i32| -> R {
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        R::splat(sign / (2 * k + 1) as Real)
    };
    let x2 = x * x;
    let x4 = x2 * x2;
    let x8 = x4 * x4;
    let p01 = c(0) + c(1) * x;
    let p23 = c(2) + c(3) * x;
    let p45 = c(4) + c(5) * x;
    let p67 = c(6) + c(7) * x;
    let low = (p01 + p23 * x2) + (p45 + p67 * x2) * x4;
    let p89 = c(8) + c(9) * x;
    let p1011 = c(10) + c(11) * x;
    let p1213 = c(12) + c(13) * x;
    let high = (p89 + p1011 * x2) + p1213 * x4;
    R::select(x.lt(R::splat(0.01)), low, low + high * x8)
}

/// [`super::corotated::MomentMap`] on its series branch (mask: lanes on it).
#[derive(Clone, Copy)]
struct MomentMap {
    theta: V,
    c: R,
}

impl MomentMap {
    #[inline(always)]
    fn new(theta: V) -> (MomentMap, [bool; LANES]) {
        let t2 = theta.dot(theta);
        let c = R::splat(1.0 / 12.0) + t2.div(R::splat(720.0)) + (t2 * t2).div(R::splat(30240.0));
        (MomentMap { theta, c }, t2.lt(R::splat(0.25)))
    }
    #[inline(always)]
    fn apply(&self, g: V) -> V {
        let tg = self.theta.cross(g);
        g + tg.scale(R::splat(0.5)) + self.theta.cross(tg).scale(self.c)
    }
}

/// The per-lane constants of the beam law (see [`super::BeamBond`]).
struct Law {
    k_axial: R,
    k_twist: R,
    k_direct: R,
    k_carry: R,
    beta: R,
    inv_area: R,
    r_over_inertia: R,
    tensile_strength: R,
    shear_strength: R,
    axial_only: [bool; LANES],
}

impl Law {
    /// `BeamBond::gradients`.
    #[inline(always)]
    fn gradients(&self, u: R, ta: V, tb: V) -> (R, V, V) {
        let t = self.k_twist * (tb.x - ta.x);
        let (kd, ko) = (self.k_direct, self.k_carry);
        (
            self.k_axial * u,
            V::new(-t, kd * ta.y + ko * tb.y, kd * ta.z + ko * tb.z),
            V::new(t, ko * ta.y + kd * tb.y, ko * ta.z + kd * tb.z),
        )
    }
}

/// [`super::corotated::end_loads`].
#[inline(always)]
fn end_loads(n: R, ga: V, gb: V, map_a: &MomentMap, map_b: &MomentMap, inv_len: R) -> [V; 4] {
    let mut ma = map_a.apply(ga);
    let mut mb = map_b.apply(gb);
    let excess = R::splat(0.5) * (ma.x + mb.x);
    ma.x = ma.x - excess;
    mb.x = mb.x - excess;
    let fb = (ma + mb).cross(V::splat(Vec3::X)).scale(inv_len);
    let zero = R::splat(0.0);
    [
        V::new(n, zero, zero) - fb,
        -ma,
        V::new(-n, zero, zero) + fb,
        -mb,
    ]
}

/// True if `bond` is one the lanes compute: an intact beam bond (elastic or with hinges).
#[inline]
fn takes(bond: &Bond) -> bool {
    matches!(bond.law, BondLaw::Beam(_)) && !bond.broken
}

/// Computes the loads of a group of bonds, as [`Bond::compute`] on each would.
///
/// With the `std` feature on x86-64 (the host), the same code runs compiled for AVX2 where the
/// processor has it ([`avx2`]): the same operations, so the same bits, faster.
#[inline]
pub fn compute(group: &mut [Bond; LANES], nodes: &[Node]) {
    #[cfg(all(feature = "std", target_arch = "x86_64", not(feature = "f32")))]
    if let Some(avx2) = avx2::Avx2::detect() {
        avx2.compute(group, nodes);
        return;
    }
    compute_counted(group, nodes);
}

/// The bond groups compiled for AVX2 as well as for the x86-64 baseline, chosen at run time.
///
/// Four f64 lanes fill one AVX register (two SSE2 ones), and AVX's three-operand encoding
/// spares the register copies of SSE2's two-operand one. The function body is
/// [`compute_counted`], inlined into a function compiled with `avx2` enabled; the compiler
/// may pack and schedule its lanes differently, but it performs the same IEEE operations on
/// each lane (no fused multiply–add: `fma` is not enabled, and Rust never contracts a
/// multiplication and an addition by itself), so every result is bit for bit the baseline
/// build's; `tests` compares both with the scalar path.
#[cfg(all(feature = "std", target_arch = "x86_64", not(feature = "f32")))]
#[allow(unsafe_code)]
pub(crate) mod avx2 {
    use super::{compute_counted, Bond, Node, LANES};

    /// Proof that the processor running this code has AVX2 (and the OS saves its registers).
    #[derive(Clone, Copy)]
    pub(crate) struct Avx2(());

    impl Avx2 {
        /// `Some` if the processor has AVX2 (std's detection, cached after the first call).
        #[inline]
        pub(crate) fn detect() -> Option<Avx2> {
            std::is_x86_feature_detected!("avx2").then_some(Avx2(()))
        }

        /// [`compute_counted`] compiled for AVX2.
        #[inline]
        pub(crate) fn compute(self, group: &mut [Bond; LANES], nodes: &[Node]) -> [bool; LANES] {
            // SAFETY: calling a `#[target_feature(enable = "avx2")]` function is unsound only
            // on a processor without AVX2; an `Avx2` exists only if `detect` found it, and
            // `is_x86_feature_detected!` also checks that the OS saves the AVX registers.
            unsafe { compute_avx2(group, nodes) }
        }
    }

    #[target_feature(enable = "avx2")]
    fn compute_avx2(group: &mut [Bond; LANES], nodes: &[Node]) -> [bool; LANES] {
        compute_counted(group, nodes)
    }
}

/// [`compute`], returning which of the group's bonds the lanes computed (the others went
/// through the scalar path).
#[inline(always)]
fn compute_counted(group: &mut [Bond; LANES], nodes: &[Node]) -> [bool; LANES] {
    let eligible: [bool; LANES] = core::array::from_fn(|k| takes(&group[k]));
    let Some(first) = eligible.iter().position(|&e| e) else {
        for b in group.iter_mut() {
            b.compute(&nodes[b.a as usize], &nodes[b.b as usize]);
        }
        return [false; LANES];
    };
    // Lanes without an eligible bond repeat the first eligible one (and are not written).
    let src: [usize; LANES] = core::array::from_fn(|k| if eligible[k] { k } else { first });
    let bond = |k: usize| &group[src[k]];
    let node_a = |k: usize| &nodes[bond(k).a as usize];
    let node_b = |k: usize| &nodes[bond(k).b as usize];
    let beam = |k: usize| match &bond(k).law {
        BondLaw::Beam(b) => b,
        _ => unreachable!("lanes hold beam bonds only"),
    };
    let law = Law {
        k_axial: R(core::array::from_fn(|k| beam(k).k_axial)),
        k_twist: R(core::array::from_fn(|k| beam(k).k_twist)),
        k_direct: R(core::array::from_fn(|k| beam(k).k_direct)),
        k_carry: R(core::array::from_fn(|k| beam(k).k_carry)),
        beta: R(core::array::from_fn(|k| beam(k).beta)),
        inv_area: R(core::array::from_fn(|k| beam(k).inv_area)),
        r_over_inertia: R(core::array::from_fn(|k| beam(k).r_over_inertia)),
        tensile_strength: R(core::array::from_fn(|k| beam(k).params.tensile_strength)),
        shear_strength: R(core::array::from_fn(|k| beam(k).params.shear_strength)),
        axial_only: core::array::from_fn(|k| beam(k).params.axial_failure_only),
    };
    let pa = V::gather(|k| node_a(k).pos);
    let pb = V::gather(|k| node_b(k).pos);
    let qa = Q::gather(|k| node_a(k).rot);
    let qb = Q::gather(|k| node_b(k).rot);
    let ref_a = Q::gather(|k| bond(k).ref_a);
    let ref_b = Q::gather(|k| bond(k).ref_b);
    let l0 = R(core::array::from_fn(|k| bond(k).rest_length));

    // corotated::deformation
    let d = pb - pa;
    let length = d.dot(d).sqrt();
    let inv_length = R::splat(1.0).div(length);
    let axis = d.scale(inv_length);
    let fa = qa.mul(ref_a);
    let fb0 = qb.mul(ref_b);
    let fb = Q::select(fa.dot(fb0).lt(R::splat(0.0)), -fb0, fb0);
    let mean = (fa + fb).normalize();
    let (x, y, z, w) = (mean.x, mean.y, mean.z, mean.w);
    let (one, two) = (R::splat(1.0), R::splat(2.0));
    let mean_x = V::new(
        one - two * (y * y + z * z),
        two * (x * y + w * z),
        two * (x * z - w * y),
    );
    // corotated::rotation_arc(mean_x, axis)
    let arc_w = one + mean_x.dot(axis);
    // Nearly opposite (`arc_w < 1e-6`) takes the scalar path's special case.
    let arc_near_opposite = arc_w.lt(R::splat(1e-6));
    let c = mean_x.cross(axis);
    let arc = Q {
        x: c.x,
        y: c.y,
        z: c.z,
        w: arc_w,
    }
    .normalize();
    let frame = arc.mul(mean);
    let inv = frame.conjugate();
    let (theta_a, fast_a) = rotation_vector(inv.mul(fa));
    let (theta_b, fast_b) = rotation_vector(inv.mul(fb));
    let rot = M::from_quat(frame);
    let stretch = length - l0;
    let (map_a, map_ok_a) = MomentMap::new(theta_a);
    let (map_b, map_ok_b) = MomentMap::new(theta_b);

    // corotated::rates
    let va = V::gather(|k| node_a(k).vel);
    let vb = V::gather(|k| node_b(k).vel);
    let dv = rot.mul_transpose(vb - va);
    let wa = rot.mul_transpose(V::gather(|k| node_a(k).angvel));
    let wb = rot.mul_transpose(V::gather(|k| node_b(k).angvel));
    let spin = V::new(
        R::splat(0.5) * (wa.x + wb.x),
        -dv.z * inv_length,
        dv.y * inv_length,
    );
    let rate_a = wa - spin;
    let rate_b = wb - spin;

    // BeamBond::loads: the hinges' plastic flow lane by lane through the scalar `flow`, on a
    // copy of the bond whose new plastic state is kept only if the lane's result is used.
    // Groups without a hinge (the elastic models) skip it all.
    let (mut ta, mut tb) = (theta_a, theta_b);
    let hinged: [bool; LANES] =
        core::array::from_fn(|k| beam(k).params.plastic_moment < Real::INFINITY);
    let mut plastic_work = [0.0; LANES];
    let mut plastic_state = [(Vec3::ZERO, Vec3::ZERO); LANES];
    if hinged.contains(&true) {
        for k in (0..LANES).filter(|&k| hinged[k]) {
            let old = beam(k);
            let mut new = *old;
            let (a, b, work) = new.flow(
                theta_a.lane(k) - old.plastic_a,
                theta_b.lane(k) - old.plastic_b,
            );
            (ta.x.0[k], ta.y.0[k], ta.z.0[k]) = (a.x, a.y, a.z);
            (tb.x.0[k], tb.y.0[k], tb.z.0[k]) = (b.x, b.y, b.z);
            plastic_work[k] = work;
            plastic_state[k] = (new.plastic_a, new.plastic_b);
        }
    }
    let (n, ga, gb) = law.gradients(stretch, ta, tb);
    let el = end_loads(n, ga, gb, &map_a, &map_b, inv_length);
    let axial = el[0].x;
    let shear = (el[0].y * el[0].y + el[0].z * el[0].z).sqrt();
    let twist = el[1].x;
    let bending_a = (el[1].y * el[1].y + el[1].z * el[1].z).sqrt();
    let bending_b = (el[3].y * el[3].y + el[3].z * el[3].z).sqrt();
    let dtw = tb.x - ta.x;
    let (kd, ko) = (law.k_direct, law.k_carry);
    let bend = |a: R, b: R| kd * (a * a + b * b) + two * ko * a * b;
    let strain_energy = R::splat(0.5)
        * (law.k_axial * stretch * stretch
            + law.k_twist * dtw * dtw
            + bend(ta.y, tb.y)
            + bend(ta.z, tb.z));
    let damped = R::splat(0.0).lt(law.beta);
    let b = law.beta;
    let (dn, dga, dgb) = law.gradients(b * dv.x, rate_a.scale(b), rate_b.scale(b));
    let dl = end_loads(dn, dga, dgb, &map_a, &map_b, inv_length);
    let zero = V::splat(Vec3::ZERO);
    let dmp: [V; 4] = core::array::from_fn(|i| V::select(damped, dl[i], zero));
    let (inv_a, r_i) = (law.inv_area, law.r_over_inertia);
    let axial_stress = axial * inv_a;
    let sigma = axial_stress + bending_a.max(bending_b) * r_i;
    let tau = twist.abs() * (R::splat(0.5) * r_i) + shear * (R::splat(4.0 / 3.0) * inv_a);
    let axial_break = axial_stress.ge(law.tensile_strength);
    let sigma_break = sigma.ge(law.tensile_strength);
    let tau_break = tau.ge(law.shear_strength);

    // LocalLoads::finish
    let damping_power = -(dmp[2].dot(dv) + dmp[1].dot(wa) + dmp[3].dot(wb));
    let force_b = rot.mul(el[2] + dmp[2]);
    let torque_a = rot.mul(el[1] + dmp[1]);
    let torque_b = rot.mul(el[3] + dmp[3]);

    let mut by_lanes = [false; LANES];
    for k in 0..LANES {
        if !eligible[k] {
            let bond = &mut group[k];
            bond.compute(&nodes[bond.a as usize], &nodes[bond.b as usize]);
            continue;
        }
        let fast = !arc_near_opposite[k] && fast_a[k] && fast_b[k] && map_ok_a[k] && map_ok_b[k];
        let bond = &mut group[k];
        if !fast {
            bond.compute(&nodes[bond.a as usize], &nodes[bond.b as usize]);
            continue;
        }
        if hinged[k] {
            if let BondLaw::Beam(beam) = &mut bond.law {
                (beam.plastic_a, beam.plastic_b) = plastic_state[k];
            }
        }
        let fb = force_b.lane(k);
        bond.loads = BondLoads {
            force_a: -fb,
            torque_a: torque_a.lane(k),
            force_b: fb,
            torque_b: torque_b.lane(k),
            axial: axial.0[k],
            shear: shear.0[k],
            twist: twist.0[k],
            bending_a: bending_a.0[k],
            bending_b: bending_b.0[k],
            strain_energy: strain_energy.0[k],
            damping_power: damping_power.0[k],
            plastic_work: plastic_work[k],
            breaks: if law.axial_only[k] {
                axial_break[k]
            } else {
                sigma_break[k] || tau_break[k]
            },
        };
        by_lanes[k] = true;
    }
    by_lanes
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bond::corotated::make_reference;
    use crate::bond::{BeamBond, BeamParams};
    use crate::real::Quat;

    /// Every field of the loads as raw bits (so that −0 ≠ +0 and NaN = NaN).
    #[allow(clippy::unnecessary_cast)] // the bits are u32 in the f32 build
    fn bits(l: &BondLoads) -> [u64; 20] {
        let v = |v: Vec3| {
            [
                v.x.to_bits() as u64,
                v.y.to_bits() as u64,
                v.z.to_bits() as u64,
            ]
        };
        let s = |x: Real| x.to_bits() as u64;
        let (fa, ta, fb, tb) = (v(l.force_a), v(l.torque_a), v(l.force_b), v(l.torque_b));
        [
            fa[0],
            fa[1],
            fa[2],
            ta[0],
            ta[1],
            ta[2],
            fb[0],
            fb[1],
            fb[2],
            tb[0],
            tb[1],
            tb[2],
            s(l.axial),
            s(l.shear),
            s(l.twist),
            s(l.bending_a),
            s(l.bending_b),
            s(l.strain_energy),
            s(l.damping_power),
            s(l.plastic_work) ^ (l.breaks as u64) << 63,
        ]
    }

    /// Groups of bonds in every state the fast path must handle or hand back — deformations
    /// from 1e-7 rad to past the series' range, damped and undamped, axial-only failure,
    /// breaking, broken, hinged — give exactly the scalar path's loads.
    #[test]
    fn groups_match_the_scalar_update_bit_for_bit() {
        let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut rnd = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) as Real
        };
        let (mut fast, mut scalar, mut flowing) = (0, 0, 0);
        #[cfg(all(feature = "std", target_arch = "x86_64", not(feature = "f32")))]
        let mut wide_groups = 0;
        for trial in 0..2000 {
            let scale = [1e-7, 1e-4, 1e-2, 0.1, 0.3, 0.8, 2.0][trial % 7] as Real;
            let mut nodes = [Node::new(Vec3::ZERO, 0.004, 0.02, 1e-6); 2 * LANES];
            for n in nodes.iter_mut() {
                n.pos = Vec3::new(rnd(), rnd(), rnd()) * 0.1;
                n.rot = Quat::from_scaled_axis(Vec3::new(rnd(), rnd(), rnd()) * 6.0);
            }
            let mut group = [Bond::EMPTY; LANES];
            for (k, bond) in group.iter_mut().enumerate() {
                let (a, b) = (2 * k, 2 * k + 1);
                let (ref_a, ref_b, l0) = make_reference(&nodes[a], &nodes[b]).unwrap();
                let mut p = BeamParams::elastic(1.6e11, 0.3, 0.002);
                p.damping_ratio = if rnd() > 0.0 { 0.02 } else { 0.0 };
                p.axial_failure_only = rnd() > 0.3;
                p.tensile_strength = if rnd() > 0.2 { 2.1e10 } else { 1e6 };
                p.shear_strength = p.tensile_strength / 1.7;
                if rnd() > 0.4 {
                    // The ring wire's M_p, or a low one that yields at small rotations.
                    p.plastic_moment = if rnd() > 0.0 { 47.0 } else { 2.0 };
                }
                let mut beam = BeamBond::new(p, l0, 0.01);
                if rnd() > 0.0 {
                    // A hinge that has already flowed.
                    beam.plastic_a = Vec3::new(rnd(), rnd(), rnd()) * 0.2;
                    beam.plastic_b = Vec3::new(rnd(), rnd(), rnd()) * 0.2;
                }
                *bond = Bond {
                    a: a as u32,
                    b: b as u32,
                    rest_length: l0,
                    ref_a,
                    ref_b,
                    law: BondLaw::Beam(beam),
                    capsule_radius: 0.004,
                    material: 0,
                    broken: rnd() > 0.45,
                    loads: BondLoads::default(),
                    ..Bond::EMPTY
                };
            }
            // Deform: turn and move every node a little (or a lot) from where the bonds were made.
            for n in nodes.iter_mut() {
                n.rot = Quat::from_scaled_axis(Vec3::new(rnd(), rnd(), rnd()) * scale) * n.rot;
                n.pos += Vec3::new(rnd(), rnd(), rnd()) * (0.01 * scale);
                n.vel = Vec3::new(rnd(), rnd(), rnd()) * 5.0;
                n.angvel = Vec3::new(rnd(), rnd(), rnd()) * 50.0;
            }
            let mut want = group;
            for b in want.iter_mut() {
                b.compute(&nodes[b.a as usize], &nodes[b.b as usize]);
            }
            #[cfg(all(feature = "std", target_arch = "x86_64", not(feature = "f32")))]
            let before = group;
            let by_lanes = compute_counted(&mut group, &nodes);
            // The AVX2 build of the same code (where the processor has it) takes the same
            // lanes and gives the same bits.
            #[cfg(all(feature = "std", target_arch = "x86_64", not(feature = "f32")))]
            if let Some(avx2) = avx2::Avx2::detect() {
                let mut wide = before;
                assert_eq!(
                    avx2.compute(&mut wide, &nodes),
                    by_lanes,
                    "AVX2, trial {trial}"
                );
                wide_groups += 1;
                for k in 0..LANES {
                    assert_eq!(
                        bits(&wide[k].loads),
                        bits(&want[k].loads),
                        "AVX2, trial {trial}, lane {k}, scale {scale}"
                    );
                    assert_eq!(wide[k].law, want[k].law, "AVX2, trial {trial}, lane {k}");
                }
            }
            flowing += (0..LANES)
                .filter(|&k| by_lanes[k] && want[k].loads.plastic_work > 0.0)
                .count();
            let lanes = by_lanes.iter().filter(|&&l| l).count();
            fast += lanes;
            scalar += LANES - lanes;
            for k in 0..LANES {
                assert_eq!(
                    bits(&group[k].loads),
                    bits(&want[k].loads),
                    "trial {trial}, lane {k}, scale {scale}"
                );
                assert_eq!(
                    group[k].law, want[k].law,
                    "trial {trial}, lane {k}: law state"
                );
            }
        }
        // Both paths were exercised: the lanes on most of the intact bonds, elastic and
        // hinged; the scalar path on the broken ones (about half) and large rotations. And
        // the lanes computed hinges that flowed (a plastic work).
        assert!(
            fast > 4000 && scalar > 1000,
            "lanes {fast}, scalar {scalar}"
        );
        assert!(
            flowing > 100,
            "the lanes computed only {flowing} flowing hinges"
        );
        // On a processor with AVX2 every group also went through the AVX2 build.
        #[cfg(all(feature = "std", target_arch = "x86_64", not(feature = "f32")))]
        if avx2::Avx2::detect().is_some() {
            assert_eq!(wide_groups, 2000);
        }
    }
}
