//! `skyport demo`: the built-in room, dome versus portal sampling at equal samples, each
//! measured against a converged reference.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use skyport::demo::demo_scene;
use skyport::experiment::{markdown_table, render_strategy, run_strategy, side_by_side, RunSettings};
use skyport::image_io;
use skyport::integrator::dome_sampling::DEFAULT_PORTAL_WEIGHT;
use skyport::integrator::{DomeStrategy, PortalPick};
use skyport::scene::{BuildOptions, Scene};

use crate::args::scene::check_resolution;
use crate::progress::BarProgress;

/// Options of `skyport demo`.
#[derive(Args)]
pub struct DemoArgs {
    /// Folder for the images and the table.
    #[arg(short, long, default_value = "demo-output")]
    output: PathBuf,
    /// Samples per pixel of each compared strategy.
    #[arg(long, default_value_t = 32)]
    spp: u32,
    /// Samples per pixel of the reference (portal solid-angle sampling, another seed).
    #[arg(long, default_value_t = 512)]
    reference_spp: u32,
    /// Image width.
    #[arg(long, default_value_t = 240)]
    width: u32,
    /// Image height.
    #[arg(long, default_value_t = 180)]
    height: u32,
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
    check_resolution(args.width, args.height)?;
    std::fs::create_dir_all(&args.output).with_context(|| format!("cannot create {}", args.output.display()))?;
    let scene = Scene::build(demo_scene(args.width, args.height), &BuildOptions::default())?;
    let samples_per_row = args.width as u64 * args.spp as u64;
    let mut run = RunSettings { spp: args.reference_spp, seed: 1_000_003, threads: args.threads, pick: PortalPick::SolidAngleRadiance, portal_weight: DEFAULT_PORTAL_WEIGHT };
    eprintln!("demo: a room lit by a uniform dome through a skylight, {}x{}; reference at {} spp", args.width, args.height, args.reference_spp);
    let bar = BarProgress::new(args.quiet, args.width as u64 * args.reference_spp as u64);
    let (reference, ref_stats) = render_strategy(&scene, DomeStrategy::PortalSolidAngle, &run, &bar).map_err(anyhow::Error::msg)?;
    bar.finish();
    eprintln!("reference rendered in {:.1} s", ref_stats.time.as_secs_f64());
    run.spp = args.spp;
    run.seed = 0;
    let mut runs = Vec::new();
    for strategy in [DomeStrategy::Dome, DomeStrategy::PortalArea, DomeStrategy::PortalSolidAngle] {
        let bar = BarProgress::new(args.quiet, samples_per_row);
        runs.push(run_strategy(&scene, strategy, &run, &reference, &bar).map_err(anyhow::Error::msg)?);
        bar.finish();
    }
    let table = markdown_table(&runs);
    println!("{table}");
    std::fs::write(args.output.join("table.md"), &table)?;
    for r in &runs {
        image_io::write_png(&args.output.join(format!("{}.png", r.strategy.name())), r.image.width, r.image.height, &r.image.pixels, args.exposure)?;
    }
    image_io::write_exr(&args.output.join("reference.exr"), reference.width, reference.height, &reference.pixels)?;
    let mut strip: Vec<&skyport::film::Image> = runs.iter().map(|r| &r.image).collect();
    strip.push(&reference);
    let strip = side_by_side(&strip, 4);
    let path = args.output.join("comparison.png");
    image_io::write_png(&path, strip.width, strip.height, &strip.pixels, args.exposure)?;
    eprintln!(
        "wrote {}: left to right {} at {} spp each, then the {}-spp reference",
        path.display(),
        runs.iter().map(|r| r.strategy.name()).collect::<Vec<_>>().join(", "),
        args.spp,
        args.reference_spp
    );
    Ok(())
}
