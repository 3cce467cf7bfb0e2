//! Peaks as an instrument sees them: a force signal averaged over fixed windows (1 ms, a
//! 1 kHz acquisition chain or a 1000 fps camera's tracking), its largest window mean and
//! when, beside the largest value of any single solver step.
//!
//! A per-step maximum catches sub-millisecond spikes (a wire snapping over a contact) that
//! no 1 kHz instrument, CSV row or plot shows; the published figures are what the 1 kHz
//! transducer chain and the cameras saw, so they are compared with the window means.

/// Window means and peaks of one or more force signals sampled every step.
#[derive(Clone, Debug)]
pub struct WindowPeaks {
    /// Steps per window.
    steps: u64,
    /// Time step, s.
    dt: f64,
    /// Sums over the current window, one per signal.
    sums: Vec<f64>,
    /// Steps summed in the current window.
    count: u64,
    /// Mean of each signal over the last complete window.
    last: Vec<f64>,
    /// Largest window mean of each signal and the time of its window's middle.
    pub window_peak: Vec<(f64, f64)>,
    /// Largest single-step value of each signal and its time.
    pub step_peak: Vec<(f64, f64)>,
}

impl WindowPeaks {
    /// Windows of `window_s` at a step of `dt` (at least one step), for `signals` signals.
    pub fn new(signals: usize, window_s: f64, dt: f64) -> Self {
        WindowPeaks {
            steps: (window_s / dt).round().max(1.0) as u64,
            dt,
            sums: vec![0.0; signals],
            count: 0,
            last: vec![0.0; signals],
            window_peak: vec![(0.0, 0.0); signals],
            step_peak: vec![(0.0, 0.0); signals],
        }
    }

    /// Adds one step's values at time `t`; closes the window when it is full.
    pub fn push(&mut self, t: f64, values: impl IntoIterator<Item = f64>) {
        let middle = t - 0.5 * (self.steps - 1) as f64 * self.dt;
        for ((sum, peak), v) in self.sums.iter_mut().zip(&mut self.step_peak).zip(values) {
            *sum += v;
            if v > peak.0 {
                *peak = (v, t);
            }
        }
        self.count += 1;
        if self.count == self.steps {
            for ((sum, last), peak) in self
                .sums
                .iter_mut()
                .zip(&mut self.last)
                .zip(&mut self.window_peak)
            {
                *last = *sum / self.count as f64;
                if *last > peak.0 {
                    *peak = (*last, middle);
                }
                *sum = 0.0;
            }
            self.count = 0;
        }
    }

    /// The mean of each signal over the last complete window.
    pub fn last_means(&self) -> &[f64] {
        &self.last
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A one-step spike of 10 in a 10-step window reads 1 as a window mean and 10 as a step
    /// maximum; a steady 2 reads 2 either way.
    #[test]
    fn a_spike_is_averaged_a_plateau_is_not() {
        let mut w = WindowPeaks::new(2, 1e-3, 1e-4);
        for k in 0..30 {
            let t = k as f64 * 1e-4;
            let spike = if k == 13 { 10.0 } else { 0.0 };
            w.push(t, [spike, 2.0]);
        }
        assert_eq!(w.step_peak[0].0, 10.0);
        assert!((w.window_peak[0].0 - 1.0).abs() < 1e-12);
        // The spike's window is steps 10–19, its middle at 14.5 steps.
        assert!((w.window_peak[0].1 - 14.5e-4).abs() < 1e-12);
        assert!((w.window_peak[1].0 - 2.0).abs() < 1e-12);
        assert!((w.last_means()[1] - 2.0).abs() < 1e-12);
    }
}
