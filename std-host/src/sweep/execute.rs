//! Running a planned sweep: every run in parallel on its own thread, each writing its own
//! folder, then the sweep's tables and plots ([`super::report`]).
//!
//! A run's folder appears whole or not at all: it is written under a temporary name and
//! renamed when complete. Running a sweep again into the folder of an earlier, interrupted
//! run of the same sweep file resumes it: a run whose folder holds a complete `summary.json`
//! for the same scenario text is read back, not rerun, and the tables are the same bits as
//! those of an uninterrupted sweep.

use super::report::{point_table, sweep_table, write_sweep_plots};
use super::{PlannedRun, SweepPlan};
use crate::output;
use crate::parallel::Pool;
use crate::record::{Control, RunOutput};
use crate::run::{check_out_dir, write_outputs};
use crate::scenario::Scenario;
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde_json::{Map, Value as Json};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// How a sweep is run.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Output folder.
    pub out_dir: PathBuf,
    /// Worker threads (0: one per core).
    pub threads: usize,
    /// Write into an existing, non-empty output folder, rerunning every run (without it, a
    /// folder holding the same sweep file is resumed).
    pub force: bool,
    /// Show progress.
    pub progress: bool,
}

/// The sweep progress bar: elapsed time, bar, runs done of all, ETA.
pub const BAR_TEMPLATE: &str = "[{elapsed_precise}] {wide_bar} {pos}/{len} runs, ETA {eta}";

/// How one run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum RunStatus {
    /// Ran to its end.
    Complete,
    /// Stopped by Ctrl-C; outputs marked incomplete.
    Interrupted,
    /// Not started (Ctrl-C came first).
    Skipped,
    /// Failed with this error.
    Failed(String),
}

impl RunStatus {
    /// The `status` cell of `sweep.csv`.
    pub fn text(&self) -> String {
        match self {
            RunStatus::Complete => "complete".into(),
            RunStatus::Interrupted => "interrupted".into(),
            RunStatus::Skipped => "skipped".into(),
            RunStatus::Failed(m) => format!("failed: {m}"),
        }
    }
}

/// One run's result.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// 1-based index.
    pub index: usize,
    /// How it ended.
    pub status: RunStatus,
    /// Its `summary.json` object (absent if it did not run).
    pub summary: Option<Map<String, Json>>,
}

/// What a sweep did.
#[derive(Clone, Debug)]
pub struct SweepReport {
    /// Output folder.
    pub out_dir: PathBuf,
    /// Per-run results, in index order.
    pub results: Vec<RunResult>,
    /// `sweep.csv` and the plots.
    pub files: Vec<PathBuf>,
    /// Runs read back from an earlier, interrupted sweep instead of being run.
    pub resumed: usize,
}

/// The experiment a sweep runs for each scenario ([`crate::experiments::run`] in the
/// command; tests pass their own).
pub type Runner = dyn Fn(&Scenario, &mut Control<'_>) -> anyhow::Result<RunOutput> + Sync;

/// The real experiment.
pub fn experiment_runner(sc: &Scenario, ctl: &mut Control<'_>) -> anyhow::Result<RunOutput> {
    crate::experiments::run(&sc.model, &sc.run, sc.instruments.as_ref(), ctl)
}

/// Runs one planned run into its folder under `root`, stepping on `executor`.
pub(super) fn run_one(
    pr: &PlannedRun,
    root: &Path,
    cancel: &AtomicBool,
    runner: &Runner,
    executor: &Pool,
) -> RunResult {
    if cancel.load(Ordering::Relaxed) {
        return RunResult {
            index: pr.index,
            status: RunStatus::Skipped,
            summary: None,
        };
    }
    let dir = root.join(&pr.dir_name);
    let partial = root.join(format!(".{}.partial", pr.dir_name));
    let start = Instant::now();
    let mut progress = |_: f64, _: f64| {};
    let mut ctl = Control {
        progress: &mut progress,
        cancel,
        executor,
        live: None,
    };
    let res = runner(&pr.scenario, &mut ctl).and_then(|out| {
        let wall_s = start.elapsed().as_secs_f64();
        remove_dir_if_any(&partial)?;
        write_outputs(&pr.scenario, &partial, &out, wall_s)?;
        replace_dir(&partial, &dir)?;
        let meta = output::RunMeta {
            scenario: pr.scenario.meta.name.clone(),
            wall_s,
        };
        Ok((out.interrupted, output::summary::summary_value(&out, &meta)))
    });
    match res {
        Ok((interrupted, summary)) => RunResult {
            index: pr.index,
            status: if interrupted {
                RunStatus::Interrupted
            } else {
                RunStatus::Complete
            },
            summary: Some(summary),
        },
        Err(e) => {
            let msg = format!("{e:#}");
            log::error!("run {} ({}): {msg}", pr.index, pr.dir_name);
            let _ = remove_dir_if_any(&partial);
            if remove_dir_if_any(&dir).is_ok() && std::fs::create_dir_all(&dir).is_ok() {
                let _ = output::atomic::write_bytes(
                    &dir.join(ERROR_FILE),
                    format!("{msg}\n").as_bytes(),
                );
            }
            RunResult {
                index: pr.index,
                status: RunStatus::Failed(msg.replace('\n', "; ")),
                summary: None,
            }
        }
    }
}

/// The file a failed run's folder holds instead of its outputs.
pub const ERROR_FILE: &str = "error.txt";

fn remove_dir_if_any(dir: &Path) -> anyhow::Result<()> {
    match std::fs::remove_dir_all(dir) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e).with_context(|| format!("cannot remove {}", dir.display())),
    }
}

/// Puts the finished folder `from` in the place of `to` (an older folder there, of a failed
/// or interrupted attempt, is removed first).
fn replace_dir(from: &Path, to: &Path) -> anyhow::Result<()> {
    remove_dir_if_any(to)?;
    std::fs::rename(from, to)
        .with_context(|| format!("cannot rename {} to {}", from.display(), to.display()))
}

/// The summary of a run that finished earlier: its folder holds a `summary.json` marked
/// complete and a `scenario.toml` equal to the planned scenario's text.
pub fn finished_run(pr: &PlannedRun, root: &Path) -> Option<Map<String, Json>> {
    let dir = root.join(&pr.dir_name);
    let scenario = std::fs::read_to_string(dir.join("scenario.toml")).ok()?;
    if scenario != pr.scenario.source {
        return None;
    }
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    let summary: Map<String, Json> = serde_json::from_str(&text).ok()?;
    (summary.get("complete") == Some(&Json::Bool(true))).then_some(summary)
}

/// What the folders under `root` say about each planned run: complete (read back), failed
/// (its `error.txt`), interrupted, or not there ([`RunStatus::Skipped`]).
pub fn results_on_disk(plan: &SweepPlan, root: &Path) -> Vec<RunResult> {
    plan.runs
        .iter()
        .map(|pr| {
            let dir = root.join(&pr.dir_name);
            let (status, summary) = if let Some(s) = finished_run(pr, root) {
                (RunStatus::Complete, Some(s))
            } else if let Ok(m) = std::fs::read_to_string(dir.join(ERROR_FILE)) {
                (RunStatus::Failed(m.trim_end().replace('\n', "; ")), None)
            } else if dir.join("summary.json").exists() {
                (RunStatus::Interrupted, None)
            } else {
                (RunStatus::Skipped, None)
            };
            RunResult {
                index: pr.index,
                status,
                summary,
            }
        })
        .collect()
}

/// Whether `dir` holds the output of this same sweep file (so it can be resumed).
fn same_sweep(dir: &Path, source: &str) -> bool {
    std::fs::read_to_string(dir.join(SWEEP_FILE)).is_ok_and(|s| s == source)
}

/// The copy of the sweep file in the output folder.
pub const SWEEP_FILE: &str = "sweep.toml";

/// Runs every planned run (in parallel), then writes the tables and the sweep plots.
pub fn execute(
    plan: &SweepPlan,
    opts: &SweepOptions,
    cancel: &AtomicBool,
    runner: &Runner,
) -> anyhow::Result<SweepReport> {
    let resuming = !opts.force && same_sweep(&opts.out_dir, &plan.source);
    if !resuming {
        check_out_dir(&opts.out_dir, opts.force)?;
    }
    std::fs::create_dir_all(&opts.out_dir)
        .with_context(|| format!("cannot create output folder {}", opts.out_dir.display()))?;
    output::atomic::write_bytes(&opts.out_dir.join(SWEEP_FILE), plan.source.as_bytes())?;
    let earlier: Vec<Option<Map<String, Json>>> = plan
        .runs
        .iter()
        .map(|pr| resuming.then(|| finished_run(pr, &opts.out_dir)).flatten())
        .collect();
    let resumed = earlier.iter().filter(|s| s.is_some()).count();
    if resuming {
        log::info!(
            "resuming the sweep in {}: {resumed} of {} runs finished earlier",
            opts.out_dir.display(),
            plan.runs.len()
        );
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()
        .context("cannot start the worker threads")?;
    let total = plan.runs.len();
    log::info!(
        "sweep of {total} runs on {} threads into {}",
        pool.current_num_threads(),
        opts.out_dir.display()
    );
    let bar = if opts.progress {
        ProgressBar::new(total as u64)
    } else {
        ProgressBar::hidden()
    };
    let plain = opts.progress && bar.is_hidden();
    if let Ok(style) = ProgressStyle::with_template(BAR_TEMPLATE) {
        bar.set_style(style);
    }
    let done = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<RunResult> = pool.install(|| {
        plan.runs
            .par_iter()
            .zip(earlier)
            // One run a job: runs take minutes, and rayon's default split hands each thread
            // a block of runs that no idle thread can take from (the punch study's last
            // runs went one after another on one core while the other waited).
            .with_max_len(1)
            .map(|(pr, earlier)| {
                let r = match earlier {
                    Some(summary) => RunResult {
                        index: pr.index,
                        status: RunStatus::Complete,
                        summary: Some(summary),
                    },
                    // A sweep runs its runs in parallel; each run steps on its own thread.
                    None => run_one(pr, &opts.out_dir, cancel, runner, &Pool::Serial),
                };
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                bar.inc(1);
                if plain {
                    log::info!("run {}/{total} {}: {}", n, pr.dir_name, r.status.text());
                }
                r
            })
            .collect()
    });
    bar.finish_and_clear();
    let files = write_tables(plan, &results, &opts.out_dir)?;
    Ok(SweepReport {
        out_dir: opts.out_dir.clone(),
        results,
        files,
        resumed,
    })
}

/// Writes `sweep.csv` (and with replicates `runs.csv`) and the sweep plots into `dir`.
pub fn write_tables(
    plan: &SweepPlan,
    results: &[RunResult],
    dir: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    // Without replicates `sweep.csv` lists the runs; with them it lists the points (median,
    // minimum and maximum of each figure over the copies) and `runs.csv` the runs.
    let (header, rows) = sweep_table(plan, results);
    let runs_name = if plan.replicates.is_some() {
        "runs.csv"
    } else {
        "sweep.csv"
    };
    let csv_path = dir.join(runs_name);
    output::csv::write_string_rows(&csv_path, &header, &rows)?;
    files.push(csv_path);
    if plan.replicates.is_some() {
        let (header, rows) = point_table(plan, results);
        let csv_path = dir.join("sweep.csv");
        output::csv::write_string_rows(&csv_path, &header, &rows)?;
        files.push(csv_path);
    }
    files.extend(write_sweep_plots(dir, plan, results));
    Ok(files)
}
