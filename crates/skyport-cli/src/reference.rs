//! `skyport reference`: a converged image with the most robust strategy, rendered in passes
//! and resumable.
//!
//! After every pass the image is written to the output, and the exact per-pixel sums go to
//! `<output>.state` (a short text header naming everything that determines the image, then
//! the sums as binary, see `AccumulationImage::to_bytes`). Running the same command again
//! continues from there, and asking for more samples refines a finished reference. Because
//! each pixel's samples are added in index order whatever the passes, the result is bit for
//! bit the image of one uninterrupted `skyport render` with the same seed and strategy.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Args;
use skyport::experiment::{render_settings, RunSettings};
use skyport::film::AccumulationImage;
use skyport::image_io;
use skyport::integrator::{DomeStrategy, PortalPick};
use skyport::render::{image_size, render_passes};

use crate::bench::{portal_weight, strategies_for};
use crate::progress::{RunsBar, Work};
use crate::scene_args::SceneArgs;

/// Seed of references: unlike the default of `render` and `bench` (0), so that a reference
/// never shares random streams with the images measured against it.
pub const REFERENCE_SEED: u64 = 1_000_003;

/// First line of a state file.
const STATE_MAGIC: &str = "skyport reference state 1";

/// Options of `skyport reference`.
#[derive(Args, Debug)]
pub struct ReferenceArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Samples per pixel of the finished reference.
    #[arg(long)]
    spp: u32,
    /// Output image (OpenEXR; default <scene stem>-ref.exr). The state goes beside it.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Strategy (default: mix when the scene has portals, else dome).
    #[arg(long)]
    strategy: Option<String>,
    /// Samples per pixel of one pass (a save point); does not change the image.
    #[arg(long, default_value_t = 16)]
    pass_spp: u32,
    /// Seed of the random streams.
    #[arg(long, default_value_t = REFERENCE_SEED)]
    seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// How to pick among several portals: uniform, solid-angle or radiance.
    #[arg(long, default_value = "radiance", value_parser = crate::parse_pick)]
    portal_pick: PortalPick,
    /// Probability of portal sampling in `mix` (default: the scene's, else the default).
    #[arg(long)]
    portal_weight: Option<f32>,
    /// Ignore an existing state and start from zero samples.
    #[arg(long)]
    restart: bool,
    /// Do not show a progress bar.
    #[arg(long)]
    quiet: bool,
}

/// A saved reference in progress: what determines the image, and the sums so far.
struct State {
    /// `(key, value)` pairs (escaped with `str::escape_default` as read from a file).
    identity: Vec<(String, String)>,
    samples: u32,
    acc: AccumulationImage,
}

/// The state file beside `output`.
fn state_path(output: &Path) -> PathBuf {
    let mut name = output.as_os_str().to_owned();
    name.push(".state");
    PathBuf::from(name)
}

fn pick_name(p: PortalPick) -> &'static str {
    match p {
        PortalPick::Uniform => "uniform",
        PortalPick::SolidAngle => "solid-angle",
        PortalPick::SolidAngleRadiance => "radiance",
    }
}

/// Runs `skyport reference`.
pub fn run_reference(args: ReferenceArgs) -> Result<()> {
    if args.spp == 0 || args.pass_spp == 0 {
        bail!("--spp and --pass-spp must be at least 1");
    }
    let output = args.output.clone().unwrap_or_else(|| PathBuf::from(format!("{}-ref.exr", args.scene.stem())));
    if !output.extension().is_some_and(|e| e.eq_ignore_ascii_case("exr")) {
        bail!("the reference {} must be an .exr file (it keeps the float values)", output.display());
    }
    let scene = args.scene.build()?;
    let strategy = match &args.strategy {
        Some(name) => strategies_for(std::slice::from_ref(name), &scene)?[0],
        None if scene.portals.is_empty() => DomeStrategy::Dome,
        None => DomeStrategy::Mix,
    };
    let run = RunSettings { spp: 1, seed: args.seed, threads: args.threads, pick: args.portal_pick, portal_weight: portal_weight(args.portal_weight, &scene)? };
    let mut identity: Vec<(String, String)> = args.scene.identity().into_iter().map(|(k, v)| (k.to_string(), v)).collect();
    identity.extend([
        ("strategy".to_string(), strategy.name().to_string()),
        ("seed".into(), run.seed.to_string()),
        ("portal_pick".into(), pick_name(run.pick).into()),
        ("portal_weight".into(), run.portal_weight.to_string()),
    ]);
    let (width, height) = image_size(&scene);
    let state_file = state_path(&output);
    let mut state = match load_state(&state_file) {
        Ok(Some(saved)) if !args.restart => {
            check_identity(&state_file, &saved.identity, &identity)?;
            if (saved.acc.width, saved.acc.height) != (width, height) {
                bail!("{} holds a {}x{} image but the scene renders {width}x{height}: use --restart to start over", state_file.display(), saved.acc.width, saved.acc.height);
            }
            State { identity: identity.clone(), ..saved }
        }
        Ok(_) => State { identity: identity.clone(), samples: 0, acc: AccumulationImage::new(width, height) },
        Err(e) if args.restart => {
            eprintln!("warning: ignoring {}: {e:#}", state_file.display());
            State { identity: identity.clone(), samples: 0, acc: AccumulationImage::new(width, height) }
        }
        Err(e) => return Err(e.context("use --restart to start over")),
    };
    if state.samples > args.spp {
        bail!("{} already has {} spp, more than --spp {}: ask for {} or more, or use --restart", state_file.display(), state.samples, args.spp, state.samples);
    }
    eprintln!(
        "reference {}: {width}x{height} px, {} spp of {} (seed {}), {} done, passes of {} spp",
        output.display(),
        args.spp,
        strategy.name(),
        run.seed,
        state.samples,
        args.pass_spp
    );
    let settings = render_settings(&scene, strategy, &run);
    let passes: Vec<(u32, u32)> = (state.samples..args.spp)
        .step_by(args.pass_spp as usize)
        .map(|a| (a, a.saturating_add(args.pass_spp).min(args.spp)))
        .collect();
    let pixels = width as u64 * height as u64;
    let bar = RunsBar::new(
        args.quiet,
        passes.iter().map(|&(a, b)| (format!("samples {a}..{b} of {}", args.spp), Work::Samples(pixels * (b - a) as u64))).collect(),
    );
    let mut seconds = 0.0;
    for (k, &(a, b)) in passes.iter().enumerate() {
        bar.start(k);
        let stats = render_passes(&scene, &settings, a..b, &mut state.acc, &bar).map_err(anyhow::Error::msg)?;
        bar.end();
        seconds += stats.time.as_secs_f64();
        state.samples = b;
        let image = state.acc.to_image();
        image_io::write_exr(&output, image.width, image.height, &image.pixels)?;
        save_state(&state_file, &state)?;
    }
    bar.finish();
    if passes.is_empty() {
        let image = state.acc.to_image();
        image_io::write_exr(&output, image.width, image.height, &image.pixels)?;
        eprintln!("{} already has {} spp: nothing to render", state_file.display(), state.samples);
    } else {
        eprintln!("rendered samples {}..{} in {seconds:.1} s", passes[0].0, args.spp);
    }
    eprintln!("wrote {} ({} spp); state in {} (rerun with a larger --spp to refine)", output.display(), state.samples, state_file.display());
    Ok(())
}

/// Checks that the state was made with the `wanted` settings (compared as stored: escaped).
fn check_identity(path: &Path, saved: &[(String, String)], wanted: &[(String, String)]) -> Result<()> {
    let get = |k: &str| saved.iter().find(|(key, _)| key == k).map(|(_, v)| v.as_str()).unwrap_or("");
    let diffs: Vec<String> = wanted
        .iter()
        .map(|(k, v)| (k, v.escape_default().to_string()))
        .filter(|(k, v)| get(k) != v)
        .map(|(k, v)| format!("{k} was '{}', now '{v}'", get(k)))
        .collect();
    if !diffs.is_empty() {
        bail!("{} was made with other settings ({}): use the same options to continue, or --restart", path.display(), diffs.join("; "));
    }
    Ok(())
}

/// The state file's bytes: the magic line, `key=value` lines, `samples=N`, `end`, then
/// the sums.
fn state_bytes(state: &State) -> Vec<u8> {
    let mut text = format!("{STATE_MAGIC}\n");
    for (k, v) in &state.identity {
        text.push_str(&format!("{k}={}\n", v.escape_default()));
    }
    text.push_str(&format!("samples={}\nend\n", state.samples));
    let mut bytes = text.into_bytes();
    bytes.extend(state.acc.to_bytes());
    bytes
}

/// Writes the state atomically (a temporary file renamed over the old one).
fn save_state(path: &Path, state: &State) -> Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, state_bytes(state)).with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot replace {}", path.display()))
}

/// Reads a state file; `None` when there is none.
fn load_state(path: &Path) -> Result<Option<State>> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
    };
    let bad = |why: &str| anyhow::anyhow!("{} is not a skyport reference state: {why}", path.display());
    let end = bytes.windows(5).position(|w| w == b"\nend\n").ok_or_else(|| bad("no header end"))?;
    let header = std::str::from_utf8(&bytes[..end]).map_err(|_| bad("header is not text"))?;
    let mut lines = header.lines();
    if lines.next() != Some(STATE_MAGIC) {
        return Err(bad("unknown format"));
    }
    let mut identity = Vec::new();
    let mut samples = None;
    for line in lines {
        let (k, v) = line.split_once('=').ok_or_else(|| bad("a header line without '='"))?;
        if k == "samples" {
            samples = Some(v.parse::<u32>().map_err(|_| bad("bad sample count"))?);
        } else {
            identity.push((k.to_string(), v.to_string()));
        }
    }
    let samples = samples.ok_or_else(|| bad("no sample count"))?;
    let acc = AccumulationImage::from_bytes(&bytes[end + 5..]).map_err(|e| bad(&e))?;
    if acc.pixels.iter().any(|p| p.sums().2 != samples) {
        return Err(bad("the sums do not hold the stated number of samples"));
    }
    Ok(Some(State { identity, samples, acc }))
}
