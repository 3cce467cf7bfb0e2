//! The instruments of the rockfall barrier test (SPEC §4–§5), emulated on the solver's ground
//! truth: tension-link transducers, a front and a side high-speed camera, and the data
//! logger's trigger with its pre-trigger buffer; then the post-processing an experimenter does
//! with the camera tracks alone (boulder speed, net elongation), compared with the truth.
//!
//! ```ignore
//! let settings = scenario.instruments.clone().unwrap_or_default();
//! let mut rec = Recorder::new(&settings, &rig, &transducer_ids)?;
//! for each solver step { rec.step(&truth)?; }
//! out.recording = Some(rec.finish()?);
//! ```
//!
//! [`Recorder::step`] feeds every instrument the true values of one solver step (the core
//! models in `ringnet_core::sensors` sample at their own instants `k / rate`) and passes what
//! they emit, with the ground truth at the same instants, to the data logger: zeroing (tare)
//! of the transducers, the trigger with its pre-trigger ring buffer, and the recorded window
//! as one stream in the wire format (`instruments.bin`: header, sensor descriptions, samples,
//! camera frames, the trigger event, end of stream), each frame encoded as soon as it is final
//! (and handed to a [`LiveTap`] for `ringnet hil --live`). [`Recorder::finish`] ends the
//! stream and adds CSV tables of measured values beside the truth and the tracking results.
//! The logger sees the items in the order they were produced, exactly as a live logger would.
//! `docs/instruments.md` documents the models, their defaults and the errors measured.
//!
//! This module owns the stream file's name; [`settings`] the `[instruments]` table,
//! [`recorder`] the instruments run on the solver's steps, [`logger`] the logger and the
//! stream, [`tables`] the CSV tables of measured values beside the truth, [`tracking`] what
//! is got from the camera tracks alone.

mod logger;
mod recorder;
mod settings;
mod tables;
mod tracking;

pub use logger::LiveTap;
pub use recorder::Recorder;
pub use settings::*;

/// Name of the stream file in [`crate::record::Recording::streams`] (written as `<out>/streams/instruments.bin`).
pub const STREAM_FILE: &str = "instruments.bin";
