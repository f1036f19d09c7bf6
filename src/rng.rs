//! The named, portable RNG and its streams.
//!
//! Every stochastic function takes `rng: &mut R`; library code never uses a global RNG.
//! A run has one `seed: u64`; each chain, scan or stage draws from its own stream,
//! derived from the seed, a stage name and an index, so results do not depend on how
//! rayon splits the work.

use rand_chacha::rand_core::SeedableRng;

/// The generator used everywhere: ChaCha8, portable across platforms and versions.
pub type Rng = rand_chacha::ChaCha8Rng;

/// The stream for `(seed, stage, index)`: independent of thread count and call order.
pub fn stream(seed: u64, stage: &str, index: u64) -> Rng {
    let mut rng = Rng::seed_from_u64(seed);
    // Stream ids separate stages and indices without any shared state.
    rng.set_stream(fnv1a(stage.as_bytes()) ^ index.rotate_left(32));
    rng
}

/// FNV-1a, a fixed hash so stream ids are stable across Rust versions.
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng as _;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: u64 = stream(7, "ransac", 0).random();
        let b: u64 = stream(7, "ransac", 0).random();
        let c: u64 = stream(7, "ransac", 1).random();
        let d: u64 = stream(7, "gibbs", 0).random();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
    }

    #[test]
    fn golden_first_draw() {
        // Pins the generator: a change of RNG or stream derivation breaks every golden file.
        let x: u64 = stream(42, "golden", 3).random();
        assert_eq!(x, 6_658_565_125_872_909_271);
    }
}
