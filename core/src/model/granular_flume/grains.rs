//! The flume's grains: their classes, how many a release takes, the seeded draw of their
//! diameters, and the loose lattice they are rained from.

use super::SmallFlumeParams;
use crate::real::{m, Real, Vec3, PI};
use crate::sensors::Rng;

/// A grain size class.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GrainClass {
    /// Sand.
    Sand,
    /// Gravel.
    Gravel,
}

/// Mean grain volume of a class whose mass is spread evenly over `[d0, d1]` (number ∝ d⁻³),
/// m³.
fn mean_volume(d: [Real; 2]) -> Real {
    let [a, b] = d;
    if b - a < 1e-12 * b {
        return PI / 6.0 * a * a * a;
    }
    // ⟨d³⟩ = ∫ d³·d⁻³ / ∫ d⁻³ = (b − a) / ((a⁻² − b⁻²) / 2).
    PI / 6.0 * (b - a) / (0.5 * (1.0 / (a * a) - 1.0 / (b * b)))
}

/// The number of grains the release takes, estimated from the mean grain volumes (the drawn
/// count differs by sampling; [`Grains`] gives the exact one).
pub fn grain_count_estimate(p: &SmallFlumeParams) -> usize {
    let rho = p.release.density_kg_m3;
    let mut n = 0.0;
    for (class, mass) in p.class_masses() {
        if mass > 0.0 {
            n += mass / (rho * mean_volume(p.class_diameters(class)));
        }
    }
    n as usize
}

/// The release's grains, drawn in order from the seed: at each draw the class is chosen with
/// the probability of its share of the mass still to place, and its diameter from the class's
/// distribution (mass spread evenly over the sieve range: inverse transform of the d⁻³ number
/// density). A class stops once its mass is reached; so each class's mass is met to within
/// its last grain.
#[derive(Clone, Debug)]
pub struct Grains {
    left: [Real; 2],
    ranges: [[Real; 2]; 2],
    rho: Real,
    rng: Rng,
}

impl Grains {
    /// The grains of `p`.
    pub fn new(p: &SmallFlumeParams) -> Self {
        let masses = p.class_masses();
        Grains {
            left: [masses[0].1, masses[1].1],
            ranges: [
                p.class_diameters(GrainClass::Sand),
                p.class_diameters(GrainClass::Gravel),
            ],
            rho: p.release.density_kg_m3,
            rng: Rng::new(p.release.seed, 0x6772_6169_6e73),
        }
    }
}

impl Iterator for Grains {
    /// Diameter (m) and class.
    type Item = (Real, GrainClass);

    fn next(&mut self) -> Option<Self::Item> {
        let total = self.left[0].max(0.0) + self.left[1].max(0.0);
        if total <= 0.0 {
            return None;
        }
        let u = self.rng.uniform();
        let k = if self.left[0] > 0.0 && (self.left[1] <= 0.0 || u * total < self.left[0]) {
            0
        } else {
            1
        };
        let [a, b] = self.ranges[k];
        let v = self.rng.uniform();
        let d = if b - a < 1e-12 * b {
            a
        } else {
            let (ia, ib) = (1.0 / (a * a), 1.0 / (b * b));
            1.0 / m::sqrt(ia - v * (ia - ib))
        };
        self.left[k] -= self.rho * PI / 6.0 * d * d * d;
        let class = if k == 0 {
            GrainClass::Sand
        } else {
            GrainClass::Gravel
        };
        Some((d, class))
    }
}

/// The loose lattice the grains start from: site `i` of a simple cubic lattice of spacing
/// `packing.spacing ×` the largest diameter filling the reservoir floor row by row (y fastest,
/// then x) and layer by layer upwards, each site jittered by up to a tenth of the spacing.
/// Returns the centre of site `i`.
pub fn lattice_site(p: &SmallFlumeParams, i: usize, rng: &mut Rng) -> Vec3 {
    let s = p.packing.spacing * p.diameter_range()[1];
    let ny = ((p.flume.width_m / s) as usize).max(1);
    let nx = ((p.reservoir.length_m / s) as usize).max(1);
    let (j, rest) = (i % ny, i / ny);
    let (k, layer) = (rest % nx, rest / nx);
    let jit = 0.1 * (s - p.diameter_range()[1]);
    let mut r = || (2.0 * rng.uniform() - 1.0) * jit;
    Vec3::new(
        (k as Real + 0.5) * s + r(),
        (j as Real + 0.5) * s + r(),
        (layer as Real + 0.5) * s + r(),
    )
}

/// Height of the lattice of `n` grains, m.
pub fn lattice_height(p: &SmallFlumeParams, n: usize) -> Real {
    let s = p.packing.spacing * p.diameter_range()[1];
    let ny = ((p.flume.width_m / s) as usize).max(1);
    let nx = ((p.reservoir.length_m / s) as usize).max(1);
    n.div_ceil(nx * ny) as Real * s
}

#[cfg(test)]
mod tests {
    use super::super::Release;
    use super::*;

    #[test]
    fn grains_meet_each_class_mass_within_a_grain() {
        let p = SmallFlumeParams {
            release: Release {
                mass_kg: 2.0,
                ..Release::default()
            },
            ..SmallFlumeParams::default()
        };
        let rho = p.release.density_kg_m3;
        let mut mass = [0.0; 2];
        let mut n = 0;
        for (d, class) in Grains::new(&p) {
            let k = (class == GrainClass::Gravel) as usize;
            let r = p.class_diameters(class);
            assert!(d >= r[0] * (1.0 - 1e-12) && d <= r[1] * (1.0 + 1e-12));
            mass[k] += rho * PI / 6.0 * d * d * d;
            n += 1;
        }
        let largest = rho * PI / 6.0 * {
            let d = p.diameter_range()[1];
            d * d * d
        };
        for m in mass {
            assert!((m - 1.0).abs() <= largest, "class mass {m}");
        }
        // The estimate from the mean volumes is a sampling mean: within 5 % of the draw at
        // this size (thousands of grains).
        let est = grain_count_estimate(&p) as f64;
        assert!(
            (n as f64 - est).abs() < 0.05 * est,
            "{n} grains, {est} estimated"
        );
    }
}
