//! The calibration study of the link ring tier (`ring.model = "link"`): each ring as four
//! link nodes (E, N, W, S; a node where two rings hook is shared by both), calibrated in the
//! tensile rig on the fine single ring and chain of three, then tried, unchanged, on the fine
//! 2 × 2 group. It prints the law it fits as the core's constant
//! (`ringnet_core::model::link_ring::CALIBRATED`, which the tier uses).
//!
//! The ring's two domains:
//!
//! * **bending**, on the two diameters (N–S, E–W): a convex piecewise-linear law sampled
//!   from the fine single ring's curve up to 10 % of its peak, the pieces engaging one after
//!   another (a piece of slope kᵢ − kᵢ₋₁ slack until knot i), as a plastic two-node ring loop
//!   (unloading 20 times steeper: a bent ring stays bent), capped at its force with the ring
//!   straight;
//! * **tension**, the straightened wire, sampled the same way from 10 % to 80 % of the
//!   peak and capped so that a ring pulled straight carries the fine ring's 2·F_b, carried
//!   either ([`ring_loop::Tension`]) by four **quarter chords** between fixed link points,
//!   or by one **loop** through the four nodes that slides freely through them (one tension
//!   round the ring: the core's [`ringnet_core::ring_loop::RingLoop`], breaking at its cap).
//!
//! Both laws are functions of the distance to straight, so one law serves every ring
//! whatever holds its link points: the straight length between two link points is the
//! wire's half perimeter less what it wraps at each end: a 10 mm bar in the rig (the wire's
//! centre line 14 mm from the bar's, half a turn: geometry) or another ring at a link.
//!
//! Calibrated on the fine single ring: the two laws (sampled) and the rig's straight length
//! (where its tensile line meets zero force). On the fine chain of three: the wrap loss at
//! a link (from the chain's tensile onset) and the link stretch (a diameter's bending
//! stroke is longer by that factor per link end; golden-section search on the chain's five
//! bending points). The 2 × 2 group is a prediction. Rows are built taut (wires touching,
//! bars touching) and compared at the link displacement plus the fine geometry's slack (1
//! mm at each bar, and the difference between taut and built centre distance at each link
//! in a column); columns at the fine net's pitch.
//!
//! The comparison is the rig's ([`curve::Curve::points`]): force at 10 displacements (5
//! across the bending domain, 0.15–0.75 of the displacement where the fine force first
//! reaches 10 % of its peak; 5 in the tensile domain, where it first reaches 20, 35, 50, 65
//! and 80 %) and the peak force. The fine rigs are run first (about a minute), or read
//! from `DIR/fine_<rig>/force_displacement.csv` of earlier `ringnet run`s of the rigs.
//!
//! Then the shape coupling ([`shape`], `ringnet_core::model::link_shape::CALIBRATED_SHAPE`,
//! printed): its path from the fine single ring's width (the rig's `width_m`), its two
//! stiffnesses and cap by a grid on the three rigs' 30 points (about 20 s); each rig is then
//! run with the wire as chords, as a loop, and as a loop with the coupling.
//!
//! Last, the calibrated loop ring, coupled, meets an impact beside the fine ring ([`net`]: the
//! peer net and sphere, about 10 s).
//!
//! ```sh
//! cargo run --release -p ringnet-examples --example link_ring [DIR [FILE]]
//! ```
//!
//! With FILE, it also writes the fine rigs' points and break loads there (the data of
//! `tests/tests/link_ring_calibration.rs`, `tests/data/fine_rig_points.csv`).

mod curve;
mod law;
mod net;
mod rig;
mod ring_loop;
mod shape;

use anyhow::Result;
use curve::{fine_curve, read_curve};
use law::calibrate;
use rig::link_curve;
use ring_loop::Tension;
use ringnet_core::model::RingParams;
use ringnet_core::Real;
use std::time::Instant;

/// The three rigs: name, rows, columns, pull speed (m/s), as the fine calibration runs.
pub const RIGS: [(&str, i32, i32, Real); 3] = [
    ("single", 1, 1, 0.01),
    ("chain3", 3, 1, 0.1),
    ("square2x2", 2, 2, 0.1),
];

fn main() -> Result<()> {
    let ring = RingParams::default();
    // The fine curves: run here, or read from the `force_displacement.csv` of earlier
    // `ringnet run`s of the same rigs in `DIR/fine_<rig>/` (`link_ring DIR`).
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
    // `link_ring DIR FILE` also writes the fine points (the calibration test's data).
    if let Some(file) = std::env::args().nth(2) {
        let named: Vec<(&str, &curve::Curve)> = RIGS.iter().map(|r| r.0).zip(&fine).collect();
        curve::write_points(&file, &named)?;
        println!("fine points written to {file}");
    }
    let law = calibrate(&ring, &fine[0], &fine[1])?;
    println!(
        "calibrated: straight length in the rig {:.4} m; wrap loss at a bar {:.4} m, at a link \
         {:.4} m and link stretch {:.3} (chain of three); {} bending pieces (diameters), {} \
         tensile pieces (chords or loop)",
        law.straight_rig,
        law.bar_loss,
        law.link_loss,
        law.link_stretch,
        law.bend.iter().filter(|pc| pc.slope > 0.0).count(),
        law.tension.iter().filter(|pc| pc.slope > 0.0).count()
    );
    // Full precision, as Rust: the core's `model::link_ring::CALIBRATED` is this.
    println!("  as the core's constant: {law:?}");
    for (name, set) in [("bending", &law.bend[..]), ("tensile", &law.tension[..])] {
        for pc in set.iter().filter(|pc| pc.slope > 0.0) {
            println!(
                "  {name} piece: engages {:.4} m from straight, slope {:.3e} N/m, cap {:.1} kN",
                pc.engage,
                pc.slope,
                pc.cap / 1e3
            );
        }
    }
    // The shape coupling: its path from the fine single ring, the rest on the three rigs.
    let path = shape::path(&ring, &fine[0])?;
    let (coupling, worst) = shape::calibrate(&ring, &law, path, &fine)?;
    println!(
        "shape coupling: stiffness {:.0e} N/m, centring {:.0e} N/m, cap {:.1} kN (worst error of \
         the three rigs {:.1} %)\n  as the core's constant: {coupling:?}",
        coupling.stiffness,
        coupling.centring,
        coupling.cap / 1e3,
        100.0 * worst
    );
    let runs = RIGS.iter().zip(&fine);
    let runs = runs.flat_map(|r| {
        [
            (r, Tension::Chords, None),
            (r, Tension::Loop, None),
            (r, Tension::Loop, Some(&coupling)),
        ]
    });
    for ((&(name, rows, cols, speed), f), tension, with) in runs {
        let t = Instant::now();
        let run = link_curve(&ring, &law, tension, (rows, cols, speed), f, with)?;
        let wall = t.elapsed().as_secs_f64();
        let link = &run.curve;
        println!(
            "\n{name}: link ring, tension as {tension:?}{}, {} nodes, dt {:.1} µs, \
             {wall:.2} s wall; fine slack {:.4} m",
            if with.is_some() {
                ", shape coupled"
            } else {
                ""
            },
            run.nodes,
            run.dt * 1e6,
            run.slack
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
            "  peak: fine {:.1} kN, link {:.1} kN, {:+.1} %; worst point {:.1} %; \
             loops broken {} of {} (diameters included)",
            pf / 1e3,
            pl / 1e3,
            100.0 * (pl / pf - 1.0),
            100.0 * worst,
            run.broken_loops.0,
            run.broken_loops.1
        );
    }
    net::compare(&ring, &law, &coupling)
}
