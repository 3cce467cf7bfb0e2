//! Phase 3, the impact: the full model runs on from the hand-over until
//! `procedure.after_contact_s` after the first contact. Owns the per-step tracking (first
//! contact, instrument-window and per-step peaks, elongation, rope tension, bond
//! utilisation, the energy balance); each step goes to the instruments and to the time
//! series and frames ([`super::series`]).

use super::super::peaks::WindowPeaks;
use super::super::{core_err, RunSettings, Ticker};
use super::feed::InstrumentFeed;
use super::probe::{Probe, Reading};
use super::series::Series;
use crate::record::{Control, Frame, Table};
use anyhow::Result;
use ringnet_core::model::flume::RockfallLayout;
use ringnet_core::{Energy, Node, World};
use std::time::Instant;

/// The window of the instrument peaks, s: a 1 kHz acquisition chain, a 1000 fps camera.
const INSTRUMENT_WINDOW_S: f64 = 1e-3;

/// When the impact phase writes and when it stops.
pub(super) struct Schedule<'a> {
    pub(super) run: &'a RunSettings,
    /// Time step, s.
    pub(super) dt: f64,
    /// The world's time at the boulder's release (the time base of every output), s.
    pub(super) release_time: f64,
    pub(super) after_contact_s: f64,
}

/// What the impact phase measured and wrote.
pub(super) struct Impact {
    /// The world's time of the first contact of the barrier with the boulder, s.
    pub(super) first_contact: Option<f64>,
    /// Wall clock at the first contact: the impact phase's real-time factor is timed from it.
    pub(super) contact_wall: Option<Instant>,
    /// Signal 0 is the impact force, 1..=n the transducer readings, n+1..=2n the forces the
    /// links transmit: peaks over 1 ms windows from the first contact on (what the 1 kHz
    /// transducer chain and the 1000 fps cameras see) beside per-step maxima.
    pub(super) instrument: WindowPeaks,
    /// The largest elongation after the first contact: (m, s since the contact, the
    /// boulder's vertical speed then in m/s).
    pub(super) max_elongation: (f64, f64, f64),
    /// Largest axial force of a rope bond, N.
    pub(super) peak_rope_n: f64,
    /// The ring bond nearest to breaking after first contact: (utilisation, bond, time).
    pub(super) peak_use: (f64, usize, f64),
    /// The breaking ring loop (a link ring's wire) nearest to breaking after first contact:
    /// (its tension over its break tension, loop, time).
    pub(super) peak_loop_use: (f64, usize, f64),
    pub(super) energy: EnergyWatch,
    pub(super) series: Table,
    pub(super) frames: Vec<Frame>,
    pub(super) interrupted: bool,
}

/// The energy balance's drift and the energy the contacts created, sampled every output
/// interval's worth of solver steps from the hand-over.
#[derive(Default)]
pub(super) struct EnergyWatch {
    /// The energy balance at the first output row, J.
    balance_ref: Option<f64>,
    /// The balance's largest departure from it, J.
    pub(super) drift_j: f64,
    last_contact_dissipation: Option<f64>,
    /// Energy the contacts gave back beyond what they stored: the negative increments of
    /// their dissipation between those samples, J.
    pub(super) created_rows_j: f64,
    created_ref: Option<f64>,
    /// The same by the core's count of the negative steps since the first row, J.
    pub(super) created_steps_j: f64,
}

impl EnergyWatch {
    fn observe(&mut self, e: &Energy) {
        let reference = *self.balance_ref.get_or_insert(e.balance());
        self.drift_j = self.drift_j.max((e.balance() - reference).abs());
        if let Some(last) = self.last_contact_dissipation {
            self.created_rows_j += (last - e.dissipated_contact).max(0.0);
        }
        self.last_contact_dissipation = Some(e.dissipated_contact);
        self.created_steps_j =
            e.created_contact - *self.created_ref.get_or_insert(e.created_contact);
    }
}

impl Impact {
    /// Tracks one step `since_contact` s after the first contact.
    fn after_contact(
        &mut self,
        world: &World<'_>,
        layout: &RockfallLayout,
        r: &Reading,
        since_contact: f64,
        boulder: &Node,
    ) {
        self.instrument.push(
            since_contact,
            std::iter::once(r.impact_force)
                .chain(r.transducers.iter().copied())
                .chain(r.transmitted.iter().copied()),
        );
        for i in super::ring_bonds(layout) {
            if let Some(u) = world.bond_utilisation(i) {
                if u > self.peak_use.0 {
                    self.peak_use = (u, i, since_contact);
                }
            }
        }
        for (i, l) in world.ring_loops().iter().enumerate() {
            if l.law.breaks() && !l.is_broken() {
                let u = l.tension() / l.law.max_tension();
                if u > self.peak_loop_use.0 {
                    self.peak_loop_use = (u, i, since_contact);
                }
            }
        }
        if r.elongation > self.max_elongation.0 {
            self.max_elongation = (r.elongation, since_contact, boulder.vel.z);
        }
    }
}

/// Runs the full model on from the hand-over (the world's present time) for up to
/// `run.duration_s`, and stops `after_contact_s` after the first contact.
pub(super) fn impact(
    world: &mut World<'_>,
    layout: &RockfallLayout,
    probe: &Probe,
    feed: &mut InstrumentFeed,
    s: &Schedule<'_>,
    ctl: &mut Control<'_>,
    ticker: &mut Ticker,
) -> Result<Impact> {
    let boulder = layout.boulder as usize;
    let n_tr = probe.transducers.len();
    // The energy watch samples every output interval's worth of steps from the hand-over.
    let every = (s.run.output_interval_s / s.dt).round().max(1.0) as u64;
    let t_handoff = world.time();
    let mut series = Series::new(
        probe,
        s.run.output_interval_s,
        s.run.frame_interval_s,
        s.dt,
        t_handoff - s.release_time,
    );
    let mut m = Impact {
        first_contact: None,
        contact_wall: None,
        instrument: WindowPeaks::new(1 + 2 * n_tr, INSTRUMENT_WINDOW_S, s.dt),
        max_elongation: (0.0, 0.0, 0.0),
        peak_rope_n: 0.0,
        peak_use: (0.0, 0, 0.0),
        peak_loop_use: (0.0, 0, 0.0),
        energy: EnergyWatch::default(),
        series: Table::default(),
        frames: Vec::new(),
        interrupted: false,
    };
    let rope_bonds =
        layout.rope.first_bond as usize..(layout.rope.first_bond + layout.rope.bonds) as usize;
    let mut k: u64 = 0;
    while world.time() - t_handoff < s.run.duration_s {
        world.step_with(ctl.executor).map_err(core_err)?;
        k += 1;
        let r = probe.read(world);
        let t = world.time();
        if m.first_contact.is_none() && r.impact_force > 0.0 {
            m.first_contact = Some(t);
            m.contact_wall = Some(Instant::now());
        }
        let b = world.node(boulder);
        for i in rope_bonds.clone() {
            m.peak_rope_n = m.peak_rope_n.max(world.bond_axial(i));
        }
        if let Some(t0) = m.first_contact {
            m.after_contact(world, layout, &r, t - t0, &b);
        }
        if feed.is_on() {
            let forces = probe.forces(&r);
            let points = feed.net_points(world);
            feed.push(t - s.release_time, &forces, b.pos, &points, r.impact_force)?;
        }
        if k.is_multiple_of(every) {
            m.energy.observe(&world.energy());
        }
        series.step(t - s.release_time, world, layout, &b, &r);
        if let Some(t0) = m.first_contact {
            if t - t0 > s.after_contact_s {
                break;
            }
        }
        if ticker.tick(
            ctl,
            world.time() - t_handoff,
            s.run.duration_s.min(s.after_contact_s + 0.05),
        ) {
            m.interrupted = true;
            break;
        }
    }
    m.series = series.table;
    m.frames = series.frames;
    Ok(m)
}
