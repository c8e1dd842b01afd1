//! Seeded, portable random generators.
//!
//! Every random result in `cardespot` is a function of an explicit seed. The generator is
//! Xoshiro256++ (portable across platforms and `rand` versions, unlike `StdRng`); independent
//! streams are derived from a seed and stream indices by SplitMix64 mixing, so work split across
//! threads draws the same numbers whatever the thread count.

use rand::SeedableRng;

pub(crate) mod keys;
pub(crate) mod unit_bits;

/// The crate's random generator, Xoshiro256++: every random stream of the library (a DESPOT
/// scenario's at one depth, an importance query's, an episode's world) is one, seeded by
/// [`stream`].
pub type Stream = rand::rngs::Xoshiro256PlusPlus;

/// SplitMix64's finaliser: a bijective mix of 64 bits.
#[inline]
pub(crate) fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of stream `(a, b)` derived from `seed`.
///
/// ```
/// use cardespot::rng::derive_seed;
/// assert_eq!(derive_seed(7, 1, 2), derive_seed(7, 1, 2));
/// assert_ne!(derive_seed(7, 1, 2), derive_seed(7, 2, 1));
/// ```
#[inline]
pub fn derive_seed(seed: u64, a: u64, b: u64) -> u64 {
    derive_seed_from_prefix(seed_prefix(seed, a), b)
}

/// The part of [`derive_seed`]`(seed, a, b)` that does not depend on `b`: with
/// [`derive_seed_from_prefix`], streams `(a, b)` for many `b` cost one mix each.
///
/// ```
/// use cardespot::rng::{derive_seed, derive_seed_from_prefix, seed_prefix};
/// assert_eq!(derive_seed_from_prefix(seed_prefix(7, 1), 2), derive_seed(7, 1, 2));
/// ```
#[inline]
pub fn seed_prefix(seed: u64, a: u64) -> u64 {
    mix64(mix64(seed) ^ a)
}

/// [`derive_seed`]`(seed, a, b)` from [`seed_prefix`]`(seed, a)`.
#[inline]
pub fn derive_seed_from_prefix(prefix: u64, b: u64) -> u64 {
    mix64(prefix ^ b.wrapping_mul(0xD6E8_FEB8_6659_FD93))
}

/// A generator for stream `(a, b)` of `seed`.
#[inline]
pub fn stream(seed: u64, a: u64, b: u64) -> Stream {
    Stream::seed_from_u64(derive_seed(seed, a, b))
}

/// A hash of `value` that is the same on every platform and in every run (FNV-1a over the
/// bytes its `Hash` impl writes, integers of every width as little-endian 64- or 128-bit
/// values, then mixed): for deriving seeds from values such as observations. It depends on
/// the `Hash` impls of the types hashed, which a new Rust version could in principle change.
///
/// ```
/// use cardespot::rng::stable_hash;
/// assert_eq!(stable_hash(&(3u8, true)), stable_hash(&(3u8, true)));
/// assert_ne!(stable_hash(&1u32), stable_hash(&2u32));
/// ```
pub fn stable_hash<T: std::hash::Hash + ?Sized>(value: &T) -> u64 {
    let mut h = Fnv1a(0xcbf2_9ce4_8422_2325);
    value.hash(&mut h);
    mix64(h.0)
}

struct Fnv1a(u64);

impl std::hash::Hasher for Fnv1a {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    // Integers hash by their little-endian bytes, whatever the platform's byte order.
    fn write_u16(&mut self, i: u16) {
        self.write(&i.to_le_bytes());
    }
    fn write_u32(&mut self, i: u32) {
        self.write(&i.to_le_bytes());
    }
    fn write_u64(&mut self, i: u64) {
        self.write(&i.to_le_bytes());
    }
    fn write_usize(&mut self, i: usize) {
        self.write(&(i as u64).to_le_bytes());
    }
    fn write_i16(&mut self, i: i16) {
        self.write(&i.to_le_bytes());
    }
    fn write_i32(&mut self, i: i32) {
        self.write(&i.to_le_bytes());
    }
    fn write_i64(&mut self, i: i64) {
        self.write(&i.to_le_bytes());
    }
    fn write_isize(&mut self, i: isize) {
        self.write(&(i as i64).to_le_bytes());
    }
    fn write_u128(&mut self, i: u128) {
        self.write(&i.to_le_bytes());
    }
    fn write_i128(&mut self, i: i128) {
        self.write(&i.to_le_bytes());
    }
}
