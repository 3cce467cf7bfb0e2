//! Scenario files: TOML → validated settings, with errors that point at the file, line and
//! column, name the key path, show the bad value and say what is allowed.
//!
//! ```toml
//! [scenario]              # name, description
//! [run]                   # experiments::RunSettings: dt_s, dt_safety, duration_s, ...
//! [model]                 # experiments::ModelSection, selected by `kind = "..."`
//! [instruments]           # optional: instruments::InstrumentSettings
//! [output]                # optional: plots, paraview, csv, streams (all default true)
//! ```
//!
//! Parsing goes in three stages, each reported with positions: TOML syntax (toml's parser),
//! structure and types (serde, `deny_unknown_fields` everywhere, through
//! `serde_path_to_error` for the key path), then values (finite numbers, non-negative sizes,
//! run settings, and [`experiments::validate`]). Post-parse problems get their line and
//! column by looking the key path up in the span tree of the document ([`locate`]). A
//! structure error inside `[model]` is read again as the parameter type of its `kind`, so
//! that it keeps its path in nested tables (`model.boulder.diameter_m`), and a model check
//! that names its parameter is reported at that key. No input,
//! whatever its bytes, makes this module panic (see `tests/scenario_errors.rs`).
//!
//! This module owns the scenario's types, its errors and the entry points; [`position`] the
//! text positions, [`structure`] stages 1 and 2 (with [`probe`], a second reading whose
//! errors are data: key path and kind), [`values`] stage 3, [`defaults`] the kind's
//! defaults under a nested table that gives only some of its keys.

use crate::experiments::{self, ModelSection, RunSettings};
use crate::instruments::InstrumentSettings;
use crate::output::OutputSettings;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::ops::Range;
use std::path::Path;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// `[scenario]`: what the scenario is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioMeta {
    /// Short name, used in summaries and logs.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
}

/// The file as serde sees it.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    scenario: ScenarioMeta,
    run: RunSettings,
    model: ModelSection,
    #[serde(default)]
    instruments: Option<InstrumentSettings>,
    #[serde(default)]
    output: OutputSettings,
}

/// A parsed and validated scenario.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// `[scenario]`.
    pub meta: ScenarioMeta,
    /// `[run]`.
    pub run: RunSettings,
    /// `[model]`.
    pub model: ModelSection,
    /// `[instruments]`, if the file has one (absent keys take their defaults).
    pub instruments: Option<InstrumentSettings>,
    /// `[output]`.
    pub output: OutputSettings,
    /// The source text (copied into the output folder as `scenario.toml`).
    pub source: String,
    /// The file name used in messages.
    pub file: String,
}

/// One problem in a scenario (or sweep) file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    /// File name as given.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (in characters).
    pub column: usize,
    /// Dotted key path (`run.duration_s`, `parameter[1].key`), or `(document)`.
    pub path: String,
    /// What is wrong, with the bad value and what is allowed where known.
    pub message: String,
    /// The source line, for context.
    pub snippet: Option<String>,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: {}: {}",
            self.file, self.line, self.column, self.path, self.message
        )?;
        if let Some(s) = &self.snippet {
            write!(f, "\n    {:>4} | {}", self.line, s)?;
        }
        Ok(())
    }
}

/// All problems found in a file (at least one).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ScenarioError {
    /// The problems, in file order.
    pub diagnostics: Vec<Diagnostic>,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.diagnostics.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{d}")?;
        }
        Ok(())
    }
}

impl std::error::Error for ScenarioError {}

impl ScenarioError {
    fn one(d: Diagnostic) -> Self {
        ScenarioError {
            diagnostics: vec![d],
        }
    }
}

mod defaults;
mod position;
mod probe;
mod structure;
mod values;

pub use position::*;
pub use structure::*;
pub use values::*;

// ---------------------------------------------------------------------------------------
// Entry points

/// Reads and checks a scenario file.
pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| {
        ScenarioError::one(Diagnostic {
            file: file.clone(),
            line: 1,
            column: 1,
            path: "(document)".into(),
            message: format!("cannot read the file: {e}"),
            snippet: None,
        })
    })?;
    parse_bytes(&bytes, &file)
}

/// Checks a scenario given as bytes (`file` names it in messages).
pub fn parse_bytes(bytes: &[u8], file: &str) -> Result<Scenario, ScenarioError> {
    parse_str(text_of(bytes, file)?, file)
}

/// Reads a scenario that was checked before (the runs of a prepared sweep's plan): the file's
/// structure and types only, without the value and model checks of [`parse_str`], which
/// build the model (about 0.1 s for a rockfall scenario).
pub fn parse_checked_before(src: &str, file: &str) -> Result<Scenario, ScenarioError> {
    let mut parsed: ScenarioFile = deserialize_toml(src, file)?;
    parsed.model = defaults::with_kind_defaults(src, parsed.model);
    Ok(parsed.into_scenario(src, file))
}

impl ScenarioFile {
    fn into_scenario(self, src: &str, file: &str) -> Scenario {
        Scenario {
            meta: self.scenario,
            run: self.run,
            model: self.model,
            instruments: self.instruments,
            output: self.output,
            source: src.to_string(),
            file: file.to_string(),
        }
    }
}

/// Checks a scenario given as text (`file` names it in messages).
pub fn parse_str(src: &str, file: &str) -> Result<Scenario, ScenarioError> {
    let parsed: ScenarioFile = match deserialize_toml::<ScenarioFile>(src, file) {
        Ok(mut p) => {
            p.model = defaults::with_kind_defaults(src, p.model);
            p
        }
        Err(e) => {
            let in_model = e
                .diagnostics
                .first()
                .is_some_and(|d| d.path == "model" || d.path.starts_with("model."));
            if in_model {
                if let Some((path, e)) = model_structure_error(src) {
                    let message = one_line(&e.message);
                    return Err(ScenarioError::one(structure_diag(
                        src,
                        file,
                        path,
                        message,
                        None,
                        Some(e.kind),
                    )));
                }
            }
            return Err(e);
        }
    };
    let doc = DeTable::parse(src).ok();
    let mut issues = Vec::new();
    if let Some(doc) = &doc {
        check_numbers(doc, &mut issues);
    }
    issues.extend(check_run(&parsed.run));
    let sections = serde_json::json!({ "model": &parsed.model, "run": &parsed.run });
    for problem in experiments::validate(&parsed.model, &parsed.run, parsed.instruments.as_ref()) {
        let experiments::Problem {
            path,
            message,
            core,
        } = problem;
        let top = path.split(['.', '[']).next().unwrap_or("");
        let path = if ["scenario", "run", "model", "instruments", "output"].contains(&top) {
            path
        } else {
            join("model", &path)
        };
        let at_key = core
            .filter(|_| path == "model")
            .and_then(|e| core_issue(&sections, &parsed.model, &parsed.run, &e));
        issues.push(at_key.unwrap_or(Issue {
            path,
            message,
            allowed: None,
            effective: None,
        }));
    }
    // One message per key (the generic number checks come first).
    let mut seen = Vec::new();
    issues.retain(|i| {
        if seen.contains(&i.path) {
            false
        } else {
            seen.push(i.path.clone());
            true
        }
    });
    if !issues.is_empty() {
        let mut diagnostics: Vec<Diagnostic> = issues
            .iter()
            .map(|i| issue_to_diag(src, file, doc.as_ref(), i))
            .collect();
        diagnostics.sort_by_key(|d| (d.line, d.column));
        return Err(ScenarioError { diagnostics });
    }
    Ok(parsed.into_scenario(src, file))
}
