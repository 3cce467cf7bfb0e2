//! The link ring tier's law (`ring.model = "link"`): a ring as four link nodes (E, N, W, S;
//! a node where two rings hook is shared by both) held by three ring loops
//! ([`crate::ring_loop`]; a fourth, its shape coupling, is [`super::link_shape`]'s):
//!
//! * its **wire**, one loop through its link nodes that slides freely through them, whose
//!   tension follows the ring's tensile domain and breaks where a ring pulled straight
//!   carries the fine ring's break load 2·F_b;
//! * its two **diameters** (E–W, N–S), each a plastic two-node loop that follows the ring's
//!   bending domain and unloads [`BEND_UNLOAD`] times steeper (a bent ring stays bent).
//!
//! Both laws are sums of [`LawPiece`]s, functions of the distance to straight: the straight
//! length between two link points is the wire's half perimeter less what it wraps at each
//! end (a bar, a shackle's rod or another ring). [`CALIBRATED`] was calibrated in the
//! tensile rig on the fine model's default ring (N = 36, hinged) by the study
//! `examples/examples/link_ring` (single ring: the laws and the straight length; chain of
//! three: the wrap at a link and the link stretch), never on an impact test; the figures and
//! the 2 × 2 prediction are in `docs/barrier-model.md`.

use super::RingParams;
use crate::error::{Error, Result};
use crate::real::{Real, PI};
use crate::ring_loop::{LoopLaw, MAX_LOOP_KNOTS};

/// Pieces of the bending law (on each diameter).
pub const BEND_PIECES: usize = 8;
/// Pieces of the tensile law (on the wire loop).
pub const TENSILE_PIECES: usize = 6;
/// How much steeper a diameter unloads than the steepest slope it loaded along.
pub const BEND_UNLOAD: Real = 20.0;

/// One piece of a law: slack until the distance to straight falls to `engage` (m), then
/// adding `slope` (N/m, of a ring pulled across in the rig) up to `cap` (N). A piece of
/// slope 0 is unused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawPiece {
    /// Distance to straight where it engages, m.
    pub engage: Real,
    /// Stiffness it adds, N/m.
    pub slope: Real,
    /// Force it adds at most, N.
    pub cap: Real,
}

impl LawPiece {
    /// An unused piece.
    pub const NONE: LawPiece = LawPiece {
        engage: 0.0,
        slope: 0.0,
        cap: 0.0,
    };
}

/// The link ring's law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkRingLaw {
    /// Straight length between the rig's two 10 mm bars (centre to centre), m: where the
    /// fine single ring's tensile line meets zero force, the reference of every `engage`.
    pub straight_rig: Real,
    /// What the straight length loses where the wire wraps a 10 mm bar (geometry: half a
    /// turn at the bar's radius plus the wire's capsule radius), m.
    pub bar_loss: Real,
    /// What it loses where the wire wraps another ring at a link (calibrated), m.
    pub link_loss: Real,
    /// A diameter's bending stroke is `1 + link_stretch·(link ends)/2` times the rig's
    /// (a ring hooked on a wire bends over a longer stroke than on a bar; calibrated).
    pub link_stretch: Real,
    /// The bending law of a diameter.
    pub bend: [LawPiece; BEND_PIECES],
    /// The tensile law of the wire loop.
    pub tension: [LawPiece; TENSILE_PIECES],
}

/// The law calibrated on the fine default ring (0.3 m, 7 × 3 mm wire at 1770 MPa, N = 36
/// hinged) by `examples/examples/link_ring` (2026-12-25; it prints this constant).
// The f64 calibration's digits; the f32 build rounds them.
#[allow(clippy::excessive_precision)]
pub const CALIBRATED: LinkRingLaw = LinkRingLaw {
    straight_rig: 0.4153468484987643,
    bar_loss: 0.021941867929498527,
    link_loss: -0.008926050364316707,
    link_stretch: 0.2761279506338853,
    bend: [
        LawPiece {
            engage: 0.1432841024319581,
            slope: 4502.532759043289,
            cap: 650.7364507262395,
        },
        LawPiece {
            engage: 0.12521825800752714,
            slope: 1175.873943281651,
            cap: 148.7020900544792,
        },
        LawPiece {
            engage: 0.10715241358309618,
            slope: 1931.3016712329363,
            cap: 209.34357317482636,
        },
        LawPiece {
            engage: 0.08908656915866524,
            slope: 3435.543932628152,
            cap: 310.3300110007895,
        },
        LawPiece {
            engage: 0.07102072473423428,
            slope: 6964.796238580258,
            cap: 503.29970117621144,
        },
        LawPiece {
            engage: 0.05295488030980332,
            slope: 17345.020250071924,
            cap: 940.0573121292117,
        },
        LawPiece {
            engage: 0.03488903588537237,
            slope: 27600.98313589595,
            cap: 997.2701345888776,
        },
        LawPiece {
            engage: 0.01682319146094141,
            slope: 762136.1294285964,
            cap: 13768.632744495,
        },
    ],
    tension: [
        LawPiece {
            engage: -0.001242652963489549,
            slope: 5928213.965163683,
            cap: 54687.242101901335,
        },
        LawPiece {
            engage: -0.004704230006151361,
            slope: 1730603.4667252451,
            cap: 15964.66175535216,
        },
        LawPiece {
            engage: -0.0073654424146717135,
            slope: 495249.7871393496,
            cap: 4568.634865299924,
        },
        LawPiece {
            engage: -0.009866581896363774,
            slope: 206542.85098725557,
            cap: 1905.3392746503382,
        },
        LawPiece {
            engage: -0.012307694030495225,
            slope: 112211.82350183092,
            cap: 1035.1440070485064,
        },
        LawPiece {
            engage: -0.01472879704877314,
            slope: 70953.66413662955,
            cap: 654.5411875243807,
        },
    ],
};

/// One loop's pieces as (rest perimeter, m; stiffness on the perimeter, N/m; cap, N).
type LoopPiece = (Real, Real, Real);

impl LinkRingLaw {
    /// The half perimeter less no wrap, m.
    pub fn free_half(&self) -> Real {
        self.straight_rig + 2.0 * self.bar_loss
    }

    /// The wire loop of a ring whose link points lose `wraps` (m, in order round it):
    /// `(rest perimeter, law)`. Straight, its perimeter is twice the straight length across
    /// it; a ring pulled straight is two strands, so its slope is four times the perimeter's
    /// and its force twice the tension. Breaks past its last knot, where every piece is at
    /// its cap.
    pub fn wire_loop(&self, wraps: &[Real]) -> Result<(Real, LoopLaw)> {
        let perimeter = 2.0 * self.free_half() - 2.0 * wraps.iter().sum::<Real>();
        let rig_perimeter = 2.0 * self.straight_rig;
        let mut pieces = [(0.0, 0.0, 0.0); TENSILE_PIECES];
        for (out, pc) in pieces.iter_mut().zip(&self.tension) {
            let k = 0.25 * pc.slope * rig_perimeter / perimeter;
            *out = (perimeter - 2.0 * pc.engage, k, pc.cap);
        }
        loop_law(&pieces, true)
    }

    /// The bending loop of a diameter between link points that lose `wraps` (m) and are
    /// `links` (whether each end hooks another ring): `(rest perimeter, law)`, plastic, two
    /// strands (perimeter twice the diameter, node force twice the tension).
    pub fn diameter(&self, wraps: (Real, Real), links: (bool, bool)) -> Result<(Real, LoopLaw)> {
        let straight = self.free_half() - wraps.0 - wraps.1;
        let f = 1.0 + 0.5 * self.link_stretch * (links.0 as u8 + links.1 as u8) as Real;
        let mut pieces = [(0.0, 0.0, 0.0); BEND_PIECES];
        for (out, pc) in pieces.iter_mut().zip(&self.bend) {
            *out = (
                2.0 * (straight - f * pc.engage),
                0.25 * pc.slope / f,
                0.5 * pc.cap,
            );
        }
        let (rest, law) = loop_law(&pieces, false)?;
        Ok((rest, law.plastic(BEND_UNLOAD)?))
    }

    /// The wrap loss where the wire passes round a rod of radius `rod` (a bar or a shackle's
    /// rod): half a turn at the rod's radius plus the wire's capsule radius, m.
    pub fn rod_loss(ring: &RingParams, rod: Real) -> Real {
        0.5 * PI * (rod + ring.capsule_radius())
    }
}

/// The loop law of `pieces` (unused ones, of stiffness 0, left out): the rest perimeter
/// where the first piece engages, and the tension `Σ clamp(kᵢ·(L − restᵢ), 0, capᵢ)` as
/// knots at every piece's engagement and cap (piecewise linear between them, so exact).
fn loop_law(pieces: &[LoopPiece], breaks: bool) -> Result<(Real, LoopLaw)> {
    let used = |p: &&LoopPiece| p.1 > 0.0 && p.2 > 0.0;
    let rest = pieces
        .iter()
        .filter(used)
        .map(|p| p.0)
        .fold(Real::INFINITY, Real::min);
    let mut at = heapless::Vec::<Real, { 2 * BEND_PIECES }>::new();
    for &(r, k, cap) in pieces.iter().filter(used) {
        for l in [r, r + cap / k] {
            if l > rest {
                // Two entries a piece at most: the buffer holds them all.
                let _ = at.push(l);
            }
        }
    }
    // Insertion sort, then drop knots closer than 1e-12 m.
    for i in 1..at.len() {
        let mut j = i;
        while j > 0 && at[j - 1] > at[j] {
            at.swap(j - 1, j);
            j -= 1;
        }
    }
    let tension = |l: Real| -> Real {
        pieces
            .iter()
            .filter(used)
            .map(|&(r, k, cap)| (k * (l - r)).clamp(0.0, cap))
            .sum()
    };
    let mut knots = [(0.0, 0.0); MAX_LOOP_KNOTS];
    let mut n = 0;
    let mut last = rest;
    for &l in at.iter() {
        if l - last < 1e-12 || n == MAX_LOOP_KNOTS {
            continue;
        }
        knots[n] = (l - rest, tension(l));
        n += 1;
        last = l;
    }
    Ok((rest, LoopLaw::new(&knots[..n], breaks)?))
}

/// Checks that `ring` is the ring [`CALIBRATED`] was calibrated on: the link tier's law is
/// that ring's, so another diameter, wire or strength needs a new calibration.
pub fn check(ring: &RingParams) -> Result<()> {
    let reference = RingParams::default();
    let fields: [(&'static str, Real, Real); 5] = [
        ("ring.diameter_m", ring.diameter_m, reference.diameter_m),
        (
            "ring.wire_diameter_m",
            ring.wire_diameter_m,
            reference.wire_diameter_m,
        ),
        (
            "ring.windings",
            ring.windings as Real,
            reference.windings as Real,
        ),
        (
            "ring.wire_tensile_strength_pa",
            ring.wire_tensile_strength_pa,
            reference.wire_tensile_strength_pa,
        ),
        (
            "ring.wire_yield_strength_pa",
            ring.wire_yield_strength_pa,
            reference.wire_yield_strength_pa,
        ),
    ];
    for (name, value, want) in fields {
        if (value - want).abs() > 1e-9 * want.abs() {
            return Err(Error::InvalidParameter {
                name,
                value,
                constraint: "must be the default ring's with ring.model = \"link\": its law is \
                             calibrated on that ring (recalibrate with examples/link_ring, or \
                             use model = \"fine\")",
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A few roundings of the precision in use (f64, or the firmware's f32).
    fn close(a: Real, b: Real) -> bool {
        (a - b).abs() <= 64.0 * Real::EPSILON * b.abs().max(1.0)
    }

    /// A ring pulled straight between two bars carries the fine ring's break load 2·F_b when
    /// its wire breaks: twice the wire loop's last tension (two strands) and twice each
    /// diameter's (the pull's diameter is two strands, at its cap).
    #[test]
    fn a_ring_pulled_straight_breaks_at_twice_the_bundle_strength() {
        let ring = RingParams::default();
        let law = CALIBRATED;
        let bar = LinkRingLaw::rod_loss(&ring, 0.01);
        let (_, wire) = law.wire_loop(&[bar, 0.0, bar, 0.0]).unwrap();
        let (_, pull) = law.diameter((bar, bar), (false, false)).unwrap();
        assert!(wire.breaks() && !pull.breaks() && pull.is_plastic());
        let straight = 2.0 * wire.max_tension() + 2.0 * pull.max_tension();
        assert!(
            (straight / (2.0 * ring.break_force()) - 1.0).abs() < 1e-4,
            "{straight} N against 2·F_b = {} N",
            2.0 * ring.break_force()
        );
    }

    /// The loop's knots hold the pieces' sum exactly: at each knot and half way between, the
    /// law's tension is `Σ clamp(kᵢ·(L − restᵢ), 0, capᵢ)`.
    #[test]
    fn the_loop_law_is_the_sum_of_its_pieces() {
        let pieces = [(1.0, 100.0, 5.0), (1.02, 300.0, 9.0), (0.99, 50.0, 1.0)];
        let (rest, law) = loop_law(&pieces, true).unwrap();
        assert!(close(rest, 0.99));
        let sum = |l: Real| -> Real {
            pieces
                .iter()
                .map(|&(r, k, cap)| (k * (l - r)).clamp(0.0, cap))
                .sum()
        };
        let knots = law.knots();
        // At 1.0, 1.01 (the third piece capped), 1.02 and 1.05 (the other two capped).
        assert_eq!(knots.len(), 4, "{knots:?}");
        let mut last = 0.0;
        for &(e, t) in knots {
            assert!(
                close(t, sum(rest + e)),
                "at {e}: {t} against {}",
                sum(rest + e)
            );
            let mid = 0.5 * (last + e);
            assert!(close(law.at(mid).0, sum(rest + mid)));
            last = e;
        }
        assert!(close(law.max_tension(), 15.0));
    }

    /// A diameter whose ends hook other rings bends over a longer stroke: its law engages
    /// further from straight and is softer by the same factor.
    #[test]
    fn a_linked_diameter_bends_over_a_stretched_stroke() {
        let law = CALIBRATED;
        let (bar_rest, bar) = law.diameter((0.0, 0.0), (false, false)).unwrap();
        let (link_rest, link) = law.diameter((0.0, 0.0), (true, true)).unwrap();
        let f = 1.0 + law.link_stretch;
        let straight = 2.0 * law.free_half();
        assert!(close(straight - link_rest, f * (straight - bar_rest)));
        assert!(close(link.max_slope(), bar.max_slope() / f));
        assert!(close(link.max_tension(), bar.max_tension()));
    }

    /// The tier's law is the default ring's: another ring is refused, naming the field.
    #[test]
    fn another_ring_is_refused_by_name() {
        assert!(check(&RingParams::default()).is_ok());
        let ring = RingParams {
            diameter_m: 0.35,
            ..RingParams::default()
        };
        match check(&ring) {
            Err(Error::InvalidParameter { name, value, .. }) => {
                assert_eq!(name, "ring.diameter_m");
                assert!(close(value, 0.35));
            }
            other => panic!("{other:?}"),
        }
    }
}
