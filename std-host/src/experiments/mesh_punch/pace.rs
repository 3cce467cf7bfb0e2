//! The platter's speed: at constant speed, the start-up ramp then the push speed; paced
//! (`pace_kinetic_ratio > 0`), the ramp to the slowest speed (or to the approach speed, held
//! until `approach_m` of travel), then a speed steered at every output row towards the speed
//! at which the kinetic energy over the work would be the target, by at most [`STEER_RISE`]
//! up or [`STEER_FALL`] down a row, between `min_push_speed_mps` and `push_speed_mps`.
//! The kinetic energy of a slow push goes as the square of its speed (the panel is carried
//! with the platter; the local damping takes the vibration), so the factor is the square root
//! of the target over the present ratio.
//!
//! Before the quasi-static check's window (the first [`super::CHECK_FROM`] of the travel,
//! where the slack panel is picked up and the work is near zero) the target is looser: the
//! square of [`PRE_WINDOW_LEAD`] of the window's start over the travel times the set ratio,
//! at most [`PRE_WINDOW_MAX`] times it. The kinetic energy there is not checked, but the
//! push must reach the window with the panel at the set share: the target meets it a little
//! before the window, since a panel that was carried faster coasts on (the local damping
//! takes only unbalanced force) and its energy needs the last centimetre to fall. The cap
//! keeps the early push slow, so that it does not load the panel dynamically: uncapped, the
//! first 5 cm went at up to 67 mm/s and the force at 5 cm was 2.3 times the slow push's.
use crate::experiments::core_err;
use anyhow::Result;
use ringnet_core::model::punch::{platter_speed, ramp_time, PunchParams};
use ringnet_core::{Motion, World};

/// Speed levels of the start-up ramp (each change re-prepares the model).
const RAMP_LEVELS: i64 = 20;
/// The most a paced speed rises from one output row to the next, as a factor: gently, since
/// every change of speed excites the slack panel's slow modes.
const STEER_RISE: f64 = 1.1;
/// The most a paced speed falls from one output row to the next, as a divisor: faster than
/// it rises, to meet a burst of kinetic energy (a wire slipping over the platter, the slack
/// panel going taut) at once.
const STEER_FALL: f64 = 1.3;
/// Before the check's window the target is at most this many times the set one.
const PRE_WINDOW_MAX: f64 = 10.0;
/// The loose target meets the set one at this share of the window's start.
const PRE_WINDOW_LEAD: f64 = 0.8;
/// A paced speed is set on the platter when it moved by this share from the speed set last.
const RESET_SHARE: f64 = 0.02;

/// The platter's speed control.
pub(super) struct Pace {
    /// The ramp's level set last (−1 before the first; [`RAMP_LEVELS`] once it is over).
    level: i64,
    /// The paced speed, m/s.
    speed: f64,
    /// The speed last set on the platter, m/s.
    pub set: f64,
}

impl Pace {
    pub(super) fn new(p: &PunchParams) -> Self {
        Pace {
            level: -1,
            speed: p.ramp_speed(),
            set: 0.0,
        }
    }

    /// Steers a paced push's speed from an output row's kinetic energy and work at travel
    /// `x`, m (no-op at constant speed and in the ramp).
    pub(super) fn steer(&mut self, p: &PunchParams, kinetic: f64, work: f64, x: f64) {
        if !p.paced() || self.level < RAMP_LEVELS || (p.approaches() && x < p.approach_m) {
            return;
        }
        let settled = PRE_WINDOW_LEAD * super::CHECK_FROM * p.push_m;
        let target = if x > 0.0 && x < settled {
            p.pace_kinetic_ratio * (settled / x).powi(2).min(PRE_WINDOW_MAX)
        } else {
            p.pace_kinetic_ratio
        };
        let factor = if work > 0.0 && kinetic > 0.0 {
            (target * work / kinetic)
                .sqrt()
                .clamp(1.0 / STEER_FALL, STEER_RISE)
        } else if work > 0.0 {
            STEER_RISE
        } else {
            1.0 / STEER_FALL
        };
        self.speed = (self.speed * factor).clamp(p.min_push_speed_mps, p.push_speed_mps);
    }

    /// Sets the platter's speed for the present time if it changed: the ramp in
    /// [`RAMP_LEVELS`] levels, each at the ramp's speed at the middle of its interval, then
    /// the push speed or the paced one.
    pub(super) fn set_speed(
        &mut self,
        world: &mut World<'_>,
        p: &PunchParams,
        platter: usize,
    ) -> Result<()> {
        let t = world.time();
        let tr = ramp_time(p);
        let now = if t >= tr {
            RAMP_LEVELS
        } else {
            (RAMP_LEVELS as f64 * t / tr) as i64
        };
        let v = if now < RAMP_LEVELS {
            if now == self.level {
                return Ok(());
            }
            platter_speed(p, (now as f64 + 0.5) / RAMP_LEVELS as f64 * tr)
        } else if !p.paced() {
            if self.level == RAMP_LEVELS {
                return Ok(());
            }
            p.push_speed_mps
        } else {
            if self.level == RAMP_LEVELS && (self.speed / self.set - 1.0).abs() < RESET_SHARE {
                return Ok(());
            }
            self.speed
        };
        self.level = now;
        self.set = v;
        world
            .edit_node(platter, |n| {
                n.motion = Motion::Prescribed {
                    velocity: [v, 0.0, 0.0],
                    angular_velocity: [0.0; 3],
                }
            })
            .map_err(core_err)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A paced push past its ramp, at 10 mm/s.
    fn paced() -> (PunchParams, Pace) {
        let p = PunchParams {
            pace_kinetic_ratio: 0.005,
            min_push_speed_mps: 0.001,
            push_speed_mps: 0.1,
            ..PunchParams::default()
        };
        let mut pace = Pace::new(&p);
        pace.level = RAMP_LEVELS;
        pace.speed = 0.01;
        (p, pace)
    }

    /// At the target ratio the speed holds in the check's window and from 0.8 of its start;
    /// before that the target is (0.8 · window / x)² times larger (2.56 times at half the
    /// window's start: at the set ratio the speed rises, by the steer's 10 % at most; at 2.56
    /// times it it holds), 10 times at most (at a tenth of the window's start: at 1.25 times
    /// the set ratio the speed rises; at 20 times it falls; at 10 times it holds); at four
    /// times the target it falls by the steer's 1.3 at most.
    #[test]
    fn the_target_is_looser_before_the_check_window_only() {
        let window = super::super::CHECK_FROM * PunchParams::default().push_m;
        let (up, down) = (0.01 * STEER_RISE, 0.01 / STEER_FALL);
        for (x, kinetic, want) in [
            (window, 0.005, 0.01),
            (2.0 * window, 0.005, 0.01),
            (0.8 * window, 0.005, 0.01),
            (0.5 * window, 0.005, up),
            (0.5 * window, 0.0128, 0.01),
            (0.1 * window, 0.00625, up),
            (0.1 * window, 0.1, down),
            (0.1 * window, 0.05, 0.01),
            (window, 0.02, down),
        ] {
            let (p, mut pace) = paced();
            pace.steer(&p, kinetic, 1.0, x);
            assert!(
                (pace.speed - want).abs() < 1e-12,
                "x = {x}, KE = {kinetic}: {} m/s, want {want}",
                pace.speed
            );
        }
    }

    /// With an approach the ramp leads to the approach speed, which holds whatever the
    /// ratio until the approach's end; from there the pacer steers (down, at ten times the
    /// target).
    #[test]
    fn the_approach_holds_its_speed_then_the_pacer_steers() {
        let (mut p, _) = paced();
        p.approach_speed_mps = 0.005;
        p.approach_m = 0.02;
        assert_eq!(p.ramp_speed(), 0.005);
        let mut pace = Pace::new(&p);
        pace.level = RAMP_LEVELS;
        for x in [0.001, 0.01, 0.0199] {
            pace.steer(&p, 0.05, 1.0, x);
            assert_eq!(pace.speed, 0.005, "x = {x}");
        }
        pace.steer(&p, 0.05, 1.0, 0.03);
        assert!(
            (pace.speed - 0.005 / STEER_FALL).abs() < 1e-12,
            "{}",
            pace.speed
        );
        p.approach_speed_mps = 0.0;
        assert_eq!(p.ramp_speed(), p.min_push_speed_mps);
    }
}
