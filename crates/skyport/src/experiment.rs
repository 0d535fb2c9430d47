//! Strategy comparisons: render one scene with several dome sampling strategies at equal
//! samples per pixel and measure each against a reference. The `demo` and `bench` commands
//! are built on this.

use std::fmt::Write as _;
use std::ops::Range;
use std::sync::Arc;
use std::time::Duration;

use crate::compare::{compare, CompareError, ErrorMetrics};
use crate::film::{AccumulationImage, Image};
use crate::integrator::guiding::{self, Guiding, GuidingError, GuidingOptions, Learn};
use crate::integrator::{setup, DomeSamplingError, DomeStrategy, IntegratorOptions, PortalPick};
use crate::render::{image_size, render_for, Progress, RenderError, RenderSettings, RenderStats};
use crate::sampler::SamplerKind;
use crate::scene::Scene;

/// Why a strategy run (set-up, render, measurement) failed: the error of the step that
/// failed, or a reference of the wrong size.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// The strategy could not be set up (including the pilot pass of `auto`).
    #[error(transparent)]
    Setup(#[from] DomeSamplingError),
    /// The render could not run.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// The guide could not be trained.
    #[error(transparent)]
    Guiding(#[from] GuidingError),
    /// Another backend than the CPU ([`PassRenderer`]) could not render; its message.
    #[error("{0}")]
    Backend(String),
    /// The image could not be compared with the reference.
    #[error(transparent)]
    Compare(#[from] CompareError),
    /// The image to measure and the reference differ in size.
    #[error("image {width}x{height} and reference {reference_width}x{reference_height} differ in size")]
    ImageSize {
        /// Width of the image.
        width: u32,
        /// Height of the image.
        height: u32,
        /// Width of the reference.
        reference_width: u32,
        /// Height of the reference.
        reference_height: u32,
    },
    /// The scene renders an image of another size than the reference.
    #[error("the scene renders {width}x{height} but the reference is {reference_width}x{reference_height}")]
    ReferenceSize {
        /// Width the scene renders.
        width: u32,
        /// Height the scene renders.
        height: u32,
        /// Width of the reference.
        reference_width: u32,
        /// Height of the reference.
        reference_height: u32,
    },
}

/// One strategy's render and its error against the reference.
#[derive(Clone, Debug)]
pub struct StrategyRun {
    /// What was rendered: the strategy, sampler and guiding.
    pub technique: Technique,
    /// Samples per pixel (reached, for a time budget).
    pub spp: u32,
    /// What the run was given: the sample count, or the time budget.
    pub budget: Budget,
    /// The image.
    pub image: Image,
    /// Timings and ray counts.
    pub stats: RenderStats,
    /// Error against the reference.
    pub metrics: ErrorMetrics,
}

impl StrategyRun {
    /// What was rendered: the strategy, with the sampler and guiding when `full`.
    pub fn label(&self, full: bool) -> String {
        self.technique.label(full)
    }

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
    /// Which random numbers the samples draw.
    pub sampler: SamplerKind,
    /// Whether to guide the bounces.
    pub guiding: Guiding,
    /// Training rounds of the guide and of a learned dome (`None`:
    /// [`GuidingOptions::rounds_for`] the render's samples per pixel,
    /// [`guiding::TIME_BUDGET_ROUNDS`] for a time budget).
    pub guiding_rounds: Option<u32>,
    /// Whether `auto` looks for the openings of a scene without portals
    /// ([`IntegratorOptions::find_portals`]).
    pub find_portals: bool,
}

impl RunSettings {
    /// The guides' training rounds for a render of `spp` samples per pixel.
    pub fn training_rounds(&self) -> u32 {
        self.guiding_rounds.unwrap_or_else(|| GuidingOptions::rounds_for(self.spp))
    }

    /// The integrator's options for `strategy` with these settings.
    pub fn integrator_options(&self, strategy: DomeStrategy) -> IntegratorOptions {
        IntegratorOptions {
            dome_sampling: strategy,
            portal_pick: self.pick,
            portal_weight: self.portal_weight,
            threads: self.threads,
            training_rounds: self.training_rounds(),
            seed: self.seed,
            sampler: self.sampler,
            find_portals: self.find_portals,
        }
    }
}

/// The render settings of `strategy` in `scene` (with `run.spp` samples per pixel or pass);
/// this trains the learned dome of `learned` and `auto`, runs the pilot pass of `auto` and
/// trains the guide of the bounces if on, on `run.threads` threads.
pub fn render_settings(scene: &Scene, strategy: DomeStrategy, run: &RunSettings) -> Result<RenderSettings, ExperimentError> {
    let mut integrator = setup(scene, &run.integrator_options(strategy))?;
    if run.guiding == Guiding::On {
        let options = GuidingOptions::new(Learn::Bounces, run.training_rounds(), run.seed, run.sampler, run.threads);
        integrator.guide = Some(Arc::new(guiding::train(scene, &integrator, &options)?));
    }
    Ok(RenderSettings { spp: run.spp, seed: run.seed, threads: run.threads, integrator, sampler: run.sampler })
}

/// Wall and CPU time a strategy spends before rendering (the learned dome's training, the
/// pilot pass of `auto` and its search for openings, the guide's training), which its
/// timings include.
pub fn setup_cost(settings: &RenderSettings) -> (Duration, Option<Duration>) {
    let sampling = &settings.integrator.dome_sampling;
    let tuning = sampling.tuning().map(|t| (t.time, t.cpu_time));
    let search = sampling.portal_search().map(|s| (s.time, s.cpu_time));
    let training = [settings.integrator.guide.as_ref().map(|g| g.stats), sampling.learned_training()].into_iter().flatten().map(|s| (s.time, s.cpu_time));
    tuning.into_iter().chain(search).chain(training).fold((Duration::ZERO, Some(Duration::ZERO)), |(time, cpu), (t, c)| (time + t, cpu.zip(c).map(|(a, b)| a + b)))
}

fn setup_time(settings: &RenderSettings) -> Duration {
    setup_cost(settings).0
}

/// Adds the set-up (pilot pass of `auto`, guide training) to `stats`' wall and CPU times.
fn add_setup(settings: &RenderSettings, stats: &mut RenderStats) {
    let (time, cpu) = setup_cost(settings);
    stats.time += time;
    if time > Duration::ZERO {
        stats.cpu_time = stats.cpu_time.zip(cpu).map(|(a, b)| a + b);
    }
}

/// What renders the passes of a run: the CPU renderer ([`CpuPasses`]), or another backend
/// adding samples to the same film (the CLI's GPU backend).
pub trait PassRenderer {
    /// Renders passes of `settings.spp` samples per pixel from `passes.start` into `acc` as
    /// long as the next is expected to end within `budget`, at least one and at most up to
    /// `passes.end`; returns the passes rendered and their stats ([`render_for`]'s contract).
    fn render_for(
        &self,
        scene: &Scene,
        settings: &RenderSettings,
        passes: Range<u32>,
        budget: Duration,
        acc: &mut AccumulationImage,
        progress: &dyn Progress,
    ) -> Result<(u32, RenderStats), ExperimentError>;
}

/// The CPU renderer ([`render_for`]).
pub struct CpuPasses;

impl PassRenderer for CpuPasses {
    fn render_for(
        &self,
        scene: &Scene,
        settings: &RenderSettings,
        passes: Range<u32>,
        budget: Duration,
        acc: &mut AccumulationImage,
        progress: &dyn Progress,
    ) -> Result<(u32, RenderStats), ExperimentError> {
        Ok(render_for(scene, settings, passes, budget, acc, progress)?)
    }
}

/// Renders `scene` with `strategy` and the given settings. The time includes the pilot
/// pass of `auto`.
pub fn render_strategy(scene: &Scene, strategy: DomeStrategy, run: &RunSettings, progress: &dyn Progress) -> Result<(Image, RenderStats), ExperimentError> {
    render_strategy_on(&CpuPasses, scene, strategy, run, None, progress).map(|(image, stats, _)| (image, stats))
}

/// Renders `scene` with `strategy` on `renderer`: one pass of `run.spp` samples per pixel
/// ([`render_strategy`]'s image), or with `budget`, whole passes of `run.spp` for as long as
/// it allows (at least one; see [`render_for`]). Returns the image, the stats and the
/// samples per pixel reached. Pass `k` always covers the same sample indices, so the image
/// is reproducible from the sample count alone.
pub fn render_strategy_on(
    renderer: &dyn PassRenderer,
    scene: &Scene,
    strategy: DomeStrategy,
    run: &RunSettings,
    budget: Option<Duration>,
    progress: &dyn Progress,
) -> Result<(Image, RenderStats, u32), ExperimentError> {
    let (width, height) = image_size(scene);
    let mut acc = AccumulationImage::new(width, height);
    let run = match budget {
        Some(_) => RunSettings { guiding_rounds: Some(run.guiding_rounds.unwrap_or(guiding::TIME_BUDGET_ROUNDS)), ..*run },
        None => *run,
    };
    let settings = render_settings(scene, strategy, &run)?;
    let (passes, budget) = match budget {
        Some(budget) => (0..u32::MAX / run.spp.max(1), budget.saturating_sub(setup_time(&settings))),
        None => (0..1, Duration::MAX),
    };
    let (done, mut stats) = renderer.render_for(scene, &settings, passes, budget, &mut acc, progress)?;
    add_setup(&settings, &mut stats);
    Ok((acc.to_image(), stats, done * run.spp))
}

/// Error metrics of `image` against `reference`, or a clear error if their sizes differ.
pub fn measure(image: &Image, reference: &Image) -> Result<ErrorMetrics, ExperimentError> {
    if (image.width, image.height) != (reference.width, reference.height) {
        return Err(ExperimentError::ImageSize {
            width: image.width,
            height: image.height,
            reference_width: reference.width,
            reference_height: reference.height,
        });
    }
    Ok(compare(&image.pixels, &reference.pixels)?)
}

/// Renders `scene` with `strategy` and measures it against `reference`.
pub fn run_strategy(
    scene: &Scene,
    strategy: DomeStrategy,
    run: &RunSettings,
    reference: &Image,
    progress: &dyn Progress,
) -> Result<StrategyRun, ExperimentError> {
    run_budget(scene, strategy, Budget::Spp(run.spp), run, reference, progress)
}

/// Renders `scene` with `strategy` under `budget` and measures it against `reference`. For
/// [`Budget::Spp`] the count replaces `run.spp`; for [`Budget::Time`], `run.spp` is the
/// pass size.
pub fn run_budget(
    scene: &Scene,
    strategy: DomeStrategy,
    budget: Budget,
    run: &RunSettings,
    reference: &Image,
    progress: &dyn Progress,
) -> Result<StrategyRun, ExperimentError> {
    run_budget_on(&CpuPasses, scene, strategy, budget, run, reference, progress)
}

/// [`run_budget`] on `renderer`.
pub fn run_budget_on(
    renderer: &dyn PassRenderer,
    scene: &Scene,
    strategy: DomeStrategy,
    budget: Budget,
    run: &RunSettings,
    reference: &Image,
    progress: &dyn Progress,
) -> Result<StrategyRun, ExperimentError> {
    let (width, height) = image_size(scene);
    if (width, height) != (reference.width, reference.height) {
        return Err(ExperimentError::ReferenceSize { width, height, reference_width: reference.width, reference_height: reference.height });
    }
    let (image, stats, spp) = match budget {
        Budget::Spp(spp) => render_strategy_on(renderer, scene, strategy, &RunSettings { spp, ..*run }, None, progress)?,
        Budget::Time(limit) => render_strategy_on(renderer, scene, strategy, run, Some(limit), progress)?,
    };
    let metrics = measure(&image, reference)?;
    let technique = Technique { strategy, sampler: run.sampler, guiding: run.guiding };
    Ok(StrategyRun { technique, spp, budget, image, stats, metrics })
}

/// What a run is given: a sample count (equal-samples comparison) or a time budget
/// (equal-time comparison).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Budget {
    /// This many samples per pixel.
    Spp(u32),
    /// Whole passes for this long.
    Time(Duration),
}

impl Budget {
    /// A short label: `16 spp` or `10 s`.
    pub fn label(&self) -> String {
        match self {
            Budget::Spp(n) => format!("{n} spp"),
            Budget::Time(d) => format!("{} s", d.as_secs_f64()),
        }
    }

    /// A label fit for a file name: `16spp` or `10s`.
    pub fn file_label(&self) -> String {
        self.label().replace(' ', "")
    }
}

/// Whether `techniques` differ in sampler or guiding, so that their labels must name them
/// ([`Technique::label`]).
pub fn compares_samplers_or_guiding(techniques: impl IntoIterator<Item = Technique>) -> bool {
    let mut keys = techniques.into_iter().map(|t| (t.sampler, t.guiding));
    let first = keys.next();
    keys.any(|k| Some(k) != first)
}

/// The label of the baseline of `runs` (their first run), as its ratio columns name it.
fn baseline_label(runs: &[StrategyRun]) -> Option<String> {
    let full = compares_samplers_or_guiding(runs.iter().map(|r| r.technique));
    runs.first().map(|r| r.label(full))
}

/// The strategies a scene can compare: those that need no portal, and the portal
/// strategies when the scene has portals.
pub fn applicable_strategies(scene: &Scene) -> Vec<DomeStrategy> {
    DomeStrategy::ALL.into_iter().filter(|s| !s.needs_portals() || !scene.portals.is_empty()).collect()
}

/// What one bench run renders: a dome strategy with a sampler, guided or not.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Technique {
    /// How next-event estimation samples the dome.
    pub strategy: DomeStrategy,
    /// The random numbers.
    pub sampler: SamplerKind,
    /// Whether the bounces are guided.
    pub guiding: Guiding,
}

impl Technique {
    /// The strategy's name, followed by the sampler and ` guided` when `full` (a bench
    /// that compares samplers or guiding).
    pub fn label(&self, full: bool) -> String {
        if !full {
            return self.strategy.name().into();
        }
        let mut label = format!("{} {}", self.strategy.name(), self.sampler.name());
        if self.guiding == Guiding::On {
            label.push_str(" guided");
        }
        label
    }
}

/// A comparison plan: every strategy with every sampler and guiding setting at every budget.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchPlan {
    /// The strategies; the first (with the first sampler and guiding setting) is the
    /// baseline of the ratio columns.
    pub strategies: Vec<DomeStrategy>,
    /// The samplers.
    pub samplers: Vec<SamplerKind>,
    /// The guiding settings.
    pub guidings: Vec<Guiding>,
    /// Samples-per-pixel budgets.
    pub spps: Vec<u32>,
    /// Time budgets.
    pub times: Vec<Duration>,
}

impl BenchPlan {
    /// The techniques in order: strategies outer, then samplers, guiding innermost.
    pub fn techniques(&self) -> Vec<Technique> {
        let mut out = Vec::new();
        for &strategy in &self.strategies {
            for &sampler in &self.samplers {
                for &guiding in &self.guidings {
                    out.push(Technique { strategy, sampler, guiding });
                }
            }
        }
        out
    }

    /// The runs in order: budgets (sample counts, then times) outer, techniques inner.
    pub fn runs(&self) -> Vec<(Budget, Technique)> {
        let budgets = self.spps.iter().map(|&n| Budget::Spp(n)).chain(self.times.iter().map(|&t| Budget::Time(t)));
        let techniques = self.techniques();
        budgets.flat_map(|b| techniques.iter().map(move |&t| (b, t))).collect()
    }
}

/// The baseline of `run` in `runs`: the run of the first run's technique at the same budget.
fn baseline<'a>(runs: &'a [StrategyRun], run: &StrategyRun) -> Option<&'a StrategyRun> {
    let base = runs.first()?.technique;
    runs.iter().find(|b| b.technique == base && b.budget == run.budget)
}

/// One row of a bench table: the columns, then the two ratios to the baseline.
struct Row {
    strategy: &'static str,
    sampler: &'static str,
    guiding: &'static str,
    spp: u32,
    seconds: f64,
    samples_per_second: f64,
    mse: f64,
    rel_mse: f64,
    time_to_unit_variance: f64,
    mean_ratio: f64,
    rel_mse_ratio: f64,
    equal_time_ratio: f64,
}

impl Row {
    fn new(runs: &[StrategyRun], r: &StrategyRun) -> Self {
        let (rel_mse_ratio, equal_time_ratio) = match baseline(runs, r) {
            Some(b) => (b.metrics.rel_mse / r.metrics.rel_mse, b.time_to_unit_variance() / r.time_to_unit_variance()),
            None => (f64::NAN, f64::NAN),
        };
        Row {
            strategy: r.technique.strategy.name(),
            sampler: r.technique.sampler.name(),
            guiding: r.technique.guiding.name(),
            spp: r.spp,
            seconds: r.stats.time.as_secs_f64(),
            samples_per_second: r.stats.samples_per_second(),
            mse: r.metrics.mse,
            rel_mse: r.metrics.rel_mse,
            time_to_unit_variance: r.time_to_unit_variance(),
            mean_ratio: r.metrics.mean_ratio,
            rel_mse_ratio,
            equal_time_ratio,
        }
    }
}

/// The column names of [`bench_markdown`] and [`bench_csv`] after the budget: the
/// technique (strategy, sampler, guiding), the measured seven, then the two ratios to the
/// baseline technique named `base`.
fn columns(base: &str) -> Vec<String> {
    let mut cols: Vec<String> = ["strategy", "sampler", "guiding", "spp", "seconds", "samples/s", "MSE", "relMSE", "time to unit variance", "mean ratio"]
        .map(String::from)
        .to_vec();
    cols.push(format!("relMSE ratio ({base} / this)"));
    cols.push(format!("equal-time ratio ({base} / this)"));
    cols
}

/// The runs as Markdown: one table per budget (in the order the budgets first appear), with
/// rounded numbers. Time to unit variance is relMSE x seconds; the ratios compare each run
/// with the first run's strategy at the same budget ("x times lower").
pub fn bench_markdown(runs: &[StrategyRun]) -> String {
    let mut s = String::new();
    let Some(base) = baseline_label(runs) else { return s };
    let cols = columns(&base);
    let mut budgets: Vec<Budget> = Vec::new();
    for r in runs {
        if !budgets.contains(&r.budget) {
            budgets.push(r.budget);
        }
    }
    for budget in budgets {
        let title = match budget {
            Budget::Spp(n) => format!("Equal samples: {n} spp"),
            Budget::Time(_) => format!("Equal time: {}", budget.label()),
        };
        let _ = writeln!(s, "### {title}\n\n| {} |\n|---|{}", cols.join(" | "), "---:|".repeat(cols.len() - 1));
        for r in runs.iter().filter(|r| r.budget == budget) {
            let w = Row::new(runs, r);
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {:.2} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.4} | {:.2} | {:.2} |",
                w.strategy, w.sampler, w.guiding, w.spp, w.seconds, w.samples_per_second, w.mse, w.rel_mse, w.time_to_unit_variance, w.mean_ratio, w.rel_mse_ratio, w.equal_time_ratio
            );
        }
        s.push('\n');
    }
    s
}

/// The runs as CSV, one line per run in order: a `budget` column (`16spp`, `10s`), then the
/// columns of [`bench_markdown`], every number at full precision (shortest round-trip form).
pub fn bench_csv(runs: &[StrategyRun]) -> String {
    let Some(base) = baseline_label(runs) else { return String::new() };
    let mut s = format!("budget,{}\n", columns(&base).join(","));
    for r in runs {
        let w = Row::new(runs, r);
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.budget.file_label(),
            w.strategy,
            w.sampler,
            w.guiding,
            w.spp,
            w.seconds,
            w.samples_per_second,
            w.mse,
            w.rel_mse,
            w.time_to_unit_variance,
            w.mean_ratio,
            w.rel_mse_ratio,
            w.equal_time_ratio
        );
    }
    s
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
            r.technique.strategy.name(),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plan_runs_every_strategy_at_every_budget_baseline_first() {
        let plan = BenchPlan {
            strategies: vec![DomeStrategy::DOME, DomeStrategy::Mix],
            samplers: vec![SamplerKind::Sobol],
            guidings: vec![Guiding::Off],
            spps: vec![4, 8],
            times: vec![Duration::from_millis(1500)],
        };
        let t = |strategy| Technique { strategy, sampler: SamplerKind::Sobol, guiding: Guiding::Off };
        let runs = plan.runs();
        assert_eq!(runs.len(), 6);
        assert_eq!(runs[0], (Budget::Spp(4), t(DomeStrategy::DOME)));
        assert_eq!(runs[1], (Budget::Spp(4), t(DomeStrategy::Mix)));
        assert_eq!(runs[5], (Budget::Time(Duration::from_millis(1500)), t(DomeStrategy::Mix)));
        assert!(!compares_samplers_or_guiding(plan.techniques()));
        assert_eq!((runs[5].0.label(), runs[5].0.file_label(), Budget::Spp(8).file_label()), ("1.5 s".into(), "1.5s".into(), "8spp".into()));
    }

    #[test]
    fn plan_crosses_strategies_samplers_and_guiding() {
        let plan = BenchPlan {
            strategies: vec![DomeStrategy::DOME, DomeStrategy::Mix],
            samplers: vec![SamplerKind::Independent, SamplerKind::Sobol],
            guidings: vec![Guiding::Off, Guiding::On],
            spps: vec![16],
            times: vec![],
        };
        let runs = plan.runs();
        assert_eq!(runs.len(), 8);
        let off = Guiding::Off;
        assert_eq!(runs[0].1, Technique { strategy: DomeStrategy::DOME, sampler: SamplerKind::Independent, guiding: off });
        assert_eq!(runs[3].1, Technique { strategy: DomeStrategy::DOME, sampler: SamplerKind::Sobol, guiding: Guiding::On });
        assert_eq!(runs[7].1.label(true), "mix sobol guided");
        assert_eq!(runs[7].1.label(false), "mix");
        assert!(compares_samplers_or_guiding(plan.techniques()));
    }
}
