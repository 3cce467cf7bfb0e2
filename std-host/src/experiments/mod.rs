//! The experiments a scenario can describe, one module each: each turns its model section
//! into a core world, runs it under the run settings and returns a [`RunOutput`].

use crate::record::{Control, RunOutput};
use serde::{Deserialize, Serialize};

/// Run settings common to every experiment (`[run]` in a scenario file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSettings {
    /// Time step in s, or absent for automatic (`dt_safety` × the critical step).
    #[serde(default)]
    pub dt_s: Option<f64>,
    /// Fraction of the critical step used when `dt_s` is absent.
    #[serde(default = "default_dt_safety")]
    pub dt_safety: f64,
    /// Longest simulated time, s (experiments may stop earlier on their own stop condition).
    pub duration_s: f64,
    /// Interval between rows of the time series, s.
    #[serde(default = "default_output_interval")]
    pub output_interval_s: f64,
    /// Interval between ParaView frames, s (absent: no frames).
    #[serde(default)]
    pub frame_interval_s: Option<f64>,
}

fn default_dt_safety() -> f64 {
    0.8
}
fn default_output_interval() -> f64 {
    1e-3
}

/// The model section of a scenario, selected by `kind`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ModelSection {
    /// Placeholder until the barrier experiments land: a single ring pulled between plates.
    RingTensile(RingTensileSection),
}

/// Placeholder section (filled by the ring tensile experiment).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct RingTensileSection {
    /// Plate speed, m/s.
    pub plate_speed_mps: f64,
}

/// Checks a model section before a run (values the types cannot express): returns
/// `(key path, message)` for each problem.
pub fn validate(model: &ModelSection, run: &RunSettings) -> Vec<(String, String)> {
    let _ = (model, run);
    Vec::new()
}

/// Runs the experiment.
pub fn run(
    model: &ModelSection,
    run: &RunSettings,
    ctl: &mut Control<'_>,
) -> anyhow::Result<RunOutput> {
    let _ = (model, run, ctl);
    anyhow::bail!("experiments are not wired yet")
}
