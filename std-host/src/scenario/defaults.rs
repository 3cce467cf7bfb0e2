//! The defaults a `[model]` section's nested tables start from: the model kind's own.
//!
//! Serde fills a key missing from a nested table (`[model.mesh]`) from the nested type's
//! `Default`, which need not be the kind's: the mesh rigs' specimen is 1 m square without a
//! selvedge, the panel type's default is the 3 m punch panel with one. Giving one key of
//! `[model.mesh]` in a `mesh_tensile` file would then bring back the panel's other values
//! unasked. So the file's `[model]` table is laid over the kind's default section, table by
//! table (a key given replaces the default; an array is replaced whole), and read again.

use crate::experiments::ModelSection;

/// The model section of `src` with every key it leaves out taken from its kind's defaults;
/// `model` (as serde read it) if the file has no `[model].kind` this module knows, or if the
/// defaults cannot be written as TOML.
pub(super) fn with_kind_defaults(src: &str, model: ModelSection) -> ModelSection {
    let Ok(doc) = toml::from_str::<toml::Table>(src) else {
        return model;
    };
    let Some(toml::Value::Table(given)) = doc.get("model") else {
        return model;
    };
    let Some(default) = given
        .get("kind")
        .and_then(|k| k.as_str())
        .and_then(ModelSection::default_for)
    else {
        return model;
    };
    let Ok(toml::Value::Table(mut merged)) = toml::Value::try_from(&default) else {
        return model;
    };
    lay_over(&mut merged, given);
    toml::Value::Table(merged).try_into().unwrap_or(model)
}

/// Lays `given` over `base`: tables merge key by key, anything else replaces.
fn lay_over(base: &mut toml::Table, given: &toml::Table) {
    for (key, value) in given {
        match (base.get_mut(key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(g)) => lay_over(b, g),
            _ => {
                base.insert(key.clone(), value.clone());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ringnet_core::model::mesh_rigs::MeshRigParams;

    fn model_of(src: &str) -> ModelSection {
        let doc: toml::Table = toml::from_str(src).unwrap();
        let plain: ModelSection = doc["model"].clone().try_into().unwrap();
        with_kind_defaults(src, plain)
    }

    #[test]
    fn a_nested_table_keeps_the_kinds_other_defaults() {
        let ModelSection::MeshTensile(p) =
            model_of("[model]\nkind = \"mesh_tensile\"\n[model.mesh]\nwire_diameter_m = 0.003\n")
        else {
            panic!("not mesh_tensile")
        };
        let rig = MeshRigParams::default();
        assert_eq!(p.mesh.wire_diameter_m, 0.003);
        // The rig's specimen, not the punch panel (3 m, with a selvedge).
        assert_eq!(p.mesh.length_m, rig.mesh.length_m);
        assert_eq!(p.mesh.width_m, rig.mesh.width_m);
        assert!(!p.mesh.selvedge);
    }

    #[test]
    fn keys_given_win_and_arrays_are_replaced_whole() {
        let src =
            "[model]\nkind = \"mesh_tensile\"\npull_m = 0.02\n[model.mesh]\nselvedge = true\n";
        let ModelSection::MeshTensile(p) = model_of(src) else {
            panic!("not mesh_tensile")
        };
        assert_eq!(p.pull_m, 0.02);
        assert!(p.mesh.selvedge);
        let mut base: toml::Table = toml::from_str("a = [1, 2, 3]\n[t]\nx = 1\ny = 2\n").unwrap();
        let given: toml::Table = toml::from_str("a = [4]\n[t]\ny = 5\n").unwrap();
        lay_over(&mut base, &given);
        let want: toml::Table = toml::from_str("a = [4]\n[t]\nx = 1\ny = 5\n").unwrap();
        assert_eq!(base, want);
    }

    /// Every shipped scenario reads as it did before the kinds' defaults were laid under
    /// it (its nested tables give what differs from their types' defaults already).
    #[test]
    fn the_shipped_scenarios_read_as_before() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/scenarios");
        let mut seen = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                let src = std::fs::read_to_string(&path).unwrap();
                let doc: toml::Table = toml::from_str(&src).unwrap();
                let plain: ModelSection = doc["model"].clone().try_into().unwrap();
                assert_eq!(model_of(&src), plain, "{}", path.display());
                seen += 1;
            }
        }
        assert!(seen >= 10, "only {seen} scenarios in {}", dir.display());
    }
}
