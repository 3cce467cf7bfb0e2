//! The punch study's sweep outputs (issue 20) on a tiny sweep: 2 post cases × 2 platter sizes
//! on the shipped `mesh_punch_A1_D1-6` scenario with the push cut to 2 cm at constant speed
//! (the full 48-run study is `examples/sweeps/punch_posts_platters.toml`, not CI's):
//! `sweep.csv` has one row per case with the punch figures, and F/D is plotted against D/L,
//! one curve per post case.

use ringnet::sweep::{self, SweepOptions};
use std::path::Path;
use std::sync::atomic::AtomicBool;
use toml::Value;

/// The shipped scenario with a 2 cm push at constant speed, no frames, in `dir/base.toml`.
fn write_short_base(dir: &Path) {
    let shipped =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/scenarios/mesh_punch_A1_D1-6.toml");
    let mut doc: toml::Table = std::fs::read_to_string(shipped).unwrap().parse().unwrap();
    let model = doc["model"].as_table_mut().unwrap();
    model.insert("push_m".into(), Value::Float(0.02));
    model.insert("ramp_m".into(), Value::Float(0.01));
    // At the shipped top speed, not paced (the shipped paced push takes minutes).
    model.insert("pace_kinetic_ratio".into(), Value::Float(0.0));
    let run = doc["run"].as_table_mut().unwrap();
    run.insert("duration_s".into(), Value::Float(1.0));
    run.remove("frame_interval_s");
    std::fs::write(dir.join("base.toml"), toml::to_string(&doc).unwrap()).unwrap();
}

const SWEEP: &str = r#"
base = "base.toml"

[[parameter]]
key = "model.post_case"
values = ["A1", "F"]

[[parameter]]
key = "model.platter_ratio"
values = [0.16666666666666666, 0.3333333333333333]
"#;

#[test]
fn a_punch_sweep_tabulates_its_cases_and_plots_f_over_d_against_d_over_l() {
    let tmp = tempfile::tempdir().unwrap();
    write_short_base(tmp.path());
    let file = tmp.path().join("punch.toml");
    std::fs::write(&file, SWEEP).unwrap();
    let plan = sweep::plan(&file).unwrap();
    let out = tmp.path().join("out");
    let opts = SweepOptions {
        out_dir: out.clone(),
        threads: 1,
        force: false,
        progress: false,
    };
    let report = sweep::execute(
        &plan,
        &opts,
        &AtomicBool::new(false),
        &sweep::experiment_runner,
    )
    .unwrap();
    assert_eq!(report.results.len(), 4);

    let text = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4, "{text}");
    let col = |name: &str| {
        header
            .iter()
            .position(|c| *c == name)
            .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
    };
    let (case, ratio, status) = (
        col("model.post_case"),
        col("model.platter_ratio"),
        col("status"),
    );
    let figures = [
        "final_force_over_diameter_n_per_m",
        "initial_stiffness_n_per_m",
        "final_force_n",
        "max_wire_tension_n",
        "max_post_head_deflection_m",
        "kinetic_over_work_max",
        "max_wire_tension_over_plateau",
        "damping_over_work",
        "checks_failed",
    ]
    .map(col);
    let cases: Vec<(&str, &str)> = rows.iter().map(|r| (r[case], r[ratio])).collect();
    assert_eq!(
        cases,
        [
            ("A1", "0.16666666666666666"),
            ("A1", "0.3333333333333333"),
            ("F", "0.16666666666666666"),
            ("F", "0.3333333333333333"),
        ]
    );
    for r in &rows {
        assert_eq!(r[status], "complete");
        for &f in &figures {
            assert!(
                r[f].parse::<f64>().unwrap().is_finite(),
                "{}: {r:?}",
                header[f]
            );
        }
    }

    // The study's plot (one curve per post case), and the initial stiffness's.
    for figure in [
        "final_force_over_diameter_n_per_m",
        "initial_stiffness_n_per_m",
    ] {
        let png = out.join(format!("sweep_{figure}_vs_model.platter_ratio.png"));
        let bytes = std::fs::read(&png).unwrap_or_else(|e| panic!("{}: {e}", png.display()));
        assert!(bytes.starts_with(b"\x89PNG"));
        assert!(report.files.contains(&png));
    }
    // Each run drew its picture of the wire tensions.
    for pr in &plan.runs {
        assert!(out.join(&pr.dir_name).join("wire_tensions.png").is_file());
    }
}
