//! Stages 1 and 2 of the scenario check: the text is UTF-8 TOML, and its tables have the
//! schema's structure and types (serde's errors placed at the offending key).

use super::*;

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
pub(super) fn structure_diag(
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
pub(super) struct ModelOnly<T> {
    #[allow(dead_code)] // read only for its errors
    model: T,
}

/// The first structure or type error inside `[model]` with its full key path, found by
/// deserializing the section as the parameter type its `kind` names. The tagged
/// [`ModelSection`] buffers the section before it reads it, so its errors only say `model`
/// (and the key named in the message, if any), never the nested `[model.ring]` table.
/// `None` if the section reads without error this way or names no known kind.
pub(super) fn model_structure_error(src: &str) -> Option<(String, String)> {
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
        "mesh_punch" => probe::<ringnet_core::model::punch::PunchParams>(only),
        "mesh_tensile" => probe::<ringnet_core::model::mesh_rigs::MeshRigParams>(only),
        "mesh_shear" => probe::<ringnet_core::model::mesh_rigs::MeshShearParams>(only),
        "small_flume" => probe::<ringnet_core::model::granular_flume::SmallFlumeParams>(only),
        _ => None,
    }
}

/// For an `invalid type: string "x", expected ...` error reported at a table (`path`), the
/// key below it whose value is the quoted one, if exactly one matches: (key path, key span).
/// This reads serde's text, which has no typed form of the value it quotes; it finds only
/// where to point, and the message shown stays serde's own.
pub(super) fn find_quoted_value(
    src: &str,
    path: &str,
    message: &str,
) -> Option<(String, Range<usize>)> {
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

pub(super) fn one_line(s: &str) -> String {
    s.trim().replace('\n', "; ")
}

pub(super) fn join(a: &str, b: &str) -> String {
    if a.is_empty() {
        b.to_string()
    } else {
        format!("{a}.{b}")
    }
}

#[cfg(test)]
mod tests {
    use super::model_structure_error;
    use crate::experiments::ModelSection;

    /// Every kind `[model]` knows is read again as its parameter type, so that a structure
    /// error keeps its key path (here an unknown table, `model.no_such_table`).
    #[test]
    fn every_kind_reports_a_nested_key_at_its_path() {
        for kind in [
            "ring_tensile",
            "rope_tensile",
            "rockfall",
            "mesh_punch",
            "mesh_tensile",
            "mesh_shear",
            "small_flume",
        ] {
            assert!(ModelSection::default_for(kind).is_some(), "{kind}");
            let src = format!("[model]\nkind = \"{kind}\"\n[model.no_such_table]\nx = 1\n");
            let (path, message) = model_structure_error(&src).unwrap_or_else(|| panic!("{kind}"));
            assert_eq!(path, "model.no_such_table", "{kind}: {message}");
            assert!(message.contains("no_such_table"), "{kind}: {message}");
        }
    }
}
