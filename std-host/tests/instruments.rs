//! The instrument recorder on synthetic ground truth with known answers: a half-sine force
//! pulse on two tension links (one with a static hanging load that the zero balance removes),
//! a boulder crossing the cameras' view at a constant 7 m/s in the side camera's plane of
//! motion, and a net point whose displacement is prescribed. Checks: the stream decodes into
//! the same values as the tables and the written per-sensor CSV files; measured peaks are
//! within the noise and sampling tolerance of the true pulse; the trigger window starts
//! exactly 0.5 s before the threshold crossing; tracked speed and elongation errors are below
//! bounds derived from the centroid noise; the same seed gives the same bytes.

use ringnet::instruments::{InstrumentSettings, Recorder, STREAM_FILE};
use ringnet::output::{self, OutputSettings, RunMeta};
use ringnet::record::{GroundTruth, Recording, RigGeometry, RunOutput, Table};
use ringnet::streams::decode_to_csv;
use ringnet_core::wire::{self, Frame, MAX_FRAME};
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::Path;
use std::sync::{Arc, Mutex};

/// Barrier centre, m.
const CENTRE: [f64; 3] = [0.0, 0.0, 1.0];
/// Pulse start, duration (s) and amplitude (N) on TL01; TL02 carries half of it.
const PULSE_T0: f64 = 0.8;
const PULSE_LEN: f64 = 0.1;
const PULSE_N: f64 = 8000.0;
/// Static hanging load on TL01, N (tared out by the zero balance).
const STATIC_N: f64 = 25.0;
/// Boulder speed, m/s, along the 35° flume; it passes the barrier centre at `PASS_T`.
const SPEED: f64 = 7.0;
const PASS_T: f64 = 1.0;
/// Net point 0 moves `ELONG_M` downstream in `ELONG_T` s from the pulse start.
const ELONG_M: f64 = 0.8;
const ELONG_T: f64 = 0.134;

fn rig() -> RigGeometry {
    RigGeometry {
        barrier_centre: CENTRE,
        downslope: [1.0, 0.0, 0.0],
        up: [0.0, 0.0, 1.0],
        digest: 0x0123_4567_89ab_cdef,
    }
}

fn pulse(t: f64) -> f64 {
    let x = (t - PULSE_T0) / PULSE_LEN;
    if (0.0..=1.0).contains(&x) {
        PULSE_N * (PI * x).sin()
    } else {
        0.0
    }
}

fn flow_dir() -> [f64; 3] {
    let a = 35f64.to_radians();
    [a.cos(), 0.0, -a.sin()]
}

fn boulder(t: f64) -> [f64; 3] {
    let d = flow_dir();
    let s = SPEED * (t - PASS_T);
    // 0.3 m below the centre, so that it does not run through the net points.
    [CENTRE[0] + d[0] * s, 0.0, CENTRE[2] - 0.3 + d[2] * s]
}

fn elongation(t: f64) -> f64 {
    let x = ((t - PULSE_T0) / ELONG_T).clamp(0.0, 1.0);
    ELONG_M * 0.5 * (1.0 - (PI * x).cos())
}

fn net_points(t: f64) -> [[f64; 3]; 2] {
    [
        [CENTRE[0] + elongation(t), 0.0, CENTRE[2] + 0.2],
        [CENTRE[0], 0.0, CENTRE[2] + 0.6],
    ]
}

/// Frames handed live, with the simulated time of the step that handed them.
type Handed = Arc<Mutex<Vec<(f64, Vec<Frame>)>>>;

/// Runs the recorder from 0 to `t_end` at step `dt`.
fn record(settings: &InstrumentSettings, dt: f64, t_end: f64) -> Recording {
    record_with(settings, dt, t_end, None)
}

/// [`record`], handing the frames to a live tap that keeps them in `live`.
fn record_with(
    settings: &InstrumentSettings,
    dt: f64,
    t_end: f64,
    live: Option<Handed>,
) -> Recording {
    let mut rec = Recorder::new(settings, &rig(), &[1, 2]).unwrap();
    if let Some(live) = live {
        rec.set_live(Box::new(move |frames, t| {
            live.lock().unwrap().push((t, frames.to_vec()));
            Ok(())
        }));
    }
    let n = (t_end / dt).round() as u64;
    for i in 0..=n {
        let t = i as f64 * dt;
        let f = pulse(t);
        let links = [(1, STATIC_N + f), (2, 0.5 * f)];
        let net = net_points(t);
        rec.step(&GroundTruth {
            time_s: t,
            transducers: &links,
            boulder: boulder(t),
            boulder_radius: 0.2,
            net_points: &net,
            impact_force_n: 0.0,
        })
        .unwrap();
    }
    rec.set_state_digest(77);
    rec.finish().unwrap()
}

fn default_recording() -> &'static Recording {
    static REC: std::sync::OnceLock<Recording> = std::sync::OnceLock::new();
    REC.get_or_init(|| record(&InstrumentSettings::default(), 1e-5, 2.0))
}

fn table<'a>(rec: &'a Recording, name: &str) -> &'a Table {
    rec.tables
        .iter()
        .find(|t| t.name == name)
        .unwrap_or_else(|| panic!("no table {name}"))
}

fn col(t: &Table, name: &str) -> Vec<f64> {
    let i = t.column(name).unwrap();
    t.rows.iter().map(|r| r[i]).collect()
}

fn num(v: &serde_json::Value, path: &str) -> f64 {
    let mut cur = v;
    for k in path.split('.') {
        cur = &cur[k];
    }
    cur.as_f64().unwrap_or_else(|| panic!("{path}: {cur}"))
}

fn summary(rec: &Recording) -> serde_json::Value {
    serde_json::Value::Object(rec.summary.clone())
}

fn read_csv(path: &Path) -> Vec<BTreeMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            h.iter()
                .cloned()
                .zip(rec.iter().map(String::from))
                .collect()
        })
        .collect()
}

#[test]
fn trigger_window_starts_half_a_second_before_the_crossing() {
    let rec = default_recording();
    let s = summary(rec);
    assert_eq!(s["triggered"], true);
    let t0 = num(&s, "trigger_time_s");
    // The pulse is 251 N one sample after it starts: the 8-sample mean crosses 5 N at the
    // first or second sample after the start (the 250 Hz filter delays the rise by ~0.9 ms).
    assert!(
        t0 > PULSE_T0 && t0 <= PULSE_T0 + 0.0025,
        "trigger at {t0} s"
    );
    assert_eq!(s["trigger_sensor"], "TL01");
    assert_eq!(s["pre_trigger_complete"], true);
    assert!((num(&s, "recorded_pre_trigger_s") - 0.5).abs() < 1e-9);
    let t0_us = (t0 * 1e6).round() as u64;
    for id in [1, 2] {
        let ts = col(table(rec, &format!("transducer_{id}")), "timestamp_us");
        // Exactly [t0 − 0.5 s, t0 + 1 s) at 1 kHz.
        assert_eq!(ts[0] as u64, t0_us - 500_000, "TL0{id}");
        assert_eq!(ts.len(), 1500);
        assert_eq!(*ts.last().unwrap() as u64, t0_us + 999_000);
    }
    for cam in ["camera_front", "camera_side"] {
        let ts = col(table(rec, cam), "timestamp_us");
        assert_eq!(ts[0] as u64, t0_us - 500_000, "{cam}");
        assert!(*ts.last().unwrap() < (t0_us + 1_000_000) as f64);
    }
}

#[test]
fn measured_peaks_match_the_true_pulse_within_noise() {
    let rec = default_recording();
    let s = summary(rec);
    // The zero balance removed the static load: TL01 reads the change since the net hung.
    let offset = num(&s, "transducers.TL01.calibration_offset_n");
    // nominal −20 N (5 mV offset) minus the 25 N static load
    assert!((offset - (-20.0 - STATIC_N)).abs() < 1.5, "offset {offset}");
    for (name, amp, stat) in [("TL01", PULSE_N, STATIC_N), ("TL02", 0.5 * PULSE_N, 0.0)] {
        let measured = num(&s, &format!("transducers.{name}.measured_peak_n"));
        let true_peak = num(&s, &format!("transducers.{name}.true_peak_n"));
        assert!(
            (true_peak - (amp + stat)).abs() < 1e-3,
            "{name} true {true_peak}"
        );
        // Tolerance: noise 2 N rms, of which the largest of the ~3 samples near the crest can
        // be up to 5σ = 10 N; the nearest sample is within 0.5 ms of the crest (≤ 1 N below
        // it for a 0.1 s half sine); tare error 2 N/√50 = 0.3 N; drift 0.1 N; 1 LSB 5 mN;
        // the 250 Hz filter passes the 5 Hz pulse within 1e-5.
        let err = measured - (true_peak - stat);
        assert!(
            err.abs() < 12.0,
            "{name}: measured {measured}, true {true_peak}"
        );
    }
    assert!(
        (num(&s, "measured_peak_transducer_force_n") - PULSE_N).abs() < 12.0,
        "{s}"
    );
    assert_eq!(s["measured_peak_transducer"], "TL01");
    // Before the pulse, the zeroed readings are noise around 0 (2 N rms).
    let t = table(rec, "transducer_1");
    let before: Vec<f64> = t
        .rows
        .iter()
        .filter(|r| r[0] < PULSE_T0 * 1e6)
        .map(|r| r[2])
        .collect();
    let mean = before.iter().sum::<f64>() / before.len() as f64;
    let rms = (before.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / before.len() as f64).sqrt();
    assert!(mean.abs() < 0.5 && (rms - 2.0).abs() < 0.3, "{mean} {rms}");
}

#[test]
fn tracked_speed_and_elongation_errors_are_within_the_noise_bounds() {
    let rec = default_recording();
    let s = summary(rec);
    let tr = &s["tracking"];
    // Side camera at 6 m, f = 1500 px: 4 mm/px at the plane of motion; centroid noise 0.1 px
    // and 1/16 px quantisation (0.018 px rms) give σ = 0.41 mm per axis. The slope of an
    // 11-frame straight-line fit at 1 ms spacing has σ/(1 ms · √110) = 0.039 m/s along the
    // track (the cross-track error changes the speed only to second order). Bounds: RMS
    // 1.5 × that, max 5 ×.
    let rms = num(tr, "boulder_speed_rms_error_mps");
    let max = num(tr, "boulder_speed_max_error_mps");
    let frames = num(tr, "boulder_speed_frames");
    eprintln!("speed: rms {rms} max {max} over {frames} frames");
    assert!(frames > 500.0, "{tr}");
    assert!(rms < 0.06 && max < 0.2, "{tr}");
    let t = table(rec, "tracking");
    for v in col(t, "boulder_speed_true_mps") {
        assert!(v.is_nan() || (v - SPEED).abs() < 1e-6, "{v}");
    }
    // Elongation: the distance of two noisy positions, σ ≈ 0.41 mm · √2 along the motion.
    let rms = num(tr, "net_elongation_rms_error_m");
    let max = num(tr, "net_elongation_max_error_m");
    eprintln!("elongation: rms {rms} max {max}");
    assert!(rms < 1.0e-3 && max < 3.5e-3, "{tr}");
    let peak = num(tr, "max_net_elongation_m");
    let peak_true = num(tr, "max_net_elongation_true_m");
    assert!((peak_true - ELONG_M).abs() < 1e-9, "{peak_true}");
    assert!((peak - ELONG_M).abs() < 3.5e-3, "{peak}");
    let after = num(tr, "max_net_elongation_true_after_trigger_s");
    assert!(
        after > ELONG_T - 0.003 && after < ELONG_T + 0.002,
        "{after}"
    );
}

#[test]
fn noise_free_cameras_track_to_the_quantisation() {
    let mut st = InstrumentSettings::default();
    st.cameras.side.noise_px = 0.0;
    st.cameras.front.enabled = false;
    let rec = record(&st, 2e-5, 1.6);
    let tr = &summary(&rec)["tracking"];
    // Only the 1/16 px quantisation. Without noise to dither it, its error is a sawtooth
    // along the track, not white (0.007 m/s if it were): hard bound per axis, with |e| ≤ 1/32 px
    // = 0.125 mm, (0.125 mm · Σ|k|) / (1 ms · Σk²) = 0.125 · 30/110 = 0.034 m/s, so 0.048 m/s
    // for the speed; measured RMS 0.013 m/s.
    let rms = num(tr, "boulder_speed_rms_error_mps");
    let max = num(tr, "boulder_speed_max_error_mps");
    assert!(max < 0.048 && rms < 0.02, "{tr}");
    assert!(num(tr, "net_elongation_max_error_m") < 0.25e-3, "{tr}");
    let side = table(&rec, "camera_side");
    // Measured and true pixels differ by at most half a quantisation step (+ blur curvature).
    for r in &side.rows {
        if r[4] == 0.0 {
            assert!((r[2] - r[5]).abs() <= 1.0 / 32.0 + 1e-6, "{r:?}");
            assert!((r[3] - r[6]).abs() <= 1.0 / 32.0 + 1e-6, "{r:?}");
        }
    }
    assert!(!rec.tables.iter().any(|t| t.name == "camera_front"));
}

#[test]
fn stream_decodes_into_the_tables_and_the_written_csv_files() {
    let rec = default_recording();
    let dir = tempfile::tempdir().unwrap();
    let out = RunOutput {
        recording: Some(rec.clone()),
        ..RunOutput::default()
    };
    let meta = RunMeta {
        scenario: "synthetic".into(),
        wall_s: 0.0,
    };
    output::write_all(dir.path(), &out, &OutputSettings::default(), &meta).unwrap();
    let streams = dir.path().join("streams");
    let bin = streams.join(STREAM_FILE);
    assert_eq!(std::fs::read(&bin).unwrap(), rec.streams[0].1);
    let decoded = dir.path().join("decoded");
    let report = decode_to_csv(&bin, &decoded).unwrap();
    assert!(report.is_complete(), "{report}");
    assert_eq!(report.triggers.len(), 1);
    assert_eq!(report.end.as_ref().unwrap().state_digest, 77);
    assert_eq!(report.header.unwrap().scenario_digest, rig().digest);
    // The per-sensor files of the run are byte for byte what `ringnet decode` writes.
    for name in ["TL01.csv", "TL02.csv", "CAM_FRONT.csv", "CAM_SIDE.csv"] {
        assert_eq!(
            std::fs::read(streams.join(name)).unwrap(),
            std::fs::read(decoded.join(name)).unwrap(),
            "{name}"
        );
    }
    // The tables' measured columns are the decoded values.
    for id in [1, 2] {
        let t = table(rec, &format!("transducer_{id}"));
        let rows = read_csv(&decoded.join(format!("TL0{id}.csv")));
        assert_eq!(rows.len(), t.rows.len());
        for (r, d) in t.rows.iter().zip(&rows) {
            assert_eq!(r[0], d["timestamp_us"].parse::<f64>().unwrap());
            assert_eq!(r[1], d["raw_counts"].parse::<f64>().unwrap());
            assert_eq!(r[3], d["flags"].parse::<f64>().unwrap());
            // printed with 4 decimals
            assert!((r[2] - d["force_n"].parse::<f64>().unwrap()).abs() <= 5e-5);
        }
        // and the table file has them as integers where they are
        let written = read_csv(&streams.join(format!("transducer_{id}.csv")));
        assert_eq!(written[0]["timestamp_us"], rows[0]["timestamp_us"]);
        assert_eq!(written[0]["raw_counts"], rows[0]["raw_counts"]);
    }
    let side = table(rec, "camera_side");
    let rows = read_csv(&decoded.join("CAM_SIDE.csv"));
    let targets = 3;
    assert_eq!(side.rows.len(), rows.len() * targets);
    for (k, d) in rows.iter().enumerate() {
        for j in 0..targets {
            let r = &side.rows[k * targets + j];
            assert_eq!(r[0], d["timestamp_us"].parse::<f64>().unwrap());
            assert_eq!(r[1], j as f64);
            assert_eq!(r[2], d[&format!("target{j}_u_px")].parse::<f64>().unwrap());
            assert_eq!(r[3], d[&format!("target{j}_v_px")].parse::<f64>().unwrap());
            assert_eq!(r[4], d[&format!("target{j}_flags")].parse::<f64>().unwrap());
        }
    }
    // summary.json carries the instruments' summary.
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["instruments"]["triggered"], true);
    assert!(s["instruments"]["tracking"]["boulder_speed_rms_error_mps"].is_number());
    for name in ["tracking.csv", "camera_side.csv", "transducer_1.csv"] {
        assert!(streams.join(name).is_file(), "{name}");
    }
    // No temporary files.
    assert!(std::fs::read_dir(&streams).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .starts_with('.')));

    // `[output] streams = false`: nothing under streams/, the summary still has instruments.
    let dir2 = tempfile::tempdir().unwrap();
    let off = OutputSettings {
        streams: false,
        ..OutputSettings::default()
    };
    output::write_all(dir2.path(), &out, &off, &meta).unwrap();
    assert!(!dir2.path().join("streams").exists());
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir2.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["instruments"]["triggered"], true);
}

#[test]
fn same_seed_same_bytes_other_seed_other_noise() {
    let st = InstrumentSettings {
        seed: 9,
        ..InstrumentSettings::default()
    };
    let a = record(&st, 5e-5, 1.9);
    let b = record(&st, 5e-5, 1.9);
    assert_eq!(a.streams, b.streams);
    let c = record(
        &InstrumentSettings {
            seed: 10,
            ..st.clone()
        },
        5e-5,
        1.9,
    );
    assert_ne!(a.streams, c.streams);
    // Same instants, different noise.
    let (ta, tc) = (table(&a, "transducer_1"), table(&c, "transducer_1"));
    assert_eq!(col(ta, "timestamp_us"), col(tc, "timestamp_us"));
    let differ = ta
        .rows
        .iter()
        .zip(&tc.rows)
        .filter(|(x, y)| x[1] != y[1])
        .count();
    assert!(differ > ta.rows.len() * 9 / 10, "{differ}");
    assert_eq!(col(ta, "true_force_n"), col(tc, "true_force_n"));
}

#[test]
fn untriggered_and_continuous_recordings() {
    // A threshold the pulse never reaches: the logger records nothing.
    let mut st = InstrumentSettings::default();
    st.trigger.threshold_n = 50_000.0;
    let rec = record(&st, 5e-5, 1.0);
    let s = summary(&rec);
    assert_eq!(s["triggered"], false);
    assert!(table(&rec, "transducer_1").rows.is_empty());
    // Trigger off: everything, from the first step.
    st.trigger.enabled = false;
    let rec = record(&st, 5e-5, 1.0);
    let t = table(&rec, "transducer_1");
    assert_eq!(t.rows.len(), 1001);
    assert_eq!(t.rows[0][0], 0.0);
}

/// The live tap sees the stream file frame for frame, each frame at the end of the step that
/// made it final: the opening once the transducers are zeroed, the recorded window from the
/// trigger on (its pre-trigger part at once), each later sample within one step of its instant,
/// the end frame at the last step; never a frame before its instant.
#[test]
fn live_tap_hands_the_stream_file_over_as_it_becomes_final() {
    let dt = 5e-5;
    let mut untriggered = InstrumentSettings::default();
    untriggered.trigger.threshold_n = 50_000.0;
    let mut continuous = InstrumentSettings::default();
    continuous.trigger.enabled = false;
    for (what, st) in [
        ("triggered", InstrumentSettings::default()),
        ("untriggered", untriggered),
        ("continuous", continuous),
    ] {
        let live: Handed = Arc::default();
        let rec = record_with(&st, dt, 1.2, Some(live.clone()));
        let handed = live.lock().unwrap().clone();
        // Byte for byte the stream file, and the same as without a tap.
        let mut bytes = vec![wire::DELIMITER];
        let mut buf = [0u8; MAX_FRAME];
        for f in handed.iter().flat_map(|(_, fs)| fs) {
            let n = wire::encode(f, &mut buf).unwrap();
            bytes.extend_from_slice(&buf[..n]);
        }
        assert_eq!(bytes, rec.streams[0].1, "{what}");
        assert_eq!(record(&st, dt, 1.2).streams, rec.streams, "{what}");
        // Never before its instant; handed times never decrease.
        for (t, fs) in &handed {
            for f in fs {
                if let Some(us) = ringnet_hil::schedule::frame_time_us(f) {
                    assert!(us as f64 <= t * 1e6 + 1e-3, "{what}: {f:?} handed at {t}");
                }
            }
        }
        assert!(handed.windows(2).all(|w| w[0].0 <= w[1].0), "{what}");
        let (t_last, last) = handed.last().unwrap();
        assert!(matches!(last.last(), Some(Frame::End(_))), "{what}");
        assert!((t_last - 1.2).abs() < dt, "{what}: end at {t_last}");
        // The opening (header and descriptions) once both channels have read past the 50 ms
        // tare window.
        let (t_first, first) = &handed[0];
        assert!(matches!(first[0], Frame::Header(_)), "{what}");
        assert!((t_first - 0.05).abs() < 2.0 * dt, "{what}: {t_first}");
        let s = summary(&rec);
        match what {
            "triggered" => {
                // The whole pre-trigger half second at the trigger's step.
                assert!(first
                    .iter()
                    .all(|f| matches!(f, Frame::Header(_) | Frame::Sensor(_))));
                let t0 = num(&s, "trigger_time_s");
                let (t_burst, burst) = &handed[1];
                assert!((t_burst - t0).abs() < dt, "{t_burst} vs {t0}");
                let timed: Vec<u64> = burst
                    .iter()
                    .filter_map(ringnet_hil::schedule::frame_time_us)
                    .collect();
                assert_eq!(timed[0], (t0 * 1e6).round() as u64 - 500_000);
                // After that, each sample within one step of its instant.
                for (t, fs) in &handed[2..] {
                    for f in fs {
                        if let Frame::Sample(x) = f {
                            assert!(t * 1e6 - (x.t_us as f64) < dt * 1e6 + 1e-3, "{x:?} at {t}");
                        }
                    }
                }
            }
            // Nothing recorded: the opening, and the end frame at the end.
            "untriggered" => assert_eq!(handed.len(), 2),
            // Everything: the first 50 ms come with the opening.
            _ => assert!(first.iter().any(|f| matches!(f, Frame::Sample(_)))),
        }
    }
}

/// A scenario with `instruments` (TOML text under `[instruments]`, empty: no table).
fn instruments_of(instruments: &str) -> Result<Option<InstrumentSettings>, Vec<(String, String)>> {
    let src = format!(
        "[scenario]\nname = \"i\"\n[run]\nduration_s = 1.0\n[model]\nkind = \"rockfall\"\n{instruments}"
    );
    ringnet::scenario::parse_str(&src, "i.toml")
        .map(|s| s.instruments)
        .map_err(|e| {
            e.diagnostics
                .into_iter()
                .map(|d| (d.path, d.message))
                .collect()
        })
}

/// `[instruments]` is read with its scenario: absent keys keep the barrier test's instruments;
/// a wrong key, value or type is reported at its key path.
#[test]
fn settings_from_a_scenario() {
    assert_eq!(instruments_of(""), Ok(None));
    let s = instruments_of(
        "[instruments]\nseed = 4\n[instruments.trigger]\nthreshold_n = 20.0\n\
         [instruments.cameras.side]\nfps = 2000\nexposure_s = 2e-4\n",
    )
    .unwrap()
    .unwrap();
    assert_eq!(s.seed, 4);
    assert_eq!(s.trigger.threshold_n, 20.0);
    assert_eq!(s.trigger.pre_s, 0.5);
    assert_eq!(s.cameras.side.fps, 2000);
    assert_eq!(s.cameras.front.fps, 1000);
    let one = |table: &str| {
        let e = instruments_of(table).unwrap_err();
        assert_eq!(e.len(), 1, "{e:?}");
        e.into_iter().next().unwrap()
    };
    let (path, message) = one("[instruments.cameras.side]\nfsp = 2000\n");
    assert!(path.starts_with("instruments.cameras.side"), "{path}");
    assert!(message.contains("fsp"), "{message}");
    let (path, _) = one("[instruments.trigger]\npre_s = -1.0\n");
    assert_eq!(path, "instruments.trigger.pre_s");
    let (path, _) = one("[instruments.transducers]\nrate_hz = \"fast\"\n");
    assert_eq!(path, "instruments.transducers.rate_hz");
}

#[test]
fn bad_ids_are_refused_when_the_recorder_is_built() {
    let mut st = InstrumentSettings::default();
    st.trigger.channel = Some(7);
    assert!(Recorder::new(&st, &rig(), &[1, 2]).is_err());
    assert!(Recorder::new(&InstrumentSettings::default(), &rig(), &[1, 70_000]).is_err());
    st.trigger.channel = None;
    st.cameras.front.id = Some(2);
    let mut rec = Recorder::new(&st, &rig(), &[1, 2]).unwrap();
    let e = rec
        .step(&GroundTruth {
            time_s: 0.0,
            transducers: &[(1, 0.0), (2, 0.0)],
            boulder: [0.0; 3],
            boulder_radius: 0.2,
            net_points: &[],
            impact_force_n: 0.0,
        })
        .unwrap_err();
    assert!(e.to_string().contains("cameras.front.id"), "{e}");
}
