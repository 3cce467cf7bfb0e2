//! A calibration study for issue 19's link-node ring: the ring as four shared link nodes
//! joined by chords, calibrated in the tensile rig on the fine single ring and then tried,
//! unchanged, on the fine chain of three and 2 × 2 group.
//!
//! The link ring (E, N, W, S nodes; a node where two rings hook is shared by both):
//!
//! * **quarter chords** (E–N, N–W, W–S, S–E) are the straightened wire: slack until the
//!   ring's half between two opposite link nodes is straight, then elastic with the fine
//!   ring's tensile stiffness, and perfectly plastic at the bundle's break force F_b (so a
//!   ring pulled straight carries at most 2·F_b, the fine ring's break load);
//! * **two diameters** (N–S, E–W) carry the bending domain: a convex, piecewise-linear law
//!   sampled from the fine single ring's curve, built as parallel tension-only mesh wires
//!   that engage one after another (a wire of slope kᵢ − kᵢ₋₁ slack up to knot i). Each
//!   loads plastically (hardening slope kᵢ, unloading 20 times stiffer), as a bent ring
//!   stays bent.
//!
//! Both are functions of the distance to straight, so one law serves every ring whatever
//! holds its link points: the straight length between two link points is the wire's half
//! perimeter less what it wraps round at each end, a 10 mm bar in the rig (the wire's
//! centre line 14 mm from the bar's) or another ring's wire at a link (the link node sits
//! between the two wires, each wire's centre line wraps the other's at twice the capsule
//! radius). The rig's straight length is measured on the fine curve (where its tensile
//! slope meets zero force); the wraps give the others from it.
//!
//! What is calibrated on what: on the fine single ring alone, the bending law (its curve
//! sampled at knots), the quarter chords' stiffness (its tensile slope) and its straight
//! length. The chain of three and the 2 × 2 group are predictions. The link groups are
//! built taut (linked rings' wires touching, bars touching the wire); the fine groups start
//! slack, and their displacement is compared at the link one's plus the slack the fine
//! geometry gives (1 mm at each bar, and the difference between the taut and the built
//! centre distance at each link in a column).
//!
//! The comparison is the rig's: force at 10 displacements (5 across the bending domain,
//! 0.15–0.75 of the displacement where the fine force first reaches 10 % of its peak; 5 in
//! the tensile domain, where it first reaches 20, 35, 50, 65 and 80 %) and the peak force.
//!
//! ```sh
//! cargo run --release -p ringnet-examples --example link_ring_rig
//! ```

use anyhow::{anyhow, Result};
use ringnet_core::bond::{BondLaw, MeshWireParams};
use ringnet_core::contact::Material;
use ringnet_core::model::RingParams;
use ringnet_core::storage::Capacity;
use ringnet_core::{BondSpec, Motion, Node, Params, Real, Vec3, VecStorage, World};
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// The three rigs: name, rows, columns, pull speed (m/s), as the fine calibration runs.
const RIGS: [(&str, i32, i32, Real); 3] = [
    ("single", 1, 1, 0.01),
    ("chain3", 3, 1, 0.1),
    ("square2x2", 2, 2, 0.1),
];
/// Loading bar radius of the rig, m, and its clearance from the wire at the start.
const BAR_RADIUS_M: Real = 0.01;
const BAR_GAP_M: Real = 0.001;
/// Column pitch of the rings over their diameter (the fine rig's net: rings across overlap
/// by a sixth of d).
const COLUMN_PITCH_OVER_D: Real = 0.25 / 0.3;
/// Global damping of the rig, 1/s (the fine rig's).
const DAMPING_PER_S: Real = 20.0;
/// Pieces of the piecewise-linear law: over the bending domain (up to 10 % of the fine
/// single ring's peak, on the diameters) and over the tensile domain (10–80 %, on the
/// quarter chords, knots evenly spaced in force).
const BEND_PIECES: usize = 8;
const TENSILE_PIECES: usize = 6;
/// Hardening ratio of the bending wires: they load with slope kᵢ, unload with kᵢ/h.
const BEND_HARDENING: Real = 0.05;
/// The search range of the link stretch, and its golden-section iterations (the bracket
/// shrinks to 0.618^n of the range).
const STRETCH_MAX: Real = 1.0;
const STRETCH_ITERATIONS: usize = 14;

/// A force–displacement curve.
#[derive(Clone, Debug, Default)]
struct Curve {
    disp: Vec<Real>,
    force: Vec<Real>,
}

impl Curve {
    /// The force at displacement `d` (linear interpolation; 0 before the first row).
    fn at(&self, d: Real) -> Real {
        let i = self.disp.partition_point(|&x| x < d);
        if i == 0 || i >= self.disp.len() {
            return if i == 0 {
                0.0
            } else {
                *self.force.last().unwrap()
            };
        }
        let (x0, x1) = (self.disp[i - 1], self.disp[i]);
        let (f0, f1) = (self.force[i - 1], self.force[i]);
        f0 + (f1 - f0) * (d - x0) / (x1 - x0).max(1e-12)
    }
    fn peak(&self) -> Real {
        self.force.iter().cloned().fold(0.0, Real::max)
    }
    /// The first displacement where the force reaches `f`.
    fn first_reaching(&self, f: Real) -> Real {
        let i = self.force.iter().position(|&x| x >= f).unwrap_or(0);
        self.disp[i]
    }
    /// The tensile domain as a line through the points at 20 % and 80 % of the peak: its
    /// slope (N/m) and where it meets zero force (m).
    fn tensile_line(&self) -> (Real, Real) {
        let peak = self.peak();
        let (d20, d80) = (
            self.first_reaching(0.2 * peak),
            self.first_reaching(0.8 * peak),
        );
        let k = (self.at(d80) - self.at(d20)) / (d80 - d20);
        (k, d20 - self.at(d20) / k)
    }
    /// The rig's 10 comparison displacements.
    fn points(&self) -> [Real; 10] {
        let peak = self.peak();
        let d10 = self.first_reaching(0.1 * peak);
        let mut p = [0.0; 10];
        for k in 0..5 {
            p[k] = d10 * (0.15 + 0.15 * k as Real);
            p[5 + k] = self.first_reaching(peak * (0.2 + 0.15 * k as Real));
        }
        p
    }
}

fn main() -> Result<()> {
    let ring = RingParams::default();
    // The fine curves: run here, or read from the `force_displacement.csv` of earlier
    // `ringnet run`s of the same rigs in `DIR/fine_<rig>/` (`link_ring_rig DIR`).
    let saved = std::env::args().nth(1);
    let mut fine = Vec::new();
    for (name, _, _, speed) in RIGS {
        let t = Instant::now();
        let c = match &saved {
            Some(dir) => read_curve(&format!("{dir}/fine_{name}/force_displacement.csv"))?,
            None => fine_curve(name, speed)?,
        };
        println!(
            "fine {name}: peak {:.1} kN ({:.1} s)",
            c.peak() / 1e3,
            t.elapsed().as_secs_f64()
        );
        fine.push(c);
    }
    let law = calibrate(&ring, &fine[0], &fine[1])?;
    println!(
        "calibrated: straight length in the rig {:.4} m; wrap loss at a bar {:.4} m, at a link \
         {:.4} m and link stretch {:.3} (chain of three); {} bending pieces (diameters), {} \
         tensile pieces (chords)",
        law.straight_rig,
        law.bar_loss,
        law.link_loss,
        law.link_stretch,
        law.bend.len(),
        law.tension.len()
    );
    for (name, set) in [("bending", &law.bend), ("tensile", &law.tension)] {
        for pc in set {
            println!(
                "  {name} piece: engages {:.4} m from straight, slope {:.3e} N/m, cap {:.1} kN",
                pc.engage,
                pc.slope,
                pc.cap / 1e3
            );
        }
    }
    for ((name, rows, cols, speed), f) in RIGS.iter().zip(&fine) {
        let t = Instant::now();
        let (link, slack, nodes, dt) = link_curve(&ring, &law, *rows, *cols, *speed, f)?;
        let wall = t.elapsed().as_secs_f64();
        println!(
            "\n{name}: link ring, {nodes} nodes, dt {:.1} µs, {wall:.2} s wall; \
                  fine slack {slack:.4} m",
            dt * 1e6
        );
        let mut worst: Real = 0.0;
        for (k, d) in f.points().iter().enumerate() {
            let (ff, fl) = (f.at(*d), link.at(*d));
            let err = fl / ff - 1.0;
            worst = worst.max(err.abs());
            println!(
                "  {} point {}: d {d:.4} m, fine {:8.2} kN, link {:8.2} kN, {:+6.1} %",
                if k < 5 { "bending" } else { "tensile" },
                k % 5 + 1,
                ff / 1e3,
                fl / 1e3,
                100.0 * err
            );
        }
        let ((kf, of), (kl, ol)) = (f.tensile_line(), link.tensile_line());
        println!(
            "  tensile line: fine {:.3e} N/m from {of:.4} m, link {:.3e} N/m from {ol:.4} m",
            kf, kl
        );
        let (pf, pl) = (f.peak(), link.peak());
        println!(
            "  peak: fine {:.1} kN, link {:.1} kN, {:+.1} %; worst point {:.1} %",
            pf / 1e3,
            pl / 1e3,
            100.0 * (pl / pf - 1.0),
            100.0 * worst
        );
    }
    Ok(())
}

/// Runs the fine rig (the shipped ring, N = 36 hinged) through the host and returns its
/// force–displacement curve, cut at the peak (the break).
fn fine_curve(group: &str, speed: Real) -> Result<Curve> {
    let duration = if group == "single" { 20.0 } else { 8.0 };
    let src = format!(
        "[scenario]\nname = \"fine_{group}\"\ndescription = \"fine reference\"\n\
         [run]\nduration_s = {duration}\noutput_interval_s = 0.002\n\
         [model]\nkind = \"ring_tensile\"\ngroup = \"{group}\"\npull_speed_mps = {speed}\n"
    );
    let scenario = ringnet::scenario::parse_str(&src, "fine.toml")?;
    let cancel = AtomicBool::new(false);
    let (out, _) = ringnet::run::simulate(&scenario, &mut |_, _| {}, &cancel)?;
    let table = out
        .tables
        .iter()
        .find(|t| t.name == "force_displacement")
        .ok_or_else(|| anyhow!("no force_displacement table"))?;
    let mut c = Curve::default();
    for row in &table.rows {
        c.disp.push(row[0]);
        c.force.push(row[1]);
    }
    Ok(cut_at_peak(c))
}

/// A curve from a `force_displacement.csv` (header, then displacement and force).
fn read_curve(path: &str) -> Result<Curve> {
    let text = std::fs::read_to_string(path).map_err(|e| anyhow!("{path}: {e}"))?;
    let mut c = Curve::default();
    for line in text.lines().skip(1) {
        let mut cols = line.split(',').map(|v| v.trim().parse::<Real>());
        match (cols.next(), cols.next()) {
            (Some(Ok(d)), Some(Ok(f))) => {
                c.disp.push(d);
                c.force.push(f);
            }
            _ => return Err(anyhow!("{path}: not a displacement,force row: {line}")),
        }
    }
    Ok(cut_at_peak(c))
}

/// The curve up to its peak (the break).
fn cut_at_peak(mut c: Curve) -> Curve {
    let i_peak = c
        .force
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map(|(i, _)| i)
        .unwrap_or(0);
    c.disp.truncate(i_peak + 1);
    c.force.truncate(i_peak + 1);
    c
}

/// A piece of the link ring's law: a tension-only wire slack until the distance to straight
/// (of the diameter, or of the quarter chord's path across the ring) falls to `engage`, then
/// adding `slope` (N/m, of the rig ring pulled across), up to `cap` (N).
#[derive(Clone, Copy, Debug)]
struct Piece {
    engage: Real,
    slope: Real,
    cap: Real,
}

/// The link ring's calibrated law.
#[derive(Clone, Debug)]
struct LinkLaw {
    /// Straight length between the rig's two bars (bar centre to bar centre), m: where the
    /// fine single ring's tensile line meets zero force, the reference of `engage`.
    straight_rig: Real,
    /// The bending law, on each diameter.
    bend: Vec<Piece>,
    /// The tensile law, on each quarter chord (the ring pulled across is two paths of two
    /// chords, so a chord's stiffness is the ring's).
    tension: Vec<Piece>,
    /// What the wire's straight length loses where it wraps a bar (its centre line 14 mm
    /// from the bar's, half a turn: geometry) and where it wraps another ring at a link
    /// (calibrated on the chain of three), m.
    bar_loss: Real,
    link_loss: Real,
    /// How much longer the bending domain's stroke is for each end of a diameter at a link
    /// instead of a bar (a ring hooked on a wire bends round a tighter, yielding support),
    /// calibrated on the chain of three's bending points: the law's distances times
    /// `1 + link_stretch·(links among the two ends)/2`, its slopes over that.
    link_stretch: Real,
}

/// The convex piecewise-linear interpolant of `curve` through the displacements `at`, as
/// pieces (engaging at `reference − (start + d)`), after the force `base` the earlier
/// pieces carry; each capped at its share `cap_total·slope/Σslope`, or, if `cap_total` is
/// 0, at its force at the last knot.
fn pieces(curve: &Curve, at: &[Real], reference: Real, base: Real, cap_total: Real) -> Vec<Piece> {
    let mut out: Vec<Piece> = Vec::new();
    let mut last_slope = 0.0;
    let end = *at.last().unwrap_or(&0.0);
    for w in at.windows(2) {
        let fa = (curve.at(w[0]) - base).max(0.0);
        let fb = (curve.at(w[1]) - base).max(0.0);
        let slope = ((fb - fa) / (w[1] - w[0])).max(last_slope);
        let added = slope - last_slope;
        if added > 0.0 {
            out.push(Piece {
                engage: reference - w[0],
                slope: added,
                cap: added * (end - w[0]),
            });
        }
        last_slope = slope;
    }
    if cap_total > 0.0 {
        let total: Real = out.iter().map(|p| p.slope).sum();
        for p in &mut out {
            p.cap = cap_total * p.slope / total;
        }
    }
    out
}

/// Where the rig's bars sit from the ring centre at the start (fine rig: 1 mm clear).
fn bar_offset(ring: &RingParams, gap: Real) -> Real {
    0.5 * ring.diameter_m - ring.capsule_radius() - BAR_RADIUS_M - gap
}

/// The rig's geometry for `rows` of link rings: the bar-to-bar length the link group starts
/// at (built taut, bars touching), and the fine group's slack on it (1 mm at each bar, and
/// each link in a column built at the fine net's row pitch, linked neighbours overlapping
/// by 0.1·d, instead of taut).
fn rig_geometry(ring: &RingParams, rows: i32) -> (Real, Real) {
    let pitch = taut_pitch(ring);
    let start = 2.0 * bar_offset(ring, 0.0) + (rows - 1) as Real * pitch;
    let slack = 2.0 * BAR_GAP_M + (rows - 1) as Real * (pitch - 0.9 * ring.diameter_m);
    (start, slack)
}

/// Centre distance of two linked rings pulled taut (their wires touching), m.
fn taut_pitch(ring: &RingParams) -> Real {
    ring.diameter_m - 2.0 * ring.capsule_radius()
}

/// Calibrates the link law: the bending law, chord stiffness and straight length on the
/// fine single ring, the wrap loss at a link on the fine chain of three.
fn calibrate(ring: &RingParams, single: &Curve, chain3: &Curve) -> Result<LinkLaw> {
    let (_, onset) = single.tensile_line();
    let start = 2.0 * bar_offset(ring, BAR_GAP_M);
    let straight_rig = start + onset;
    let peak = single.peak();
    // Bending: even knots from the start (the 1 mm bar gaps taken up: the link rig starts
    // touching) to 10 % of the peak; tension: knots at even steps of force to 80 %.
    let (d0, d10) = (2.0 * BAR_GAP_M, single.first_reaching(0.1 * peak));
    let bend_at: Vec<Real> = (0..=BEND_PIECES)
        .map(|k| d0 + (d10 - d0) * k as Real / BEND_PIECES as Real)
        .collect();
    let tension_at: Vec<Real> = (0..=TENSILE_PIECES)
        .map(|k| single.first_reaching(peak * (0.1 + 0.7 * k as Real / TENSILE_PIECES as Real)))
        .collect();
    let reference = straight_rig - start;
    let bend = pieces(single, &bend_at, reference, 0.0, 0.0);
    // A ring pulled straight carries twice a chord's force and the diameter's: the chords'
    // caps leave it at the fine ring's break load, 2·F_b.
    let bend_cap: Real = bend.iter().map(|p| p.cap).sum();
    let chord_cap = ring.break_force() - 0.5 * bend_cap;
    let tension = pieces(single, &tension_at, reference, single.at(d10), chord_cap);
    // The chain straightens at its tensile onset: three rings' free half perimeters less
    // two bar wraps and four link wraps (each link shortens both its rings).
    let bar_loss = 0.5 * PI * (BAR_RADIUS_M + ring.capsule_radius());
    let free_half = straight_rig + 2.0 * bar_loss;
    let (link_start, slack) = rig_geometry(ring, 3);
    let (_, chain_onset) = chain3.tensile_line();
    let link_loss = (3.0 * free_half - 2.0 * bar_loss - (link_start + chain_onset - slack)) / 4.0;
    let mut law = LinkLaw {
        straight_rig,
        bend,
        tension,
        bar_loss,
        link_loss,
        link_stretch: 0.0,
    };
    // The stretch: golden-section search on the chain's five bending points (the sum of
    // squared log force ratios).
    let (_, _, _, speed) = RIGS[1];
    let mut misfit = |stretch: Real| -> Result<Real> {
        law.link_stretch = stretch;
        let (link, ..) = link_curve(ring, &law, 3, 1, speed, chain3)?;
        let points = chain3.points();
        Ok(points[..5]
            .iter()
            .map(|&d| ((link.at(d).max(1.0)) / chain3.at(d)).ln().powi(2))
            .sum())
    };
    let (mut lo, mut hi) = (0.0, STRETCH_MAX);
    let g = 0.5 * (5.0_f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut f1, mut f2) = (misfit(x1)?, misfit(x2)?);
    for _ in 0..STRETCH_ITERATIONS {
        if f1 < f2 {
            (hi, x2, f2) = (x2, x1, f1);
            x1 = hi - g * (hi - lo);
            f1 = misfit(x1)?;
        } else {
            (lo, x1, f1) = (x1, x2, f2);
            x2 = lo + g * (hi - lo);
            f2 = misfit(x2)?;
        }
    }
    law.link_stretch = 0.5 * (lo + hi);
    Ok(law)
}

/// Builds the link-node group in the rig and pulls it; returns the curve in the fine
/// rig's displacement (the link one plus the fine geometry's slack), the slack, the node
/// count and the time step.
fn link_curve(
    ring: &RingParams,
    law: &LinkLaw,
    rows: i32,
    cols: i32,
    speed: Real,
    fine: &Curve,
) -> Result<(Curve, Real, usize, Real)> {
    let bars = 2 * cols as usize;
    let rings = (rows * cols) as usize;
    let cap = Capacity {
        nodes: 4 * rings + bars,
        bonds: rings * (4 * TENSILE_PIECES + 2 * BEND_PIECES),
        walls: 0,
        shapes: 4 * rings + bars,
        pairs: 64 * (4 * rings + bars),
    };
    let mut storage = VecStorage::new(cap);
    let mut p = Params::new(1e-6);
    p.gravity = Vec3::ZERO;
    p.global_damping = DAMPING_PER_S;
    let mut w = World::new(storage.buffers(), p)?;
    w.add_material(Material::hertz(2.1e11, 0.3, 0.2, 0.6))?;
    let (rounds, top) = add_link_nodes(&mut w, ring, law, rows, cols, speed)?;
    add_link_chords(&mut w, law, &rounds)?;
    p.dt = 1.0;
    w.set_params(p);
    p.dt = 0.8 * w.critical_dt();
    w.set_params(p);
    w.prepare()?;
    let (_, slack) = rig_geometry(ring, rows);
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
            let f: Real = -top
                .iter()
                .map(|&i| w.node(i as usize).force.y)
                .sum::<Real>();
            curve.disp.push(d);
            curve.force.push(f);
        }
        if d > d_end {
            break;
        }
    }
    Ok((curve, slack, w.node_count(), p.dt))
}

/// Each ring's link nodes in order E, N, W, S, with what its wire loses in straight length
/// at each and whether it is a link (not a bar or a free edge).
type Rounds = Vec<[(u32, Real, bool); 4]>;

/// Adds the link nodes of `rows` × `cols` rings at the taut pitch, the bottom row's S
/// nodes fixed (the bottom bars) and the top row's N nodes pulled at `speed` (the top bars,
/// returned), each node with a quarter of each of its rings' wire mass.
fn add_link_nodes(
    w: &mut World<'_>,
    ring: &RingParams,
    law: &LinkLaw,
    rows: i32,
    cols: i32,
    speed: Real,
) -> Result<(Rounds, Vec<u32>)> {
    let (c, pitch, bar) = (
        ring.capsule_radius(),
        taut_pitch(ring),
        bar_offset(ring, 0.0),
    );
    // Ring (i, j) is centred on the half-pitch lattice point (2j, 2i); its E/N/W/S nodes
    // are the lattice neighbours, except the bar nodes, at the bar's offset instead. Rows
    // are taut (the fine rows' slack is the displacement offset); columns at the fine net's
    // pitch, so an across link sits where the fine rings' wires cross (at a taut 0.292 m
    // pitch the 2 × 2 group turns tensile 55 mm early and half as stiff, at 0.20 m 8 mm
    // late: docs/barrier-model.md).
    let across = COLUMN_PITCH_OVER_D * ring.diameter_m;
    let mut ids: BTreeMap<(i32, i32), u32> = BTreeMap::new();
    let mut mass: BTreeMap<u32, Real> = BTreeMap::new();
    let mut top = Vec::new();
    let ring_mass = ring.linear_density() * PI * ring.diameter_m;
    let mut rounds = Vec::new();
    for i in 0..rows {
        for j in 0..cols {
            let (cx, cy) = (2 * j, 2 * i);
            let mut round = [(0, 0.0, false); 4];
            for (k, (dx, dy)) in [(1, 0), (0, 1), (-1, 0), (0, -1)].into_iter().enumerate() {
                let key = (cx + dx, cy + dy);
                let (bottom_bar, top_bar) = (dy == -1 && i == 0, dy == 1 && i == rows - 1);
                let id = match ids.get(&key) {
                    Some(&id) => id,
                    None => {
                        let centre =
                            Vec3::new(cx as Real * 0.5 * across, cy as Real * 0.5 * pitch, 0.0);
                        let reach = if bottom_bar || top_bar {
                            bar
                        } else {
                            0.5 * pitch
                        };
                        let pos =
                            centre + Vec3::new(dx as Real * 0.5 * across, dy as Real * reach, 0.0);
                        let mut n = Node::new(pos, c, 1.0, 1.0);
                        if bottom_bar {
                            n.motion = Motion::Fixed;
                        }
                        if top_bar {
                            n.motion = Motion::Prescribed {
                                velocity: [0.0, speed, 0.0],
                                angular_velocity: [0.0; 3],
                            };
                        }
                        let id = w.add_node(n)?;
                        if top_bar {
                            top.push(id);
                        }
                        ids.insert(key, id);
                        id
                    }
                };
                // An edge node (no ring beside it, no bar) holds nothing: no wrap.
                let edge = dy == 0 && !(0..cols).contains(&(j + dx));
                let loss = match (edge, bottom_bar || top_bar) {
                    (true, _) => 0.0,
                    (false, true) => law.bar_loss,
                    (false, false) => law.link_loss,
                };
                round[k] = (id, loss, !(edge || bottom_bar || top_bar));
                *mass.entry(id).or_insert(0.0) += 0.25 * ring_mass;
            }
            rounds.push(round);
        }
    }
    for (&id, &m) in &mass {
        w.edit_node(id as usize, |n| {
            n.mass = m;
            n.inertia = m * 0.01;
        })?;
    }
    Ok((rounds, top))
}

/// Adds each ring's pieces: the tensile law on its quarter chords, the bending law on its
/// diameters.
fn add_link_chords(w: &mut World<'_>, law: &LinkLaw, rounds: &Rounds) -> Result<()> {
    // The straight length between two link points is the rig's, corrected by the
    // difference in what they wrap; a quarter chord is half that of a link point's path to
    // the opposite one through the chord's other end (a pull across the ring does not wrap
    // the link points at its sides).
    let free_half = law.straight_rig + 2.0 * law.bar_loss;
    let mut bonds: Vec<(u32, u32, Real, Real, MeshWireParams)> = Vec::new();
    let wire = |cap: Real, hardening: Real| MeshWireParams {
        young: 2e11,
        radius: 0.002,
        strands: 1.0,
        yield_force: if hardening > 0.0 { 1.0 } else { cap },
        hardening_ratio: hardening,
        plateau_force: cap,
        bending_scale: 0.0,
        damping_ratio: 0.0,
    };
    for round in rounds {
        // Quarter chords: half the path across the ring through the chord's far end, so a
        // chord's rest shortens by half of each piece's distance to straight; elastic.
        for k in 0..4 {
            let ((a, la, _), (b, lb, _)) = (round[k], round[(k + 1) % 4]);
            let half_path = 0.5 * free_half - la - lb;
            for pc in &law.tension {
                let rest = half_path - 0.5 * pc.engage;
                let k_chord = pc.slope * (0.5 * law.straight_rig) / half_path;
                bonds.push((a, b, rest, k_chord, wire(pc.cap, 0.0)));
            }
        }
        // Diameters: plastic (a bent ring stays bent), loading with the piece's slope.
        for (x, y) in [(0, 2), (1, 3)] {
            let ((a, la, link_a), (b, lb, link_b)) = (round[x], round[y]);
            let straight = free_half - la - lb;
            let f = 1.0 + 0.5 * law.link_stretch * (link_a as u8 + link_b as u8) as Real;
            for pc in &law.bend {
                let params = wire(pc.cap, BEND_HARDENING);
                let k = pc.slope / f / BEND_HARDENING;
                bonds.push((a, b, straight - f * pc.engage, k, params));
            }
        }
    }
    // Each piece's rest length and stiffness are its own, not the built distance's.
    let first = w.bonds().len();
    for &(a, b, _, _, params) in &bonds {
        w.add_bond(a, b, BondSpec::MeshWire(params), 0.0, 0)?;
    }
    for (k, &(_, _, rest, stiff, _)) in bonds.iter().enumerate() {
        let bond = &mut w.bonds_mut()[first + k];
        bond.rest_length = rest;
        if let BondLaw::MeshWire(m) = &mut bond.law {
            m.k_axial = stiff;
        }
    }
    Ok(())
}
