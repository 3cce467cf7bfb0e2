//! `ringnet hil --live` on the small rockfall scenario (about 2 s a run), streamed to a TCP
//! sink on 127.0.0.1: on the virtual clock (simulated time, so a loaded machine cannot make a
//! frame late) the bytes are the recorded stream file's and no frame is late; a stream 100×
//! faster than the simulation is reported as fallen behind; on the wall clock a fake unit's
//! Event reply is received and timed against the stream's end; bad input exits 2.

mod common;

use common::{fake_unit, ringnet};
use std::io::Read;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::thread::JoinHandle;

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../examples/scenarios/{name}.toml"))
}

fn arg(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A TCP sink on 127.0.0.1 that keeps every byte until the sender closes; its `tcp:` link.
fn sink() -> (String, JoinHandle<Vec<u8>>) {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let link = format!("tcp:{}", l.local_addr().unwrap());
    let h = std::thread::spawn(move || {
        let (mut s, _) = l.accept().unwrap();
        let mut got = Vec::new();
        s.read_to_end(&mut got).unwrap();
        got
    });
    (link, h)
}

fn report(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// `ringnet hil --live` with a report; the report and stderr.
fn live(tmp: &Path, link: &str, speed: &str, more: &[&str]) -> (serde_json::Value, String) {
    let quick = scenario("rockfall_quick");
    let rep = tmp.join(format!("live_{}.json", speed.replace(':', "_")));
    let mut a = vec![
        "hil",
        arg(&quick),
        "--live",
        "--link",
        link,
        "--speed",
        speed,
        "--report",
        arg(&rep),
    ];
    a.extend_from_slice(more);
    let o = ringnet(&a);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{err}");
    // Live, every message is on stderr.
    assert!(o.stdout.is_empty(), "{err}");
    (report(&rep), err)
}

#[test]
fn live_stream_on_the_virtual_clock_is_the_recorded_file_with_no_frame_late() {
    let tmp = tempfile::tempdir().unwrap();
    let (link, got) = sink();
    let (r, err) = live(tmp.path(), &link, "virtual", &[]);
    let got = got.join().unwrap();
    // The same scenario recorded by `ringnet run`: the link carried its stream file byte for
    // byte (the file starts with a 0x00, and so does the link).
    let out = tmp.path().join("run");
    let o = ringnet(&["run", arg(&scenario("rockfall_quick")), "--out", arg(&out)]);
    assert!(o.status.success(), "{o:?}");
    let file = std::fs::read(out.join("streams/instruments.bin")).unwrap();
    assert_eq!(got.len(), file.len());
    assert!(got == file, "the live bytes differ from the recorded file");
    let frames = r["schedule"]["frames"].as_u64().unwrap();
    assert!(frames > 6000, "{r}");
    let l = &r["play"]["lateness"];
    assert_eq!(l["count"], frames);
    assert_eq!(l["max_us"], 0.0);
    assert_eq!((&l["over_1ms"], &l["over_5ms"]), (&0.into(), &0.into()));
    let v = &r["live"];
    assert_eq!(v["clock"], "virtual");
    assert_eq!(v["fell_behind"], false);
    assert_eq!(v["slots_behind"], 0);
    assert_eq!(v["complete"], true);
    // The clock started at the trigger, half a second after the stream's first frame, and the
    // simulation stayed ahead of the stream the whole time.
    let lag = v["started_sim_s"].as_f64().unwrap() - v["t0_s"].as_f64().unwrap();
    assert!((lag - 0.5).abs() < 1e-3, "{v}");
    assert!(v["min_lead_ms"].as_f64().unwrap() > 0.0, "{v}");
    assert!(err.contains("kept up"), "{err}");
    assert!(
        !err.contains("warning: the simulation fell behind"),
        "{err}"
    );
}

#[test]
fn a_stream_far_faster_than_the_simulation_is_reported_as_fallen_behind() {
    let tmp = tempfile::tempdir().unwrap();
    let (link, got) = sink();
    // 100× the virtual clock: the half second of pre-trigger lead is used up within ~5 ms of
    // simulated time, and the rest of the impact (~0.05 s) comes late.
    let (r, err) = live(tmp.path(), &link, "virtual:100", &[]);
    let got = got.join().unwrap();
    let v = &r["live"];
    assert_eq!(v["fell_behind"], true, "{v}");
    assert!(v["slots_behind"].as_u64().unwrap() > 10, "{v}");
    let behind = v["max_behind_ms"].as_f64().unwrap();
    let post_ms = 1e3 * (r["schedule"]["duration_s"].as_f64().unwrap() - 0.5);
    assert!(
        behind > 10.0 && behind <= post_ms + 1.0,
        "{behind} ms, {post_ms} ms: {v}"
    );
    assert!(v["min_lead_ms"].as_f64().unwrap() < 0.0, "{v}");
    // On the virtual clock a frame is late exactly when its slot was behind.
    let l = &r["play"]["lateness"];
    assert!(
        (l["max_us"].as_f64().unwrap() - 1e3 * behind).abs() < 1e-6,
        "{l}"
    );
    assert!(l["over_5ms"].as_u64().unwrap() > 0, "{l}");
    assert!(err.contains("warning: the simulation fell behind"), "{err}");
    // Falling behind delays frames; it does not change them.
    assert_eq!(
        got.len() as u64,
        r["play"]["bytes_written"].as_u64().unwrap()
    );
    assert_eq!(r["live"]["complete"], true);
}

#[test]
fn wall_clock_live_run_gets_the_units_reply_and_times_it_against_the_stream_end() {
    let tmp = tempfile::tempdir().unwrap();
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let link = format!("tcp:{}", l.local_addr().unwrap());
    let unit = std::thread::spawn(move || fake_unit(l.accept().unwrap().0));
    let (r, err) = live(
        tmp.path(),
        &link,
        "1",
        &["--expect-reply", "--reply-timeout", "20"],
    );
    let got = unit.join().unwrap();
    assert!(err.contains("firmware event report:"), "{err}");
    assert_eq!(r["live"]["clock"], "wall");
    assert_eq!(r["live"]["complete"], true);
    // The unit decoded every frame sent; its report came after the End frame it answers,
    // within the timeout, and is timed from the first byte and from the stream's end.
    assert_eq!(r["event"]["rx"]["frames"], r["schedule"]["frames"]);
    assert_eq!(
        got.len() as u64,
        r["play"]["bytes_written"].as_u64().unwrap()
    );
    let after_end = r["reply_after_end_s"].as_f64().unwrap();
    let after_first = r["reply_after_s"].as_f64().unwrap();
    assert!((0.0..20.0).contains(&after_end), "{after_end}");
    assert!(after_first >= after_end, "{after_first} {after_end}");
    // Real time: the stream took its own duration on the wall clock (or longer, if behind).
    let wall = r["play"]["wall_s"].as_f64().unwrap();
    let dur = r["schedule"]["duration_s"].as_f64().unwrap();
    assert!(wall >= dur * 0.99, "{wall} s for {dur} s of stream");
    assert!(r["live"]["fell_behind"].is_boolean());
    assert!(r["play"]["lateness"]["over_1ms"].is_u64());
}

#[test]
fn live_bad_input_names_the_flag_and_the_fix() {
    let tmp = tempfile::tempdir().unwrap();
    let bin = tmp.path().join("instruments.bin");
    std::fs::write(&bin, [0u8]).unwrap();
    let quick = scenario("rockfall_quick");
    let tensile = scenario("ring_tensile");
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        // A recording cannot be simulated.
        (
            vec![arg(&bin), "--live"],
            &["--live", ".toml", "without --live"],
        ),
        // A scenario without instruments has nothing to stream.
        (
            vec![arg(&tensile), "--live"],
            &["--live", "rockfall", "[instruments]"],
        ),
        // The virtual clock is a running simulation's.
        (
            vec![arg(&quick), "--speed", "virtual"],
            &["--speed virtual", "--live", "--speed 20"],
        ),
        (
            vec![arg(&quick), "--live", "--speed", "virtual:0"],
            &["--speed", "virtual:0", "0.001"],
        ),
    ];
    for (args, needles) in cases {
        let mut a = vec!["hil"];
        a.extend_from_slice(&args);
        let o = ringnet(&a);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {o:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        for n in needles {
            assert!(err.contains(n), "{args:?}: {n:?} not in {err}");
        }
    }
}
