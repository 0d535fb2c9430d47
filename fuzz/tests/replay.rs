//! The fuzz targets on stable Rust, deterministically: every seed (`seeds/<target>/`), every
//! input a fuzzing run found to crash (`regressions/<target>/`, kept once fixed) and, for
//! each target, a few thousand mutations of the seeds (bit flips, byte changes, insertions,
//! deletions, duplicated and spliced ranges, truncations) from a fixed random sequence.
//!
//! A fresh CI machine has no nightly toolchain for libFuzzer, so this is the smoke run CI
//! does; `cargo fuzz run` does the coverage-guided fuzzing.

use portal_sampling::rng::SplitMix64;
use std::path::Path;

/// Mutated inputs per target.
const MUTATIONS: usize = 3000;
/// Largest mutated input, in bytes (libFuzzer's default is 4096).
const MAX_LEN: usize = 8192;

/// The files of `dir` (sorted; none if it does not exist).
fn inputs(dir: &Path) -> Vec<Vec<u8>> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Vec::new() };
    let mut paths: Vec<_> = entries.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.is_file()).collect();
    paths.sort();
    paths.iter().map(|p| std::fs::read(p).unwrap_or_else(|e| panic!("cannot read {}: {e}", p.display()))).collect()
}

/// Bytes that often matter to the parsers: delimiters, signs, digits, NaN and huge numbers.
const INTERESTING: &[&[u8]] = &[
    b"<", b">", b"/>", b"\"", b"[", b"]", b"#", b"\n", b" ", b"-", b"-1", b"0", b"1e38", b"1e-45", b"nan", b"inf", b"-inf",
    b"4294967295", b"2147483648", b"99999999999", b"$", b"0x", b"\0", b"\xff\xff\xff\xff",
];

/// One mutation of `input`, spliced with `other` sometimes.
fn mutate(rng: &mut SplitMix64, input: &[u8], other: &[u8]) -> Vec<u8> {
    let mut out = input.to_vec();
    for _ in 0..1 + rng.below(4) {
        let len = out.len();
        match rng.below(8) {
            0 if len > 0 => {
                let i = rng.below(len);
                out[i] ^= 1 << rng.below(8);
            }
            1 if len > 0 => {
                let i = rng.below(len);
                out[i] = rng.next_u64() as u8;
            }
            2 => {
                let word = INTERESTING[rng.below(INTERESTING.len())];
                let at = rng.below(len + 1);
                out.splice(at..at, word.iter().copied());
            }
            3 if len > 0 => {
                let a = rng.below(len);
                let b = (a + 1 + rng.below(64)).min(len);
                out.drain(a..b);
            }
            4 if len > 0 => {
                let a = rng.below(len);
                let b = (a + 1 + rng.below(256)).min(len);
                let copy = out[a..b].to_vec();
                let at = rng.below(len + 1);
                out.splice(at..at, copy);
            }
            5 if !other.is_empty() => {
                let a = rng.below(other.len());
                let b = (a + 1 + rng.below(512)).min(other.len());
                let at = rng.below(len + 1);
                out.splice(at..at, other[a..b].iter().copied());
            }
            6 if len > 0 => out.truncate(rng.below(len)),
            _ if len > 0 => {
                // A number in the text replaced by an extreme one.
                let i = rng.below(len);
                if let Some(start) = out[i..].iter().position(u8::is_ascii_digit).map(|p| p + i) {
                    let end = out[start..].iter().position(|c| !(c.is_ascii_digit() || *c == b'.')).map_or(out.len(), |p| p + start);
                    let word = INTERESTING[10 + rng.below(8)];
                    out.splice(start..end, word.iter().copied());
                }
            }
            _ => {}
        }
    }
    out.truncate(MAX_LEN);
    out
}

/// Runs `body` over the seeds and regressions of `target`, then over the mutations.
fn replay(target: &str, body: fn(&[u8])) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let seeds = inputs(&root.join("seeds").join(target));
    assert!(!seeds.is_empty(), "no seeds for {target}");
    for input in seeds.iter().chain(&inputs(&root.join("regressions").join(target))) {
        run(target, body, input);
    }
    let mut rng = SplitMix64(0x5eed ^ target.len() as u64);
    for k in 0..MUTATIONS {
        let input = &seeds[k % seeds.len()];
        let other = &seeds[rng.below(seeds.len())];
        run(target, body, &mutate(&mut rng, input, other));
    }
}

/// Runs `body` on `input`; if it panics, saves the input (to reproduce it with `cargo fuzz
/// run TARGET FILE`) and fails, naming the file.
fn run(target: &str, body: fn(&[u8]), input: &[u8]) {
    if std::panic::catch_unwind(|| body(input)).is_err() {
        let file = std::env::temp_dir().join(format!("skyport-fuzz-replay-{target}.bin"));
        let saved = std::fs::write(&file, input).is_ok();
        panic!("{target}: the input {} made the target panic", if saved { file.display().to_string() } else { format!("{input:?}") });
    }
}

#[test]
fn mitsuba_xml() {
    replay("mitsuba_xml", skyport_fuzz::mitsuba_xml);
}

#[test]
fn pbrt() {
    replay("pbrt", skyport_fuzz::pbrt);
}

#[test]
fn obj() {
    replay("obj", skyport_fuzz::obj);
}

#[test]
fn ply() {
    replay("ply", skyport_fuzz::ply);
}

#[test]
fn image() {
    replay("image", skyport_fuzz::image);
}

#[test]
fn gltf() {
    replay("gltf", skyport_fuzz::gltf);
}
