//! The `ringnet` command: run a scenario, check scenario files, run a parameter sweep, decode
//! an instrument stream.
//!
//! Exit status: 0 done; 1 failed; 2 invalid input (a scenario or sweep file, or the command
//! line); 130 interrupted by Ctrl-C (the outputs are written and marked incomplete).

use clap::{ArgAction, Parser, Subcommand};
use ringnet::scenario::ScenarioError;
use ringnet::{hil, run, scenario, streams, sweep};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

#[derive(Parser)]
#[command(
    name = "ringnet",
    version,
    about = "DEM runner for rockfall ring-net barriers"
)]
struct Cli {
    /// More log output (-v debug, -vv trace).
    #[arg(short, long, action = ArgAction::Count, global = true)]
    verbose: u8,
    /// Less log output (-q warnings and errors only, -qq errors only); hides progress.
    #[arg(short, long, action = ArgAction::Count, global = true, conflicts_with = "verbose")]
    quiet: u8,
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args)]
struct SweepArgs {
    #[command(subcommand)]
    action: Option<SweepAction>,
    /// Sweep file (TOML).
    #[arg(required = true)]
    sweep: Option<PathBuf>,
    /// Output folder (one sub-folder per run, plus sweep.csv and plots).
    #[arg(short, long, value_name = "DIR", required = true)]
    out: Option<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Write into an existing, non-empty output folder and rerun every run.
    #[arg(long)]
    force: bool,
    /// Write the plan and a job-array script into the output folder and submit it to Slurm.
    #[arg(long)]
    slurm: bool,
    /// As --slurm, but only write the plan and the script.
    #[arg(long)]
    slurm_dry_run: bool,
    /// Slurm partition (default: the cluster's default).
    #[arg(long, value_name = "P")]
    partition: Option<String>,
    /// Slurm time limit per task, e.g. 1:00:00.
    #[arg(long, value_name = "T")]
    time: Option<String>,
    /// CPUs per Slurm task; each run steps on that many threads.
    #[arg(long, value_name = "C", default_value_t = 1)]
    cpus_per_task: u32,
    /// Most Slurm tasks running at once (--array=…%N).
    #[arg(long, value_name = "N")]
    throttle: Option<u32>,
}

#[derive(Subcommand)]
enum SweepAction {
    /// Assemble sweep.csv and the plots of a Slurm sweep from its finished runs, and name the
    /// missing and failed ones.
    Collect {
        /// The sweep's output folder.
        dir: PathBuf,
        /// Wait until the folder's jobs have left the Slurm queue first.
        #[arg(long)]
        wait: bool,
        /// Longest wait, in seconds.
        #[arg(long, value_name = "S", default_value_t = 86400.0, value_parser = positive_seconds)]
        wait_timeout: f64,
        /// Submit the missing and failed runs again.
        #[arg(long)]
        resubmit: bool,
    },
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario and write its outputs.
    Run {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output folder (created; refused if it exists and is not empty, unless --force).
        #[arg(short, long, value_name = "DIR")]
        out: PathBuf,
        /// Write into an existing, non-empty output folder.
        #[arg(long)]
        force: bool,
        /// Threads for each step (the outputs are the same bits for any number).
        #[arg(long, value_name = "N", default_value_t = 1)]
        threads: usize,
    },
    /// Check scenario files without running them.
    Check {
        /// Scenario files (TOML).
        #[arg(required = true)]
        scenarios: Vec<PathBuf>,
    },
    /// Run every combination of a sweep file's factors (locally, or as a Slurm job array).
    ///
    /// Run again into the same folder, a sweep resumes: runs that finished are not rerun.
    #[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
    Sweep(SweepArgs),
    /// Run one run of a sweep prepared with `ringnet sweep --slurm` (what each array task
    /// runs); a run that finished earlier is left as it is.
    SweepTask {
        /// The sweep's output folder.
        dir: PathBuf,
        /// The run's index (1-based, the array task id).
        index: usize,
        /// Threads for the run's steps (the outputs are the same bits for any number).
        #[arg(long, value_name = "N", default_value_t = 1)]
        threads: usize,
    },
    /// Run the fixed benchmark models and print medians over repeats.
    Bench {
        /// Print a JSON list instead of a table.
        #[arg(long)]
        json: bool,
        /// Timed repeats per scenario (the median is reported).
        #[arg(long, default_value_t = 5)]
        repeats: usize,
        /// Short runs (for a smoke test).
        #[arg(long)]
        quick: bool,
        /// Threads for each step (the digests are the same for any number).
        #[arg(long, value_name = "N", default_value_t = 1)]
        threads: usize,
        /// Run only this scenario (repeatable): ring_chain_bonds, ring_chain_contacts,
        /// sphere_pack, peer_n12, peer_n24, peer_n36, rockfall_test2, rockfall_test2_coarse,
        /// large_net.
        #[arg(long = "scenario", value_name = "NAME",
              value_parser = clap::builder::PossibleValuesParser::new(ringnet::bench::SCENARIOS))]
        scenarios: Vec<String>,
    },
    /// Play an instrument stream into a byte link at its real rates (hardware in the loop).
    ///
    /// SOURCE is a recorded stream (`streams/instruments.bin` of `ringnet run`), replayed, or a
    /// scenario (.toml): the simulation runs first (a rockfall run takes minutes, at about
    /// 0.014× real time), then its instruments are streamed; with --live the scenario is
    /// simulated while its stream is played, as it is computed. Frames go out when their
    /// timestamps fall due on the wall clock (or a faster one); pacing lateness, fault
    /// statistics and any frames sent back (the monitoring firmware's Event report) are
    /// printed. See docs/hil.md.
    Hil {
        /// Stream file, or a scenario file (.toml) to simulate first (or live).
        source: PathBuf,
        /// Simulate the scenario on a thread of its own and stream its instruments as they are
        /// computed, from the logger's trigger on; says whether the simulation fell behind.
        /// Messages go to stderr.
        #[arg(long)]
        live: bool,
        /// stdout, tcp:HOST:PORT (e.g. QEMU's UART on a chardev socket server), listen:PORT
        /// (serve one client on 127.0.0.1), unix:PATH, or pty (a new pseudo-terminal).
        #[arg(long, value_name = "LINK", default_value = "stdout")]
        link: ringnet_hil::LinkSpec,
        /// realtime, a factor of real time (e.g. 20), max (as fast as the link takes it), or
        /// with --live virtual / virtual:FACTOR (a clock of simulated time: no machine load).
        #[arg(long, value_name = "SPEED", default_value = "realtime")]
        speed: ringnet_hil::Speed,
        /// all, transducers, cameras, or a list of sensor ids (1,2,11).
        #[arg(long, value_name = "SEL", default_value = "all")]
        sensors: ringnet_hil::SensorFilter,
        /// Seeded link faults: drop=P,corrupt=P,flip=P,burst=P,burst_len=N,delay=P,delay_ms=MS,seed=S
        /// (probabilities per byte, per bit for flip, per slot for delay), or none.
        #[arg(long, value_name = "SPEC", default_value = "none")]
        faults: ringnet_hil::FaultConfig,
        /// Write a JSON report (pacing, faults, replies) to this file.
        #[arg(long, value_name = "FILE")]
        report: Option<PathBuf>,
        /// Wait for the firmware's Event frame after the stream; fail if none comes.
        #[arg(long)]
        expect_reply: bool,
        /// Seconds to wait for the reply.
        #[arg(long, value_name = "S", default_value_t = 30.0, value_parser = positive_seconds)]
        reply_timeout: f64,
        /// Seconds to wait for the other end of the link (server, client, pty peer).
        #[arg(long, value_name = "S", default_value_t = 30.0, value_parser = positive_seconds)]
        connect_timeout: f64,
        /// Microseconds of each wait spent yielding instead of sleeping (finer timing, more
        /// CPU); default 200, with --live 0 (the CPU is the simulation's).
        #[arg(long, value_name = "US")]
        spin_us: Option<u64>,
    },
    /// Decode a binary instrument stream into one CSV file per sensor.
    Decode {
        /// Stream file.
        stream: PathBuf,
        /// Folder for the CSV files.
        #[arg(long, value_name = "DIR")]
        csv: PathBuf,
    },
}

/// A number of seconds above zero (at most a day).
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
        return match sweep::slurm::prepare(&plan, &out, &opts) {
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
        };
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

/// `ringnet sweep collect`.
fn collect_command(dir: &std::path::Path, wait: bool, timeout_s: f64, resubmit: bool) -> ExitCode {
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

fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x > 0.0 && x <= 86_400.0 => Ok(x),
        _ => Err(format!(
            "{s:?} is not a number of seconds: give one from 0 to 86400"
        )),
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
    if let Some(se) = e.downcast_ref::<ScenarioError>() {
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
            install_ctrlc();
            let opts = run::RunOptions {
                out_dir: out,
                force,
                progress,
                threads,
            };
            match run::run_file(&scenario, &opts, &CANCEL) {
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
        Command::Check { scenarios } => {
            let mut bad = 0;
            for path in &scenarios {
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
        Command::Sweep(args) => sweep_command(args, progress),
        Command::SweepTask {
            dir,
            index,
            threads,
        } => {
            install_ctrlc();
            match sweep::slurm::run_task(&dir, index, threads, &CANCEL) {
                Ok(sweep::RunStatus::Complete) => ExitCode::SUCCESS,
                Ok(sweep::RunStatus::Interrupted | sweep::RunStatus::Skipped) => {
                    ExitCode::from(130)
                }
                Ok(sweep::RunStatus::Failed(m)) => {
                    eprintln!("error: run {index} failed: {m}");
                    ExitCode::from(1)
                }
                Err(e) => fail(&e),
            }
        }
        Command::Bench {
            json,
            repeats,
            quick,
            threads,
            scenarios,
        } => match ringnet::parallel::Pool::new(threads).and_then(|pool| {
            ringnet::bench::run_all(&ringnet::bench::BenchOptions {
                repeats: repeats.max(1),
                quick,
                only: scenarios,
                pool,
            })
        }) {
            Ok(results) => {
                if json {
                    println!(
                        "{}",
                        serde_json::to_string_pretty(&results).unwrap_or_default()
                    );
                } else {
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
                    for r in &results {
                        println!(
                            "{:<20} {:>3} {:>10.0} {:>9.4} {:>12.3e} {:>12.3e} {:>12.3e} {:>12.3e} {:>10.0} {:>8.1} {:>20}",
                            r.scenario, r.threads, r.steps_per_s, r.realtime_factor, r.node_steps_per_s, r.bond_steps_per_s, r.contact_steps_per_s, r.interaction_steps_per_s, r.ns_per_step, r.active_contacts, r.digest
                        );
                    }
                    if let Some((b, c)) = ringnet::bench::per_interaction(&results) {
                        println!("per beam-bond step: {b:.1} ns (node integration included); per active contact step: {c:.1} ns (medians of {repeats} repeats, {threads} thread(s), f64)");
                    }
                    if let Some(r) = results.iter().map(|r| r.peak_rss_bytes).max() {
                        println!("peak RSS of the process: {:.1} MB", r as f64 / 1e6);
                    }
                }
                ExitCode::SUCCESS
            }
            Err(e) => fail(&e),
        },
        Command::Hil {
            source,
            live,
            link,
            speed,
            sensors,
            faults,
            report,
            expect_reply,
            reply_timeout,
            connect_timeout,
            spin_us,
        } => {
            install_ctrlc();
            // The stream may be on stdout: every message goes to stderr then. Live, they go
            // there always, beside the simulation's progress and log lines.
            let to_stderr = live || link == ringnet_hil::LinkSpec::Stdout;
            let opts = hil::HilOptions {
                source,
                link,
                speed,
                sensors,
                faults: Some(faults),
                report,
                expect_reply,
                reply_timeout: Duration::from_secs_f64(reply_timeout),
                connect_timeout: Duration::from_secs_f64(connect_timeout),
                spin: Duration::from_micros(spin_us.unwrap_or(if live { 0 } else { 200 })),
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
        Command::Decode { stream, csv } => match streams::decode_to_csv(&stream, &csv) {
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
        },
    }
}
