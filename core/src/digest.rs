//! A 64-bit FNV-1a digest over the exact bits of the state.
//!
//! Two runs have the same digest only if every hashed value has the same bits, so a
//! digest match is a bit-for-bit match of the state (up to hash collisions).

use crate::real::{Quat, Real, Vec3};

/// Incremental FNV-1a (64-bit) hasher.
#[derive(Clone, Copy, Debug)]
pub struct Digest(u64);

impl Default for Digest {
    fn default() -> Self {
        Self::new()
    }
}

impl Digest {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;

    /// A fresh hasher.
    pub const fn new() -> Self {
        Digest(Self::OFFSET)
    }
    /// Feeds raw bytes.
    pub fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
    }
    /// Feeds a `u32` (little endian).
    pub fn u32(&mut self, x: u32) {
        self.bytes(&x.to_le_bytes());
    }
    /// Feeds a `u64` (little endian).
    pub fn u64(&mut self, x: u64) {
        self.bytes(&x.to_le_bytes());
    }
    /// Feeds the bits of a scalar.
    pub fn real(&mut self, x: Real) {
        self.bytes(&x.to_bits().to_le_bytes());
    }
    /// Feeds the bits of a vector.
    pub fn vec3(&mut self, v: Vec3) {
        self.real(v.x);
        self.real(v.y);
        self.real(v.z);
    }
    /// Feeds the bits of a quaternion.
    pub fn quat(&mut self, q: Quat) {
        self.real(q.x);
        self.real(q.y);
        self.real(q.z);
        self.real(q.w);
    }
    /// The digest so far.
    pub const fn finish(&self) -> u64 {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn fnv1a_known_vectors() {
        // Published FNV-1a 64 test vectors.
        let mut d = Digest::new();
        assert_eq!(d.finish(), 0xcbf29ce484222325);
        d.bytes(b"a");
        assert_eq!(d.finish(), 0xaf63dc4c8601ec8c);
        let mut d = Digest::new();
        d.bytes(b"foobar");
        assert_eq!(d.finish(), 0x85944171f73967e8);
    }
}
