//! Replicates: `replicates = K` runs K copies of every sweep point, so that a trend can be
//! told from one run's chance. Copy 1 is the point as written; copy r > 1 adds a seeded offset,
//! uniform in ±`spread`, to one numeric key: by default the boulder's release distance by up
//! to ±2 mm, which changes the impact speed by about 0.01 % and nothing else about the point.
//! Copy r gets the same offset at every point, so points differ only in what is swept.

use serde::Deserialize;

/// Most replicates a point may have.
pub const MAX_REPLICATES: u32 = 1000;

/// The `[perturbation]` table of a sweep file, as written.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerturbationSpec {
    /// Dotted key path of the perturbed number.
    #[serde(default = "default_key")]
    pub key: String,
    /// Largest offset either way, in the key's unit.
    #[serde(default = "default_spread")]
    pub spread: f64,
    /// Seed of the offsets.
    #[serde(default = "default_seed")]
    pub seed: u64,
}

fn default_key() -> String {
    "model.boulder.release_distance_m".into()
}
fn default_spread() -> f64 {
    0.002
}
fn default_seed() -> u64 {
    1
}

impl Default for PerturbationSpec {
    fn default() -> Self {
        PerturbationSpec {
            key: default_key(),
            spread: default_spread(),
            seed: default_seed(),
        }
    }
}

/// Checked replicates of a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Replicates {
    /// Copies of every point (≥ 2).
    pub count: usize,
    /// The perturbed key.
    pub key: String,
    /// Largest offset either way.
    pub spread: f64,
    /// Seed of the offsets.
    pub seed: u64,
}

impl Replicates {
    /// The offset of copy `r` (1-based): zero for the first, uniform in ±spread (seeded) for
    /// the others, rounded to 1e-9 of the spread so that it reads back as written.
    pub fn offset(&self, r: usize) -> f64 {
        if r <= 1 {
            return 0.0;
        }
        let u = unit(splitmix64(self.seed.wrapping_add(r as u64)));
        let x = self.spread * (2.0 * u - 1.0);
        let q = self.spread * 1e-9;
        if q > 0.0 {
            (x / q).round() * q
        } else {
            0.0
        }
    }
}

/// The value of copy `r` of a point whose key holds `base`: rounded to 12 significant digits
/// (6.5 + 0.0013 is 6.5013, not 6.501299999999999).
pub fn perturbed(base: f64, offset: f64) -> f64 {
    let v = base + offset;
    format!("{v:.11e}").parse().unwrap_or(v)
}

/// SplitMix64 (Steele, Lea and Flood 2014): one 64-bit output per input.
pub(super) fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The top 53 bits as a number in [0, 1).
pub(super) fn unit(x: u64) -> f64 {
    (x >> 11) as f64 / (1u64 << 53) as f64
}

/// The median of `v` (the mean of the middle two for an even count); `None` if empty.
pub fn median(v: &[f64]) -> Option<f64> {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(s[n / 2]),
        _ => Some(0.5 * (s[n / 2 - 1] + s[n / 2])),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reps(spread: f64, seed: u64) -> Replicates {
        Replicates {
            count: 5,
            key: "k".into(),
            spread,
            seed,
        }
    }

    #[test]
    fn offsets_are_seeded_bounded_and_start_at_zero() {
        let r = reps(0.002, 1);
        assert_eq!(r.offset(1), 0.0);
        let offs: Vec<f64> = (2..=50).map(|k| r.offset(k)).collect();
        assert!(offs.iter().all(|o| o.abs() <= 0.002), "{offs:?}");
        // Spread over the range, not bunched: both signs and at least half the spread.
        assert!(offs.iter().any(|&o| o > 0.001) && offs.iter().any(|&o| o < -0.001));
        // The same seed gives the same offsets, another seed others.
        assert_eq!(offs[0], reps(0.002, 1).offset(2));
        assert_ne!(offs[0], reps(0.002, 2).offset(2));
        assert_eq!(reps(0.0, 1).offset(3), 0.0);
    }

    #[test]
    fn medians() {
        assert_eq!(median(&[]), None);
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(perturbed(6.5, 0.0013), 6.5013);
    }
}
