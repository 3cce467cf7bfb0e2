//! Study designs beyond the grid: `[[zip]]` groups of keys that change together, and a
//! sampled `[design]` (seeded random, Latin hypercube or Sobol) over ranges of keys.
//!
//! ```toml
//! [[zip]]                                  # one row per run, the keys change together
//! keys = ["model.boulder.diameter_m", "model.boulder.release_distance_m"]
//! values = [[0.4, 6.0], [0.6, 6.5]]
//!
//! [design]                                 # `samples` points over the ranges
//! kind = "lhs"                             # "random", "lhs" or "sobol"
//! samples = 16
//! seed = 7
//! [[design.range]]
//! key = "model.boulder.diameter_m"
//! min = 0.3
//! max = 0.5
//! ```
//!
//! Each `[[parameter]]`, each `[[zip]]` and the `[design]` is one *factor*: a list of keys and
//! rows of their values. A sweep runs the cartesian product of its factors. The samples are
//! drawn on the unit cube from the seed alone (the same file gives the same points on any
//! machine and for any worker count), mapped linearly onto `min … max` and rounded to 6
//! significant digits.

use super::replicates::{splitmix64, unit};
use serde::Deserialize;
use toml::Value;

/// One `[[zip]]`: keys that change together, one row of values per run.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZipSpec {
    /// Dotted key paths.
    pub keys: Vec<String>,
    /// Rows of values, one value per key.
    pub values: Vec<Vec<Value>>,
}

/// The sampling method of a `[design]`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum DesignKind {
    /// Independent uniform samples.
    Random,
    /// Latin hypercube: every key's range cut into `samples` strata, one sample in each.
    Lhs,
    /// Sobol' low-discrepancy sequence (Joe–Kuo direction numbers) with a seeded digital
    /// shift; best with a power of two samples.
    Sobol,
}

/// The `[design]` table.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignSpec {
    /// Sampling method.
    pub kind: DesignKind,
    /// Number of points.
    pub samples: u32,
    /// Seed of the random numbers (absent: 0).
    #[serde(default)]
    pub seed: u64,
    /// `[[design.range]]`: the sampled keys.
    #[serde(rename = "range", default)]
    pub ranges: Vec<RangeSpec>,
}

/// One `[[design.range]]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeSpec {
    /// Dotted key path.
    pub key: String,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

/// A factor of the sweep's product: keys and their rows of values.
#[derive(Clone, Debug, PartialEq)]
pub struct Factor {
    /// Key paths, in column order.
    pub keys: Vec<String>,
    /// One row per level, one value per key.
    pub rows: Vec<Vec<Value>>,
}

/// Whether `key` is a dotted path of plain keys (no array indices, no empty segments).
pub fn is_key_path(key: &str) -> bool {
    !key.is_empty()
        && key.split('.').all(|s| {
            !s.is_empty()
                && s.chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        })
}

fn check_keys(keys: &[String]) -> Result<(), String> {
    if keys.is_empty() {
        return Err("keys is empty (allowed: one or more dotted key paths)".into());
    }
    for (i, k) in keys.iter().enumerate() {
        if !is_key_path(k) {
            return Err(format!(
                "key {k:?} is not a dotted key path (allowed: section.key.subkey, no array indices)"
            ));
        }
        if keys[..i].contains(k) {
            return Err(format!("{k} is listed twice (allowed: each key once)"));
        }
    }
    Ok(())
}

/// Checks a `[[zip]]` and makes its factor.
pub fn zip_factor(spec: &ZipSpec, max_rows: usize) -> Result<Factor, String> {
    check_keys(&spec.keys)?;
    if spec.values.is_empty() || spec.values.len() > max_rows {
        return Err(format!(
            "values has {} rows (allowed: 1 … {max_rows})",
            spec.values.len()
        ));
    }
    for (i, row) in spec.values.iter().enumerate() {
        if row.len() != spec.keys.len() {
            return Err(format!(
                "values[{i}] has {} values for {} keys (allowed: one value per key, in the order of keys)",
                row.len(),
                spec.keys.len()
            ));
        }
        if let Some(bad) = row
            .iter()
            .find(|x| x.as_float().is_some_and(|f| !f.is_finite()))
        {
            return Err(format!("values[{i}] holds {bad} (allowed: finite numbers)"));
        }
    }
    Ok(Factor {
        keys: spec.keys.clone(),
        rows: spec.values.clone(),
    })
}

/// Most keys a Sobol' design can sample (the direction numbers carried).
pub const SOBOL_MAX_DIMENSIONS: usize = JOE_KUO.len() + 1;

/// Checks a `[design]` and draws its factor.
pub fn design_factor(spec: &DesignSpec, max_rows: usize) -> Result<Factor, String> {
    let keys: Vec<String> = spec.ranges.iter().map(|r| r.key.clone()).collect();
    if keys.is_empty() {
        return Err("no [[design.range]] entries (allowed: one or more)".into());
    }
    check_keys(&keys)?;
    for r in &spec.ranges {
        if !(r.min.is_finite() && r.max.is_finite() && r.min <= r.max) {
            return Err(format!(
                "range of {} is min = {}, max = {} (allowed: finite numbers with min ≤ max)",
                r.key, r.min, r.max
            ));
        }
    }
    let n = spec.samples as usize;
    if n == 0 || n > max_rows {
        return Err(format!("samples = {n} (allowed: 1 … {max_rows})"));
    }
    if spec.kind == DesignKind::Sobol && keys.len() > SOBOL_MAX_DIMENSIONS {
        return Err(format!(
            "a Sobol design of {} keys (allowed: at most {SOBOL_MAX_DIMENSIONS})",
            keys.len()
        ));
    }
    let unit = unit_samples(spec.kind, n, keys.len(), spec.seed);
    let rows = unit
        .iter()
        .map(|u| {
            spec.ranges
                .iter()
                .zip(u)
                .map(|(r, &x)| Value::Float(round_6(r.min + (r.max - r.min) * x)))
                .collect()
        })
        .collect();
    Ok(Factor { keys, rows })
}

/// `x` to 6 significant digits: sampled values stay readable in folder names and tables, and
/// the rounding (a relative 5e-7) is far below any stratum of a design.
fn round_6(x: f64) -> f64 {
    format!("{x:.5e}").parse().unwrap_or(x)
}

/// `n` points in the unit cube `[0, 1)^dims` by `kind`, from `seed` alone.
pub fn unit_samples(kind: DesignKind, n: usize, dims: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = SplitMix64(seed);
    match kind {
        DesignKind::Random => (0..n)
            .map(|_| (0..dims).map(|_| rng.unit()).collect())
            .collect(),
        DesignKind::Lhs => {
            let mut out = vec![vec![0.0; dims]; n];
            for d in 0..dims {
                // A random permutation of the strata (Fisher–Yates), then a point in each.
                let mut strata: Vec<usize> = (0..n).collect();
                for i in (1..n).rev() {
                    let j = (rng.next() % (i as u64 + 1)) as usize;
                    strata.swap(i, j);
                }
                for (row, s) in out.iter_mut().zip(&strata) {
                    row[d] = (*s as f64 + rng.unit()) / n as f64;
                }
            }
            out
        }
        DesignKind::Sobol => {
            let directions: Vec<[u32; 32]> = (0..dims).map(sobol_directions).collect();
            // A digital shift (XOR with one random word per key) keeps the net properties.
            let shift: Vec<u32> = (0..dims).map(|_| (rng.next() >> 32) as u32).collect();
            let mut x = vec![0u32; dims];
            let mut out = Vec::with_capacity(n);
            for i in 0..n {
                if i > 0 {
                    // Gray-code order (Antonov–Saleev): flip the direction of the lowest
                    // zero bit of i − 1.
                    let c = (!(i - 1)).trailing_zeros() as usize;
                    for (xd, v) in x.iter_mut().zip(&directions) {
                        *xd ^= v[c];
                    }
                }
                out.push(
                    x.iter()
                        .zip(&shift)
                        .map(|(&xd, &s)| f64::from(xd ^ s) / 4_294_967_296.0)
                        .collect(),
                );
            }
            out
        }
    }
}

/// A SplitMix64 stream ([`splitmix64`] of a counter stepped by the golden ratio): small,
/// fast, and the same on every machine.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        let out = splitmix64(self.0);
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        out
    }
    /// Uniform in `[0, 1)` with 53 random bits.
    fn unit(&mut self) -> f64 {
        unit(self.next())
    }
}

/// Joe and Kuo's direction numbers (2008, `new-joe-kuo-6.21201`) for dimensions 2 to 21,
/// each row `(s, a, [m_1 … m_s])`: the degree of the primitive polynomial, its inner
/// coefficients as bits, and the initial odd numbers m_k < 2^k. Dimension 1 is van der
/// Corput (every m_k = 1).
const JOE_KUO: [(u32, u32, &[u32]); 20] = [
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
    (4, 4, &[1, 3, 5, 13]),
    (5, 2, &[1, 1, 5, 5, 17]),
    (5, 4, &[1, 1, 5, 5, 5]),
    (5, 7, &[1, 1, 7, 11, 19]),
    (5, 11, &[1, 1, 5, 1, 1]),
    (5, 13, &[1, 1, 1, 3, 11]),
    (5, 14, &[1, 3, 5, 5, 31]),
    (6, 1, &[1, 3, 3, 9, 7, 49]),
    (6, 13, &[1, 1, 1, 15, 21, 21]),
    (6, 16, &[1, 3, 1, 13, 27, 49]),
    (6, 19, &[1, 1, 1, 15, 7, 5]),
    (6, 22, &[1, 3, 1, 15, 13, 25]),
    (6, 25, &[1, 1, 5, 5, 19, 61]),
    (7, 1, &[1, 3, 7, 11, 23, 15, 103]),
    (7, 4, &[1, 3, 7, 13, 13, 15, 69]),
];

/// The 32 direction words v_k = m_k · 2^(32−k) of dimension `d` (0-based).
fn sobol_directions(d: usize) -> [u32; 32] {
    let mut v = [0u32; 32];
    if d == 0 {
        for (k, vk) in v.iter_mut().enumerate() {
            *vk = 1 << (31 - k);
        }
        return v;
    }
    let (s, a, m) = JOE_KUO[d - 1];
    let s = s as usize;
    for k in 0..32 {
        v[k] = if k < s {
            m[k] << (31 - k)
        } else {
            // v_k = v_{k−s} ⊕ (v_{k−s} >> s) ⊕ Σ_j a_j v_{k−j}
            let mut x = v[k - s] ^ (v[k - s] >> s);
            for j in 1..s {
                if (a >> (s - 1 - j)) & 1 == 1 {
                    x ^= v[k - j];
                }
            }
            x
        };
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    /// In every key, the first 2^m points of a Sobol' sequence fall one in each of 2^m equal
    /// strata (a (0, m, 1)-net); a wrong direction number breaks this for some m.
    #[test]
    fn sobol_points_stratify_every_key() {
        let pts = unit_samples(DesignKind::Sobol, 256, SOBOL_MAX_DIMENSIONS, 3);
        for m in 0..=8 {
            let n = 1usize << m;
            for d in 0..SOBOL_MAX_DIMENSIONS {
                let mut seen = vec![false; n];
                for p in &pts[..n] {
                    let cell = (p[d] * n as f64) as usize;
                    assert!(!seen[cell], "key {d}, {n} points: stratum {cell} twice");
                    seen[cell] = true;
                }
            }
        }
    }

    /// Without the shift, the first points of dimensions 1 and 2 are the textbook ones.
    #[test]
    fn sobol_starts_as_published() {
        let v1 = sobol_directions(0);
        let v2 = sobol_directions(1);
        // Points 1, 2, 3 in Gray-code order: (1/2, 1/2), (3/4, 1/4), (1/4, 3/4).
        let p1 = (v1[0], v2[0]);
        let p2 = (v1[0] ^ v1[1], v2[0] ^ v2[1]);
        let p3 = (v1[1], v2[1]);
        let f = |x: u32| f64::from(x) / 4_294_967_296.0;
        assert_eq!((f(p1.0), f(p1.1)), (0.5, 0.5));
        assert_eq!((f(p2.0), f(p2.1)), (0.75, 0.25));
        assert_eq!((f(p3.0), f(p3.1)), (0.25, 0.75));
    }

    #[test]
    fn latin_hypercube_has_one_sample_per_stratum_and_key() {
        let n = 37;
        let pts = unit_samples(DesignKind::Lhs, n, 3, 11);
        for d in 0..3 {
            let mut cells: Vec<usize> = pts.iter().map(|p| (p[d] * n as f64) as usize).collect();
            cells.sort_unstable();
            assert_eq!(cells, (0..n).collect::<Vec<_>>());
        }
        assert_ne!(
            pts,
            unit_samples(DesignKind::Lhs, n, 3, 12),
            "the seed matters"
        );
        assert_eq!(
            pts,
            unit_samples(DesignKind::Lhs, n, 3, 11),
            "and alone decides"
        );
    }

    #[test]
    fn random_samples_are_uniform_in_the_unit_cube() {
        let pts = unit_samples(DesignKind::Random, 4000, 2, 5);
        for d in 0..2 {
            let mean = pts.iter().map(|p| p[d]).sum::<f64>() / 4000.0;
            // Standard error of the mean of U(0, 1) over 4000 samples: 0.0046; 4 of them.
            assert!((mean - 0.5).abs() < 0.018, "mean {mean}");
            assert!(pts.iter().all(|p| (0.0..1.0).contains(&p[d])));
        }
    }

    #[test]
    fn design_maps_onto_the_ranges_and_checks_them() {
        let spec = DesignSpec {
            kind: DesignKind::Lhs,
            samples: 8,
            seed: 1,
            ranges: vec![RangeSpec {
                key: "model.boulder.diameter_m".into(),
                min: 0.3,
                max: 0.5,
            }],
        };
        let f = design_factor(&spec, 100).unwrap();
        assert_eq!(f.rows.len(), 8);
        assert!(f
            .rows
            .iter()
            .all(|r| r[0].as_float().is_some_and(|x| (0.3..0.5).contains(&x))));
        let mut bad = spec.clone();
        bad.ranges[0].min = 0.6;
        assert!(design_factor(&bad, 100).unwrap_err().contains("min ≤ max"));
        bad = spec.clone();
        bad.samples = 0;
        assert!(design_factor(&bad, 100)
            .unwrap_err()
            .contains("samples = 0"));
        bad = spec;
        bad.ranges[0].key = "model.[0]".into();
        assert!(design_factor(&bad, 100).is_err());
    }

    #[test]
    fn zip_rows_need_one_value_per_key() {
        let z = ZipSpec {
            keys: vec!["a.b".into(), "a.c".into()],
            values: vec![
                vec![Value::Float(1.0), Value::Float(2.0)],
                vec![Value::Float(3.0)],
            ],
        };
        assert!(zip_factor(&z, 10).unwrap_err().contains("values[1]"));
    }
}
