//! `ringnet sweep`: one base scenario, a set of parameters each with a list of values, and
//! one run per combination (the cartesian product), run in parallel.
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
//! ```
//!
//! Every combination is checked (as a whole scenario, by [`crate::scenario`]) before any run
//! starts. Each run is independent and single-threaded, and `sweep.csv` lists the runs in
//! index order, so the results are the same bits for any thread count.

use crate::output::{self, csv::fmt_f64};
use crate::record::{Control, Curve, PlotSpec, RunOutput, Table};
use crate::run::{check_out_dir, write_outputs};
use crate::scenario::{self, Diagnostic, Scenario, ScenarioError};
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Deserialize;
use serde_json::{Map, Value as Json};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;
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

/// A parameter with its values expanded.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// Key path.
    pub key: String,
    /// Values in order.
    pub values: Vec<Value>,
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
    if scenario::split_path(&spec.key)
        .iter()
        .any(|s| !matches!(s, scenario::Segment::Key(_)))
        || spec.key.split('.').any(str::is_empty)
    {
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
    })
}

/// The cartesian product of the parameters' values: one list of value indices per run, the
/// first parameter varying slowest (like nested loops in the order written).
pub fn combinations(params: &[Parameter]) -> Vec<Vec<usize>> {
    let mut out = vec![Vec::new()];
    for p in params {
        let mut next = Vec::with_capacity(out.len() * p.values.len());
        for prefix in &out {
            for i in 0..p.values.len() {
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

/// One planned run.
#[derive(Clone, Debug)]
pub struct PlannedRun {
    /// 1-based index.
    pub index: usize,
    /// Folder name under the sweep's output folder.
    pub dir_name: String,
    /// The swept keys' values.
    pub assignments: Vec<(String, Value)>,
    /// The checked scenario.
    pub scenario: Scenario,
}

/// A checked sweep: every run's scenario is valid.
#[derive(Clone, Debug)]
pub struct SweepPlan {
    /// The sweep file's text.
    pub source: String,
    /// The base scenario file.
    pub base: PathBuf,
    /// The parameters.
    pub parameters: Vec<Parameter>,
    /// The runs, in index order.
    pub runs: Vec<PlannedRun>,
}

/// Reads and checks a sweep file and every scenario it makes.
pub fn plan(path: &Path) -> anyhow::Result<SweepPlan> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {file}"))?;
    let src = scenario::text_of(&bytes, &file)?;
    let dir = path.parent().unwrap_or_else(|| Path::new(""));
    plan_str(src, &file, dir)
}

fn diag(src: &str, file: &str, path: &str, message: String) -> Diagnostic {
    let (line, column) = scenario::locate(src, path)
        .map(|l| scenario::line_col(src, l.key.unwrap_or(l.value).start))
        .unwrap_or((1, 1));
    Diagnostic {
        file: file.to_string(),
        line,
        column,
        path: path.to_string(),
        message,
        snippet: src.lines().nth(line - 1).map(|l| l.trim_end().to_string()),
    }
}

/// [`plan`] for a sweep file's text; `file` names it in messages, `dir` is where `base` is
/// looked up from.
pub fn plan_str(src: &str, file: &str, dir: &Path) -> anyhow::Result<SweepPlan> {
    let sf: SweepFile = scenario::deserialize_toml(src, file)?;
    let mut errors = Vec::new();
    let mut parameters = Vec::new();
    for (i, spec) in sf.parameters.iter().enumerate() {
        match expand_parameter(spec) {
            Ok(p) => {
                if parameters.iter().any(|q: &Parameter| q.key == p.key) {
                    errors.push(diag(
                        src,
                        file,
                        &format!("parameter[{i}].key"),
                        format!("{} is swept twice (allowed: each key once)", p.key),
                    ));
                }
                parameters.push(p);
            }
            Err(m) => errors.push(diag(src, file, &format!("parameter[{i}]"), m)),
        }
    }
    if sf.parameters.is_empty() {
        errors.push(diag(
            src,
            file,
            "parameter",
            "no [[parameter]] entries (allowed: one or more)".into(),
        ));
    }
    let total: usize = parameters
        .iter()
        .map(|p| p.values.len())
        .try_fold(1usize, |a, n| a.checked_mul(n))
        .unwrap_or(usize::MAX);
    if total > MAX_RUNS {
        errors.push(diag(
            src,
            file,
            "parameter",
            format!("{total} runs (allowed: at most {MAX_RUNS})"),
        ));
    }
    if !errors.is_empty() {
        return Err(ScenarioError {
            diagnostics: errors,
        }
        .into());
    }
    let base = dir.join(&sf.base);
    let base_label = base.display().to_string();
    let base_bytes = std::fs::read(&base).map_err(|e| ScenarioError {
        diagnostics: vec![diag(
            src,
            file,
            "base",
            format!("cannot read base scenario {base_label}: {e}"),
        )],
    })?;
    let base_src = scenario::text_of(&base_bytes, &base_label)?;
    // The base must be a valid scenario on its own.
    scenario::parse_str(base_src, &base_label)?;
    let base_table: toml::Table = toml::from_str(base_src)
        .with_context(|| format!("cannot read {base_label} as a TOML table"))?;

    let combos = combinations(&parameters);
    let mut runs = Vec::with_capacity(combos.len());
    let mut diagnostics: Vec<Diagnostic> = Vec::new();
    for (n, combo) in combos.iter().enumerate() {
        let index = n + 1;
        let assignments: Vec<(String, Value)> = parameters
            .iter()
            .zip(combo)
            .map(|(p, &i)| (p.key.clone(), p.values[i].clone()))
            .collect();
        let mut table = base_table.clone();
        let mut ok = true;
        for (pi, (k, v)) in assignments.iter().enumerate() {
            if let Err(m) = set_key(&mut table, k, v.clone()) {
                diagnostics.push(diag(src, file, &format!("parameter[{pi}].key"), m));
                ok = false;
            }
        }
        if !ok {
            continue;
        }
        let text = toml::to_string(&table).context("cannot write the modified scenario")?;
        let label = format!(
            "{base_label} (run {index}: {})",
            assignments
                .iter()
                .map(|(k, v)| format!("{k} = {}", value_text(v)))
                .collect::<Vec<_>>()
                .join(", ")
        );
        match scenario::parse_str(&text, &label) {
            Ok(sc) => runs.push(PlannedRun {
                index,
                dir_name: run_dir_name(index, combos.len(), &assignments),
                assignments,
                scenario: sc,
            }),
            Err(e) => {
                for d in e.diagnostics {
                    diagnostics.push(repoint(
                        d,
                        src,
                        file,
                        base_src,
                        &base_label,
                        &parameters,
                        &label,
                    ));
                }
            }
        }
    }
    if !diagnostics.is_empty() {
        let mut unique: Vec<Diagnostic> = Vec::new();
        for d in diagnostics {
            if !unique.contains(&d) {
                unique.push(d);
            }
        }
        return Err(ScenarioError {
            diagnostics: unique,
        }
        .into());
    }
    Ok(SweepPlan {
        source: src.to_string(),
        base,
        parameters,
        runs,
    })
}

/// Moves a diagnostic about a modified scenario to where a person can fix it: the sweep
/// file's parameter entry if it is about a swept key, else the base scenario.
fn repoint(
    d: Diagnostic,
    sweep_src: &str,
    sweep_file: &str,
    base_src: &str,
    base_file: &str,
    params: &[Parameter],
    run_label: &str,
) -> Diagnostic {
    let related = |k: &str| {
        d.path == k
            || k.starts_with(&format!("{}.", d.path))
            || d.path.starts_with(&format!("{k}."))
    };
    if let Some(pi) = params.iter().position(|p| related(&p.key)) {
        let mut n = diag(
            sweep_src,
            sweep_file,
            &format!("parameter[{pi}]"),
            String::new(),
        );
        n.path = d.path.clone();
        n.message = format!("{} (in {run_label})", d.message);
        return n;
    }
    let mut n = diag(base_src, base_file, &d.path, d.message.clone());
    if scenario::locate(base_src, &d.path).is_none() {
        n.message = format!("{} (in {run_label})", d.message);
    }
    n
}

/// How a sweep is run.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Output folder.
    pub out_dir: PathBuf,
    /// Worker threads (0: one per core).
    pub threads: usize,
    /// Write into an existing, non-empty output folder.
    pub force: bool,
    /// Show progress.
    pub progress: bool,
}

/// The sweep progress bar: elapsed time, bar, runs done of all, ETA.
pub const BAR_TEMPLATE: &str = "[{elapsed_precise}] {wide_bar} {pos}/{len} runs, ETA {eta}";

/// How one run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum RunStatus {
    /// Ran to its end.
    Complete,
    /// Stopped by Ctrl-C; outputs marked incomplete.
    Interrupted,
    /// Not started (Ctrl-C came first).
    Skipped,
    /// Failed with this error.
    Failed(String),
}

impl RunStatus {
    /// The `status` cell of `sweep.csv`.
    pub fn text(&self) -> String {
        match self {
            RunStatus::Complete => "complete".into(),
            RunStatus::Interrupted => "interrupted".into(),
            RunStatus::Skipped => "skipped".into(),
            RunStatus::Failed(m) => format!("failed: {m}"),
        }
    }
}

/// One run's result.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// 1-based index.
    pub index: usize,
    /// How it ended.
    pub status: RunStatus,
    /// Its `summary.json` object (absent if it did not run).
    pub summary: Option<Map<String, Json>>,
}

/// What a sweep did.
#[derive(Clone, Debug)]
pub struct SweepReport {
    /// Output folder.
    pub out_dir: PathBuf,
    /// Per-run results, in index order.
    pub results: Vec<RunResult>,
    /// `sweep.csv` and the plots.
    pub files: Vec<PathBuf>,
}

/// The experiment a sweep runs for each scenario ([`crate::experiments::run`] in the
/// command; tests pass their own).
pub type Runner = dyn Fn(&Scenario, &mut Control<'_>) -> anyhow::Result<RunOutput> + Sync;

/// The real experiment.
pub fn experiment_runner(sc: &Scenario, ctl: &mut Control<'_>) -> anyhow::Result<RunOutput> {
    crate::experiments::run(&sc.model, &sc.run, sc.instruments.as_ref(), ctl)
}

fn run_one(pr: &PlannedRun, root: &Path, cancel: &AtomicBool, runner: &Runner) -> RunResult {
    if cancel.load(Ordering::Relaxed) {
        return RunResult {
            index: pr.index,
            status: RunStatus::Skipped,
            summary: None,
        };
    }
    let dir = root.join(&pr.dir_name);
    let start = Instant::now();
    let mut progress = |_: f64, _: f64| {};
    // A sweep runs its runs in parallel; each run steps on its own thread.
    let mut ctl = Control {
        progress: &mut progress,
        cancel,
        executor: &crate::parallel::Pool::Serial,
    };
    let res = runner(&pr.scenario, &mut ctl).and_then(|out| {
        let wall_s = start.elapsed().as_secs_f64();
        write_outputs(&pr.scenario, &dir, &out, wall_s)?;
        let meta = output::RunMeta {
            scenario: pr.scenario.meta.name.clone(),
            wall_s,
        };
        Ok((out.interrupted, output::summary::summary_value(&out, &meta)))
    });
    match res {
        Ok((interrupted, summary)) => RunResult {
            index: pr.index,
            status: if interrupted {
                RunStatus::Interrupted
            } else {
                RunStatus::Complete
            },
            summary: Some(summary),
        },
        Err(e) => {
            let msg = format!("{e:#}");
            log::error!("run {} ({}): {msg}", pr.index, pr.dir_name);
            if std::fs::create_dir_all(&dir).is_ok() {
                let _ = output::atomic::write_bytes(
                    &dir.join("error.txt"),
                    format!("{msg}\n").as_bytes(),
                );
            }
            RunResult {
                index: pr.index,
                status: RunStatus::Failed(msg.replace('\n', "; ")),
                summary: None,
            }
        }
    }
}

/// Runs every planned run (in parallel), then writes `sweep.csv` and the sweep plots.
pub fn execute(
    plan: &SweepPlan,
    opts: &SweepOptions,
    cancel: &AtomicBool,
    runner: &Runner,
) -> anyhow::Result<SweepReport> {
    check_out_dir(&opts.out_dir, opts.force)?;
    std::fs::create_dir_all(&opts.out_dir)
        .with_context(|| format!("cannot create output folder {}", opts.out_dir.display()))?;
    output::atomic::write_bytes(&opts.out_dir.join("sweep.toml"), plan.source.as_bytes())?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()
        .context("cannot start the worker threads")?;
    let total = plan.runs.len();
    log::info!(
        "sweep of {total} runs on {} threads into {}",
        pool.current_num_threads(),
        opts.out_dir.display()
    );
    let bar = if opts.progress {
        ProgressBar::new(total as u64)
    } else {
        ProgressBar::hidden()
    };
    let plain = opts.progress && bar.is_hidden();
    if let Ok(style) = ProgressStyle::with_template(BAR_TEMPLATE) {
        bar.set_style(style);
    }
    let done = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<RunResult> = pool.install(|| {
        plan.runs
            .par_iter()
            .map(|pr| {
                let r = run_one(pr, &opts.out_dir, cancel, runner);
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                bar.inc(1);
                if plain {
                    log::info!("run {}/{total} {}: {}", n, pr.dir_name, r.status.text());
                }
                r
            })
            .collect()
    });
    bar.finish_and_clear();
    let mut files = Vec::new();
    let (header, rows) = sweep_table(plan, &results);
    let csv_path = opts.out_dir.join("sweep.csv");
    output::csv::write_string_rows(&csv_path, &header, &rows)?;
    files.push(csv_path);
    files.extend(write_sweep_plots(&opts.out_dir, plan, &results));
    Ok(SweepReport {
        out_dir: opts.out_dir.clone(),
        results,
        files,
    })
}

/// The numeric figures of a summary as (column, value): top-level numbers by their
/// `summary.json` names, and lists of objects with an `id` (such as `transducers`) flattened
/// as `<singular>_<id>_<field>`. `wall_s` is left out (it differs from run to run).
pub fn summary_figures(summary: &Map<String, Json>) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for (k, v) in summary {
        match v {
            Json::Number(n) if k != "wall_s" => {
                if let Some(x) = n.as_f64() {
                    out.push((k.clone(), x));
                }
            }
            Json::Array(items) => {
                let singular = k.strip_suffix('s').unwrap_or(k);
                for item in items {
                    let Json::Object(o) = item else { continue };
                    let Some(id) = o.get("id") else { continue };
                    let id = match id {
                        Json::String(s) => s.clone(),
                        other => other.to_string(),
                    };
                    for (f, fv) in o {
                        if f == "id" {
                            continue;
                        }
                        if let Some(x) = fv.as_f64() {
                            out.push((format!("{singular}_{id}_{f}"), x));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    out
}

/// `sweep.csv` as text cells: `run`, `dir`, the swept keys, `status`, then the summary
/// figures (columns in first-seen order over the runs in index order).
pub fn sweep_table(plan: &SweepPlan, results: &[RunResult]) -> (Vec<String>, Vec<Vec<String>>) {
    let figures: Vec<Vec<(String, f64)>> = results
        .iter()
        .map(|r| r.summary.as_ref().map(summary_figures).unwrap_or_default())
        .collect();
    let mut columns: Vec<String> = Vec::new();
    for f in &figures {
        for (c, _) in f {
            if !columns.contains(c) {
                columns.push(c.clone());
            }
        }
    }
    let mut header = vec!["run".to_string(), "dir".to_string()];
    header.extend(plan.parameters.iter().map(|p| p.key.clone()));
    header.push("status".into());
    header.extend(columns.iter().cloned());
    let mut rows = Vec::new();
    for ((pr, r), f) in plan.runs.iter().zip(results).zip(&figures) {
        let mut row = vec![pr.index.to_string(), pr.dir_name.clone()];
        row.extend(pr.assignments.iter().map(|(_, v)| value_text(v)));
        row.push(r.status.text());
        for c in &columns {
            row.push(
                f.iter()
                    .find(|(n, _)| n == c)
                    .map(|(_, x)| fmt_f64(*x))
                    .unwrap_or_default(),
            );
        }
        rows.push(row);
    }
    (header, rows)
}

/// Summary figures plotted against each swept numeric parameter.
pub const PLOTTED: &[&str] = &[
    "peak_impact_force_n",
    "peak_transducer_force_n",
    "max_elongation_m",
];
/// Most curves in one sweep plot (one per combination of the other parameters).
pub const MAX_CURVES: usize = 20;

fn write_sweep_plots(dir: &Path, plan: &SweepPlan, results: &[RunResult]) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for (pi, p) in plan.parameters.iter().enumerate() {
        if !p
            .values
            .iter()
            .all(|v| v.as_float().is_some() || v.as_integer().is_some())
        {
            continue;
        }
        for y in PLOTTED {
            // One table per combination of the other parameters.
            let mut tables: Vec<Table> = Vec::new();
            for (pr, r) in plan.runs.iter().zip(results) {
                let Some(yv) = r
                    .summary
                    .as_ref()
                    .and_then(|s| s.get(*y))
                    .and_then(Json::as_f64)
                else {
                    continue;
                };
                let x = match &pr.assignments[pi].1 {
                    Value::Float(f) => *f,
                    Value::Integer(i) => *i as f64,
                    _ => continue,
                };
                let group: Vec<String> = pr
                    .assignments
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != pi)
                    .map(|(_, (k, v))| format!("{k}={}", value_text(v)))
                    .collect();
                let name = group.join(", ");
                match tables.iter_mut().find(|t| t.name == name) {
                    Some(t) => t.push(vec![x, yv]),
                    None => {
                        let mut t = Table::new(&name, &[&p.key, y]);
                        t.push(vec![x, yv]);
                        tables.push(t);
                    }
                }
            }
            if tables.is_empty() {
                continue;
            }
            if tables.len() > MAX_CURVES {
                log::warn!(
                    "sweep plot of {y} against {}: only the first {MAX_CURVES} of {} curves drawn",
                    p.key,
                    tables.len()
                );
                tables.truncate(MAX_CURVES);
            }
            for t in &mut tables {
                t.rows.sort_by(|a, b| a[0].total_cmp(&b[0]));
            }
            let spec = PlotSpec {
                file: format!("sweep_{y}_vs_{}.png", p.key),
                title: format!("{y} against {}", p.key),
                x_label: p.key.clone(),
                y_label: y.to_string(),
                curves: tables
                    .iter()
                    .map(|t| Curve {
                        table: t.name.clone(),
                        x: p.key.clone(),
                        y: y.to_string(),
                        label: t.name.clone(),
                    })
                    .collect(),
            };
            let path = dir.join(&spec.file);
            match output::plot::write_plot(&path, &spec, &tables) {
                Ok(()) => files.push(path),
                Err(e) => log::warn!("{e:#}"),
            }
        }
    }
    files
}
