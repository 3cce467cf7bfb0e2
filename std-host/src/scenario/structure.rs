//! Stages 1 and 2 of the scenario check: the text is UTF-8 TOML, and its tables have the
//! schema's structure and types (serde's errors placed at the offending key, by the key path
//! and kind that [`probe`] gives as data).

use super::probe::{probe, ErrorKind, ProbeError};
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
            let message = one_line(inner.message());
            // The same document read again with errors as data; its kind applies if it met
            // the same error (same path, same text).
            let kind = toml::from_str::<toml::Table>(src)
                .ok()
                .and_then(|doc| probe::<T>(toml::Value::Table(doc)))
                .filter(|(p, e)| *p == path && one_line(&e.message) == message)
                .map(|(_, e)| e.kind);
            Err(ScenarioError::one(structure_diag(
                src,
                file,
                path,
                message,
                inner.span(),
                kind,
            )))
        }
    }
}

/// A structure or type error at `path` (as serde_path_to_error writes it) as a diagnostic,
/// placed by its `kind` where known: a missing key at its table, under the key's path; a
/// bad value at the value; anything else at the key.
pub(super) fn structure_diag(
    src: &str,
    file: &str,
    mut path: String,
    message: String,
    mut span: Option<Range<usize>>,
    kind: Option<ErrorKind>,
) -> Diagnostic {
    if path == "." || path == "?" {
        path.clear();
    }
    match kind {
        Some(ErrorKind::Missing(name)) => {
            if span.is_none() {
                span = locate(src, &path).map(|l| l.key.unwrap_or(l.value));
            }
            path = join(&path, name);
        }
        Some(ErrorKind::Value) if span.is_none() => {
            let names_a_value = DeTable::parse(src).ok().is_some_and(|doc| {
                value_at(&doc, &path)
                    .is_some_and(|v| !matches!(v.get_ref(), DeValue::Table(_) | DeValue::Array(_)))
            });
            if names_a_value {
                // At the value, as the parser itself reports a type error.
                span = locate(src, &path).map(|l| l.value);
            }
        }
        _ => {}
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

/// The first structure or type error inside `[model]` with its full key path and its kind,
/// found by deserializing the section as the parameter type its `kind` names. The tagged
/// [`ModelSection`] buffers the section before it reads it, so its errors only say `model`,
/// never the nested `[model.ring]` table. `None` if the section reads without error this
/// way or names no known kind.
pub(super) fn model_structure_error(src: &str) -> Option<(String, ProbeError)> {
    use ringnet_core::model::flume::RockfallParams;
    use ringnet_core::model::tensile::{RingTensileParams, RopeTensileParams};
    let doc: toml::Table = toml::from_str(src).ok()?;
    let mut model = doc.get("model")?.as_table()?.clone();
    let kind = model.remove("kind")?;
    let mut only = toml::Table::new();
    only.insert("model".into(), toml::Value::Table(model));
    let only = toml::Value::Table(only);
    // The names of the `ModelSection` variants (snake_case).
    match kind.as_str()? {
        "ring_tensile" => probe::<ModelOnly<RingTensileParams>>(only),
        "rope_tensile" => probe::<ModelOnly<RopeTensileParams>>(only),
        "rockfall" => probe::<ModelOnly<RockfallParams>>(only),
        "mesh_punch" => probe::<ModelOnly<ringnet_core::model::punch::PunchParams>>(only),
        "mesh_tensile" => probe::<ModelOnly<ringnet_core::model::mesh_rigs::MeshRigParams>>(only),
        "mesh_shear" => probe::<ModelOnly<ringnet_core::model::mesh_rigs::MeshShearParams>>(only),
        "small_flume" => {
            probe::<ModelOnly<ringnet_core::model::granular_flume::SmallFlumeParams>>(only)
        }
        _ => None,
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
            let (path, e) = model_structure_error(&src).unwrap_or_else(|| panic!("{kind}"));
            assert_eq!(path, "model.no_such_table", "{kind}: {e}");
            assert!(e.message.contains("no_such_table"), "{kind}: {e}");
        }
    }
}
