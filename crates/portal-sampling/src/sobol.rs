//! Owen-scrambled Sobol points by hashing (Burley 2020, "Practical Hash-based Owen
//! Scrambling", JCGT 9(4)): the construction of pbrt-v4's samplers and Cycles' Sobol-Burley.
//!
//! * [`sobol_u32`]: the first [`SOBOL_DIMENSIONS`] dimensions of the Sobol sequence as
//!   32-bit fixed-point numbers, from generator matrices derived (at compile time) from
//!   primitive polynomials and initial direction numbers: dimension 0 is the van der Corput
//!   sequence (the bit-reversed index), dimensions 1, 2, 3 use the polynomials `x + 1`,
//!   `x^2 + x + 1`, `x^3 + x + 1` with the initial direction numbers `m = 1`; `1, 3`;
//!   `1, 3, 1` of Joe and Kuo's table (2008, "Constructing Sobol sequences with better
//!   two-dimensional projections", SIAM J. Sci. Comput. 30(5); file `new-joe-kuo-6.21201`,
//!   its dimensions 2 to 4). The first `2^k` points of dimensions 0 and 1 form a
//!   `(0, k, 2)`-net in base 2, and every dimension alone is stratified: each interval
//!   `[j / 2^k, (j + 1) / 2^k)` holds exactly one of them.
//! * [`nested_uniform_scramble`]: a hash-based Owen (nested uniform) scramble of the bits of
//!   a fixed-point number, Burley's improved Laine-Karras permutation
//!   ([`laine_karras_permutation`]) applied to the bit-reversed value. An Owen scramble
//!   keeps every `(t, m, s)`-net a net and every stratification stratified.
//! * [`sobol_burley`]: Burley's sampler: the sample index is itself shuffled by a nested
//!   uniform scramble (seeded per group of dimensions), so that the first `2^k` shuffled
//!   indices are again an aligned block of `2^k` Sobol indices (still a net), but successive
//!   groups of dimensions drawn with different seeds are decorrelated ("padding", Burley
//!   sec. 5). A path tracer takes one seed per 1D or 2D decision along the path.
//!
//! Outputs are `f32` in `[0, 1)` ([`to_unit_f32`]: the top 24 bits, so 1.0 never comes out).

use crate::rng::splitmix64;

/// How many Sobol dimensions [`sobol_u32`] provides.
pub const SOBOL_DIMENSIONS: usize = 4;

/// (degree `s`, middle coefficients `a` (bit `s - 1 - i` is the coefficient of `x^(s - i)`),
/// initial direction numbers `m_1 ..= m_s`) of dimensions 1, 2, 3 (Joe and Kuo 2008).
const POLYNOMIALS: [(usize, u32, [u32; 3]); SOBOL_DIMENSIONS - 1] = [(1, 0, [1, 0, 0]), (2, 1, [1, 3, 0]), (3, 1, [1, 3, 1])];

/// The 32 direction numbers (columns of the generator matrix, as fixed-point numbers
/// `m_k / 2^k`) of dimension `dim` (`1 ..= 3`).
const fn directions(dim: usize) -> [u32; 32] {
    let (s, a, init) = POLYNOMIALS[dim - 1];
    let mut m = [0u32; 33]; // m[k] for k in 1..=32; m_k < 2^k, so m_32 fits after truncation
    let mut k = 1;
    while k <= 32 {
        if k <= s {
            m[k] = init[k - 1];
        } else {
            // m_k = 2 a_1 m_{k-1} ^ 4 a_2 m_{k-2} ^ ... ^ 2^(s-1) a_{s-1} m_{k-s+1} ^ 2^s m_{k-s} ^ m_{k-s}
            let mut v = m[k - s] ^ (m[k - s].wrapping_shl(s as u32));
            let mut i = 1;
            while i < s {
                if (a >> (s - 1 - i)) & 1 == 1 {
                    v ^= m[k - i].wrapping_shl(i as u32);
                }
                i += 1;
            }
            m[k] = v;
        }
        k += 1;
    }
    let mut out = [0u32; 32];
    let mut k = 1;
    while k <= 32 {
        out[k - 1] = m[k].wrapping_shl(32 - k as u32);
        k += 1;
    }
    out
}

/// Generator matrices of dimensions 1 ..= 3 (dimension 0 is the bit reversal).
const MATRICES: [[u32; 32]; SOBOL_DIMENSIONS - 1] = [directions(1), directions(2), directions(3)];

/// The matrix-vector product by bytes: `table[j][b]` is the XOR of the directions of the bits
/// of byte value `b` at byte `j` of the index, so a point is 4 look-ups (shuffled indices use
/// all 32 bits, and a bit loop with its branches costs several times as much).
const fn byte_tables(matrix: &[u32; 32]) -> [[u32; 256]; 4] {
    let mut t = [[0u32; 256]; 4];
    let mut j = 0;
    while j < 4 {
        let mut b = 1usize;
        while b < 256 {
            // Lowest set bit of b, and b without it (already filled in).
            let low = b.trailing_zeros() as usize;
            t[j][b] = t[j][b & (b - 1)] ^ matrix[8 * j + low];
            b += 1;
        }
        j += 1;
    }
    t
}

/// [`byte_tables`] of dimensions 1 ..= 3 (12 KiB, built at compile time).
static TABLES: [[[u32; 256]; 4]; SOBOL_DIMENSIONS - 1] = [byte_tables(&MATRICES[0]), byte_tables(&MATRICES[1]), byte_tables(&MATRICES[2])];

/// The generator matrix of Sobol dimension `dim` (1 ..= 3; dimension 0 is the bit
/// reversal): column `bit` is what bit `bit` of the index XORs in, so that
/// [`sobol_u32`] is the XOR of the columns of the index's set bits. For a port of the
/// sequence to another processor (a GPU shader).
pub fn generator_matrix(dim: usize) -> Option<[u32; 32]> {
    (1..SOBOL_DIMENSIONS).contains(&dim).then(|| MATRICES[dim - 1])
}

/// Point `index` of Sobol dimension `dim` as a 32-bit fixed-point number (value `/ 2^32`).
/// `dim` must be below [`SOBOL_DIMENSIONS`]; larger ones are taken modulo it.
#[inline]
pub fn sobol_u32(index: u32, dim: usize) -> u32 {
    let dim = dim % SOBOL_DIMENSIONS;
    if dim == 0 {
        return index.reverse_bits();
    }
    let t = &TABLES[dim - 1];
    let [b0, b1, b2, b3] = index.to_le_bytes();
    t[0][b0 as usize] ^ t[1][b1 as usize] ^ t[2][b2 as usize] ^ t[3][b3 as usize]
}

/// [`sobol_u32`] the slow way, bit by bit (the tests check the tables against it).
#[cfg(test)]
fn sobol_u32_by_bits(index: u32, dim: usize) -> u32 {
    let matrix = &MATRICES[dim - 1];
    (0..32).filter(|&bit| (index >> bit) & 1 == 1).fold(0, |x, bit| x ^ matrix[bit])
}

/// Burley's (2020, sec. 4) improved Laine-Karras permutation of `x` under `seed`: each bit is
/// flipped by a function of the lower bits and the seed only, so on bit-reversed values it is
/// a nested uniform (Owen) scramble.
#[inline]
pub fn laine_karras_permutation(mut x: u32, seed: u32) -> u32 {
    x ^= x.wrapping_mul(0x3d20_adea);
    x = x.wrapping_add(seed);
    x = x.wrapping_mul((seed >> 16) | 1);
    x ^= x.wrapping_mul(0x0552_6c56);
    x ^= x.wrapping_mul(0x53a2_2864);
    x
}

/// Hash-based Owen scramble of the 32-bit fixed-point number `x`: each bit is flipped by a
/// function of the bits above it and `seed`. A bijection of `u32`.
#[inline]
pub fn nested_uniform_scramble(x: u32, seed: u32) -> u32 {
    laine_karras_permutation(x.reverse_bits(), seed).reverse_bits()
}

/// A 32-bit seed for dimension `dim` of the group seeded by `seed`.
#[inline]
fn dimension_seed(seed: u32, dim: usize) -> u32 {
    (splitmix64(((seed as u64) << 8) | dim as u64) >> 32) as u32
}

/// Point `index` of Sobol dimension `dim`, Owen-scrambled with `seed`, in fixed point.
#[inline]
pub fn owen_scrambled_sobol_u32(index: u32, dim: usize, seed: u32) -> u32 {
    nested_uniform_scramble(sobol_u32(index, dim), dimension_seed(seed, dim))
}

/// Burley's sampler: dimensions `0 .. N` (`N` at most [`SOBOL_DIMENSIONS`]) of sample `index`
/// of the group seeded by `seed`: the index shuffled by a nested uniform scramble, then each
/// dimension Owen-scrambled. For any `k`, the samples `0 .. 2^k` project onto dimensions 0 and
/// 1 as a `(0, k, 2)`-net and onto each dimension as one point per interval of length `2^-k`.
#[inline]
pub fn sobol_burley<const N: usize>(index: u32, seed: u32) -> [f32; N] {
    let shuffled = nested_uniform_scramble(index, seed);
    let mut out = [0.0; N];
    for (dim, v) in out.iter_mut().enumerate() {
        *v = to_unit_f32(owen_scrambled_sobol_u32(shuffled, dim, seed));
    }
    out
}

/// A 32-bit fixed-point number as an `f32` in `[0, 1)`: its top 24 bits times `2^-24`.
#[inline]
pub fn to_unit_f32(x: u32) -> f32 {
    (x >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whether the 2D points (fixed point) form a `(0, k, 2)`-net in base 2: for every split
    /// of `k` bits into `a` bits of x and `k - a` bits of y, each of the `2^k` elementary
    /// boxes holds exactly one point.
    fn is_net(points: &[(u32, u32)], k: u32) -> bool {
        assert_eq!(points.len(), 1 << k);
        (0..=k).all(|a| {
            let mut seen = vec![false; 1 << k];
            points.iter().all(|&(x, y)| {
                let cell = ((x as u64 >> (32 - a)) << (k - a)) as usize | (y as u64 >> (32 - (k - a))) as usize;
                !std::mem::replace(&mut seen[cell], true)
            })
        })
    }

    fn is_stratified(values: &[u32], k: u32) -> bool {
        let mut seen = vec![false; 1 << k];
        values.iter().all(|&x| !std::mem::replace(&mut seen[(x as u64 >> (32 - k)) as usize], true))
    }

    #[test]
    fn direction_numbers_match_the_known_start_of_the_sequence() {
        // Dimension 1 (x + 1): m_k = 1, 3, 5, 15, 17, 51 (the Pascal triangle mod 2).
        let m: Vec<u32> = (0..6).map(|k| MATRICES[0][k] >> (31 - k)).collect();
        assert_eq!(m, [1, 3, 5, 15, 17, 51]);
        // Sobol points 0..8 of dimensions 0 and 1 (times 8): x_i = XOR of the directions of i's bits.
        let d0: Vec<u32> = (0..8).map(|i| sobol_u32(i, 0) >> 29).collect();
        let d1: Vec<u32> = (0..8).map(|i| sobol_u32(i, 1) >> 29).collect();
        assert_eq!(d0, [0, 4, 2, 6, 1, 5, 3, 7]);
        assert_eq!(d1, [0, 4, 6, 2, 5, 1, 3, 7]); // index order, not Gray-code order
        // Each generator matrix is non-singular (triangular): direction k (m_{k+1} / 2^{k+1},
        // m odd) has its lowest bit at 2^-(k+1).
        for matrix in &MATRICES {
            for (k, &v) in matrix.iter().enumerate() {
                assert_eq!(v.trailing_zeros(), 31 - k as u32, "direction {k} of {matrix:x?}");
            }
        }
    }

    #[test]
    fn byte_tables_equal_the_bit_by_bit_product() {
        let mut rng = crate::rng::SplitMix64(3);
        for dim in 1..SOBOL_DIMENSIONS {
            for i in (0..4096u32).chain((0..4096).map(|_| rng.next_u64() as u32)).chain([u32::MAX]) {
                assert_eq!(sobol_u32(i, dim), sobol_u32_by_bits(i, dim), "index {i:#x}, dimension {dim}");
            }
        }
    }

    #[test]
    fn unscrambled_dimensions_0_and_1_are_nets_and_every_dimension_is_stratified() {
        for k in 1..=12 {
            let pts: Vec<(u32, u32)> = (0..1u32 << k).map(|i| (sobol_u32(i, 0), sobol_u32(i, 1))).collect();
            assert!(is_net(&pts, k), "k = {k}");
            for dim in 0..SOBOL_DIMENSIONS {
                let v: Vec<u32> = (0..1u32 << k).map(|i| sobol_u32(i, dim)).collect();
                assert!(is_stratified(&v, k), "dimension {dim}, k = {k}");
            }
        }
    }

    #[test]
    fn scrambled_and_shuffled_samples_stay_nets_for_any_seed() {
        for seed in [0u32, 1, 7, 0xdead_beef, 0x1234_5678, u32::MAX] {
            for k in 1..=10 {
                let shuffled = |i: u32| nested_uniform_scramble(i, seed);
                let pts: Vec<(u32, u32)> = (0..1u32 << k)
                    .map(|i| (owen_scrambled_sobol_u32(shuffled(i), 0, seed), owen_scrambled_sobol_u32(shuffled(i), 1, seed)))
                    .collect();
                assert!(is_net(&pts, k), "seed {seed:#x}, k = {k}");
                for dim in 0..SOBOL_DIMENSIONS {
                    let v: Vec<u32> = (0..1u32 << k).map(|i| owen_scrambled_sobol_u32(shuffled(i), dim, seed)).collect();
                    assert!(is_stratified(&v, k), "seed {seed:#x}, dimension {dim}, k = {k}");
                }
                // The same through the f32 interface, at the f32 resolution.
                let f: Vec<[f32; 2]> = (0..1u32 << k).map(|i| sobol_burley::<2>(i, seed)).collect();
                let fixed: Vec<(u32, u32)> = f.iter().map(|p| ((p[0] * 4294967296.0) as u32, (p[1] * 4294967296.0) as u32)).collect();
                assert!(is_net(&fixed, k), "f32, seed {seed:#x}, k = {k}");
            }
        }
    }

    #[test]
    fn scrambling_changes_the_points_and_groups_are_decorrelated() {
        let a: Vec<[f32; 2]> = (0..64).map(|i| sobol_burley::<2>(i, 1)).collect();
        let b: Vec<[f32; 2]> = (0..64).map(|i| sobol_burley::<2>(i, 2)).collect();
        assert_ne!(a, b);
        assert_ne!(a[0], [0.0, 0.0], "the scramble moves the first point off the origin");
        // Correlation between dimension 0 of two groups over 4096 samples: near 0 (the
        // unshuffled sequence would give exactly 1).
        let n = 4096;
        let (mut sxy, mut sx, mut sy, mut sxx, mut syy) = (0.0f64, 0.0, 0.0, 0.0, 0.0);
        for i in 0..n {
            let x = sobol_burley::<1>(i, 11)[0] as f64;
            let y = sobol_burley::<1>(i, 12)[0] as f64;
            (sxy, sx, sy, sxx, syy) = (sxy + x * y, sx + x, sy + y, sxx + x * x, syy + y * y);
        }
        let n = n as f64;
        let r = (sxy / n - sx * sy / n / n) / ((sxx / n - (sx / n).powi(2)) * (syy / n - (sy / n).powi(2))).sqrt();
        assert!(r.abs() < 0.06, "correlation {r}");
    }

    #[test]
    fn values_lie_in_the_unit_interval_and_are_deterministic() {
        assert_eq!(to_unit_f32(u32::MAX), 1.0 - 2f32.powi(-24));
        assert_eq!(to_unit_f32(0), 0.0);
        for seed in [0u32, 3, u32::MAX] {
            for i in (0..100_000u32).chain([u32::MAX - 1, u32::MAX]) {
                let p = sobol_burley::<4>(i, seed);
                assert!(p.iter().all(|v| (0.0..1.0).contains(v)), "{p:?}");
                assert_eq!(p, sobol_burley::<4>(i, seed));
            }
        }
        // The scramble is a bijection (on a sample of values: distinct in, distinct out).
        let mut out: Vec<u32> = (0..1u32 << 16).map(|i| nested_uniform_scramble(i.wrapping_mul(0x9E37_79B9), 5)).collect();
        out.sort_unstable();
        out.dedup();
        assert_eq!(out.len(), 1 << 16);
    }
}
