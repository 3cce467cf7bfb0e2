//! The platter's speed: at constant speed, the start-up ramp then the push speed; paced
//! (`pace_kinetic_ratio > 0`), the ramp to the slowest speed, then a speed steered at every
//! output row towards the speed at which the kinetic energy over the work would be the
//! target, by at most −20 %/+25 % a row, between `min_push_speed_mps` and `push_speed_mps`.
//! The kinetic energy of a slow push goes as the square of its speed (the panel is carried
//! with the platter; the local damping takes the vibration), so the factor is the square root
//! of the target over the present ratio.
//!
//! Before the quasi-static check's window (the first [`super::CHECK_FROM`] of the travel,
//! where the slack panel is picked up and the work is near zero) the target grows as the
//! square of the window's start over the travel: the kinetic energy there is not checked,
//! but the push must reach the window with the panel at the target's share, and the target
//! meets the real one at the window's start.

use crate::experiments::core_err;
use anyhow::Result;
use ringnet_core::model::punch::{platter_speed, ramp_time, PunchParams};
use ringnet_core::{Motion, World};

/// Speed levels of the start-up ramp (each change re-prepares the model).
const RAMP_LEVELS: i64 = 20;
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
        if !p.paced() || self.level < RAMP_LEVELS {
            return;
        }
        let window = super::CHECK_FROM * p.push_m;
        let target = if x > 0.0 && x < window {
            p.pace_kinetic_ratio * (window / x).powi(2)
        } else {
            p.pace_kinetic_ratio
        };
        let factor = if work > 0.0 && kinetic > 0.0 {
            (target * work / kinetic).sqrt().clamp(0.8, 1.25)
        } else if work > 0.0 {
            1.25
        } else {
            0.8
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

    /// At the target ratio the speed holds in the check's window; before the window the
    /// target is (window / x)² times larger (4 times at half the window's start: the speed
    /// rises by the clamp's 25 %); at four times the target it halves (clamped to −20 %).
    #[test]
    fn the_target_is_looser_before_the_check_window_only() {
        let window = super::super::CHECK_FROM * PunchParams::default().push_m;
        for (x, kinetic, want) in [
            (window, 0.005, 0.01),
            (2.0 * window, 0.005, 0.01),
            (0.5 * window, 0.005, 0.0125),
            (0.5 * window, 0.02, 0.01),
            (window, 0.02, 0.008),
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
}
