//! The instruments of the rockfall barrier test (SPEC §4–§5), emulated on the solver's ground
//! truth: tension-link transducers, a front and a side high-speed camera, and the data
//! logger's trigger with its pre-trigger buffer; then the post-processing an experimenter does
//! with the camera tracks alone (boulder speed, net elongation), compared with the truth.
//!
//! ```ignore
//! let settings = InstrumentSettings::from_toml(scenario.instruments.as_ref())?;
//! let mut rec = Recorder::new(&settings, &rig, &transducer_ids)?;
//! for each solver step { rec.step(&truth)?; }
//! out.recording = Some(rec.finish()?);
//! ```
//!
//! [`Recorder::step`] feeds every instrument the true values of one solver step (the core
//! models in `ringnet_core::sensors` sample at their own instants `k / rate`) and keeps what
//! they emit, with the ground truth at the same instants, in memory. [`Recorder::finish`]
//! plays that sequence through the logger: zeroing (tare) of the transducers, the trigger
//! with its pre-trigger ring buffer, and writes the recorded window as one stream in the wire
//! format (`instruments.bin`: header, sensor descriptions, samples, camera frames, the trigger
//! event, end of stream) plus CSV tables of measured values beside the truth and the tracking
//! results. The trigger sees the items in the order they were produced, so replaying them at
//! the end records exactly what a live logger would have recorded. `docs/instruments.md`
//! documents the models, their defaults and the errors measured.

use crate::record::{GroundTruth, Recording, RigGeometry, Table};
use anyhow::{bail, Context, Result};
use ringnet_core::sensors::{
    AnalogConfig, AnalogSensor, Camera, CameraConfig, Edge, Sphere, Stamped, Trigger, TriggerConfig,
};
use ringnet_core::wire::{
    self, target_flags, Calibration, CameraFrame, CameraInfo, Counts, EndOfStream, Frame,
    SensorCount, SensorInfo, StreamHeader, TriggerEvent, FORMAT_VERSION, MAX_FRAME, MAX_SENSORS,
    MAX_TARGETS,
};
use ringnet_core::{Quat, Vec3};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::collections::BTreeMap;

/// Name of the stream file in [`Recording::streams`] (written as `<out>/streams/instruments.bin`).
pub const STREAM_FILE: &str = "instruments.bin";

// ---------------------------------------------------------------------------------------------
// Settings
// ---------------------------------------------------------------------------------------------

/// `[instruments]` of a scenario. Every key is optional; the defaults are the instruments of
/// the barrier test (SPEC §4–§5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InstrumentSettings {
    /// Emulate the instruments at all.
    pub enabled: bool,
    /// Seed of every instrument's noise (each sensor draws its own stream of it).
    pub seed: u64,
    /// `[instruments.transducers]`: the analogue chain shared by every tension link.
    pub transducers: TransducerSettings,
    /// `[instruments.cameras.front]`, `[instruments.cameras.side]`.
    pub cameras: CameraSet,
    /// `[instruments.trigger]`: the data logger's trigger.
    pub trigger: TriggerSettings,
    /// `[instruments.tracking]`: the post-processing of the camera tracks.
    pub tracking: TrackingSettings,
}

impl Default for InstrumentSettings {
    fn default() -> Self {
        InstrumentSettings {
            enabled: true,
            seed: 1,
            transducers: TransducerSettings::default(),
            cameras: CameraSet::default(),
            trigger: TriggerSettings::default(),
            tracking: TrackingSettings::default(),
        }
    }
}

/// The tension-link chain (the fields of `AnalogConfig`, in engineering units where it has
/// them). Defaults: `AnalogConfig::tension_link_20kn()`, plus a zero balance over the first
/// 50 ms.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TransducerSettings {
    /// Sample rate, Hz (the cameras' frame rate: one sync clock).
    pub rate_hz: u32,
    /// Butterworth anti-aliasing order, 0 (none) to 4.
    pub filter_order: u8,
    /// Its −3 dB frequency, Hz.
    pub cutoff_hz: f64,
    /// Rated capacity, N (`OVER_CAPACITY` beyond it).
    pub capacity_n: f64,
    /// Sensitivity of the chain: volts at the ADC per newton (the ADC clips at
    /// `adc_range_v / volts_per_n`).
    pub volts_per_n: f64,
    /// Zero offset at the ADC input, V (tared by the nominal calibration).
    pub offset_v: f64,
    /// Linear zero drift, V/s.
    pub drift_v_per_s: f64,
    /// Random-walk zero drift, V/√s.
    pub random_walk_v_per_sqrt_s: f64,
    /// White noise at the ADC input, V rms.
    pub noise_v_rms: f64,
    /// ADC resolution, bits.
    pub adc_bits: u8,
    /// ADC input range ±`adc_range_v`, V.
    pub adc_range_v: f64,
    /// Zero balance: each channel's calibration offset subtracts the mean of its first
    /// `tare_s` of readings (the net hanging at rest, as the logger is zeroed before a test);
    /// 0 keeps the nominal calibration (the static hanging load is then in the readings).
    pub tare_s: f64,
}

impl Default for TransducerSettings {
    fn default() -> Self {
        let c = AnalogConfig::tension_link_20kn();
        TransducerSettings {
            rate_hz: c.rate_hz,
            filter_order: c.filter_order,
            cutoff_hz: c.cutoff_hz,
            capacity_n: c.capacity,
            volts_per_n: c.volts_per_unit,
            offset_v: c.offset_v,
            drift_v_per_s: c.drift_v_per_s,
            random_walk_v_per_sqrt_s: c.random_walk_v_per_sqrt_s,
            noise_v_rms: c.noise_v_rms,
            adc_bits: c.adc_bits,
            adc_range_v: c.adc_range_v,
            tare_s: 0.05,
        }
    }
}

impl TransducerSettings {
    /// The core sensor configuration.
    pub fn analog_config(&self) -> AnalogConfig {
        AnalogConfig {
            rate_hz: self.rate_hz,
            filter_order: self.filter_order,
            cutoff_hz: self.cutoff_hz,
            capacity: self.capacity_n,
            volts_per_unit: self.volts_per_n,
            offset_v: self.offset_v,
            drift_v_per_s: self.drift_v_per_s,
            random_walk_v_per_sqrt_s: self.random_walk_v_per_sqrt_s,
            noise_v_rms: self.noise_v_rms,
            adc_bits: self.adc_bits,
            adc_range_v: self.adc_range_v,
            ..AnalogConfig::tension_link_20kn()
        }
    }
}

/// The two cameras.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSet {
    /// Downstream of the barrier, looking up the flume at the net (`CAM_FRONT`).
    pub front: CameraSettings,
    /// Beside the flume, looking across it at the barrier centre (`CAM_SIDE`); its tracks give
    /// the boulder speed and the net elongation.
    pub side: CameraSettings,
}

/// One high-speed camera. Defaults: those of `CameraConfig::looking_at` (1024 × 768 px,
/// 1000 fps, 1500 px focal length, 0.5 ms exposure, 0.1 px centroid noise, 1/16 px output),
/// 6 m from the barrier centre.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSettings {
    /// Record this camera.
    pub enabled: bool,
    /// Stream id; absent: after the largest transducer id (front +1, side +2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub id: Option<u16>,
    /// Frame rate, frames/s.
    pub fps: u32,
    /// Image width, px.
    pub width: u16,
    /// Image height, px.
    pub height: u16,
    /// Focal length, px (square pixels; the principal point is the image centre).
    pub focal_px: f64,
    /// Exposure time, s (≤ 1/fps).
    pub exposure_s: f64,
    /// Centroid noise per axis, px rms.
    pub noise_px: f64,
    /// Sub-pixel divisions of the tracker output.
    pub subpixel: u16,
    /// Distance from the barrier centre, m (default placement).
    pub distance_m: f64,
    /// Camera centre, m (overrides the default placement).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub position_m: Option<[f64; 3]>,
    /// Point the optical axis goes through, m (default: the barrier centre).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub look_at_m: Option<[f64; 3]>,
    /// Which of the experiment's tracked net points (indices into `GroundTruth::net_points`)
    /// this camera tracks after the boulder centre, at most 7; absent: the first 7.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub net_points: Option<Vec<usize>>,
}

impl Default for CameraSettings {
    fn default() -> Self {
        let c = CameraConfig::looking_at(Vec3::ZERO, Vec3::X, Vec3::Z);
        CameraSettings {
            enabled: true,
            id: None,
            fps: c.fps,
            width: c.width,
            height: c.height,
            focal_px: c.fx,
            exposure_s: c.exposure_s,
            noise_px: c.noise_px,
            subpixel: c.subpixel,
            distance_m: 6.0,
            position_m: None,
            look_at_m: None,
            net_points: None,
        }
    }
}

/// The logger's trigger.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TriggerSettings {
    /// Record only the trigger window; `false` records the whole run.
    pub enabled: bool,
    /// Transducer id that triggers; absent: any transducer (the first to cross, in practice
    /// the one nearest the impact, which carries the largest force).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub channel: Option<u32>,
    /// Threshold on the zeroed force, N.
    pub threshold_n: f64,
    /// The level compared with the threshold is the mean of a channel's last
    /// `average_samples` readings (a logger's trigger filter: with 2 N rms noise, single
    /// samples would cross 5 N by chance several times a second on ten channels).
    pub average_samples: u32,
    /// Recorded time before the trigger, s.
    pub pre_s: f64,
    /// Recorded time from the trigger on, s.
    pub post_s: f64,
}

impl Default for TriggerSettings {
    fn default() -> Self {
        TriggerSettings {
            enabled: true,
            channel: None,
            threshold_n: 5.0,
            average_samples: 8,
            pre_s: 0.5,
            post_s: 1.0,
        }
    }
}

/// Post-processing of the side camera's tracks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackingSettings {
    /// Frames of the local straight-line fit that gives the velocity (odd, ≥ 3).
    pub velocity_window_frames: u32,
    /// Which of the side camera's net points gives the elongation (index into its list).
    pub elongation_point: usize,
}

impl Default for TrackingSettings {
    fn default() -> Self {
        TrackingSettings {
            velocity_window_frames: 11,
            elongation_point: 0,
        }
    }
}

impl InstrumentSettings {
    /// Reads `[instruments]` as the scenario holds it (`None`: all defaults); an error names
    /// the key path (`instruments.trigger.pre_s: ...`).
    pub fn from_toml(table: Option<&toml::Table>) -> Result<Self> {
        let Some(t) = table else {
            return Ok(Self::default());
        };
        let s: Self = match serde_path_to_error::deserialize(t.clone()) {
            Ok(s) => s,
            Err(e) => {
                let path = e.path().to_string();
                let path = if path == "." {
                    "instruments".to_string()
                } else {
                    format!("instruments.{path}")
                };
                bail!("{path}: {}", e.into_inner().message().trim());
            }
        };
        if let Some((path, msg)) = s.validate().into_iter().next() {
            bail!("{path}: {msg}");
        }
        Ok(s)
    }

    /// Value checks the types cannot express: `(key path, message)` per problem.
    pub fn validate(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        let mut bad = |path: &str, msg: String| out.push((format!("instruments.{path}"), msg));
        let t = &self.transducers;
        let pos = |x: f64| x.is_finite() && x > 0.0;
        let nonneg = |x: f64| x.is_finite() && x >= 0.0;
        if t.rate_hz == 0 {
            bad("transducers.rate_hz", "must be at least 1 Hz".into());
        }
        if t.filter_order > 4 {
            bad("transducers.filter_order", "must be 0 to 4".into());
        }
        if t.filter_order > 0 && !pos(t.cutoff_hz) {
            bad(
                "transducers.cutoff_hz",
                format!("{} must be > 0", t.cutoff_hz),
            );
        }
        if !pos(t.capacity_n) {
            bad(
                "transducers.capacity_n",
                format!("{} must be > 0", t.capacity_n),
            );
        }
        if !(t.volts_per_n.is_finite() && t.volts_per_n != 0.0) {
            bad(
                "transducers.volts_per_n",
                "must be finite and non-zero".into(),
            );
        }
        if !(2..=32).contains(&t.adc_bits) {
            bad(
                "transducers.adc_bits",
                format!("{} must be 2 to 32", t.adc_bits),
            );
        }
        if !pos(t.adc_range_v) {
            bad(
                "transducers.adc_range_v",
                format!("{} must be > 0", t.adc_range_v),
            );
        }
        for (k, v) in [
            ("noise_v_rms", t.noise_v_rms),
            ("random_walk_v_per_sqrt_s", t.random_walk_v_per_sqrt_s),
            ("tare_s", t.tare_s),
        ] {
            if !nonneg(v) {
                bad(&format!("transducers.{k}"), format!("{v} must be ≥ 0"));
            }
        }
        for (name, c) in [("front", &self.cameras.front), ("side", &self.cameras.side)] {
            let p = |k: &str| format!("cameras.{name}.{k}");
            if c.fps == 0 {
                bad(&p("fps"), "must be at least 1".into());
            }
            if c.width == 0 || c.height == 0 {
                bad(&p("width"), "width and height must be at least 1 px".into());
            }
            if !pos(c.focal_px) {
                bad(&p("focal_px"), format!("{} must be > 0", c.focal_px));
            }
            if !(nonneg(c.exposure_s) && c.exposure_s * c.fps.max(1) as f64 <= 1.0) {
                bad(
                    &p("exposure_s"),
                    format!("{} must be in [0, 1/fps]", c.exposure_s),
                );
            }
            if !nonneg(c.noise_px) {
                bad(&p("noise_px"), format!("{} must be ≥ 0", c.noise_px));
            }
            if c.subpixel == 0 {
                bad(&p("subpixel"), "must be at least 1".into());
            }
            if !pos(c.distance_m) {
                bad(&p("distance_m"), format!("{} must be > 0", c.distance_m));
            }
            if c.net_points
                .as_ref()
                .is_some_and(|n| n.len() > MAX_TARGETS - 1)
            {
                bad(
                    &p("net_points"),
                    format!("at most {} net points per camera", MAX_TARGETS - 1),
                );
            }
            let finite = |a: &Option<[f64; 3]>| a.is_none_or(|a| a.iter().all(|x| x.is_finite()));
            if !finite(&c.position_m) || !finite(&c.look_at_m) {
                bad(&p("position_m"), "coordinates must be finite".into());
            }
        }
        let g = &self.trigger;
        if !g.threshold_n.is_finite() {
            bad("trigger.threshold_n", "must be finite".into());
        }
        if g.average_samples == 0 {
            bad("trigger.average_samples", "must be at least 1".into());
        }
        if !nonneg(g.pre_s) || g.pre_s > 60.0 {
            bad("trigger.pre_s", format!("{} must be in [0, 60] s", g.pre_s));
        }
        if !pos(g.post_s) {
            bad("trigger.post_s", format!("{} must be > 0", g.post_s));
        }
        let w = self.tracking.velocity_window_frames;
        if w < 3 || w.is_multiple_of(2) {
            bad(
                "tracking.velocity_window_frames",
                format!("{w} must be odd and at least 3"),
            );
        }
        out
    }
}

// ---------------------------------------------------------------------------------------------
// Recorder
// ---------------------------------------------------------------------------------------------

/// One item an instrument produced, with the truth at its instant.
#[derive(Clone, Debug)]
enum Item {
    /// A transducer sample; `truth`: the true force at the sample instant (linear between
    /// solver steps); `true_max`: the largest true force at the solver steps since the
    /// channel's previous sample.
    Sample {
        s: wire::Sample,
        truth: f64,
        true_max: f64,
    },
    /// A camera frame of camera `cam`; `truth` indexes that camera's truths (its own frame
    /// counter, before the recorded window is renumbered).
    Camera { f: CameraFrame, cam: u8, truth: u32 },
    /// The trigger fired (only in the recorded sequence).
    Trigger(TriggerEvent),
}

impl Default for Item {
    fn default() -> Self {
        Item::Sample {
            s: wire::Sample::default(),
            truth: 0.0,
            true_max: 0.0,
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

/// A tension link and what it needs between steps.
struct Link {
    id: u16,
    name: String,
    sensor: AnalogSensor,
    /// (time, true force) of the previous step.
    prev: Option<(f64, f64)>,
    max_since: f64,
}

/// The truth of one camera frame at mid-exposure.
#[derive(Clone, Copy, Debug)]
struct CamTruth {
    /// Pinhole projection of each target, px (NaN behind the camera).
    uv: [[f64; 2]; MAX_TARGETS],
    /// Each target's position, m.
    pos: [Vec3; MAX_TARGETS],
    /// Boulder velocity, m/s (NaN at the first step).
    vel: Vec3,
}

struct Cam {
    key: &'static str,
    name: &'static str,
    cam: Camera,
    cfg: CameraConfig,
    /// Indices into `GroundTruth::net_points` of targets 1, 2, ...
    net: Vec<usize>,
    /// Next frame index k whose truth is due (at k/fps + exposure/2).
    next_k: u64,
    truths: Vec<CamTruth>,
}

/// Feeds the instruments every solver step and builds the [`Recording`].
pub struct Recorder {
    settings: InstrumentSettings,
    rig: RigGeometry,
    links: Vec<Link>,
    /// Created at the first step, when the number of net points is known.
    cams: Option<Vec<Cam>>,
    items: Vec<Item>,
    t_prev: Option<f64>,
    prev_boulder: Vec3,
    prev_net: Vec<Vec3>,
    state_digest: u64,
    steps: u64,
}

fn core_err(e: ringnet_core::Error) -> anyhow::Error {
    anyhow::anyhow!("{e}")
}

fn v3(a: [f64; 3]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

impl Recorder {
    /// Instruments for a rig: one tension link per id of `transducer_ids` (named `TL01`, …,
    /// in that order; ids are stream ids, so at most 65535), the enabled cameras placed
    /// against `rig`, the trigger. Fails on settings that fail [`InstrumentSettings::validate`].
    pub fn new(
        settings: &InstrumentSettings,
        rig: &RigGeometry,
        transducer_ids: &[u32],
    ) -> Result<Self> {
        if let Some((path, msg)) = settings.validate().into_iter().next() {
            bail!("{path}: {msg}");
        }
        let cams = settings.cameras.front.enabled as usize + settings.cameras.side.enabled as usize;
        if transducer_ids.len() + cams > MAX_SENSORS {
            bail!(
                "{} transducers and {cams} cameras: a stream holds at most {MAX_SENSORS} sensors",
                transducer_ids.len()
            );
        }
        let cfg = settings.transducers.analog_config();
        let mut links = Vec::with_capacity(transducer_ids.len());
        for &id in transducer_ids {
            let id16 = u16::try_from(id)
                .with_context(|| format!("transducer id {id} does not fit a stream id (u16)"))?;
            if links.iter().any(|l: &Link| l.id == id16) {
                bail!("transducer id {id} appears twice");
            }
            links.push(Link {
                id: id16,
                name: format!("TL{id:02}"),
                sensor: AnalogSensor::new(id16, cfg, settings.seed)
                    .map_err(core_err)
                    .context("instruments.transducers")?,
                prev: None,
                max_since: f64::NEG_INFINITY,
            });
        }
        if let Some(ch) = settings.trigger.channel {
            if !transducer_ids.contains(&ch) {
                bail!("instruments.trigger.channel: {ch} is not a transducer id");
            }
        }
        Ok(Recorder {
            settings: settings.clone(),
            rig: rig.clone(),
            links,
            cams: None,
            items: Vec::new(),
            t_prev: None,
            prev_boulder: Vec3::ZERO,
            prev_net: Vec::new(),
            state_digest: 0,
            steps: 0,
        })
    }

    /// Sets the digest of the final simulation state written into the end-of-stream frame
    /// (default 0).
    pub fn set_state_digest(&mut self, digest: u64) {
        self.state_digest = digest;
    }

    fn init_cameras(&self, n_net: usize) -> Result<Vec<Cam>> {
        let s = &self.settings;
        let centre = v3(self.rig.barrier_centre);
        let up = v3(self.rig.up).normalize();
        let down = v3(self.rig.downslope);
        let max_id = self.links.iter().map(|l| l.id).max().unwrap_or(0);
        let mut out = Vec::new();
        for (k, (key, name, c)) in [
            ("front", "CAM_FRONT", &s.cameras.front),
            ("side", "CAM_SIDE", &s.cameras.side),
        ]
        .into_iter()
        .enumerate()
        {
            if !c.enabled {
                continue;
            }
            let id = match c.id {
                Some(id) => id,
                None => max_id
                    .checked_add(1 + k as u16)
                    .context("no stream id left for the cameras")?,
            };
            if self.links.iter().any(|l| l.id == id) || out.iter().any(|o: &Cam| o.cam.id() == id) {
                bail!("instruments.cameras.{key}.id: {id} is already taken by another sensor");
            }
            let position = match c.position_m {
                Some(p) => v3(p),
                None => {
                    let dir = if key == "front" {
                        // Downstream along the horizontal part of the flume direction.
                        (down - up * down.dot(up)).normalize()
                    } else {
                        // To the left of the flow.
                        up.cross(down).normalize()
                    };
                    centre + dir * c.distance_m
                }
            };
            let target = c.look_at_m.map_or(centre, v3);
            let net: Vec<usize> = match &c.net_points {
                Some(v) => v.clone(),
                None => (0..n_net.min(MAX_TARGETS - 1)).collect(),
            };
            if let Some(&bad) = net.iter().find(|&&i| i >= n_net) {
                bail!(
                    "instruments.cameras.{key}.net_points: index {bad}, but the experiment \
                     tracks {n_net} net points"
                );
            }
            let cfg = CameraConfig {
                fps: c.fps,
                width: c.width,
                height: c.height,
                fx: c.focal_px,
                fy: c.focal_px,
                cx: (c.width as f64 - 1.0) / 2.0,
                cy: (c.height as f64 - 1.0) / 2.0,
                exposure_s: c.exposure_s,
                subpixel: c.subpixel,
                noise_px: c.noise_px,
                targets: 1 + net.len() as u8,
                ..CameraConfig::looking_at(position, target, up)
            };
            let cam = Camera::new(id, cfg, s.seed)
                .map_err(core_err)
                .with_context(|| format!("instruments.cameras.{key}"))?;
            out.push(Cam {
                key,
                name,
                cfg: *cam.config(),
                cam,
                net,
                next_k: 0,
                truths: Vec::new(),
            });
        }
        Ok(out)
    }

    /// Feeds one solver step's ground truth to every instrument. `truth.time_s` must increase
    /// from step to step; the transducer ids and the number of net points must not change.
    pub fn step(&mut self, truth: &GroundTruth) -> Result<()> {
        if !self.settings.enabled {
            return Ok(());
        }
        let t = truth.time_s;
        if !t.is_finite() || t < 0.0 || self.t_prev.is_some_and(|tp| t <= tp) {
            bail!(
                "instruments: ground-truth time {t} s must be ≥ 0 and after the previous step's {:?} s",
                self.t_prev
            );
        }
        let first = self.cams.is_none();
        if first {
            self.cams = Some(self.init_cameras(truth.net_points.len())?);
            self.prev_net = truth.net_points.iter().map(|&p| v3(p)).collect();
            self.prev_boulder = v3(truth.boulder);
        }
        if truth.net_points.len() != self.prev_net.len() {
            bail!(
                "instruments: {} tracked net points, {} at the first step",
                truth.net_points.len(),
                self.prev_net.len()
            );
        }
        let items = &mut self.items;
        for (i, link) in self.links.iter_mut().enumerate() {
            let f = match truth.transducers.get(i) {
                Some(&(id, f)) if id == link.id as u32 => f,
                _ => truth
                    .transducers
                    .iter()
                    .find(|x| x.0 == link.id as u32)
                    .map(|x| x.1)
                    .with_context(|| format!("no ground truth for transducer {}", link.id))?,
            };
            let Link {
                sensor,
                prev,
                max_since,
                ..
            } = link;
            let (tp, fp) = prev.unwrap_or((t, f));
            *max_since = max_since.max(f);
            sensor
                .update(t, f, |s| {
                    let tk = s.t_us as f64 * 1e-6;
                    let truth = if t > tp {
                        fp + (f - fp) * ((tk - tp) / (t - tp)).clamp(0.0, 1.0)
                    } else {
                        f
                    };
                    items.push(Item::Sample {
                        s,
                        truth,
                        true_max: *max_since,
                    });
                    *max_since = f64::NEG_INFINITY;
                })
                .map_err(core_err)
                .with_context(|| format!("transducer {}", link.id))?;
            *prev = Some((t, f));
        }

        let b = v3(truth.boulder);
        let occluders = [Sphere {
            centre: b,
            radius: truth.boulder_radius,
        }];
        let tp = self.t_prev.unwrap_or(t);
        let vel = if t > tp {
            (b - self.prev_boulder) / (t - tp)
        } else {
            Vec3::splat(f64::NAN)
        };
        for (ci, cam) in self.cams.iter_mut().flatten().enumerate() {
            let n = 1 + cam.net.len();
            let mut now = [Vec3::ZERO; MAX_TARGETS];
            let mut before = [Vec3::ZERO; MAX_TARGETS];
            now[0] = b;
            before[0] = self.prev_boulder;
            for (j, &k) in cam.net.iter().enumerate() {
                now[1 + j] = v3(truth.net_points[k]);
                before[1 + j] = self.prev_net[k];
            }
            let fps = cam.cfg.fps as f64;
            if first {
                // The camera's clock starts at the first instant k/fps ≥ t (as the core's).
                cam.next_k = (t * fps).ceil().max(0.0) as u64;
            }
            loop {
                let tm = cam.next_k as f64 / fps + cam.cfg.exposure_s / 2.0;
                if tm > t {
                    break;
                }
                let w = if t > tp {
                    ((tm - tp) / (t - tp)).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                let mut ct = CamTruth {
                    uv: [[f64::NAN; 2]; MAX_TARGETS],
                    pos: [Vec3::ZERO; MAX_TARGETS],
                    vel,
                };
                for j in 0..n {
                    let p = before[j] + (now[j] - before[j]) * w;
                    ct.pos[j] = p;
                    if let Some((u, v)) = cam.cfg.project(p) {
                        ct.uv[j] = [u, v];
                    }
                }
                cam.truths.push(ct);
                cam.next_k += 1;
            }
            cam.cam
                .update(t, &now[..n], &occluders, |f| {
                    items.push(Item::Camera {
                        truth: f.counter,
                        f,
                        cam: ci as u8,
                    })
                })
                .map_err(core_err)
                .with_context(|| format!("camera {}", cam.name))?;
        }
        self.prev_boulder = b;
        for (p, q) in self.prev_net.iter_mut().zip(truth.net_points) {
            *p = v3(*q);
        }
        self.t_prev = Some(t);
        self.steps += 1;
        Ok(())
    }

    /// Runs the logger over what the instruments produced and builds the stream file, the
    /// tables and the summary.
    pub fn finish(self) -> Result<Recording> {
        if !self.settings.enabled {
            let mut summary = Map::new();
            summary.insert("enabled".into(), false.into());
            return Ok(Recording {
                summary,
                ..Recording::default()
            });
        }
        let cams = self.cams.unwrap_or_default();
        let s = &self.settings;
        let cfg = s.transducers.analog_config();
        let nominal = cfg.calibration();
        let index: BTreeMap<u16, usize> = self
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.id, i))
            .collect();

        // Zero balance: mean reading of each channel over its first `tare_s`.
        let tare_us = (s.transducers.tare_s * 1e6).round() as u64;
        let mut first_us: Vec<Option<u64>> = vec![None; self.links.len()];
        let mut sums = vec![(0.0f64, 0u64); self.links.len()];
        for it in &self.items {
            if let Item::Sample { s: smp, .. } = it {
                let i = index[&smp.sensor];
                let t0 = *first_us[i].get_or_insert(smp.t_us);
                if smp.t_us < t0 + tare_us {
                    sums[i].0 += nominal.apply(smp.raw);
                    sums[i].1 += 1;
                }
            }
        }
        let cals: Vec<Calibration> = sums
            .iter()
            .map(|&(sum, n)| {
                let tare = if n > 0 { sum / n as f64 } else { 0.0 };
                Calibration {
                    gain: nominal.gain,
                    offset: (nominal.offset as f64 - tare) as f32,
                }
            })
            .collect();
        // The logger arms once every channel is zeroed.
        let arm_us = first_us.iter().flatten().map(|&t| t + tare_us).max();

        // Trigger replay.
        let g = &s.trigger;
        let pre_us = (g.pre_s * 1e6).round() as u64;
        let post_us = (g.post_s * 1e6).round() as u64;
        let mut recorded: Vec<Item> = Vec::new();
        let mut event: Option<TriggerEvent> = None;
        let mut pre_complete = true;
        let mut overwritten = 0;
        if g.enabled {
            let rates: u64 = self
                .links
                .iter()
                .map(|_| s.transducers.rate_hz as u64)
                .chain(cams.iter().map(|c| c.cfg.fps as u64))
                .map(|r| (pre_us * r).div_ceil(1_000_000) + 4)
                .sum();
            let mut storage = vec![Item::default(); rates.max(1) as usize];
            let first_id = self.links.first().map_or(0, |l| l.id);
            let tcfg = TriggerConfig {
                sensor: g.channel.map_or(first_id, |c| c as u16),
                calibration: cals.first().copied().unwrap_or(nominal),
                threshold: g.threshold_n,
                edge: Edge::Rising,
                pre_us,
                post_us,
            };
            let mut tr = Trigger::new(tcfg, &mut storage).map_err(core_err)?;
            let n_avg = g.average_samples as usize;
            let mut rings: Vec<(Vec<f64>, usize, f64)> =
                vec![(vec![0.0; n_avg], 0, 0.0); self.links.len()];
            for item in self.items {
                let mut from = None;
                let level = match &item {
                    Item::Sample { s: smp, .. } => {
                        let i = index[&smp.sensor];
                        let x = cals[i].apply(smp.raw);
                        let (ring, filled, sum) = &mut rings[i];
                        let slot = *filled % n_avg;
                        if *filled >= n_avg {
                            *sum -= ring[slot];
                        }
                        ring[slot] = x;
                        *sum += x;
                        *filled += 1;
                        let armed = arm_us.is_some_and(|a| smp.t_us >= a);
                        let watched = g.channel.is_none_or(|c| c == smp.sensor as u32);
                        from = Some(smp.sensor);
                        (armed && watched && *filled >= n_avg).then(|| *sum / n_avg as f64)
                    }
                    _ => None,
                };
                if let Some(mut e) = tr.push(item, level, |x| recorded.push(x)) {
                    e.sensor = from.unwrap_or(e.sensor);
                    recorded.push(Item::Trigger(e));
                    event = Some(e);
                }
            }
            pre_complete = tr.pre_trigger_complete();
            overwritten = tr.overwritten();
        } else {
            recorded = self.items;
        }

        // Renumber counters within the recording (the logger counts what it recorded).
        let mut counts: BTreeMap<u16, u32> = BTreeMap::new();
        for it in recorded.iter_mut() {
            let (id, c) = match it {
                Item::Sample { s, .. } => (s.sensor, &mut s.counter),
                Item::Camera { f, .. } => (f.camera, &mut f.counter),
                Item::Trigger(_) => continue,
            };
            let n = counts.entry(id).or_default();
            *c = *n;
            *n += 1;
        }

        // Stream.
        let mut infos: Vec<SensorInfo> = Vec::new();
        for (l, cal) in self.links.iter().zip(&cals) {
            let mut info = l.sensor.info(&l.name);
            info.calibration = *cal;
            infos.push(info);
        }
        for c in &cams {
            infos.push(c.cam.info(c.name));
        }
        let mut bytes = vec![wire::DELIMITER];
        let mut buf = [0u8; MAX_FRAME];
        let mut put = |f: &Frame| -> Result<()> {
            let n = wire::encode(f, &mut buf).map_err(core_err)?;
            bytes.extend_from_slice(&buf[..n]);
            Ok(())
        };
        put(&Frame::Header(StreamHeader {
            version: FORMAT_VERSION,
            scenario_digest: self.rig.digest,
            seed: s.seed,
            sensor_count: infos.len() as u16,
        }))?;
        for info in &infos {
            put(&Frame::Sensor(info.clone()))?;
        }
        for it in &recorded {
            match it {
                Item::Sample { s, .. } => put(&Frame::Sample(*s))?,
                Item::Camera { f, .. } => put(&Frame::Camera(f.clone()))?,
                Item::Trigger(e) => put(&Frame::Trigger(*e))?,
            }
        }
        let mut end = Counts::new();
        for info in &infos {
            let count = counts.get(&info.id).copied().unwrap_or(0);
            end.push(SensorCount {
                sensor: info.id,
                count,
            })
            .map_err(|_| anyhow::anyhow!("more than {MAX_SENSORS} sensors"))?;
        }
        put(&Frame::End(EndOfStream {
            counts: end,
            state_digest: self.state_digest,
        }))?;

        // Tables and summary.
        let mut tables = Vec::new();
        let mut summary = Map::new();
        summary.insert("enabled".into(), true.into());
        summary.insert("stream".into(), format!("streams/{STREAM_FILE}").into());
        summary.insert("seed".into(), s.seed.into());
        summary.insert("stream_bytes".into(), (bytes.len() as u64).into());
        summary.insert("trigger_enabled".into(), g.enabled.into());
        summary.insert("triggered".into(), event.is_some().into());
        if let Some(e) = event {
            summary.insert("trigger_time_s".into(), (e.t_us as f64 * 1e-6).into());
            let name = self
                .links
                .iter()
                .find(|l| l.id == e.sensor)
                .map_or(String::new(), |l| l.name.clone());
            summary.insert("trigger_sensor".into(), name.into());
            summary.insert("pre_trigger_complete".into(), pre_complete.into());
            let first = recorded.first().map_or(e.t_us, |x| x.timestamp_us());
            summary.insert(
                "recorded_pre_trigger_s".into(),
                ((e.t_us - first.min(e.t_us)) as f64 * 1e-6).into(),
            );
            if overwritten > 0 {
                summary.insert("pre_trigger_overwritten".into(), overwritten.into());
            }
        }
        let trigger_s = event.map(|e| e.t_us as f64 * 1e-6);

        transducer_tables(
            &self.links,
            &cals,
            &recorded,
            &mut tables,
            &mut summary,
            trigger_s,
        );
        for (ci, cam) in cams.iter().enumerate() {
            let mut t = Table::new(
                &format!("camera_{}", cam.key),
                &[
                    "timestamp_us",
                    "target",
                    "u_px",
                    "v_px",
                    "flags",
                    "true_u_px",
                    "true_v_px",
                ],
            );
            let sub = cam.cfg.subpixel as f64;
            for it in &recorded {
                if let Item::Camera { f, cam: c, truth } = it {
                    if *c as usize != ci {
                        continue;
                    }
                    let tr = cam.truths.get(*truth as usize);
                    for (j, o) in f.targets.iter().enumerate() {
                        let [tu, tv] = tr.map_or([f64::NAN; 2], |x| x.uv[j]);
                        t.push(vec![
                            f.t_us as f64,
                            j as f64,
                            o.u as f64 / sub,
                            o.v as f64 / sub,
                            o.flags as f64,
                            tu,
                            tv,
                        ]);
                    }
                }
            }
            tables.push(t);
        }
        if let Some((ci, side)) = cams.iter().enumerate().find(|(_, c)| c.key == "side") {
            let info = side.cam.info(side.name);
            let frames: Vec<(&CameraFrame, Option<&CamTruth>)> = recorded
                .iter()
                .filter_map(|it| match it {
                    Item::Camera { f, cam, truth } if *cam as usize == ci => {
                        Some((f, side.truths.get(*truth as usize)))
                    }
                    _ => None,
                })
                .collect();
            let elong = (s.tracking.elongation_point < side.net.len())
                .then_some(1 + s.tracking.elongation_point);
            let (t, fields) = tracking(
                &info,
                v3(self.rig.barrier_centre),
                &frames,
                elong,
                s.tracking.velocity_window_frames as usize,
                trigger_s,
            );
            tables.push(t);
            summary.insert("tracking".into(), Value::Object(fields));
        }
        Ok(Recording {
            streams: vec![(STREAM_FILE.to_string(), bytes)],
            tables,
            summary,
        })
    }
}

fn finite_or_null(x: f64) -> Value {
    if x.is_finite() {
        Value::from(x)
    } else {
        Value::Null
    }
}

/// `transducer_<id>` tables and the per-transducer peaks.
fn transducer_tables(
    links: &[Link],
    cals: &[Calibration],
    recorded: &[Item],
    tables: &mut Vec<Table>,
    summary: &mut Map<String, Value>,
    trigger_s: Option<f64>,
) {
    let mut per = Map::new();
    let (mut best, mut best_true) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    let mut best_name = String::new();
    for (l, cal) in links.iter().zip(cals) {
        let mut t = Table::new(
            &format!("transducer_{}", l.id),
            &[
                "timestamp_us",
                "raw_counts",
                "force_n",
                "flags",
                "true_force_n",
            ],
        );
        let (mut peak, mut peak_t, mut true_peak, mut true_at_samples) = (
            f64::NEG_INFINITY,
            f64::NAN,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        );
        let mut flagged = 0u64;
        for it in recorded {
            if let Item::Sample { s, truth, true_max } = it {
                if s.sensor != l.id {
                    continue;
                }
                let x = cal.apply(s.raw);
                t.push(vec![s.t_us as f64, s.raw as f64, x, s.flags as f64, *truth]);
                if x > peak {
                    peak = x;
                    peak_t = s.t_us as f64 * 1e-6;
                }
                true_peak = true_peak.max(*true_max);
                true_at_samples = true_at_samples.max(*truth);
                flagged += (s.flags != 0) as u64;
            }
        }
        let mut m = Map::new();
        m.insert("measured_peak_n".into(), finite_or_null(peak));
        m.insert("measured_peak_time_s".into(), finite_or_null(peak_t));
        if let Some(t0) = trigger_s {
            m.insert(
                "measured_peak_after_trigger_s".into(),
                finite_or_null(peak_t - t0),
            );
        }
        m.insert("true_peak_n".into(), finite_or_null(true_peak));
        m.insert(
            "true_peak_at_samples_n".into(),
            finite_or_null(true_at_samples),
        );
        m.insert("calibration_offset_n".into(), (cal.offset as f64).into());
        m.insert("flagged_samples".into(), flagged.into());
        m.insert("samples".into(), (t.rows.len() as u64).into());
        per.insert(l.name.clone(), Value::Object(m));
        if peak > best {
            best = peak;
            best_name = l.name.clone();
        }
        best_true = best_true.max(true_peak);
        tables.push(t);
    }
    summary.insert(
        "measured_peak_transducer_force_n".into(),
        finite_or_null(best),
    );
    summary.insert("measured_peak_transducer".into(), best_name.into());
    summary.insert(
        "true_peak_transducer_force_n".into(),
        finite_or_null(best_true),
    );
    summary.insert("transducers".into(), Value::Object(per));
}

/// Where the ray through pixel `(u, v)` of a camera (as its stream header describes it) meets
/// the plane through `origin` normal to the camera's optical axis.
fn back_project(info: &CameraInfo, origin: Vec3, u: f64, v: f64) -> Option<Vec3> {
    let o = info.orientation;
    let q = Quat::from_xyzw(o[0] as f64, o[1] as f64, o[2] as f64, o[3] as f64).normalize();
    let c = Vec3::new(
        info.position[0] as f64,
        info.position[1] as f64,
        info.position[2] as f64,
    );
    let d = q * Vec3::new(
        (u - info.cx as f64) / info.fx as f64,
        (v - info.cy as f64) / info.fy as f64,
        1.0,
    );
    let n = q * Vec3::Z;
    let dn = d.dot(n);
    (dn > 0.0).then(|| c + d * ((origin - c).dot(n) / dn))
}

/// RMS and largest absolute difference of the finite pairs, and their number.
fn errors(pairs: impl Iterator<Item = (f64, f64)>) -> (f64, f64, usize) {
    let (mut s2, mut mx, mut n) = (0.0, 0.0f64, 0usize);
    for (a, b) in pairs {
        if a.is_finite() && b.is_finite() {
            let e = a - b;
            s2 += e * e;
            mx = mx.max(e.abs());
            n += 1;
        }
    }
    if n == 0 {
        (f64::NAN, f64::NAN, 0)
    } else {
        ((s2 / n as f64).sqrt(), mx, n)
    }
}

/// The side camera's tracks → boulder speed and net elongation, as an experimenter gets them
/// from the stream alone: each unflagged centroid back-projected onto the plane of motion
/// (through the barrier centre, normal to the optical axis), stamped at mid-exposure; the
/// velocity is the slope of a least-squares straight line through `window` consecutive
/// positions centred on the frame (needs all of them unflagged and consecutive); the
/// elongation is the distance of the tracked net point from its first recorded position.
fn tracking(
    info: &SensorInfo,
    plane_origin: Vec3,
    frames: &[(&CameraFrame, Option<&CamTruth>)],
    elong: Option<usize>,
    window: usize,
    trigger_s: Option<f64>,
) -> (Table, Map<String, Value>) {
    let mut table = Table::new(
        "tracking",
        &[
            "time_s",
            "boulder_speed_mps",
            "boulder_speed_true_mps",
            "net_elongation_m",
            "net_elongation_true_m",
        ],
    );
    let mut fields = Map::new();
    let Some(ci) = info.camera else {
        return (table, fields);
    };
    let sub = ci.subpixel.max(1) as f64;
    let half_exp = ci.exposure_us as f64 * 0.5e-6;
    let point = |f: &CameraFrame, j: usize| -> Option<Vec3> {
        let o = f.targets.get(j)?;
        let bad = target_flags::OUT_OF_FRAME | target_flags::OCCLUDED | target_flags::BEHIND;
        if o.flags & bad != 0 {
            return None;
        }
        back_project(&ci, plane_origin, o.u as f64 / sub, o.v as f64 / sub)
    };
    let times: Vec<f64> = frames
        .iter()
        .map(|(f, _)| f.t_us as f64 * 1e-6 + half_exp)
        .collect();
    let boulder: Vec<Option<Vec3>> = frames.iter().map(|(f, _)| point(f, 0)).collect();
    let m = window / 2;
    let mut speed = vec![f64::NAN; frames.len()];
    for i in m..frames.len().saturating_sub(m) {
        let idx = i - m..=i + m;
        let consecutive = frames[i + m].0.counter - frames[i - m].0.counter == 2 * m as u32;
        if !consecutive || boulder[idx.clone()].iter().any(Option::is_none) {
            continue;
        }
        let tm = times[idx.clone()].iter().sum::<f64>() / window as f64;
        let (mut num, mut den) = (Vec3::ZERO, 0.0);
        for k in idx {
            let dt = times[k] - tm;
            num += boulder[k].unwrap_or_default() * dt;
            den += dt * dt;
        }
        speed[i] = (num / den).length();
    }
    let mut reference: Option<(Vec3, Vec3)> = None;
    let mut elong_m = vec![f64::NAN; frames.len()];
    let mut elong_true = vec![f64::NAN; frames.len()];
    if let Some(j) = elong {
        for (i, (f, tr)) in frames.iter().enumerate() {
            let Some(p) = point(f, j) else { continue };
            let p_true = tr.map_or(Vec3::splat(f64::NAN), |t| t.pos[j]);
            let (r, r_true) = *reference.get_or_insert((p, p_true));
            elong_m[i] = (p - r).length();
            elong_true[i] = (p_true - r_true).length();
        }
    }
    let speed_true: Vec<f64> = frames
        .iter()
        .map(|(_, tr)| tr.map_or(f64::NAN, |t| t.vel.length()))
        .collect();
    for i in 0..frames.len() {
        table.push(vec![
            times[i],
            speed[i],
            speed_true[i],
            elong_m[i],
            elong_true[i],
        ]);
    }
    let (rms, max, n) = errors(speed.iter().copied().zip(speed_true.iter().copied()));
    fields.insert("boulder_speed_rms_error_mps".into(), finite_or_null(rms));
    fields.insert("boulder_speed_max_error_mps".into(), finite_or_null(max));
    fields.insert("boulder_speed_frames".into(), n.into());
    let (rms, max, n) = errors(elong_m.iter().copied().zip(elong_true.iter().copied()));
    fields.insert("net_elongation_rms_error_m".into(), finite_or_null(rms));
    fields.insert("net_elongation_max_error_m".into(), finite_or_null(max));
    fields.insert("net_elongation_frames".into(), n.into());
    let argmax = |v: &[f64]| {
        v.iter().enumerate().filter(|(_, x)| x.is_finite()).fold(
            None,
            |best: Option<(usize, f64)>, (i, &x)| match best {
                Some((_, b)) if b >= x => best,
                _ => Some((i, x)),
            },
        )
    };
    for (key, series) in [("", &elong_m), ("_true", &elong_true)] {
        if let Some((i, x)) = argmax(series) {
            fields.insert(format!("max_net_elongation{key}_m"), x.into());
            fields.insert(format!("max_net_elongation{key}_time_s"), times[i].into());
            if let Some(t0) = trigger_s {
                fields.insert(
                    format!("max_net_elongation{key}_after_trigger_s"),
                    (times[i] - t0).into(),
                );
            }
        }
    }
    if let Some(t0) = trigger_s {
        // Impact speed: the last speed estimate before the trigger.
        if let Some(i) = (0..frames.len())
            .rev()
            .find(|&i| times[i] <= t0 && speed[i].is_finite())
        {
            fields.insert("boulder_speed_at_trigger_mps".into(), speed[i].into());
            fields.insert(
                "boulder_speed_at_trigger_true_mps".into(),
                finite_or_null(speed_true[i]),
            );
        }
    }
    (table, fields)
}
