//! Hardware-in-the-loop host side: plays a simulation's instrument stream into a byte link at
//! its real rates (or faster on a virtual clock), through a seeded fault injector, and collects
//! what the firmware at the other end sends back.
//!
//! ```text
//! instruments.bin ─▶ schedule ─▶ pacer ─▶ faults ─▶ link ─▶ firmware (QEMU UART)
//!                                                    ◀── replies (frames) ──┘
//! ```
//!
//! * [`schedule`]: stream → slots of encoded frames with their due instants (sensor filter).
//! * [`pacer`]: writes slots at real time, a speed factor or as fast as possible; lateness.
//! * [`faults`]: seeded drops, corruption, bit flips, bursts and delays, and the exact count
//!   of bad frames a receiver will see.
//! * [`link`]: stdout, TCP client or server, Unix socket, pseudo-terminal; a reply reader.
//! * [`live`] and [`live_play`]: the same for a simulation that is running: frames handed over
//!   as they are computed, slots written when due on the wall clock or a virtual clock
//!   (simulated time), and whether the simulation fell behind.
//!
//! `docs/hil.md` describes the pipeline and the `ringnet hil` command built on this crate.

pub mod faults;
pub mod link;
pub mod live;
pub mod live_play;
pub mod pacer;
pub mod schedule;

pub use faults::{account, Accounting, FaultConfig, FaultStats, Injector};
pub use link::{open, Link, LinkSpec, OpenOptions, Received, Replies};
pub use live::{Handoff, LiveSchedule, LiveStream, ReadySlot};
pub use live_play::{play_live, LiveClock, LiveReport, RealtimePriority, VirtualClock};
pub use pacer::{play, Clock, LatenessStats, PlayOptions, PlayReport, Speed, WallClock};
pub use schedule::{sampled_peaks, Schedule, SensorFilter, Slot, Slotter};
