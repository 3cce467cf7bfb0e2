//! Host side of ringnet: scenario files, model builders at any size, runs, sweeps, outputs.
//!
//! Data flows one way: `scenario` (file → validated settings) → `experiments` (settings →
//! core world → stepping → `record::RunOutput`) → `output` (CSV, JSON, PNG, ParaView, streams).
//! `hil` plays a recorded or simulated instrument stream into a byte link (`ringnet hil`).
//! [`Error`] is the library's typed error where it meets the core, the scenario files, the
//! file system and the stream (`error`).

pub mod bench;
pub mod error;
pub mod experiments;
pub mod hil;
pub mod instruments;
pub mod output;
pub mod parallel;
pub mod record;
pub mod run;
pub mod scenario;
pub mod streams;
pub mod sweep;

pub use error::{Error, Result};
