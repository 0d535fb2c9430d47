//! `skyport render`: one scene (any format) or the demo, with a progress bar, checkpoints,
//! time limits, passes and a measurement against a reference.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{bail, Result};
use clap::Args;
use skyport::experiment::{render_settings, RunSettings};
use skyport::integrator::guiding::Guiding;
use skyport::integrator::DomeStrategy;
use skyport::render::{Progress, RenderSettings};
use skyport::sampler::SamplerKind;

use crate::args::sampling::{one_strategy, one_value, SamplingArgs};
use crate::args::scene::SceneArgs;
use crate::output::{output_kind, write_outputs};
use crate::gpu::BackendKind;
use crate::progress::BarProgress;
use crate::{checkpoint, interrupt, measure, progress, timed};

/// Options of `skyport render`.
#[derive(Args)]
#[command(mut_arg("dome_sampling", |a| one_strategy(a, "How next-event estimation samples the dome: dome, portal-area, portal-solid-angle, portal-masked, learned, mix or auto (default: auto, which first looks for the openings of a scene without portals; with --backend gpu, dome in a scene without portals)")), mut_arg("sampler", one_value), mut_arg("guiding", one_value))]
pub struct RenderArgs {
    /// The scene and what to change in it.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// How the dome is sampled.
    #[command(flatten)]
    pub sampling: SamplingArgs,
    /// Output image (.exr, linear float; a .png preview is written beside it).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Samples per pixel (default: the scene's sampler).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Seed of the random streams.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Exposure of the PNG preview in stops.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub exposure: f32,
    /// Do not show a progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Measure the render against this reference image and print MSE, relMSE, mean ratio.
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Render whole passes of 1 spp until this time is up (e.g. 30s; --spp caps the passes),
    /// for equal-time comparisons; the sample order is fixed.
    #[arg(long, value_parser = timed::parse_duration)]
    pub time_limit: Option<Duration>,
    /// Save the accumulated film to FILE (atomically) every --checkpoint-interval, at the end
    /// and when interrupted; continue it later with --resume FILE.
    #[arg(long, value_name = "FILE")]
    pub checkpoint: Option<PathBuf>,
    /// How often to save the checkpoint (e.g. 60s, 5m).
    #[arg(long, value_name = "TIME", default_value = "60s", value_parser = timed::parse_duration)]
    pub checkpoint_interval: Duration,
    /// Continue the render saved in FILE (give the same options as the render that wrote it);
    /// a missing FILE starts from the first sample. Keeps checkpointing to FILE unless
    /// --checkpoint names another file. The result equals an uninterrupted render bit for bit.
    #[arg(long, value_name = "FILE")]
    pub resume: Option<PathBuf>,
    /// Render only the I-th (1-based) of N disjoint sets of sample indices (for splitting a
    /// render across machines; `skyport merge` combines the outputs). Its exact sums go to
    /// <output>.state (or --checkpoint FILE) for a bit-exact merge.
    #[arg(long, value_name = "I/N", value_parser = parse_pass)]
    pub pass: Option<(u32, u32)>,
    /// Which processor renders: cpu, or gpu (the wgpu backend of builds with the `gpu`
    /// feature; it prints its adapter and refuses, by name, what it does not cover yet).
    #[arg(long, value_enum, default_value_t = BackendKind::Cpu)]
    pub backend: BackendKind,
    /// Write FILE.png: where the sky light that crosses none of the scene's portals lands
    /// (false colour, the share per region, over the image in grey).
    #[arg(long, value_name = "FILE.png")]
    pub coverage_map: Option<PathBuf>,
}

/// Share of the sky light crossing no portal above which `render` warns.
const COVERAGE_WARNING: f64 = 0.05;

/// Measures and prints how much of the sky light reaching the camera crosses none of the
/// scene's portals, warning above [`COVERAGE_WARNING`]; returns the escapes for a map.
fn report_coverage(scene: &skyport::scene::Scene, paths: u32) -> Option<skyport::openings::EscapeSet> {
    let start = Instant::now();
    let (coverage, set) = skyport::openings::measure_coverage(scene, paths)?;
    let share = coverage.uncovered_share();
    eprintln!(
        "portal coverage: {:.1}% of the sky light reaching the camera crosses no portal ({} escapes of {} BSDF-sampled camera paths, {:.2} s)",
        100.0 * share,
        coverage.escapes,
        set.paths,
        start.elapsed().as_secs_f64()
    );
    if share > COVERAGE_WARNING {
        let file = scene.settings.source.display();
        eprintln!(
            "warning: {:.0}% of the sky light enters where no portal is: portal sampling cannot help there (the image stays right, only noisier); `skyport portals {file} -o portals.xml` finds the openings",
            100.0 * share
        );
    }
    Some(set)
}

/// Parses `--pass I/N` (1 <= I <= N).
fn parse_pass(text: &str) -> Result<(u32, u32), String> {
    let parsed = text.split_once('/').and_then(|(i, n)| Some((i.trim().parse::<u32>().ok()?, n.trim().parse::<u32>().ok()?)));
    match parsed {
        Some((i, n)) if (1..=n).contains(&i) => Ok((i, n)),
        _ => Err(format!("--pass '{text}': expected I/N with 1 <= I <= N, e.g. 3/8")),
    }
}

/// The sample indices of pass `i` of `n` (1-based) of a render of `spp` samples per pixel:
/// consecutive blocks, as equal as can be, whose union is `0..spp`.
fn pass_range(spp: u32, (i, n): (u32, u32)) -> Result<std::ops::Range<u32>> {
    let at = |k: u32| (spp as u64 * k as u64 / n as u64) as u32;
    let range = at(i - 1)..at(i);
    if range.is_empty() {
        bail!("pass {i}/{n} of a {spp}-spp render has no samples: split it into at most {spp} passes");
    }
    Ok(range)
}

/// Runs `skyport render`.
pub fn run(args: RenderArgs) -> Result<()> {
    let t_load = Instant::now();
    let scene = args.scene.build()?;
    let load_time = t_load.elapsed();
    let spp = args.spp.unwrap_or(scene.settings.spp).max(1);
    let default = match args.backend {
        BackendKind::Cpu => DomeStrategy::RENDER_DEFAULT,
        BackendKind::Gpu => DomeStrategy::without_search_default(!scene.portals.is_empty()),
    };
    let strategy = args.sampling.dome_sampling.first().copied().unwrap_or(default);
    if strategy.needs_portals() && scene.portals.is_empty() {
        eprintln!("warning: --dome-sampling {} needs portals, but the scene has none: using dome sampling", strategy.name());
    }
    let run = args.sampling.run_settings(&scene, spp, args.seed, args.threads)?;
    let (setup_start, setup_cpu) = (Instant::now(), skyport::cpu_time::process_cpu_time());
    let settings = render_settings(&scene, strategy, &run)?;
    let ds = &settings.integrator.dome_sampling;
    if ds.table_count() > 0 || ds.tuning().is_some() {
        let cpu = setup_cpu.zip(skyport::cpu_time::process_cpu_time()).map_or(String::new(), |(a, b)| format!(", {:.2} CPU s", (b - a).as_secs_f64()));
        eprintln!(
            "dome sampling {} set up in {:.2} s{cpu}: {} rectified tables, weights {}",
            strategy.name(),
            setup_start.elapsed().as_secs_f64(),
            ds.table_count(),
            ds.weights()
        );
    }
    if let Some(search) = ds.portal_search() {
        eprintln!("{search}");
    }
    if let Some(tuning) = ds.tuning() {
        eprintln!("{tuning}");
    }
    if let Some(stats) = ds.learned_training() {
        let kept = if ds.learned_dome().is_some() { "" } else { " (not kept by the pilot)" };
        eprintln!("learned dome{kept}: {stats}");
    }
    if let Some(guide) = &settings.integrator.guide {
        eprintln!("{}", guide.stats);
    }
    let film = &scene.settings.film;
    eprintln!(
        "scene {}: {} triangles, {} spheres, {} portals{}, {}x{} px, {spp} spp, dome sampling {}, {} (built in {:.2} s, loaded in {:.2} s)",
        scene.settings.source.display(),
        scene.triangles.len(),
        scene.spheres.len(),
        scene.portals.len(),
        ds.portal_search().map_or(String::new(), |s| format!(" ({} found)", s.found)),
        film.width,
        film.height,
        settings.integrator.dome_sampling.strategy().name(),
        scene.accel_name(),
        scene.accel_build_time().as_secs_f64(),
        load_time.as_secs_f64()
    );
    let (width, height) = skyport::render::image_size(&scene);
    let coverage_paths =
        if args.coverage_map.is_some() { skyport::openings::coverage_map_paths(width, height) } else { skyport::openings::COVERAGE_PATHS };
    let escapes = report_coverage(&scene, coverage_paths);
    if args.coverage_map.is_some() && escapes.is_none() {
        eprintln!("warning: --coverage-map needs a scene with portals and a dome light: no map written");
    }
    let reference = args.reference.as_deref().map(|p| measure::read_reference(p, (width, height))).transpose()?;
    let output = args.output.clone().unwrap_or_else(|| default_output(&args));
    output_kind(&output)?;
    // Without --spp a time limit alone bounds the render.
    let total_spp = match (args.time_limit, args.spp) {
        (Some(_), None) => u32::MAX,
        _ => spp,
    };
    let samples = match args.pass {
        Some(pass) => pass_range(total_spp, pass)?,
        None => 0..total_spp,
    };
    let identity = render_identity(&args, &run, &settings, total_spp);
    let checkpoint = args.checkpoint.clone().or_else(|| args.resume.clone()).or_else(|| args.pass.map(|_| checkpoint::state_path(&output)));
    let mut state = initial_state(args.resume.as_deref(), &identity, samples.start, (width, height))?;
    if let Some((i, n)) = args.pass {
        eprintln!("pass {i}/{n}: samples {}..{} of {total_spp}", samples.start, samples.end);
    }
    let (lo, hi) = state.acc.sample_counts();
    if hi > 0 {
        let done = if hi > lo { format!("{lo}..{hi}") } else { lo.to_string() };
        eprintln!("resuming {}: {done} of {} spp done", args.resume.as_deref().unwrap_or(Path::new("")).display(), samples.len());
    }
    let gpu_state;
    let mut backend: Box<dyn checkpoint::Backend> = match args.backend {
        BackendKind::Cpu => Box::new(checkpoint::CpuBackend { scene: &scene, settings: &settings }),
        BackendKind::Gpu => {
            gpu_state = crate::gpu::open(&scene, &settings)?;
            crate::gpu::backend(&gpu_state, &settings)?
        }
    };
    let cancel = interrupt::install()?;
    let plan = checkpoint::Plan {
        samples: samples.clone(),
        time_limit: args.time_limit,
        checkpoint: checkpoint.as_deref().map(|p| (p, args.checkpoint_interval)),
        cancel,
    };
    let outcome = if let Some(limit) = args.time_limit {
        let bar = progress::RunsBar::new(args.quiet, vec![(format!("1-spp passes for {} s", limit.as_secs_f64()), progress::Work::Time(limit))]);
        bar.start(0);
        let outcome = checkpoint::render_checkpointed(backend.as_mut(), &mut state, &plan, &|_| Box::new(&bar));
        bar.finish();
        outcome?
    } else {
        let bar = BarProgress::new(args.quiet, width as u64);
        let todo = samples.len() as u64 - state.acc.sample_counts().0 as u64;
        let rows = std::cell::Cell::new(0u64);
        let outcome = checkpoint::render_checkpointed(backend.as_mut(), &mut state, &plan, &|chunk| {
            let base = rows.get();
            rows.set(base + chunk as u64 * height as u64);
            Box::new(ChunkProgress { bar: &bar, base, per_row: chunk as u64, total: todo * height as u64 })
        });
        bar.finish();
        outcome?
    };
    let stats = outcome.stats;
    let (lo, hi) = state.acc.sample_counts();
    if hi == 0 {
        return Err(interrupt::Interrupted("stopped before the first sample: nothing written".into()).into());
    }
    if args.time_limit.is_some() {
        eprintln!("time limit {} s: {lo} spp reached in whole 1-spp passes", args.time_limit.unwrap_or_default().as_secs_f64());
    }
    let image = state.acc.to_image();
    let mut attributes: Vec<(String, String)> = identity.iter().map(|(k, v)| (format!("skyport.{k}"), v.clone())).collect();
    attributes.push(("skyport.samples".into(), format!("{}..{}", samples.start, samples.start + hi)));
    attributes.push(("skyport.spp".into(), lo.to_string()));
    attributes.push(("skyport.spp_max".into(), hi.to_string()));
    write_outputs(&output, &image, args.exposure, &attributes)?;
    eprintln!(
        "rendered in {:.2} s{}: {:.3} M samples/s, {:.3} M rays/s ({} rays, {} shadow rays){}",
        stats.time.as_secs_f64(),
        stats.cpu_time.map_or(String::new(), |c| format!(" ({:.2} CPU s)", c.as_secs_f64())),
        stats.samples_per_second() / 1e6,
        stats.rays_per_second() / 1e6,
        stats.rays,
        stats.shadow_rays,
        if stats.dropped_samples > 0 { format!(", {} non-finite samples dropped", stats.dropped_samples) } else { String::new() }
    );
    let spp_text = if hi > lo { format!("{lo} to {hi} spp per pixel") } else { format!("{lo} spp") };
    eprintln!("wrote {} ({spp_text})", output.display());
    if let Some(path) = &checkpoint {
        eprintln!("checkpoint {} ({} saved)", path.display(), outcome.checkpoints);
    }
    if let Some(reference) = &reference {
        measure::print_metrics(&skyport::experiment::measure(&image, reference)?);
    }
    if let (Some(path), Some(set)) = (&args.coverage_map, &escapes) {
        let (uncovered, total) = skyport::openings::coverage_map(&scene, set);
        let map = skyport::openings::coverage_overlay(&image.pixels, width, height, &uncovered, &total);
        skyport::image_io::write_png(path, width, height, &map, 0.0)?;
        eprintln!("wrote {} (share of the sky light crossing no portal, dark to yellow)", path.display());
    }
    if outcome.interrupted {
        let resume = checkpoint.as_ref().map_or(String::new(), |p| format!("; continue with --resume {}", p.display()));
        return Err(interrupt::Interrupted(format!("{spp_text} of {} written{resume}", samples.len())).into());
    }
    Ok(())
}

/// The state a render starts from: the checkpoint `resume` if given and present (checked
/// against `identity`, the image size and the first sample index), else no samples.
fn initial_state(resume: Option<&Path>, identity: &[(String, String)], first: u32, (width, height): (u32, u32)) -> Result<checkpoint::State> {
    let fresh = || checkpoint::State::new(identity.to_vec(), first, width, height);
    let Some(path) = resume else { return Ok(fresh()) };
    let Some(saved) = checkpoint::State::load(path, "state file")? else {
        eprintln!("note: no checkpoint {} yet: starting from the first sample", path.display());
        return Ok(fresh());
    };
    saved.check_identity(path, identity)?;
    if (saved.acc.width, saved.acc.height) != (width, height) || saved.first != first {
        bail!("{} holds samples from {} of a {}x{} image, not from {first} of {width}x{height}", path.display(), saved.first, saved.acc.width, saved.acc.height);
    }
    Ok(checkpoint::State { identity: identity.to_vec(), ..saved })
}

/// What determines a render's image, as `(key, value)` pairs: saved in checkpoints (a resumed
/// render must match) and, prefixed with `skyport.`, in the EXR header (merged passes must
/// match, but for `pass`).
fn render_identity(args: &RenderArgs, run: &RunSettings, settings: &RenderSettings, total_spp: u32) -> Vec<(String, String)> {
    let ds = &settings.integrator.dome_sampling;
    let mut pairs = args.scene.identity();
    pairs.extend([
        ("strategy".to_string(), ds.strategy().name().to_string()),
        ("portal_pick".into(), args.sampling.portal_pick.name().into()),
        ("portal_weight".into(), args.sampling.portal_weight.map_or("scene".into(), |w| w.to_string())),
        ("seed".into(), settings.seed.to_string()),
        ("spp_total".into(), total_spp.to_string()),
        ("pass".into(), args.pass.map_or("1/1".into(), |(i, n)| format!("{i}/{n}"))),
    ]);
    sampler_identity(&mut pairs, settings.sampler);
    guiding_identity(&mut pairs, run, ds.learned_training().is_some());
    // Passes over found portals never merge with passes of `--find-portals off`.
    if let Some(search) = ds.portal_search() {
        pairs.push(("found_portals".into(), search.found.to_string()));
    }
    // GPU and CPU images agree statistically, not bit for bit: their passes do not merge.
    if args.backend == BackendKind::Gpu {
        pairs.push(("backend".into(), "gpu".into()));
    }
    pairs
}

/// Names guiding and its rounds in an identity when it is on, and the learned dome's rounds
/// when the strategy `learns` one, so that passes with different guides never merge (renders
/// without either keep the identity they had).
pub fn guiding_identity(pairs: &mut Vec<(String, String)>, run: &RunSettings, learns: bool) {
    if run.guiding == Guiding::On {
        pairs.push(("guiding".into(), format!("on, {} rounds", run.training_rounds())));
    }
    if learns {
        pairs.push(("learned_dome".into(), format!("on, {} rounds", run.training_rounds())));
    }
}

/// Names a sampler other than the default in an identity, so that passes and checkpoints of
/// different samplers never merge; the independent sampler's identity is as it was before
/// samplers had kinds, so its older passes, checkpoints and reference states still fit.
pub fn sampler_identity(pairs: &mut Vec<(String, String)>, sampler: SamplerKind) {
    if sampler != SamplerKind::Independent {
        pairs.push(("sampler".into(), sampler.name().into()));
    }
}

/// Maps the rows of one chunk of passes onto the render's bar.
struct ChunkProgress<'a> {
    bar: &'a BarProgress,
    /// Row-passes finished before this chunk.
    base: u64,
    /// Passes in this chunk (row-passes per finished row).
    per_row: u64,
    /// Row-passes of the whole render.
    total: u64,
}

impl Progress for ChunkProgress<'_> {
    fn rows_done(&self, done: u64, _total: u64, rays: u64) {
        self.bar.rows_done(self.base + done * self.per_row, self.total, rays);
    }
}

/// The output when `-o` is not given: the scene file's stem, or `demo`, as EXR.
fn default_output(args: &RenderArgs) -> PathBuf {
    match args.scene.file() {
        Some(s) => PathBuf::from(s.file_stem().unwrap_or_default()).with_extension("exr"),
        None => PathBuf::from("demo.exr"),
    }
}

