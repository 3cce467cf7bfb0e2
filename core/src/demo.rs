//! A small reference model used to compare digests across targets (host f32 vs firmware).
//!
//! PLACEHOLDER until the solver lands: returns a digest of a fixed computation.

use crate::digest::Digest;
use crate::error::Result;
use crate::real::{m, Real};

/// Runs the reference model for `steps` steps and returns its digest.
pub fn reference_digest(steps: u32) -> Result<u64> {
    let mut d = Digest::new();
    let mut x: Real = 1.0;
    for _ in 0..steps {
        x = m::sin(x) + 0.5;
        d.real(x);
    }
    Ok(d.finish())
}
