// Random numbers: the CPU's `skyport::sampler::Sampler`, bit for bit, for (seed, pixel,
// sample index, decision). WGSL has no 64-bit integers, so a u64 is a vec2<u32> (x: low
// word, y: high word) with the few operations SplitMix64 and PCG32 need.
// Needs `SOBOL_MATRIX_1: array<u32, 32>` (generated from portal_sampling::sobol).

fn u64_of(lo: u32, hi: u32) -> vec2<u32> {
    return vec2<u32>(lo, hi);
}

fn u64_add(a: vec2<u32>, b: vec2<u32>) -> vec2<u32> {
    let lo = a.x + b.x;
    return vec2<u32>(lo, a.y + b.y + select(0u, 1u, lo < a.x));
}

// The full 64-bit product of two 32-bit words.
fn mul_wide(a: u32, b: u32) -> vec2<u32> {
    let a0 = a & 0xffffu;
    let a1 = a >> 16u;
    let b0 = b & 0xffffu;
    let b1 = b >> 16u;
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let p11 = a1 * b1;
    let mid = (p00 >> 16u) + (p01 & 0xffffu) + (p10 & 0xffffu);
    return vec2<u32>((p00 & 0xffffu) | (mid << 16u), p11 + (p01 >> 16u) + (p10 >> 16u) + (mid >> 16u));
}

// a * b modulo 2^64.
fn u64_mul(a: vec2<u32>, b: vec2<u32>) -> vec2<u32> {
    let low = mul_wide(a.x, b.x);
    return vec2<u32>(low.x, low.y + a.x * b.y + a.y * b.x);
}

// a >> n for 0 < n < 64.
fn u64_shr(a: vec2<u32>, n: u32) -> vec2<u32> {
    if n >= 32u {
        return vec2<u32>(a.y >> (n - 32u), 0u);
    }
    return vec2<u32>((a.x >> n) | (a.y << (32u - n)), a.y >> n);
}

// a << n for 0 < n < 64.
fn u64_shl(a: vec2<u32>, n: u32) -> vec2<u32> {
    if n >= 32u {
        return vec2<u32>(0u, a.x << (n - 32u));
    }
    return vec2<u32>(a.x << n, (a.y << n) | (a.x >> (32u - n)));
}

// SplitMix64 finaliser (Steele, Lea, Flood 2014), as portal_sampling::rng::splitmix64.
fn splitmix64(x: vec2<u32>) -> vec2<u32> {
    var z = u64_add(x, vec2<u32>(0x7F4A7C15u, 0x9E3779B9u));
    z = u64_mul(z ^ u64_shr(z, 30u), vec2<u32>(0x1CE4E5B9u, 0xBF58476Du));
    z = u64_mul(z ^ u64_shr(z, 27u), vec2<u32>(0x133111EBu, 0x94D049BBu));
    return z ^ u64_shr(z, 31u);
}

// portal_sampling::rng::hash_u64s of two, three and four words.
fn hash2(a: vec2<u32>, b: vec2<u32>) -> vec2<u32> {
    var h = splitmix64(vec2<u32>(2u, 0u));
    h = splitmix64(h ^ a);
    return splitmix64(h ^ b);
}

fn hash3(a: vec2<u32>, b: vec2<u32>, c: vec2<u32>) -> vec2<u32> {
    var h = splitmix64(vec2<u32>(3u, 0u));
    h = splitmix64(h ^ a);
    h = splitmix64(h ^ b);
    return splitmix64(h ^ c);
}

fn hash4(a: vec2<u32>, b: vec2<u32>, c: vec2<u32>, d: vec2<u32>) -> vec2<u32> {
    var h = splitmix64(vec2<u32>(4u, 0u));
    h = splitmix64(h ^ a);
    h = splitmix64(h ^ b);
    h = splitmix64(h ^ c);
    return splitmix64(h ^ d);
}

// The top 24 bits of a 64-bit hash as a number in [0, 1) (skyport's mask coin).
fn hash_to_unit(h: vec2<u32>) -> f32 {
    return f32(h.y >> 8u) * (1.0 / 16777216.0);
}

// --- PCG32 (O'Neill 2014), as portal_sampling::rng::Pcg32: state in xy, increment in zw.
const PCG_MULTIPLIER: vec2<u32> = vec2<u32>(0x4C957F2Du, 0x5851F42Du);

fn pcg_step(s: vec4<u32>) -> vec4<u32> {
    let state = u64_add(u64_mul(s.xy, PCG_MULTIPLIER), s.zw);
    return vec4<u32>(state, s.zw);
}

fn pcg_new(seed: vec2<u32>, stream: vec2<u32>) -> vec4<u32> {
    let inc = u64_shl(stream, 1u) | vec2<u32>(1u, 0u);
    var s = pcg_step(vec4<u32>(0u, 0u, inc));
    s = vec4<u32>(u64_add(s.xy, seed), s.zw);
    return pcg_step(s);
}

// --- Sobol-Burley (Burley 2020), as portal_sampling::sobol.
fn laine_karras_permutation(x_in: u32, seed: u32) -> u32 {
    var x = x_in;
    x ^= x * 0x3d20adeau;
    x += seed;
    x *= (seed >> 16u) | 1u;
    x ^= x * 0x05526c56u;
    x ^= x * 0x53a22864u;
    return x;
}

fn nested_uniform_scramble(x: u32, seed: u32) -> u32 {
    return reverseBits(laine_karras_permutation(reverseBits(x), seed));
}

fn sobol_u32(index: u32, dim: u32) -> u32 {
    if dim == 0u {
        return reverseBits(index);
    }
    var x = 0u;
    var bits = index;
    var bit = 0u;
    loop {
        if bits == 0u {
            break;
        }
        if (bits & 1u) != 0u {
            x ^= SOBOL_MATRIX_1[bit];
        }
        bits >>= 1u;
        bit += 1u;
    }
    return x;
}

fn sobol_dimension_seed(seed: u32, dim: u32) -> u32 {
    return splitmix64(vec2<u32>((seed << 8u) | dim, seed >> 24u)).y;
}

fn to_unit_f32(x: u32) -> f32 {
    return f32(x >> 8u) * (1.0 / 16777216.0);
}

fn sobol_burley(index: u32, seed: u32, dim: u32) -> f32 {
    let shuffled = nested_uniform_scramble(index, seed);
    return to_unit_f32(nested_uniform_scramble(sobol_u32(shuffled, dim), sobol_dimension_seed(seed, dim)));
}

// --- The sampler of one pixel sample. Independent: `state` is the PCG32 state and
// increment. Sobol: xy the pixel's hash, z the sample index, w the next dimension group.
const SAMPLER_INDEPENDENT: u32 = 0u;
const SAMPLER_SOBOL: u32 = 1u;
const SOBOL_TAG: vec2<u32> = vec2<u32>(0x7e5eed00u, 0x50b015cau);

struct Sampler {
    kind: u32,
    state: vec4<u32>,
}

fn sampler_new(kind: u32, seed: vec2<u32>, x: u32, y: u32, index: u32) -> Sampler {
    let pixel = vec2<u32>(x, y);
    if kind == SAMPLER_INDEPENDENT {
        let key = hash3(seed, pixel, vec2<u32>(index, 0u));
        return Sampler(kind, pcg_new(key, hash2(key, vec2<u32>(0x5ca1ab1eu, 0u))));
    }
    return Sampler(kind, vec4<u32>(hash3(seed, pixel, SOBOL_TAG), index, 0u));
}

fn pcg_next_u32(s: ptr<function, Sampler>) -> u32 {
    let old = (*s).state.xy;
    (*s).state = pcg_step((*s).state);
    let xorshifted = u64_shr(old ^ u64_shr(old, 18u), 27u).x;
    let rot = old.y >> 27u;
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
}

fn sobol_next_group(s: ptr<function, Sampler>) -> u32 {
    let g = (*s).state.w;
    (*s).state.w = g + 1u;
    return splitmix64((*s).state.xy ^ vec2<u32>(g, 0u)).y;
}

fn next_1d(s: ptr<function, Sampler>) -> f32 {
    if (*s).kind == SAMPLER_INDEPENDENT {
        return f32(pcg_next_u32(s) >> 8u) * (1.0 / 16777216.0);
    }
    let seed = sobol_next_group(s);
    return sobol_burley((*s).state.z, seed, 0u);
}

fn next_2d(s: ptr<function, Sampler>) -> vec2<f32> {
    if (*s).kind == SAMPLER_INDEPENDENT {
        let a = f32(pcg_next_u32(s) >> 8u) * (1.0 / 16777216.0);
        let b = f32(pcg_next_u32(s) >> 8u) * (1.0 / 16777216.0);
        return vec2<f32>(a, b);
    }
    let seed = sobol_next_group(s);
    let index = (*s).state.z;
    return vec2<f32>(sobol_burley(index, seed, 0u), sobol_burley(index, seed, 1u));
}

fn next_u64(s: ptr<function, Sampler>) -> vec2<u32> {
    if (*s).kind == SAMPLER_INDEPENDENT {
        let hi = pcg_next_u32(s);
        let lo = pcg_next_u32(s);
        return vec2<u32>(lo, hi);
    }
    let g = (*s).state.w;
    (*s).state.w = g + 1u;
    return hash4((*s).state.xy, vec2<u32>(g, 0u), vec2<u32>((*s).state.z, 0u), SOBOL_TAG);
}
