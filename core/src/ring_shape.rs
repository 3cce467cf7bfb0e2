//! Ring shape: how a link ring's two diameters move together, as one element on its four
//! link nodes.
//!
//! A ring's wire hardly stretches while it bends, so a ring pulled longer along one diameter
//! narrows across the other: a free ring's change of width follows its change of length
//! along one path. The link ring's diameters ([`crate::ring_loop`]) are two springs that do
//! not know of each other, so where a neighbour holds a ring's side the link ring lengthens
//! without narrowing and feels nothing of that hold. [`ShapeLaw`] couples them: with `Δa`,
//! `Δb` the changes of the two diameters (nodes 0–2 and 1–3) since the ring was built and
//! `u = Δa − Δb`, it holds `h = Δa + Δb − S(u)` near zero, `S` the free ring's path
//! (tabulated, even in `u`, slope +1 past its last knot: one diameter then stretches alone).
//! A free ring follows `S` and feels nothing. Its potential is `s·(½·k·h² + ½·k_c·|c|²)`, the
//! second term holding the two diameters' midpoints together (`c = mid(0, 2) − mid(1, 3)`,
//! the kite mode a shared node can slide into), and `s` the sum of two tabulated scales, one
//! on each diameter's stroke, `s = s_a(Δa) + s_b(Δb)`: a ring resists
//! leaving its path as it resists bending, little while it is round and more as it stiffens
//! towards straight. Elastic and undamped; the forces sum to zero and have no moment.

use crate::error::{Error, Result};
use crate::real::{m, Real, Vec3};

/// Most knots of a shape law's path.
pub const MAX_SHAPE_KNOTS: usize = 12;

/// The coupling of a ring's two diameters: the free ring's path `S(u)`, two stiffnesses and
/// their scales on the two strokes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeLaw {
    knots: [(Real, Real); MAX_SHAPE_KNOTS],
    count: u8,
    scale: [[(Real, Real); MAX_SHAPE_KNOTS]; 2],
    scale_count: [u8; 2],
    /// Stiffness of the coupling `h`, N/m.
    pub stiffness: Real,
    /// Stiffness of the centring `c`, N/m.
    pub centring: Real,
    /// The diameters as built (nodes 0–2, 1–3), m: set when the element is added.
    pub(crate) rest: (Real, Real),
}

/// What a shape law's path must be (the constraint of its [`Error::InvalidParameter`]).
const PATH_RULE: &str = "must be 1 to 12 knots (u, S), u > 0 increasing, every piece's slope \
     within -1..=1, all finite (value: the first knot that is not, or the count)";
/// What a shape law's scale must be.
const SCALE_RULE: &str = "must be 1 to 12 knots (stroke, scale), the stroke >= 0 increasing and \
     the scale >= 0, all finite (value: the first knot that is not, or the count)";

impl ShapeLaw {
    /// A law through the path `knots` `(u, S)` (m), from `(0, 0)`: 1 to [`MAX_SHAPE_KNOTS`] finite
    /// points with `u` increasing and every piece's slope within ±1 (else `InvalidParameter { name:
    /// "ring_shape.path", .. }` naming the first knot that is not); the scales `scale` `(δ, s)` (m,
    /// –) on the strokes of diameters 0–2 and 1–3: each 1 to [`MAX_SHAPE_KNOTS`] finite points, `δ`
    /// ≥ 0 increasing, `s` ≥ 0, the first knot's `s` below it and the last's past it (else
    /// `ring_shape.scale`); the stiffnesses `stiffness` and `centring` (N/m, finite and ≥ 0, else
    /// `InvalidParameter` naming `ring_shape.stiffness` or `ring_shape.centring`).
    pub fn new(
        knots: &[(Real, Real)],
        scale: [&[(Real, Real)]; 2],
        stiffness: Real,
        centring: Real,
    ) -> Result<ShapeLaw> {
        let bad = |value: usize| Error::InvalidParameter {
            name: "ring_shape.path",
            value: value as Real,
            constraint: PATH_RULE,
        };
        if knots.is_empty() || knots.len() > MAX_SHAPE_KNOTS {
            return Err(bad(knots.len()));
        }
        let mut last: (Real, Real) = (0.0, 0.0);
        for (i, &(u, s)) in knots.iter().enumerate() {
            let ok = u.is_finite() && s.is_finite() && u > last.0;
            if !(ok && (s - last.1).abs() <= u - last.0) {
                return Err(bad(i));
            }
            last = (u, s);
        }
        let bad_scale = |value: usize| Error::InvalidParameter {
            name: "ring_shape.scale",
            value: value as Real,
            constraint: SCALE_RULE,
        };
        for table in scale {
            if table.is_empty() || table.len() > MAX_SHAPE_KNOTS {
                return Err(bad_scale(table.len()));
            }
            let mut before = -1.0;
            for (i, &(d, f)) in table.iter().enumerate() {
                if !(d.is_finite() && f.is_finite() && d >= 0.0 && d > before && f >= 0.0) {
                    return Err(bad_scale(i));
                }
                before = d;
            }
        }
        for (name, k) in [
            ("ring_shape.stiffness", stiffness),
            ("ring_shape.centring", centring),
        ] {
            if !(k >= 0.0 && k.is_finite()) {
                return Err(Error::InvalidParameter {
                    name,
                    value: k,
                    constraint: "must be finite and >= 0 (N/m)",
                });
            }
        }
        let mut table = [(0.0, 0.0); MAX_SHAPE_KNOTS];
        table[..knots.len()].copy_from_slice(knots);
        let mut scales = [[(0.0, 0.0); MAX_SHAPE_KNOTS]; 2];
        for (out, table) in scales.iter_mut().zip(scale) {
            out[..table.len()].copy_from_slice(table);
        }
        Ok(ShapeLaw {
            knots: table,
            count: knots.len() as u8,
            scale: scales,
            scale_count: scale.map(|t| t.len() as u8),
            stiffness,
            centring,
            rest: (0.0, 0.0),
        })
    }

    /// The path's knots.
    pub fn knots(&self) -> &[(Real, Real)] {
        &self.knots[..self.count as usize]
    }

    /// The path at `u` and its slope: `(S(u), dS/du)`.
    pub fn path(&self, u: Real) -> (Real, Real) {
        let (x, sign) = if u < 0.0 { (-u, -1.0) } else { (u, 1.0) };
        let mut a = (0.0, 0.0);
        for &b in self.knots() {
            if x <= b.0 {
                let slope = (b.1 - a.1) / (b.0 - a.0);
                return (a.1 + slope * (x - a.0), slope * sign);
            }
            a = b;
        }
        (a.1 + (x - a.0), sign)
    }

    /// The knots of diameter `i`'s scale (0: 0–2, 1: 1–3).
    pub fn scale_knots(&self, i: usize) -> &[(Real, Real)] {
        &self.scale[i][..self.scale_count[i] as usize]
    }

    /// Diameter `i`'s scale at stroke `d` and its slope: `(s(δ), ds/dδ)`.
    pub fn scale(&self, i: usize, d: Real) -> (Real, Real) {
        let knots = self.scale_knots(i);
        let mut a = knots[0];
        if d <= a.0 {
            return (a.1, 0.0);
        }
        for &b in &knots[1..] {
            if d <= b.0 {
                let slope = (b.1 - a.1) / (b.0 - a.0);
                return (a.1 + slope * (d - a.0), slope);
            }
            a = b;
        }
        (a.1, 0.0)
    }

    /// The largest scale (the two tables' largest values summed) and the steepest slope of
    /// the scales' pieces.
    fn scale_bounds(&self) -> (Real, Real) {
        let (mut top, mut steep): (Real, Real) = (0.0, 0.0);
        for i in 0..2 {
            let knots = self.scale_knots(i);
            top += knots.iter().fold(0.0, |t: Real, k| t.max(k.1));
            steep = knots.windows(2).fold(steep, |t, w| {
                t.max(((w[1].1 - w[0].1) / (w[1].0 - w[0].0)).abs())
            });
        }
        (top, steep)
    }

    /// The state at positions `x` (nodes 0, 1, 2, 3).
    fn state(&self, x: &[Vec3]) -> State {
        let (va, vb) = (x[0] - x[2], x[1] - x[3]);
        let (a, b) = (m::sqrt(va.length_squared()), m::sqrt(vb.length_squared()));
        let unit = |v: Vec3, l: Real| if l > 0.0 { v * (1.0 / l) } else { Vec3::ZERO };
        let (da, db) = (a - self.rest.0, b - self.rest.1);
        let (path, slope) = self.path(da - db);
        let h = da + db - path;
        let c = (x[0] + x[2] - x[1] - x[3]) * 0.5;
        let (sa, sb) = (self.scale(0, da), self.scale(1, db));
        State {
            e: (unit(va, a), unit(vb, b)),
            short: a.min(b),
            slope,
            h,
            c,
            scale: sa.0 + sb.0,
            scale_slope: (sa.1, sb.1),
            base: 0.5 * self.stiffness * h * h + 0.5 * self.centring * c.length_squared(),
        }
    }

    /// The nodal forces at positions `x` (nodes 0, 1, 2, 3), N, the potential, J, and the
    /// coupling's force `s·k·h`, N.
    pub(crate) fn forces(&self, x: &[Vec3]) -> ([Vec3; 4], Real, Real) {
        let st = self.state(x);
        let kh = self.stiffness * st.h;
        let fa = st.e.0 * (kh * (1.0 - st.slope));
        let fb = st.e.1 * (kh * (1.0 + st.slope));
        let fc = st.c * (0.5 * self.centring);
        let mut f = [-fa - fc, -fb + fc, fa - fc, fb + fc].map(|v| v * st.scale);
        // The scales' own gradients: −(ds/dΔ)·(½kh² + ½k_c|c|²)·∇Δ on each diameter.
        let diameters = [(st.e.0, st.scale_slope.0), (st.e.1, st.scale_slope.1)];
        for (i, (e, slope)) in diameters.into_iter().enumerate() {
            let g = e * (slope * st.base);
            f[i] -= g;
            f[i + 2] += g;
        }
        (f, st.scale * st.base, st.scale * kh)
    }

    /// A Gershgorin bound of the element's stiffness seen from one node at positions `x`,
    /// N/m: `h`'s gradient is at most 2 a node and 8 in all, the centring's row sums to
    /// `k_c`, the diameters' turning adds `|k·h|·2/l` twice over, and the scale's slope
    /// couples the stroke to both terms' gradients.
    pub(crate) fn stiffness_bound(&self, x: &[Vec3]) -> Real {
        let st = self.state(x);
        let (top, steep) = self.scale_bounds();
        let short = st.short.max(Real::MIN_POSITIVE);
        let kh = (self.stiffness * st.h).abs();
        let gradient = 2.0 * kh + 0.5 * self.centring * m::sqrt(st.c.length_squared());
        top * (16.0 * self.stiffness + self.centring + 4.0 * kh / short)
            + steep * (4.0 * gradient + 2.0 * st.base / short)
    }
}

/// A shape element's state at some positions.
struct State {
    /// Unit vectors along the diameters (0→2's reverse, 1→3's reverse: `x₀ − x₂`, `x₁ − x₃`).
    e: (Vec3, Vec3),
    short: Real,
    slope: Real,
    h: Real,
    c: Vec3,
    scale: Real,
    /// The two scales' slopes.
    scale_slope: (Real, Real),
    /// `½kh² + ½k_c|c|²`, J.
    base: Real,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scale of 1 everywhere.
    const ONE: [(Real, Real); 1] = [(0.0, 1.0)];

    fn square(half: Real) -> [Vec3; 4] {
        [
            Vec3::new(half, 0.0, 0.0),
            Vec3::new(0.0, half, 0.0),
            Vec3::new(-half, 0.0, 0.0),
            Vec3::new(0.0, -half, 0.0),
        ]
    }

    /// The path interpolates, is even in `u`, and goes on at slope +1 past its last knot;
    /// knots with a piece steeper than ±1 or out of order are refused.
    #[test]
    fn the_path_interpolates_is_even_and_continues_at_slope_one() {
        let law = ShapeLaw::new(&[(0.1, 0.05), (0.2, 0.0)], [&ONE, &ONE], 1.0, 0.0).unwrap();
        assert_eq!(law.path(0.05), (0.025, 0.5));
        assert_eq!(law.path(-0.05), (0.025, -0.5));
        let (s, slope) = law.path(0.15);
        assert!((s - 0.025).abs() < 1e-6 && slope == -0.5);
        let (s, slope) = law.path(0.3);
        assert!((s - 0.1).abs() < 1e-6 && slope == 1.0);
        assert!(ShapeLaw::new(&[(0.1, 0.2)], [&ONE, &ONE], 1.0, 0.0).is_err());
        assert!(ShapeLaw::new(&[(0.1, 0.0), (0.1, 0.0)], [&ONE, &ONE], 1.0, 0.0).is_err());
        assert!(ShapeLaw::new(&[(0.1, 0.0)], [&ONE, &ONE], -1.0, 0.0).is_err());
        assert!(ShapeLaw::new(&[], [&ONE, &ONE], 1.0, 0.0).is_err());
        let unordered: &[(Real, Real)] = &[(0.1, 1.0), (0.05, 2.0)];
        assert!(ShapeLaw::new(&[(0.1, 0.0)], [&ONE, unordered], 1.0, 0.0).is_err());
        assert!(ShapeLaw::new(&[(0.1, 0.0)], [&[(0.0, -1.0)], &ONE], 1.0, 0.0).is_err());
        // A scale: the first knot's value below it, linear between, the last's past it.
        let rising: &[(Real, Real)] = &[(0.1, 0.0), (0.3, 2.0)];
        let law = ShapeLaw::new(&[(0.1, 0.0)], [rising, &ONE], 1.0, 0.0).unwrap();
        assert_eq!(law.scale(0, 0.0), (0.0, 0.0));
        let (v, slope) = law.scale(0, 0.2);
        assert!((v - 1.0).abs() < 1e-6 && (slope - 10.0).abs() < 1e-4);
        assert_eq!(law.scale(0, 0.5), (2.0, 0.0));
        assert_eq!(law.scale(1, 0.5), (1.0, 0.0));
    }

    /// The forces are the potential's negative gradient (central differences on every
    /// coordinate of a distorted square, on a rising piece of the scale), sum to zero and have
    /// no moment.
    #[test]
    fn the_forces_are_the_potentials_gradient_and_balance() {
        let (sa, sb) = ([(0.0, 0.5), (0.1, 3.0)], [(0.0, 0.2), (0.05, 0.4)]);
        let path = [(0.05, 0.01), (0.2, -0.03)];
        let mut law = ShapeLaw::new(&path, [&sa, &sb], 2.0e4, 5.0e3).unwrap();
        law.rest = (0.25, 0.25);
        let mut x = square(0.125);
        x[0] += Vec3::new(0.03, 0.01, 0.002);
        x[1] += Vec3::new(-0.004, 0.02, 0.0);
        x[3] += Vec3::new(0.01, -0.001, -0.003);
        let (f, _, _) = law.forces(&x);
        let h = 1e-4;
        for n in 0..4 {
            for axis in 0..3 {
                let mut plus = x;
                let mut minus = x;
                plus[n][axis] += h;
                minus[n][axis] -= h;
                let grad = (law.forces(&plus).1 - law.forces(&minus).1) / (2.0 * h);
                let tol = 1e-3 * f[n].length().max(1.0);
                assert!(
                    (f[n][axis] + grad).abs() < tol,
                    "node {n} axis {axis}: {} against {}",
                    f[n][axis],
                    -grad
                );
            }
        }
        let sum: Vec3 = f.iter().copied().sum();
        let moment: Vec3 = (0..4).map(|n| x[n].cross(f[n])).sum();
        assert!(sum.length() < 1e-3 && moment.length() < 1e-3);
    }

    /// A ring that follows its path (lengthened by `Δa`, narrowed by `S − Δa`) and stays
    /// centred holds nothing; narrowed less, it is pushed back onto the path.
    #[test]
    fn a_ring_on_its_path_feels_nothing() {
        let mut law = ShapeLaw::new(&[(0.2, -0.02)], [&ONE, &ONE], 1.0e4, 1.0e4).unwrap();
        law.rest = (0.25, 0.25);
        // On the path: Δa + Δb = S(Δa − Δb) = −0.1·(Δa − Δb), so Δb = −1.1·Δa/0.9.
        let da = 0.05;
        let db = -1.1 * da / 0.9;
        let mut x = square(0.125);
        x[0].x += 0.5 * da;
        x[2].x -= 0.5 * da;
        x[1].y += 0.5 * db;
        x[3].y -= 0.5 * db;
        let (f, energy, kh) = law.forces(&x);
        assert!(energy < 1e-9 && kh.abs() < 1e-4, "{energy} J, {kh} N");
        assert!(f.iter().all(|v| v.length() < 1e-3));
        // Not narrowed at all: h = Δa − S(Δa) > 0, so the side nodes are pulled in.
        let mut wide = square(0.125);
        wide[0].x += 0.5 * da;
        wide[2].x -= 0.5 * da;
        let (f, _, kh) = law.forces(&wide);
        assert!(kh > 0.0 && f[1].y < 0.0 && f[3].y > 0.0);
    }
}
