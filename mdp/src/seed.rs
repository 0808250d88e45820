//! Seeding: one root `u64` for a whole run; sub-stream `i` (env `i`, trial `i`, ...) is derived
//! by a fixed hash so results never depend on thread count, sharding or scheduling.
//!
//! `substream(root, i) = splitmix64(splitmix64(root) ^ splitmix64(i + GOLDEN))`, and every
//! random stream is a `Xoshiro256PlusPlus` seeded with `seed_from_u64` (itself splitmix64-based).

use rand::SeedableRng;

/// The random number generator used everywhere in mogt (fast, small state, reproducible).
pub type Rng = rand_xoshiro::Xoshiro256PlusPlus;

/// The 64-bit golden-ratio increment of splitmix64.
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// One round of splitmix64 (Steele, Lea, Flood 2014): a bijective 64-bit mixer.
#[inline]
#[must_use]
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(GOLDEN);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of sub-stream `index` of the run seeded with `root`.
#[inline]
#[must_use]
pub fn substream(root: u64, index: u64) -> u64 {
    splitmix64(splitmix64(root) ^ splitmix64(index.wrapping_add(GOLDEN)))
}

/// A generator seeded from `seed`.
#[inline]
#[must_use]
pub fn rng_from_seed(seed: u64) -> Rng {
    Rng::seed_from_u64(seed)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::panic)]
mod tests {
    use super::*;
    use rand::Rng as _;

    #[test]
    fn splitmix64_matches_reference_values() {
        // Reference outputs of splitmix64 with state 0 (the first two draws).
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
        assert_eq!(splitmix64(GOLDEN), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn substreams_differ_and_are_stable() {
        let a = substream(7, 0);
        let b = substream(7, 1);
        let c = substream(8, 0);
        assert_ne!(a, b);
        assert_ne!(a, c);
        assert_eq!(a, substream(7, 0));
    }

    #[test]
    fn same_seed_same_stream() {
        let mut r1 = rng_from_seed(42);
        let mut r2 = rng_from_seed(42);
        for _ in 0..16 {
            assert_eq!(r1.random::<u64>(), r2.random::<u64>());
        }
    }
}
