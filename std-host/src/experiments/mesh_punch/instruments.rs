//! The punch test's instruments (issue 20, item 8), emulated on the ground truth from the
//! existing sensor models: a load cell on the platter's rod (the analogue strain-gauge chain
//! of [`AnalogSensor`]) and a laser distance sensor on each post head ([`Laser`]), recorded as
//! one stream in the wire format (`punch.bin`, docs/wire-format.md) with CSV tables of each
//! reading beside its truth, as the flume's (`small_flume::instruments`).
//!
//! * **Load cell**: 100 kN (the fixed-edge panels reach tens of kN), 2 mV/V at 10 V, gain 250
//!   (5 V at capacity, 50 µV/N), 24-bit ±10 V ADC (clips at 200 kN, 1 LSB = 24 mN), 500 Hz
//!   behind a 2nd-order 100 Hz Butterworth (a quasi-static push), 0.5 mV rms noise (10 N),
//!   5 mV zero offset (100 N), 25 µV/s drift (0.5 N/s). It reads the platter's reaction along
//!   the push. The logger tares it on its readings of the first `TARE_S` (the platter starts
//!   touching the slack panel: the force is nil then).
//! * **Lasers**: one on a stand 0.25 m in front of each post head (+x, the push's direction),
//!   pointing back at the head's starting position: the distance it reads is 0.25 m less the
//!   head's deflection along the push; triangulation defaults (30–330 mm, 0.05 mm rms,
//!   10 µm), at the load cell's 500 Hz. None for case F (no posts).

use crate::experiments::core_err;
use crate::record::{Recording, Table};
use crate::streams::StreamBytes;
use anyhow::{bail, Result};
use ringnet_core::sensors::{AnalogConfig, AnalogSensor, Laser, LaserConfig};
use ringnet_core::wire::{self, Calibration, Frame, SensorKind};
use ringnet_core::Vec3;
use serde_json::{json, Map};
use std::collections::BTreeMap;

/// Name of the stream file.
pub const STREAM_FILE: &str = "punch.bin";
/// Sample rate of every instrument, Hz.
pub const RATE_HZ: u32 = 500;
/// The laser's stand: its distance in front of the post head's starting position, m.
pub const LASER_STAND_M: f64 = 0.25;
/// Zero-balance window at the start, s.
pub const TARE_S: f64 = 0.05;

const LOAD_CELL_ID: u16 = 1;
const LASER_IDS: [u16; 2] = [2, 3];

/// The platter rod's load cell: the chain of the module doc.
pub fn load_cell_100kn() -> AnalogConfig {
    AnalogConfig {
        rate_hz: RATE_HZ,
        cutoff_hz: 100.0,
        offset_v: 5e-3,
        drift_v_per_s: 25e-6,
        noise_v_rms: 0.5e-3,
        ..AnalogConfig::strain_gauge(SensorKind::LoadCell, 100_000.0, 2.0, 10.0, 250.0)
    }
}

/// One sample with the truth at its instant (force, N, or head deflection along x, m).
#[derive(Clone, Copy, Debug)]
struct Item {
    s: wire::Sample,
    truth: f64,
}

/// The instruments of one punch run.
pub struct PunchInstruments {
    load_cell: AnalogSensor,
    lasers: Vec<Laser>,
    items: Vec<Item>,
    seed: u64,
    /// (time, true value) of the previous update: the load cell, then each laser.
    prev: Vec<(f64, f64)>,
}

impl PunchInstruments {
    /// The instruments of a punch with posts whose heads start at `heads` (none: case F).
    pub fn new(heads: &[Vec3], seed: u64) -> Result<Self> {
        if heads.len() > LASER_IDS.len() {
            bail!(
                "the punch has {} post heads, its instruments two",
                heads.len()
            );
        }
        let load_cell =
            AnalogSensor::new(LOAD_CELL_ID, load_cell_100kn(), seed).map_err(core_err)?;
        let mut lasers = Vec::new();
        for (k, head) in heads.iter().enumerate() {
            let cfg = LaserConfig {
                rate_hz: RATE_HZ,
                ..LaserConfig::over_flume(*head, Vec3::X, LASER_STAND_M)
            };
            lasers.push(Laser::new(LASER_IDS[k], cfg, seed).map_err(core_err)?);
        }
        Ok(PunchInstruments {
            load_cell,
            prev: vec![(0.0, 0.0); 1 + lasers.len()],
            lasers,
            items: Vec::new(),
            seed,
        })
    }

    /// Feeds the load cell the platter's reaction `force_n` and the lasers each post head's
    /// deflection along the push `heads_m` at solver time `t`.
    pub fn step(&mut self, t: f64, force_n: f64, heads_m: &[f64]) -> Result<()> {
        let items = &mut self.items;
        let lerp = |prev: (f64, f64), now: f64, ts: f64| {
            if t > prev.0 {
                prev.1 + (now - prev.1) * (ts - prev.0) / (t - prev.0)
            } else {
                now
            }
        };
        let p = self.prev[0];
        self.load_cell
            .update(t, force_n, |s| {
                let truth = lerp(p, force_n, s.t_us as f64 * 1e-6);
                items.push(Item { s, truth });
            })
            .map_err(core_err)?;
        self.prev[0] = (t, force_n);
        for (k, laser) in self.lasers.iter_mut().enumerate() {
            let (p, h) = (self.prev[1 + k], heads_m[k]);
            laser
                .update(t, h, |s| {
                    let truth = lerp(p, h, s.t_us as f64 * 1e-6);
                    items.push(Item { s, truth });
                })
                .map_err(core_err)?;
            self.prev[1 + k] = (t, h);
        }
        Ok(())
    }

    /// Tares the load cell and makes the recording: the stream (header, sensors, every
    /// sample, end), the tables of each reading beside its truth (`load_cell`,
    /// `post_head_lasers`) and the readings' largest errors against the truth.
    pub fn finish(self, scenario_digest: u64, state_digest: u64) -> Result<Recording> {
        let (tared, zero_n) = self.zero_balance()?;
        let mut infos = vec![{
            let mut i = self.load_cell.info("PLATTER_LC");
            i.calibration = tared;
            i
        }];
        for (k, laser) in self.lasers.iter().enumerate() {
            infos.push(laser.info(["HEAD_1", "HEAD_2"][k]));
        }
        let mut stream = StreamBytes::open(scenario_digest, self.seed, &infos)?;
        let mut load = Table::new("load_cell", &["time_s", "measured_n", "true_n"]);
        let mut heads: BTreeMap<u64, [f64; 4]> = BTreeMap::new();
        let mut counts: BTreeMap<u16, u32> = infos.iter().map(|i| (i.id, 0)).collect();
        for it in &self.items {
            *counts.entry(it.s.sensor).or_default() += 1;
            stream.put(&Frame::Sample(it.s))?;
            let t = it.s.t_us as f64 * 1e-6;
            if it.s.sensor == LOAD_CELL_ID {
                let v = tared.gain as f64 * it.s.raw as f64 + tared.offset as f64;
                load.push(vec![t, v, it.truth]);
                continue;
            }
            let k = LASER_IDS
                .iter()
                .position(|&id| id == it.s.sensor)
                .unwrap_or(0);
            let measured = if it.s.flags & wire::sample_flags::DROPOUT != 0 {
                f64::NAN
            } else {
                LASER_STAND_M - infos[1 + k].calibration.gain as f64 * it.s.raw as f64
            };
            let row = heads.entry(it.s.t_us).or_insert([f64::NAN; 4]);
            row[2 * k] = measured;
            row[2 * k + 1] = it.truth;
        }
        let bytes = stream.close(&counts, state_digest)?;
        let mut lasers = Table::new(
            "post_head_lasers",
            &[
                "time_s",
                "head_1_measured_m",
                "head_1_true_m",
                "head_2_measured_m",
                "head_2_true_m",
            ],
        );
        for (t_us, r) in &heads {
            lasers.push(vec![*t_us as f64 * 1e-6, r[0], r[1], r[2], r[3]]);
        }
        let worst = |t: &Table, pairs: &[(usize, usize)]| {
            let mut w: f64 = 0.0;
            for r in &t.rows {
                for &(m, e) in pairs {
                    if r[m].is_finite() && r[e].is_finite() {
                        w = w.max((r[m] - r[e]).abs());
                    }
                }
            }
            w
        };
        let mut summary = Map::new();
        summary.insert("load_cell_zero_n".into(), json!(zero_n));
        summary.insert("samples".into(), json!(self.items.len()));
        summary.insert(
            "load_cell_max_error_n".into(),
            json!(worst(&load, &[(1, 2)])),
        );
        summary.insert(
            "laser_max_error_m".into(),
            json!(worst(&lasers, &[(1, 2), (3, 4)])),
        );
        Ok(Recording {
            streams: vec![(STREAM_FILE.to_string(), bytes)],
            tables: vec![load, lasers],
            summary,
        })
    }

    /// The load cell's zero balance: its mean reading over the first `TARE_S`, N, and the
    /// calibration that takes it out.
    fn zero_balance(&self) -> Result<(Calibration, f64)> {
        let nominal = self.load_cell.config().calibration();
        let tare_us = (TARE_S * 1e6) as u64;
        let (mut sum, mut n) = (0.0, 0u64);
        for it in &self.items {
            if it.s.sensor == LOAD_CELL_ID && it.s.t_us < tare_us {
                sum += nominal.gain as f64 * it.s.raw as f64 + nominal.offset as f64;
                n += 1;
            }
        }
        if n == 0 {
            bail!("the run is shorter than the load cell's zero balance ({TARE_S} s)");
        }
        let zero = sum / n as f64;
        let mut tared = nominal;
        tared.offset = (nominal.offset as f64 - zero) as f32;
        Ok((tared, zero))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Synthetic truth: nothing for 0.1 s, then a force ramp of 2 kN/s and the heads moving
    /// at 10 mm/s. The tared load cell reads the force within its noise (10 N rms: 50 N is
    /// five of it) and the lasers the heads within 0.3 mm; the stream decodes to the end.
    #[test]
    fn the_logger_tares_and_reads_the_truth() {
        let heads = [Vec3::new(0.0, -1.5, 1.5), Vec3::new(0.0, 1.5, 1.5)];
        let mut inst = PunchInstruments::new(&heads, 3).unwrap();
        let ramp = |t: f64| (t - 0.1).max(0.0);
        for k in 1..=20_000u32 {
            let t = k as f64 * 1e-4;
            let d = 0.01 * ramp(t);
            inst.step(t, 2000.0 * ramp(t), &[d, 0.5 * d]).unwrap();
        }
        let rec = inst.finish(1, 2).unwrap();
        let load = &rec.tables[0];
        let worst = load
            .rows
            .iter()
            .map(|r| (r[1] - r[2]).abs())
            .fold(0.0, f64::max);
        assert!(worst < 50.0, "load cell off by {worst} N");
        let lasers = &rec.tables[1];
        for r in &lasers.rows {
            assert!(
                (r[1] - r[2]).abs() < 3e-4 && (r[3] - r[4]).abs() < 3e-4,
                "{r:?}"
            );
        }
        let bytes = &rec.streams[0].1;
        let mut dec = wire::FrameDecoder::new();
        let frames: Vec<Frame> = dec.feed(bytes).map(|f| f.unwrap()).collect();
        assert!(dec.finish().is_none());
        let samples = frames
            .iter()
            .filter(|f| matches!(f, Frame::Sample(_)))
            .count();
        assert_eq!(samples, 3 * 1000, "three sensors at 500 Hz for 2 s");
        assert!(matches!(frames.last(), Some(Frame::End(_))));
    }
}
