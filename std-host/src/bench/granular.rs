//! The granular chute of the peers' benchmark (`../shared/peers/granular/README.md`),
//! reproduced exactly: the same spheres from the same seeded generator, the same walls, the
//! same spring–dashpot law, the same time step and the same protocol (20,000 steps untimed,
//! then 5,000 timed; touching contacts averaged over six samples of the timed part; mean speed
//! at the end), so that ringnet, LAMMPS and Yade run the same flow side by side.
//!
//! The initial block comes from Python's `random.Random(12345)`, reimplemented here (MT19937
//! seeded by `init_by_array([seed])`, `random()` from two 32-bit draws, `uniform(a, b) =
//! a + (b − a)·random()`), so the spheres are bit for bit those of `gen_chute.py`.

use super::{median, peak_rss, BenchOptions, BenchResult};
use crate::experiments::core_err;
use anyhow::Result;
use ringnet_core::contact::NormalLaw;
use ringnet_core::real::m;
use ringnet_core::{Capacity, Material, Node, Params, Real, Vec3, VecStorage, Wall, World};
use std::time::Instant;

/// Chute length, width (m) and the constants of `gen_chute.py`.
const L: Real = 3.0;
const W: Real = 0.30;
const DMIN: Real = 0.004;
const DMAX: Real = 0.008;
const RHO: Real = 2650.0;
const SPACING: Real = 1.1 * DMAX;
const NY: usize = 33;
const NZ: usize = 10;
const JITTER: Real = 0.3e-3;
const SEED: u32 = 12345;
/// Pair stiffness k_n = k_t, N/m (each material carries twice it: springs in series).
const KN: Real = 1.5e5;
const RESTITUTION: Real = 0.3;
const FRICTION: Real = 0.5;
const DT: Real = 1.0e-5;
const WARM_STEPS: u32 = 20_000;
const TIMED_STEPS: u32 = 5_000;
/// Touching contacts are sampled every this many timed steps (six samples).
const SAMPLE_EVERY: u32 = 1_000;

/// Python's Mersenne Twister (`random.Random`), enough of it for `uniform`.
struct PyRandom {
    mt: [u32; 624],
    index: usize,
}

impl PyRandom {
    /// `random.Random(seed)` for a seed that fits 32 bits.
    fn new(seed: u32) -> PyRandom {
        let mut r = PyRandom {
            mt: [0; 624],
            index: 624,
        };
        r.init_genrand(19_650_218);
        // init_by_array with key = [seed].
        let key = [seed];
        let (mut i, mut j) = (1usize, 0usize);
        for _ in 0..624usize.max(key.len()) {
            let prev = r.mt[i - 1] ^ (r.mt[i - 1] >> 30);
            r.mt[i] = (r.mt[i] ^ prev.wrapping_mul(1_664_525))
                .wrapping_add(key[j])
                .wrapping_add(j as u32);
            i += 1;
            j += 1;
            if i >= 624 {
                r.mt[0] = r.mt[623];
                i = 1;
            }
            if j >= key.len() {
                j = 0;
            }
        }
        for _ in 0..623 {
            let prev = r.mt[i - 1] ^ (r.mt[i - 1] >> 30);
            r.mt[i] = (r.mt[i] ^ prev.wrapping_mul(1_566_083_941)).wrapping_sub(i as u32);
            i += 1;
            if i >= 624 {
                r.mt[0] = r.mt[623];
                i = 1;
            }
        }
        r.mt[0] = 0x8000_0000;
        r
    }

    fn init_genrand(&mut self, s: u32) {
        self.mt[0] = s;
        for i in 1..624 {
            let prev = self.mt[i - 1] ^ (self.mt[i - 1] >> 30);
            self.mt[i] = 1_812_433_253u32.wrapping_mul(prev).wrapping_add(i as u32);
        }
        self.index = 624;
    }

    fn next_u32(&mut self) -> u32 {
        if self.index >= 624 {
            for i in 0..624 {
                let y = (self.mt[i] & 0x8000_0000) | (self.mt[(i + 1) % 624] & 0x7fff_ffff);
                let mut v = self.mt[(i + 397) % 624] ^ (y >> 1);
                if y & 1 == 1 {
                    v ^= 0x9908_b0df;
                }
                self.mt[i] = v;
            }
            self.index = 0;
        }
        let mut y = self.mt[self.index];
        self.index += 1;
        y ^= y >> 11;
        y ^= (y << 7) & 0x9d2c_5680;
        y ^= (y << 15) & 0xefc6_0000;
        y ^ (y >> 18)
    }

    /// `random()`: 53 random bits in [0, 1).
    fn random(&mut self) -> f64 {
        let a = (self.next_u32() >> 5) as f64;
        let b = (self.next_u32() >> 6) as f64;
        (a * 67_108_864.0 + b) / 9_007_199_254_740_992.0
    }

    fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.random()
    }
}

/// `gen_chute.particles(n)`: (x, y, z, d) filled slice by slice from the back wall.
pub(crate) fn particles(n: usize) -> Vec<[Real; 4]> {
    let mut rng = PyRandom::new(SEED);
    let y0 = 0.5 * (W - (NY - 1) as Real * SPACING);
    let mut out = Vec::with_capacity(n);
    let mut i = 0usize;
    while out.len() < n {
        for k in 0..NZ {
            for j in 0..NY {
                if out.len() == n {
                    break;
                }
                let d = rng.uniform(DMIN, DMAX);
                let jx = rng.uniform(-JITTER, JITTER);
                let jy = rng.uniform(-JITTER, JITTER);
                let jz = rng.uniform(-JITTER, JITTER);
                out.push([
                    (i as Real + 0.5) * SPACING + 1e-3 + jx,
                    y0 + j as Real * SPACING + jy,
                    (k as Real + 0.5) * SPACING + 1e-3 + jz,
                    d,
                ]);
            }
        }
        i += 1;
    }
    out
}

/// Storage for the chute of `n` spheres.
fn capacity(n: usize) -> Capacity {
    Capacity {
        nodes: n,
        bonds: 0,
        walls: 5,
        shapes: n,
        pairs: 12 * n,
    }
}

/// Builds the chute of `n` spheres into an empty world.
fn build(w: &mut World<'_>, n: usize) -> Result<()> {
    // Each material carries 2·k_n: two in series give k_n, as for a sphere on a wall.
    let material = Material {
        law: NormalLaw::SpringDashpot {
            normal_stiffness: 2.0 * KN,
            tangential_ratio: 1.0,
        },
        young: 1.0e9,
        poisson: 0.3,
        friction: FRICTION,
        restitution: RESTITUTION,
        rolling: 0.0,
    };
    let m = w.add_material(material).map_err(core_err)?;
    for (point, normal) in [
        (Vec3::ZERO, Vec3::Z),
        (Vec3::ZERO, Vec3::Y),
        (Vec3::new(0.0, W, 0.0), -Vec3::Y),
        (Vec3::ZERO, Vec3::X),
        (Vec3::new(L, 0.0, 0.0), -Vec3::X),
    ] {
        w.add_wall(Wall::plane(point, normal).with_material(m))
            .map_err(core_err)?;
    }
    for [x, y, z, d] in particles(n) {
        w.add_node(Node::sphere(Vec3::new(x, y, z), 0.5 * d, RHO).with_material(m))
            .map_err(core_err)?;
    }
    let t = 30.0 * std::f64::consts::PI / 180.0;
    let mut p = Params::new(DT);
    p.gravity = Vec3::new(9.81 * m::sin(t), 0.0, -9.81 * m::cos(t));
    p.skin = 0.001;
    p.max_contact_speed = 3.0;
    w.set_params(p);
    Ok(())
}

/// Names of the chute scenarios, by sphere count.
pub(super) const SIZES: [(&str, usize); 3] = [
    ("granular_chute_5000", 5_000),
    ("granular_chute_20000", 20_000),
    ("granular_chute_40000", 40_000),
];

/// Runs the chute of `n` spheres by the peers' protocol, `opts.repeats` times (`--quick`:
/// 2,000 + 500 steps).
pub(super) fn bench(name: &str, n: usize, opts: &BenchOptions) -> Result<BenchResult> {
    let (warm, timed) = if opts.quick {
        (2_000, 500)
    } else {
        (WARM_STEPS, TIMED_STEPS)
    };
    let mut secs = Vec::new();
    let mut contacts = Vec::new();
    let (mut speed, mut digest, mut rebuilds, mut candidate_pairs) = (0.0, 0, 0, 0);
    for _ in 0..opts.repeats {
        let mut storage = VecStorage::new(capacity(n));
        let mut w = World::new(storage.buffers(), Params::new(DT)).map_err(core_err)?;
        build(&mut w, n)?;
        w.prepare().map_err(core_err)?;
        w.run_with(warm, &opts.pool).map_err(core_err)?;
        let mut samples = Vec::new();
        rebuilds = 0;
        let t = Instant::now();
        for k in 0..timed {
            let stats = w.step_with(&opts.pool).map_err(core_err)?;
            rebuilds += stats.rebuilt as u64;
            if k % SAMPLE_EVERY == 0 {
                samples.push(stats.active_contacts as f64);
            }
        }
        let elapsed = t.elapsed().as_secs_f64();
        // The sixth sample, at the end of the window (timed steps 1,000 apart from its start).
        samples.push(w.stats().active_contacts as f64);
        secs.push(elapsed);
        contacts.push(samples.iter().sum::<f64>() / samples.len() as f64);
        speed = w.nodes().map(|n| n.vel.length()).sum::<f64>() / n as f64;
        digest = w.digest();
        candidate_pairs = w.pairs().len();
    }
    let s = median(secs);
    let c = median(contacts);
    let sps = timed as f64 / s;
    Ok(BenchResult {
        scenario: name.to_string(),
        threads: opts.pool.threads(),
        steps_per_s: sps,
        realtime_factor: sps * DT,
        node_steps_per_s: sps * n as f64,
        bond_steps_per_s: 0.0,
        contact_steps_per_s: sps * c,
        interaction_steps_per_s: sps * c,
        ns_per_step: 1e9 / sps,
        active_contacts: c,
        peak_rss_bytes: peak_rss(),
        digest: format!("{digest:#018x}"),
        rebuilds,
        candidate_pairs,
        mean_speed_mps: Some(speed),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first values of Python's `random.Random(12345).random()`, and the first sphere of
    /// `gen_chute.particles`, as CPython 3.11 prints them.
    #[test]
    fn python_random_reproduced() {
        let mut r = PyRandom::new(12345);
        let first = [r.random(), r.random(), r.random()];
        assert_eq!(
            first,
            [
                0.41661987254534116,
                0.010169169457068361,
                0.8252065092537432
            ]
        );
        // gen_chute.particles(400)[0] and [399], printed by CPython 3.11 (`repr`): the same
        // bits (a mismatch means the generator or the lattice differs from the peers').
        let p = particles(400);
        assert_eq!(
            p[0],
            [
                0.005106101501674241,
                0.009395123905552232,
                0.005279183913119756,
                0.0056664794901813646
            ]
        );
        assert_eq!(
            p[399],
            [
                0.01442873506578308,
                0.03534367913712719,
                0.02297900601392721,
                0.005604798111078578
            ]
        );
    }
}
