//! Sweeps: parameter expansion, key-path setting, checking every combination before running,
//! run folders, and `sweep.csv` that is the same bytes for any thread count.

use ringnet::record::{Control, RunOutput, Table};
use ringnet::scenario::{Scenario, ScenarioError};
use ringnet::sweep::{self, Parameter, ParameterSpec, SweepOptions};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use toml::Value;

fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("scenarios")
}

fn spec(key: &str) -> ParameterSpec {
    ParameterSpec {
        key: key.into(),
        values: None,
        start: None,
        stop: None,
        count: None,
    }
}

#[test]
fn linspace_includes_both_ends_exactly() {
    let v = sweep::linspace(0.4, 0.7, 4);
    assert_eq!((v[0], v[3]), (0.4, 0.7));
    assert_eq!((v[1], v[2]), (0.5, 0.6));
    let v = sweep::linspace(-0.36, 0.36, 5);
    assert_eq!(v.len(), 5);
    assert_eq!((v[0], v[2], v[4]), (-0.36, 0.0, 0.36));
    assert_eq!(sweep::linspace(3.0, 9.0, 1), [3.0]);
}

#[test]
fn parameters_expand_from_values_or_ranges_and_reject_mixtures() {
    let mut s = spec("model.boulder.diameter_m");
    s.values = Some(vec![Value::Float(0.4), Value::Float(0.6)]);
    assert_eq!(sweep::expand_parameter(&s).unwrap().values.len(), 2);
    s.start = Some(0.1);
    assert!(sweep::expand_parameter(&s).unwrap_err().contains("either"));
    let mut r = spec("run.duration_s");
    (r.start, r.stop, r.count) = (Some(1.0), Some(2.0), Some(3));
    assert_eq!(
        sweep::expand_parameter(&r).unwrap().values,
        [1.0, 1.5, 2.0].map(Value::Float)
    );
    r.count = Some(0);
    assert!(sweep::expand_parameter(&r).is_err());
    let mut e = spec("run.duration_s");
    e.values = Some(vec![]);
    assert!(sweep::expand_parameter(&e).is_err());
    let mut bad = spec("run..x");
    bad.values = Some(vec![Value::Integer(1)]);
    assert!(sweep::expand_parameter(&bad).is_err());
}

#[test]
fn combinations_are_the_cartesian_product_first_parameter_slowest() {
    let p = |n: usize| Parameter {
        key: "k".into(),
        values: (0..n as i64).map(Value::Integer).collect(),
        factor: 0,
    };
    let c = sweep::combinations(&[p(2), p(3)]);
    assert_eq!(
        c,
        [[0, 0], [0, 1], [0, 2], [1, 0], [1, 1], [1, 2]]
            .map(|x| x.to_vec())
            .to_vec()
    );
    assert_eq!(sweep::combinations(&[p(4)]).len(), 4);
    assert_eq!(sweep::combinations(&[p(2), p(0)]).len(), 0);
}

#[test]
fn set_key_replaces_creates_and_refuses_non_tables() {
    let mut t: toml::Table =
        toml::from_str("[model]\nkind = \"x\"\n[model.boulder]\ndiameter_m = 0.4\n").unwrap();
    sweep::set_key(&mut t, "model.boulder.diameter_m", Value::Float(0.6)).unwrap();
    assert_eq!(t["model"]["boulder"]["diameter_m"].as_float(), Some(0.6));
    sweep::set_key(&mut t, "output.plots", Value::Boolean(false)).unwrap();
    assert_eq!(t["output"]["plots"].as_bool(), Some(false));
    let e = sweep::set_key(&mut t, "model.kind.sub", Value::Integer(1)).unwrap_err();
    assert!(e.contains("model.kind is a string"), "{e}");
}

#[test]
fn run_folder_names_carry_index_and_values() {
    let a = [
        ("model.boulder.diameter_m".to_string(), Value::Float(0.4)),
        ("run.dt_s".into(), Value::Float(1e-6)),
    ];
    assert_eq!(
        sweep::run_dir_name(1, 8, &a[..1]),
        "run_0001_model.boulder.diameter_m=0.4"
    );
    assert_eq!(
        sweep::run_dir_name(12, 12000, &a),
        "run_00012_model.boulder.diameter_m=0.4_run.dt_s=1e-6"
    );
    let s = [("scenario.name".to_string(), Value::String("a/b c".into()))];
    assert_eq!(
        sweep::run_dir_name(3, 3, &s),
        "run_0003_scenario.name=a_b_c"
    );
}

const SWEEP: &str = r#"
base = "valid.toml"
[[parameter]]
key = "run.duration_s"
values = [0.01, 0.02]
[[parameter]]
key = "model.pull_speed_mps"
start = 0.001
stop = 0.003
count = 3
"#;

#[test]
fn a_sweep_plan_checks_every_combination() {
    let plan = sweep::plan_str(SWEEP, "s.toml", &scenarios()).unwrap();
    assert_eq!(plan.runs.len(), 6);
    assert_eq!(plan.runs[4].index, 5);
    assert_eq!(plan.runs[4].scenario.run.duration_s, 0.02);
    assert_eq!(
        plan.runs[4].dir_name,
        "run_0005_run.duration_s=0.02_model.pull_speed_mps=0.002"
    );
}

fn plan_err(src: &str) -> ScenarioError {
    let e = sweep::plan_str(src, "s.toml", &scenarios()).unwrap_err();
    e.downcast::<ScenarioError>()
        .unwrap_or_else(|e| panic!("not a ScenarioError: {e:#}"))
}

#[test]
fn bad_sweeps_are_reported_at_the_sweep_file_line() {
    // A key the schema does not have.
    let e = plan_err(
        "base = \"valid.toml\"\n[[parameter]]\nkey = \"model.pull_sped\"\nvalues = [1.0]\n",
    );
    let d = &e.diagnostics[0];
    assert_eq!(
        (d.file.as_str(), d.line, d.path.as_str()),
        ("s.toml", 2, "model.pull_sped"),
        "{e}"
    );
    assert!(d.message.contains("unknown field"), "{e}");
    // A value the checks refuse.
    let e = plan_err(
        "base = \"valid.toml\"\n[[parameter]]\nkey = \"run.duration_s\"\nvalues = [0.01, -1.0]\n",
    );
    assert!(e.to_string().contains("got -1.0"), "{e}");
    assert_eq!(e.diagnostics[0].line, 2, "{e}");
    // A wrong type.
    let e = plan_err(
        "base = \"valid.toml\"\n[[parameter]]\nkey = \"run.duration_s\"\nvalues = [\"long\"]\n",
    );
    assert!(e.to_string().contains("invalid type"), "{e}");
    // Malformed entries.
    let e =
        plan_err("base = \"valid.toml\"\n[[parameter]]\nkey = \"run.duration_s\"\nstart = 1.0\n");
    assert_eq!(
        (e.diagnostics[0].line, e.diagnostics[0].path.as_str()),
        (2, "parameter[0]"),
        "{e}"
    );
    let e = plan_err("base = \"valid.toml\"\n[[parameter]]\nkey = \"run.duration_s\"\nvalues = [1.0]\nvalue = 3\n");
    assert!(e.to_string().contains("unknown field `value`"), "{e}");
    let e = plan_err(
        "base = \"missing.toml\"\n[[parameter]]\nkey = \"run.duration_s\"\nvalues = [1.0]\n",
    );
    assert_eq!(
        (e.diagnostics[0].line, e.diagnostics[0].path.as_str()),
        (1, "base"),
        "{e}"
    );
    let e = plan_err("base = \"valid.toml\"\n");
    assert!(e.to_string().contains("no [[parameter]]"), "{e}");
    let e = plan_err("base = \"valid.toml\"\n[[parameter]]\nkey = \"run.duration_s\"\nvalues = [0.01]\n[[parameter]]\nkey = \"run.duration_s\"\nvalues = [0.02]\n");
    assert!(e.to_string().contains("swept twice"), "{e}");
}

/// A stand-in experiment: deterministic figures from the swept values, plus a table and a
/// transducer list, so the sweep machinery can be tested before the real experiments run.
fn fake(sc: &Scenario, _ctl: &mut Control<'_>) -> anyhow::Result<RunOutput> {
    let d = sc.run.duration_s;
    // Read through serde so the test does not depend on the set of model kinds.
    let model = serde_json::to_value(&sc.model)?;
    let v = model["pull_speed_mps"].as_f64().unwrap_or(0.0);
    let mut t = Table::new("timeseries", &["time_s", "force_n"]);
    for i in 0..10 {
        t.push(vec![i as f64 * d / 10.0, (i as f64 * v).sin()]);
    }
    let mut s = serde_json::Map::new();
    s.insert("peak_impact_force_n".into(), (d * 1e4 + v.sqrt()).into());
    s.insert("max_elongation_m".into(), (v * 7.0 / d).into());
    s.insert(
        "transducers".into(),
        serde_json::json!([{"id": 1, "peak_n": v * 3.0}, {"id": 2, "peak_n": d / 3.0}]),
    );
    s.insert("note".into(), "text is not a figure".into());
    if v > 0.0025 && d > 0.015 {
        anyhow::bail!("fails on purpose");
    }
    Ok(RunOutput {
        tables: vec![t],
        summary: s,
        ..Default::default()
    })
}

fn run_fake(threads: usize, dir: &Path) -> sweep::SweepReport {
    let plan = sweep::plan_str(SWEEP, "s.toml", &scenarios()).unwrap();
    let opts = SweepOptions {
        out_dir: dir.to_path_buf(),
        threads,
        force: false,
        progress: false,
    };
    sweep::execute(&plan, &opts, &AtomicBool::new(false), &fake).unwrap()
}

#[test]
fn sweep_results_are_the_same_bytes_for_any_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let one = run_fake(1, &tmp.path().join("t1"));
    let two = run_fake(2, &tmp.path().join("t2"));
    let four = run_fake(4, &tmp.path().join("t4"));
    let csv1 = std::fs::read(tmp.path().join("t1/sweep.csv")).unwrap();
    assert_eq!(
        csv1,
        std::fs::read(tmp.path().join("t2/sweep.csv")).unwrap()
    );
    assert_eq!(
        csv1,
        std::fs::read(tmp.path().join("t4/sweep.csv")).unwrap()
    );
    assert_eq!(one.results.len(), 6);
    assert_eq!(
        two.results.iter().map(|r| r.index).collect::<Vec<_>>(),
        [1, 2, 3, 4, 5, 6]
    );
    assert_eq!(four.files.len(), one.files.len());

    let text = String::from_utf8(csv1).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "run,dir,run.duration_s,model.pull_speed_mps,status,digest,max_elongation_m,peak_impact_force_n,transducer_1_peak_n,transducer_2_peak_n"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 6);
    assert!(rows[0].starts_with(
        "1,run_0001_run.duration_s=0.01_model.pull_speed_mps=0.001,0.01,0.001,complete,"
    ));
    assert!(rows[5].starts_with("6,run_0006_run.duration_s=0.02_model.pull_speed_mps=0.003,0.02,0.003,failed: fails on purpose,,"), "{}", rows[5]);

    // Each run has its own complete folder; the failed one says why.
    let r1 = tmp
        .path()
        .join("t1/run_0001_run.duration_s=0.01_model.pull_speed_mps=0.001");
    for f in ["summary.json", "timeseries.csv", "scenario.toml"] {
        assert!(r1.join(f).exists(), "{f}");
    }
    let r6 = tmp
        .path()
        .join("t1/run_0006_run.duration_s=0.02_model.pull_speed_mps=0.003");
    assert!(std::fs::read_to_string(r6.join("error.txt"))
        .unwrap()
        .contains("on purpose"));
    // The run folder's scenario copy is the modified one and parses back to the same values.
    let back = ringnet::scenario::load(&r1.join("scenario.toml")).unwrap();
    assert_eq!(back.run.duration_s, 0.01);
    // Plots against both parameters for the two figures present.
    for p in ["run.duration_s", "model.pull_speed_mps"] {
        for y in ["peak_impact_force_n", "max_elongation_m"] {
            assert!(
                tmp.path().join(format!("t1/sweep_{y}_vs_{p}.png")).exists(),
                "{y} vs {p}"
            );
        }
    }
    assert!(!tmp
        .path()
        .join("t1/sweep_peak_transducer_force_n_vs_run.duration_s.png")
        .exists());
}

#[test]
fn a_sweep_refuses_a_non_empty_output_folder() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("x"), "x").unwrap();
    let plan = sweep::plan_str(SWEEP, "s.toml", &scenarios()).unwrap();
    let opts = SweepOptions {
        out_dir: tmp.path().to_path_buf(),
        threads: 1,
        force: false,
        progress: false,
    };
    let e = sweep::execute(&plan, &opts, &AtomicBool::new(false), &fake).unwrap_err();
    assert!(e.to_string().contains("--force"));
}

#[test]
fn a_cancelled_sweep_skips_the_runs_not_started() {
    let tmp = tempfile::tempdir().unwrap();
    let plan = sweep::plan_str(SWEEP, "s.toml", &scenarios()).unwrap();
    let opts = SweepOptions {
        out_dir: tmp.path().join("c"),
        threads: 1,
        force: false,
        progress: false,
    };
    let r = sweep::execute(&plan, &opts, &AtomicBool::new(true), &fake).unwrap();
    assert!(r
        .results
        .iter()
        .all(|x| x.status == sweep::RunStatus::Skipped));
    let csv = std::fs::read_to_string(tmp.path().join("c/sweep.csv")).unwrap();
    assert_eq!(csv.lines().filter(|l| l.contains(",skipped")).count(), 6);
}

/// The real experiment (`ring_tensile`, four runs of `tiny_sweep.toml`), run with 1 and 2
/// threads: the same digests, the same tables byte for byte and the same `sweep.csv`.
#[test]
fn real_sweep_is_bit_identical_for_1_and_2_threads() {
    let tmp = tempfile::tempdir().unwrap();
    let plan = sweep::plan(&scenarios().join("tiny_sweep.toml")).unwrap();
    assert_eq!(plan.runs.len(), 4);
    let mut csv = Vec::new();
    let mut digests = Vec::new();
    let mut tables = Vec::new();
    for threads in [1, 2] {
        let dir = tmp.path().join(format!("t{threads}"));
        let opts = SweepOptions {
            out_dir: dir.clone(),
            threads,
            force: false,
            progress: false,
        };
        let r = sweep::execute(
            &plan,
            &opts,
            &AtomicBool::new(false),
            &sweep::experiment_runner,
        )
        .unwrap();
        assert!(
            r.results
                .iter()
                .all(|x| x.status == sweep::RunStatus::Complete),
            "{:?}",
            r.results
        );
        let d: Vec<String> = r
            .results
            .iter()
            .map(|x| {
                x.summary.as_ref().unwrap()["digest"]
                    .as_str()
                    .unwrap()
                    .to_string()
            })
            .collect();
        digests.push(d);
        let mut t = Vec::new();
        for pr in &plan.runs {
            for f in ["force_displacement.csv", "timeseries.csv"] {
                t.push(std::fs::read(dir.join(&pr.dir_name).join(f)).unwrap());
            }
        }
        tables.push(t);
        csv.push(std::fs::read(dir.join("sweep.csv")).unwrap());
    }
    assert_eq!(digests[0], digests[1]);
    assert!(
        tables[0] == tables[1],
        "tables differ between 1 and 2 threads"
    );
    assert_eq!(
        String::from_utf8_lossy(&csv[0]),
        String::from_utf8_lossy(&csv[1])
    );
    // Four different runs, each of which loaded the ring.
    let mut unique = digests[0].clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), 4, "{:?}", digests[0]);
    let text = String::from_utf8(csv.remove(0)).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let peak = header.iter().position(|c| *c == "peak_force_n").unwrap();
    for row in text.lines().skip(1) {
        let f: f64 = row.split(',').nth(peak).unwrap().parse().unwrap();
        assert!(f > 0.0, "no load in {row}");
    }
}

const REPLICATED: &str = r#"
base = "valid.toml"
replicates = 3
[perturbation]
key = "model.pull_speed_mps"
spread = 0.0001
seed = 7
[[parameter]]
key = "run.duration_s"
values = [0.01, 0.02]
"#;

#[test]
fn replicates_run_perturbed_copies_and_tabulate_their_band() {
    let plan = sweep::plan_str(REPLICATED, "s.toml", &scenarios()).unwrap();
    assert_eq!(plan.runs.len(), 6);
    let speed = |k: usize| {
        serde_json::to_value(&plan.runs[k].scenario.model).unwrap()["pull_speed_mps"]
            .as_f64()
            .unwrap()
    };
    let base = speed(0);
    // Copy 1 is the point as written; the others are offset within ±spread, by the same
    // offsets at every point.
    assert_eq!(plan.runs[0].offset, 0.0);
    for k in 0..6 {
        assert_eq!(plan.runs[k].point, k / 3 + 1);
        assert_eq!(plan.runs[k].replicate, k % 3 + 1);
        assert!(plan.runs[k].offset.abs() <= 0.0001);
        assert!((speed(k) - (base + plan.runs[k].offset)).abs() < 1e-12);
        assert_eq!(plan.runs[k].offset, plan.runs[k % 3].offset);
    }
    assert_ne!(plan.runs[1].offset, plan.runs[2].offset);
    assert!(
        plan.runs[4].dir_name.ends_with("_rep2"),
        "{}",
        plan.runs[4].dir_name
    );

    let tmp = tempfile::tempdir().unwrap();
    let opts = SweepOptions {
        out_dir: tmp.path().to_path_buf(),
        threads: 2,
        force: false,
        progress: false,
    };
    let report = sweep::execute(&plan, &opts, &AtomicBool::new(false), &fake).unwrap();
    assert_eq!(report.results.len(), 6);
    let runs = std::fs::read_to_string(tmp.path().join("runs.csv")).unwrap();
    assert!(runs
        .lines()
        .next()
        .unwrap()
        .starts_with("run,dir,point,replicate,model.pull_speed_mps_offset,run.duration_s,status,"));
    assert_eq!(runs.lines().count(), 7);
    let text = std::fs::read_to_string(tmp.path().join("sweep.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        &header[..4],
        ["point", "run.duration_s", "copies", "complete"]
    );
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2);
    // max_elongation_m = 7·v/d in the stand-in: the band is that of the copies' speeds.
    let speeds: Vec<f64> = (0..3).map(speed).collect();
    let f = |v: f64| 7.0 * v / 0.01;
    let lo = speeds.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = speeds.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut sorted = speeds.clone();
    sorted.sort_by(f64::total_cmp);
    let get = |c: &str| rows[0][col(c)].parse::<f64>().unwrap();
    assert!((get("max_elongation_m_min") - f(lo)).abs() < 1e-9);
    assert!((get("max_elongation_m_max") - f(hi)).abs() < 1e-9);
    assert!((get("max_elongation_m_median") - f(sorted[1])).abs() < 1e-9);
    assert_eq!(rows[0][col("complete")], "3");
    assert!(tmp
        .path()
        .join("sweep_max_elongation_m_vs_run.duration_s.png")
        .exists());
}

#[test]
fn bad_replicates_are_refused_before_any_run() {
    let bad = |src: &str, want: &str| {
        let e = plan_err(src);
        assert!(e.to_string().contains(want), "{e}");
    };
    let tail = "[[parameter]]\nkey = \"run.duration_s\"\nvalues = [0.01]\n";
    bad(
        &format!("base = \"valid.toml\"\nreplicates = 0\n{tail}"),
        "replicates = 0",
    );
    bad(
        &format!("base = \"valid.toml\"\n[perturbation]\nspread = 0.1\n{tail}"),
        "without replicates",
    );
    // The default key (the boulder's release distance) is not in a tensile scenario.
    bad(
        &format!("base = \"valid.toml\"\nreplicates = 2\n{tail}"),
        "model.boulder.release_distance_m is not a number",
    );
    bad(
        &format!("base = \"valid.toml\"\nreplicates = 2\n[perturbation]\nkey = \"model.pull_speed_mps\"\nspread = -1.0\n{tail}"),
        "spread = -1",
    );
    bad(
        &format!("base = \"valid.toml\"\nreplicates = 2\n[perturbation]\nkey = \"run.duration_s\"\n{tail}"),
        "both swept and perturbed",
    );
}
