//! `ringnet sweep`: one base scenario, a set of factors (parameters each with a list of
//! values, zipped keys, a sampled design) and one run per combination (the cartesian product
//! of the factors), run in parallel.
//!
//! ```toml
//! base = "rockfall_400.toml"          # relative to the sweep file
//! [[parameter]]
//! key = "model.boulder.diameter_m"
//! values = [0.4, 0.5, 0.6, 0.7]
//! [[parameter]]
//! key = "model.impact.offset_m"
//! start = -0.36
//! stop = 0.36
//! count = 5
//! replicates = 5                      # optional: 5 copies of every point (top level)
//! ```
//!
//! `[[zip]]` and `[design]` ([`design`]) add factors whose keys change together. The factors
//! are multiplied in the order `[[parameter]]` entries, `[[zip]]` entries, `[design]`, the
//! first varying slowest.
//!
//! Every combination is checked (as a whole scenario, by [`crate::scenario`]) before any run
//! starts. Each run is independent and single-threaded, and the tables list the runs in
//! index order, so the results are the same bits for any thread count.
//!
//! This module owns the sweep file and its values; [`plan`] the checked runs, [`design`] the
//! zipped and sampled factors,
//! [`replicates`] the perturbed copies of each point, [`execute`] the runs (and resuming an
//! interrupted sweep), [`report`] the tables and plots, [`slurm`] sweeps as Slurm job arrays.

pub mod design;
mod execute;
mod plan;
pub mod replicates;
mod report;
pub mod slurm;

pub use execute::{
    execute, experiment_runner, finished_run, results_on_disk, write_tables, RunResult, RunStatus,
    Runner, SweepOptions, SweepReport, BAR_TEMPLATE, ERROR_FILE, SWEEP_FILE,
};
pub use replicates::{PerturbationSpec, Replicates};
pub use report::{point_table, summary_figures, sweep_table, MAX_CURVES, PLOTTED, WALL_CLOCK_KEYS};

pub use design::{DesignKind, DesignSpec, Factor, RangeSpec, ZipSpec};
pub use plan::{plan, plan_checked_before, plan_str, PlannedRun, SweepPlan};

use crate::output::csv::fmt_f64;
use serde::Deserialize;
use toml::Value;

/// The sweep file as written.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// Base scenario file, relative to the sweep file.
    pub base: String,
    /// `[[parameter]]` entries.
    #[serde(rename = "parameter", default)]
    pub parameters: Vec<ParameterSpec>,
    /// Copies of every point (absent: one).
    #[serde(default)]
    pub replicates: Option<u32>,
    /// What the copies perturb (absent: the release distance by ±2 mm).
    #[serde(default)]
    pub perturbation: Option<PerturbationSpec>,
    /// `[[zip]]` entries: keys that change together.
    #[serde(rename = "zip", default)]
    pub zips: Vec<ZipSpec>,
    /// `[design]`: a sampled design over ranges.
    #[serde(default)]
    pub design: Option<DesignSpec>,
}

/// One `[[parameter]]`: a key path and either `values` or `start`/`stop`/`count`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterSpec {
    /// Dotted key path in the scenario, e.g. `model.boulder.diameter_m`.
    pub key: String,
    /// Explicit values (any TOML values).
    #[serde(default)]
    pub values: Option<Vec<Value>>,
    /// First value of an evenly spaced range.
    #[serde(default)]
    pub start: Option<f64>,
    /// Last value of the range (included).
    #[serde(default)]
    pub stop: Option<f64>,
    /// Number of values in the range (1 gives `start` alone).
    #[serde(default)]
    pub count: Option<u32>,
}

/// A swept key with its values expanded, one per level of its factor.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// Key path.
    pub key: String,
    /// Values in order.
    pub values: Vec<Value>,
    /// Which factor of the product it belongs to (keys of one `[[zip]]` or of the `[design]`
    /// share a factor; each `[[parameter]]` is a factor of its own).
    pub factor: usize,
}

/// Most runs one sweep may have.
pub const MAX_RUNS: usize = 100_000;

/// `count` values evenly spaced from `start` to `stop`, both ends exactly as given, the
/// values between rounded to 15 significant digits (so 0.4 … 0.7 in 4 gives 0.5 and 0.6,
/// not 0.49999999999999994).
pub fn linspace(start: f64, stop: f64, count: u32) -> Vec<f64> {
    match count {
        0 => Vec::new(),
        1 => vec![start],
        n => {
            let m = f64::from(n - 1);
            (0..n)
                .map(|i| {
                    if i == 0 {
                        start
                    } else if i == n - 1 {
                        stop
                    } else {
                        let x = start + (stop - start) * (f64::from(i) / m);
                        format!("{x:.14e}").parse().unwrap_or(x)
                    }
                })
                .collect()
        }
    }
}

/// Expands one `[[parameter]]` entry; `Err` says what is wrong with it.
pub fn expand_parameter(spec: &ParameterSpec) -> Result<Parameter, String> {
    if !design::is_key_path(&spec.key) {
        return Err(format!(
            "key {:?} is not a dotted key path (allowed: section.key.subkey, no array indices)",
            spec.key
        ));
    }
    let values = match (&spec.values, spec.start, spec.stop, spec.count) {
        (Some(v), None, None, None) => {
            if v.is_empty() {
                return Err("values is empty (allowed: at least one value)".into());
            }
            if let Some(bad) = v
                .iter()
                .find(|x| x.as_float().is_some_and(|f| !f.is_finite()))
            {
                return Err(format!("values holds {bad} (allowed: finite numbers)"));
            }
            v.clone()
        }
        (None, Some(a), Some(b), Some(n)) => {
            if !a.is_finite() || !b.is_finite() {
                return Err(format!(
                    "start and stop must be finite numbers (got start = {a:?}, stop = {b:?})"
                ));
            }
            if n == 0 || n as usize > MAX_RUNS {
                return Err(format!("count must be 1 … {MAX_RUNS} (got {n})"));
            }
            linspace(a, b, n).into_iter().map(Value::Float).collect()
        }
        _ => {
            return Err("give either `values = [...]` or all of `start`, `stop` and `count`".into())
        }
    };
    Ok(Parameter {
        key: spec.key.clone(),
        values,
        factor: 0,
    })
}

/// The cartesian product of the parameters' values: one list of value indices per run, the
/// first parameter varying slowest (like nested loops in the order written).
pub fn combinations(params: &[Parameter]) -> Vec<Vec<usize>> {
    let sizes: Vec<usize> = params.iter().map(|p| p.values.len()).collect();
    product(&sizes)
}

/// The cartesian product of factors of `sizes` levels: one list of level indices per run,
/// the first factor varying slowest.
pub fn product(sizes: &[usize]) -> Vec<Vec<usize>> {
    let mut out = vec![Vec::new()];
    for &size in sizes {
        let mut next = Vec::with_capacity(out.len() * size);
        for prefix in &out {
            for i in 0..size {
                let mut c = prefix.clone();
                c.push(i);
                next.push(c);
            }
        }
        out = next;
    }
    out
}

/// Sets the value at a dotted key path, creating missing tables on the way. Whether the key
/// is allowed there is for the scenario check to say (the modified scenario is re-checked).
pub fn set_key(table: &mut toml::Table, path: &str, value: Value) -> Result<(), String> {
    let segs: Vec<&str> = path.split('.').collect();
    let (last, parents) = segs.split_last().ok_or("empty key path")?;
    let mut cur = table;
    let mut walked = String::new();
    for s in parents {
        if !walked.is_empty() {
            walked.push('.');
        }
        walked.push_str(s);
        let entry = cur
            .entry(s.to_string())
            .or_insert_with(|| Value::Table(toml::Table::new()));
        cur = match entry {
            Value::Table(t) => t,
            other => {
                return Err(format!(
                    "{walked} is a {}, not a table, so {path} cannot be set",
                    other.type_str()
                ))
            }
        };
    }
    cur.insert(last.to_string(), value);
    Ok(())
}

/// A value as text for folder names and `sweep.csv`.
pub fn value_text(v: &Value) -> String {
    match v {
        Value::Float(f) => fmt_f64(*f),
        Value::Integer(i) => i.to_string(),
        Value::String(s) => s.clone(),
        Value::Boolean(b) => b.to_string(),
        other => other.to_string(),
    }
}

fn safe_name(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._+-=".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Folder name of run `index` (1-based) of `total`: `run_0001_<key>=<value>[_<key>=<value>…]`.
pub fn run_dir_name(index: usize, total: usize, assignments: &[(String, Value)]) -> String {
    let width = total.to_string().len().max(4);
    let mut s = format!("run_{index:0width$}");
    for (k, v) in assignments {
        s.push('_');
        s.push_str(&safe_name(&format!("{k}={}", value_text(v))));
    }
    // Keep names well under file-system limits.
    if s.len() > 200 {
        s.truncate(200);
    }
    s
}
