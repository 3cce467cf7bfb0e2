//! Stage 3 of the scenario check: every value in its range, with the fix named (numbers
//! written as text, the run settings, the core's parameter checks mapped to key paths).

use super::*;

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

pub(super) fn parse_float_text(s: &str) -> Option<f64> {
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
pub(super) fn check_numbers(doc: &Spanned<DeTable<'_>>, issues: &mut Vec<Issue>) {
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

/// A core error about the model section as an issue at the key it is about, or `None` for
/// errors that name no key of the file. The core names a model parameter by its key path in
/// the model section (`boulder.diameter_m`, `net.rows`: the issue is at `model.<name>`); a
/// parameter the world checks itself (`dt`, `global_damping`), or one this kind spells
/// differently, is at the key [`ModelSection::core_key`] gives; a time step above the
/// critical one is at `run.dt_s`. Names are looked up as they are, never taken apart.
/// `sections`: `{"model": ..., "run": ...}` as serde writes them, defaults included; the
/// key's value is kept if it is a number, string or boolean (shown for a key that is not in
/// the file). The message is the core's constraint with its value (the key is the
/// diagnostic's).
pub(super) fn core_issue(
    sections: &serde_json::Value,
    model: &ModelSection,
    run: &RunSettings,
    error: &ringnet_core::Error,
) -> Option<Issue> {
    let (path, message) = match *error {
        ringnet_core::Error::TimeStepTooLarge { .. } => ("run.dt_s".to_string(), error.to_string()),
        ringnet_core::Error::InvalidParameter {
            name,
            value,
            constraint,
        } => {
            let path = model
                .core_key(name, run)
                .map_or_else(|| join("model", name), String::from);
            // As the core writes it: an exponent for huge or tiny values.
            let a = value.abs();
            let value = if a >= 1e16 || (a < 1e-6 && a > 0.0) {
                format!("{value:e}")
            } else {
                format!("{value}")
            };
            (path, format!("invalid value {value}: {constraint}"))
        }
        _ => return None,
    };
    // (`null`: a non-finite number, or `run.dt_s` left out.)
    let value = path.split('.').try_fold(sections, |v, key| v.get(key));
    if value.is_none() && matches!(error, ringnet_core::Error::InvalidParameter { .. }) {
        // No key of the scenario (a world-level name such as `material.young`): the issue
        // stays at `model`, with the core's whole message.
        return None;
    }
    let effective = match value {
        Some(serde_json::Value::Number(n)) => Some(n.to_string()),
        Some(serde_json::Value::String(s)) => Some(format!("{s:?}")),
        Some(serde_json::Value::Bool(b)) => Some(b.to_string()),
        _ => None,
    };
    Some(Issue {
        path,
        message,
        allowed: None,
        effective,
    })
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

pub(super) fn issue_to_diag(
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
    if let Some(g) = got {
        extra.push(format!("got {g}"));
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
