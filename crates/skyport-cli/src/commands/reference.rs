//! `skyport reference`: a converged image with the most robust strategy, rendered in passes
//! and resumable.
//!
//! After every pass the image is written to the output, and the exact per-pixel sums go to
//! `<output>.state` (the state format of `render --checkpoint`, see [`crate::checkpoint`]: a
//! short text header naming everything that determines the image, then the sums as binary).
//! Running the same command again
//! continues from there, and asking for more samples refines a finished reference. Because
//! each pixel's samples are added in index order whatever the passes, the result is bit for
//! bit the image of one uninterrupted `skyport render` with the same seed and strategy.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Args;
use skyport::experiment::render_settings;
use skyport::image_io;
use skyport::integrator::DomeStrategy;
use skyport::render::{image_size, render_passes};

use skyport::integrator::guiding::GuidingOptions;
use crate::args::sampling::{one_strategy, one_value, SamplingArgs};
use crate::args::scene::SceneArgs;
use crate::checkpoint::{state_path, State};
use crate::measure::REFERENCE_SEED;
use crate::progress::{RunsBar, Work};

/// Options of `skyport reference`.
#[derive(Args, Debug)]
#[command(mut_arg("dome_sampling", |a| one_strategy(a, "Strategy of the reference: dome, portal-area, portal-solid-angle, portal-masked, learned, mix or auto (default: auto when the scene has portals, else dome)")), mut_arg("sampler", one_value), mut_arg("guiding", one_value))]
pub struct ReferenceArgs {
    /// The scene and what to change in it.
    #[command(flatten)]
    scene: SceneArgs,
    /// How the dome is sampled.
    #[command(flatten)]
    sampling: SamplingArgs,
    /// Samples per pixel of the finished reference.
    #[arg(long)]
    spp: u32,
    /// Output image (OpenEXR; default <scene stem>-ref.exr). The state goes beside it.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Samples per pixel of one pass (a save point); does not change the image.
    #[arg(long, default_value_t = 16)]
    pass_spp: u32,
    /// Seed of the random streams.
    #[arg(long, default_value_t = REFERENCE_SEED)]
    seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Ignore an existing state and start from zero samples.
    #[arg(long)]
    restart: bool,
    /// Do not show a progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Runs `skyport reference`.
pub fn run(args: ReferenceArgs) -> Result<()> {
    if args.spp == 0 || args.pass_spp == 0 {
        bail!("--spp and --pass-spp must be at least 1");
    }
    let output = args.output.clone().unwrap_or_else(|| PathBuf::from(format!("{}-ref.exr", args.scene.stem())));
    if !output.extension().is_some_and(|e| e.eq_ignore_ascii_case("exr")) {
        bail!("the reference {} must be an .exr file (it keeps the float values)", output.display());
    }
    let scene = args.scene.build()?;
    let strategy = args.sampling.strategies(&scene, || vec![DomeStrategy::without_search_default(!scene.portals.is_empty())])?[0];
    let mut run = args.sampling.run_settings(&scene, 1, args.seed, args.threads)?;
    // Passes render 1 spp at a time: the guide trains for the whole reference.
    run.guiding_rounds.get_or_insert(GuidingOptions::rounds_for(args.spp));
    let mut identity = args.scene.identity();
    identity.extend([
        ("strategy".to_string(), strategy.name().to_string()),
        ("seed".into(), run.seed.to_string()),
        ("portal_pick".into(), run.pick.name().into()),
        ("portal_weight".into(), run.portal_weight.to_string()),
    ]);
    super::render::sampler_identity(&mut identity, run.sampler);
    let learns = skyport::integrator::setup::trains_learned_dome(&scene, &run.integrator_options(strategy));
    super::render::guiding_identity(&mut identity, &run, learns);
    let (width, height) = image_size(&scene);
    let state_file = state_path(&output);
    let fresh = || State::new(identity.clone(), 0, width, height);
    let mut state = match State::load(&state_file, "reference state") {
        Ok(Some(saved)) if !args.restart => {
            saved.check_identity(&state_file, &identity).map_err(|e| e.context("use --restart to start over"))?;
            if (saved.acc.width, saved.acc.height) != (width, height) {
                bail!("{} holds a {}x{} image but the scene renders {width}x{height}: use --restart to start over", state_file.display(), saved.acc.width, saved.acc.height);
            }
            let (lo, hi) = saved.acc.sample_counts();
            if saved.first != 0 || lo != hi {
                bail!("{} is not a reference state (its pixels hold samples {}..{} to {}..{}): use --restart to start over", state_file.display(), saved.first, saved.first + lo, saved.first, saved.first + hi);
            }
            State { identity: identity.clone(), ..saved }
        }
        Ok(_) => fresh(),
        Err(e) if args.restart => {
            eprintln!("warning: ignoring {}: {e:#}", state_file.display());
            fresh()
        }
        Err(e) => return Err(e.context("use --restart to start over")),
    };
    let done = state.acc.sample_counts().0;
    if done > args.spp {
        bail!("{} already has {done} spp, more than --spp {}: ask for {done} or more, or use --restart", state_file.display(), args.spp);
    }
    eprintln!(
        "reference {}: {width}x{height} px, {} spp of {} (seed {}), {} done, passes of {} spp",
        output.display(),
        args.spp,
        strategy.name(),
        run.seed,
        done,
        args.pass_spp
    );
    let settings = render_settings(&scene, strategy, &run)?;
    if let Some(tuning) = settings.integrator.dome_sampling.tuning() {
        eprintln!("{tuning}");
    }
    let passes: Vec<(u32, u32)> = (done..args.spp)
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
        let stats = render_passes(&scene, &settings, a..b, &mut state.acc, &bar)?;
        bar.end();
        seconds += stats.time.as_secs_f64();
        let image = state.acc.to_image();
        image_io::write_exr(&output, image.width, image.height, &image.pixels)?;
        state.save(&state_file)?;
    }
    bar.finish();
    if passes.is_empty() {
        let image = state.acc.to_image();
        image_io::write_exr(&output, image.width, image.height, &image.pixels)?;
        eprintln!("{} already has {done} spp: nothing to render", state_file.display());
    } else {
        eprintln!("rendered samples {}..{} in {seconds:.1} s", passes[0].0, args.spp);
    }
    eprintln!("wrote {} ({} spp); state in {} (rerun with a larger --spp to refine)", output.display(), state.acc.sample_counts().0, state_file.display());
    Ok(())
}
