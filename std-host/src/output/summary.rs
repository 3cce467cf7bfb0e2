//! `summary.json`: the experiment's summary figures plus what the runner knows: the scenario
//! name, whether the run completed (`false` after Ctrl-C) and the wall-clock time.

use super::atomic;
use crate::record::RunOutput;
use serde_json::{Map, Value};
use std::path::Path;

/// What the runner adds to an experiment's summary.
#[derive(Clone, Debug)]
pub struct RunMeta {
    /// `[scenario] name`.
    pub scenario: String,
    /// Wall-clock time of the run, s.
    pub wall_s: f64,
}

/// The summary object: the experiment's fields, the instruments' summary (if the run has
/// instruments) as `instruments`, then `scenario`, `complete` and `wall_s` (these replace any
/// fields of the same name).
pub fn summary_value(out: &RunOutput, meta: &RunMeta) -> Map<String, Value> {
    let mut map = out.summary.clone();
    if let Some(rec) = &out.recording {
        map.insert("instruments".into(), Value::Object(rec.summary.clone()));
    }
    map.insert("scenario".into(), Value::from(meta.scenario.clone()));
    map.insert("complete".into(), Value::from(!out.interrupted));
    map.insert("wall_s".into(), Value::from(meta.wall_s));
    map
}

/// Writes `summary.json` (pretty, atomic) to `path`.
pub fn write_summary(path: &Path, out: &RunOutput, meta: &RunMeta) -> anyhow::Result<()> {
    let map = summary_value(out, meta);
    let mut text = serde_json::to_string_pretty(&Value::Object(map))?;
    text.push('\n');
    atomic::write_bytes(path, text.as_bytes())
}
