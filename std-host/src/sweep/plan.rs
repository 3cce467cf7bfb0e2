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

/// The sweep file's text and name, for diagnostics at its lines.
#[derive(Clone, Copy)]
struct SweepText<'a> {
    src: &'a str,
    file: &'a str,
}

impl SweepText<'_> {
    fn diag(self, path: &str, message: String) -> Diagnostic {
        diag(self.src, self.file, path, message)
    }
}

fn plan_str_with(
    src: &str,
    file: &str,
    dir: &Path,
    parse: ParseScenario,
) -> anyhow::Result<SweepPlan> {
    let sf: SweepFile = scenario::deserialize_toml(src, file)?;
    let sweep = SweepText { src, file };
    let mut errors = Vec::new();
    let factors = factors(&sf, sweep, &mut errors);
    let (parameters, factor_paths) = parameters(&factors, sweep, &mut errors);
    if sf.parameters.is_empty() && sf.zips.is_empty() && sf.design.is_none() {
        errors.push(sweep.diag(
            "parameter",
            "nothing to sweep: no [[parameter]], [[zip]] or [design] (allowed: one or more)".into(),
        ));
    }
    let replicates = replicates(&sf, &parameters, sweep, &mut errors);
    let copies = replicates.as_ref().map_or(1, |r| r.count);
    let total: usize = factors
        .iter()
        .map(|(_, f)| f.rows.len())
        .try_fold(copies, |a, n| a.checked_mul(n))
        .unwrap_or(usize::MAX);
    if total > MAX_RUNS {
        errors.push(sweep.diag(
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
        diagnostics: vec![sweep.diag(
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
    let expansion = Expansion {
        sweep,
        parse,
        base_src,
        base_label: &base_label,
        base_table,
        parameters: &parameters,
        swept_at: parameters
            .iter()
            .map(|p| (p.key.clone(), factor_paths[p.factor].clone()))
            .collect(),
        factor_paths: &factor_paths,
        replicates: replicates.as_ref(),
        total,
    };
    let combos = product(&sizes);
    let mut made = Made {
        runs: Vec::with_capacity(combos.len()),
        diagnostics: Vec::new(),
    };
    for (n, combo) in combos.iter().enumerate() {
        expansion.point(n + 1, combo, &mut made)?;
    }
    if !made.diagnostics.is_empty() {
        let mut unique: Vec<Diagnostic> = Vec::new();
        for d in made.diagnostics {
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
        runs: made.runs,
        replicates,
    })
}

/// The sweep file's factors (its parameters, zips and design), each with the sweep-file path
/// its problems point at.
fn factors(
    sf: &SweepFile,
    sweep: SweepText<'_>,
    errors: &mut Vec<Diagnostic>,
) -> Vec<(String, Factor)> {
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
            Err(m) => errors.push(sweep.diag(&format!("parameter[{i}]"), m)),
        }
    }
    for (i, spec) in sf.zips.iter().enumerate() {
        match design::zip_factor(spec, MAX_RUNS) {
            Ok(f) => factors.push((format!("zip[{i}]"), f)),
            Err(m) => errors.push(sweep.diag(&format!("zip[{i}]"), m)),
        }
    }
    if let Some(spec) = &sf.design {
        match design::design_factor(spec, MAX_RUNS) {
            Ok(f) => factors.push(("design".into(), f)),
            Err(m) => errors.push(sweep.diag("design", m)),
        }
    }
    factors
}

/// The swept keys of `factors`, each once, and the sweep-file path of each factor.
fn parameters(
    factors: &[(String, Factor)],
    sweep: SweepText<'_>,
    errors: &mut Vec<Diagnostic>,
) -> (Vec<Parameter>, Vec<String>) {
    let mut parameters: Vec<Parameter> = Vec::new();
    let mut factor_paths: Vec<String> = Vec::new();
    for (fi, (path, f)) in factors.iter().enumerate() {
        for (j, key) in f.keys.iter().enumerate() {
            if parameters.iter().any(|q| &q.key == key) {
                errors.push(sweep.diag(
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
    (parameters, factor_paths)
}

/// The copies of every point that `replicates` and `[perturbation]` ask for, checked; `None`
/// for one copy.
fn replicates(
    sf: &SweepFile,
    parameters: &[Parameter],
    sweep: SweepText<'_>,
    errors: &mut Vec<Diagnostic>,
) -> Option<Replicates> {
    match (sf.replicates, &sf.perturbation) {
        (None | Some(1), None) => None,
        (None | Some(1), Some(_)) => {
            errors.push(sweep.diag(
                "perturbation",
                "a [perturbation] without replicates (allowed: with replicates = 2 or more)".into(),
            ));
            None
        }
        (Some(k), spec) => {
            let spec = spec.clone().unwrap_or_default();
            if k == 0 || k > MAX_REPLICATES {
                errors.push(sweep.diag(
                    "replicates",
                    format!("replicates = {k} (allowed: 1 … {MAX_REPLICATES})"),
                ));
            }
            if !(spec.spread.is_finite() && spec.spread >= 0.0) {
                errors.push(sweep.diag(
                    "perturbation.spread",
                    format!(
                        "spread = {} (allowed: a finite number ≥ 0, the largest offset either way)",
                        spec.spread
                    ),
                ));
            }
            if parameters.iter().any(|p| p.key == spec.key) {
                errors.push(sweep.diag(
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
    }
}

/// What every run of a checked sweep file is made from: the base scenario, the swept keys
/// and the copies.
struct Expansion<'a> {
    sweep: SweepText<'a>,
    parse: ParseScenario,
    base_src: &'a str,
    base_label: &'a str,
    base_table: toml::Table,
    parameters: &'a [Parameter],
    /// The sweep-file path of each factor.
    factor_paths: &'a [String],
    /// Each swept key with the sweep-file path of its factor.
    swept_at: Vec<(String, String)>,
    replicates: Option<&'a Replicates>,
    /// Runs in all.
    total: usize,
}

/// The runs made so far, and the problems found.
struct Made {
    runs: Vec<PlannedRun>,
    diagnostics: Vec<Diagnostic>,
}

/// One point of the sweep: its values, its scenario table and its name in messages.
struct Point {
    /// 1-based.
    index: usize,
    assignments: Vec<(String, Value)>,
    table: toml::Table,
    label: String,
}

impl Expansion<'_> {
    /// Makes and checks the run (or the copies) of point `index` (1-based), whose factors
    /// take the rows `combo`.
    fn point(&self, index: usize, combo: &[usize], made: &mut Made) -> anyhow::Result<()> {
        let unit = if self.replicates.is_some() {
            "point"
        } else {
            "run"
        };
        let assignments: Vec<(String, Value)> = self
            .parameters
            .iter()
            .map(|p| (p.key.clone(), p.values[combo[p.factor]].clone()))
            .collect();
        let mut table = self.base_table.clone();
        let mut ok = true;
        for (p, (k, v)) in self.parameters.iter().zip(&assignments) {
            if let Err(m) = set_key(&mut table, k, v.clone()) {
                made.diagnostics
                    .push(self.sweep.diag(&self.factor_paths[p.factor], m));
                ok = false;
            }
        }
        if !ok {
            return Ok(());
        }
        let text = toml::to_string(&table).context("cannot write the modified scenario")?;
        let label = format!(
            "{} ({unit} {index}: {})",
            self.base_label,
            assignments
                .iter()
                .map(|(k, v)| format!("{k} = {}", value_text(v)))
                .collect::<Vec<_>>()
                .join(", ")
        );
        match (self.parse)(&text, &label) {
            Ok(sc) => {
                let point = Point {
                    index,
                    assignments,
                    table,
                    label,
                };
                match self.replicates {
                    None => made.runs.push(PlannedRun {
                        index: made.runs.len() + 1,
                        point: point.index,
                        replicate: 1,
                        offset: 0.0,
                        dir_name: run_dir_name(made.runs.len() + 1, self.total, &point.assignments),
                        assignments: point.assignments,
                        scenario: sc,
                    }),
                    Some(reps) => self.copies(reps, &sc, &point, made)?,
                }
            }
            Err(e) => {
                for d in e.diagnostics {
                    made.diagnostics.push(repoint(
                        d,
                        self.sweep.src,
                        self.sweep.file,
                        self.base_src,
                        self.base_label,
                        &self.swept_at,
                        &label,
                    ));
                }
            }
        }
        Ok(())
    }

    /// Makes and checks the perturbed copies of `point`, whose scenario `sc` is checked.
    fn copies(
        &self,
        reps: &Replicates,
        sc: &Scenario,
        point: &Point,
        made: &mut Made,
    ) -> anyhow::Result<()> {
        let label = &point.label;
        let Some(base) = number_at(sc, &reps.key) else {
            made.diagnostics.push(self.sweep.diag(
                "perturbation.key",
                format!(
                    "{} is not a number in {label} (allowed: a numeric key of the \
                     scenario, e.g. model.boulder.release_distance_m)",
                    reps.key
                ),
            ));
            return Ok(());
        };
        for r in 1..=reps.count {
            let offset = reps.offset(r);
            let mut copy = point.table.clone();
            let value = replicates::perturbed(base, offset);
            if let Err(m) = set_key(&mut copy, &reps.key, Value::Float(value)) {
                made.diagnostics
                    .push(self.sweep.diag("perturbation.key", m));
                break;
            }
            let text = toml::to_string(&copy).context("cannot write the modified scenario")?;
            let copy_label = format!("{label}, copy {r}: {} = {value}", reps.key);
            match (self.parse)(&text, &copy_label) {
                Ok(sc) => {
                    let index = made.runs.len() + 1;
                    let dir_name = format!(
                        "{}_rep{r}",
                        run_dir_name(index, self.total, &point.assignments)
                    );
                    made.runs.push(PlannedRun {
                        index,
                        point: point.index,
                        replicate: r,
                        offset,
                        dir_name,
                        assignments: point.assignments.clone(),
                        scenario: sc,
                    });
                }
                Err(e) => {
                    for d in e.diagnostics {
                        let mut d = self.sweep.diag("perturbation", d.message);
                        d.message = format!("{} (in {copy_label})", d.message);
                        made.diagnostics.push(d);
                    }
                }
            }
        }
        Ok(())
    }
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
