//! Scenario files: TOML → validated settings, with errors that point at the file, line and
//! column, name the key path, show the bad value and say what is allowed.
//!
//! ```toml
//! [scenario]              # name, description
//! [run]                   # experiments::RunSettings: dt_s, dt_safety, duration_s, ...
//! [model]                 # experiments::ModelSection, selected by `kind = "..."`
//! [instruments]           # optional, passed through as a TOML table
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

use crate::experiments::{self, ModelSection, RunSettings};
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
    instruments: Option<toml::Table>,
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
    /// `[instruments]`, as written (the instrument stream writer interprets it).
    pub instruments: Option<toml::Table>,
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

// ---------------------------------------------------------------------------------------
// Positions

/// 1-based (line, column) of byte `offset` in `src` (clamped to the text).
pub fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let bytes = src.as_bytes();
    let off = offset.min(bytes.len());
    let line_start = bytes[..off]
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |p| p + 1);
    let line = bytes[..off].iter().filter(|&&b| b == b'\n').count() + 1;
    let col = String::from_utf8_lossy(&bytes[line_start..off])
        .chars()
        .count()
        + 1;
    (line, col)
}

/// The text of 1-based line `line`, shortened to 120 characters.
fn line_text(src: &str, line: usize) -> Option<String> {
    let l = src.lines().nth(line.checked_sub(1)?)?;
    let l = l.trim_end();
    if l.is_empty() {
        return None;
    }
    let mut s: String = l.chars().take(120).collect();
    if l.chars().count() > 120 {
        s.push('…');
    }
    Some(s)
}

/// One step of a key path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Segment {
    /// A table key.
    Key(String),
    /// An array index.
    Index(usize),
}

/// Splits `a.b[2].c` into segments (keys with dots or brackets inside quotes are not
/// supported).
pub fn split_path(path: &str) -> Vec<Segment> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let mut rest = part;
        let key_end = rest.find('[').unwrap_or(rest.len());
        if key_end > 0 {
            out.push(Segment::Key(rest[..key_end].to_string()));
        }
        rest = &rest[key_end..];
        while let Some(stripped) = rest.strip_prefix('[') {
            let close = stripped.find(']').unwrap_or(stripped.len());
            if let Ok(i) = stripped[..close].parse() {
                out.push(Segment::Index(i));
            }
            rest = stripped.get(close + 1..).unwrap_or("");
        }
    }
    out
}

/// Where a key path is in a document.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Located {
    /// The key's bytes (absent for array elements).
    pub key: Option<Range<usize>>,
    /// The value's bytes.
    pub value: Range<usize>,
}

/// The value at a key path and its key's span.
fn lookup<'a, 'i>(
    doc: &'a Spanned<DeTable<'i>>,
    path: &str,
) -> Option<(Option<Range<usize>>, &'a Spanned<DeValue<'i>>)> {
    let mut key = None;
    let mut cur: Option<&'a Spanned<DeValue<'i>>> = None;
    for seg in split_path(path) {
        let table = match cur {
            None => Some(doc.get_ref()),
            Some(v) => v.get_ref().as_table(),
        };
        let next = match seg {
            Segment::Key(k) => {
                let (ks, v) = table?.iter().find(|(ks, _)| ks.get_ref() == &k)?;
                key = Some(ks.span());
                v
            }
            Segment::Index(n) => {
                key = None;
                cur?.get_ref().as_array()?.get(n)?
            }
        };
        cur = Some(next);
    }
    Some((key, cur?))
}

fn value_at<'a, 'i>(doc: &'a Spanned<DeTable<'i>>, path: &str) -> Option<&'a Spanned<DeValue<'i>>> {
    lookup(doc, path).map(|(_, v)| v)
}

fn locate_in(doc: &Spanned<DeTable<'_>>, path: &str) -> Option<Located> {
    let (key, v) = lookup(doc, path)?;
    Some(Located {
        key,
        value: v.span(),
    })
}

/// Looks a key path up in the TOML text `src`.
pub fn locate(src: &str, path: &str) -> Option<Located> {
    let doc = DeTable::parse(src).ok()?;
    locate_in(&doc, path)
}

/// Best guess of the key path at a byte offset, from the text alone (for syntax errors,
/// where there is no parsed document): the enclosing `[table]` header and the key on the line.
fn path_at_offset(src: &str, offset: usize) -> String {
    let (line, _) = line_col(src, offset);
    let mut header = String::new();
    let mut on_line = None;
    for (i, l) in src.lines().enumerate() {
        let t = l.trim();
        let is_line = i + 1 == line;
        if let Some(h) = t.strip_prefix('[') {
            let h = h.trim_start_matches('[');
            if let Some(end) = h.find(']') {
                header = h[..end].trim().replace(' ', "");
                if is_line {
                    on_line = Some(header.clone());
                }
            } else if is_line {
                // An unclosed header: its name up to the first space.
                let name = h.split_whitespace().next().unwrap_or("");
                if !name.is_empty() {
                    on_line = Some(name.to_string());
                }
            }
        } else if is_line {
            if let Some(eq) = t.find('=') {
                let k = t[..eq].trim();
                let ok = !k.is_empty()
                    && k.chars()
                        .all(|c| c.is_alphanumeric() || "_-.\"' ".contains(c));
                if ok {
                    let k = k.replace(['"', '\'', ' '], "");
                    on_line = Some(if header.is_empty() {
                        k
                    } else {
                        format!("{header}.{k}")
                    });
                }
            }
        }
        if is_line {
            break;
        }
    }
    match on_line.filter(|p| !p.is_empty()) {
        Some(p) => p,
        None if !header.is_empty() => header,
        None => "(document)".into(),
    }
}

fn diag_at(src: &str, file: &str, offset: usize, path: String, message: String) -> Diagnostic {
    let (line, column) = line_col(src, offset);
    Diagnostic {
        file: file.to_string(),
        line,
        column,
        path,
        message,
        snippet: line_text(src, line),
    }
}

// ---------------------------------------------------------------------------------------
// Stages 1 and 2: syntax, structure, types

/// Checks that `bytes` are UTF-8 text; the error points at the first bad byte.
pub fn text_of<'a>(bytes: &'a [u8], file: &str) -> Result<&'a str, ScenarioError> {
    std::str::from_utf8(bytes).map_err(|e| {
        let good = e.valid_up_to();
        // Positions are counted in the valid prefix.
        let prefix = std::str::from_utf8(&bytes[..good]).unwrap_or("");
        let bad = bytes.get(good).copied().unwrap_or(0);
        ScenarioError::one(diag_at(
            prefix,
            file,
            good,
            path_at_offset(prefix, good),
            format!(
                "the file is not UTF-8 text (byte 0x{bad:02x}); allowed: a UTF-8 TOML document"
            ),
        ))
    })
}

/// Deserializes TOML text into `T`, reporting syntax, structure and type errors with file,
/// line, column and key path.
pub fn deserialize_toml<T: DeserializeOwned>(src: &str, file: &str) -> Result<T, ScenarioError> {
    let de = match toml::Deserializer::parse(src) {
        Ok(de) => de,
        Err(e) => {
            let off = e.span().map_or(0, |s| s.start);
            return Err(ScenarioError::one(diag_at(
                src,
                file,
                off,
                path_at_offset(src, off),
                format!("TOML syntax: {}", one_line(e.message())),
            )));
        }
    };
    match serde_path_to_error::deserialize::<_, T>(de) {
        Ok(v) => Ok(v),
        Err(e) => {
            let path = e.path().to_string();
            let inner = e.into_inner();
            Err(ScenarioError::one(structure_diag(
                src,
                file,
                path,
                one_line(inner.message()),
                inner.span(),
            )))
        }
    }
}

/// A structure or type error at `path` (as serde_path_to_error writes it) as a diagnostic:
/// points at the named key where the message names one below `path`.
fn structure_diag(
    src: &str,
    file: &str,
    mut path: String,
    message: String,
    mut span: Option<Range<usize>>,
) -> Diagnostic {
    if path == "." || path == "?" {
        path.clear();
    }
    // Errors from inside buffered values (internally tagged enums such as `[model]`)
    // stop at the enclosing key; look the named key up to point at it.
    for prefix in ["unknown field `", "missing field `"] {
        if let Some(rest) = message.strip_prefix(prefix) {
            if let Some(name) = rest.split('`').next() {
                let p = join(&path, name);
                if let Some(loc) = locate(src, &p) {
                    span = Some(loc.key.unwrap_or(loc.value));
                    path = p;
                } else if prefix.starts_with("missing") {
                    if span.is_none() {
                        span = locate(src, &path).map(|l| l.key.unwrap_or(l.value));
                    }
                    path = p;
                }
            }
        }
    }
    // Same for a bad value inside such a section: find the one value below `path`
    // that the message quotes.
    let names_a_value = || {
        DeTable::parse(src).ok().is_some_and(|doc| {
            value_at(&doc, &path)
                .is_some_and(|v| !matches!(v.get_ref(), DeValue::Table(_) | DeValue::Array(_)))
        })
    };
    if message.starts_with("invalid type: ") || message.starts_with("invalid value: ") {
        if names_a_value() {
            // At the value, as the parser itself reports a type error.
            if span.is_none() {
                span = locate(src, &path).map(|l| l.value);
            }
        } else if let Some((p, s)) = find_quoted_value(src, &path, &message) {
            path = p;
            span = Some(s);
        }
    }
    if span.is_none() {
        span = locate(src, &path).map(|l| l.key.unwrap_or(l.value));
    }
    if path.is_empty() {
        path = "(document)".into();
    }
    diag_at(src, file, span.map_or(0, |s| s.start), path, message)
}

/// `[model]` read with serde_path_to_error: the section's content.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelOnly<T> {
    #[allow(dead_code)] // read only for its errors
    model: T,
}

/// The first structure or type error inside `[model]` with its full key path, found by
/// deserializing the section as the parameter type its `kind` names. The tagged
/// [`ModelSection`] buffers the section before it reads it, so its errors only say `model`
/// (and the key named in the message, if any), never the nested `[model.ring]` table.
/// `None` if the section reads without error this way or names no known kind.
fn model_structure_error(src: &str) -> Option<(String, String)> {
    use ringnet_core::model::flume::RockfallParams;
    use ringnet_core::model::tensile::{RingTensileParams, RopeTensileParams};
    fn probe<T: DeserializeOwned>(doc: toml::Table) -> Option<(String, String)> {
        match serde_path_to_error::deserialize::<_, ModelOnly<T>>(doc) {
            Ok(_) => None,
            Err(e) => {
                let path = e.path().to_string();
                Some((path, one_line(e.into_inner().message())))
            }
        }
    }
    let doc: toml::Table = toml::from_str(src).ok()?;
    let mut model = doc.get("model")?.as_table()?.clone();
    let kind = model.remove("kind")?;
    let mut only = toml::Table::new();
    only.insert("model".into(), toml::Value::Table(model));
    // The names of the `ModelSection` variants (snake_case).
    match kind.as_str()? {
        "ring_tensile" => probe::<RingTensileParams>(only),
        "rope_tensile" => probe::<RopeTensileParams>(only),
        "rockfall" => probe::<RockfallParams>(only),
        _ => None,
    }
}

/// For an `invalid type: string "x", expected ...` error reported at a table (`path`), the
/// key below it whose value is the quoted one, if exactly one matches: (key path, key span).
fn find_quoted_value(src: &str, path: &str, message: &str) -> Option<(String, Range<usize>)> {
    let doc = DeTable::parse(src).ok()?;
    let body = message.split_once(": ")?.1;
    let got = body.rsplit_once(", expected").map_or(body, |(g, _)| g);
    let (kind, lit) = got.split_once(' ')?;
    let lit = lit.trim_matches('`');
    let matches = |v: &DeValue<'_>| -> bool {
        match (kind, v) {
            ("string", DeValue::String(s)) => lit.trim_matches('"') == s.as_ref(),
            ("integer", DeValue::Integer(i)) => {
                let lit = lit.split(' ').next().unwrap_or("");
                i.as_str().replace('_', "") == lit
            }
            ("floating", DeValue::Float(f)) => {
                let lit = lit.strip_prefix("point ").unwrap_or(lit).trim_matches('`');
                parse_float_text(f.as_str()) == lit.parse::<f64>().ok()
            }
            ("boolean", DeValue::Boolean(b)) => lit == b.to_string(),
            _ => false,
        }
    };
    fn walk<'a>(
        path: &str,
        key: Option<Range<usize>>,
        v: &'a Spanned<DeValue<'a>>,
        matches: &dyn Fn(&DeValue<'_>) -> bool,
        found: &mut Vec<(String, Range<usize>)>,
    ) {
        match v.get_ref() {
            DeValue::Table(t) => {
                for (k, v) in t.iter() {
                    walk(&join(path, k.get_ref()), Some(k.span()), v, matches, found);
                }
            }
            DeValue::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    walk(&format!("{path}[{i}]"), None, v, matches, found);
                }
            }
            other => {
                if matches(other) {
                    found.push((path.to_string(), key.unwrap_or(v.span())));
                }
            }
        }
    }
    let mut found = Vec::new();
    if path.is_empty() {
        for (k, v) in doc.get_ref().iter() {
            walk(k.get_ref(), Some(k.span()), v, &matches, &mut found);
        }
    } else {
        walk(path, None, value_at(&doc, path)?, &matches, &mut found);
    }
    if found.len() == 1 {
        found.pop()
    } else {
        None
    }
}

fn one_line(s: &str) -> String {
    s.trim().replace('\n', "; ")
}

fn join(a: &str, b: &str) -> String {
    if a.is_empty() {
        b.to_string()
    } else {
        format!("{a}.{b}")
    }
}

// ---------------------------------------------------------------------------------------
// Stage 3: values

/// A value problem found after parsing.
#[derive(Clone, Debug, PartialEq)]
pub struct Issue {
    /// Key path from the document root.
    pub path: String,
    /// What is wrong.
    pub message: String,
    /// What is allowed, if it can be said briefly.
    pub allowed: Option<String>,
    /// The value used when the key is not in the file (a default), for the message.
    pub effective: Option<String>,
}

impl Issue {
    fn new(path: &str, message: &str, allowed: &str, effective: f64) -> Self {
        Issue {
            path: path.into(),
            message: message.into(),
            allowed: Some(allowed.into()),
            effective: Some(format!("{effective:?}")),
        }
    }
}

/// Words that mark a key as a size, count or other quantity that cannot be negative.
pub const SIZE_WORDS: &[&str] = &[
    "diameter",
    "radius",
    "length",
    "width",
    "height",
    "thickness",
    "mass",
    "density",
    "pitch",
    "spacing",
    "count",
    "capacity",
    "size",
];

fn parse_float_text(s: &str) -> Option<f64> {
    let t: String = s.chars().filter(|&c| c != '_').collect();
    match t.trim_start_matches(['+', '-']) {
        "nan" => Some(f64::NAN),
        "inf" => Some(if t.starts_with('-') {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        }),
        _ => t.parse().ok(),
    }
}

/// Checks every number in the document: no NaN or infinity anywhere, no negative value under
/// a key whose last word names a size ([`SIZE_WORDS`]).
fn check_numbers(doc: &Spanned<DeTable<'_>>, issues: &mut Vec<Issue>) {
    fn walk(path: &str, last_key: &str, v: &DeValue<'_>, issues: &mut Vec<Issue>) {
        let number = match v {
            DeValue::Float(f) => parse_float_text(f.as_str()),
            DeValue::Integer(i) => i64::from_str_radix(&i.as_str().replace('_', ""), i.radix())
                .ok()
                .map(|x| x as f64),
            DeValue::Table(t) => {
                for (k, v) in t.iter() {
                    walk(&join(path, k.get_ref()), k.get_ref(), v.get_ref(), issues);
                }
                return;
            }
            DeValue::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    walk(&format!("{path}[{i}]"), last_key, v.get_ref(), issues);
                }
                return;
            }
            _ => None,
        };
        let Some(x) = number else { return };
        if !x.is_finite() {
            issues.push(Issue {
                path: path.into(),
                message: "not a finite number".into(),
                allowed: Some("finite numbers (no nan or inf)".into()),
                effective: None,
            });
        } else if x < 0.0 {
            let lk = last_key.to_ascii_lowercase();
            if SIZE_WORDS.iter().any(|w| lk.contains(w)) {
                issues.push(Issue {
                    path: path.into(),
                    message: "a size or count cannot be negative".into(),
                    allowed: Some("≥ 0".into()),
                    effective: None,
                });
            }
        }
    }
    for (k, v) in doc.get_ref().iter() {
        walk(k.get_ref(), k.get_ref(), v.get_ref(), issues);
    }
}

/// The key a core error about the model section is about. The core names a parameter by its
/// path in the model section (`parameter `boulder.diameter_m` has an invalid value 0`),
/// sometimes with a remark in parentheses, or two names for one check (`net.rows/columns`,
/// `pull_speed_mps / bar_radius_m`; then the one whose value is the reported one); a name
/// that is no model key may be a `[run]` key (`dt_safety`), a name may lack the key's unit
/// (`global_damping` for `global_damping_per_s`), and a time step above the
/// critical one is `run.dt_s`. `sections`: `{"model": ..., "run": ...}` as serde writes
/// them, defaults included. Returns the key path (`model.<name>` for the longest leading part
/// of the name that is a key) and the key's value if it is a number, string or boolean
/// (shown for a key that is not in the file).
fn core_parameter_path(
    sections: &serde_json::Value,
    message: &str,
) -> Option<(String, Option<String>)> {
    if message.starts_with("time step dt = ") {
        let dt = sections["run"]["dt_s"].as_f64().map(|v| format!("{v:?}"));
        return Some(("run.dt_s".into(), dt));
    }
    let (_, rest) = message.split_once("parameter `")?;
    let (name, rest) = rest.split_once('`')?;
    let reported: Option<f64> = rest
        .strip_prefix(" has an invalid value ")
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse().ok());
    let name = name.split(" (").next().unwrap_or(name);
    let mut names: Vec<String> = Vec::new();
    for (i, n) in name.split('/').map(str::trim).enumerate() {
        let n = n.split([' ', ',']).next().unwrap_or("");
        match (i, names.first().and_then(|f| f.rsplit_once('.'))) {
            // `net.rows/columns`: the second name is a sibling of the first.
            (1.., Some((parent, _))) if !n.contains('.') => names.push(format!("{parent}.{n}")),
            _ => names.push(n.to_string()),
        }
    }
    let resolve = |section: &str, name: &str| -> Option<(String, &serde_json::Value)> {
        let mut cur = sections.get(section)?;
        let mut path = section.to_string();
        for key in name.split('.').filter(|k| !k.is_empty()) {
            // The core's name may lack the unit (`global_damping` for `global_damping_per_s`).
            let unit = format!("{key}_");
            let found = cur.get(key).map(|v| (key.to_string(), v)).or_else(|| {
                let mut with_unit = cur
                    .as_object()?
                    .iter()
                    .filter(|(k, _)| k.starts_with(&unit));
                match (with_unit.next(), with_unit.next()) {
                    (Some((k, v)), None) => Some((k.clone(), v)),
                    _ => None,
                }
            });
            match found {
                Some((k, v)) => {
                    cur = v;
                    path = join(&path, &k);
                }
                None => break,
            }
        }
        (path != section).then_some((path, cur))
    };
    let mut found: Vec<(String, &serde_json::Value)> =
        names.iter().filter_map(|n| resolve("model", n)).collect();
    if found.is_empty() {
        found = names.iter().filter_map(|n| resolve("run", n)).collect();
    }
    let (path, value) = found
        .iter()
        .find(|(_, v)| reported.is_some() && v.as_f64() == reported)
        .or(found.first())?
        .clone();
    let value = match value {
        serde_json::Value::Number(n) => Some(n.to_string()),
        serde_json::Value::String(s) => Some(format!("{s:?}")),
        serde_json::Value::Bool(b) => Some(b.to_string()),
        _ => None,
    };
    Some((path, value))
}

/// Most output rows one run may plan (`duration_s / output_interval_s`).
pub const MAX_ROWS: f64 = 1e7;
/// Most ParaView frames one run may plan.
pub const MAX_FRAMES: f64 = 1e5;
/// Most time steps one run may plan with a fixed `dt_s`.
pub const MAX_STEPS: f64 = 1e12;
/// Longest simulated time, s.
pub const MAX_DURATION_S: f64 = 1e6;

/// Checks the `[run]` settings.
pub fn check_run(run: &RunSettings) -> Vec<Issue> {
    let mut v = Vec::new();
    let pos = |x: f64| x.is_finite() && x > 0.0;
    let d = run.duration_s;
    let d_ok = pos(d) && d <= MAX_DURATION_S;
    if !d_ok {
        v.push(Issue::new(
            "run.duration_s",
            "must be positive and not absurdly long",
            &format!("0 < duration_s ≤ {MAX_DURATION_S:e} s"),
            d,
        ));
    }
    if let Some(dt) = run.dt_s {
        if !pos(dt) {
            v.push(Issue::new(
                "run.dt_s",
                "must be a positive time step",
                "dt_s > 0 s, or leave it out for an automatic step",
                dt,
            ));
        } else if d_ok && (dt > d || d / dt > MAX_STEPS) {
            v.push(Issue::new(
                "run.dt_s",
                "gives an unreasonable step count for duration_s",
                &format!("duration_s / {MAX_STEPS:e} ≤ dt_s ≤ duration_s"),
                dt,
            ));
        }
    }
    if !(pos(run.dt_safety) && run.dt_safety <= 1.0) {
        v.push(Issue::new(
            "run.dt_safety",
            "must be a fraction of the critical step",
            "0 < dt_safety ≤ 1",
            run.dt_safety,
        ));
    }
    let oi = run.output_interval_s;
    if !pos(oi) {
        v.push(Issue::new(
            "run.output_interval_s",
            "must be a positive interval",
            "0 < output_interval_s ≤ duration_s",
            oi,
        ));
    } else if d_ok && (oi > d || d / oi > MAX_ROWS) {
        v.push(Issue::new(
            "run.output_interval_s",
            if oi > d {
                "is longer than duration_s"
            } else {
                "gives too many output rows"
            },
            &format!("duration_s / {MAX_ROWS:e} ≤ output_interval_s ≤ duration_s"),
            oi,
        ));
    }
    if let Some(fi) = run.frame_interval_s {
        if !pos(fi) {
            v.push(Issue::new(
                "run.frame_interval_s",
                "must be a positive interval",
                "0 < frame_interval_s ≤ duration_s, or leave it out for no frames",
                fi,
            ));
        } else if d_ok && (fi > d || d / fi > MAX_FRAMES) {
            v.push(Issue::new(
                "run.frame_interval_s",
                if fi > d {
                    "is longer than duration_s"
                } else {
                    "gives too many frames"
                },
                &format!("duration_s / {MAX_FRAMES:e} ≤ frame_interval_s ≤ duration_s"),
                fi,
            ));
        }
    }
    v
}

fn issue_to_diag(
    src: &str,
    file: &str,
    doc: Option<&Spanned<DeTable<'_>>>,
    issue: &Issue,
) -> Diagnostic {
    // Point at the key if it is in the file, else at the nearest enclosing table.
    let mut found = None;
    let mut p = issue.path.as_str();
    let mut exact = true;
    if let Some(doc) = doc {
        loop {
            if let Some(l) = locate_in(doc, p) {
                found = Some(l);
                break;
            }
            exact = false;
            match p.rfind(['.', '[']) {
                Some(i) => p = &p[..i],
                None => break,
            }
        }
    }
    // A table's text is its header (or all of it): no use as "got".
    let is_table = |p: &str| {
        doc.and_then(|d| value_at(d, p))
            .is_some_and(|v| match v.get_ref() {
                DeValue::Table(_) => true,
                DeValue::Array(a) => a.iter().any(|x| matches!(x.get_ref(), DeValue::Table(_))),
                _ => false,
            })
    };
    let got = match (&found, exact) {
        (Some(_), true) if is_table(&issue.path) => None,
        (Some(l), true) => src.get(l.value.clone()).map(one_line),
        _ => issue.effective.as_ref().map(|e| format!("{e} (default)")),
    };
    let mut msg = issue.message.clone();
    let mut extra = Vec::new();
    if !msg.contains("got ") {
        if let Some(g) = got {
            extra.push(format!("got {g}"));
        }
    }
    if let Some(a) = &issue.allowed {
        extra.push(format!("allowed: {a}"));
    }
    if !extra.is_empty() {
        msg = format!("{msg} ({})", extra.join("; "));
    }
    let off = found.map_or(0, |l| l.key.unwrap_or(l.value).start);
    diag_at(src, file, off, issue.path.clone(), msg)
}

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

/// Checks a scenario given as text (`file` names it in messages).
pub fn parse_str(src: &str, file: &str) -> Result<Scenario, ScenarioError> {
    let parsed: ScenarioFile = match deserialize_toml(src, file) {
        Ok(p) => p,
        Err(e) => {
            let in_model = e
                .diagnostics
                .first()
                .is_some_and(|d| d.path == "model" || d.path.starts_with("model."));
            if in_model {
                if let Some((path, message)) = model_structure_error(src) {
                    return Err(ScenarioError::one(structure_diag(
                        src, file, path, message, None,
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
    for (path, message) in
        experiments::validate(&parsed.model, &parsed.run, parsed.instruments.as_ref())
    {
        let top = path.split(['.', '[']).next().unwrap_or("");
        let mut path = if ["scenario", "run", "model", "instruments", "output"].contains(&top) {
            path
        } else {
            join("model", &path)
        };
        let mut effective = None;
        if path == "model" {
            if let Some((p, v)) = core_parameter_path(&sections, &message) {
                path = p;
                effective = v;
            }
        }
        issues.push(Issue {
            path,
            message,
            allowed: None,
            effective,
        });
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
    Ok(Scenario {
        meta: parsed.scenario,
        run: parsed.run,
        model: parsed.model,
        instruments: parsed.instruments,
        output: parsed.output,
        source: src.to_string(),
        file: file.to_string(),
    })
}
