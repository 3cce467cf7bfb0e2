//! Scenario file errors: every broken file in `tests/broken/` gives an error (never a panic)
//! that names the file, the line and the key path; randomly damaged copies of a valid
//! scenario never panic.

use ringnet::experiments::ModelSection;
use ringnet::scenario::{self, ScenarioError};
use ringnet_core::model::tensile::{RingGroup, RingTensileParams};
use ringnet_core::model::RingParams;
use std::path::{Path, PathBuf};

fn dir(sub: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join(sub)
}

fn load_err(name: &str) -> ScenarioError {
    let path = dir("broken").join(name);
    match scenario::load(&path) {
        Ok(_) => panic!("{name} was accepted"),
        Err(e) => e,
    }
}

/// (file, key path the first error must name, its line, words its message must contain).
const CASES: &[(&str, &str, usize, &[&str])] = &[
    (
        "unknown_key_run.toml",
        "run.duraton_s",
        9,
        &["unknown field", "duration_s"],
    ),
    (
        "unknown_key_model.toml",
        "model.pull_sped_mps",
        15,
        &["unknown field", "pull_speed_mps"],
    ),
    (
        "unknown_section.toml",
        "outputs",
        20,
        &["unknown field", "output"],
    ),
    (
        "output_unknown_key.toml",
        "output.pdf",
        22,
        &["unknown field", "plots"],
    ),
    (
        "wrong_type.toml",
        "run.duration_s",
        8,
        &["invalid type", "\"ten\"", "f64"],
    ),
    (
        "wrong_type_model.toml",
        "model.pull_speed_mps",
        14,
        &["invalid type", "\"fast\""],
    ),
    (
        "output_wrong_type.toml",
        "output.plots",
        21,
        &["invalid type", "boolean"],
    ),
    ("nan.toml", "run.duration_s", 8, &["finite", "got nan"]),
    ("inf.toml", "run.dt_s", 7, &["finite", "got inf"]),
    (
        "instruments_unknown_key.toml",
        "instruments.transducers.capcity_n",
        19,
        &["unknown field `capcity_n`", "capacity_n"],
    ),
    (
        "negative_size.toml",
        "instruments.transducers.capacity_n",
        19,
        &["negative", "got -2.5", "allowed"],
    ),
    (
        "negative_duration.toml",
        "run.duration_s",
        8,
        &["got -0.01", "allowed"],
    ),
    ("zero_dt.toml", "run.dt_s", 7, &["got 0.0", "allowed"]),
    (
        "interval_too_long.toml",
        "run.output_interval_s",
        9,
        &["longer than duration_s", "got 0.5"],
    ),
    (
        "dt_safety_range.toml",
        "run.dt_safety",
        9,
        &["got 1.5", "0 < dt_safety ≤ 1"],
    ),
    (
        "huge_number.toml",
        "run.duration_s",
        8,
        &["got 1e300", "allowed"],
    ),
    ("tiny_dt.toml", "run.dt_s", 7, &["got 1e-300", "step count"]),
    (
        "huge_integer.toml",
        "model.kind",
        13,
        &["12345678901234567890123"],
    ),
    (
        "unknown_kind.toml",
        "model.kind",
        13,
        &["unknown variant", "rockfal", "ring_tensile"],
    ),
    (
        "duplicate_key.toml",
        "run.duration_s",
        9,
        &["duplicate key"],
    ),
    ("missing_key.toml", "run.duration_s", 6, &["missing field"]),
    ("missing_section.toml", "run", 1, &["missing field `run`"]),
    ("empty.toml", "scenario", 1, &["missing field `scenario`"]),
    ("truncated.toml", "run", 1, &["missing field `run`"]),
    (
        "unterminated_string.toml",
        "scenario.name",
        3,
        &["TOML syntax"],
    ),
    ("bad_header.toml", "model", 12, &["TOML syntax"]),
    ("garbage_bytes.toml", "scenario", 3, &["not UTF-8"]),
    ("garbage_random.toml", "(document)", 1, &["not UTF-8"]),
    // Nested model tables: the key path below `[model]` survives the tagged enum.
    (
        "rockfall_negative_diameter.toml",
        "model.boulder.diameter_m",
        15,
        &["negative", "got -0.6", "allowed"],
    ),
    (
        "rockfall_unknown_net_key.toml",
        "model.net.colums",
        16,
        &["unknown field `colums`", "columns"],
    ),
    (
        "rockfall_huge_diameter.toml",
        "model.boulder.diameter_m",
        13,
        &["invalid value 1e308", "side walls", "at most flume.width_m"],
    ),
    (
        "rockfall_zero_diameter.toml",
        "model.boulder.diameter_m",
        12,
        &["invalid value 0", "got 0.0"],
    ),
    (
        "rockfall_missing_nested_key.toml",
        "model.materials.steel.poisson",
        11,
        &["missing field `poisson`"],
    ),
    (
        "rockfall_transducer_unknown_key.toml",
        "model.transducers[1].rinb_b",
        19,
        &["unknown field `rinb_b`", "ring_b"],
    ),
    (
        "rockfall_transducer_off_net.toml",
        "model.transducers",
        14,
        &["out of the net", "value 4"],
    ),
    (
        "ring_nodes_wrong_type.toml",
        "model.ring.nodes",
        14,
        &["invalid type", "24.5", "u32"],
    ),
    (
        "ring_too_few_nodes.toml",
        "model.ring.nodes",
        12,
        &["ring.nodes", "got 3"],
    ),
    (
        "ring_negative_damping.toml",
        "model.global_damping_per_s",
        10,
        &["global_damping", "got -1.0"],
    ),
    (
        "mesh_punch_local_damping.toml",
        "model.local_damping",
        12,
        &["must be 0 ≤ α < 1", "got 1.0"],
    ),
    (
        "ring_negative_wire_yield.toml",
        "model.ring.wire_yield_strength_pa",
        12,
        &["wire_yield_strength_pa", "got -5.0", "> 0"],
    ),
    (
        "rockfall_post_frame_too_narrow.toml",
        "model.flume.post_frame_width_m",
        13,
        &[
            "post_frame_width_m",
            "got 1.0",
            "at least the width",
            "1.87 m",
        ],
    ),
    (
        "rockfall_rope_through_shackle.toml",
        "model",
        10,
        &[
            "shackle of ring 21",
            "the rope",
            "inside each other",
            "post_frame_height_m",
        ],
    ),
    (
        "ring_unknown_group.toml",
        "model.group",
        10,
        &["unknown variant `chain4`", "square2x2"],
    ),
    (
        "rope_unknown_key.toml",
        "model.rope.nodes",
        14,
        &["unknown field `nodes`", "segment_m"],
    ),
    (
        "flume_negative_mass.toml",
        "model.release.mass_kg",
        12,
        &["cannot be negative", "-25"],
    ),
    (
        "flume_lambda_below_one.toml",
        "model.release.sand_lambda",
        9,
        &["sand_lambda", "must be finite and ≥ 1", "got 0.5"],
    ),
    (
        "flume_unknown_release_key.toml",
        "model.release.mass_kgs",
        12,
        &["unknown field `mass_kgs`", "mass_kg"],
    ),
    (
        "flume_instruments.toml",
        "instruments",
        11,
        &["placed by the model", "remove [instruments]"],
    ),
];

#[test]
fn each_broken_file_names_its_key_and_line() {
    for &(file, key, line, words) in CASES {
        let e = load_err(file);
        let d = &e.diagnostics[0];
        let text = e.to_string();
        assert_eq!(d.path, key, "{file}: {text}");
        assert_eq!(d.line, line, "{file}: {text}");
        assert!(d.file.ends_with(file), "{file}: {text}");
        let head = format!("{}:{}:{}: {}: ", d.file, d.line, d.column, d.path);
        assert!(text.starts_with(&head), "{file}: {text}");
        for w in words {
            assert!(text.contains(w), "{file}: {w:?} missing from: {text}");
        }
    }
}

#[test]
fn every_file_in_the_corpus_is_rejected_and_listed() {
    let mut names: Vec<String> = std::fs::read_dir(dir("broken"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    names.sort();
    for n in &names {
        let e = load_err(n);
        assert!(!e.diagnostics.is_empty());
        assert!(
            CASES.iter().any(|c| c.0 == n),
            "{n} is in tests/broken but not in CASES"
        );
    }
}

#[test]
fn the_valid_scenario_parses_with_defaults() {
    let sc = scenario::load(&dir("scenarios").join("valid.toml")).unwrap();
    assert_eq!(sc.meta.name, "valid");
    assert_eq!(sc.run.duration_s, 0.01);
    assert_eq!(sc.run.dt_safety, 0.8);
    assert!(sc.output.plots && sc.output.csv && sc.output.streams && !sc.output.paraview);
    // `[instruments]` is read typed: the one key given, the rest defaults.
    let inst = sc.instruments.unwrap();
    assert_eq!(inst.transducers.rate_hz, 1000);
    assert_eq!(
        inst.seed,
        ringnet::instruments::InstrumentSettings::default().seed
    );
    let ModelSection::RingTensile(p) = sc.model else {
        panic!("not ring_tensile: {:?}", sc.model)
    };
    assert_eq!(p.pull_speed_mps, 0.05);
    assert_eq!(
        p,
        RingTensileParams {
            pull_speed_mps: 0.05,
            ..RingTensileParams::default()
        }
    );
}

/// Nested `[model.*]` tables, arrays of tables and inline tables reach the parameter structs;
/// keys left out keep their defaults.
#[test]
fn nested_model_tables_are_read_for_every_kind() {
    let head = "[scenario]\nname = \"n\"\n[run]\nduration_s = 0.01\n";
    let ring = format!(
        "{head}[model]\nkind = \"ring_tensile\"\ngroup = \"square2x2\"\n\
         [model.ring]\nnodes = 16\nsaddle_m = 0.03\n"
    );
    let ModelSection::RingTensile(p) = scenario::parse_str(&ring, "r.toml").unwrap().model else {
        panic!("kind")
    };
    assert_eq!(p.group, RingGroup::Square2x2);
    assert_eq!((p.ring.nodes, p.ring.saddle_m), (16, 0.03));
    assert_eq!(p.ring.diameter_m, RingParams::default().diameter_m);

    let rope = format!(
        "{head}[model]\nkind = \"rope_tensile\"\nlength_m = 0.5\n\
         rope = {{ segment_m = 0.1, young_pa = 1.2e11 }}\n"
    );
    let ModelSection::RopeTensile(p) = scenario::parse_str(&rope, "p.toml").unwrap().model else {
        panic!("kind")
    };
    assert_eq!(
        (p.length_m, p.rope.segment_m, p.rope.young_pa),
        (0.5, 0.1, 1.2e11)
    );

    let rock = format!(
        "{head}[model]\nkind = \"rockfall\"\n[model.boulder]\ndiameter_m = 0.4\n\
         offset_m = -0.2\n[model.net]\nslack = 0.42\n[model.materials.granite]\n\
         young_pa = 6e10\npoisson = 0.2\n[model.procedure]\nafter_contact_s = 0.2\n\
         [[model.transducers]]\nid = 7\nring_a = [1, 2]\nring_b = [2, 2]\n"
    );
    let ModelSection::Rockfall(p) = scenario::parse_str(&rock, "k.toml").unwrap().model else {
        panic!("kind")
    };
    assert_eq!((p.boulder.diameter_m, p.boulder.offset_m), (0.4, -0.2));
    assert_eq!(p.boulder.density_kg_m3, 2650.0);
    assert_eq!((p.net.slack, p.net.rows, p.net.columns), (0.42, 4, 7));
    assert_eq!(p.materials.granite.young_pa, 6e10);
    assert_eq!(p.procedure.after_contact_s, 0.2);
    assert_eq!(p.transducers.len(), 1);
    assert_eq!(
        (
            p.transducers[0].id,
            p.transducers[0].ring_a,
            p.transducers[0].ring_b
        ),
        (7, [1, 2], [2, 2])
    );
}

/// The example scenarios of the repository are valid.
#[test]
fn the_example_scenarios_check() {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/scenarios");
    for f in ["ring_tensile.toml", "rockfall_test2.toml"] {
        if let Err(e) = scenario::load(&examples.join(f)) {
            panic!("{f}: {e}");
        }
    }
}

/// A time step above the model's critical one is a `run.dt_s` problem, and a bad `[run]`
/// value is reported once, at its key, even though the model check also trips on it.
#[test]
fn model_checks_that_concern_run_settings_point_at_run() {
    let src = "[scenario]\nname = \"x\"\n[run]\ndt_s = 1e-3\nduration_s = 0.01\n\
               [model]\nkind = \"ring_tensile\"\n";
    let e = scenario::parse_str(src, "dt.toml").unwrap_err();
    assert_eq!(e.diagnostics.len(), 1, "{e}");
    let d = &e.diagnostics[0];
    assert_eq!((d.path.as_str(), d.line), ("run.dt_s", 4), "{e}");
    assert!(d.message.contains("critical time step"), "{e}");
}

/// The core names the parameter it refuses as a key path of the model section (or, for the
/// world's own checks, by a name the experiment maps to the key it set it from): each such
/// refusal is reported at the key the file spells, with the value and what it must be, and a
/// `[run]` value the world refuses too is reported once, at its key.
#[test]
fn core_checks_are_reported_at_the_scenario_key() {
    let head = "[scenario]\nname = \"x\"\n[run]\nduration_s = 1.0\n[model]\n";
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "kind = \"rockfall\"\n[model.net]\ncolumns = 0\n",
            "model.net.columns",
            &["invalid value 0", "must be at least 1", "got 0"],
        ),
        (
            "kind = \"ring_tensile\"\nbar_radius_m = 0.0\n",
            "model.bar_radius_m",
            &["must be > 0", "got 0.0"],
        ),
        (
            "kind = \"mesh_tensile\"\n[model.mesh]\ntwist_m = 0.0\n",
            "model.mesh.twist_m",
            &["must be > 0"],
        ),
        (
            "kind = \"rope_tensile\"\n[model.rope]\nsegment_m = 0.0\n",
            "model.rope.segment_m",
            &["must be > 0"],
        ),
        // The world's damping, set from the kind's own key.
        (
            "kind = \"rockfall\"\n[model.procedure]\nsettle_damping_per_s = -2.0\n",
            "model.procedure.settle_damping_per_s",
            &["must be finite and ≥ 0", "got -2.0"],
        ),
        // Read only after the settle phase, checked before the run.
        (
            "kind = \"rockfall\"\n[model.procedure]\nimpact_damping_per_s = -1.0\n",
            "model.procedure.impact_damping_per_s",
            &["must be finite and ≥ 0", "got -1.0"],
        ),
        (
            "kind = \"mesh_punch\"\ncontact_stiffness_n_per_m = -1.0\n",
            "model.contact_stiffness_n_per_m",
            &["must be ≥ 0", "Hertz", "got -1.0"],
        ),
        // A paced push's approach must end before the push does.
        (
            "kind = \"mesh_punch\"\npace_kinetic_ratio = 0.006\napproach_speed_mps = 0.006\n\
             approach_m = 0.6\n",
            "model.approach_m",
            &["less than push_m", "got 0.6"],
        ),
        // The rig's pull speed is the shear test's `shear_speed_mps`.
        (
            "kind = \"mesh_shear\"\nshear_speed_mps = -0.5\n",
            "model.shear_speed_mps",
            &["must be > 0", "got -0.5"],
        ),
        // The link tier's law is the default ring's: in a barrier and in the rig.
        (
            "kind = \"rockfall\"\n[model.ring]\nmodel = \"link\"\ndiameter_m = 0.35\n",
            "model.ring.diameter_m",
            &["calibrated on that ring", "got 0.35"],
        ),
        (
            "kind = \"ring_tensile\"\n[model.ring]\nmodel = \"link\"\nwindings = 5\n",
            "model.ring.windings",
            &["calibrated on that ring", "got 5"],
        ),
    ];
    for &(model, key, words) in cases {
        let src = format!("{head}{model}");
        let e = scenario::parse_str(&src, "k.toml").unwrap_err();
        assert_eq!(e.diagnostics.len(), 1, "{e}");
        let d = &e.diagnostics[0];
        assert_eq!(d.path, key, "{e}");
        for w in words {
            assert!(d.message.contains(w), "{w:?} missing from: {e}");
        }
    }
    // A non-finite `run.dt_s` is one problem, at its key (the world refuses it as `dt`).
    let src = "[scenario]\nname = \"x\"\n[run]\ndt_s = inf\nduration_s = 0.01\n\
               [model]\nkind = \"ring_tensile\"\n";
    let e = scenario::parse_str(src, "dt.toml").unwrap_err();
    let paths: Vec<_> = e.diagnostics.iter().map(|d| d.path.as_str()).collect();
    assert_eq!(paths, ["run.dt_s"], "{e}");
}

/// A core check whose parameter is not in the file points at the enclosing table and shows
/// the default it used.
#[test]
fn a_core_check_on_a_default_names_the_key_and_its_default() {
    // A 0.5 m ring makes the default column pitch (0.25 m) too short for linked rings.
    let src = "[scenario]\nname = \"x\"\n[run]\nduration_s = 1.0\n[model]\n\
               kind = \"rockfall\"\n[model.ring]\ndiameter_m = 0.5\n";
    let e = scenario::parse_str(src, "p.toml").unwrap_err();
    let d = &e.diagnostics[0];
    assert_eq!(
        (d.path.as_str(), d.line),
        ("model.net.column_pitch_m", 5),
        "{e}"
    );
    assert!(d.message.contains("got 0.25 (default)"), "{e}");
}

#[test]
fn several_value_problems_are_all_reported_in_file_order() {
    let src = "[scenario]\nname = \"x\"\n[run]\nduration_s = -1.0\noutput_interval_s = nan\n\
               dt_safety = 2.0\n[model]\nkind = \"ring_tensile\"\n";
    let e = scenario::parse_str(src, "multi.toml").unwrap_err();
    let paths: Vec<_> = e
        .diagnostics
        .iter()
        .map(|d| (d.path.as_str(), d.line))
        .collect();
    assert_eq!(
        paths,
        [
            ("run.duration_s", 4),
            ("run.output_interval_s", 5),
            ("run.dt_safety", 6)
        ],
        "{e}"
    );
}

#[test]
fn a_default_that_conflicts_is_reported_at_its_table() {
    // output_interval_s defaults to 1e-3 s, longer than this duration.
    let src =
        "[scenario]\nname = \"x\"\n[run]\nduration_s = 1e-4\n[model]\nkind = \"ring_tensile\"\n";
    let e = scenario::parse_str(src, "d.toml").unwrap_err();
    let d = &e.diagnostics[0];
    assert_eq!(
        (d.path.as_str(), d.line),
        ("run.output_interval_s", 3),
        "{e}"
    );
    assert!(d.message.contains("(default)"), "{e}");
}

/// A small counter-based generator (splitmix64), so the damage is the same on every run.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

#[test]
fn randomly_damaged_scenarios_never_panic() {
    let valid = std::fs::read(dir("scenarios").join("valid.toml")).unwrap();
    const SPICE: &[&[u8]] = &[
        b"nan",
        b"-inf",
        b"1e999",
        b"-1",
        b"[",
        b"]",
        b"=",
        b"\"",
        b"'''",
        b"\n[model]\n",
        b"[[run]]",
        b"0x7fffffffffffffff",
        b"99999999999999999999",
        b"{",
        b"}",
        b".",
        b"\xff",
        b"kind = \"ring_tensile\"",
        b"duration_s = 0",
        b"\\u0000",
        b"1979-05-27T07:32:00Z",
    ];
    let mut rng = Rng(0x5eed_2026);
    let mut rejected = 0;
    for _ in 0..4000 {
        let mut b = valid.clone();
        for _ in 0..1 + rng.below(4) {
            let len = b.len();
            match rng.below(6) {
                0 => {
                    let i = rng.below(len);
                    if let Some(x) = b.get_mut(i) {
                        *x ^= 1 << rng.below(8);
                    }
                }
                1 => b.truncate(rng.below(len + 1)),
                2 => {
                    let i = rng.below(len + 1);
                    let s = SPICE[rng.below(SPICE.len())];
                    b.splice(i..i, s.iter().copied());
                }
                3 => {
                    let i = rng.below(len + 1);
                    let j = (i + rng.below(16)).min(len);
                    b.drain(i..j);
                }
                4 => {
                    let i = rng.below(len);
                    let v = rng.next() as u8;
                    if let Some(x) = b.get_mut(i) {
                        *x = v;
                    }
                }
                _ => {
                    // Duplicate a slice (duplicate keys and tables).
                    let i = rng.below(len).min(len);
                    let j = (i + rng.below(40)).min(len);
                    let piece = b[i..j].to_vec();
                    let k = rng.below(len + 1);
                    b.splice(k..k, piece);
                }
            }
        }
        if let Err(e) = scenario::parse_bytes(&b, "fuzz.toml") {
            rejected += 1;
            let d = &e.diagnostics[0];
            assert!(d.line >= 1 && d.column >= 1);
            assert!(!d.path.is_empty() && !d.message.is_empty(), "{d:?}");
            let _ = e.to_string();
        }
    }
    // Most damage must be caught (a flipped bit in a comment is harmless).
    assert!(
        rejected > 2000,
        "only {rejected} of 4000 damaged files rejected"
    );
}
