//! The recorder: every instrument fed the solver's ground truth step by step, what they emit
//! passed on to the data logger ([`super::logger`]: tare, trigger, pre-trigger buffer, the
//! stream) at the end of each step, and at the end the recording: stream file, tables, summary.

use super::logger::{LiveTap, Logged, Logger};
use super::settings::*;
use super::tables::*;
use super::tracking::tracking;
use super::STREAM_FILE;
use crate::experiments::core_err;
use crate::record::{GroundTruth, Recording, RigGeometry};
use anyhow::{bail, Context, Result};
use ringnet_core::sensors::{AnalogSensor, Camera, CameraConfig, Sphere, Stamped};
use ringnet_core::wire::{self, CameraFrame, TriggerEvent, MAX_SENSORS, MAX_TARGETS};
use ringnet_core::Vec3;
use serde_json::{Map, Value};

/// One item an instrument produced, with the truth at its instant.
#[derive(Clone, Debug)]
pub(super) enum Item {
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
pub(super) struct Link {
    pub(super) id: u16,
    pub(super) name: String,
    pub(super) sensor: AnalogSensor,
    /// (time, true force) of the previous step.
    pub(super) prev: Option<(f64, f64)>,
    pub(super) max_since: f64,
}

/// The truth of one camera frame at mid-exposure.
#[derive(Clone, Copy, Debug)]
pub(super) struct CamTruth {
    /// Pinhole projection of each target, px (NaN behind the camera).
    pub(super) uv: [[f64; 2]; MAX_TARGETS],
    /// Each target's position, m.
    pub(super) pos: [Vec3; MAX_TARGETS],
    /// Boulder velocity, m/s (NaN at the first step).
    pub(super) vel: Vec3,
}

pub(super) struct Cam {
    pub(super) key: &'static str,
    pub(super) name: &'static str,
    pub(super) cam: Camera,
    pub(super) cfg: CameraConfig,
    /// Indices into `GroundTruth::net_points` of targets 1, 2, ...
    net: Vec<usize>,
    /// Next frame index k whose truth is due (at k/fps + exposure/2).
    next_k: u64,
    pub(super) truths: Vec<CamTruth>,
}

/// Feeds the instruments every solver step, passes what they produce to the data logger, and
/// builds the [`Recording`].
pub struct Recorder {
    settings: InstrumentSettings,
    rig: RigGeometry,
    links: Vec<Link>,
    /// Created at the first step, when the number of net points is known.
    cams: Option<Vec<Cam>>,
    /// What the instruments produced during the current step (then passed to the logger).
    items: Vec<Item>,
    logger: Logger,
    t_prev: Option<f64>,
    prev_boulder: Vec3,
    prev_net: Vec<Vec3>,
    state_digest: u64,
    steps: u64,
}

pub(super) fn v3(a: [f64; 3]) -> Vec3 {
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
        let ids: Vec<u16> = links.iter().map(|l| l.id).collect();
        Ok(Recorder {
            logger: Logger::new(settings, rig.digest, &ids),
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

    /// Streams live: `tap` gets the stream's frames at the end of the step that made them
    /// final, the end-of-stream frame at [`Recorder::finish`] (see `logger`). The stream file
    /// is the same with or without a tap.
    pub fn set_live(&mut self, tap: LiveTap) {
        self.logger.set_live(tap);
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
                        // Downstream along the flume direction less its component up the
                        // barrier: the barrier's normal (tilted with the barrier).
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
        for (i, link) in self.links.iter_mut().enumerate() {
            let f = true_force(truth, i, link.id)?;
            link.feed(t, f, &mut self.items)?;
        }
        self.feed_cameras(truth, first)?;
        self.prev_boulder = v3(truth.boulder);
        for (p, q) in self.prev_net.iter_mut().zip(truth.net_points) {
            *p = v3(*q);
        }
        self.t_prev = Some(t);
        self.steps += 1;
        let cams = self.cams.as_deref().unwrap_or_default();
        for item in self.items.drain(..) {
            self.logger.push(item, &self.links, cams)?;
        }
        self.logger.flush_live(t)
    }

    /// Feeds every camera the boulder and the net points of `truth` (the boulder also as the
    /// occluder), interpolated from the previous step.
    fn feed_cameras(&mut self, truth: &GroundTruth, first: bool) -> Result<()> {
        let t = truth.time_s;
        let b = v3(truth.boulder);
        let occluders = [Sphere {
            centre: b,
            radius: truth.boulder_radius,
        }];
        let tp = self.t_prev.unwrap_or(t);
        let scene = Scene {
            t,
            tp,
            first,
            boulder: b,
            prev_boulder: self.prev_boulder,
            vel: if t > tp {
                (b - self.prev_boulder) / (t - tp)
            } else {
                Vec3::splat(f64::NAN)
            },
            net_points: truth.net_points,
            prev_net: &self.prev_net,
            occluders: &occluders,
        };
        for (ci, cam) in self.cams.iter_mut().flatten().enumerate() {
            cam.feed(ci as u8, &scene, &mut self.items)?;
        }
        Ok(())
    }

    /// Ends the logger's stream and builds the stream file, the tables and the summary.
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
        let logged = self.logger.finish(
            &self.links,
            &cams,
            self.state_digest,
            self.t_prev.unwrap_or(0.0),
        )?;

        // Tables and summary.
        let mut tables = Vec::new();
        let mut summary = stream_summary(s, &self.links, &logged);
        let trigger_s = logged.event.map(|e| e.t_us as f64 / 1e6);
        transducer_tables(
            &self.links,
            &logged.cals,
            &logged.recorded,
            &mut tables,
            &mut summary,
            trigger_s,
        );
        for (ci, cam) in cams.iter().enumerate() {
            tables.push(camera_table(ci, cam, &logged.recorded));
        }
        if let Some((ci, side)) = cams.iter().enumerate().find(|(_, c)| c.key == "side") {
            let info = side.cam.info(side.name);
            let frames: Vec<(&CameraFrame, Option<&CamTruth>)> = logged
                .recorded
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
            streams: vec![(STREAM_FILE.to_string(), logged.bytes)],
            tables,
            summary,
        })
    }
}

/// The true force of the transducer with stream id `id`, the `i`-th of the recorder's links:
/// at index `i` of `truth.transducers` when the experiment lists them in the same order.
fn true_force(truth: &GroundTruth, i: usize, id: u16) -> Result<f64> {
    match truth.transducers.get(i) {
        Some(&(tid, f)) if tid == id as u32 => Ok(f),
        _ => truth
            .transducers
            .iter()
            .find(|x| x.0 == id as u32)
            .map(|x| x.1)
            .with_context(|| format!("no ground truth for transducer {id}")),
    }
}

impl Link {
    /// Feeds the true force `f` at `t`; its samples, with the truth at their instants, go to
    /// `items`.
    fn feed(&mut self, t: f64, f: f64, items: &mut Vec<Item>) -> Result<()> {
        let Link {
            id,
            sensor,
            prev,
            max_since,
            ..
        } = self;
        let (tp, fp) = prev.unwrap_or((t, f));
        *max_since = max_since.max(f);
        sensor
            .update(t, f, |s| {
                let tk = s.t_us as f64 / 1e6;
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
            .with_context(|| format!("transducer {id}"))?;
        *prev = Some((t, f));
        Ok(())
    }
}

/// What the cameras see at one step, and at the step before.
struct Scene<'a> {
    /// Time of this step and of the previous one (the same at the first step), s.
    t: f64,
    tp: f64,
    /// The first step: the cameras' clocks start.
    first: bool,
    boulder: Vec3,
    prev_boulder: Vec3,
    /// Boulder velocity, m/s (NaN at the first step).
    vel: Vec3,
    net_points: &'a [[f64; 3]],
    prev_net: &'a [Vec3],
    occluders: &'a [Sphere],
}

impl Cam {
    /// Feeds the camera (number `ci` of the recorder's) one step of `scene`: the truths of
    /// the frames whose mid-exposure fell within the step, then the frames it takes to
    /// `items`.
    fn feed(&mut self, ci: u8, scene: &Scene<'_>, items: &mut Vec<Item>) -> Result<()> {
        let n = 1 + self.net.len();
        let mut now = [Vec3::ZERO; MAX_TARGETS];
        let mut before = [Vec3::ZERO; MAX_TARGETS];
        now[0] = scene.boulder;
        before[0] = scene.prev_boulder;
        for (j, &k) in self.net.iter().enumerate() {
            now[1 + j] = v3(scene.net_points[k]);
            before[1 + j] = scene.prev_net[k];
        }
        let fps = self.cfg.fps as f64;
        if scene.first {
            // The camera's clock starts at the first instant k/fps ≥ t (as the core's).
            self.next_k = (scene.t * fps).ceil().max(0.0) as u64;
        }
        let (t, tp) = (scene.t, scene.tp);
        loop {
            let tm = self.next_k as f64 / fps + self.cfg.exposure_s / 2.0;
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
                vel: scene.vel,
            };
            for j in 0..n {
                let p = before[j] + (now[j] - before[j]) * w;
                ct.pos[j] = p;
                if let Some((u, v)) = self.cfg.project(p) {
                    ct.uv[j] = [u, v];
                }
            }
            self.truths.push(ct);
            self.next_k += 1;
        }
        self.cam
            .update(t, &now[..n], scene.occluders, |f| {
                items.push(Item::Camera {
                    truth: f.counter,
                    f,
                    cam: ci,
                })
            })
            .map_err(core_err)
            .with_context(|| format!("camera {}", self.name))?;
        Ok(())
    }
}

/// The summary keys of the stream and its trigger.
fn stream_summary(s: &InstrumentSettings, links: &[Link], logged: &Logged) -> Map<String, Value> {
    let mut summary = Map::new();
    summary.insert("enabled".into(), true.into());
    summary.insert("stream".into(), format!("streams/{STREAM_FILE}").into());
    summary.insert("seed".into(), s.seed.into());
    summary.insert("stream_bytes".into(), (logged.bytes.len() as u64).into());
    summary.insert("trigger_enabled".into(), s.trigger.enabled.into());
    summary.insert("triggered".into(), logged.event.is_some().into());
    if let Some(e) = logged.event {
        summary.insert("trigger_time_s".into(), (e.t_us as f64 / 1e6).into());
        let name = links
            .iter()
            .find(|l| l.id == e.sensor)
            .map_or(String::new(), |l| l.name.clone());
        summary.insert("trigger_sensor".into(), name.into());
        summary.insert("pre_trigger_complete".into(), logged.pre_complete.into());
        let first = logged.recorded.first().map_or(e.t_us, |x| x.timestamp_us());
        summary.insert(
            "recorded_pre_trigger_s".into(),
            ((e.t_us - first.min(e.t_us)) as f64 / 1e6).into(),
        );
        if logged.overwritten > 0 {
            summary.insert("pre_trigger_overwritten".into(), logged.overwritten.into());
        }
    }
    summary
}
