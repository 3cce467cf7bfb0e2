//! # ringnet-core
//!
//! A deterministic, fixed-step, fixed-memory discrete element solver for flexible barriers
//! (ring nets, cables, shackles, brakes, posts), `#![no_std]` and allocation-free so that the
//! same code runs on a workstation and on a Cortex-M4F.
//!
//! ## Determinism contract
//! * Same model + same parameters + same precision ⇒ the same bits after every step, on every
//!   run and on every target (x86_64 host, `thumbv7em-none-eabihf`).
//! * Only IEEE basic operations and `libm` (through [`real::m`]); no `mul_add`, no SIMD
//!   reductions (glam's `scalar-math`), no hash-map order: every loop runs in index order.
//! * Work that may run in parallel on the host writes per-item results; what combines items
//!   is exact (maxima, flags, counts) or runs in index order on the calling thread, so the
//!   thread count cannot change a bit.
//! * [`World::digest`] hashes the bits of the whole state; golden digests are pinned in tests.
//!
//! ## Memory
//! The caller hands in every buffer ([`Buffers`]); a full buffer is an [`Error::CapacityFull`]
//! value naming the store, never a panic.
#![no_std]
#![deny(unsafe_code)]
// `!(x > 0.0)` is deliberate throughout: it rejects NaN together with non-positive values,
// which `x <= 0.0` would let through.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![warn(missing_docs)]

// The host's `std` feature: only for run-time CPU feature detection (`bond::lanes`).
#[cfg(feature = "std")]
extern crate std;
// The `alloc` feature: heap storage for hosts ([`storage::VecStorage`]), allocated once.
#[cfg(feature = "alloc")]
extern crate alloc;

pub mod bond;
pub mod broadphase;
pub mod columns;
pub mod contact;
pub mod digest;
pub mod error;
pub mod executor;
pub mod membrane;
pub mod model;
pub mod node;
pub mod num;
pub mod real;
pub mod ring_loop;
pub mod ring_shape;
pub mod rotation;
mod simd;
pub mod storage;
pub mod wall;
pub mod world;

pub use bond::{BeamParams, Bond, BondLaw, BrakeParams, MeshWireParams, ParallelParams};
pub use contact::{Material, NormalLaw, PairOverride};
pub use error::{Error, Result, Store};
pub use executor::{Executor, Reduce, Serial};
pub use node::{flags, Motion, Node};
pub use real::{Quat, Real, Vec3};
#[cfg(feature = "alloc")]
pub use storage::VecStorage;
pub use storage::{Buffers, Capacity, StaticStorage};
pub use wall::Wall;
pub use world::{BondSpec, Energy, Params, StepStats, World};

pub mod demo;
pub mod monitor;
pub mod sensors;
pub mod wire;
