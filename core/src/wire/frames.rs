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

/// Bounded sensor name.
pub type Name = heapless::String<NAME_LEN>;
/// Bounded unit string.
pub type Unit = heapless::String<UNIT_LEN>;
/// The target observations of a [`CameraFrame`].
pub type Targets = heapless::Vec<TargetObs, MAX_TARGETS>;
/// The per-sensor counts of an [`EndOfStream`].
pub type Counts = heapless::Vec<SensorCount, MAX_SENSORS>;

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
