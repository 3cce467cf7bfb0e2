//! Seeded, counter-based pseudo-random numbers for sensor noise.
//!
//! A draw is a pure function of `(seed, stream, counter)`: the stream key is derived from the
//! seed and the stream id by the SplitMix64 finaliser, and the `counter`-th draw of a stream is
//! the SplitMix64 output at that position of the key's sequence,
//! `mix(key + (counter + 1) · γ)` with γ = 0x9E37_79B9_7F4A_7C15. So
//! * the same seed and stream give the same bits on every target and in both precisions'
//!   integer draws (the Gaussian draws then differ only by the precision of the arithmetic);
//! * different seeds or streams give sequences that are, for practical purposes, independent
//!   (SplitMix64 passes BigCrush; the key derivation decorrelates neighbouring seeds);
//! * a stream can be repositioned ([`Rng::seek`]) without drawing the numbers in between.

use crate::real::{m, Real, PI};

const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// The SplitMix64 output function (Stafford's "mix13" variant).
#[inline]
const fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The `counter`-th 64-bit draw of stream `stream` under `seed` (stateless form of [`Rng`]).
#[inline]
pub const fn draw(seed: u64, stream: u64, counter: u64) -> u64 {
    let key = mix(seed ^ mix(stream.wrapping_add(0x6A09_E667_F3BC_C909)));
    mix(key.wrapping_add(counter.wrapping_add(1).wrapping_mul(GAMMA)))
}

/// A counter-based random stream: a key and the position of the next draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Rng {
    seed: u64,
    stream: u64,
    counter: u64,
}

impl Rng {
    /// Stream `stream` of seed `seed`, positioned at its first draw.
    pub const fn new(seed: u64, stream: u64) -> Self {
        Rng {
            seed,
            stream,
            counter: 0,
        }
    }
    /// Moves to draw number `counter`.
    pub fn seek(&mut self, counter: u64) {
        self.counter = counter;
    }
    /// Position of the next draw.
    pub const fn position(&self) -> u64 {
        self.counter
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let x = draw(self.seed, self.stream, self.counter);
        self.counter = self.counter.wrapping_add(1);
        x
    }
    /// Uniform in `[0, 1)`, with the full mantissa of [`Real`] (53 bits in f64, 24 in f32).
    pub fn uniform(&mut self) -> Real {
        let bits = Real::MANTISSA_DIGITS;
        let x = self.next_u64() >> (64 - bits);
        x as Real / (1u64 << bits) as Real
    }
    /// Standard normal deviate (mean 0, variance 1) by the Box–Muller transform with libm.
    /// Uses two draws; the second Box–Muller value is discarded so that every deviate is a
    /// function of its own two counters.
    pub fn gaussian(&mut self) -> Real {
        // u1 in (0, 1]: never ln(0).
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        m::sqrt(-2.0 * m::ln(u1)) * m::cos(2.0 * PI * u2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_bits_and_seek() {
        let mut a = Rng::new(7, 3);
        let mut b = Rng::new(7, 3);
        let xs: [u64; 8] = core::array::from_fn(|_| a.next_u64());
        let ys: [u64; 8] = core::array::from_fn(|_| b.next_u64());
        assert_eq!(xs, ys);
        b.seek(5);
        assert_eq!(b.next_u64(), xs[5]);
        assert_eq!(draw(7, 3, 2), xs[2]);
    }

    #[test]
    fn splitmix_reference_value() {
        // mix() is the SplitMix64 finaliser: splitmix64 seeded with 0 gives this first output.
        assert_eq!(mix(GAMMA), 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn gaussian_moments() {
        let mut r = Rng::new(1, 0);
        let n = 20_000;
        let (mut s, mut s2) = (0.0 as Real, 0.0 as Real);
        for _ in 0..n {
            let g = r.gaussian();
            s += g;
            s2 += g * g;
        }
        let mean = s / n as Real;
        let var = s2 / n as Real - mean * mean;
        // Standard errors: mean 1/sqrt(n) = 0.007, variance sqrt(2/n) = 0.01.
        assert!(mean.abs() < 0.03, "mean {mean}");
        assert!((var - 1.0).abs() < 0.04, "var {var}");
    }
}
