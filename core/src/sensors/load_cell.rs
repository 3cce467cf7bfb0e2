//! The load cell of the small-scale flume (SPEC §6): the analogue chain of
//! [`AnalogSensor`](crate::sensors::AnalogSensor) with the defaults of
//! [`AnalogConfig::load_cell_1250n`].

use crate::sensors::{AnalogConfig, AnalogSensor};
use crate::wire::SensorKind;

/// A load cell (force on the barrier parallel to the flume).
pub type LoadCell = AnalogSensor;

impl AnalogConfig {
    /// A 1.25 kN strain-gauge load cell on the barrier's sliding mount (the flume's own
    /// capacity). 25 kg of sand and gravel at 3.4 m/s gives impact forces of tens to a few
    /// hundred newtons, so:
    /// * 2 mV/V at 10 V excitation, amplifier gain 250: 5 V at 1250 N (4 mV/N);
    ///   24-bit ±10 V ADC: clips at ±2.5 kN (200 %), 1 LSB = 0.3 mN;
    /// * 2500 Hz, synchronous with the laser distance sensors; 2nd-order Butterworth at 500 Hz;
    /// * 0.5 mV rms noise (0.125 N, 0.01 % of capacity), 5 mV zero offset (1.25 N, tared),
    ///   25 µV/s drift (6 mN/s).
    pub fn load_cell_1250n() -> Self {
        AnalogConfig {
            rate_hz: 2500,
            cutoff_hz: 500.0,
            offset_v: 5e-3,
            drift_v_per_s: 25e-6,
            noise_v_rms: 0.5e-3,
            ..Self::strain_gauge(SensorKind::LoadCell, 1250.0, 2.0, 10.0, 250.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::real::Real;

    #[test]
    fn samples_at_2500_hz() {
        let mut lc = LoadCell::new(20, AnalogConfig::load_cell_1250n(), 1).unwrap();
        let mut ts: heapless::Vec<u64, 16> = heapless::Vec::new();
        for i in 0..=300u32 {
            lc.update(i as Real * 1e-5, 100.0, |s| ts.push(s.t_us).unwrap())
                .unwrap();
        }
        assert_eq!(&ts[..], &[0, 400, 800, 1200, 1600, 2000, 2400, 2800]);
        assert_eq!(lc.info("LC").kind, SensorKind::LoadCell);
    }
}
