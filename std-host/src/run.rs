//! `ringnet run`: load and check a scenario, run its experiment with a progress display and
//! Ctrl-C handling, write every output.
//!
//! Nothing is written for an invalid scenario. An existing output folder that is not empty
//! is refused unless `force` is set (then files of the same names are replaced and old
//! ParaView frames removed; nothing else is deleted).

use crate::experiments;
use crate::instruments::LiveTap;
use crate::output::{self, RunMeta};
use crate::parallel::Pool;
use crate::record::{Control, RunOutput};
use crate::scenario::{self, Scenario};
use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{Map, Value};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// How `ringnet run` was asked to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output folder.
    pub out_dir: PathBuf,
    /// Write into an existing, non-empty output folder.
    pub force: bool,
    /// Show progress (a bar on a terminal, else a log line every [`PLAIN_PROGRESS_EVERY`]).
    pub progress: bool,
    /// Threads for each step (1: serial; the results are the same bits for any number).
    pub threads: usize,
}

/// What a finished run wrote.
#[derive(Clone, Debug)]
pub struct RunReport {
    /// Output folder.
    pub out_dir: PathBuf,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// False if the run was interrupted.
    pub complete: bool,
    /// Wall-clock time of the simulation, s.
    pub wall_s: f64,
    /// The summary as written to `summary.json`.
    pub summary: Map<String, Value>,
}

/// Interval between plain progress lines when no bar can be shown.
pub const PLAIN_PROGRESS_EVERY: Duration = Duration::from_secs(2);

/// Refuses an output folder that exists and is not empty (unless `force`), or that is a file.
pub fn check_out_dir(dir: &Path, force: bool) -> anyhow::Result<()> {
    if dir.exists() {
        if !dir.is_dir() {
            bail!("output path {} exists and is not a folder", dir.display());
        }
        let non_empty = std::fs::read_dir(dir)
            .with_context(|| format!("cannot read output folder {}", dir.display()))?
            .next()
            .is_some();
        if non_empty && !force {
            bail!(
                "output folder {} exists and is not empty (use --force to write into it)",
                dir.display()
            );
        }
    }
    Ok(())
}

/// A progress display for one run: an indicatif bar on a terminal, plain log lines every
/// [`PLAIN_PROGRESS_EVERY`] otherwise (as in CI), nothing if disabled.
pub struct Progress {
    bar: Option<ProgressBar>,
    start: Instant,
    last_line: Instant,
    plain: bool,
}

/// The run progress bar: elapsed time, bar, percentage, simulated time and real-time factor, ETA.
pub const BAR_TEMPLATE: &str =
    "{spinner} [{elapsed_precise}] {wide_bar} {percent:>3}% {msg} ETA {eta}";

/// Bar resolution (positions per run).
const STEPS: u64 = 10_000;

impl Progress {
    /// A display; `show = false` shows nothing.
    pub fn new(show: bool) -> Self {
        let now = Instant::now();
        if !show {
            return Progress {
                bar: None,
                start: now,
                last_line: now,
                plain: false,
            };
        }
        let bar = ProgressBar::new(STEPS);
        let plain = bar.is_hidden();
        if !plain {
            let style = ProgressStyle::with_template(BAR_TEMPLATE)
                .unwrap_or_else(|_| ProgressStyle::default_bar());
            bar.set_style(style);
        }
        Progress {
            bar: Some(bar),
            start: now,
            last_line: now,
            plain,
        }
    }

    /// Reports simulated time `t` of a planned `t_end`, s.
    pub fn update(&mut self, t: f64, t_end: f64) {
        let Some(bar) = &self.bar else { return };
        let frac = if t_end > 0.0 && t.is_finite() {
            (t / t_end).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let wall = self.start.elapsed().as_secs_f64();
        let rtf = if wall > 0.0 { t / wall } else { 0.0 };
        let msg = format!("t = {t:.4} / {t_end:.4} s, {rtf:.3e}× real time");
        if self.plain {
            if self.last_line.elapsed() >= PLAIN_PROGRESS_EVERY {
                self.last_line = Instant::now();
                let eta = if frac > 0.0 {
                    format!("{:.0} s", wall * (1.0 - frac) / frac)
                } else {
                    "?".into()
                };
                log::info!("{:5.1} % {msg}, ETA {eta}", frac * 100.0);
            }
        } else {
            bar.set_position((frac * STEPS as f64) as u64);
            bar.set_message(msg);
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// Runs the scenario's experiment; returns its output and the wall-clock time, s.
pub fn simulate(
    sc: &Scenario,
    progress: &mut dyn FnMut(f64, f64),
    cancel: &AtomicBool,
) -> anyhow::Result<(RunOutput, f64)> {
    simulate_with(sc, &Pool::Serial, progress, cancel)
}

/// [`simulate`] with the step stages on `pool`'s threads.
pub fn simulate_with(
    sc: &Scenario,
    pool: &Pool,
    progress: &mut dyn FnMut(f64, f64),
    cancel: &AtomicBool,
) -> anyhow::Result<(RunOutput, f64)> {
    simulate_live(sc, pool, progress, cancel, None)
}

/// [`simulate_with`], handing the instrument stream to `live` as it is recorded (see
/// [`crate::instruments::LiveTap`]; the outputs are the same).
pub fn simulate_live(
    sc: &Scenario,
    pool: &Pool,
    progress: &mut dyn FnMut(f64, f64),
    cancel: &AtomicBool,
    live: Option<LiveTap>,
) -> anyhow::Result<(RunOutput, f64)> {
    let start = Instant::now();
    let mut ctl = Control {
        progress,
        cancel,
        executor: pool,
        live,
    };
    let out = experiments::run(&sc.model, &sc.run, sc.instruments.as_ref(), &mut ctl)
        .with_context(|| format!("scenario {:?} ({})", sc.meta.name, sc.file))?;
    Ok((out, start.elapsed().as_secs_f64()))
}

/// Writes a run's outputs into `dir`, plus a copy of the scenario as `scenario.toml`.
pub fn write_outputs(
    sc: &Scenario,
    dir: &Path,
    out: &RunOutput,
    wall_s: f64,
) -> anyhow::Result<Vec<PathBuf>> {
    let meta = RunMeta {
        scenario: sc.meta.name.clone(),
        wall_s,
    };
    let mut files = output::write_all(dir, out, &sc.output, &meta)?;
    let copy = dir.join("scenario.toml");
    output::atomic::write_bytes(&copy, sc.source.as_bytes())?;
    files.push(copy);
    Ok(files)
}

/// `ringnet run`: everything from the scenario file to the written outputs.
pub fn run_file(path: &Path, opts: &RunOptions, cancel: &AtomicBool) -> anyhow::Result<RunReport> {
    let sc = scenario::load(path).map_err(crate::Error::Scenario)?;
    run_scenario(&sc, opts, cancel)
}

/// `ringnet run` for a scenario already loaded.
pub fn run_scenario(
    sc: &Scenario,
    opts: &RunOptions,
    cancel: &AtomicBool,
) -> anyhow::Result<RunReport> {
    check_out_dir(&opts.out_dir, opts.force)?;
    let created = !opts.out_dir.exists();
    std::fs::create_dir_all(&opts.out_dir)
        .map_err(|e| crate::Error::io(&opts.out_dir, e))
        .context("cannot create the output folder")?;
    log::info!(
        "running scenario {:?} from {} for up to {} s",
        sc.meta.name,
        sc.file,
        sc.run.duration_s
    );
    let pool = Pool::new(opts.threads)?;
    let mut progress = Progress::new(opts.progress);
    let result = simulate_with(sc, &pool, &mut |t, t_end| progress.update(t, t_end), cancel);
    progress.finish();
    let (out, wall_s) = match result {
        Ok(r) => r,
        Err(e) => {
            if created {
                // Leave nothing behind for a run that produced nothing.
                let _ = std::fs::remove_dir(&opts.out_dir);
            }
            return Err(e);
        }
    };
    if out.interrupted {
        log::warn!("interrupted: writing what the run has, marked incomplete");
    }
    let files = write_outputs(sc, &opts.out_dir, &out, wall_s)?;
    let summary = output::summary::summary_value(
        &out,
        &RunMeta {
            scenario: sc.meta.name.clone(),
            wall_s,
        },
    );
    Ok(RunReport {
        out_dir: opts.out_dir.clone(),
        files,
        complete: !out.interrupted,
        wall_s,
        summary,
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn progress_templates_are_valid() {
        for t in [super::BAR_TEMPLATE, crate::sweep::BAR_TEMPLATE] {
            assert!(indicatif::ProgressStyle::with_template(t).is_ok(), "{t}");
        }
    }
}
