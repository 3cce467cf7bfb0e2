//! Errors of the core: small `Copy` values, returned, never panics.

use crate::real::Real;

/// What ran out when a fixed-capacity store was full.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Store {
    /// Node (particle) storage.
    Nodes,
    /// Bond storage.
    Bonds,
    /// Wall storage.
    Walls,
    /// Contact shapes (spheres and wire segments).
    Shapes,
    /// Candidate contact pairs of the broad phase.
    ContactPairs,
    /// Broad-phase sort entries.
    BroadPhase,
    /// Contact material table.
    Materials,
    /// Any other fixed-size buffer (sensor, stream).
    Buffer,
}

impl core::fmt::Display for Store {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Store::Nodes => "nodes",
            Store::Bonds => "bonds",
            Store::Walls => "walls",
            Store::Shapes => "contact shapes",
            Store::ContactPairs => "contact pairs",
            Store::BroadPhase => "broad-phase entries",
            Store::Materials => "materials",
            Store::Buffer => "buffer",
        })
    }
}

/// Every error the core can return.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Error {
    /// A fixed-capacity store is full; `capacity` is its size.
    CapacityFull {
        /// Which store ran out.
        store: Store,
        /// Its capacity.
        capacity: u32,
    },
    /// The configured time step exceeds the critical one.
    TimeStepTooLarge {
        /// Configured dt in seconds.
        dt: Real,
        /// Estimated critical dt in seconds (already including the safety factor).
        critical: Real,
    },
    /// A parameter is out of its allowed range.
    InvalidParameter {
        /// The parameter: for a model's parameters (`RockfallParams`, `RingTensileParams`,
        /// …) exactly its field path in them, which is its key path in a scenario's `[model]`
        /// section (`boulder.diameter_m`, `net.rows`); for the world's own checks the field
        /// of the value given to it (`dt`, `global_damping`, `material.young`). One name,
        /// no remarks: what it must be is `constraint`.
        name: &'static str,
        /// Its value.
        value: Real,
        /// What it must be, as a phrase that follows the name (`must be > 0`, `must be 6 to
        /// 1000`, `must be at most flume.width_m, so that the boulder fits between the side
        /// walls`).
        constraint: &'static str,
    },
    /// An index refers to an item that does not exist.
    InvalidIndex {
        /// What kind of item.
        what: &'static str,
        /// The index.
        index: u32,
    },
    /// The state has become non-finite (the run blew up).
    NonFinite {
        /// The node whose state first became NaN or infinite.
        node: u32,
    },
}

impl core::fmt::Display for Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Error::CapacityFull { store, capacity } => {
                write!(f, "{store} storage is full (capacity {capacity}); give the model more {store}")
            }
            Error::TimeStepTooLarge { dt, critical } => write!(
                f,
                "time step dt = {dt:e} s exceeds the critical time step {critical:e} s; set dt <= {critical:e} or use automatic dt"
            ),
            Error::InvalidParameter {
                name,
                value,
                constraint,
            } => {
                // Plain digits for ordinary values, an exponent for huge or tiny ones (a
                // plain 1e308 would print 309 digits).
                let a = value.abs();
                if a >= 1e16 || (a < 1e-6 && a > 0.0) {
                    write!(f, "parameter `{name}` has an invalid value {value:e}: {constraint}")
                } else {
                    write!(f, "parameter `{name}` has an invalid value {value}: {constraint}")
                }
            }
            Error::InvalidIndex { what, index } => write!(f, "no {what} with index {index}"),
            Error::NonFinite { node } => write!(
                f,
                "the state of node {node} became non-finite (the run is unstable: reduce dt or add damping)"
            ),
        }
    }
}

impl core::error::Error for Error {}

/// Shorthand for results of the core.
pub type Result<T> = core::result::Result<T, Error>;
