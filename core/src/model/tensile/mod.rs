//! The quasi-static calibration tests of SPEC §4: a single ring, a chain of three rings and a
//! 2 × 2 group pulled between two loading bars, and the rope tensile test.
//!
//! The loading bars stand for the test's double plates: steel bars (capsules of 10 mm
//! radius, one per column of rings) through the top and bottom of the ring group, across
//! its plane. The bottom bar is
//! fixed; the top bar moves away at a constant speed; the force is what the rings push on the
//! top bar with, the displacement the change of bar separation. A real test runs at
//! 0.2 mm/s; the explicit model runs faster (the scenario's `pull_speed_mps`) with light
//! global damping, and the run reports the kinetic-to-strain energy ratio so that one can see
//! it stayed quasi-static.
//!
//! Each test is a model of its own, with the builder names of every model module:
//! [`ring::capacity`] and [`ring::build`], [`rope::capacity`] and [`rope::build`].

pub mod link;
pub mod ring;
pub mod rope;

pub use ring::{RingGroup, RingTensileParams, TensileLayout};
pub use rope::RopeTensileParams;
