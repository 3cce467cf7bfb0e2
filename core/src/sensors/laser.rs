//! Laser distance sensor (flow height in the flume, SPEC §6): the distance along its ray to a
//! surface lying at a caller-supplied height above a base plane.
//!
//! The ray is `origin + s · direction`; the surface is the plane parallel to the flume base
//! (point `base_point`, unit normal `base_normal`) at height `h` above it, `h` being supplied by
//! the caller every solver step (the flow height at the sensor's footprint; 0 without flow).
//! So `s = (h − n·(origin − base_point)) / (n·direction)`. At each sample instant the true
//! distance is interpolated linearly between solver steps, Gaussian noise is added, and the
//! result is quantised to `resolution_m`. A reading outside `[min_range_m, max_range_m]` (or a
//! ray that never meets the surface) is a dropout: raw 0 with the `DROPOUT` flag, as a
//! triangulation sensor reports "no target".

use crate::error::{Error, Result};
use crate::real::{Real, Vec3};
use crate::sensors::transducer::bounded;
use crate::sensors::{check_time, mathx, wire_f32, Rng, SampleClock};
use crate::wire::{sample_flags, Calibration, Sample, SensorInfo, SensorKind};

/// Parameters of a laser distance sensor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaserConfig {
    /// Sample rate, Hz.
    pub rate_hz: u32,
    /// Emitter position, m.
    pub origin: Vec3,
    /// Unit ray direction.
    pub direction: Vec3,
    /// A point of the base plane, m.
    pub base_point: Vec3,
    /// Unit normal of the base plane (pointing into the flow).
    pub base_normal: Vec3,
    /// Shortest measurable distance, m.
    pub min_range_m: Real,
    /// Longest measurable distance, m.
    pub max_range_m: Real,
    /// Distance noise, m rms.
    pub noise_m: Real,
    /// Resolution (one raw count), m.
    pub resolution_m: Real,
}

impl LaserConfig {
    /// A sensor `mount_height_m` above `base_point`, pointing straight down at the base
    /// (along `−base_normal`), with the defaults of a triangulation laser for the small-scale
    /// flume: 2500 Hz (SPEC §6), range 30–330 mm (the base at 250 mm is in range, the flow depth
    /// is ~12 mm), 0.05 mm rms noise, 10 µm resolution.
    pub fn over_flume(base_point: Vec3, base_normal: Vec3, mount_height_m: Real) -> Self {
        let n = base_normal.normalize();
        LaserConfig {
            rate_hz: 2500,
            origin: base_point + n * mount_height_m,
            direction: -n,
            base_point,
            base_normal: n,
            min_range_m: 0.03,
            max_range_m: 0.33,
            noise_m: 5e-5,
            resolution_m: 1e-5,
        }
    }

    /// The true distance to the surface at height `h`, or `None` if the ray misses it.
    pub fn distance(&self, h: Real) -> Option<Real> {
        let nd = self.base_normal.dot(self.direction);
        if nd.abs() < 1e-6 {
            return None;
        }
        let s = (h - self.base_normal.dot(self.origin - self.base_point)) / nd;
        (s > 0.0 && s.is_finite()).then_some(s)
    }
}

/// A laser distance sensor.
#[derive(Clone, Debug)]
pub struct Laser {
    id: u16,
    cfg: LaserConfig,
    clock: SampleClock,
    t_prev: Option<Real>,
    d_prev: Option<Real>,
    noise: Rng,
}

impl Laser {
    /// A sensor with stream id `id`; its noise is stream `id` of `seed`.
    pub fn new(id: u16, cfg: LaserConfig, seed: u64) -> Result<Self> {
        let bad = |name, value, constraint| {
            Err(Error::InvalidParameter {
                name,
                value,
                constraint,
            })
        };
        if !(cfg.resolution_m.is_finite() && cfg.resolution_m > 0.0) {
            return bad("resolution_m", cfg.resolution_m, "must be finite and > 0");
        }
        if !(cfg.min_range_m >= 0.0
            && cfg.max_range_m > cfg.min_range_m
            && cfg.max_range_m.is_finite())
        {
            return bad(
                "max_range_m",
                cfg.max_range_m,
                "must be finite and above min_range_m (which must be ≥ 0)",
            );
        }
        if cfg.max_range_m / cfg.resolution_m > i32::MAX as Real {
            return bad(
                "resolution_m",
                cfg.resolution_m,
                "must be at least max_range_m / (2^31 − 1)",
            );
        }
        if !(cfg.noise_m.is_finite() && cfg.noise_m >= 0.0) {
            return bad("noise_m", cfg.noise_m, "must be finite and ≥ 0");
        }
        Ok(Laser {
            id,
            cfg,
            clock: SampleClock::new(cfg.rate_hz)?,
            t_prev: None,
            d_prev: None,
            noise: Rng::new(seed, (id as u64) << 8),
        })
    }

    /// Advances to solver time `t_s` where the surface is `surface_height_m` above the base;
    /// calls `emit` for every sample instant in `(t_prev, t_s]`.
    pub fn update(
        &mut self,
        t_s: Real,
        surface_height_m: Real,
        mut emit: impl FnMut(Sample),
    ) -> Result<()> {
        check_time(t_s, self.t_prev)?;
        if !surface_height_m.is_finite() {
            return Err(Error::InvalidParameter {
                name: "surface_height_m",
                value: surface_height_m,
                constraint: "must be finite",
            });
        }
        let d = self.cfg.distance(surface_height_m);
        let (tp, dp) = match self.t_prev {
            None => {
                self.clock.start(t_s);
                (t_s, d)
            }
            Some(tp) => (tp, self.d_prev),
        };
        while self.clock.next_t() <= t_s {
            let tk = self.clock.next_t();
            let dk = match (dp, d) {
                (Some(a), Some(b)) if t_s > tp => Some(a + (b - a) * ((tk - tp) / (t_s - tp))),
                (_, b) => b,
            };
            emit(self.sample(dk));
            self.clock.advance();
        }
        self.t_prev = Some(t_s);
        self.d_prev = d;
        Ok(())
    }

    fn sample(&mut self, d: Option<Real>) -> Sample {
        let c = &self.cfg;
        let measured = d.map(|d| {
            if c.noise_m > 0.0 {
                d + c.noise_m * self.noise.gaussian()
            } else {
                d
            }
        });
        let (raw, flags) = match measured {
            Some(x) if x >= c.min_range_m && x <= c.max_range_m => {
                (mathx::round(x / c.resolution_m) as i32, 0)
            }
            _ => (0, sample_flags::DROPOUT),
        };
        Sample {
            sensor: self.id,
            counter: self.clock.counter(),
            t_us: self.clock.next_us(),
            raw,
            flags,
        }
    }

    /// The stream header entry of this sensor.
    pub fn info(&self, name: &str) -> SensorInfo {
        SensorInfo {
            id: self.id,
            kind: SensorKind::Laser,
            name: bounded(name),
            unit: bounded("m"),
            rate_hz: self.cfg.rate_hz,
            calibration: Calibration {
                gain: wire_f32(self.cfg.resolution_m),
                offset: 0.0,
            },
            capacity: wire_f32(self.cfg.max_range_m),
            camera: None,
        }
    }

    /// Stream id.
    pub fn id(&self) -> u16 {
        self.id
    }
    /// Samples emitted so far.
    pub fn count(&self) -> u32 {
        self.clock.counter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_and_dropout() {
        let mut cfg = LaserConfig::over_flume(Vec3::ZERO, Vec3::Z, 0.25);
        cfg.noise_m = 0.0;
        assert!((cfg.distance(0.012).unwrap() - 0.238).abs() < 1e-6);
        let mut l = Laser::new(30, cfg, 0).unwrap();
        let mut out: heapless::Vec<Sample, 8> = heapless::Vec::new();
        l.update(0.0, 0.012, |s| out.push(s).unwrap()).unwrap();
        l.update(4e-4, 0.24, |s| out.push(s).unwrap()).unwrap(); // 10 mm: below min range
        assert_eq!(out[0].raw, 23_800);
        assert_eq!(out[0].flags, 0);
        assert_eq!(out[1].flags, sample_flags::DROPOUT);
        assert_eq!(out[1].t_us, 400);
    }
}
