//! Strategy comparisons: render one scene with several dome sampling strategies at equal
//! samples per pixel and measure each against a reference. The `demo` and `bench` commands
//! are built on this.

use std::fmt::Write as _;

use crate::compare::{compare, ErrorMetrics};
use crate::film::Image;
use crate::integrator::{DomeStrategy, PathIntegrator, PortalPick};
use crate::render::{render, Progress, RenderSettings, RenderStats};
use crate::scene::Scene;
use crate::Rgb;

/// One strategy's render and its error against the reference.
#[derive(Clone, Debug)]
pub struct StrategyRun {
    /// The strategy.
    pub strategy: DomeStrategy,
    /// Samples per pixel.
    pub spp: u32,
    /// The image.
    pub image: Image,
    /// Timings and ray counts.
    pub stats: RenderStats,
    /// Error against the reference.
    pub metrics: ErrorMetrics,
}

impl StrategyRun {
    /// Time to unit variance: relMSE times render seconds (lower is better; equal-time
    /// efficiency, independent of the sample count for an unbiased estimator).
    pub fn time_to_unit_variance(&self) -> f64 {
        self.metrics.rel_mse * self.stats.time.as_secs_f64()
    }
}

/// How to render each strategy.
#[derive(Clone, Copy, Debug)]
pub struct RunSettings {
    /// Samples per pixel.
    pub spp: u32,
    /// Seed.
    pub seed: u64,
    /// Worker threads (0 = all).
    pub threads: usize,
    /// Portal pick among several portals.
    pub pick: PortalPick,
    /// Portal probability for `mix`.
    pub portal_weight: f32,
}

/// Renders `scene` with `strategy` and the given settings.
pub fn render_strategy(scene: &Scene, strategy: DomeStrategy, run: &RunSettings, progress: &dyn Progress) -> Result<(Image, RenderStats), String> {
    let mut integrator = PathIntegrator::from_desc(&scene.settings.integrator);
    integrator.dome_sampling = scene.dome_sampling(strategy, run.pick, run.portal_weight);
    render(scene, &RenderSettings { spp: run.spp, seed: run.seed, threads: run.threads, integrator }, progress)
}

/// Renders `scene` with `strategy` and measures it against `reference`.
pub fn run_strategy(
    scene: &Scene,
    strategy: DomeStrategy,
    run: &RunSettings,
    reference: &Image,
    progress: &dyn Progress,
) -> Result<StrategyRun, String> {
    let (image, stats) = render_strategy(scene, strategy, run, progress)?;
    if (image.width, image.height) != (reference.width, reference.height) {
        return Err(format!("image {}x{} and reference {}x{} differ in size", image.width, image.height, reference.width, reference.height));
    }
    let metrics = compare(&image.pixels, &reference.pixels)?;
    Ok(StrategyRun { strategy, spp: run.spp, image, stats, metrics })
}

/// A Markdown table of the runs, with each run's relMSE and time to unit variance relative to
/// the first run's (the baseline): "x times lower error" at equal samples and at equal time.
pub fn markdown_table(runs: &[StrategyRun]) -> String {
    let mut s = String::from("| strategy | spp | seconds | relMSE | relMSE ratio (baseline / this) | time x relMSE | equal-time ratio | mean ratio |\n|---|---:|---:|---:|---:|---:|---:|---:|\n");
    let Some(base) = runs.first() else { return s };
    for r in runs {
        let _ = writeln!(
            s,
            "| {} | {} | {:.2} | {:.4e} | {:.2} | {:.4e} | {:.2} | {:.4} |",
            r.strategy.name(),
            r.spp,
            r.stats.time.as_secs_f64(),
            r.metrics.rel_mse,
            base.metrics.rel_mse / r.metrics.rel_mse,
            r.time_to_unit_variance(),
            base.time_to_unit_variance() / r.time_to_unit_variance(),
            r.metrics.mean_ratio
        );
    }
    s
}

/// The images side by side, left to right, separated by `gap` black columns.
pub fn side_by_side(images: &[&Image], gap: u32) -> Image {
    let height = images.iter().map(|i| i.height).max().unwrap_or(0);
    let width = images.iter().map(|i| i.width).sum::<u32>() + gap * images.len().saturating_sub(1) as u32;
    let mut pixels = vec![Rgb::ZERO; (width * height) as usize];
    let mut x0 = 0;
    for img in images {
        for y in 0..img.height {
            for x in 0..img.width {
                pixels[(y * width + x0 + x) as usize] = img.pixel(x, y);
            }
        }
        x0 += img.width + gap;
    }
    Image { width, height, variance: vec![Rgb::ZERO; pixels.len()], pixels }
}
