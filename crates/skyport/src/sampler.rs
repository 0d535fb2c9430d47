//! The independent sampler: every pixel sample has its own random stream, determined by
//! (seed, pixel, sample index) alone, so images are bit-identical for any thread count.

use glam::Vec2;
use portal_sampling::rng::{hash_u64s, Pcg32};

/// Random numbers for one pixel sample.
pub struct Sampler {
    rng: Pcg32,
}

impl Sampler {
    /// The stream of sample `index` of pixel (`x`, `y`) for render `seed`.
    #[inline]
    pub fn new(seed: u64, x: u32, y: u32, index: u32) -> Self {
        let key = hash_u64s(&[seed, ((y as u64) << 32) | x as u64, index as u64]);
        Self { rng: Pcg32::new(key, hash_u64s(&[key, 0x5ca1ab1e])) }
    }

    /// A uniform number in [0, 1).
    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        self.rng.next_f32()
    }

    /// Two uniform numbers in [0, 1).
    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        Vec2::new(self.rng.next_f32(), self.rng.next_f32())
    }

    /// 64 random bits (for hashing decisions such as alpha masks).
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        ((self.rng.next_u32() as u64) << 32) | self.rng.next_u32() as u64
    }
}
