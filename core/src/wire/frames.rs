//! The frame types of an instrument stream (see `docs/wire-format.md` for their bytes).
//!
//! Every field is an integer, an `f32`, a bounded string or a bounded vector: no field depends on
//! [`crate::Real`], so a frame encodes to the same bytes in the f32 and the f64 build (the
//! firmware is f32). Fields are never reordered; new frame types and sensor kinds are only ever
//! appended, and any other change bumps [`FORMAT_VERSION`].

use serde::{Deserialize, Serialize};

/// Version of the stream format, the first field of [`StreamHeader`].
pub const FORMAT_VERSION: u16 = 1;
/// Most tracked targets in one [`CameraFrame`].
pub const MAX_TARGETS: usize = 8;
/// Most sensors whose counts one [`EndOfStream`] carries.
pub const MAX_SENSORS: usize = 32;
/// Capacity of a sensor name in bytes (UTF-8).
pub const NAME_LEN: usize = 24;
/// Capacity of a unit string in bytes (UTF-8).
pub const UNIT_LEN: usize = 8;

/// Most channels one [`EventReport`] carries: ten channels of 25 bytes at most each, with the
/// report's other fields (62 bytes at most) and the CRC, fill 316 of the 320 bytes of
/// [`crate::wire::MAX_PAYLOAD`].
pub const MAX_REPORT_CHANNELS: usize = 10;

/// Bounded sensor name.
pub type Name = heapless::String<NAME_LEN>;
/// Bounded unit string.
pub type Unit = heapless::String<UNIT_LEN>;
/// The target observations of a [`CameraFrame`].
pub type Targets = heapless::Vec<TargetObs, MAX_TARGETS>;
/// The per-sensor counts of an [`EndOfStream`].
pub type Counts = heapless::Vec<SensorCount, MAX_SENSORS>;
/// The per-channel results of an [`EventReport`].
pub type ChannelReports = heapless::Vec<ChannelReport, MAX_REPORT_CHANNELS>;

/// Flag bits of a [`Sample`].
pub mod sample_flags {
    /// The ADC saturated: the raw value is the ADC's minimum or maximum code.
    pub const CLIPPED: u8 = 0x01;
    /// The reading exceeds the sensor's rated capacity (still within the ADC range).
    pub const OVER_CAPACITY: u8 = 0x02;
    /// No valid reading (laser out of range / no return); the raw value is 0.
    pub const DROPOUT: u8 = 0x04;
}

/// Flag bits of a [`TargetObs`].
pub mod target_flags {
    /// The centroid (or the target at some instant of the exposure) lies outside the image.
    pub const OUT_OF_FRAME: u8 = 0x01;
    /// An occluder hid the target at some instant of the exposure.
    pub const OCCLUDED: u8 = 0x02;
    /// The target was behind the camera at some instant of the exposure (coordinates invalid).
    pub const BEHIND: u8 = 0x04;
}

/// One frame of a stream. The variant index is the frame type on the wire.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Frame {
    /// Type 0: starts a stream.
    Header(StreamHeader),
    /// Type 1: describes one sensor; `sensor_count` of them follow the header.
    Sensor(SensorInfo),
    /// Type 2: one sample of a scalar instrument (tension link, load cell, laser).
    Sample(Sample),
    /// Type 3: one camera frame's target tracks.
    Camera(CameraFrame),
    /// Type 4: the data logger triggered.
    Trigger(TriggerEvent),
    /// Type 5: ends a stream.
    End(EndOfStream),
    /// Type 6: a monitoring unit's report of one impact event (sent by the unit back to the
    /// host, not by the instruments; see [`crate::monitor`]).
    Event(EventReport),
}

/// Start of a stream.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct StreamHeader {
    /// [`FORMAT_VERSION`] of the writer.
    pub version: u16,
    /// Digest of the scenario (model and parameters) that produced the stream.
    pub scenario_digest: u64,
    /// Seed of the sensor noise.
    pub seed: u64,
    /// Number of [`SensorInfo`] frames that follow.
    pub sensor_count: u16,
}

/// What kind of instrument a sensor is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum SensorKind {
    /// Strain-gauge tension link between two rings (force, N).
    TensionLink,
    /// Load cell (force, N).
    LoadCell,
    /// Laser distance sensor (distance, m).
    Laser,
    /// High-speed camera (pixel tracks).
    Camera,
}

/// Linear calibration from raw counts to engineering units: `value = gain · raw + offset`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Calibration {
    /// Engineering units per count.
    pub gain: f32,
    /// Engineering value at zero counts.
    pub offset: f32,
}

impl Calibration {
    /// The engineering value of `raw`, in f64 whatever the build (the host's precision).
    pub fn apply(&self, raw: i32) -> f64 {
        self.gain as f64 * raw as f64 + self.offset as f64
    }
}

/// Intrinsics and pose of a camera.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct CameraInfo {
    /// Image width in px.
    pub width: u16,
    /// Image height in px.
    pub height: u16,
    /// Focal length along u in px.
    pub fx: f32,
    /// Focal length along v in px.
    pub fy: f32,
    /// Principal point u in px (pixel centres at integer coordinates).
    pub cx: f32,
    /// Principal point v in px.
    pub cy: f32,
    /// Sub-pixel divisions: target coordinates are in units of `1 / subpixel` px.
    pub subpixel: u16,
    /// Exposure time in µs.
    pub exposure_us: u32,
    /// Number of tracked targets in every frame.
    pub targets: u8,
    /// Camera centre in world coordinates, m.
    pub position: [f32; 3],
    /// Orientation (x, y, z, w): rotates camera axes (x right, y down, z optical axis) into the
    /// world.
    pub orientation: [f32; 4],
}

/// Describes one sensor of the stream.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SensorInfo {
    /// The id that its samples carry.
    pub id: u16,
    /// Its kind.
    pub kind: SensorKind,
    /// Its name (e.g. `TL01`).
    pub name: Name,
    /// Engineering unit of the calibrated value (`N`, `m`, `px`).
    pub unit: Unit,
    /// Sample (frame) rate in Hz.
    pub rate_hz: u32,
    /// Raw counts to engineering units (for a camera: px per sub-pixel unit, offset 0).
    pub calibration: Calibration,
    /// Rated capacity / full scale in engineering units (camera: 0).
    pub capacity: f32,
    /// Camera intrinsics and pose (cameras only).
    pub camera: Option<CameraInfo>,
}

/// One sample of a scalar instrument.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Sample {
    /// Sensor id.
    pub sensor: u16,
    /// Samples of this sensor before this one.
    pub counter: u32,
    /// Sample instant in µs of simulated time.
    pub t_us: u64,
    /// ADC counts.
    pub raw: i32,
    /// [`sample_flags`] bits.
    pub flags: u8,
}

/// The observation of one target in one camera frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TargetObs {
    /// Column of the centroid in `1 / subpixel` px.
    pub u: i32,
    /// Row of the centroid in `1 / subpixel` px.
    pub v: i32,
    /// [`target_flags`] bits.
    pub flags: u8,
}

/// The target tracks of one camera frame.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct CameraFrame {
    /// Camera (sensor) id.
    pub camera: u16,
    /// Frames of this camera before this one.
    pub counter: u32,
    /// Start of the exposure in µs of simulated time.
    pub t_us: u64,
    /// One observation per target, in the camera's target order.
    pub targets: Targets,
}

/// The data logger's trigger fired.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TriggerEvent {
    /// The sensor whose value crossed the threshold.
    pub sensor: u16,
    /// Timestamp of the sample that crossed it, µs.
    pub t_us: u64,
}

/// How many samples one sensor sent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SensorCount {
    /// Sensor id.
    pub sensor: u16,
    /// Samples (frames) it sent.
    pub count: u32,
}

/// End of a stream.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct EndOfStream {
    /// Samples or frames sent per sensor.
    pub counts: Counts,
    /// Digest of the final simulation state.
    pub state_digest: u64,
}

/// One force channel's results in an [`EventReport`] (engineering units of the channel, N for
/// tension links and load cells).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ChannelReport {
    /// Sensor id.
    pub sensor: u16,
    /// Baseline (the quiet level, tracked until the event started, then frozen).
    pub baseline: f32,
    /// Baseline drift when the event started (or at the end of the stream), units per s.
    pub drift_per_s: f32,
    /// Largest calibrated value of the stream (absolute, the baseline not subtracted).
    pub peak: f32,
    /// Timestamp of that sample, µs (saturates at `u32::MAX`, 71.6 minutes).
    pub peak_t_us: u32,
    /// Samples flagged `CLIPPED` or `OVER_CAPACITY`.
    pub saturated: u32,
}

/// What a monitoring unit received: its frame decoder's counts and its receive queue's losses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct RxCounts {
    /// Frames decoded.
    pub frames: u32,
    /// Frames with invalid COBS.
    pub cobs: u32,
    /// Frames with a bad CRC.
    pub crc: u32,
    /// Frames with a good CRC that did not deserialise.
    pub postcard: u32,
    /// Overlong frames.
    pub overlong: u32,
    /// Bytes lost because the receive queue was full.
    pub queue_overflow: u32,
}

/// A monitoring unit's report of one impact event.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct EventReport {
    /// An onset was detected (if false, `onset_us`, `onset_sensor`, `end_us` and `duration_us`
    /// are 0 and `ended` is false).
    pub triggered: bool,
    /// Onset: the earliest channel onset, µs of stream time.
    pub onset_us: u64,
    /// The channel of that onset.
    pub onset_sensor: u16,
    /// The event ended inside the stream (every channel quiet for the hold time).
    pub ended: bool,
    /// End of the event (the last loud sample), or the last sample if it did not end, µs.
    pub end_us: u64,
    /// `end_us − onset_us` (saturates at `u32::MAX`).
    pub duration_us: u32,
    /// Per force channel, in the order their `Sensor` frames arrived.
    pub channels: ChannelReports,
    /// Receive counts of the unit.
    pub rx: RxCounts,
}
