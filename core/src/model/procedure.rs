//! The rockfall test's procedure: how a run brings the hanging net to rest, and how long and
//! how damped it follows the impact.

use crate::error::{Error, Result};
use crate::real::Real;
use serde::{Deserialize, Serialize};

/// The test procedure: settle the hanging net, release the boulder, follow the impact.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Procedure {
    /// Longest settle phase, s.
    pub settle_max_s: Real,
    /// Global damping while settling, 1/s: below critical for the hanging net's slowest swing
    /// (~1.5 Hz) so that it falls into its sag fast (terminal speed g/c), and strong enough
    /// to bring it to rest within about a second.
    pub settle_damping_per_s: Real,
    /// The net counts as settled when its kinetic energy stays below this for 0.05 s, J
    /// (1 mJ over ~16 kg of net, rope and shackles: about 1 cm/s).
    pub settle_kinetic_j: Real,
    /// Global damping during the impact, 1/s (0: only bond and contact damping).
    pub impact_damping_per_s: Real,
    /// How long the run follows the boulder after its first contact with the barrier, s.
    pub after_contact_s: Real,
}

impl Default for Procedure {
    fn default() -> Self {
        Procedure {
            settle_max_s: 1.5,
            settle_damping_per_s: 8.0,
            settle_kinetic_j: 1e-3,
            impact_damping_per_s: 0.0,
            after_contact_s: 0.35,
        }
    }
}

impl Procedure {
    /// Checks the procedure's values (the run reads them only after the settle phase).
    pub fn check(&self) -> Result<()> {
        let bad = |name: &'static str, value: Real, constraint: &'static str| {
            Err(Error::InvalidParameter {
                name,
                value,
                constraint,
            })
        };
        let non_negative: [(&'static str, Real); 3] = [
            ("procedure.settle_max_s", self.settle_max_s),
            ("procedure.settle_damping_per_s", self.settle_damping_per_s),
            ("procedure.impact_damping_per_s", self.impact_damping_per_s),
        ];
        for (name, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return bad(name, value, "must be finite and ≥ 0");
            }
        }
        if !(self.settle_kinetic_j > 0.0) {
            return bad(
                "procedure.settle_kinetic_j",
                self.settle_kinetic_j,
                "must be > 0",
            );
        }
        if !(self.after_contact_s > 0.0) {
            return bad(
                "procedure.after_contact_s",
                self.after_contact_s,
                "must be > 0",
            );
        }
        Ok(())
    }
}
