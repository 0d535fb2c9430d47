//! Random numbers for one pixel sample, a pure function of (seed, pixel, sample index) and
//! the order of the draws, so images are bit-identical for any thread count and any split of
//! the samples into passes.
//!
//! Two kinds ([`SamplerKind`]): the independent sampler (a PCG32 stream per pixel sample) and
//! the Owen-scrambled Sobol sampler (the default, as pbrt-v4's `ZSobolSampler` and Cycles'
//! Sobol-Burley are theirs) (Burley 2020, [`portal_sampling::sobol`]):
//! each call of [`Sampler::next_1d`] or [`Sampler::next_2d`] is the next decision along the
//! path and takes its own group of Sobol dimensions (1 or 2 of them), seeded by (seed, pixel,
//! group number): the pixel's samples `0 .. 2^k` are stratified in each 1D decision and a
//! `(0, k, 2)`-net in each 2D decision; different groups are decorrelated by shuffling the
//! sample index per group (Burley's padding). [`Sampler::next_u64`] stays hashed.

use glam::Vec2;
use portal_sampling::rng::{hash_u64s, splitmix64, Pcg32};
use portal_sampling::sobol;

/// Which random numbers a render draws.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum SamplerKind {
    /// Independent uniform numbers per pixel sample (PCG32).
    Independent,
    /// Owen-scrambled Sobol points per pixel, one dimension group per decision (the
    /// default: at equal cost 1.4-2x less error than independent numbers, docs/bench/sampler).
    #[default]
    Sobol,
}

impl SamplerKind {
    /// Every kind.
    pub const ALL: [SamplerKind; 2] = [SamplerKind::Independent, SamplerKind::Sobol];

    /// The name on the command line and in headers.
    pub fn name(self) -> &'static str {
        match self {
            SamplerKind::Independent => "independent",
            SamplerKind::Sobol => "sobol",
        }
    }

    /// The kind of a [`name`](Self::name).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// Random numbers for one pixel sample.
pub struct Sampler {
    stream: Stream,
}

enum Stream {
    Independent(Pcg32),
    Sobol {
        /// Hash of (seed, pixel): the seed of the pixel's Sobol sequence.
        pixel: u64,
        /// The pixel's sample index: the point of the sequence.
        index: u32,
        /// Groups of dimensions taken so far (decisions drawn).
        group: u64,
    },
}

/// Tells the pixel seeds of the Sobol sampler from the independent sampler's keys.
const SOBOL_TAG: u64 = 0x50b0_15ca_7e5e_ed00;

impl Sampler {
    /// The stream of sample `index` of pixel (`x`, `y`) for render `seed`.
    #[inline]
    pub fn new(kind: SamplerKind, seed: u64, x: u32, y: u32, index: u32) -> Self {
        let pixel = ((y as u64) << 32) | x as u64;
        let stream = match kind {
            SamplerKind::Independent => {
                let key = hash_u64s(&[seed, pixel, index as u64]);
                Stream::Independent(Pcg32::new(key, hash_u64s(&[key, 0x5ca1ab1e])))
            }
            SamplerKind::Sobol => Stream::Sobol { pixel: hash_u64s(&[seed, pixel, SOBOL_TAG]), index, group: 0 },
        };
        Self { stream }
    }

    /// The seed of the next dimension group (one SplitMix64 of the pixel's hash and the
    /// group number: the pixel seed is already a hash).
    #[inline]
    fn next_group(pixel: u64, group: &mut u64) -> u32 {
        let g = *group;
        *group += 1;
        (splitmix64(pixel ^ g) >> 32) as u32
    }

    /// A uniform number in [0, 1).
    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        match &mut self.stream {
            Stream::Independent(rng) => rng.next_f32(),
            Stream::Sobol { pixel, index, group } => {
                let seed = Self::next_group(*pixel, group);
                sobol::sobol_burley::<1>(*index, seed)[0]
            }
        }
    }

    /// Two uniform numbers in [0, 1).
    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        match &mut self.stream {
            Stream::Independent(rng) => Vec2::new(rng.next_f32(), rng.next_f32()),
            Stream::Sobol { pixel, index, group } => {
                let seed = Self::next_group(*pixel, group);
                Vec2::from_array(sobol::sobol_burley::<2>(*index, seed))
            }
        }
    }

    /// 64 random bits (for hashing decisions such as alpha masks); hashed from (seed,
    /// pixel, index, decision) for the Sobol kind, where it takes a decision's place.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        match &mut self.stream {
            Stream::Independent(rng) => ((rng.next_u32() as u64) << 32) | rng.next_u32() as u64,
            Stream::Sobol { pixel, index, group } => {
                let g = *group;
                *group += 1;
                hash_u64s(&[*pixel, g, *index as u64, SOBOL_TAG])
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_independent_stream_is_unchanged() {
        // The PCG32 stream of the default sampler, as it was before kinds existed.
        let key = hash_u64s(&[7, (3u64 << 32) | 5, 11]);
        let mut rng = Pcg32::new(key, hash_u64s(&[key, 0x5ca1ab1e]));
        let mut s = Sampler::new(SamplerKind::Independent, 7, 5, 3, 11);
        assert_eq!(s.next_1d(), rng.next_f32());
        assert_eq!(s.next_2d(), Vec2::new(rng.next_f32(), rng.next_f32()));
        assert_eq!(s.next_u64(), ((rng.next_u32() as u64) << 32) | rng.next_u32() as u64);
    }

    #[test]
    fn sobol_decisions_of_a_pixel_are_stratified_and_nets() {
        for (x, y) in [(0, 0), (17, 3)] {
            let k = 8;
            let samples: Vec<(f32, Vec2, f32, Vec2)> = (0..1u32 << k)
                .map(|i| {
                    let mut s = Sampler::new(SamplerKind::Sobol, 42, x, y, i);
                    (s.next_1d(), s.next_2d(), s.next_1d(), s.next_2d())
                })
                .collect();
            let strata = |v: &mut dyn Iterator<Item = f32>| {
                let mut cells: Vec<usize> = v.map(|u| (u * (1 << k) as f32) as usize).collect();
                cells.sort_unstable();
                cells == (0..1usize << k).collect::<Vec<_>>()
            };
            assert!(strata(&mut samples.iter().map(|s| s.0)));
            assert!(strata(&mut samples.iter().map(|s| s.2)));
            for a in 0..=k {
                for p in [|s: &(f32, Vec2, f32, Vec2)| s.1, |s: &(f32, Vec2, f32, Vec2)| s.3] {
                    let mut cells: Vec<usize> = samples
                        .iter()
                        .map(|s| {
                            let v = p(s);
                            ((v.x * (1 << a) as f32) as usize) << (k - a) | (v.y * (1 << (k - a)) as f32) as usize
                        })
                        .collect();
                    cells.sort_unstable();
                    assert_eq!(cells, (0..1usize << k).collect::<Vec<_>>(), "pixel ({x}, {y}), {a} bits of x");
                }
            }
            // Different decisions are not the same points.
            assert!(samples.iter().any(|s| s.0 != s.2));
        }
    }

    #[test]
    fn sobol_is_a_pure_function_of_seed_pixel_and_index() {
        let draw = |seed, x, y, i| {
            let mut s = Sampler::new(SamplerKind::Sobol, seed, x, y, i);
            (s.next_1d(), s.next_2d(), s.next_u64())
        };
        assert_eq!(draw(1, 2, 3, 4), draw(1, 2, 3, 4));
        assert_ne!(draw(1, 2, 3, 4), draw(2, 2, 3, 4));
        assert_ne!(draw(1, 2, 3, 4), draw(1, 3, 2, 4));
        assert_ne!(draw(1, 2, 3, 4), draw(1, 2, 3, 5));
        assert_eq!(SamplerKind::from_name("sobol"), Some(SamplerKind::Sobol));
        assert_eq!(SamplerKind::default(), SamplerKind::Sobol);
    }
}
