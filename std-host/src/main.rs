//! The `ringnet` command: run a scenario, check scenario files, run a parameter sweep (here
//! or on Slurm, with its array tasks and `collect`), decode an instrument stream, benchmark
//! the step, and play a stream to firmware (`hil`). The options are in `cli.rs`; each
//! subcommand has one handler here.
//!
//! Exit status: 0 done; 1 failed; 2 invalid input (a scenario or sweep file, or the command
//! line); 130 interrupted by Ctrl-C (the outputs are written and marked incomplete).

mod cli;

use clap::Parser;
use cli::{Cli, Command, HilArgs, SweepAction, SweepArgs};
use ringnet::scenario::ScenarioError;
use ringnet::{hil, run, scenario, streams, sweep};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// `ringnet sweep`: a local sweep, a Slurm submission, or `collect`.
fn sweep_command(args: SweepArgs, progress: bool) -> ExitCode {
    if let Some(SweepAction::Collect {
        dir,
        wait,
        wait_timeout,
        resubmit,
    }) = args.action
    {
        return collect_command(&dir, wait, wait_timeout, resubmit);
    }
    let (Some(file), Some(out)) = (args.sweep, args.out) else {
        eprintln!("error: give a sweep file and --out DIR");
        return ExitCode::from(2);
    };
    let slurm = args.slurm || args.slurm_dry_run;
    let slurm_only = args.partition.is_some()
        || args.time.is_some()
        || args.throttle.is_some()
        || args.cpus_per_task != 1;
    if slurm_only && !slurm {
        eprintln!(
            "error: --partition, --time, --cpus-per-task and --throttle are for Slurm sweeps \
             (add --slurm or --slurm-dry-run)"
        );
        return ExitCode::from(2);
    }
    let plan = match sweep::plan(&file) {
        Ok(p) => p,
        Err(e) => return fail(&e),
    };
    if slurm {
        let opts = sweep::slurm::SlurmOptions {
            partition: args.partition,
            time: args.time,
            cpus_per_task: args.cpus_per_task,
            throttle: args.throttle,
            dry_run: args.slurm_dry_run,
            force: args.force,
        };
        return slurm_command(&plan, &out, &opts);
    }
    install_ctrlc();
    let opts = sweep::SweepOptions {
        out_dir: out,
        threads: args.threads.unwrap_or(0),
        force: args.force,
        progress,
    };
    match sweep::execute(&plan, &opts, &CANCEL, &sweep::experiment_runner) {
        Ok(r) => {
            let failed = r
                .results
                .iter()
                .filter(|x| matches!(x.status, sweep::RunStatus::Failed(_)))
                .count();
            let complete = r
                .results
                .iter()
                .filter(|x| x.status == sweep::RunStatus::Complete)
                .count();
            let resumed = if r.resumed > 0 {
                format!(
                    " ({} of them from the earlier, interrupted sweep)",
                    r.resumed
                )
            } else {
                String::new()
            };
            println!(
                "{complete} of {} runs complete{resumed}, {failed} failed; results in {}",
                r.results.len(),
                r.out_dir.join("sweep.csv").display()
            );
            if CANCEL.load(Ordering::Relaxed) {
                ExitCode::from(130)
            } else if failed > 0 {
                ExitCode::from(1)
            } else {
                ExitCode::SUCCESS
            }
        }
        Err(e) => fail(&e),
    }
}

/// `ringnet sweep --slurm` and `--slurm-dry-run`: writes the plan and the job script, and
/// submits it unless dry.
fn slurm_command(
    plan: &sweep::SweepPlan,
    out: &Path,
    opts: &sweep::slurm::SlurmOptions,
) -> ExitCode {
    match sweep::slurm::prepare(plan, out, opts) {
        Ok(s) => {
            match &s.job_id {
                Some(id) => println!(
                    "submitted job {id}: {} array tasks ({}); collect with \
                     `ringnet sweep collect {} --wait`",
                    s.tasks,
                    s.script.display(),
                    out.display()
                ),
                None => println!(
                    "wrote {} ({} array tasks); submit with `sbatch {}`",
                    s.script.display(),
                    s.tasks,
                    s.script.display()
                ),
            }
            ExitCode::SUCCESS
        }
        Err(e) => fail(&e),
    }
}

/// `ringnet sweep collect`.
fn collect_command(dir: &Path, wait: bool, timeout_s: f64, resubmit: bool) -> ExitCode {
    if wait {
        if let Err(e) = sweep::slurm::wait_for_jobs(dir, Duration::from_secs_f64(timeout_s)) {
            return fail(&e);
        }
    }
    match sweep::slurm::collect(dir, resubmit) {
        Ok(c) => {
            println!(
                "{} of {} runs complete; results in {}",
                c.complete.len(),
                c.total,
                dir.join("sweep.csv").display()
            );
            if !c.missing.is_empty() {
                println!(
                    "missing (not run, still running or interrupted): {}",
                    sweep::slurm::index_ranges(&c.missing)
                );
            }
            for (i, m) in &c.failed {
                println!("failed: run {i}: {m}");
            }
            if let Some(id) = &c.resubmitted {
                println!("resubmitted the missing and failed runs as job {id}");
            }
            if c.missing.is_empty() && c.failed.is_empty() {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            }
        }
        Err(e) => fail(&e),
    }
}

/// Set by Ctrl-C; runs return what they have.
static CANCEL: AtomicBool = AtomicBool::new(false);

fn install_ctrlc() {
    let result = ctrlc::set_handler(|| {
        if CANCEL.swap(true, Ordering::Relaxed) {
            // A second Ctrl-C: stop now.
            eprintln!("interrupted twice: exiting without writing outputs");
            std::process::exit(130);
        }
        eprintln!("interrupted: stopping the run and writing what it has (Ctrl-C again to quit)");
    });
    if let Err(e) = result {
        log::warn!("cannot install the Ctrl-C handler: {e}");
    }
}

fn init_logging(verbose: u8, quiet: u8) {
    let level = match (verbose, quiet) {
        (0, 0) => log::LevelFilter::Info,
        (1, _) => log::LevelFilter::Debug,
        (v, _) if v >= 2 => log::LevelFilter::Trace,
        (_, 1) => log::LevelFilter::Warn,
        _ => log::LevelFilter::Error,
    };
    let mut b = env_logger::Builder::new();
    b.filter_level(level).format_target(false);
    if let Ok(spec) = std::env::var("RUST_LOG") {
        b.parse_filters(&spec);
    }
    b.init();
}

/// Prints an error and gives its exit status.
fn fail(e: &anyhow::Error) -> ExitCode {
    let typed = match ringnet::Error::find(e) {
        Some(ringnet::Error::Scenario(se)) => Some(se),
        _ => e.downcast_ref::<ScenarioError>(),
    };
    if let Some(se) = typed {
        eprintln!("{se}");
        let n = se.diagnostics.len();
        eprintln!("error: {n} problem{} found", if n == 1 { "" } else { "s" });
        ExitCode::from(2)
    } else {
        eprintln!("error: {e:#}");
        ExitCode::from(1)
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    init_logging(cli.verbose, cli.quiet);
    let progress = cli.quiet == 0;
    match cli.command {
        Command::Run {
            scenario,
            out,
            force,
            threads,
        } => {
            let opts = run::RunOptions {
                out_dir: out,
                force,
                progress,
                threads,
            };
            run_command(&scenario, &opts)
        }
        Command::Check { scenarios } => check_command(&scenarios),
        Command::Sweep(args) => sweep_command(args, progress),
        Command::SweepTask {
            dir,
            index,
            threads,
        } => sweep_task_command(&dir, index, threads),
        Command::Bench {
            json,
            repeats,
            quick,
            threads,
            scenarios,
        } => bench_command(json, repeats, quick, threads, scenarios),
        Command::Hil(args) => hil_command(args, progress),
        Command::Decode { stream, csv } => decode_command(&stream, &csv),
    }
}

/// `ringnet run`.
fn run_command(scenario: &Path, opts: &run::RunOptions) -> ExitCode {
    install_ctrlc();
    match run::run_file(scenario, opts, &CANCEL) {
        Ok(r) => {
            println!(
                "{} files written to {} ({:.2} s wall), digest {}{}",
                r.files.len(),
                r.out_dir.display(),
                r.wall_s,
                r.summary
                    .get("digest")
                    .and_then(|d| d.as_str())
                    .unwrap_or("none"),
                if r.complete {
                    ""
                } else {
                    ", INCOMPLETE (interrupted)"
                }
            );
            if r.complete {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(130)
            }
        }
        Err(e) => fail(&e),
    }
}

/// `ringnet check`.
fn check_command(scenarios: &[PathBuf]) -> ExitCode {
    let mut bad = 0;
    for path in scenarios {
        match scenario::load(path) {
            Ok(sc) => println!(
                "{}: ok: scenario {:?}, up to {} s",
                path.display(),
                sc.meta.name,
                sc.run.duration_s
            ),
            Err(e) => {
                eprintln!("{e}");
                bad += 1;
            }
        }
    }
    if bad == 0 {
        ExitCode::SUCCESS
    } else {
        eprintln!(
            "error: {bad} of {} scenario files have problems",
            scenarios.len()
        );
        ExitCode::from(2)
    }
}

/// `ringnet sweep-task`.
fn sweep_task_command(dir: &Path, index: usize, threads: usize) -> ExitCode {
    install_ctrlc();
    match sweep::slurm::run_task(dir, index, threads, &CANCEL) {
        Ok(sweep::RunStatus::Complete) => ExitCode::SUCCESS,
        Ok(sweep::RunStatus::Interrupted | sweep::RunStatus::Skipped) => ExitCode::from(130),
        Ok(sweep::RunStatus::Failed(m)) => {
            eprintln!("error: run {index} failed: {m}");
            ExitCode::from(1)
        }
        Err(e) => fail(&e),
    }
}

/// `ringnet bench`: the results as a JSON list or a table.
fn bench_command(
    json: bool,
    repeats: usize,
    quick: bool,
    threads: usize,
    scenarios: Vec<String>,
) -> ExitCode {
    let results = ringnet::parallel::Pool::new(threads).and_then(|pool| {
        ringnet::bench::run_all(&ringnet::bench::BenchOptions {
            repeats: repeats.max(1),
            quick,
            only: scenarios,
            pool,
        })
    });
    match results {
        Ok(results) => {
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&results).unwrap_or_default()
                );
            } else {
                print_bench_table(&results, repeats, threads);
            }
            ExitCode::SUCCESS
        }
        Err(e) => fail(&e),
    }
}

/// The bench results as a table, with the costs per interaction and the peak memory.
fn print_bench_table(results: &[ringnet::bench::BenchResult], repeats: usize, threads: usize) {
    println!(
        "{:<20} {:>3} {:>10} {:>9} {:>12} {:>12} {:>12} {:>12} {:>10} {:>8} {:>20}",
        "scenario",
        "thr",
        "steps/s",
        "realtime",
        "node-st/s",
        "bond-st/s",
        "contact-st/s",
        "interact/s",
        "ns/step",
        "contacts",
        "digest"
    );
    for r in results {
        println!(
            "{:<20} {:>3} {:>10.0} {:>9.4} {:>12.3e} {:>12.3e} {:>12.3e} {:>12.3e} {:>10.0} {:>8.1} {:>20}",
            r.scenario, r.threads, r.steps_per_s, r.realtime_factor, r.node_steps_per_s, r.bond_steps_per_s, r.contact_steps_per_s, r.interaction_steps_per_s, r.ns_per_step, r.active_contacts, r.digest
        );
    }
    if let Some((b, c)) = ringnet::bench::per_interaction(results) {
        println!("per beam-bond step: {b:.1} ns (node integration included); per active contact step: {c:.1} ns (medians of {repeats} repeats, {threads} thread(s), f64)");
    }
    if let Some(r) = results.iter().map(|r| r.peak_rss_bytes).max() {
        println!("peak RSS of the process: {:.1} MB", r as f64 / 1e6);
    }
}

/// `ringnet hil`.
fn hil_command(args: HilArgs, progress: bool) -> ExitCode {
    install_ctrlc();
    let live = args.live;
    // The stream may be on stdout: every message goes to stderr then. Live, they go
    // there always, beside the simulation's progress and log lines.
    let to_stderr = live || args.link == ringnet_hil::LinkSpec::Stdout;
    let opts = hil::HilOptions {
        source: args.source,
        link: args.link,
        speed: args.speed,
        sensors: args.sensors,
        faults: Some(args.faults),
        report: args.report,
        expect_reply: args.expect_reply,
        reply_timeout: Duration::from_secs_f64(args.reply_timeout),
        connect_timeout: Duration::from_secs_f64(args.connect_timeout),
        spin: Duration::from_micros(args.spin_us.unwrap_or(if live { 0 } else { 200 })),
        progress,
        live,
    };
    let result = if to_stderr {
        hil::run_hil(&opts, &CANCEL, &mut std::io::stderr())
    } else {
        hil::run_hil(&opts, &CANCEL, &mut std::io::stdout())
    };
    match result {
        Ok(o) if o.play.stopped => ExitCode::from(130),
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => match e.downcast_ref::<hil::HilInputError>() {
            Some(h) => {
                eprintln!("error: {h}");
                ExitCode::from(2)
            }
            None => fail(&e),
        },
    }
}

/// `ringnet decode`.
fn decode_command(stream: &Path, csv: &Path) -> ExitCode {
    match streams::decode_to_csv(stream, csv) {
        Ok(report) => {
            println!("{report}");
            if report.is_complete() {
                ExitCode::SUCCESS
            } else {
                eprintln!("error: the stream is incomplete or damaged (see above)");
                ExitCode::from(1)
            }
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
