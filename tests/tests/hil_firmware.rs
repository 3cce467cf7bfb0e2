//! Hardware in the loop on QEMU: rockfall test 2's transducer stream, played by `ringnet-hil`
//! into the monitoring firmware's UART (QEMU `mps2-an386`, UART0 on a TCP chardev), and the
//! firmware's `Event` report checked against the simulation's ground truth and the host's
//! samples; then the same through the fault injector, and 1 MB of random bytes.
//!
//! Rockfall test 2 runs once, in the link ring tier (`rockfall_test2_link`, about 12 s on one
//! thread; the transport and the firmware see the same instruments in every tier), and is
//! shared by the tests of this binary; each test starts its own QEMU with
//! `hil-sim/qemu-uart.sh ELF PORT`. Needs `qemu-system-arm`, `defmt-print` and the
//! `thumbv7em-none-eabihf` target (`.ci/run` installs them): a missing tool is a failure, not
//! a skip.

use ringnet_core::monitor::Config as MonitorConfig;
use ringnet_core::sensors::Rng;
use ringnet_core::wire::{self, EndOfStream, EventReport, Frame, RxCounts};
use ringnet_hil::{
    account, link, pacer, FaultConfig, Injector, LinkSpec, OpenOptions, PlayOptions, PlayReport,
    Received, Replies, Schedule, SensorFilter, Speed, WallClock,
};
use ringnet_tests::{run_experiment, shipped_scenario};
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, ErrorKind, Write};
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

const TARGET: &str = "thumbv7em-none-eabihf";
const QEMU: &str = "qemu-system-arm";
const DEFMT_PRINT: &str = "defmt-print";
/// QEMU's own limit (`timeout` in qemu-uart.sh): a run takes a few seconds; a hang is a
/// failure, not a stuck test.
const QEMU_TIMEOUT_S: &str = "120";
/// Speed of the host's virtual clock: 20× real time (the 0.83 s window written in ~40 ms). The
/// loopback socket buffers take it all at once; QEMU's UART then delivers it at its own pace,
/// about 40 kB/s, i.e. ~0.25× real time (printed by each test; see the ignored test at the end).
/// The firmware's results depend on the frames' timestamps only, not on their arrival times.
const SPEED: f64 = 20.0;
/// How long to wait for the report after the last byte (the firmware answers at once on the
/// End frame; 1 s after the last byte without one).
const REPLY_TIMEOUT: Duration = Duration::from_secs(60);

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ has a parent")
        .to_path_buf()
}

/// Panics with install instructions unless `tool --version` can be started.
fn require_tool(tool: &str) {
    match Command::new(tool).arg("--version").output() {
        Ok(_) => {}
        Err(e) if e.kind() == ErrorKind::NotFound => panic!(
            "`{tool}` is not on PATH: this test runs the firmware under QEMU and needs \
             qemu-system-arm and defmt-print. Run `bash .ci/run` once (it installs them: \
             `apt-get install qemu-system-arm`, `cargo install --locked defmt-print`), \
             or install them yourself."
        ),
        Err(e) => panic!("cannot start `{tool}`: {e}"),
    }
}

/// The value of `"key":"value"` in one line of cargo's JSON.
fn json_string_field(line: &str, key: &str) -> Option<String> {
    let pat = format!("\"{key}\":\"");
    let start = line.find(&pat)? + pat.len();
    let mut value = String::new();
    let mut chars = line[start..].chars();
    while let Some(c) = chars.next() {
        match c {
            '"' => return Some(value),
            '\\' => value.push(chars.next()?),
            c => value.push(c),
        }
    }
    None
}

/// Builds the firmware once (release, like `cargo fw`) and returns the ELF's path.
fn firmware() -> &'static Path {
    static ELF: OnceLock<PathBuf> = OnceLock::new();
    ELF.get_or_init(|| {
        require_tool(QEMU);
        require_tool(DEFMT_PRINT);
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
        let output = Command::new(cargo)
            .current_dir(workspace_root())
            .args(["build", "-p", "ringnet-firmware", "--release", "--target"])
            .arg(TARGET)
            .arg("--message-format=json-render-diagnostics")
            .stderr(Stdio::inherit())
            .output()
            .expect("start cargo to build the firmware");
        assert!(
            output.status.success(),
            "firmware build failed ({}); is the target installed? `rustup target add \
             {TARGET}` (or run `bash .ci/run`)",
            output.status
        );
        String::from_utf8(output.stdout)
            .expect("cargo's JSON is UTF-8")
            .lines()
            .filter(|l| l.contains(r#""reason":"compiler-artifact""#))
            .filter(|l| l.contains(r#""name":"ringnet-firmware""#))
            .find_map(|l| json_string_field(l, "executable"))
            .map(PathBuf::from)
            .expect("cargo reported no ringnet-firmware executable")
    })
}

/// Rockfall test 2 in the link tier, simulated once: its transducer stream and ground truth.
struct Test2 {
    /// The transducer frames as a timetable (header, 10 links, samples, trigger, end).
    schedule: Schedule,
    /// Ground-truth onset, µs: the first sample instant at which any link's true force
    /// exceeds its hanging value (its first recorded true force) by the monitor's threshold.
    truth_onset_us: u64,
    /// Largest calibrated value of the samples sent, per sensor.
    host_peaks: BTreeMap<u16, (f64, u64)>,
}

fn test2() -> &'static Test2 {
    static T: OnceLock<Test2> = OnceLock::new();
    T.get_or_init(|| {
        // One thread: the link tier gains nothing on two (docs/barrier-model.md), and the noise
        // test's QEMU runs beside it.
        let (model, settings) = shipped_scenario("rockfall_test2_link");
        let out = run_experiment(&model, &settings);
        let rec = out
            .recording
            .expect("rockfall test 2 records its instruments");
        let bytes = &rec
            .streams
            .iter()
            .find(|(n, _)| n == ringnet::instruments::STREAM_FILE)
            .expect("an instrument stream")
            .1;
        let schedule = Schedule::from_stream_bytes(bytes, &SensorFilter::transducers())
            .expect("the recorded stream decodes");
        let threshold = MonitorConfig::DEFAULT.threshold as f64;
        let mut truth_onset_us = u64::MAX;
        for t in rec
            .tables
            .iter()
            .filter(|t| t.name.starts_with("transducer_"))
        {
            let col = |c: &str| t.columns.iter().position(|x| x == c).expect(c);
            let (ts, tf) = (col("timestamp_us"), col("true_force_n"));
            let hanging = t.rows[0][tf];
            if let Some(r) = t.rows.iter().find(|r| r[tf] - hanging > threshold) {
                truth_onset_us = truth_onset_us.min(r[ts] as u64);
            }
        }
        assert!(truth_onset_us < u64::MAX, "no link reached the threshold");
        Test2 {
            host_peaks: ringnet_hil::sampled_peaks(&schedule.frames),
            schedule,
            truth_onset_us,
        }
    })
}

/// QEMU running the firmware with UART0 on a TCP port, and its defmt log.
struct Qemu {
    child: Child,
    log: Arc<Mutex<String>>,
    ready: mpsc::Receiver<()>,
    port: u16,
}

impl Qemu {
    fn start(elf: &Path) -> Qemu {
        // A free port: bind port 0, note it, let it go (QEMU binds it a moment later).
        let port = TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .expect("a free loopback port")
            .port();
        let mut child = Command::new("bash")
            .arg(workspace_root().join("hil-sim/qemu-uart.sh"))
            .arg(elf)
            .arg(port.to_string())
            .env("QEMU_TIMEOUT", QEMU_TIMEOUT_S)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start hil-sim/qemu-uart.sh");
        let log = Arc::new(Mutex::new(String::new()));
        let (tx, ready) = mpsc::channel();
        for pipe in [
            Box::new(child.stdout.take().unwrap()) as Box<dyn std::io::Read + Send>,
            Box::new(child.stderr.take().unwrap()),
        ] {
            let log = log.clone();
            let tx = tx.clone();
            std::thread::spawn(move || {
                for line in BufReader::new(pipe).lines() {
                    let Ok(line) = line else { break };
                    if line.contains("monitor: listening") {
                        let _ = tx.send(());
                    }
                    let mut l = log.lock().unwrap();
                    l.push_str(&line);
                    l.push('\n');
                }
            });
        }
        Qemu {
            child,
            log,
            ready,
            port,
        }
    }

    /// Connects to the UART, waits until the firmware listens on it.
    fn connect(&mut self) -> ringnet_hil::Link {
        let link = link::open(
            &LinkSpec::Tcp(format!("127.0.0.1:{}", self.port)),
            &OpenOptions {
                timeout: Duration::from_secs(30),
            },
            &mut |_| {},
        )
        .unwrap_or_else(|e| panic!("{e}; QEMU log:\n{}", self.log()));
        if self.ready.recv_timeout(Duration::from_secs(60)).is_err() {
            panic!(
                "the firmware did not start monitoring; QEMU log:\n{}",
                self.log()
            );
        }
        link
    }

    fn log(&self) -> String {
        self.log.lock().unwrap().clone()
    }

    /// Waits for QEMU to exit (its own timeout kills a hung firmware); returns the status
    /// code and the log.
    fn wait(mut self) -> (Option<i32>, String) {
        let status = self.child.wait().expect("wait for QEMU");
        // Let the log threads drain the pipes.
        std::thread::sleep(Duration::from_millis(100));
        (status.code(), self.log())
    }
}

/// What one run of the firmware gave.
struct Outcome {
    play: PlayReport,
    event: EventReport,
    received: Received,
    log: String,
    wall_s: f64,
    /// From the first byte written to the arrival of the report, s.
    delivered_s: f64,
}

fn event_of(r: &Received) -> Option<EventReport> {
    r.frames.iter().rev().find_map(|f| match f {
        Frame::Event(e) => Some(e.clone()),
        _ => None,
    })
}

/// Starts QEMU, lets `send` write into the UART, waits for the report and QEMU's exit.
fn with_firmware(send: impl FnOnce(&mut dyn Write) -> PlayReport) -> Outcome {
    let start = Instant::now();
    let mut qemu = Qemu::start(firmware());
    let mut link = qemu.connect();
    let replies = Replies::spawn(link.reader.take().expect("TCP replies"));
    let sent = Instant::now();
    let play = send(&mut *link.writer);
    replies.wait_until(REPLY_TIMEOUT, |r| event_of(r).is_some());
    let (code, log) = qemu.wait();
    let received = replies.snapshot();
    assert_eq!(
        code,
        Some(0),
        "QEMU/firmware exited with {code:?} (124: timed out, 1: firmware failure or panic); \
         log:\n{log}"
    );
    let event = event_of(&received).unwrap_or_else(|| {
        panic!(
            "no Event frame came back ({} bytes, {:?}); log:\n{log}",
            received.bytes.len(),
            received.stats
        )
    });
    // The firmware answers as soon as it has processed the End frame: the stream's delivery
    // time through QEMU (the host's writes only fill socket buffers).
    let delivered_s = received
        .frames
        .iter()
        .zip(&received.arrivals)
        .find(|(f, _)| matches!(f, Frame::Event(_)))
        .map(|(_, t)| t.duration_since(sent).as_secs_f64())
        .unwrap_or(f64::NAN);
    Outcome {
        play,
        event,
        received,
        log,
        wall_s: start.elapsed().as_secs_f64(),
        delivered_s,
    }
}

fn bad(rx: &RxCounts) -> u32 {
    rx.cobs + rx.crc + rx.postcard + rx.overlong
}

fn play_test2(faults: Option<FaultConfig>) -> Outcome {
    let t2 = test2();
    with_firmware(|w| {
        let opts = PlayOptions {
            speed: Speed::Factor(SPEED),
            ..PlayOptions::default()
        };
        let mut inj = faults.map(Injector::new);
        let mut clock = WallClock::new(opts.spin);
        pacer::play(&t2.schedule, &opts, &mut clock, w, inj.as_mut()).expect("write the UART")
    })
}

fn summary(o: &Outcome) -> String {
    format!(
        "{}event {:?}\nreceived {} bytes; stream delivered to the firmware in {:.3} s \
         ({:.2}× real time); {:.1} s wall in all",
        o.play,
        o.event,
        o.received.bytes.len(),
        o.delivered_s,
        o.play.simulated_s / o.delivered_s,
        o.wall_s
    )
}

#[test]
fn clean_link_onset_and_peaks_match() {
    let t2 = test2();
    let o = play_test2(None);
    let e = &o.event;
    let s = summary(&o);
    eprintln!("clean link: {s}");
    assert!(e.triggered, "no event detected: {s}\n{}", o.log);
    // Onset within 1 ms of ground truth (the issue's bound): one sample period at 1 kHz, the
    // resolution of any onset taken from the samples.
    let d = e.onset_us as i64 - t2.truth_onset_us as i64;
    assert!(
        d.abs() <= 1000,
        "onset {} µs vs ground truth {} µs ({d} µs): {s}",
        e.onset_us,
        t2.truth_onset_us
    );
    // Every channel, and each channel's peak within 1 % of the largest calibrated value the
    // host sent (the issue's bound; the firmware computes gain · raw + offset in f32, 6e-8
    // relative, so anything near 1 % would be a lost or misdecoded sample).
    assert_eq!(e.channels.len(), t2.host_peaks.len(), "{s}");
    for c in &e.channels {
        let (host, host_t) = t2.host_peaks[&c.sensor];
        let rel = (c.peak as f64 - host) / host.abs();
        assert!(
            rel.abs() <= 0.01,
            "sensor {}: peak {} vs host {host} ({:.4} %): {s}",
            c.sensor,
            c.peak,
            rel * 100.0
        );
        assert_eq!(c.peak_t_us as u64, host_t, "sensor {} peak time", c.sensor);
    }
    // A clean link loses nothing.
    assert_eq!(e.rx.frames as usize, t2.schedule.frame_count(), "{s}");
    assert_eq!(bad(&e.rx), 0, "{s}");
    assert_eq!(e.rx.queue_overflow, 0, "the UART queue overflowed: {s}");
}

#[test]
fn faulty_link_still_reports_and_counts_bad_frames_exactly() {
    // 1 % of the bytes corrupted, bursts of 24 dropped bytes starting at 0.05 % of the bytes
    // (about 1.2 % of the bytes lost in ~65 bursts), fixed seed.
    let faults: FaultConfig = "corrupt=0.01,burst=0.0005,burst_len=24,seed=2024"
        .parse()
        .unwrap();
    let o = play_test2(Some(faults));
    let e = &o.event;
    let s = summary(&o);
    eprintln!("faulty link: {s}");
    let acc = o.play.accounting.expect("the injector's accounting");
    let f = o.play.faults.expect("the injector's statistics");
    assert!(
        f.corrupted > 1000 && f.bursts > 20,
        "the faults did something: {f}"
    );
    assert_eq!(
        e.rx.queue_overflow, 0,
        "the firmware's UART queue overflowed: its counts cannot match the injector's: {s}"
    );
    assert!(
        e.triggered,
        "no event detected through the faults: {s}\n{}",
        o.log
    );
    // Exact: a decoder counts one error per delimited chunk that is not an original frame
    // (the injector's accounting, checked against the host decoder in ringnet-hil's tests).
    assert_eq!(
        bad(&e.rx) as u64,
        acc.bad_frames,
        "firmware bad frames vs injector: {s}"
    );
    assert_eq!(
        e.rx.frames as u64, acc.intact,
        "firmware good frames vs intact frames delivered: {s}"
    );
}

#[test]
fn a_megabyte_of_random_bytes_neither_panics_nor_hangs() {
    const N: usize = 1 << 20;
    let mut rng = Rng::new(77, 1);
    let mut noise = Vec::with_capacity(N + 8);
    while noise.len() < N {
        noise.extend_from_slice(&rng.next_u64().to_le_bytes());
    }
    noise.truncate(N);
    // Then a delimiter and a valid End frame: the firmware reports and exits.
    let end = ringnet_hil::schedule::encode_frame(&Frame::End(EndOfStream {
        counts: Default::default(),
        state_digest: 0,
    }))
    .unwrap();
    let o = with_firmware(|w| {
        let t = Instant::now();
        for c in noise.chunks(4096) {
            w.write_all(c).expect("write the UART");
        }
        w.write_all(&[wire::DELIMITER]).unwrap();
        w.write_all(&end).unwrap();
        w.flush().unwrap();
        PlayReport {
            bytes_written: (N + 1 + end.len()) as u64,
            wall_s: t.elapsed().as_secs_f64(),
            ..PlayReport::default()
        }
    });
    let e = &o.event;
    let mut emitted = noise.clone();
    emitted.push(wire::DELIMITER);
    emitted.extend_from_slice(&end);
    let acc = account(&end, &emitted);
    eprintln!(
        "1 MB of noise: {} bytes, report after {:.1} s (QEMU start included); firmware rx \
         {:?}; expected {acc}",
        o.play.bytes_written, o.wall_s, e.rx
    );
    assert_eq!(e.rx.queue_overflow, 0, "UART queue overflow: {:?}", e.rx);
    assert_eq!(bad(&e.rx) as u64, acc.bad_frames, "{:?} vs {acc}", e.rx);
    assert_eq!(e.rx.frames, 1, "only the End frame is valid: {:?}", e.rx);
    assert!(!e.triggered);
}

/// The issue asks for the stream to reach the firmware faster than real time. The host paces
/// it at 20×, but QEMU's UART model takes one byte per character-backend read (it accepts the
/// next byte only after the firmware has read the previous one), about 40 kB/s here, against
/// the 162 kB/s of the transducer stream at real time.
#[test]
#[ignore = "not met under QEMU: the UART takes ~40 kB/s, the stream reaches the firmware at 0.25x real time (0.13x with three QEMUs at once)"]
fn stream_reaches_the_firmware_faster_than_real_time() {
    let o = play_test2(None);
    let speed = o.play.simulated_s / o.delivered_s;
    assert!(
        speed > 1.0,
        "delivered at {speed:.2}× real time: {}",
        summary(&o)
    );
}
