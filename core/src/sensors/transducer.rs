//! The analogue chain of a strain-gauge sensor and its ADC ([`AnalogSensor`]), with the defaults
//! of the 20 kN tension-link transducers of the rockfall barrier ([`AnalogConfig::tension_link_20kn`]).
//!
//! Per solver step the true value (force, N) goes through the anti-aliasing [`LowPass`]
//! integrated at the step's dt. At each sample instant `t_k = k / fs` (see [`crate::sensors`])
//! the filtered value is interpolated linearly between the two solver steps around `t_k`, then
//!
//! ```text
//! v  = y · volts_per_unit + offset_v + drift_v_per_s · t_k + w(t_k) + noise_v_rms · N(0,1)   [V]
//! raw = clamp(round(v / lsb), −2^(bits−1), 2^(bits−1) − 1),   lsb = adc_range_v / 2^(bits−1)
//! ```
//!
//! with `w` a random walk of `random_walk_v_per_sqrt_s · √(1/fs)` per sample. A clamped code
//! carries `CLIPPED`; a code beyond the rated capacity carries `OVER_CAPACITY`. The stream's
//! [`Calibration`] is the nominal one (`gain = lsb / volts_per_unit`,
//! `offset = −offset_v / volts_per_unit`), i.e. the zero offset is tared out and drift and noise
//! are not: what a logger's calibration sheet would give.

use crate::error::{Error, Result};
use crate::real::{m, Real};
use crate::sensors::{check_time, mathx, wire_f32, LowPass, Rng, SampleClock};
use crate::wire::{sample_flags, Calibration, Sample, SensorInfo, SensorKind};

/// Parameters of an analogue sensor chain. Voltages are at the ADC input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnalogConfig {
    /// Kind written into the stream header.
    pub kind: SensorKind,
    /// Sample rate, Hz.
    pub rate_hz: u32,
    /// Butterworth anti-aliasing order, 0 (none) to 4.
    pub filter_order: u8,
    /// Its −3 dB frequency, Hz.
    pub cutoff_hz: Real,
    /// Rated capacity in engineering units (`OVER_CAPACITY` beyond it).
    pub capacity: Real,
    /// Sensitivity of the whole chain: volts at the ADC per engineering unit.
    pub volts_per_unit: Real,
    /// Zero offset at the ADC input, V (tared out by the calibration).
    pub offset_v: Real,
    /// Linear zero drift, V/s.
    pub drift_v_per_s: Real,
    /// Random-walk zero drift, V/√s.
    pub random_walk_v_per_sqrt_s: Real,
    /// White noise at the ADC input, V rms.
    pub noise_v_rms: Real,
    /// ADC resolution in bits (2..=32), two's complement codes.
    pub adc_bits: u8,
    /// ADC input range ±`adc_range_v`, V.
    pub adc_range_v: Real,
}

impl AnalogConfig {
    /// A strain-gauge chain: bridge sensitivity `mv_per_v` at rated `capacity`, bridge
    /// excitation `excitation_v`, amplifier gain `amp_gain`, into a 24-bit ±10 V ΣΔ ADC at
    /// 1 kHz behind a 2nd-order 250 Hz Butterworth; no offset, drift or noise (add them).
    pub fn strain_gauge(
        kind: SensorKind,
        capacity: Real,
        mv_per_v: Real,
        excitation_v: Real,
        amp_gain: Real,
    ) -> Self {
        AnalogConfig {
            kind,
            rate_hz: 1000,
            filter_order: 2,
            cutoff_hz: 250.0,
            capacity,
            volts_per_unit: mv_per_v * 1e-3 * excitation_v * amp_gain / capacity,
            offset_v: 0.0,
            drift_v_per_s: 0.0,
            random_walk_v_per_sqrt_s: 0.0,
            noise_v_rms: 0.0,
            adc_bits: 24,
            adc_range_v: 10.0,
        }
    }

    /// The 20 kN tension link between two rings (SPEC §4–5):
    /// * 2 mV/V strain-gauge bridge at 10 V excitation (20 mV at 20 kN), amplifier gain 250:
    ///   5 V at capacity, 0.25 mV/N;
    /// * 24-bit ΣΔ ADC at ±10 V: clips at ±40 kN, the 200 % overload range (test 2 peaked at
    ///   28 kN on a 20 kN link); 1 LSB = 1.19 µV = 4.8 mN;
    /// * 1000 Hz, the frame rate of the high-speed cameras it is synchronised with;
    /// * 2nd-order Butterworth at 250 Hz (fs/4): a strain-gauge amplifier's anti-aliasing
    ///   filter; the ~0.1 s impact pulse (content below ~100 Hz) passes within 3 % in
    ///   amplitude, and content at the 500 Hz Nyquist frequency is attenuated 12 dB;
    /// * 0.5 mV rms noise (2 N, 0.01 % of capacity), 5 mV zero offset (20 N, tared),
    ///   25 µV/s linear drift (0.1 N/s, 5 ppm of capacity per s), no random walk.
    pub fn tension_link_20kn() -> Self {
        AnalogConfig {
            offset_v: 5e-3,
            drift_v_per_s: 25e-6,
            noise_v_rms: 0.5e-3,
            ..Self::strain_gauge(SensorKind::TensionLink, 20_000.0, 2.0, 10.0, 250.0)
        }
    }

    /// The same chain without offset, drift and noise (for tests against ground truth).
    pub fn ideal(self) -> Self {
        AnalogConfig {
            offset_v: 0.0,
            drift_v_per_s: 0.0,
            random_walk_v_per_sqrt_s: 0.0,
            noise_v_rms: 0.0,
            ..self
        }
    }

    /// Volts per ADC count.
    pub fn lsb_v(&self) -> Real {
        self.adc_range_v / m::pow(2.0, (self.adc_bits - 1) as Real)
    }

    /// The nominal calibration: engineering value = `gain · raw + offset`.
    pub fn calibration(&self) -> Calibration {
        Calibration {
            gain: wire_f32(self.lsb_v() / self.volts_per_unit),
            offset: wire_f32(-self.offset_v / self.volts_per_unit),
        }
    }

    fn validate(&self) -> Result<()> {
        let bad = |name, value, constraint| {
            Err(Error::InvalidParameter {
                name,
                value,
                constraint,
            })
        };
        let pos = |x: Real| x.is_finite() && x > 0.0;
        let nonneg = |x: Real| x.is_finite() && x >= 0.0;
        if !(2..=32).contains(&self.adc_bits) {
            return bad("adc_bits", self.adc_bits as Real, "must be 2 to 32");
        }
        if !pos(self.adc_range_v) {
            return bad("adc_range_v", self.adc_range_v, "must be finite and > 0");
        }
        if !(self.volts_per_unit.is_finite() && self.volts_per_unit != 0.0) {
            return bad(
                "volts_per_unit",
                self.volts_per_unit,
                "must be finite and non-zero",
            );
        }
        if !pos(self.capacity) {
            return bad("capacity", self.capacity, "must be finite and > 0");
        }
        for (name, v) in [
            ("offset_v", self.offset_v),
            ("drift_v_per_s", self.drift_v_per_s),
        ] {
            if !v.is_finite() {
                return bad(name, v, "must be finite");
            }
        }
        if !nonneg(self.noise_v_rms) {
            return bad("noise_v_rms", self.noise_v_rms, "must be finite and ≥ 0");
        }
        if !nonneg(self.random_walk_v_per_sqrt_s) {
            return bad(
                "random_walk_v_per_sqrt_s",
                self.random_walk_v_per_sqrt_s,
                "must be finite and ≥ 0",
            );
        }
        Ok(())
    }
}

/// Default: [`AnalogConfig::tension_link_20kn`].
impl Default for AnalogConfig {
    fn default() -> Self {
        Self::tension_link_20kn()
    }
}

/// A sampled analogue sensor (tension link, load cell).
#[derive(Clone, Debug)]
pub struct AnalogSensor {
    id: u16,
    cfg: AnalogConfig,
    filter: LowPass,
    clock: SampleClock,
    t_prev: Option<Real>,
    y_prev: Real,
    noise: Rng,
    walk_rng: Rng,
    walk_v: Real,
    lsb: Real,
    code_min: i64,
    code_max: i64,
    cap_lo: i64,
    cap_hi: i64,
}

/// A tension-link transducer.
pub type Transducer = AnalogSensor;

impl AnalogSensor {
    /// A sensor with stream id `id`; its noise is stream `id` of `seed`.
    pub fn new(id: u16, cfg: AnalogConfig, seed: u64) -> Result<Self> {
        cfg.validate()?;
        let filter = LowPass::new(cfg.filter_order, cfg.cutoff_hz)?;
        let clock = SampleClock::new(cfg.rate_hz)?;
        let lsb = cfg.lsb_v();
        let half = 1i64 << (cfg.adc_bits - 1);
        let code = |v: Real| mathx::round(v / lsb) as i64;
        let a = code(cfg.offset_v + cfg.capacity * cfg.volts_per_unit);
        let b = code(cfg.offset_v - cfg.capacity * cfg.volts_per_unit);
        let stream = (id as u64) << 8;
        Ok(AnalogSensor {
            id,
            cfg,
            filter,
            clock,
            t_prev: None,
            y_prev: 0.0,
            noise: Rng::new(seed, stream),
            walk_rng: Rng::new(seed, stream | 1),
            walk_v: 0.0,
            lsb,
            code_min: -half,
            code_max: half - 1,
            cap_lo: a.min(b),
            cap_hi: a.max(b),
        })
    }

    /// Advances to solver time `t_s` (s, strictly increasing, ≥ 0) where the true value is
    /// `value` (engineering units); calls `emit` for every sample instant in `(t_prev, t_s]`
    /// (on the first call: at `t_s` if it is a sample instant).
    pub fn update(&mut self, t_s: Real, value: Real, mut emit: impl FnMut(Sample)) -> Result<()> {
        check_time(t_s, self.t_prev)?;
        if !value.is_finite() {
            return Err(Error::InvalidParameter {
                name: "value",
                value,
                constraint: "must be finite",
            });
        }
        let (tp, yp, y) = match self.t_prev {
            None => {
                self.filter.reset(value);
                self.clock.start(t_s);
                (t_s, value, value)
            }
            Some(tp) => (tp, self.y_prev, self.filter.step(t_s - tp, value)),
        };
        while self.clock.next_t() <= t_s {
            let tk = self.clock.next_t();
            let yk = if t_s > tp {
                yp + (y - yp) * ((tk - tp) / (t_s - tp))
            } else {
                y
            };
            emit(self.sample(tk, yk));
            self.clock.advance();
        }
        self.t_prev = Some(t_s);
        self.y_prev = y;
        Ok(())
    }

    fn sample(&mut self, tk: Real, y: Real) -> Sample {
        let c = &self.cfg;
        if c.random_walk_v_per_sqrt_s > 0.0 {
            let step = c.random_walk_v_per_sqrt_s * m::sqrt(1.0 / c.rate_hz as Real);
            self.walk_v += step * self.walk_rng.gaussian();
        }
        let mut v = y * c.volts_per_unit + c.offset_v + c.drift_v_per_s * tk + self.walk_v;
        if c.noise_v_rms > 0.0 {
            v += c.noise_v_rms * self.noise.gaussian();
        }
        let code = mathx::round(v / self.lsb) as i64;
        let mut flags = 0;
        let raw = if code > self.code_max {
            flags |= sample_flags::CLIPPED;
            self.code_max
        } else if code < self.code_min {
            flags |= sample_flags::CLIPPED;
            self.code_min
        } else {
            code
        };
        if raw > self.cap_hi || raw < self.cap_lo {
            flags |= sample_flags::OVER_CAPACITY;
        }
        Sample {
            sensor: self.id,
            counter: self.clock.counter(),
            t_us: self.clock.next_us(),
            raw: raw as i32,
            flags,
        }
    }

    /// The stream header entry of this sensor, named `name` (truncated to [`crate::wire::NAME_LEN`]).
    pub fn info(&self, name: &str) -> SensorInfo {
        SensorInfo {
            id: self.id,
            kind: self.cfg.kind,
            name: bounded(name),
            unit: bounded(match self.cfg.kind {
                SensorKind::Laser => "m",
                SensorKind::Camera => "px",
                _ => "N",
            }),
            rate_hz: self.cfg.rate_hz,
            calibration: self.cfg.calibration(),
            capacity: wire_f32(self.cfg.capacity),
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
    /// The configuration.
    pub fn config(&self) -> &AnalogConfig {
        &self.cfg
    }
}

/// `s` truncated to the capacity `N` at a character boundary.
pub(crate) fn bounded<const N: usize>(s: &str) -> heapless::String<N> {
    let mut out = heapless::String::new();
    for ch in s.chars() {
        if out.push(ch).is_err() {
            break;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::sample_flags::{CLIPPED, OVER_CAPACITY};

    fn run(
        cfg: AnalogConfig,
        dt: Real,
        t_end: Real,
        f: impl Fn(Real) -> Real,
    ) -> heapless::Vec<Sample, 4096> {
        let mut s = AnalogSensor::new(3, cfg, 9).unwrap();
        let mut out = heapless::Vec::new();
        let n = (t_end / dt) as u32;
        for i in 0..=n {
            let t = i as Real * dt;
            s.update(t, f(t), |x| out.push(x).unwrap()).unwrap();
        }
        out
    }

    #[test]
    fn dc_gain_and_timestamps() {
        let cfg = AnalogConfig::tension_link_20kn().ideal();
        let out = run(cfg, 7e-6, 0.0101, |_| 5000.0);
        assert_eq!(out.len(), 11);
        let cal = cfg.calibration();
        for (k, s) in out.iter().enumerate() {
            assert_eq!(s.t_us, k as u64 * 1000);
            assert_eq!(s.counter, k as u32);
            assert_eq!(s.flags, 0);
            // within one LSB (4.8 mN) of the true force, and of the f32 calibration
            assert!(
                (cal.apply(s.raw) - 5000.0).abs() < 0.01,
                "{}",
                cal.apply(s.raw)
            );
        }
    }

    #[test]
    fn clipping_and_over_capacity() {
        let cfg = AnalogConfig::tension_link_20kn().ideal();
        let out = run(cfg, 1e-5, 0.003, |t| {
            if t < 0.0015 {
                30_000.0
            } else {
                50_000.0
            }
        });
        assert_eq!(out[0].flags, OVER_CAPACITY);
        let last = out.last().unwrap();
        assert_eq!(last.flags, CLIPPED | OVER_CAPACITY);
        assert_eq!(last.raw, (1 << 23) - 1);
        assert!(AnalogSensor::new(
            0,
            AnalogConfig {
                adc_bits: 40,
                ..cfg
            },
            0
        )
        .is_err());
    }

    #[test]
    fn rejects_time_going_back() {
        let mut s = AnalogSensor::new(0, AnalogConfig::default(), 0).unwrap();
        s.update(1e-3, 0.0, |_| {}).unwrap();
        assert!(s.update(1e-3, 0.0, |_| {}).is_err());
        assert!(s.update(2e-3, Real::NAN, |_| {}).is_err());
    }
}
