//! `ringnet hil` as a user calls it: each link delivers the stream byte for byte, a fake
//! monitoring unit's Event reply is shown and reported, bad input exits 2 naming the flag.

mod common;

use common::{fake_unit, ringnet};
use ringnet::streams::StreamWriter;
use ringnet_core::wire::{
    Calibration, Counts, EndOfStream, Frame, FrameDecoder, Sample, SensorCount, SensorInfo,
    SensorKind, StreamHeader, FORMAT_VERSION,
};
use std::io::{BufRead, BufReader, Read};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_ringnet"))
        .args(args)
        .env_remove("RUST_LOG")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn info(id: u16, kind: SensorKind) -> Frame {
    Frame::Sensor(SensorInfo {
        id,
        kind,
        name: format!("S{id}").as_str().try_into().unwrap(),
        unit: "N".try_into().unwrap(),
        rate_hz: 1000,
        calibration: Calibration {
            gain: 0.01,
            offset: 2.0,
        },
        capacity: 20_000.0,
        camera: None,
    })
}

/// 300 ms of two force channels (1, 2) and a laser (30) at 1 kHz: quiet, then a 100 ms
/// half-sine pulse of 5 kN on channel 2 from 200 ms on.
fn frames() -> Vec<Frame> {
    let mut f = vec![
        Frame::Header(StreamHeader {
            version: FORMAT_VERSION,
            scenario_digest: 42,
            seed: 1,
            sensor_count: 3,
        }),
        info(1, SensorKind::TensionLink),
        info(2, SensorKind::TensionLink),
        info(30, SensorKind::Laser),
    ];
    for k in 0..300u32 {
        let t = k as f64 * 1e-3;
        let pulse = if (0.2..0.3).contains(&t) {
            5000.0 * (std::f64::consts::PI * (t - 0.2) / 0.1).sin()
        } else {
            0.0
        };
        for (id, force) in [(1u16, pulse * 0.3), (2, pulse), (30, 0.5)] {
            let noise = ((k * 37 + id as u32 * 11) % 7) as f64 - 3.0;
            f.push(Frame::Sample(Sample {
                sensor: id,
                counter: k,
                t_us: 1_000_000 + 1000 * k as u64,
                raw: ((force + noise - 2.0) / 0.01).round() as i32,
                flags: 0,
            }));
        }
    }
    let mut counts = Counts::new();
    for id in [1u16, 2, 30] {
        counts
            .push(SensorCount {
                sensor: id,
                count: 300,
            })
            .unwrap();
    }
    f.push(Frame::End(EndOfStream {
        counts,
        state_digest: 7,
    }));
    f
}

/// Writes the stream file; returns its path and bytes.
fn stream_file(dir: &Path) -> (PathBuf, Vec<u8>) {
    let p = dir.join("instruments.bin");
    let mut w = StreamWriter::create(&p).unwrap();
    for f in frames() {
        w.write(&f).unwrap();
    }
    w.finish().unwrap();
    let b = std::fs::read(&p).unwrap();
    (p, b)
}

fn arg(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Reads the child's stdout lines until one starts with `prefix`; returns the rest of it.
fn announced(child: &mut Child, prefix: &str) -> (String, BufReader<std::process::ChildStdout>) {
    let mut r = BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    loop {
        line.clear();
        assert!(r.read_line(&mut line).unwrap() > 0, "no {prefix:?} line");
        if let Some(rest) = line.trim().strip_prefix(prefix) {
            return (rest.to_string(), r);
        }
    }
}

fn finish(mut child: Child, mut stdout: BufReader<std::process::ChildStdout>) -> (i32, String) {
    let mut text = String::new();
    stdout.read_to_string(&mut text).unwrap();
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    (status.code().unwrap_or(-1), format!("{text}\n{err}"))
}

#[test]
fn stdout_link_is_the_stream_file_byte_for_byte() {
    let tmp = tempfile::tempdir().unwrap();
    let (p, bytes) = stream_file(tmp.path());
    for speed in ["max", "10", "realtime"] {
        let o = ringnet(&["hil", arg(&p), "--link", "stdout", "--speed", speed]);
        assert!(o.status.success(), "{o:?}");
        // The stream file starts with a 0x00, and so does the link.
        assert_eq!(o.stdout, bytes, "speed {speed}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("905 frames"), "{err}");
        if speed != "max" {
            assert!(err.contains("lateness over 905 frames"), "{err}");
        }
    }
}

#[test]
fn sensor_selection_and_json_report() {
    let tmp = tempfile::tempdir().unwrap();
    let (p, _) = stream_file(tmp.path());
    let report = tmp.path().join("hil.json");
    let o = ringnet(&[
        "hil",
        arg(&p),
        "--speed",
        "50",
        "--sensors",
        "transducers",
        "--faults",
        "corrupt=0.01,burst=0.002,burst_len=8,seed=3",
        "--report",
        arg(&report),
    ]);
    assert!(o.status.success(), "{o:?}");
    let mut dec = FrameDecoder::new();
    let got: Vec<Frame> = dec.feed(&o.stdout).filter_map(|r| r.ok()).collect();
    assert!(got
        .iter()
        .all(|f| !matches!(f, Frame::Sample(s) if s.sensor == 30)));
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(r["schedule"]["frames"], 1 + 2 + 600 + 1);
    assert_eq!(r["schedule"]["filtered_out"], 301);
    // What the injector predicted is what a decoder of the link's bytes counted.
    let acc = &r["play"]["accounting"];
    assert_eq!(acc["bad_frames"], dec.stats().bad());
    assert_eq!(acc["intact"], dec.stats().frames);
    assert!(dec.stats().bad() > 0);
    assert!(r["play"]["faults"]["corrupted"].as_u64().unwrap() > 0);
    assert!(r["play"]["lateness"]["p99_us"].as_f64().is_some());
    // The host's own monitor sees the pulse (threshold 50 N, crossed near 201 ms).
    assert_eq!(r["host_monitor"]["triggered"], true);
    assert_eq!(r["host_monitor"]["onset_sensor"], 2);
    assert!(!tmp.path().read_dir().unwrap().any(|e| e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .contains("tmp")));
}

#[test]
fn listen_link_with_a_fake_unit_reply() {
    let tmp = tempfile::tempdir().unwrap();
    let (p, bytes) = stream_file(tmp.path());
    let report = tmp.path().join("r.json");
    let mut child = spawn(&[
        "hil",
        arg(&p),
        "--link",
        "listen:0",
        "--speed",
        "20",
        "--expect-reply",
        "--reply-timeout",
        "20",
        "--report",
        arg(&report),
    ]);
    let (addr, stdout) = announced(&mut child, "listening on ");
    let got = fake_unit(TcpStream::connect(addr).unwrap());
    let (code, text) = finish(child, stdout);
    assert_eq!(code, 0, "{text}");
    assert_eq!(got, bytes);
    assert!(text.contains("firmware event report:"), "{text}");
    assert!(text.contains("onset 1.2"), "{text}");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(r["event"]["triggered"], true);
    assert_eq!(r["event"]["rx"]["frames"], 905);
    assert_eq!(r["event"]["onset_us"], r["host_monitor"]["onset_us"]);
}

#[test]
fn tcp_client_link_and_missing_reply() {
    let tmp = tempfile::tempdir().unwrap();
    let (p, bytes) = stream_file(tmp.path());
    let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = l.local_addr().unwrap();
    let server = std::thread::spawn(move || {
        let (mut s, _) = l.accept().unwrap();
        let mut got = Vec::new();
        s.read_to_end(&mut got).unwrap();
        got
    });
    let link = format!("tcp:{addr}");
    let o = ringnet(&[
        "hil",
        arg(&p),
        "--link",
        &link,
        "--speed",
        "max",
        "--expect-reply",
        "--reply-timeout",
        "0.5",
    ]);
    // Nobody answers: exit 1 with the reason, and every byte was delivered.
    assert_eq!(o.status.code(), Some(1), "{o:?}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("no Event frame came back"));
    assert_eq!(server.join().unwrap(), bytes);
}

#[test]
fn pty_link_is_byte_exact() {
    let tmp = tempfile::tempdir().unwrap();
    let (p, bytes) = stream_file(tmp.path());
    let mut child = spawn(&["hil", arg(&p), "--link", "pty", "--speed", "max"]);
    let (slave, stdout) = announced(&mut child, "pty ");
    let mut f = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(&slave)
        .unwrap();
    let mut got = vec![0u8; bytes.len()];
    f.read_exact(&mut got).unwrap();
    let (code, text) = finish(child, stdout);
    assert_eq!(code, 0, "{text}");
    assert_eq!(got, bytes);
}

#[test]
fn bad_input_names_the_flag_value_and_fix() {
    let tmp = tempfile::tempdir().unwrap();
    let (p, bytes) = stream_file(tmp.path());
    let cases: &[(&[&str], &[&str])] = &[
        (&["--speed", "fast"], &["--speed", "fast", "realtime"]),
        (&["--speed", "0"], &["--speed", "0.001"]),
        (&["--faults", "drop=2"], &["--faults", "drop=2", "0 to 1"]),
        (
            &["--faults", "wobble=1"],
            &["--faults", "wobble", "burst_len"],
        ),
        (
            &["--link", "serial"],
            &["--link", "serial", "tcp:HOST:PORT"],
        ),
        (&["--link", "tcp:4444"], &["--link", "tcp:HOST:PORT"]),
        (
            &["--sensors", "lasers"],
            &["--sensors", "lasers", "transducers"],
        ),
        (&["--reply-timeout", "0"], &["--reply-timeout", "seconds"]),
        (&["--expect-reply"], &["--expect-reply", "listen:PORT"]),
    ];
    for (args, needles) in cases {
        let mut a = vec!["hil", arg(&p)];
        a.extend_from_slice(args);
        let o = ringnet(&a);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {o:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        for n in *needles {
            assert!(err.contains(n), "{args:?}: {n:?} not in {err}");
        }
        assert!(o.stdout.is_empty(), "{args:?}");
    }
    // A damaged recording is refused (replay needs an intact one), with status 2.
    let mut b = bytes.clone();
    b[100] ^= 0x11;
    let bad = tmp.path().join("bad.bin");
    std::fs::write(&bad, &b).unwrap();
    let o = ringnet(&["hil", arg(&bad)]);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("damaged"));
    // A missing file is a failure naming it.
    let o = ringnet(&["hil", "no/such/stream.bin"]);
    assert_eq!(o.status.code(), Some(1), "{o:?}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("no/such/stream.bin"));
}

#[test]
fn a_listener_nobody_connects_to_times_out() {
    let tmp = tempfile::tempdir().unwrap();
    let (p, _) = stream_file(tmp.path());
    let start = Instant::now();
    let o = ringnet(&[
        "hil",
        arg(&p),
        "--link",
        "listen:0",
        "--connect-timeout",
        "0.3",
    ]);
    assert_eq!(o.status.code(), Some(1), "{o:?}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("no client connected"));
    assert!(start.elapsed() < Duration::from_secs(20));
}
