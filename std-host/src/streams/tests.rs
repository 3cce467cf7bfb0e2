//! Tests of the stream writers and the decoder: a synthetic run written, decoded and
//! compared, a corrupted stream, and a writer dropped before it finished.

use super::*;
use ringnet_core::sensors::{AnalogConfig, AnalogSensor, Camera, CameraConfig, Laser, LaserConfig};
use ringnet_core::wire::{Counts, EndOfStream, SensorCount, StreamHeader, FORMAT_VERSION};
use ringnet_core::{Real, Vec3};
use std::collections::BTreeMap;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ringnet-streams-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    d
}

/// A short synthetic run: two tension links, a laser and a camera with two targets.
fn frames() -> Vec<Frame> {
    let mut tl1 = AnalogSensor::new(1, AnalogConfig::tension_link_20kn(), 5).unwrap();
    let mut tl2 = AnalogSensor::new(2, AnalogConfig::tension_link_20kn(), 5).unwrap();
    let mut laser = Laser::new(30, LaserConfig::over_flume(Vec3::ZERO, Vec3::Z, 0.25), 5).unwrap();
    let mut cfg = CameraConfig::default_front(Vec3::new(0.0, 0.0, 1.0), Vec3::X, Vec3::Z);
    cfg.targets = 2;
    let mut cam = Camera::new(11, cfg, 5).unwrap();
    let infos = [
        tl1.info("TL01"),
        tl2.info("TL02"),
        laser.info("laser"),
        cam.info("cam front"),
    ];
    let mut out = vec![Frame::Header(StreamHeader {
        version: FORMAT_VERSION,
        scenario_digest: 1,
        seed: 5,
        sensor_count: infos.len() as u16,
    })];
    out.extend(infos.iter().cloned().map(Frame::Sensor));
    let dt = 1e-5;
    for i in 0..=2000u32 {
        let t = i as Real * dt;
        let f = 10_000.0 * t;
        tl1.update(t, f, |s| out.push(Frame::Sample(s))).unwrap();
        tl2.update(t, -f, |s| out.push(Frame::Sample(s))).unwrap();
        laser
            .update(t, if t < 0.01 { 0.01 } else { 0.24 }, |s| {
                out.push(Frame::Sample(s))
            })
            .unwrap();
        let b = Vec3::new(-1.0 + 5.0 * t, 0.0, 1.0);
        cam.update(t, &[b, Vec3::new(0.0, 0.5, 1.2)], &[], |c| {
            out.push(Frame::Camera(c))
        })
        .unwrap();
    }
    let mut counts = Counts::new();
    for (id, n) in [
        (1, tl1.count()),
        (2, tl2.count()),
        (30, laser.count()),
        (11, cam.count()),
    ] {
        counts
            .push(SensorCount {
                sensor: id,
                count: n,
            })
            .unwrap();
    }
    out.push(Frame::End(EndOfStream {
        counts,
        state_digest: 77,
    }));
    out
}

fn read_dir(d: &Path) -> BTreeMap<String, String> {
    fs::read_dir(d)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                fs::read_to_string(&p).unwrap(),
            )
        })
        .collect()
}

#[test]
fn live_csv_and_decoded_csv_are_identical() {
    let d = scratch("roundtrip");
    let frames = frames();
    let mut w = StreamWriter::create(&d.join("run.rnet")).unwrap();
    let mut csv = CsvWriters::create(&d.join("live")).unwrap();
    for f in &frames {
        w.write(f).unwrap();
        csv.write(f).unwrap();
    }
    w.finish().unwrap();
    csv.finish().unwrap();
    let report = decode_to_csv(&d.join("run.rnet"), &d.join("decoded")).unwrap();
    assert!(report.is_complete(), "{report}");
    let live = read_dir(&d.join("live"));
    assert_eq!(live, read_dir(&d.join("decoded")));
    let names: Vec<&str> = live.keys().map(|s| s.as_str()).collect();
    assert_eq!(
        names,
        ["TL01.csv", "TL02.csv", "cam_front.csv", "laser.csv"]
    );
    let tl = &live["TL01.csv"];
    let mut lines = tl.lines();
    assert_eq!(
        lines.next(),
        Some("timestamp_us,counter,raw_counts,flags,force_n")
    );
    assert_eq!(tl.lines().count(), 1 + 21);
    assert!(live["laser.csv"].starts_with("timestamp_us,counter,raw_counts,flags,distance_m\n"));
    // Dropout rows have an empty distance (NaN in pandas).
    assert!(live["laser.csv"].lines().any(|l| l.ends_with(",4,")));
    assert!(live["cam_front.csv"].starts_with(
        "timestamp_us,counter,target0_u_px,target0_v_px,target0_flags,target1_u_px,target1_v_px,target1_flags\n"
    ));
    assert_eq!(report.sensors.len(), 4);
    assert_eq!(report.sensors[0].samples, 21);
    // No temporary files are left behind.
    assert!(fs::read_dir(&d).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .ends_with(".tmp")));
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn corrupted_stream_is_reported_not_fatal() {
    let d = scratch("corrupt");
    let mut w = StreamWriter::create(&d.join("run.rnet")).unwrap();
    for f in &frames() {
        w.write(f).unwrap();
    }
    w.finish().unwrap();
    let mut bytes = fs::read(d.join("run.rnet")).unwrap();
    let n = bytes.len();
    bytes[n / 2] ^= 0x20; // one corrupted frame
    bytes.truncate(n - 3); // and the end frame cut off
    fs::write(d.join("bad.rnet"), &bytes).unwrap();
    let r = decode_to_csv(&d.join("bad.rnet"), &d.join("csv")).unwrap();
    assert!(!r.is_complete());
    assert!(r.end.is_none());
    assert_eq!(r.stats.truncated, 1);
    assert!(r.stats.bad() >= 2, "{r}");
    assert!(r.sensors.iter().map(|s| s.counter_gaps).sum::<u64>() <= 1);
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn unfinished_writer_leaves_nothing() {
    let d = scratch("atomic");
    {
        let mut w = StreamWriter::create(&d.join("run.rnet")).unwrap();
        w.write(&frames()[0]).unwrap();
    }
    assert_eq!(fs::read_dir(&d).unwrap().count(), 0);
    fs::remove_dir_all(&d).unwrap();
}
