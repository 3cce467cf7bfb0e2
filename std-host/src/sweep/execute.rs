//! Running a planned sweep: every run in parallel on its own thread, each writing its own
//! folder, then the sweep's tables and plots ([`super::report`]).

use super::report::{point_table, sweep_table, write_sweep_plots};
use super::{PlannedRun, SweepPlan};
use crate::output;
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
    /// Write into an existing, non-empty output folder.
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
}

/// The experiment a sweep runs for each scenario ([`crate::experiments::run`] in the
/// command; tests pass their own).
pub type Runner = dyn Fn(&Scenario, &mut Control<'_>) -> anyhow::Result<RunOutput> + Sync;

/// The real experiment.
pub fn experiment_runner(sc: &Scenario, ctl: &mut Control<'_>) -> anyhow::Result<RunOutput> {
    crate::experiments::run(&sc.model, &sc.run, sc.instruments.as_ref(), ctl)
}

fn run_one(pr: &PlannedRun, root: &Path, cancel: &AtomicBool, runner: &Runner) -> RunResult {
    if cancel.load(Ordering::Relaxed) {
        return RunResult {
            index: pr.index,
            status: RunStatus::Skipped,
            summary: None,
        };
    }
    let dir = root.join(&pr.dir_name);
    let start = Instant::now();
    let mut progress = |_: f64, _: f64| {};
    // A sweep runs its runs in parallel; each run steps on its own thread.
    let mut ctl = Control {
        progress: &mut progress,
        cancel,
        executor: &crate::parallel::Pool::Serial,
    };
    let res = runner(&pr.scenario, &mut ctl).and_then(|out| {
        let wall_s = start.elapsed().as_secs_f64();
        write_outputs(&pr.scenario, &dir, &out, wall_s)?;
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
            if std::fs::create_dir_all(&dir).is_ok() {
                let _ = output::atomic::write_bytes(
                    &dir.join("error.txt"),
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

/// Runs every planned run (in parallel), then writes the tables and the sweep plots.
pub fn execute(
    plan: &SweepPlan,
    opts: &SweepOptions,
    cancel: &AtomicBool,
    runner: &Runner,
) -> anyhow::Result<SweepReport> {
    check_out_dir(&opts.out_dir, opts.force)?;
    std::fs::create_dir_all(&opts.out_dir)
        .with_context(|| format!("cannot create output folder {}", opts.out_dir.display()))?;
    output::atomic::write_bytes(&opts.out_dir.join("sweep.toml"), plan.source.as_bytes())?;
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
            .map(|pr| {
                let r = run_one(pr, &opts.out_dir, cancel, runner);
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
    let mut files = Vec::new();
    // Without replicates `sweep.csv` lists the runs; with them it lists the points (median,
    // minimum and maximum of each figure over the copies) and `runs.csv` the runs.
    let (header, rows) = sweep_table(plan, &results);
    let runs_name = if plan.replicates.is_some() {
        "runs.csv"
    } else {
        "sweep.csv"
    };
    let csv_path = opts.out_dir.join(runs_name);
    output::csv::write_string_rows(&csv_path, &header, &rows)?;
    files.push(csv_path);
    if plan.replicates.is_some() {
        let (header, rows) = point_table(plan, &results);
        let csv_path = opts.out_dir.join("sweep.csv");
        output::csv::write_string_rows(&csv_path, &header, &rows)?;
        files.push(csv_path);
    }
    files.extend(write_sweep_plots(&opts.out_dir, plan, &results));
    Ok(SweepReport {
        out_dir: opts.out_dir.clone(),
        results,
        files,
    })
}
