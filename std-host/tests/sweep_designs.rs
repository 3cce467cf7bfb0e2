//! Study designs beyond the grid (`[[zip]]`, `[design]`) and resuming: the plans they make,
//! their errors at the sweep file's line, and a sweep killed halfway that finishes without
//! rerunning its finished runs, with the same `sweep.csv` as an uninterrupted one.

use ringnet::record::{Control, RunOutput};
use ringnet::scenario::{Scenario, ScenarioError};
use ringnet::sweep::{self, SweepOptions};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("scenarios")
}

fn plan_err(src: &str) -> ScenarioError {
    let e = sweep::plan_str(src, "s.toml", &scenarios()).unwrap_err();
    e.downcast::<ScenarioError>()
        .unwrap_or_else(|e| panic!("not a ScenarioError: {e:#}"))
}

const ZIPPED: &str = r#"
base = "valid.toml"
[[parameter]]
key = "run.duration_s"
values = [0.01, 0.02]
[[zip]]
keys = ["model.pull_speed_mps", "model.bar_radius_m"]
values = [[0.001, 0.01], [0.002, 0.012], [0.003, 0.014]]
"#;

#[test]
fn zipped_keys_change_together_in_the_product() {
    let plan = sweep::plan_str(ZIPPED, "s.toml", &scenarios()).unwrap();
    assert_eq!(plan.runs.len(), 6, "2 durations × 3 zipped rows");
    let keys: Vec<&str> = plan.parameters.iter().map(|p| p.key.as_str()).collect();
    assert_eq!(
        keys,
        [
            "run.duration_s",
            "model.pull_speed_mps",
            "model.bar_radius_m"
        ]
    );
    // The parameter varies slowest; the zipped pair moves as one.
    let row = |i: usize| -> Vec<String> {
        plan.runs[i]
            .assignments
            .iter()
            .map(|(_, v)| sweep::value_text(v))
            .collect()
    };
    assert_eq!(row(0), ["0.01", "0.001", "0.01"]);
    assert_eq!(row(1), ["0.01", "0.002", "0.012"]);
    assert_eq!(row(5), ["0.02", "0.003", "0.014"]);
    assert_eq!(plan.runs[4].scenario.run.duration_s, 0.02);
}

const LHS: &str = r#"
base = "valid.toml"
[design]
kind = "lhs"
samples = 8
seed = 7
[[design.range]]
key = "model.pull_speed_mps"
min = 0.01
max = 0.05
[[design.range]]
key = "model.friction"
min = 0.1
max = 0.3
"#;

#[test]
fn a_latin_hypercube_design_puts_one_run_in_each_stratum_of_each_key() {
    let plan = sweep::plan_str(LHS, "s.toml", &scenarios()).unwrap();
    assert_eq!(plan.runs.len(), 8);
    for (j, (lo, hi)) in [(0.01, 0.05), (0.1, 0.3)].into_iter().enumerate() {
        let mut strata: Vec<usize> = plan
            .runs
            .iter()
            .map(|r| {
                let x = r.assignments[j].1.as_float().unwrap();
                assert!((lo..hi).contains(&x), "{x} outside {lo} … {hi}");
                ((x - lo) / (hi - lo) * 8.0) as usize
            })
            .collect();
        strata.sort_unstable();
        assert_eq!(strata, (0..8).collect::<Vec<_>>(), "key {j}");
    }
    // The seed alone decides the points.
    let again = sweep::plan_str(LHS, "s.toml", &scenarios()).unwrap();
    let names = |p: &sweep::SweepPlan| -> Vec<String> {
        p.runs.iter().map(|r| r.dir_name.clone()).collect()
    };
    assert_eq!(names(&plan), names(&again));
    let other = sweep::plan_str(&LHS.replace("seed = 7", "seed = 8"), "s.toml", &scenarios());
    assert_ne!(names(&plan), names(&other.unwrap()));
}

#[test]
fn sobol_and_random_designs_plan_their_samples() {
    for kind in ["sobol", "random"] {
        let plan = sweep::plan_str(
            &LHS.replace("\"lhs\"", &format!("{kind:?}")),
            "s.toml",
            &scenarios(),
        )
        .unwrap();
        assert_eq!(plan.runs.len(), 8, "{kind}");
    }
}

#[test]
fn bad_designs_are_reported_at_the_sweep_file_line() {
    let e = plan_err(&LHS.replace("kind = \"lhs\"", "kind = \"grid\""));
    assert!(e.to_string().contains("unknown variant `grid`"), "{e}");
    let e = plan_err(&LHS.replace("samples = 8", "samples = 0"));
    assert_eq!(
        (e.diagnostics[0].line, e.diagnostics[0].path.as_str()),
        (3, "design"),
        "{e}"
    );
    assert!(e.to_string().contains("samples = 0"), "{e}");
    let e = plan_err(&LHS.replace("max = 0.3", "max = 0.05"));
    assert!(e.to_string().contains("min ≤ max"), "{e}");
    // A value the scenario's own checks refuse points at the design.
    let e = plan_err(&LHS.replace("min = 0.01", "min = -0.05"));
    assert_eq!(e.diagnostics[0].path, "model.pull_speed_mps", "{e}");
    assert_eq!(e.diagnostics[0].line, 3, "{e}");
    // Zips: one value per key, and no key in two factors.
    let e = plan_err(&ZIPPED.replace("[0.003, 0.014]", "[0.003]"));
    assert!(
        e.to_string().contains("values[2] has 1 values for 2 keys"),
        "{e}"
    );
    assert_eq!(e.diagnostics[0].path, "zip[0]", "{e}");
    let e = plan_err(&ZIPPED.replace("model.bar_radius_m", "run.duration_s"));
    assert!(e.to_string().contains("swept twice"), "{e}");
}

/// A fast stand-in experiment that counts its runs.
static RUNS: AtomicUsize = AtomicUsize::new(0);
fn counting(sc: &Scenario, _ctl: &mut Control<'_>) -> anyhow::Result<RunOutput> {
    RUNS.fetch_add(1, Ordering::SeqCst);
    let model = serde_json::to_value(&sc.model)?;
    let mut s = serde_json::Map::new();
    s.insert(
        "peak_impact_force_n".into(),
        (model["pull_speed_mps"].as_f64().unwrap_or(0.0) * 1e5).into(),
    );
    s.insert("digest".into(), "0x0123456789abcdef".into());
    Ok(RunOutput {
        summary: s,
        ..Default::default()
    })
}

#[test]
fn a_sweep_run_again_resumes_and_force_reruns_everything() {
    let tmp = tempfile::tempdir().unwrap();
    let plan = sweep::plan_str(LHS, "s.toml", &scenarios()).unwrap();
    let mut opts = SweepOptions {
        out_dir: tmp.path().join("s"),
        threads: 2,
        force: false,
        progress: false,
    };
    let no = AtomicBool::new(false);
    RUNS.store(0, Ordering::SeqCst);
    let first = sweep::execute(&plan, &opts, &no, &counting).unwrap();
    assert_eq!((RUNS.load(Ordering::SeqCst), first.resumed), (8, 0));
    let csv = std::fs::read(tmp.path().join("s/sweep.csv")).unwrap();
    // Lose two runs (as if the sweep had been killed before them), then run again.
    for r in [&plan.runs[2], &plan.runs[6]] {
        std::fs::remove_dir_all(tmp.path().join("s").join(&r.dir_name)).unwrap();
    }
    RUNS.store(0, Ordering::SeqCst);
    let second = sweep::execute(&plan, &opts, &no, &counting).unwrap();
    assert_eq!((RUNS.load(Ordering::SeqCst), second.resumed), (2, 6));
    assert_eq!(std::fs::read(tmp.path().join("s/sweep.csv")).unwrap(), csv);
    // `force` reruns every run; another sweep file is refused.
    opts.force = true;
    RUNS.store(0, Ordering::SeqCst);
    assert_eq!(
        sweep::execute(&plan, &opts, &no, &counting)
            .unwrap()
            .resumed,
        0
    );
    assert_eq!(RUNS.load(Ordering::SeqCst), 8);
    opts.force = false;
    let other = sweep::plan_str(ZIPPED, "s.toml", &scenarios()).unwrap();
    let e = sweep::execute(&other, &opts, &no, &counting).unwrap_err();
    assert!(e.to_string().contains("--force"), "{e}");
}

fn quick_sweep(dir: &Path) -> PathBuf {
    let base = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../examples/scenarios/rockfall_quick.toml")
        .canonicalize()
        .unwrap();
    let file = dir.join("offsets.toml");
    std::fs::write(
        &file,
        format!(
            "base = {:?}\n[[parameter]]\nkey = \"model.boulder.offset_m\"\n\
             values = [-0.2, -0.12, -0.04, 0.04, 0.12, 0.2]\n",
            base.display().to_string()
        ),
    )
    .unwrap();
    file
}

fn finished(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<(String, Vec<u8>)> = entries
        .filter_map(|e| {
            let e = e.ok()?;
            let name = e.file_name().to_string_lossy().to_string();
            let s = std::fs::read(e.path().join("summary.json")).ok()?;
            name.starts_with("run_").then_some((name, s))
        })
        .collect();
    v.sort();
    v
}

/// The real command, killed with SIGKILL (no chance to clean up) after some runs finished,
/// then run again: the finished runs are read back (their `summary.json`, with its wall
/// time, is untouched), the rest run, and `sweep.csv` equals an uninterrupted sweep's.
#[test]
fn a_sweep_killed_halfway_finishes_without_rerunning_finished_runs() {
    let exe = env!("CARGO_BIN_EXE_ringnet");
    let tmp = tempfile::tempdir().unwrap();
    let file = quick_sweep(tmp.path());
    let whole = tmp.path().join("whole");
    let st = Command::new(exe)
        .args(["-q", "sweep"])
        .arg(&file)
        .arg("--out")
        .arg(&whole)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(st.success());

    let cut = tmp.path().join("cut");
    let mut child = Command::new(exe)
        .args(["-q", "sweep", "--threads", "1"])
        .arg(&file)
        .arg("--out")
        .arg(&cut)
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while finished(&cut).len() < 2 {
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "no runs finished"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = finished(&cut);
    assert!(
        (2..6).contains(&before.len()),
        "{} runs finished before the kill",
        before.len()
    );

    let out = Command::new(exe)
        .args(["-q", "sweep"])
        .arg(&file)
        .arg("--out")
        .arg(&cut)
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains(&format!(
            "({} of them from the earlier, interrupted sweep)",
            before.len()
        )),
        "{text}"
    );
    let after = finished(&cut);
    assert_eq!(after.len(), 6);
    for (name, bytes) in &before {
        let now = &after.iter().find(|(n, _)| n == name).unwrap().1;
        assert_eq!(now, bytes, "{name} was rerun");
    }
    assert!(
        std::fs::read_dir(&cut).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .ends_with(".partial")),
        "a partial run folder was left behind"
    );
    assert_eq!(
        std::fs::read(cut.join("sweep.csv")).unwrap(),
        std::fs::read(whole.join("sweep.csv")).unwrap()
    );
}
