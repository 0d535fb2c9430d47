//! Random numbers for the renderer: a PCG32 generator, a seed mixer, and the SplitMix64
//! sequence (for tests and fuzzing: fixed sequences of 64-bit numbers).

use glam::Vec2;

const PCG_MULTIPLIER: u64 = 6_364_136_223_846_793_005;

/// PCG-XSH-RR 64/32 generator (O'Neill 2014, "PCG: A Family of Simple Fast
/// Space-Efficient Statistically Good Algorithms for Random Number Generation", sec. 6.3.1).
///
/// 64-bit LCG state, 32-bit output; `2^63` independent streams. Cheap to create, so a
/// renderer can make one per pixel sample: `Pcg32::new(hash_u64s(&[seed, pixel, sample]), 0)`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pcg32 {
    state: u64,
    increment: u64,
}

impl Pcg32 {
    /// Seeds the generator like the reference `pcg32_srandom_r(seed, stream)`.
    /// Only the low 63 bits of `stream` select the stream.
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut rng = Self {
            state: 0,
            increment: (stream << 1) | 1,
        };
        rng.step();
        rng.state = rng.state.wrapping_add(seed);
        rng.step();
        rng
    }

    #[inline(always)]
    fn step(&mut self) {
        self.state = self
            .state
            .wrapping_mul(PCG_MULTIPLIER)
            .wrapping_add(self.increment);
    }

    /// Next uniformly distributed 32-bit value.
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.step();
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        xorshifted.rotate_right((old >> 59) as u32)
    }

    /// Uniform `f32` in `[0, 1)`: the top 24 bits scaled by `2^-24`, so 1.0 is never returned.
    #[inline]
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
    }

    /// Two independent uniform values in `[0, 1)^2`.
    #[inline]
    pub fn next_vec2(&mut self) -> Vec2 {
        let x = self.next_f32();
        Vec2::new(x, self.next_f32())
    }
}

/// SplitMix64 finaliser (Steele, Lea, Flood 2014, "Fast Splittable Pseudorandom Number Generators").
#[inline]
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The SplitMix64 generator (Steele, Lea, Flood 2014): [`splitmix64`] of a state that
/// advances by the golden-ratio increment. Tiny and fixed, for tests and fuzzing.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next number of the sequence.
    pub fn next_u64(&mut self) -> u64 {
        let z = splitmix64(self.0);
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z
    }

    /// A number in `0..n` (`n > 0`), by the remainder: slightly biased unless `n` is a power
    /// of two, which tests and fuzzing do not mind.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// Hashes a sequence of integers (e.g. `[seed, pixel, sample_index]`) into one well-mixed
/// seed by chaining [`splitmix64`]; order and length matter.
#[inline]
pub fn hash_u64s(values: &[u64]) -> u64 {
    values
        .iter()
        .fold(splitmix64(values.len() as u64), |hash, &value| {
            splitmix64(hash ^ value)
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_reference_pcg32_demo() {
        // First outputs of the reference pcg32-demo with seed 42, stream 54.
        let mut rng = Pcg32::new(42, 54);
        let expected = [
            0xa15c02b7u32,
            0x7b47f409,
            0xba1d3330,
            0x83d2f293,
            0xbfa4784b,
            0xcbed606e,
        ];
        for e in expected {
            assert_eq!(rng.next_u32(), e);
        }
    }

    #[test]
    fn next_f32_stays_below_one() {
        let max = (u32::MAX >> 8) as f32 * (1.0 / (1u32 << 24) as f32);
        assert!(max < 1.0);
        let mut rng = Pcg32::new(7, 0);
        for _ in 0..100_000 {
            let x = rng.next_f32();
            assert!((0.0..1.0).contains(&x));
        }
    }

    #[test]
    fn hash_depends_on_every_input_and_order() {
        let a = hash_u64s(&[1, 2, 3]);
        assert_eq!(a, hash_u64s(&[1, 2, 3]));
        assert_ne!(a, hash_u64s(&[1, 3, 2]));
        assert_ne!(a, hash_u64s(&[1, 2, 4]));
        assert_ne!(hash_u64s(&[0]), hash_u64s(&[0, 0]));
        assert_ne!(hash_u64s(&[]), hash_u64s(&[0]));
    }

    #[test]
    fn splitmix64_matches_the_reference_sequence() {
        // First outputs of the reference splitmix64.c seeded with 1234567.
        let mut rng = SplitMix64(1234567);
        for e in [6457827717110365317u64, 3203168211198807973, 9817491932198370423, 4593380528125082431, 16408922859458223821] {
            assert_eq!(rng.next_u64(), e);
        }
    }

    #[test]
    fn streams_differ() {
        let mut a = Pcg32::new(1, 1);
        let mut b = Pcg32::new(1, 2);
        let same = (0..64).filter(|_| a.next_u32() == b.next_u32()).count();
        assert!(same < 2);
    }
}
