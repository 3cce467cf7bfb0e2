//! The rockfall time series (`timeseries.csv`) and the ParaView frames: their columns, and
//! their instants on the output grid `m · run.output_interval_s` since the release (m = 1,
//! 2, …), the grid the instruments sample on (`docs/instruments.md`, section 2), so that a
//! row, a frame and a stream sample of the same instant carry the same time.
//!
//! A row is the state at its instant, linear between the two solver steps around it (as the
//! instruments interpolate), except `impact_force_n` and the transducer columns, which are
//! means over the solver steps of the output interval before the instant, and
//! `bonds_broken`, the count at the first step at or after it. A frame is the solver step
//! nearest its instant (at most half a step away), stamped with the instant.

use super::frames::frame;
use super::probe::{Probe, Reading};
use crate::record::{Frame, Table};
use ringnet_core::model::flume::RockfallLayout;
use ringnet_core::{Node, World};

/// The instants `m · interval` (m = 0, 1, …), computed as `m / rate` where the rate is a
/// whole number per second (1 ms: `m / 1000`, which prints as the decimal it means).
#[derive(Clone, Copy, Debug)]
pub(super) struct Grid {
    interval: f64,
    whole_rate: Option<f64>,
}

impl Grid {
    pub(super) fn new(interval: f64) -> Self {
        let rate = 1.0 / interval;
        let whole = rate.round();
        Grid {
            interval,
            whole_rate: (whole >= 1.0 && (rate - whole).abs() <= 1e-9 * whole).then_some(whole),
        }
    }

    /// Instant `m`, s since the release.
    pub(super) fn instant(&self, m: u64) -> f64 {
        match self.whole_rate {
            Some(rate) => m as f64 / rate,
            None => m as f64 * self.interval,
        }
    }

    /// The index of the first instant after `t`.
    fn first_after(&self, t: f64) -> u64 {
        let mut m = (t / self.interval).floor().max(0.0) as u64;
        while self.instant(m) <= t {
            m += 1;
        }
        m
    }
}

/// The values of a row taken from one solver step: the boulder (7), the elongation, then the
/// energies (6) and the bonds broken.
const BEFORE_MEANS: usize = 8;

fn step_values(b: &Node, r: &Reading, world: &World<'_>) -> Vec<f64> {
    let e = world.energy();
    vec![
        b.pos.x,
        b.pos.y,
        b.pos.z,
        b.vel.x,
        b.vel.y,
        b.vel.z,
        b.vel.length(),
        r.elongation,
        e.kinetic,
        e.bond_strain,
        e.contact_strain,
        e.gravitational,
        e.dissipated(),
        e.balance(),
        world.bonds_broken() as f64,
    ]
}

/// The last solver step before the next instant.
struct Before {
    t: f64,
    values: Vec<f64>,
    /// Its frame, if the next instant takes one.
    frame: Option<Frame>,
}

/// The time series and the frames being taken, fed every solver step.
pub(super) struct Series {
    pub(super) table: Table,
    pub(super) frames: Vec<Frame>,
    grid: Grid,
    dt: f64,
    /// Index of the next instant.
    next: u64,
    /// A frame every `frame_rows` instants (absent: no frames).
    frame_rows: Option<u64>,
    before: Option<Before>,
    /// Sums of the impact force and the readings over the steps since the last instant.
    sums: Vec<f64>,
    count: u64,
    means: Vec<f64>,
}

impl Series {
    /// A series on the grid of `output_interval_s` from the first instant after `t_start`
    /// (s since the release), at a step of `dt`; frames every `frame_interval_s` rounded to a
    /// whole number of output intervals.
    pub(super) fn new(
        probe: &Probe,
        output_interval_s: f64,
        frame_interval_s: Option<f64>,
        dt: f64,
        t_start: f64,
    ) -> Self {
        let columns = series_columns(probe);
        let column_refs: Vec<&str> = columns.iter().map(|c| c.as_str()).collect();
        let grid = Grid::new(output_interval_s);
        let n_means = 1 + probe.transducers.len();
        Series {
            table: Table::new("timeseries", &column_refs),
            frames: Vec::new(),
            grid,
            dt,
            next: grid.first_after(t_start),
            frame_rows: frame_interval_s.map(|f| (f / output_interval_s).round().max(1.0) as u64),
            before: None,
            sums: vec![0.0; n_means],
            count: 0,
            means: vec![0.0; n_means],
        }
    }

    fn takes_frame(&self, m: u64) -> bool {
        self.frame_rows.is_some_and(|k| m.is_multiple_of(k))
    }

    /// Takes the step at `t` s since the release: writes the rows (and frames) of the instants
    /// it reached, then adds it to the next interval's means.
    pub(super) fn step(
        &mut self,
        t: f64,
        world: &World<'_>,
        layout: &RockfallLayout,
        b: &Node,
        r: &Reading,
    ) {
        while t >= self.grid.instant(self.next) {
            let tm = self.grid.instant(self.next);
            if self.count > 0 {
                for (mean, sum) in self.means.iter_mut().zip(&self.sums) {
                    *mean = sum / self.count as f64;
                }
            }
            self.sums.iter_mut().for_each(|s| *s = 0.0);
            self.count = 0;
            // The first instant after the hand-over has no step before it in this phase: no
            // row.
            if let Some(before) = self.before.as_ref().filter(|x| x.t < tm) {
                let now = step_values(b, r, world);
                let w = (tm - before.t) / (t - before.t);
                let lerp: Vec<f64> = before
                    .values
                    .iter()
                    .zip(&now)
                    .map(|(a, c)| a + (c - a) * w)
                    .collect();
                let mut row = Vec::with_capacity(self.table.columns.len());
                row.push(tm);
                row.extend(&lerp[..BEFORE_MEANS]);
                row.extend(&self.means);
                row.extend(&lerp[BEFORE_MEANS..now.len() - 1]);
                row.push(now[now.len() - 1]);
                self.table.push(row);
                if self.takes_frame(self.next) {
                    let mut f = match &before.frame {
                        Some(f) if tm - before.t < t - tm => f.clone(),
                        _ => frame(world, layout, t),
                    };
                    f.time_s = tm;
                    self.frames.push(f);
                }
            }
            self.next += 1;
        }
        for (sum, v) in self
            .sums
            .iter_mut()
            .zip(std::iter::once(r.impact_force).chain(r.transducers.iter().copied()))
        {
            *sum += v;
        }
        self.count += 1;
        let tm = self.grid.instant(self.next);
        if t + 1.5 * self.dt >= tm {
            self.before = Some(Before {
                t,
                values: step_values(b, r, world),
                frame: self.takes_frame(self.next).then(|| frame(world, layout, t)),
            });
        }
    }
}

/// The columns of the `timeseries` table.
fn series_columns(probe: &Probe) -> Vec<String> {
    let mut cols: Vec<String> = [
        "time_s",
        "boulder_x_m",
        "boulder_y_m",
        "boulder_z_m",
        "boulder_vx_mps",
        "boulder_vy_mps",
        "boulder_vz_mps",
        "boulder_speed_mps",
        "net_elongation_m",
        "impact_force_n",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for (id, _, _) in &probe.transducers {
        cols.push(format!("transducer_{id}_n"));
    }
    for c in [
        "kinetic_j",
        "bond_strain_j",
        "contact_strain_j",
        "gravitational_j",
        "dissipated_j",
        "energy_balance_j",
        "bonds_broken",
    ] {
        cols.push(c.to_string());
    }
    cols
}

#[cfg(test)]
mod tests {
    use super::Grid;

    /// A 1 ms grid is the decimals it means (`m / 1000`), not `m · 0.001`; another interval
    /// is `m · interval`.
    #[test]
    fn a_whole_rate_grid_prints_as_decimals() {
        let g = Grid::new(1e-3);
        assert_eq!(format!("{:?}", g.instant(1811)), "1.811");
        assert_eq!(format!("{:?}", g.instant(3)), "0.003");
        assert_eq!(g.first_after(1.811), 1812);
        assert_eq!(g.first_after(1.8109), 1811);
        let odd = Grid::new(3e-3);
        assert_eq!(odd.instant(2), 2.0 * 3e-3);
    }
}
