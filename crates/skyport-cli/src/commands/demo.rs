//! `skyport demo`: dome versus portal sampling at equal samples, each measured against a
//! converged reference, on the built-in room (or any scene file): a table, each strategy's
//! image, and the labelled strip of images and error maps that `bench` draws too.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use skyport::experiment::{applicable_strategies, markdown_table, render_strategy, run_strategy, StrategyRun};
use skyport::image_io;
use skyport::integrator::DomeStrategy;

use crate::args::sampling::{one_value, SamplingArgs};
use crate::args::scene::{stem, SceneOptions};
use crate::measure::REFERENCE_SEED;
use crate::progress::BarProgress;
use crate::strip::comparison_strip;

/// Size of the built-in room when `--width`/`--height` are not given.
const DEMO_SIZE: (u32, u32) = (240, 180);
/// What the demo compares in a scene with portals, unless `--dome-sampling` says otherwise.
const COMPARED: [DomeStrategy; 3] = [DomeStrategy::DOME, DomeStrategy::PORTAL_AREA, DomeStrategy::PORTAL_SOLID_ANGLE];

/// Options of `skyport demo`.
#[derive(Args)]
#[command(mut_arg("dome_sampling", |a| a.help("Strategies to compare, comma-separated: dome, portal-area, portal-solid-angle, portal-masked, learned, mix, auto (default: dome,portal-area,portal-solid-angle)")), mut_arg("sampler", one_value), mut_arg("guiding", one_value))]
pub struct DemoArgs {
    /// A scene file to compare on instead of the built-in room (a room lit by a uniform dome
    /// through a skylight): any format `render` reads.
    scene: Option<PathBuf>,
    /// What to change in the scene (the built-in room is 240x180 unless resized).
    #[command(flatten)]
    options: SceneOptions,
    /// How the dome is sampled.
    #[command(flatten)]
    sampling: SamplingArgs,
    /// Folder for the images and the table.
    #[arg(short, long, default_value = "demo-output")]
    output: PathBuf,
    /// Samples per pixel of each compared strategy.
    #[arg(long, default_value_t = 32)]
    spp: u32,
    /// Samples per pixel of the reference (portal solid-angle sampling, or dome sampling in a
    /// scene without portals; another seed).
    #[arg(long, default_value_t = 512)]
    reference_spp: u32,
    /// Worker threads (default: all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Exposure of the PNGs in stops.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    exposure: f32,
    /// Do not show progress bars.
    #[arg(long)]
    quiet: bool,
}

/// Runs `skyport demo`.
pub fn run(args: DemoArgs) -> Result<()> {
    let scene = args.options.build(args.scene.as_deref(), DEMO_SIZE)?;
    std::fs::create_dir_all(&args.output).with_context(|| format!("cannot create {}", args.output.display()))?;
    let has_portals = !scene.portals.is_empty();
    let strategies = args.sampling.strategies(&scene, || if has_portals { COMPARED.to_vec() } else { applicable_strategies(&scene) })?;
    let reference_strategy = if has_portals { DomeStrategy::PORTAL_SOLID_ANGLE } else { DomeStrategy::DOME };
    let (width, height) = skyport::render::image_size(&scene);
    let mut run = args.sampling.run_settings(&scene, args.reference_spp, REFERENCE_SEED, args.threads)?;
    let what = match &args.scene {
        Some(_) => stem(args.scene.as_deref()),
        None => "a room lit by a uniform dome through a skylight".into(),
    };
    eprintln!("demo: {what}, {width}x{height}; reference at {} spp", args.reference_spp);
    let bar = BarProgress::new(args.quiet, width as u64 * args.reference_spp as u64);
    let (reference, ref_stats) = render_strategy(&scene, reference_strategy, &run, &bar)?;
    bar.finish();
    eprintln!("reference rendered in {:.1} s", ref_stats.time.as_secs_f64());
    run.spp = args.spp;
    run.seed = 0;
    let mut runs: Vec<StrategyRun> = Vec::new();
    for strategy in strategies {
        let bar = BarProgress::new(args.quiet, width as u64 * args.spp as u64);
        runs.push(run_strategy(&scene, strategy, &run, &reference, &bar)?);
        bar.finish();
    }
    let table = markdown_table(&runs);
    println!("{table}");
    let table_path = args.output.join("table.md");
    std::fs::write(&table_path, &table).with_context(|| format!("cannot write {}", table_path.display()))?;
    for r in &runs {
        image_io::write_png(&args.output.join(format!("{}.png", r.technique.strategy.name())), r.image.width, r.image.height, &r.image.pixels, args.exposure)?;
    }
    image_io::write_exr(&args.output.join("reference.exr"), reference.width, reference.height, &reference.pixels)?;
    let path = args.output.join("comparison.png");
    let reference_label = format!("{} spp {}", args.reference_spp, reference_strategy.name());
    comparison_strip(&path, &runs.iter().collect::<Vec<_>>(), &reference, &reference_label, args.exposure)?;
    eprintln!(
        "wrote {}: left to right {} at {} spp each, then the {}-spp reference; below each image its relative error, below the reference the error's colour key",
        path.display(),
        runs.iter().map(|r| r.technique.strategy.name()).collect::<Vec<_>>().join(", "),
        args.spp,
        args.reference_spp
    );
    Ok(())
}
