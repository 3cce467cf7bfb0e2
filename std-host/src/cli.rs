//! The command line of the `ringnet` binary (a module of `main.rs`, not of the library): its
//! subcommands, their options and help texts.

use clap::{ArgAction, Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "ringnet",
    version,
    about = "DEM runner for rockfall ring-net barriers"
)]
pub(crate) struct Cli {
    /// More log output (-v debug, -vv trace).
    #[arg(short, long, action = ArgAction::Count, global = true)]
    pub(crate) verbose: u8,
    /// Less log output (-q warnings and errors only, -qq errors only); hides progress.
    #[arg(short, long, action = ArgAction::Count, global = true, conflicts_with = "verbose")]
    pub(crate) quiet: u8,
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(clap::Args)]
pub(crate) struct SweepArgs {
    #[command(subcommand)]
    pub(crate) action: Option<SweepAction>,
    /// Sweep file (TOML).
    #[arg(required = true)]
    pub(crate) sweep: Option<PathBuf>,
    /// Output folder (one sub-folder per run, plus sweep.csv and plots).
    #[arg(short, long, value_name = "DIR", required = true)]
    pub(crate) out: Option<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long, value_name = "N")]
    pub(crate) threads: Option<usize>,
    /// Write into an existing, non-empty output folder and rerun every run.
    #[arg(long)]
    pub(crate) force: bool,
    /// Write the plan and a job-array script into the output folder and submit it to Slurm.
    #[arg(long)]
    pub(crate) slurm: bool,
    /// As --slurm, but only write the plan and the script.
    #[arg(long)]
    pub(crate) slurm_dry_run: bool,
    /// Slurm partition (default: the cluster's default).
    #[arg(long, value_name = "P")]
    pub(crate) partition: Option<String>,
    /// Slurm time limit per task, e.g. 1:00:00.
    #[arg(long, value_name = "T")]
    pub(crate) time: Option<String>,
    /// CPUs per Slurm task; each run steps on that many threads.
    #[arg(long, value_name = "C", default_value_t = 1)]
    pub(crate) cpus_per_task: u32,
    /// Most Slurm tasks running at once (--array=…%N).
    #[arg(long, value_name = "N")]
    pub(crate) throttle: Option<u32>,
}

// The options of `ringnet hil`.
#[derive(clap::Args)]
pub(crate) struct HilArgs {
    /// Stream file, or a scenario file (.toml) to simulate first (or live).
    pub(crate) source: PathBuf,
    /// Simulate the scenario on a thread of its own and stream its instruments as they are
    /// computed, from the logger's trigger on; says whether the simulation fell behind.
    /// Messages go to stderr.
    #[arg(long)]
    pub(crate) live: bool,
    /// stdout, tcp:HOST:PORT (e.g. QEMU's UART on a chardev socket server), listen:PORT
    /// (serve one client on 127.0.0.1), unix:PATH, or pty (a new pseudo-terminal).
    #[arg(long, value_name = "LINK", default_value = "stdout")]
    pub(crate) link: ringnet_hil::LinkSpec,
    /// realtime, a factor of real time (e.g. 20), max (as fast as the link takes it), or
    /// with --live virtual / virtual:FACTOR (a clock of simulated time: no machine load).
    #[arg(long, value_name = "SPEED", default_value = "realtime")]
    pub(crate) speed: ringnet_hil::Speed,
    /// all, transducers, cameras, or a list of sensor ids (1,2,11).
    #[arg(long, value_name = "SEL", default_value = "all")]
    pub(crate) sensors: ringnet_hil::SensorFilter,
    /// Seeded link faults: drop=P,corrupt=P,flip=P,burst=P,burst_len=N,delay=P,delay_ms=MS,seed=S
    /// (probabilities per byte, per bit for flip, per slot for delay), or none.
    #[arg(long, value_name = "SPEC", default_value = "none")]
    pub(crate) faults: ringnet_hil::FaultConfig,
    /// Write a JSON report (pacing, faults, replies) to this file.
    #[arg(long, value_name = "FILE")]
    pub(crate) report: Option<PathBuf>,
    /// Wait for the firmware's Event frame after the stream; fail if none comes.
    #[arg(long)]
    pub(crate) expect_reply: bool,
    /// Seconds to wait for the reply.
    #[arg(long, value_name = "S", default_value_t = 30.0, value_parser = positive_seconds)]
    pub(crate) reply_timeout: f64,
    /// Seconds to wait for the other end of the link (server, client, pty peer).
    #[arg(long, value_name = "S", default_value_t = 30.0, value_parser = positive_seconds)]
    pub(crate) connect_timeout: f64,
    /// Microseconds of each wait spent yielding instead of sleeping (finer timing, more
    /// CPU); default 200, with --live 0 (the CPU is the simulation's).
    #[arg(long, value_name = "US")]
    pub(crate) spin_us: Option<u64>,
}

#[derive(Subcommand)]
pub(crate) enum SweepAction {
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
pub(crate) enum Command {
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
        /// rockfall_test2_link, large_net.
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
    Hil(HilArgs),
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
fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x > 0.0 && x <= 86_400.0 => Ok(x),
        _ => Err(format!(
            "{s:?} is not a number of seconds: give one from 0 to 86400"
        )),
    }
}
