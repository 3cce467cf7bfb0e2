//! What an experiment run hands to the output writers: tables, a summary, plot
//! specifications and geometry frames. Experiments fill it; `output` writes it.

use serde_json::{Map, Value};

/// A table of numbers written as `<name>.csv` (first column is usually `time_s`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// File stem, e.g. `timeseries` or `force_displacement`.
    pub name: String,
    /// Column names with units, e.g. `time_s`, `force_n`.
    pub columns: Vec<String>,
    /// Rows, each as long as `columns`.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// An empty table with the given columns.
    pub fn new(name: &str, columns: &[&str]) -> Self {
        Table {
            name: name.to_string(),
            columns: columns.iter().map(|c| c.to_string()).collect(),
            rows: Vec::new(),
        }
    }
    /// Appends a row (must match the column count).
    pub fn push(&mut self, row: Vec<f64>) {
        debug_assert_eq!(row.len(), self.columns.len());
        self.rows.push(row);
    }
    /// Index of a column.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }
}

/// One curve of a plot: `y` column against `x` column of table `table`.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// Table name.
    pub table: String,
    /// X column.
    pub x: String,
    /// Y column.
    pub y: String,
    /// Legend label.
    pub label: String,
    /// Lower and upper columns of a shaded band around the curve, if any.
    pub band: Option<(String, String)>,
}

/// A PNG line plot to draw from tables.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotSpec {
    /// File name, e.g. `transducer_forces.png`.
    pub file: String,
    /// Title.
    pub title: String,
    /// X axis label with unit.
    pub x_label: String,
    /// Y axis label with unit.
    pub y_label: String,
    /// Curves.
    pub curves: Vec<Curve>,
}

/// A line segment of a [`SegmentPicture`]: its ends in the picture's plane and the value it
/// is coloured by.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    /// One end, (horizontal, vertical), m.
    pub a: (f64, f64),
    /// The other end, m.
    pub b: (f64, f64),
    /// The value it is coloured by (e.g. a wire's tension, N).
    pub value: f64,
}

/// A PNG picture of line segments (the wires of a panel, say) coloured by a value on a
/// colour scale from 0 to the largest value, with a colour bar; equal scales on both axes.
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentPicture {
    /// File name, e.g. `wire_tensions.png`.
    pub file: String,
    /// Title.
    pub title: String,
    /// Horizontal axis label with unit.
    pub x_label: String,
    /// Vertical axis label with unit.
    pub y_label: String,
    /// Draw the horizontal axis growing to the left (a view that looks along an axis whose
    /// right-handed frame puts the horizontal coordinate that way).
    pub x_leftwards: bool,
    /// The colour bar's label with unit, e.g. `tension (kN)`.
    pub value_label: String,
    /// The factor from the segments' values to the colour bar's unit (1e-3 for N → kN).
    pub value_scale: f64,
    /// The segments.
    pub segments: Vec<Segment>,
    /// Circles drawn as outlines: (centre horizontal, centre vertical, radius), m.
    pub circles: Vec<(f64, f64, f64)>,
}

/// One polyline body (net, rope, boulder) at one instant, for ParaView.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PolyBody {
    /// Body name (file stem part), e.g. `net`.
    pub name: String,
    /// Points, m.
    pub points: Vec<[f64; 3]>,
    /// Line cells as point-index pairs (bonds); empty for a point cloud.
    pub lines: Vec<[u32; 2]>,
    /// Per-point scalar arrays, e.g. `radius_m`, `speed_mps`.
    pub point_data: Vec<(String, Vec<f64>)>,
    /// Per-line scalar arrays, e.g. `axial_force_n`.
    pub cell_data: Vec<(String, Vec<f64>)>,
}

/// The bodies at one output instant.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
    /// Simulated time, s.
    pub time_s: f64,
    /// Bodies.
    pub bodies: Vec<PolyBody>,
}

/// Everything a run produced.
#[derive(Clone, Debug, Default)]
pub struct RunOutput {
    /// CSV tables.
    pub tables: Vec<Table>,
    /// `summary.json` fields (the writer adds `complete`, `wall_s` and the scenario echo).
    pub summary: Map<String, Value>,
    /// Plots to draw.
    pub plots: Vec<PlotSpec>,
    /// Segment pictures to draw (written with the plots).
    pub pictures: Vec<SegmentPicture>,
    /// ParaView frames.
    pub frames: Vec<Frame>,
    /// The run was stopped early (Ctrl-C): outputs are marked incomplete.
    pub interrupted: bool,
    /// Instrument streams and tables, if the experiment has instruments.
    pub recording: Option<Recording>,
}

/// The true physical quantities at one solver step, for the instrument emulation.
#[derive(Clone, Debug)]
pub struct GroundTruth<'a> {
    /// Simulated time since the boulder's release, s.
    pub time_s: f64,
    /// Each transducer's true link force (magnitude of the resultant of the normal contact
    /// forces between its two rings), `(id, force_n)`.
    pub transducers: &'a [(u32, f64)],
    /// Boulder centre, m.
    pub boulder: [f64; 3],
    /// Boulder radius, m.
    pub boulder_radius: f64,
    /// Tracked net points (node positions), m.
    pub net_points: &'a [[f64; 3]],
    /// Total contact force of the barrier on the boulder, N.
    pub impact_force_n: f64,
}

/// The rig geometry instruments are placed against.
#[derive(Clone, Debug)]
pub struct RigGeometry {
    /// Centre of the barrier (net) at rest, m.
    pub barrier_centre: [f64; 3],
    /// Down the flume, unit.
    pub downslope: [f64; 3],
    /// Up the barrier, unit.
    pub up: [f64; 3],
    /// Scenario digest (for the stream header).
    pub digest: u64,
}

/// What the instruments recorded: stream frames and per-instrument tables.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    /// Stream files to write under `<out>/streams/`: (file name, encoded bytes).
    pub streams: Vec<(String, Vec<u8>)>,
    /// Tables to write under `<out>/streams/` as CSV (measured and ground truth).
    pub tables: Vec<Table>,
    /// Summary fields (e.g. measured peaks, tracking errors).
    pub summary: Map<String, Value>,
}

/// How a run reports progress and learns it should stop.
pub struct Control<'a> {
    /// Called now and then with (simulated time, planned end time), s.
    pub progress: &'a mut dyn FnMut(f64, f64),
    /// Set when the user asked to stop (Ctrl-C); the run returns what it has.
    pub cancel: &'a std::sync::atomic::AtomicBool,
    /// Threads for the step stages (the bits do not depend on it).
    pub executor: &'a crate::parallel::Pool,
    /// Where the instrument stream goes live as it is recorded (`ringnet hil --live`); an
    /// experiment that records instruments takes it, the others leave it.
    pub live: Option<crate::instruments::LiveTap>,
}

impl Control<'_> {
    /// True if the run should stop now.
    pub fn cancelled(&self) -> bool {
        self.cancel.load(std::sync::atomic::Ordering::Relaxed)
    }
}
