//! The plan of a sweep: the sweep file read, its factors expanded and multiplied, and every
//! run's scenario made and checked before any run starts (problems are reported at the line
//! of the sweep file, or of the base scenario, that a person can fix).

use super::design::{self, Factor};
use super::replicates::{self, Replicates, MAX_REPLICATES};
use super::MAX_RUNS;
use super::{expand_parameter, product, run_dir_name, set_key, value_text, Parameter, SweepFile};
use crate::scenario::{self, Diagnostic, Scenario, ScenarioError};
use anyhow::Context;
use std::path::{Path, PathBuf};
use toml::Value;

/// One planned run.
#[derive(Clone, Debug)]
pub struct PlannedRun {
    /// 1-based index.
    pub index: usize,
    /// 1-based index of its point (its combination of swept values).
    pub point: usize,
    /// 1-based copy of the point (1 without replicates).
    pub replicate: usize,
    /// Offset added to the perturbed key (0 without replicates).
    pub offset: f64,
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
    /// The runs, in index order (a point's copies one after another).
    pub runs: Vec<PlannedRun>,
    /// The copies of each point, if more than one.
    pub replicates: Option<Replicates>,
}

/// Reads and checks a sweep file and every scenario it makes.
pub fn plan(path: &Path) -> anyhow::Result<SweepPlan> {
    plan_file(path, scenario::parse_str)
}

/// Reads the plan of a prepared sweep folder (`plan/sweep.toml`, written by
/// [`slurm::prepare`] after every run was checked): the same runs as [`plan`], each scenario
/// read without its model checks, so that a task or `collect` of a large sweep does not
/// check every run again.
pub fn plan_checked_before(path: &Path) -> anyhow::Result<SweepPlan> {
    plan_file(path, scenario::parse_checked_before)
}

/// How each run's scenario is read: [`scenario::parse_str`] (checked) or
/// [`scenario::parse_checked_before`].
type ParseScenario = fn(&str, &str) -> Result<Scenario, ScenarioError>;

fn plan_file(path: &Path, parse: ParseScenario) -> anyhow::Result<SweepPlan> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {file}"))?;
    let src = scenario::text_of(&bytes, &file)?;
    let dir = path.parent().unwrap_or_else(|| Path::new(""));
    plan_str_with(src, &file, dir, parse)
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
    plan_str_with(src, file, dir, scenario::parse_str)
}

fn plan_str_with(
    src: &str,
    file: &str,
    dir: &Path,
    parse: ParseScenario,
) -> anyhow::Result<SweepPlan> {
    let sf: SweepFile = scenario::deserialize_toml(src, file)?;
    let mut errors = Vec::new();
    // Every factor with the sweep-file path its problems point at.
    let mut factors: Vec<(String, Factor)> = Vec::new();
    for (i, spec) in sf.parameters.iter().enumerate() {
        match expand_parameter(spec) {
            Ok(p) => factors.push((
                format!("parameter[{i}]"),
                Factor {
                    keys: vec![p.key],
                    rows: p.values.into_iter().map(|v| vec![v]).collect(),
                },
            )),
            Err(m) => errors.push(diag(src, file, &format!("parameter[{i}]"), m)),
        }
    }
    for (i, spec) in sf.zips.iter().enumerate() {
        match design::zip_factor(spec, MAX_RUNS) {
            Ok(f) => factors.push((format!("zip[{i}]"), f)),
            Err(m) => errors.push(diag(src, file, &format!("zip[{i}]"), m)),
        }
    }
    if let Some(spec) = &sf.design {
        match design::design_factor(spec, MAX_RUNS) {
            Ok(f) => factors.push(("design".into(), f)),
            Err(m) => errors.push(diag(src, file, "design", m)),
        }
    }
    let mut parameters: Vec<Parameter> = Vec::new();
    let mut factor_paths: Vec<String> = Vec::new();
    for (fi, (path, f)) in factors.iter().enumerate() {
        for (j, key) in f.keys.iter().enumerate() {
            if parameters.iter().any(|q| &q.key == key) {
                errors.push(diag(
                    src,
                    file,
                    path,
                    format!("{key} is swept twice (allowed: each key once)"),
                ));
            }
            parameters.push(Parameter {
                key: key.clone(),
                values: f.rows.iter().map(|r| r[j].clone()).collect(),
                factor: fi,
            });
        }
        factor_paths.push(path.clone());
    }
    if sf.parameters.is_empty() && sf.zips.is_empty() && sf.design.is_none() {
        errors.push(diag(
            src,
            file,
            "parameter",
            "nothing to sweep: no [[parameter]], [[zip]] or [design] (allowed: one or more)".into(),
        ));
    }
    let replicates = match (sf.replicates, &sf.perturbation) {
        (None | Some(1), None) => None,
        (None | Some(1), Some(_)) => {
            errors.push(diag(
                src,
                file,
                "perturbation",
                "a [perturbation] without replicates (allowed: with replicates = 2 or more)".into(),
            ));
            None
        }
        (Some(k), spec) => {
            let spec = spec.clone().unwrap_or_default();
            if k == 0 || k > MAX_REPLICATES {
                errors.push(diag(
                    src,
                    file,
                    "replicates",
                    format!("replicates = {k} (allowed: 1 … {MAX_REPLICATES})"),
                ));
            }
            if !(spec.spread.is_finite() && spec.spread >= 0.0) {
                errors.push(diag(
                    src,
                    file,
                    "perturbation.spread",
                    format!(
                        "spread = {} (allowed: a finite number ≥ 0, the largest offset either way)",
                        spec.spread
                    ),
                ));
            }
            if parameters.iter().any(|p| p.key == spec.key) {
                errors.push(diag(
                    src,
                    file,
                    "perturbation.key",
                    format!(
                        "{} is both swept and perturbed (allowed: perturb a key that is not swept)",
                        spec.key
                    ),
                ));
            }
            Some(Replicates {
                count: k as usize,
                key: spec.key,
                spread: spec.spread,
                seed: spec.seed,
            })
        }
    };
    let copies = replicates.as_ref().map_or(1, |r| r.count);
    let total: usize = factors
        .iter()
        .map(|(_, f)| f.rows.len())
        .try_fold(copies, |a, n| a.checked_mul(n))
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
    parse(base_src, &base_label)?;
    let base_table: toml::Table = toml::from_str(base_src)
        .with_context(|| format!("cannot read {base_label} as a TOML table"))?;

    let sizes: Vec<usize> = factors.iter().map(|(_, f)| f.rows.len()).collect();
    // Each swept key with the sweep-file path of its factor.
    let swept_at: Vec<(String, String)> = parameters
        .iter()
        .map(|p| (p.key.clone(), factor_paths[p.factor].clone()))
        .collect();
    let combos = product(&sizes);
    let mut runs = Vec::with_capacity(combos.len());
    let mut diagnostics: Vec<Diagnostic> = Vec::new();
    for (n, combo) in combos.iter().enumerate() {
        let point = n + 1;
        let unit = if replicates.is_some() { "point" } else { "run" };
        let assignments: Vec<(String, Value)> = parameters
            .iter()
            .map(|p| (p.key.clone(), p.values[combo[p.factor]].clone()))
            .collect();
        let mut table = base_table.clone();
        let mut ok = true;
        for (p, (k, v)) in parameters.iter().zip(&assignments) {
            if let Err(m) = set_key(&mut table, k, v.clone()) {
                diagnostics.push(diag(src, file, &factor_paths[p.factor], m));
                ok = false;
            }
        }
        if !ok {
            continue;
        }
        let text = toml::to_string(&table).context("cannot write the modified scenario")?;
        let label = format!(
            "{base_label} ({unit} {point}: {})",
            assignments
                .iter()
                .map(|(k, v)| format!("{k} = {}", value_text(v)))
                .collect::<Vec<_>>()
                .join(", ")
        );
        match parse(&text, &label) {
            Ok(sc) => {
                let Some(reps) = &replicates else {
                    runs.push(PlannedRun {
                        index: runs.len() + 1,
                        point,
                        replicate: 1,
                        offset: 0.0,
                        dir_name: run_dir_name(runs.len() + 1, total, &assignments),
                        assignments,
                        scenario: sc,
                    });
                    continue;
                };
                let Some(base) = number_at(&sc, &reps.key) else {
                    diagnostics.push(diag(
                        src,
                        file,
                        "perturbation.key",
                        format!(
                            "{} is not a number in {label} (allowed: a numeric key of the \
                             scenario, e.g. model.boulder.release_distance_m)",
                            reps.key
                        ),
                    ));
                    continue;
                };
                for r in 1..=reps.count {
                    let offset = reps.offset(r);
                    let mut copy = table.clone();
                    let value = replicates::perturbed(base, offset);
                    if let Err(m) = set_key(&mut copy, &reps.key, Value::Float(value)) {
                        diagnostics.push(diag(src, file, "perturbation.key", m));
                        break;
                    }
                    let text =
                        toml::to_string(&copy).context("cannot write the modified scenario")?;
                    let copy_label = format!("{label}, copy {r}: {} = {value}", reps.key);
                    match parse(&text, &copy_label) {
                        Ok(sc) => {
                            let index = runs.len() + 1;
                            let dir_name =
                                format!("{}_rep{r}", run_dir_name(index, total, &assignments));
                            runs.push(PlannedRun {
                                index,
                                point,
                                replicate: r,
                                offset,
                                dir_name,
                                assignments: assignments.clone(),
                                scenario: sc,
                            });
                        }
                        Err(e) => {
                            for d in e.diagnostics {
                                let mut d = diag(src, file, "perturbation", d.message);
                                d.message = format!("{} (in {copy_label})", d.message);
                                diagnostics.push(d);
                            }
                        }
                    }
                }
            }
            Err(e) => {
                for d in e.diagnostics {
                    diagnostics.push(repoint(
                        d,
                        src,
                        file,
                        base_src,
                        &base_label,
                        &swept_at,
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
        replicates,
    })
}

/// The number at a dotted key path of a checked scenario, defaults filled in (so a key the
/// file leaves out still has its value); `None` if there is none there.
fn number_at(sc: &Scenario, path: &str) -> Option<f64> {
    let mut root = toml::Table::new();
    root.insert("model".into(), Value::try_from(&sc.model).ok()?);
    root.insert("run".into(), Value::try_from(&sc.run).ok()?);
    let mut cur = root.get(path.split('.').next()?)?;
    for seg in path.split('.').skip(1) {
        cur = cur.as_table()?.get(seg)?;
    }
    cur.as_float()
        .or_else(|| cur.as_integer().map(|i| i as f64))
}

/// Moves a diagnostic about a modified scenario to where a person can fix it: the sweep
/// file's parameter entry if it is about a swept key, else the base scenario.
fn repoint(
    d: Diagnostic,
    sweep_src: &str,
    sweep_file: &str,
    base_src: &str,
    base_file: &str,
    swept_at: &[(String, String)],
    run_label: &str,
) -> Diagnostic {
    let related = |k: &str| {
        d.path == k
            || k.starts_with(&format!("{}.", d.path))
            || d.path.starts_with(&format!("{k}."))
    };
    if let Some((_, at)) = swept_at.iter().find(|(k, _)| related(k)) {
        let mut n = diag(sweep_src, sweep_file, at, String::new());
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
