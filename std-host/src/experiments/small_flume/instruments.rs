//! The flume's instruments (SPEC §6), emulated on the ground truth: the load cell under the
//! barrier's slide, two laser distance sensors over the flow, two side cameras at 100 fps that
//! track the flow front, and the data logger (zero balance, a trigger at F > 5 N with 0.5 s of
//! pre-trigger), recorded as one stream in the wire format (`flume.bin`, docs/wire-format.md)
//! with CSV tables of each reading beside its truth.
//!
//! Placement (SPEC leaves it open; docs/flume.md): the lasers 1.0 m and 0.5 m upstream of the
//! barrier's face on the flume's centre line, 0.25 m above the base, pointing at it; the
//! cameras 2.0 m from the acrylic side wall (y = 0), their optical axes normal to it, centred
//! 1.2 m and 0.4 m upstream of the face, image up along the base normal. A camera tracks one
//! target, the flow front where it meets that wall, 5 mm above the base.
//!
//! The logger runs on the items in the order the instruments produced them, at the end of the
//! run (the stream is the same as a live logger's): it tares the load cell on its readings of
//! the first `TARE_S` after the gate opens (the barrier's own weight, the net's sag; the flow
//! needs about a second to reach the barrier, and the experiment checks that it did not reach
//! it in that time), then passes everything through the trigger on the tared load cell, which
//! keeps the last 0.5 s before it fires and records to the end of the run.

use crate::experiments::core_err;
use crate::record::{Recording, Table};
use crate::streams::StreamBytes;
use anyhow::{bail, Result};
use ringnet_core::sensors::{
    AnalogConfig, AnalogSensor, Camera, CameraConfig, Laser, LaserConfig, Stamped, Trigger,
    TriggerConfig,
};
use ringnet_core::wire::{self, target_flags, Calibration, CameraFrame, Frame, TriggerEvent};
use ringnet_core::Vec3;
use serde_json::{json, Map};
use std::collections::BTreeMap;

/// Name of the stream file.
pub const STREAM_FILE: &str = "flume.bin";
/// Laser beams, distance upstream of the barrier face, m.
pub const LASER_UPSTREAM_M: [f64; 2] = [1.0, 0.5];
/// Laser mounting height above the base, m.
pub const LASER_MOUNT_M: f64 = 0.25;
/// Camera centres, distance upstream of the barrier face, m.
pub const CAMERA_UPSTREAM_M: [f64; 2] = [1.2, 0.4];
/// Camera distance from the acrylic side wall, m.
pub const CAMERA_DISTANCE_M: f64 = 2.0;
/// Height of the tracked front point above the base, m.
pub const FRONT_POINT_HEIGHT_M: f64 = 0.005;
/// Zero-balance window after the gate opens, s.
pub const TARE_S: f64 = 0.2;
/// Trigger threshold on the load cell, N.
pub const TRIGGER_N: f64 = 5.0;
/// Pre-trigger time, s.
pub const PRE_TRIGGER_S: f64 = 0.5;

const LOAD_CELL_ID: u16 = 1;
const LASER_IDS: [u16; 2] = [2, 3];
const CAMERA_IDS: [u16; 2] = [4, 5];

/// One item an instrument produced, with the truth at its instant.
#[derive(Clone, Debug)]
enum Item {
    /// A load-cell or laser sample; `truth`: force (N) or flow depth (m) at the instant.
    Sample { s: wire::Sample, truth: f64 },
    /// A camera frame; `truth`: the front's x at the frame's mid-exposure, m.
    Camera { f: CameraFrame, truth: f64 },
    /// The trigger fired.
    Trigger(TriggerEvent),
}

impl Default for Item {
    fn default() -> Self {
        Item::Sample {
            s: wire::Sample::default(),
            truth: 0.0,
        }
    }
}

impl Stamped for Item {
    fn timestamp_us(&self) -> u64 {
        match self {
            Item::Sample { s, .. } => s.t_us,
            Item::Camera { f, .. } => f.t_us,
            Item::Trigger(e) => e.t_us,
        }
    }
}

/// The instruments of one run.
pub struct FlumeInstruments {
    load_cell: AnalogSensor,
    lasers: Vec<(Laser, LaserConfig)>,
    cams: Vec<(Camera, CameraConfig)>,
    items: Vec<Item>,
    seed: u64,
    /// (time, true value) of the previous update of each scalar channel: load cell, lasers.
    prev: [(f64, f64); 3],
    /// (time, front x) of the previous camera update.
    prev_front: Option<(f64, f64)>,
    barrier_x: f64,
}

/// What the logger recorded, and what the experimenter gets from it.
pub struct Logged {
    /// The stream.
    pub recording: Recording,
    /// Each reading beside its truth: `load_cell`, `lasers`, `front_tracking`.
    pub tables: Vec<Table>,
    /// The front position tracked by the cameras alone: (time, x), s and m.
    pub front_track: Vec<(f64, f64)>,
    /// Each laser's measured flow depth: (time, depth), s and m (dropouts left out).
    pub depths: [Vec<(f64, f64)>; 2],
    /// The trigger instant, s, if it fired.
    pub trigger_s: Option<f64>,
}

impl FlumeInstruments {
    /// The instruments against a barrier whose face is at `barrier_x` on a flume of `width`.
    pub fn new(barrier_x: f64, width: f64, seed: u64) -> Result<Self> {
        let load_cell = AnalogSensor::new(LOAD_CELL_ID, AnalogConfig::load_cell_1250n(), seed)
            .map_err(core_err)?;
        let mut lasers = Vec::new();
        for (k, up) in LASER_UPSTREAM_M.iter().enumerate() {
            let cfg = LaserConfig::over_flume(
                Vec3::new(barrier_x - up, 0.5 * width, 0.0),
                Vec3::Z,
                LASER_MOUNT_M,
            );
            lasers.push((Laser::new(LASER_IDS[k], cfg, seed).map_err(core_err)?, cfg));
        }
        let mut cams = Vec::new();
        for (k, up) in CAMERA_UPSTREAM_M.iter().enumerate() {
            let target = Vec3::new(barrier_x - up, 0.0, 0.05);
            let cfg = CameraConfig {
                fps: 100,
                exposure_s: 1e-3,
                ..CameraConfig::looking_at(target - Vec3::Y * CAMERA_DISTANCE_M, target, Vec3::Z)
            };
            cams.push((
                Camera::new(CAMERA_IDS[k], cfg, seed).map_err(core_err)?,
                cfg,
            ));
        }
        Ok(FlumeInstruments {
            load_cell,
            lasers,
            cams,
            items: Vec::new(),
            seed,
            prev: [(0.0, 0.0); 3],
            prev_front: None,
            barrier_x,
        })
    }

    /// The laser beams' (x, y) on the base.
    pub fn laser_points(&self) -> [(f64, f64); 2] {
        let p = |k: usize| {
            let b = self.lasers[k].1.base_point;
            (b.x, b.y)
        };
        [p(0), p(1)]
    }

    /// Feeds the load cell (true force on the barrier along the flume, N) and the lasers
    /// (true surface heights under their beams, m) at solver time `t`.
    pub fn step(&mut self, t: f64, force_n: f64, heights: [f64; 2]) -> Result<()> {
        let items = &mut self.items;
        let (tp, fp) = self.prev[0];
        let lerp = |a: f64, b: f64, ts: f64| {
            if t > tp {
                a + (b - a) * (ts - tp) / (t - tp)
            } else {
                b
            }
        };
        self.load_cell
            .update(t, force_n, |s| {
                let truth = lerp(fp, force_n, s.t_us as f64 / 1e6);
                items.push(Item::Sample { s, truth });
            })
            .map_err(core_err)?;
        self.prev[0] = (t, force_n);
        for (k, (laser, _)) in self.lasers.iter_mut().enumerate() {
            let (tp, hp) = self.prev[1 + k];
            let h = heights[k];
            laser
                .update(t, h, |s| {
                    let ts = s.t_us as f64 / 1e6;
                    let truth = if t > tp {
                        hp + (h - hp) * (ts - tp) / (t - tp)
                    } else {
                        h
                    };
                    items.push(Item::Sample { s, truth });
                })
                .map_err(core_err)?;
            self.prev[1 + k] = (t, h);
        }
        Ok(())
    }

    /// Feeds the cameras the true front position `front_x` at solver time `t` (every
    /// millisecond or so: the cameras interpolate between updates).
    pub fn step_cameras(&mut self, t: f64, front_x: f64) -> Result<()> {
        let (tp, xp) = self.prev_front.unwrap_or((t, front_x));
        let target = Vec3::new(front_x, 0.0, FRONT_POINT_HEIGHT_M);
        for (cam, cfg) in &mut self.cams {
            let exposure = cfg.exposure_s;
            let items = &mut self.items;
            cam.update(t, &[target], &[], |f| {
                let mid = f.t_us as f64 / 1e6 + 0.5 * exposure;
                let truth = if t > tp {
                    xp + (front_x - xp) * (mid - tp) / (t - tp)
                } else {
                    front_x
                };
                items.push(Item::Camera { f, truth });
            })
            .map_err(core_err)?;
        }
        self.prev_front = Some((t, front_x));
        Ok(())
    }

    /// Runs the logger over everything produced (module doc) and builds the recording.
    pub fn finish(self, scenario_digest: u64, state_digest: u64) -> Result<Logged> {
        let (tared, zero_n) = self.zero_balance()?;
        let mut infos = vec![{
            let mut i = self.load_cell.info("LOADCELL");
            i.calibration = tared;
            i
        }];
        for (k, (laser, _)) in self.lasers.iter().enumerate() {
            infos.push(laser.info(["LASER_1", "LASER_2"][k]));
        }
        for (k, (cam, _)) in self.cams.iter().enumerate() {
            infos.push(cam.info(["CAM_1", "CAM_2"][k]));
        }
        let laser_cals = [infos[1].calibration, infos[2].calibration];
        let cam_cfgs = [self.cams[0].1, self.cams[1].1];
        let recorded = triggered(self.items, tared)?;
        let trigger_s = recorded.iter().find_map(|it| match it {
            Item::Trigger(e) => Some(e.t_us as f64 / 1e6),
            _ => None,
        });
        // The stream: header, sensors, the recorded items with the logger's own counters, end.
        let mut stream = StreamBytes::open(scenario_digest, self.seed, &infos)?;
        let mut counts: BTreeMap<u16, u32> = infos.iter().map(|i| (i.id, 0)).collect();
        let mut sheets = Sheets::default();
        for mut it in recorded {
            match &mut it {
                Item::Sample { s, truth } => {
                    let c = counts.entry(s.sensor).or_default();
                    s.counter = *c;
                    *c += 1;
                    sheets.sample(s, *truth, tared, laser_cals);
                    stream.put(&Frame::Sample(*s))?;
                }
                Item::Camera { f, truth } => {
                    let c = counts.entry(f.camera).or_default();
                    f.counter = *c;
                    *c += 1;
                    sheets.camera(f, *truth, &cam_cfgs);
                    stream.put(&Frame::Camera(f.clone()))?;
                }
                Item::Trigger(e) => stream.put(&Frame::Trigger(*e))?,
            }
        }
        let bytes = stream.close(&counts, state_digest)?;
        let mut summary = Map::new();
        summary.insert("trigger_s".into(), json!(trigger_s));
        summary.insert("load_cell_zero_n".into(), json!(zero_n));
        summary.insert("barrier_face_x_m".into(), json!(self.barrier_x));
        Ok(sheets.into_logged(
            Recording {
                streams: vec![(STREAM_FILE.to_string(), bytes)],
                tables: Vec::new(),
                summary,
            },
            trigger_s,
        ))
    }

    /// The load cell's zero balance: its mean reading over the first `TARE_S`, N, and the
    /// calibration that takes it out.
    fn zero_balance(&self) -> Result<(Calibration, f64)> {
        let nominal = self.load_cell.config().calibration();
        let tare_us = (TARE_S * 1e6) as u64;
        let (mut sum, mut n) = (0.0, 0u64);
        for it in &self.items {
            if let Item::Sample { s, .. } = it {
                if s.sensor == LOAD_CELL_ID && s.t_us < tare_us {
                    sum += nominal.gain as f64 * s.raw as f64 + nominal.offset as f64;
                    n += 1;
                }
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

/// The items the trigger passes (on the tared load cell above `TRIGGER_N`, keeping
/// `PRE_TRIGGER_S` before it fires, to the end of the run), with the trigger's own event.
fn triggered(items: Vec<Item>, tared: Calibration) -> Result<Vec<Item>> {
    let mut cfg = TriggerConfig::above(LOAD_CELL_ID, tared, TRIGGER_N);
    cfg.pre_us = (PRE_TRIGGER_S * 1e6) as u64;
    cfg.post_us = u64::MAX / 2;
    let mut trigger = Trigger::new(cfg, vec![Item::default(); 1 << 14]).map_err(core_err)?;
    let mut recorded: Vec<Item> = Vec::new();
    for it in items {
        let level = match &it {
            Item::Sample { s, .. } => cfg.sample_level(s),
            _ => None,
        };
        if let Some(ev) = trigger.push(it, level, |x| recorded.push(x)) {
            recorded.push(Item::Trigger(ev));
        }
    }
    Ok(recorded)
}

/// The readings beside their truth, gathered from the recorded items. Both lasers sample at
/// the same instants and both cameras expose at the same instants: one row per instant, NaN
/// for a dropout or a front out of frame.
#[derive(Default)]
struct Sheets {
    /// The load cell: (time, measured, true), s and N.
    load: Vec<[f64; 3]>,
    /// Per sample instant (µs): laser 1 measured, true; laser 2 measured, true; m.
    lasers: BTreeMap<u64, [f64; 4]>,
    /// Per mid-exposure instant (µs): camera 1's front, camera 2's, the true front; m.
    cams: BTreeMap<u64, [f64; 3]>,
    /// Each laser's measured flow depth: (time, depth), dropouts left out.
    depths: [Vec<(f64, f64)>; 2],
}

impl Sheets {
    /// A load-cell or laser sample.
    fn sample(
        &mut self,
        s: &wire::Sample,
        truth: f64,
        tared: Calibration,
        lasers: [Calibration; 2],
    ) {
        let t = s.t_us as f64 / 1e6;
        if s.sensor == LOAD_CELL_ID {
            let v = tared.gain as f64 * s.raw as f64 + tared.offset as f64;
            self.load.push([t, v, truth]);
            return;
        }
        let k = LASER_IDS.iter().position(|&id| id == s.sensor).unwrap_or(0);
        let cal = lasers[k];
        let measured = if s.flags & wire::sample_flags::DROPOUT != 0 {
            f64::NAN
        } else {
            LASER_MOUNT_M - (cal.gain as f64 * s.raw as f64 + cal.offset as f64)
        };
        let row = self.lasers.entry(s.t_us).or_insert([f64::NAN; 4]);
        row[2 * k] = measured;
        row[2 * k + 1] = truth;
        if measured.is_finite() {
            self.depths[k].push((t, measured));
        }
    }

    /// A camera frame: the front it shows, back-projected onto the acrylic wall.
    fn camera(&mut self, f: &CameraFrame, truth: f64, cfgs: &[CameraConfig; 2]) {
        let k = CAMERA_IDS
            .iter()
            .position(|&id| id == f.camera)
            .unwrap_or(0);
        let cfg = &cfgs[k];
        let seen = target_flags::OUT_OF_FRAME | target_flags::BEHIND;
        let measured = f
            .targets
            .first()
            .filter(|o| o.flags & seen == 0)
            .map(|o| back_project(cfg, o.u, o.v))
            .unwrap_or(f64::NAN);
        let t_mid_us = f.t_us + (0.5e6 * cfg.exposure_s) as u64;
        let row = self.cams.entry(t_mid_us).or_insert([f64::NAN; 3]);
        row[k] = measured;
        row[2] = truth;
    }

    /// The tables and tracks, with the recording they came from.
    fn into_logged(self, recording: Recording, trigger_s: Option<f64>) -> Logged {
        let mut load = Table::new("load_cell", &["time_s", "measured_n", "true_n"]);
        for r in &self.load {
            load.push(r.to_vec());
        }
        let mut laser_table = Table::new(
            "lasers",
            &[
                "time_s",
                "laser_1_measured_m",
                "laser_1_true_m",
                "laser_2_measured_m",
                "laser_2_true_m",
            ],
        );
        for (t_us, r) in &self.lasers {
            laser_table.push(vec![*t_us as f64 / 1e6, r[0], r[1], r[2], r[3]]);
        }
        let mut front = Table::new(
            "front_tracking",
            &[
                "time_s",
                "cam_1_front_m",
                "cam_2_front_m",
                "measured_front_m",
                "true_front_m",
            ],
        );
        let mut front_track = Vec::new();
        for (t_us, r) in &self.cams {
            // Where both cameras see the front, the mean of the two.
            let seen: Vec<f64> = r[..2].iter().copied().filter(|v| v.is_finite()).collect();
            let measured = if seen.is_empty() {
                f64::NAN
            } else {
                seen.iter().sum::<f64>() / seen.len() as f64
            };
            let t = *t_us as f64 / 1e6;
            if measured.is_finite() {
                front_track.push((t, measured));
            }
            front.push(vec![t, r[0], r[1], measured, r[2]]);
        }
        Logged {
            recording,
            tables: vec![load, laser_table, front],
            front_track,
            depths: self.depths,
            trigger_s,
        }
    }
}

/// The front's x from a camera observation: the pixel's ray (in `1/subpixel` px) meets the
/// acrylic wall's plane y = 0 (the tracking an experimenter does with the camera's calibration).
fn back_project(cfg: &CameraConfig, u: i32, v: i32) -> f64 {
    let s = cfg.subpixel.max(1) as f64;
    let (pu, pv) = (u as f64 / s, v as f64 / s);
    let dir_cam = Vec3::new((pu - cfg.cx) / cfg.fx, (pv - cfg.cy) / cfg.fy, 1.0);
    let dir = cfg.orientation * dir_cam;
    if dir.y.abs() < 1e-12 {
        return f64::NAN;
    }
    let s = -cfg.position.y / dir.y;
    (cfg.position + dir * s).x
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The logger on synthetic truth (no simulation): 1.5 s at 10 µs steps, the barrier
    /// unloaded until 1.0 s, then a force ramp of 100 N/s; a flow 12 mm deep under both lasers;
    /// a front running at 2 m/s from x = 1.0 m.
    #[test]
    fn logger_tares_triggers_and_recovers_the_truth() {
        let (face, width) = (3.2, 0.325);
        let mut inst = FlumeInstruments::new(face, width, 7).unwrap();
        let dt = 1e-5;
        for k in 1..=150_000u32 {
            let t = k as f64 * dt;
            let force = if t > 1.0 { 100.0 * (t - 1.0) } else { 0.0 };
            inst.step(t, force, [0.012, 0.012]).unwrap();
            if k % 100 == 0 {
                inst.step_cameras(t, 1.0 + 2.0 * t).unwrap();
            }
        }
        let logged = inst.finish(1, 2).unwrap();
        // 5 N is reached at 1.05 s; the load cell's 500 Hz filter delays it by ~0.5 ms.
        let trig = logged.trigger_s.expect("fired");
        assert!((trig - 1.05).abs() < 2e-3, "trigger at {trig} s");
        // The recording starts 0.5 s before the trigger.
        let load = &logged.tables[0];
        let first = load.rows[0][0];
        assert!(
            (first - (trig - PRE_TRIGGER_S)).abs() < 1e-3,
            "first sample at {first} s"
        );
        // Tared load cell against the truth: within 0.5 N (noise 0.125 N rms, filter lag).
        let worst = load
            .rows
            .iter()
            .filter(|r| r[0] > 1.1)
            .map(|r| (r[1] - r[2]).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.5, "load cell off by {worst} N");
        // Lasers: depth 12 mm to within 0.3 mm (0.05 mm rms noise).
        for d in &logged.depths {
            assert!(!d.is_empty());
            let off = d.iter().map(|(_, v)| (v - 0.012).abs()).fold(0.0, f64::max);
            assert!(off < 3e-4, "laser depth off by {off} m");
        }
        // Cameras: the front back-projected to within 2 mm (0.1 px noise at ~750 px/m).
        let mut seen = 0;
        for (t, x) in &logged.front_track {
            let truth = 1.0 + 2.0 * t;
            assert!(
                (x - truth).abs() < 2e-3,
                "front {x} m at {t} s, truth {truth} m"
            );
            seen += 1;
        }
        assert!(seen > 10, "the cameras saw the front in {seen} frames");
        // The stream decodes, with the trigger event in it.
        let bytes = &logged.recording.streams[0].1;
        let mut dec = ringnet_core::wire::FrameDecoder::new();
        let frames: Vec<Frame> = dec.feed(bytes).map(|f| f.unwrap()).collect();
        assert!(dec.finish().is_none());
        assert!(frames.iter().any(|f| matches!(f, Frame::Trigger(_))));
        assert!(matches!(frames.last(), Some(Frame::End(_))));
    }

    /// A constant preload (a net's own weight) is tared out: the tared reading is the load
    /// added after the zero balance.
    #[test]
    fn the_zero_balance_takes_out_a_preload() {
        let mut inst = FlumeInstruments::new(3.2, 0.325, 7).unwrap();
        for k in 1..=50_000u32 {
            let t = k as f64 * 1e-5;
            let force = if t > 0.3 { 40.0 } else { 10.0 };
            inst.step(t, force, [0.0, 0.0]).unwrap();
        }
        let logged = inst.finish(0, 0).unwrap();
        let load = &logged.tables[0];
        let last = load.rows.last().unwrap();
        assert!((last[1] - 30.0).abs() < 0.5, "tared reading {} N", last[1]);
        assert!(logged.trigger_s.is_some());
    }
}
