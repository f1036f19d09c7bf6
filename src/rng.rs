//! The named, portable RNG and its streams.
//!
//! Every stochastic step takes `rng: &mut R`; library code never uses a global RNG.
//! A run has one `seed: u64`; each chain, scan or stage draws from its own stream,
//! derived from the seed, a stage name and an index, so results do not depend on how
//! rayon splits the work. Where work is split further (a placer into its sampler's
//! chains), a [`Stream`] is passed, not a generator nor a number drawn from one.

use rand_chacha::rand_core::SeedableRng;

/// The generator used everywhere: ChaCha8, portable across platforms and versions.
pub type Rng = rand_chacha::ChaCha8Rng;

/// The stream for `(seed, stage, index)`: independent of thread count and call order.
/// The same as `Stream::root(seed).child(stage, index).rng()`.
pub fn stream(seed: u64, stage: &str, index: u64) -> Rng {
    Stream::root(seed).child(stage, index).rng()
}

/// The name of a random stream, passed where a generator would be split: a value,
/// never a generator's state, so what a stream draws does not depend on what was drawn
/// before it (like a key of a counter-based generator).
///
/// A run starts at [`Stream::root`] (the user's seed). [`Stream::child`] names a
/// sub-stream by a stage and an index: a root's children are ChaCha8 keyed by the seed
/// on stream id `fnv1a(stage) ^ index.rotate_left(32)`; a deeper child is keyed by
/// [`Stream::key`] of its parent, the first word of the parent's keystream. A stream
/// is either opened ([`Stream::rng`]) or split into children, not both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Stream {
    /// The ChaCha8 key, as `Rng::seed_from_u64`.
    seed: u64,
    /// The ChaCha8 stream id; None for a root.
    id: Option<u64>,
}

impl Stream {
    /// The root of a run with seed `seed`.
    pub const fn root(seed: u64) -> Stream {
        Stream { seed, id: None }
    }

    /// Sub-stream `index` of stage `stage`.
    pub fn child(&self, stage: &str, index: u64) -> Stream {
        Stream {
            seed: self.key(),
            // Stream ids separate stages and indices without any shared state.
            id: Some(fnv1a(stage.as_bytes()) ^ index.rotate_left(32)),
        }
    }

    /// The number that keys this stream's children: a root's seed, or the first word
    /// of the stream. Recorded as a trained model's seed.
    pub fn key(&self) -> u64 {
        match self.id {
            None => self.seed,
            Some(_) => rand_chacha::rand_core::RngCore::next_u64(&mut self.rng()),
        }
    }

    /// The generator of this stream, from its start (a root: ChaCha8 stream 0).
    pub fn rng(&self) -> Rng {
        let mut rng = Rng::seed_from_u64(self.seed);
        if let Some(id) = self.id {
            rng.set_stream(id);
        }
        rng
    }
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
    fn a_child_is_keyed_by_its_parent_not_by_what_was_drawn() {
        let run = Stream::root(7).child("arrange", 0);
        // A root's children are the plain streams.
        assert_eq!(
            run.rng().random::<u64>(),
            stream(7, "arrange", 0).random::<u64>()
        );
        // A deeper child: keyed by the parent's first word, on its own stream id.
        let key: u64 = stream(7, "arrange", 0).random();
        assert_eq!(run.key(), key);
        let a: u64 = run.child("gibbs", 1).rng().random();
        assert_eq!(a, stream(key, "gibbs", 1).random::<u64>());
        // Children of one parent differ; naming them twice gives the same stream.
        assert_ne!(a, run.child("gibbs", 0).rng().random::<u64>());
        assert_eq!(a, run.child("gibbs", 1).rng().random::<u64>());
        assert_eq!(Stream::root(7).key(), 7);
    }

    #[test]
    fn golden_first_draw() {
        // Pins the generator: a change of RNG or stream derivation breaks every golden file.
        let x: u64 = stream(42, "golden", 3).random();
        assert_eq!(x, 6_658_565_125_872_909_271);
    }
}
