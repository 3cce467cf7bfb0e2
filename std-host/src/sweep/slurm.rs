//! Sweeps on a Slurm cluster: the plan and an `sbatch` job-array script written into the
//! output folder, one array task per run (`ringnet sweep-task <dir> <index>`), and
//! `ringnet sweep collect <dir>`, which assembles the same `sweep.csv` and plots a local
//! sweep writes, names the missing and failed runs and can resubmit just those.
//!
//! The output folder is self-contained, so every task (on any node of a shared file system)
//! plans the same runs: `plan/sweep.toml` is the sweep file with `base = "base.toml"`, and
//! `plan/base.toml` the base scenario. Every run is checked when the folder is written; a
//! task reads the plan without the model checks and checks its own run in full. Each task
//! writes its run's folder under the name a
//! local sweep gives it, atomically, so a local sweep and a Slurm sweep of one file give the
//! same bits in `sweep.csv`.

use super::execute::{finished_run, results_on_disk, run_one, write_tables, SWEEP_FILE};
use super::{experiment_runner, RunStatus, SweepPlan};
use crate::output::atomic;
use crate::run::check_out_dir;
use crate::scenario;
use anyhow::{bail, Context};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// The job-array script in the output folder.
pub const JOB_SCRIPT: &str = "job.sh";
/// The folder of the self-contained plan.
pub const PLAN_DIR: &str = "plan";
/// The folder of the tasks' logs and the submitted job ids.
pub const SLURM_DIR: &str = "slurm";
const JOBS_FILE: &str = "jobs.txt";

/// How the job array is asked for.
#[derive(Clone, Debug, Default)]
pub struct SlurmOptions {
    /// `--partition` (absent: the cluster's default).
    pub partition: Option<String>,
    /// `--time`, e.g. `1:00:00` (absent: the partition's default).
    pub time: Option<String>,
    /// `--cpus-per-task`; each run then steps on that many threads (same bits).
    pub cpus_per_task: u32,
    /// Most tasks running at once (`--array=…%N`; absent: no limit).
    pub throttle: Option<u32>,
    /// Write rather than submit.
    pub dry_run: bool,
    /// Write into an existing, non-empty folder.
    pub force: bool,
}

/// What [`prepare`] wrote and, unless a dry run, the submitted job's id.
#[derive(Clone, Debug)]
pub struct Submission {
    /// The job-array script.
    pub script: PathBuf,
    /// Number of array tasks.
    pub tasks: usize,
    /// The job id `sbatch` gave (absent for a dry run).
    pub job_id: Option<String>,
}

fn shell_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// The text of the job-array script for `tasks` runs of the sweep in `dir`.
pub fn job_script(dir: &Path, exe: &Path, name: &str, tasks: usize, opts: &SlurmOptions) -> String {
    let dir_s = dir.display().to_string();
    let mut s = String::from("#!/bin/bash\n");
    s.push_str(&format!(
        "# ringnet sweep as a Slurm job array: task i runs run i of the sweep in\n# {dir_s}.\n\
         # Submit again with `sbatch --array=3,7 {JOB_SCRIPT}` for single runs, or collect with\n\
         # `ringnet sweep collect <dir> [--resubmit]`.\n"
    ));
    let throttle = opts.throttle.map(|n| format!("%{n}")).unwrap_or_default();
    s.push_str(&format!("#SBATCH --job-name=ringnet-{name}\n"));
    s.push_str(&format!("#SBATCH --array=1-{tasks}{throttle}\n"));
    s.push_str(&format!(
        "#SBATCH --output={dir_s}/{SLURM_DIR}/task-%a.out\n"
    ));
    s.push_str(&format!(
        "#SBATCH --cpus-per-task={}\n",
        opts.cpus_per_task.max(1)
    ));
    if let Some(p) = &opts.partition {
        s.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    if let Some(t) = &opts.time {
        s.push_str(&format!("#SBATCH --time={t}\n"));
    }
    s.push_str("set -euo pipefail\n");
    s.push_str(&format!(
        "exec {} sweep-task {} \"$SLURM_ARRAY_TASK_ID\" --threads {}\n",
        shell_quote(&exe.display().to_string()),
        shell_quote(&dir_s),
        opts.cpus_per_task.max(1)
    ));
    s
}

/// Writes the plan, the copy of the sweep file and the job script into `dir`, then submits
/// the array with `sbatch` (unless `opts.dry_run`).
pub fn prepare(plan: &SweepPlan, dir: &Path, opts: &SlurmOptions) -> anyhow::Result<Submission> {
    let same = std::fs::read_to_string(dir.join(SWEEP_FILE)).is_ok_and(|s| s == plan.source);
    if !same {
        check_out_dir(dir, opts.force)?;
    }
    std::fs::create_dir_all(dir.join(PLAN_DIR))
        .with_context(|| format!("cannot create {}", dir.join(PLAN_DIR).display()))?;
    std::fs::create_dir_all(dir.join(SLURM_DIR))
        .with_context(|| format!("cannot create {}", dir.join(SLURM_DIR).display()))?;
    let dir = dir
        .canonicalize()
        .with_context(|| format!("cannot resolve {}", dir.display()))?;
    atomic::write_bytes(&dir.join(SWEEP_FILE), plan.source.as_bytes())?;
    let base = std::fs::read(&plan.base)
        .with_context(|| format!("cannot read {}", plan.base.display()))?;
    atomic::write_bytes(&dir.join(PLAN_DIR).join("base.toml"), &base)?;
    let mut table: toml::Table =
        toml::from_str(&plan.source).context("cannot read the sweep file as a TOML table")?;
    table.insert("base".into(), toml::Value::String("base.toml".into()));
    let text = toml::to_string(&table).context("cannot write the plan's sweep file")?;
    atomic::write_bytes(&dir.join(PLAN_DIR).join(SWEEP_FILE), text.as_bytes())?;
    // The plan must reproduce the runs exactly, or tasks would run other scenarios.
    let replanned = super::plan_checked_before(&dir.join(PLAN_DIR).join(SWEEP_FILE))?;
    let same_runs = replanned.runs.len() == plan.runs.len()
        && replanned
            .runs
            .iter()
            .zip(&plan.runs)
            .all(|(a, b)| a.dir_name == b.dir_name && a.scenario.source == b.scenario.source);
    if !same_runs {
        bail!(
            "the plan written into {} does not reproduce the sweep's runs",
            dir.display()
        );
    }
    let exe = std::env::current_exe().context("cannot find the ringnet executable")?;
    let name = plan
        .runs
        .first()
        .map_or("sweep".to_string(), |r| r.scenario.meta.name.clone());
    let script = dir.join(JOB_SCRIPT);
    atomic::write_bytes(
        &script,
        job_script(&dir, &exe, &name, plan.runs.len(), opts).as_bytes(),
    )?;
    let job_id = if opts.dry_run {
        None
    } else {
        Some(submit(&dir, None)?)
    };
    Ok(Submission {
        script,
        tasks: plan.runs.len(),
        job_id,
    })
}

/// Indices as Slurm writes array ranges: `1-3,5,7-9` (sorted, each once).
pub fn index_ranges(indices: &[usize]) -> String {
    let mut v = indices.to_vec();
    v.sort_unstable();
    v.dedup();
    let mut parts = Vec::new();
    let mut i = 0;
    while i < v.len() {
        let start = v[i];
        while i + 1 < v.len() && v[i + 1] == v[i] + 1 {
            i += 1;
        }
        parts.push(if v[i] == start {
            start.to_string()
        } else {
            format!("{start}-{}", v[i])
        });
        i += 1;
    }
    parts.join(",")
}

/// Submits the job script of `dir` (all its tasks, or only `indices`); returns the job id.
pub fn submit(dir: &Path, indices: Option<&[usize]>) -> anyhow::Result<String> {
    let mut cmd = Command::new("sbatch");
    cmd.arg("--parsable").current_dir(dir);
    if let Some(ix) = indices {
        cmd.arg(format!("--array={}", index_ranges(ix)));
    }
    cmd.arg(JOB_SCRIPT);
    let out = cmd
        .output()
        .context("cannot start sbatch (is Slurm installed and on PATH?)")?;
    if !out.status.success() {
        bail!(
            "sbatch failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let text = String::from_utf8_lossy(&out.stdout);
    // `--parsable` prints `jobid` or `jobid;cluster`.
    let id = text.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        bail!("sbatch printed {text:?}, not a job id");
    }
    let jobs = dir.join(SLURM_DIR).join(JOBS_FILE);
    let mut all = std::fs::read_to_string(&jobs).unwrap_or_default();
    all.push_str(&id);
    all.push('\n');
    atomic::write_bytes(&jobs, all.as_bytes())?;
    Ok(id)
}

/// The plan of a prepared sweep folder (its runs were checked when it was written).
pub fn load_plan(dir: &Path) -> anyhow::Result<SweepPlan> {
    let file = dir.join(PLAN_DIR).join(SWEEP_FILE);
    if !file.exists() {
        bail!(
            "{} has no {}/{SWEEP_FILE}: not a folder written by `ringnet sweep --slurm`",
            dir.display(),
            PLAN_DIR
        );
    }
    super::plan_checked_before(&file)
}

/// `ringnet sweep-task <dir> <index>`: runs run `index` (1-based) of the sweep in `dir` into
/// its folder, unless it finished earlier. Returns how it ended.
pub fn run_task(
    dir: &Path,
    index: usize,
    threads: usize,
    cancel: &AtomicBool,
) -> anyhow::Result<RunStatus> {
    let plan = load_plan(dir)?;
    let Some(pr) = index.checked_sub(1).and_then(|i| plan.runs.get(i)) else {
        bail!(
            "index {index} is not a run of the sweep in {} (allowed: 1 … {})",
            dir.display(),
            plan.runs.len()
        );
    };
    if finished_run(pr, dir).is_some() {
        log::info!("run {index} ({}) finished earlier", pr.dir_name);
        return Ok(RunStatus::Complete);
    }
    // The plan was read without the model checks; check this run's scenario in full.
    let checked = scenario::parse_str(&pr.scenario.source, &pr.scenario.file)?;
    let pr = &super::PlannedRun {
        scenario: checked,
        ..pr.clone()
    };
    let pool = crate::parallel::Pool::new(threads.max(1))?;
    let r = run_one(pr, dir, cancel, &experiment_runner, &pool);
    log::info!("run {index} ({}): {}", pr.dir_name, r.status.text());
    Ok(r.status)
}

/// What [`collect`] found.
#[derive(Clone, Debug)]
pub struct Collection {
    /// Runs in the sweep.
    pub total: usize,
    /// Indices (1-based) of the complete runs.
    pub complete: Vec<usize>,
    /// Indices of runs with no complete folder yet (not run, running or interrupted).
    pub missing: Vec<usize>,
    /// Indices and messages of failed runs.
    pub failed: Vec<(usize, String)>,
    /// The tables and plots written.
    pub files: Vec<PathBuf>,
    /// The job id of a resubmission of the missing and failed runs.
    pub resubmitted: Option<String>,
}

/// Waits until none of the jobs submitted from `dir` is in the queue (`squeue`), or
/// `timeout` has passed.
pub fn wait_for_jobs(dir: &Path, timeout: Duration) -> anyhow::Result<()> {
    let ids: Vec<String> = std::fs::read_to_string(dir.join(SLURM_DIR).join(JOBS_FILE))
        .unwrap_or_default()
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.trim().to_string())
        .collect();
    if ids.is_empty() {
        return Ok(());
    }
    let start = Instant::now();
    loop {
        let out = Command::new("squeue")
            .args(["-h", "-o", "%i", "-j", &ids.join(",")])
            .output()
            .context("cannot start squeue (is Slurm installed and on PATH?)")?;
        // squeue refuses job ids it no longer knows: those jobs are over.
        let queued =
            out.status.success() && !String::from_utf8_lossy(&out.stdout).trim().is_empty();
        if !queued {
            return Ok(());
        }
        if start.elapsed() > timeout {
            bail!(
                "jobs {} still queued after {:.0} s",
                ids.join(","),
                timeout.as_secs_f64()
            );
        }
        std::thread::sleep(Duration::from_secs(1));
    }
}

/// `ringnet sweep collect <dir>`: the tables and plots from the finished runs, the missing and
/// failed ones named, and with `resubmit` those submitted again.
pub fn collect(dir: &Path, resubmit: bool) -> anyhow::Result<Collection> {
    let plan = load_plan(dir)?;
    let results = results_on_disk(&plan, dir);
    let files = write_tables(&plan, &results, dir)?;
    let mut c = Collection {
        total: plan.runs.len(),
        complete: Vec::new(),
        missing: Vec::new(),
        failed: Vec::new(),
        files,
        resubmitted: None,
    };
    for r in &results {
        match &r.status {
            RunStatus::Complete => c.complete.push(r.index),
            RunStatus::Failed(m) => c.failed.push((r.index, m.clone())),
            RunStatus::Interrupted | RunStatus::Skipped => c.missing.push(r.index),
        }
    }
    if resubmit {
        let mut again: Vec<usize> = c.missing.clone();
        again.extend(c.failed.iter().map(|(i, _)| *i));
        again.sort_unstable();
        if !again.is_empty() {
            c.resubmitted = Some(submit(dir, Some(&again))?);
        }
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_print_as_slurm_ranges() {
        assert_eq!(index_ranges(&[5, 1, 2, 3, 9, 7, 8, 3]), "1-3,5,7-9");
        assert_eq!(index_ranges(&[4]), "4");
        assert_eq!(index_ranges(&[]), "");
    }

    #[test]
    fn the_job_script_runs_one_task_per_array_index() {
        let opts = SlurmOptions {
            partition: Some("debug".into()),
            time: Some("1:00:00".into()),
            cpus_per_task: 2,
            throttle: Some(4),
            ..Default::default()
        };
        let s = job_script(
            Path::new("/shared/it's"),
            Path::new("/opt/ringnet"),
            "t",
            16,
            &opts,
        );
        assert!(s.starts_with("#!/bin/bash\n"));
        for line in [
            "#SBATCH --array=1-16%4",
            "#SBATCH --partition=debug",
            "#SBATCH --time=1:00:00",
            "#SBATCH --cpus-per-task=2",
            "#SBATCH --output=/shared/it's/slurm/task-%a.out",
            "exec '/opt/ringnet' sweep-task '/shared/it'\\''s' \"$SLURM_ARRAY_TASK_ID\" --threads 2",
        ] {
            assert!(s.lines().any(|l| l == line), "{line} not in\n{s}");
        }
    }
}
