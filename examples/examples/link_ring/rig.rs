//! The link-node groups in the tensile rig: nodes, chords and diameters, and the pull.

use crate::curve::Curve;
use crate::law::{LinkLaw, BAR_RADIUS_M, TENSILE_PIECES};
use crate::ring_loop::{add_loops, ring_loop, set_time_step, LoopPieces, Tension};
use anyhow::Result;
use ringnet_core::bond::{BondLaw, MeshWireParams};
use ringnet_core::contact::Material;
use ringnet_core::model::link_shape::{self, LinkShape};
use ringnet_core::model::tensile::link::{self, add_link_group, LinkPoint};
use ringnet_core::model::RingParams;
use ringnet_core::ring_loop::RingLoopStorage;
use ringnet_core::storage::Capacity;
use ringnet_core::{BondSpec, Params, Real, Vec3, VecStorage, World};

/// Global damping of the rig, 1/s (the fine rig's).
const DAMPING_PER_S: Real = 20.0;

/// What a pull of a link-node group gave.
pub struct LinkRun {
    /// The curve in the fine rig's displacement (the link one plus the fine geometry's
    /// slack).
    pub curve: Curve,
    /// That slack, m.
    pub slack: Real,
    /// Node count.
    pub nodes: usize,
    /// Time step, s.
    pub dt: Real,
    /// Ring loops broken by the end (of the loops there were).
    pub broken_loops: (usize, usize),
}

/// How much further than the fine curve's end a group of loops is pulled to its first
/// break, at most, m.
const BREAK_REACH_M: Real = 0.1;

/// Builds the link-node group in the rig (with `shape`'s coupling on each ring, if given)
/// and pulls it to 20 mm past the fine curve's end (its break), and a group of loops on to
/// its first break.
pub fn link_curve(
    ring: &RingParams,
    law: &LinkLaw,
    tension: Tension,
    (rows, cols, speed): (i32, i32, Real),
    fine: &Curve,
    shape: Option<&LinkShape>,
) -> Result<LinkRun> {
    let bars = 2 * cols as usize;
    let rings = (rows * cols) as usize;
    let cap = Capacity {
        nodes: 4 * rings + bars,
        bonds: rings * 4 * TENSILE_PIECES,
        walls: 0,
        shapes: 4 * rings + bars,
        pairs: 64 * (4 * rings + bars),
    };
    let mut storage = VecStorage::new(cap);
    // A ring's loop, its two diameters and its shape element.
    let mut loop_storage = RingLoopStorage::new(4 * rings);
    let mut p = Params::new(1e-6);
    p.gravity = Vec3::ZERO;
    p.global_damping = DAMPING_PER_S;
    let mut w = World::new(storage.buffers(), p)?;
    w.attach_ring_loops(loop_storage.buffers())?;
    w.add_material(Material::hertz(2.1e11, 0.3, 0.2, 0.6))?;
    let group = add_link_group(
        &mut w,
        ring,
        law,
        (rows as u32, cols as u32),
        BAR_RADIUS_M,
        speed,
    )?;
    let (rounds, top) = (&group.rounds[..], &group.top[..]);
    let loops = add_link_chords(&mut w, law, rounds, tension)?;
    add_loops(&mut w, &loops)?;
    if let Some(shape) = shape {
        for round in rounds {
            link_shape::add_ring_shape(&mut w, shape, round.map(|pt| pt.0))?;
        }
    }
    p.dt = set_time_step(&mut w, p)?;
    let slack = link::slack(ring, rows as u32);
    let y0 = w.position(top[0] as usize).y;
    let d_end = fine.disp.last().copied().unwrap_or(0.0) + 0.02;
    let mut curve = Curve::default();
    // A row every 20 µm of pull (the fine single ring's output spacing).
    let every = (2e-5 / speed / p.dt).round().max(1.0) as u64;
    let mut step = 0u64;
    loop {
        w.step()?;
        step += 1;
        let d = w.position(top[0] as usize).y - y0 + slack;
        if step.is_multiple_of(every) {
            // The bars' reaction: the bonds' and the loops' pull on them.
            let f: Real = -top
                .iter()
                .map(|&i| w.node(i as usize).force.y)
                .sum::<Real>();
            curve.disp.push(d);
            curve.force.push(f);
        }
        // Wire loops break: pulled on to the first break (the group's break load), at most
        // BREAK_REACH_M further.
        if d > d_end {
            let broke = w.ring_loops().iter().any(|l| l.is_broken());
            if loops.is_empty() || broke || d > d_end + BREAK_REACH_M {
                break;
            }
        }
    }
    let lps = w.ring_loops();
    Ok(LinkRun {
        curve,
        slack,
        nodes: w.node_count(),
        dt: p.dt,
        broken_loops: (lps.iter().filter(|l| l.is_broken()).count(), lps.len()),
    })
}

/// Adds each ring's pieces: the tensile law on its quarter chords (or returns it as one
/// loop per ring), the bending law on its diameters.
pub fn add_link_chords(
    w: &mut World<'_>,
    law: &LinkLaw,
    rounds: &[[LinkPoint; 4]],
    tension: Tension,
) -> Result<Vec<LoopPieces>> {
    // The straight length between two link points is the rig's, corrected by the
    // difference in what they wrap; a quarter chord is half that of a link point's path to
    // the opposite one through the chord's other end (a pull across the ring does not wrap
    // the link points at its sides).
    let free_half = law.free_half();
    let mut pieces: Vec<PieceBond> = Vec::new();
    let mut loops = Vec::new();
    let mut diameters = Vec::new();
    for round in rounds {
        if tension == Tension::Loop {
            loops.push(ring_loop(law, round)?);
        }
        // Quarter chords: half the path across the ring through the chord's far end, so a
        // chord's rest shortens by half of each piece's distance to straight; elastic.
        if tension == Tension::Chords {
            for k in 0..4 {
                let ((a, la, _), (b, lb, _)) = (round[k], round[(k + 1) % 4]);
                let half_path = 0.5 * free_half - la - lb;
                for pc in law.tension.iter().filter(|pc| pc.slope > 0.0) {
                    let rest = half_path - 0.5 * pc.engage;
                    let k_chord = pc.slope * (0.5 * law.straight_rig) / half_path;
                    pieces.push((a, b, rest, k_chord, piece_wire(pc.cap)));
                }
            }
        }
        diameters.extend([(round[0], round[2]), (round[1], round[3])]);
    }
    add_pieces(w, &pieces)?;
    add_bending(w, law, &diameters)?;
    Ok(loops)
}

/// A piece as a bond: its ends, rest length (m), stiffness (N/m) and wire.
type PieceBond = (u32, u32, Real, Real, MeshWireParams);

/// A chord piece's wire: elastic up to `cap`.
fn piece_wire(cap: Real) -> MeshWireParams {
    MeshWireParams {
        young: 2e11,
        radius: 0.002,
        strands: 1.0,
        yield_force: cap,
        hardening_ratio: 0.0,
        plateau_force: cap,
        bending_scale: 0.0,
        damping_ratio: 0.0,
    }
}

/// Adds the bending law on each diameter (its two link points) as the core's plastic
/// two-node ring loop ([`LinkLaw::diameter`]: its stroke stretched at link ends).
pub fn add_bending(
    w: &mut World<'_>,
    law: &LinkLaw,
    diameters: &[(LinkPoint, LinkPoint)],
) -> ringnet_core::Result<()> {
    for &((a, la, link_a), (b, lb, link_b)) in diameters {
        let (rest, loop_law) = law.diameter((la, lb), (link_a, link_b))?;
        w.add_ring_loop(&[a, b], rest, loop_law)?;
    }
    Ok(())
}

/// Adds the pieces as mesh wires without capsules; each piece's rest length and stiffness
/// are its own, not the built distance's.
fn add_pieces(w: &mut World<'_>, pieces: &[PieceBond]) -> ringnet_core::Result<()> {
    let first = w.bonds().len();
    for &(a, b, _, _, params) in pieces {
        w.add_bond(a, b, BondSpec::MeshWire(params), 0.0, 0)?;
    }
    for (k, &(_, _, rest, stiff, _)) in pieces.iter().enumerate() {
        let bond = &mut w.bonds_mut()[first + k];
        bond.rest_length = rest;
        if let BondLaw::MeshWire(m) = &mut bond.law {
            m.k_axial = stiff;
        }
    }
    Ok(())
}
