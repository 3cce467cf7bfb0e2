//! What the flume's instruments and summary measure on the grains (the ground truth): the
//! flow surface under a laser's ray, the flow front, the released mass and the deposit.
//!
//! Definitions (docs/flume.md):
//! * **surface height** under a ray normal to the base at (x, y): the highest point where the
//!   ray meets a grain sphere, above the base; 0 where it meets none (the base itself);
//! * **front**: the position along the flume ahead of which lies `FRONT_MASS` (0.5 %) of the
//!   release's mass, so that a few saltating grains ahead of the flow are not its front;
//! * **deposit height**: the highest grain top over the `DEPOSIT_ZONE_M` (0.3 m) upstream of
//!   the barrier's face, normal to the base.

use ringnet_core::World;

/// Mass fraction ahead of the front.
pub const FRONT_MASS: f64 = 0.005;
/// Stretch upstream of the barrier whose highest grain top is the deposit height, m.
pub const DEPOSIT_ZONE_M: f64 = 0.3;

/// Each grain's radius and mass (they do not change), read once from the world.
pub struct Sizes {
    radius: Vec<f64>,
    mass: Vec<f64>,
}

impl Sizes {
    /// The sizes of `w`'s grains, its first `grains` nodes.
    pub fn of(w: &World<'_>, grains: usize) -> Self {
        let nodes: Vec<_> = w.nodes().take(grains).collect();
        Sizes {
            radius: nodes.iter().map(|n| n.radius).collect(),
            mass: nodes.iter().map(|n| n.mass).collect(),
        }
    }

    /// How many grains.
    pub fn count(&self) -> usize {
        self.radius.len()
    }
}

/// The grains of a world at one instant.
pub struct Grains<'a, 'b> {
    w: &'a World<'b>,
    sizes: &'a Sizes,
}

impl<'a, 'b> Grains<'a, 'b> {
    /// The grains of `w`, of the sizes `sizes`.
    pub fn of(w: &'a World<'b>, sizes: &'a Sizes) -> Self {
        Grains { w, sizes }
    }

    /// Surface height under the ray normal to the base at (x, y), m.
    pub fn surface_height(&self, x: f64, y: f64) -> f64 {
        let mut top: f64 = 0.0;
        for i in 0..self.sizes.radius.len() {
            let p = self.w.position(i);
            let dx = p.x - x;
            let r = self.sizes.radius[i];
            if dx.abs() >= r {
                continue;
            }
            let dy = p.y - y;
            let rho2 = dx * dx + dy * dy;
            if rho2 < r * r {
                top = top.max(p.z + (r * r - rho2).sqrt());
            }
        }
        top
    }

    /// The front position along the flume, m (module doc).
    pub fn front_x(&self) -> f64 {
        let mut xs: Vec<(f64, f64)> = (0..self.sizes.radius.len())
            .map(|i| (self.w.position(i).x, self.sizes.mass[i]))
            .collect();
        xs.sort_by(|a, b| b.0.total_cmp(&a.0));
        let total: f64 = xs.iter().map(|g| g.1).sum();
        let mut ahead = 0.0;
        for (x, m) in xs {
            ahead += m;
            if ahead >= FRONT_MASS * total {
                return x;
            }
        }
        0.0
    }

    /// Mass of the grains past `x`, kg.
    pub fn mass_beyond(&self, x: f64) -> f64 {
        (0..self.sizes.radius.len())
            .filter(|&i| self.w.position(i).x > x)
            .map(|i| self.sizes.mass[i])
            .sum()
    }

    /// Total mass, kg.
    pub fn mass(&self) -> f64 {
        (0..self.sizes.radius.len())
            .map(|i| self.sizes.mass[i])
            .sum()
    }

    /// The deposit height upstream of a barrier face at `x_face` (module doc), m.
    pub fn deposit_height(&self, x_face: f64) -> f64 {
        (0..self.sizes.radius.len())
            .filter(|&i| {
                let x = self.w.position(i).x;
                x <= x_face && x >= x_face - DEPOSIT_ZONE_M
            })
            .map(|i| self.w.position(i).z + self.sizes.radius[i])
            .fold(0.0, f64::max)
    }

    /// Grains that left the flume sideways, through the base or up its head (by more than
    /// their radius): none may. (Past its end is allowed: grains may overtop a barrier.)
    pub fn escaped(&self, width: f64) -> usize {
        (0..self.sizes.radius.len())
            .filter(|&i| {
                let p = self.w.position(i);
                let r = self.sizes.radius[i];
                !(p.x > -r && p.y > -r && p.y < width + r && p.z > -r)
            })
            .count()
    }

    /// The deposit's side view: the highest grain top in each `bin`-long stretch of the
    /// flume from `x0` to `x1`, (stretch centre, height) in m; 0 where a stretch is empty.
    pub fn profile(&self, x0: f64, x1: f64, bin: f64) -> Vec<(f64, f64)> {
        let n = ((x1 - x0) / bin).ceil().max(1.0) as usize;
        let mut top = vec![0.0f64; n];
        for i in 0..self.sizes.radius.len() {
            let p = self.w.position(i);
            let k = ((p.x - x0) / bin).floor();
            if k >= 0.0 && (k as usize) < n {
                let t = &mut top[k as usize];
                *t = t.max(p.z + self.sizes.radius[i]);
            }
        }
        top.into_iter()
            .enumerate()
            .map(|(k, h)| (x0 + (k as f64 + 0.5) * bin, h))
            .collect()
    }
}
