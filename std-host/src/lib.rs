//! Host side of ringnet: scenario files, model builders at any size, runs, sweeps, outputs.
//!
//! Data flows one way: `scenario` (file → validated settings) → `experiments` (settings →
//! core world → stepping → `record::RunOutput`) → `output` (CSV, JSON, PNG, ParaView, streams).

pub mod experiments;
pub mod record;
pub mod storage;
