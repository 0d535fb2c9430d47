//! `skyport bench`: every strategy (with every sampler and guiding setting
//! asked for) at every sample count and time budget against one reference, written as a
//! Markdown and CSV table, a convergence plot, a labelled strip of the images with their
//! error maps, and every image as EXR.

use std::path::PathBuf;

use anyhow::{anyhow, bail, Context, Result};
use clap::Args;
use skyport::experiment::{
    applicable_strategies, bench_csv, bench_markdown, compares_samplers_or_guiding, run_budget_on, BenchPlan, Budget, CpuPasses, PassRenderer,
    RunSettings, StrategyRun,
};
use skyport::image_io;
use skyport::render::image_size;

use crate::args::sampling::SamplingArgs;
use crate::args::scene::SceneArgs;
use crate::gpu::BackendKind;
use crate::measure::read_reference;
use crate::progress::{RunsBar, Work};
use crate::timed::parse_duration;
use crate::{plot, strip};

/// Sample counts when neither `--spp` nor `--time-budget` is given.
const DEFAULT_SPP: [u32; 4] = [4, 8, 16, 32];

/// Options of `skyport bench`.
#[derive(Args, Debug)]
#[command(
    mut_arg("dome_sampling", |a| a.help("Strategies, comma-separated: dome, portal-area, portal-solid-angle, portal-masked, learned, mix, auto (default: all the scene supports). The first, with the first sampler and guiding setting, is the baseline of the ratio columns")),
    mut_arg("sampler", |a| a.help("Samplers to compare, comma-separated: independent, sobol (default: the scene's, else sobol)")),
    mut_arg("guiding", |a| a.help("Guiding settings to compare, comma-separated: off, on (default: off)"))
)]
pub struct BenchArgs {
    /// The scene and what to change in it.
    #[command(flatten)]
    scene: SceneArgs,
    /// How the dome is sampled.
    #[command(flatten)]
    sampling: SamplingArgs,
    /// The converged image to measure every run against (make one with `skyport reference`).
    #[arg(long)]
    reference: Option<PathBuf>,
    /// Samples per pixel, comma-separated (default 4,8,16,32 unless --time-budget is given).
    #[arg(long, value_delimiter = ',')]
    spp: Vec<u32>,
    /// Time budgets, comma-separated (e.g. 10s,30s; units ms, s, m, h): whole passes of
    /// --pass-spp samples until the budget is used up, the sample order fixed.
    #[arg(long, value_delimiter = ',')]
    time_budget: Vec<String>,
    /// Samples per pixel of one pass of a time-budget run.
    #[arg(long, default_value_t = 1)]
    pass_spp: u32,
    /// Output folder (default: bench-output/<scene name>, e.g. bench-output/sponza-scene-with-portals).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Which processor renders: cpu, or gpu (builds with the `gpu` feature; see `render
    /// --backend`). Times are wall-clock seconds either way.
    #[arg(long, value_enum, default_value_t = BackendKind::Cpu)]
    backend: BackendKind,
    /// Seed of the random streams (keep it unlike the reference's).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Exposure of the images in the strip, in stops.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    exposure: f32,
    /// Do not show a progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Runs `skyport bench`.
pub fn run(args: BenchArgs) -> Result<()> {
    let reference_path = args.reference.as_deref().ok_or_else(|| {
        anyhow!("bench needs a reference image: --reference REF.exr (render one with `skyport reference SCENE.xml --spp 1024 -o REF.exr`)")
    })?;
    let times = args.time_budget.iter().map(|t| parse_duration(t).map_err(|e| anyhow!("--time-budget: {e}"))).collect::<Result<Vec<_>>>()?;
    let spps = if args.spp.is_empty() && times.is_empty() { DEFAULT_SPP.to_vec() } else { args.spp.clone() };
    if spps.contains(&0) || args.pass_spp == 0 {
        bail!("sample counts must be at least 1");
    }
    if !reference_path.exists() {
        bail!("the reference {} does not exist (render one with `skyport reference`)", reference_path.display());
    }
    let scene = args.scene.build()?;
    let (width, height) = image_size(&scene);
    let reference = read_reference(reference_path, (width, height))?;
    let strategies = args.sampling.strategies(&scene, || applicable_strategies(&scene))?;
    let run = args.sampling.run_settings(&scene, args.pass_spp, args.seed, args.threads)?;
    let output = args.output.clone().unwrap_or_else(|| PathBuf::from("bench-output").join(args.scene.stem()));
    let images = output.join("images");
    std::fs::create_dir_all(&images).with_context(|| format!("cannot create {}", images.display()))?;

    let plan = BenchPlan { strategies, samplers: args.sampling.samplers(&scene), guidings: args.sampling.guidings(), spps, times };
    let techniques = plan.techniques();
    let (technique_count, full) = (techniques.len(), compares_samplers_or_guiding(techniques));
    let plan = plan.runs();
    eprintln!(
        "bench {}: {width}x{height} px, {} runs ({technique_count} techniques), reference {}, output {}",
        args.scene.stem(),
        plan.len(),
        reference_path.display(),
        output.display()
    );
    let pixels = width as u64 * height as u64;
    let work = |b: &Budget| match b {
        Budget::Spp(n) => Work::Samples(pixels * *n as u64),
        Budget::Time(t) => Work::Time(*t),
    };
    let bar = RunsBar::new(args.quiet, plan.iter().map(|(b, t)| (format!("{} at {}", t.label(full), b.label()), work(b))).collect());
    let gpu_device;
    let renderer: &dyn PassRenderer = match args.backend {
        BackendKind::Cpu => &CpuPasses,
        BackendKind::Gpu => {
            gpu_device = crate::gpu::device()?;
            &gpu_device
        }
    };
    let mut runs: Vec<StrategyRun> = Vec::with_capacity(plan.len());
    for (k, &(budget, technique)) in plan.iter().enumerate() {
        bar.start(k);
        let run = RunSettings { sampler: technique.sampler, guiding: technique.guiding, ..run };
        let r = run_budget_on(renderer, &scene, technique.strategy, budget, &run, &reference, &bar)?;
        bar.end();
        let path = images.join(format!("{}-{}.exr", technique.label(full).replace(' ', "-"), budget.file_label()));
        image_io::write_exr(&path, r.image.width, r.image.height, &r.image.pixels)?;
        bar.println(&format!(
            "[{}/{}] {} at {}: {} spp in {:.2} s, relMSE {:.4e}",
            k + 1,
            plan.len(),
            technique.label(full),
            budget.label(),
            r.spp,
            r.stats.time.as_secs_f64(),
            r.metrics.rel_mse
        ));
        runs.push(r);
    }
    bar.finish();

    let title = format!("{}, {width}x{height}", args.scene.stem());
    let table = format!(
        "# skyport bench: {title}\n\nReference `{}`; seed {}; seconds include set-up (the pilot pass of `auto` and its search for openings, the learned dome's and the guide's training); time to unit variance = relMSE x seconds; ratios: the first technique's value over this one's at the same budget (higher is better).\n\n{}",
        reference_path.display(),
        args.seed,
        bench_markdown(&runs)
    );
    write(&output.join("table.md"), &table)?;
    write(&output.join("table.csv"), &bench_csv(&runs))?;
    plot::convergence_plot(&output.join("convergence.png"), &runs, &format!("{title}: error against the reference"), plot::DEFAULT_SIZE)?;
    let shown = strip_runs(&runs);
    let reference_label = reference_path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    strip::comparison_strip(&output.join("strip.png"), &shown, &reference, &reference_label, args.exposure)?;
    println!("{table}");
    eprintln!("wrote {}: table.md, table.csv, convergence.png, strip.png, images/*.exr", output.display());
    Ok(())
}

/// The runs the strip shows: those at the largest sample count, else at the longest time.
fn strip_runs(runs: &[StrategyRun]) -> Vec<&StrategyRun> {
    let budget = runs.iter().map(|r| r.budget).filter(|b| matches!(b, Budget::Spp(_))).max().or_else(|| runs.iter().map(|r| r.budget).max());
    runs.iter().filter(|r| Some(r.budget) == budget).collect()
}

fn write(path: &std::path::Path, text: &str) -> Result<()> {
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}
