//! `skyport merge`: one image from renders of disjoint samples of the same scene and settings
//! (the passes of `skyport render --pass I/N`, run on different machines), weighted by
//! sample count.
//!
//! Each input is an EXR written by `skyport render` (its header names the settings, the
//! sample indices and the samples per pixel) or a state file (`--checkpoint`). Where the
//! state `<input>.state` lies beside an EXR, as `render --pass` leaves it, the exact sums are
//! merged: the result is bit for bit the image of one render of all the samples. Otherwise
//! the EXR's float means are combined, `sum(n_i * mean_i) / sum(n_i)`, which agrees to float
//! rounding. Inputs must have the same size and settings (seed included) and disjoint
//! samples: anything else is an error that names the two inputs.

use std::ops::Range;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Args;
use skyport::film::{AccumulationImage, Image};
use skyport::image_io;
use skyport::Rgb;

use crate::checkpoint::{is_state, state_path, State};

/// Options of `skyport merge`.
#[derive(Args, Debug)]
pub struct MergeArgs {
    /// The renders to combine: EXR files of `skyport render` (with their .state beside them
    /// for a bit-exact merge) or state files.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// The merged image (.exr, with a .png preview beside it).
    #[arg(short, long)]
    output: PathBuf,
    /// Exposure of the PNG preview in stops.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    exposure: f32,
}

/// Header attributes that describe one render's samples rather than its settings.
const SAMPLE_KEYS: [&str; 4] = ["samples", "spp", "spp_max", "pass"];

/// One render to merge.
struct Input {
    path: PathBuf,
    /// The settings (escaped, as in state files), without [`SAMPLE_KEYS`].
    identity: Vec<(String, String)>,
    /// The pass it was, as written (`I/N`).
    pass: String,
    /// The sample indices it holds.
    samples: Vec<Range<u32>>,
    width: u32,
    height: u32,
    data: Data,
}

/// An input's pixels.
enum Data {
    /// The exact sums (from a state file).
    Sums(AccumulationImage),
    /// Float means of `spp` samples each (from an EXR without a state).
    Means(Vec<Rgb>, u32),
}

/// Runs `skyport merge`.
pub fn run(args: MergeArgs) -> Result<()> {
    if !args.output.extension().is_some_and(|e| e.eq_ignore_ascii_case("exr")) {
        bail!("the merged image {} must be an .exr file", args.output.display());
    }
    let inputs = args.inputs.iter().map(|p| read_input(p)).collect::<Result<Vec<_>>>()?;
    check_compatible(&inputs)?;
    let first = &inputs[0];
    let exact = inputs.iter().all(|i| matches!(i.data, Data::Sums(_)));
    let (image, counts) = if exact {
        let mut acc = AccumulationImage::new(first.width, first.height);
        for input in &inputs {
            if let Data::Sums(a) = &input.data {
                acc.merge(a)?;
            }
        }
        (acc.to_image(), acc.sample_counts())
    } else {
        for input in inputs.iter().filter(|i| matches!(i.data, Data::Means(..))) {
            eprintln!("note: no state {} beside {}: merging float means (equal to a single render to rounding, not bit for bit)", state_path(&input.path).display(), input.path.display());
        }
        weighted_means(&inputs)
    };
    let mut ranges: Vec<Range<u32>> = inputs.iter().flat_map(|i| i.samples.iter().cloned()).collect();
    ranges.sort_by_key(|r| r.start);
    let mut attributes: Vec<(String, String)> = first.identity.iter().map(|(k, v)| (format!("skyport.{k}"), v.clone())).collect();
    attributes.push(("skyport.pass".into(), inputs.iter().map(|i| i.pass.as_str()).collect::<Vec<_>>().join("+")));
    attributes.push(("skyport.samples".into(), format_ranges(&ranges)));
    attributes.push(("skyport.spp".into(), counts.0.to_string()));
    attributes.push(("skyport.spp_max".into(), counts.1.to_string()));
    crate::output::write_outputs(&args.output, &image, args.exposure, &attributes)?;
    eprintln!(
        "merged {} renders ({}): samples {}, {} spp{} -> {}",
        inputs.len(),
        if exact { "exact sums" } else { "float means" },
        format_ranges(&ranges),
        counts.0,
        if counts.1 > counts.0 { format!(" to {}", counts.1) } else { String::new() },
        args.output.display()
    );
    Ok(())
}

/// Reads a state file or an EXR (with its state if there is one beside it).
fn read_input(path: &Path) -> Result<Input> {
    let mut head = [0u8; 32];
    let n = std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read(&mut f, &mut head))
        .with_context(|| format!("cannot read {}", path.display()))?;
    if is_state(&head[..n]) {
        let state = State::load(path, "state file")?.with_context(|| format!("{} vanished", path.display()))?;
        return Ok(from_state(path, state));
    }
    let attributes = image_io::read_exr_attributes(path)?;
    let get = |k: &str| attributes.iter().find(|(key, _)| key == &format!("skyport.{k}")).map(|(_, v)| v.as_str());
    let not_ours = || anyhow::anyhow!("{} has no skyport sample counts in its header: not an image of `skyport render`", path.display());
    let spp: u32 = get("spp").ok_or_else(not_ours)?.parse().map_err(|_| not_ours())?;
    let spp_max: u32 = get("spp_max").ok_or_else(not_ours)?.parse().map_err(|_| not_ours())?;
    let samples = parse_ranges(get("samples").ok_or_else(not_ours)?).ok_or_else(not_ours)?;
    let identity: Vec<(String, String)> = attributes
        .iter()
        .filter_map(|(k, v)| Some((k.strip_prefix("skyport.")?.to_string(), v.escape_default().to_string())))
        .filter(|(k, _)| !SAMPLE_KEYS.contains(&k.as_str()))
        .collect();
    let pass = get("pass").unwrap_or("1/1").to_string();
    let sidecar = state_path(path);
    if let Some(state) = State::load(&sidecar, "state file")? {
        let mut input = from_state(path, state);
        let same = sorted(&input.identity) == sorted(&identity) && input.samples == samples && input.counts() == (spp, spp_max);
        if same {
            input.pass = pass;
            return Ok(input);
        }
        eprintln!("warning: {} does not hold the samples of {} (another render?): ignored", sidecar.display(), path.display());
    }
    if spp != spp_max {
        bail!(
            "{} was interrupted in the middle of a pass ({spp} to {spp_max} spp per pixel) and has no state beside it: resume it with --resume, or merge its state file",
            path.display()
        );
    }
    let (width, height, pixels) = image_io::read_exr_rgb(path)?;
    Ok(Input { path: path.to_path_buf(), identity, pass, samples, width, height, data: Data::Means(pixels, spp) })
}

/// An input from a state file.
fn from_state(path: &Path, state: State) -> Input {
    let (_, most) = state.acc.sample_counts();
    let pass = state.get("pass").unwrap_or("1/1").to_string();
    let identity = state.identity.iter().filter(|(k, _)| !SAMPLE_KEYS.contains(&k.as_str())).cloned().collect();
    Input {
        path: path.to_path_buf(),
        identity,
        pass,
        samples: std::iter::once(state.first..state.first + most).collect(),
        width: state.acc.width,
        height: state.acc.height,
        data: Data::Sums(state.acc),
    }
}

impl Input {
    /// Smallest and largest samples per pixel.
    fn counts(&self) -> (u32, u32) {
        match &self.data {
            Data::Sums(acc) => acc.sample_counts(),
            Data::Means(_, n) => (*n, *n),
        }
    }
}

fn sorted(pairs: &[(String, String)]) -> Vec<(String, String)> {
    let mut v = pairs.to_vec();
    v.sort();
    v
}

/// Checks same size, same settings and disjoint samples; the error names both inputs.
fn check_compatible(inputs: &[Input]) -> Result<()> {
    let first = &inputs[0];
    let a = sorted(&first.identity);
    for other in &inputs[1..] {
        let (p, q) = (first.path.display(), other.path.display());
        if (other.width, other.height) != (first.width, first.height) {
            bail!("{q} is {}x{} but {p} is {}x{}: only renders of the same image can be merged", other.width, other.height, first.width, first.height);
        }
        let b = sorted(&other.identity);
        let keys: std::collections::BTreeSet<&String> = a.iter().chain(&b).map(|(k, _)| k).collect();
        let value = |pairs: &[(String, String)], k: &str| pairs.iter().find(|(key, _)| key == k).map_or("(none)".to_string(), |(_, v)| v.clone());
        let diffs: Vec<String> =
            keys.into_iter().filter(|k| value(&a, k) != value(&b, k)).map(|k| format!("{k} '{}' vs '{}'", value(&a, k), value(&b, k))).collect();
        if !diffs.is_empty() {
            bail!("{p} and {q} are renders with different settings ({}): only passes of one render can be merged", diffs.join(", "));
        }
    }
    let mut all: Vec<(&Range<u32>, &Path)> = inputs.iter().flat_map(|i| i.samples.iter().map(move |r| (r, i.path.as_path()))).collect();
    all.sort_by_key(|(r, _)| r.start);
    for w in all.windows(2) {
        let ((r, p), (s, q)) = (w[0], w[1]);
        if s.start < r.end {
            bail!("{} (samples {r:?}) and {} (samples {s:?}) overlap: merging would count samples twice", p.display(), q.display());
        }
    }
    Ok(())
}

/// Per pixel `sum(n_i * mean_i) / sum(n_i)` in f64, and the smallest and largest total count.
fn weighted_means(inputs: &[Input]) -> (Image, (u32, u32)) {
    let (width, height) = (inputs[0].width, inputs[0].height);
    let n = width as usize * height as usize;
    let mut sums = vec![[0f64; 3]; n];
    let mut counts = vec![0u64; n];
    for input in inputs {
        let (means, weights): (Vec<Rgb>, Vec<u32>) = match &input.data {
            Data::Sums(acc) => (acc.to_image().pixels, acc.pixels.iter().map(|p| p.count()).collect()),
            Data::Means(pixels, spp) => (pixels.clone(), vec![*spp; n]),
        };
        for (k, (m, w)) in means.iter().zip(&weights).enumerate() {
            for (c, v) in m.to_array().into_iter().enumerate() {
                sums[k][c] += *w as f64 * v as f64;
            }
            counts[k] += *w as u64;
        }
    }
    let pixels = sums.iter().zip(&counts).map(|(s, &c)| if c == 0 { Rgb::ZERO } else { Rgb::new((s[0] / c as f64) as f32, (s[1] / c as f64) as f32, (s[2] / c as f64) as f32) }).collect();
    let clamp = |c: u64| u32::try_from(c).unwrap_or(u32::MAX);
    let range = (clamp(counts.iter().copied().min().unwrap_or(0)), clamp(counts.iter().copied().max().unwrap_or(0)));
    (Image { width, height, pixels, variance: vec![Rgb::ZERO; n] }, range)
}

/// `a..b` ranges joined by commas, adjacent ones combined.
fn format_ranges(ranges: &[Range<u32>]) -> String {
    let mut joined: Vec<Range<u32>> = Vec::new();
    for r in ranges {
        match joined.last_mut() {
            Some(last) if last.end == r.start => last.end = r.end,
            _ => joined.push(r.clone()),
        }
    }
    joined.iter().map(|r| format!("{}..{}", r.start, r.end)).collect::<Vec<_>>().join(",")
}

/// Parses what [`format_ranges`] writes.
fn parse_ranges(text: &str) -> Option<Vec<Range<u32>>> {
    text.split(',')
        .map(|r| {
            let (a, b) = r.trim().split_once("..")?;
            let (a, b) = (a.parse().ok()?, b.parse().ok()?);
            (a <= b).then_some(a..b)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_round_trip() {
        assert_eq!(format_ranges(&[0..4, 4..8, 12..16]), "0..8,12..16");
        assert_eq!(parse_ranges("0..8,12..16"), Some(vec![0..8, 12..16]));
        assert_eq!(parse_ranges("8..4"), None);
        assert_eq!(parse_ranges("x"), None);
    }
}
