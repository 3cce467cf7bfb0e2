//! The `ringnet` command as a user calls it: exit status and messages.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn ringnet(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ringnet"))
        .args(args)
        .env_remove("RUST_LOG")
        .output()
        .unwrap()
}

fn tests_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests")
}

fn arg(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn check_accepts_a_valid_scenario() {
    let o = ringnet(&["check", arg(&tests_dir().join("scenarios/valid.toml"))]);
    assert!(o.status.success(), "{o:?}");
    assert!(String::from_utf8_lossy(&o.stdout).contains("ok"));
}

#[test]
fn check_reports_file_line_and_key_with_status_2() {
    let f = tests_dir().join("broken/nan.toml");
    let o = ringnet(&["check", arg(&f)]);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("nan.toml:8:1: run.duration_s: not a finite number"),
        "{err}"
    );
}

#[test]
fn run_refuses_an_invalid_scenario_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = ringnet(&[
        "run",
        arg(&tests_dir().join("broken/wrong_type.toml")),
        "--out",
        arg(&out),
    ]);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    assert!(!out.exists());
}

#[test]
fn run_refuses_a_non_empty_output_folder_without_force() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("keep.txt"), "mine").unwrap();
    let o = ringnet(&[
        "-q",
        "run",
        arg(&tests_dir().join("scenarios/valid.toml")),
        "--out",
        arg(tmp.path()),
    ]);
    assert_eq!(o.status.code(), Some(1), "{o:?}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    assert_eq!(
        std::fs::read_to_string(tmp.path().join("keep.txt")).unwrap(),
        "mine"
    );
}

#[test]
fn run_writes_the_summary_tables_and_plot_of_a_ring_tensile_test() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = ringnet(&[
        "-q",
        "run",
        arg(&tests_dir().join("scenarios/valid.toml")),
        "--out",
        arg(&out),
    ]);
    assert!(o.status.success(), "{o:?}");
    for f in [
        "summary.json",
        "scenario.toml",
        "force_displacement.csv",
        "timeseries.csv",
        "force_displacement.png",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["scenario"], "valid");
    assert_eq!(summary["complete"], true);
    assert_eq!(summary["steps"], 10_000, "{summary}");
    assert!(summary["digest"].as_str().unwrap().starts_with("0x"));
    // paraview = false in the scenario.
    assert!(!out.join("paraview").exists());
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn every_ring_group_runs_and_loads_its_rings() {
    let tmp = tempfile::tempdir().unwrap();
    for group in ["single", "chain3", "square2x2"] {
        let f = tmp.path().join(format!("{group}.toml"));
        std::fs::write(
            &f,
            format!(
                "[scenario]\nname = \"{group}\"\n[run]\nduration_s = 0.01\n\
                 [model]\nkind = \"ring_tensile\"\ngroup = \"{group}\"\npull_speed_mps = 0.4\n"
            ),
        )
        .unwrap();
        let out = tmp.path().join(group);
        let o = ringnet(&["-q", "run", arg(&f), "--out", arg(&out)]);
        assert!(o.status.success(), "{group}: {o:?}");
        let s = summary(&out);
        assert!(s["peak_force_n"].as_f64().unwrap() > 0.0, "{group}: {s}");
        assert_eq!(s["bonds_broken"], 0, "{group}: {s}");
    }
}

#[test]
fn a_rope_tensile_run_recovers_the_configured_modulus() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = ringnet(&[
        "-q",
        "run",
        arg(&tests_dir().join("scenarios/rope_tensile.toml")),
        "--out",
        arg(&out),
    ]);
    assert!(o.status.success(), "{o:?}");
    assert!(out.join("force_displacement.csv").exists());
    let s = summary(&out);
    let e = s["modulus_pa"].as_f64().unwrap();
    assert!((e / 1.38e11 - 1.0).abs() < 0.01, "{s}");
}

#[test]
fn check_accepts_the_example_scenarios() {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/scenarios");
    let files = [
        examples.join("rockfall_test2.toml"),
        examples.join("ring_tensile.toml"),
    ];
    let o = ringnet(&["check", arg(&files[0]), arg(&files[1])]);
    assert!(o.status.success(), "{o:?}");
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(text.matches(": ok").count(), 2, "{text}");
}

#[test]
fn check_rejects_a_bad_rockfall_value_at_its_nested_key_and_line() {
    let o = ringnet(&[
        "check",
        arg(&tests_dir().join("broken/rockfall_negative_diameter.toml")),
    ]);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("rockfall_negative_diameter.toml:15:1: model.boulder.diameter_m: ")
            && err.contains("got -0.6"),
        "{err}"
    );
    let o = ringnet(&[
        "check",
        arg(&tests_dir().join("broken/rockfall_unknown_net_key.toml")),
    ]);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(
            "rockfall_unknown_net_key.toml:16:1: model.net.colums: unknown field `colums`"
        ),
        "{err}"
    );
    // The source line is shown under the message.
    assert!(err.contains("16 | colums = 7"), "{err}");
}

#[test]
fn sweep_reports_a_bad_parameter_at_its_line() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tests_dir().join("scenarios/valid.toml");
    std::fs::copy(&base, tmp.path().join("valid.toml")).unwrap();
    let sweep = tmp.path().join("s.toml");
    std::fs::write(
        &sweep,
        "base = \"valid.toml\"\n\n[[parameter]]\nkey = \"run.nope\"\nvalues = [1]\n",
    )
    .unwrap();
    let o = ringnet(&["sweep", arg(&sweep), "--out", arg(&tmp.path().join("out"))]);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("s.toml:3:") && err.contains("run.nope") && err.contains("unknown field"),
        "{err}"
    );
    assert!(!tmp.path().join("out").exists());
}

#[test]
fn decode_of_a_missing_stream_fails_cleanly() {
    let tmp = tempfile::tempdir().unwrap();
    let o = ringnet(&[
        "decode",
        arg(&tmp.path().join("none.bin")),
        "--csv",
        arg(&tmp.path().join("csv")),
    ]);
    assert_eq!(o.status.code(), Some(1), "{o:?}");
    assert!(String::from_utf8_lossy(&o.stderr).starts_with("error:"));
}

#[test]
fn usage_errors_exit_with_status_2() {
    assert_eq!(ringnet(&["run"]).status.code(), Some(2));
    assert_eq!(ringnet(&["frobnicate"]).status.code(), Some(2));
    assert!(ringnet(&["--help"]).status.success());
}
