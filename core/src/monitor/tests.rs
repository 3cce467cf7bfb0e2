//! Tests of the impact monitor: frame streams with a known pulse, a dip, spikes and drift,
//! saturation and garbage, against the report they must give.

use super::*;
use crate::wire::{Calibration, Name, StreamHeader, Unit};

const GAIN: f32 = 0.01;

fn info(id: u16, kind: SensorKind) -> Frame {
    Frame::Sensor(SensorInfo {
        id,
        kind,
        name: Name::new(),
        unit: Unit::new(),
        rate_hz: 1000,
        calibration: Calibration {
            gain: GAIN,
            offset: -3.0,
        },
        capacity: 20_000.0,
        camera: None,
    })
}

fn header() -> Frame {
    Frame::Header(StreamHeader {
        version: 1,
        scenario_digest: 0,
        seed: 0,
        sensor_count: 0,
    })
}

/// Deterministic noise in [-2, 2) N.
struct Noise(u32);
impl Noise {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        ((self.0 >> 8) as f32 / (1u32 << 24) as f32) * 4.0 - 2.0
    }
}

fn sample(id: u16, k: u32, value: f32, flags: u8) -> Frame {
    Frame::Sample(Sample {
        sensor: id,
        counter: k,
        t_us: k as u64 * 1000,
        raw: libm::roundf((value + 3.0) / GAIN) as i32,
        flags,
    })
}

/// Runs channels 1 and 2 for `n` ms with `f(channel, ms) -> value` plus noise.
fn run(n: u32, end: bool, f: impl Fn(u16, u32) -> f32) -> (Monitor, heapless::Vec<Notice, 16>) {
    let mut m = Monitor::new(Config::DEFAULT);
    let mut notes = heapless::Vec::new();
    let mut noise = Noise(7);
    for fr in [
        header(),
        info(1, SensorKind::TensionLink),
        info(2, SensorKind::LoadCell),
    ] {
        let _ = m.push(&fr);
    }
    for k in 0..n {
        for id in [1u16, 2] {
            if let Some(x) = m.push(&sample(id, k, f(id, k) + noise.next(), 0)) {
                notes.push(x).unwrap();
            }
        }
    }
    if end {
        let end = Frame::End(crate::wire::EndOfStream {
            counts: Default::default(),
            state_digest: 0,
        });
        if let Some(x) = m.push(&end) {
            notes.push(x).unwrap();
        }
    }
    (m, notes)
}

/// 5 kN half-sine of 100 ms on channel 2 starting at 600 ms, 200 N offset on both.
fn pulse(id: u16, k: u32) -> f32 {
    let base = 200.0;
    if id == 2 && (600..700).contains(&k) {
        base + 5000.0 * libm::sinf(core::f32::consts::PI * (k - 600) as f32 / 100.0)
    } else {
        base
    }
}

#[test]
fn onset_peak_and_duration_of_a_pulse() {
    let (m, notes) = run(1000, true, pulse);
    let r = m.report(RxCounts::default());
    // 601 ms: 5000 · sin(π/100) = 157 N, the first sample above 25 N.
    assert!(r.triggered);
    assert_eq!((r.onset_us, r.onset_sensor), (601_000, 2));
    // Last sample above 10 % of the peak rise (500 N): 696 ms (626 N; 697 ms: 470 N).
    assert!(r.ended);
    assert_eq!(r.end_us, 696_000);
    assert_eq!(r.duration_us, 95_000);
    let c2 = r.channels[1];
    assert_eq!(c2.sensor, 2);
    assert!(c2.peak_t_us.abs_diff(650_000) <= 1000, "{}", c2.peak_t_us);
    assert!((c2.peak - 5200.0).abs() < 2.5, "{}", c2.peak);
    assert!((c2.baseline - 200.0).abs() < 1.0, "{}", c2.baseline);
    assert!(r.channels[0].peak < 203.0);
    assert!(matches!(
        notes[0],
        Notice::Onset {
            sensor: 2,
            first: true,
            ..
        }
    ));
    assert_eq!(notes[1], Notice::Ended { end_us: 696_000 });
    assert_eq!(notes[2], Notice::StreamEnd);
    assert_eq!(m.stats().samples, 2000);
}

#[test]
fn onset_refinement_crosses_a_dip_inside_the_window() {
    // The TL06 samples of rockfall test 2 at 1810…1815 ms.
    let tl06 = [73.6, 91.6, 86.6, 28.3, 18.1, 183.9, 323.2, 383.7];
    let (m, _) = run(700, false, |id, k| {
        if id == 1 && k >= 500 {
            tl06.get((k - 500) as usize).copied().unwrap_or(400.0)
        } else {
            0.0
        }
    });
    assert_eq!(m.onset(), Some((500_000, 1)));
    let r = m.report(RxCounts::default());
    assert!(!r.ended);
    assert_eq!(r.end_us, 699_000);
    assert_eq!(r.duration_us, 199_000);
}

#[test]
fn spikes_and_drift_do_not_trigger() {
    // 100 N/s drift for 3 s on channel 1 and single 300 N spikes on channel 2.
    let (m, notes) = run(3000, true, |id, k| match id {
        1 => 0.1 * k as f32,
        _ if k % 97 == 0 => 300.0,
        _ => 0.0,
    });
    assert_eq!(notes.len(), 1, "{notes:?}");
    let r = m.report(RxCounts::default());
    assert!(!r.triggered && !r.ended);
    assert_eq!((r.onset_us, r.end_us, r.duration_us), (0, 0, 0));
    let d = r.channels[0].drift_per_s;
    assert!((d - 100.0).abs() < 10.0, "drift {d}");
    // The baseline is extrapolated to the newest sample: 300 N at 3 s.
    assert!((r.channels[0].baseline - 300.0).abs() < 5.0);
    assert!(m.channels().all(|c| c.noise_rms < 30.0));
}

#[test]
fn saturation_is_counted() {
    let mut m = Monitor::new(Config::DEFAULT);
    let _ = m.push(&info(5, SensorKind::TensionLink));
    for k in 0..10 {
        let flags = [0, sample_flags::CLIPPED, sample_flags::OVER_CAPACITY][k % 3];
        let _ = m.push(&sample(5, k as u32, 1.0, flags));
    }
    let _ = m.push(&sample(5, 11, 1.0, sample_flags::DROPOUT));
    assert_eq!(m.report(RxCounts::default()).channels[0].saturated, 6);
    assert_eq!(m.stats().dropouts, 1);
}

#[test]
fn garbage_is_ignored() {
    let mut m = Monitor::new(Config::DEFAULT);
    let _ = m.push(&sample(1, 0, 1.0, 0)); // before its Sensor frame
    let _ = m.push(&info(1, SensorKind::TensionLink));
    let _ = m.push(&info(9, SensorKind::Laser));
    let _ = m.push(&info(11, SensorKind::Camera));
    let mut bad = info(3, SensorKind::LoadCell);
    if let Frame::Sensor(i) = &mut bad {
        i.calibration.gain = f32::NAN;
    }
    let _ = m.push(&bad);
    for id in 100..120 {
        let _ = m.push(&info(id, SensorKind::TensionLink));
    }
    let _ = m.push(&sample(9, 0, 1.0, 0));
    let _ = m.push(&sample(3, 0, 1.0, 0));
    let _ = m.push(&sample(1, 5, 1.0, 0));
    let _ = m.push(&sample(1, 5, 1.0, 0)); // same time again
    let _ = m.push(&sample(1, 4, 1.0, 0)); // earlier
    let s = m.stats();
    assert_eq!(
        (s.samples, s.unknown, s.out_of_order, s.rejected_sensors),
        (1, 3, 2, 1 + 20 - (MAX_CHANNELS as u32 - 1))
    );
    let r = m.report(RxCounts::default());
    assert_eq!(r.channels.len(), MAX_CHANNELS);
    assert_eq!(r.channels[0].sensor, 1);
    // A new header forgets the channels.
    assert_eq!(m.push(&header()), Some(Notice::Stream));
    assert_eq!(m.report(RxCounts::default()).channels.len(), 0);
}
