//! The `[instruments]` table of a scenario: transducers, cameras, trigger and tracking, each
//! key optional with the barrier test's instruments as defaults.

use ringnet_core::sensors::{AnalogConfig, CameraConfig};
use ringnet_core::wire::MAX_TARGETS;
use ringnet_core::Vec3;
use serde::{Deserialize, Serialize};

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
