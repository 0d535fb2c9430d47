//! Rendering a scene: the path integrator over every pixel, in parallel with rayon.
//!
//! Rows are the unit of parallel work: each pixel's samples come from its own random
//! streams, so the image is bit-identical for any number of threads.
//!
//! Interruption ([`render_samples`]): a render can be cancelled through an [`AtomicBool`],
//! checked before each row. The rows in flight finish, the others are left as they were, so
//! every pixel holds a whole number of samples with consecutive indices and its mean is a
//! valid estimate; the pixels of the finished rows hold one pass more. Continuing such an
//! accumulation gives each pixel exactly the samples it lacks, so the final image is bit for
//! bit that of an uninterrupted render.

use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use glam::Vec2;
use rayon::prelude::*;

use crate::cpu_time::{cpu_time_since, process_cpu_time};
use crate::film::{AccumulationImage, Image, PixelFilter};
use crate::integrator::{PathCounters, PathIntegrator};
use crate::sampler::{Sampler, SamplerKind};
use crate::scene::Scene;
use crate::Rgb;

/// What to render and how.
#[derive(Clone, Debug)]
pub struct RenderSettings {
    /// Samples per pixel.
    pub spp: u32,
    /// Seed of all random streams.
    pub seed: u64,
    /// Worker threads (0 = all cores).
    pub threads: usize,
    /// The integrator.
    pub integrator: PathIntegrator,
    /// Which random numbers the samples draw.
    pub sampler: SamplerKind,
}

/// Why a render cannot run. Nothing is rendered when one of these is returned.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// `settings.spp` is zero: a pass without samples.
    #[error("a pass needs at least one sample per pixel")]
    NoSamples,
    /// The sample indices of the passes overflow a pixel's `u32` sample count.
    #[error("passes {passes:?} of {spp} spp exceed the {} samples a pixel can have", u32::MAX)]
    TooManySamples {
        /// The passes asked for.
        passes: Range<u32>,
        /// Samples per pixel of each pass.
        spp: u32,
    },
    /// The accumulation is not of the size the scene renders.
    #[error("the accumulation is {acc_width}x{acc_height} but the scene renders {width}x{height}")]
    AccumulationSize {
        /// Width of the accumulation.
        acc_width: u32,
        /// Height of the accumulation.
        acc_height: u32,
        /// Width the scene renders.
        width: u32,
        /// Height the scene renders.
        height: u32,
    },
    /// A pixel of the accumulation already holds more samples than the range asked for has.
    #[error("a pixel already holds {held} samples, more than the {len} of samples {samples:?}")]
    AlreadyHolds {
        /// The most samples any pixel holds.
        held: u32,
        /// Samples in the range.
        len: u32,
        /// The sample indices asked for.
        samples: Range<u32>,
    },
    /// The worker threads could not be started.
    #[error("cannot start worker threads: {0}")]
    Threads(rayon::ThreadPoolBuildError),
}

/// Counts and timings of a render.
#[derive(Clone, Copy, Debug, Default)]
pub struct RenderStats {
    /// Wall-clock time of the render itself (not loading).
    pub time: Duration,
    /// CPU time the process used meanwhile (all threads; user + system), where the platform
    /// reports it. On a shared machine this is the fairer cost measure than `time`.
    pub cpu_time: Option<Duration>,
    /// Pixel samples taken.
    pub samples: u64,
    /// Closest-hit rays.
    pub rays: u64,
    /// Shadow rays.
    pub shadow_rays: u64,
    /// Samples whose radiance was NaN, infinite or negative, dropped before the film.
    pub dropped_samples: u64,
}

impl RenderStats {
    /// Pixel samples per second.
    pub fn samples_per_second(&self) -> f64 {
        self.samples as f64 / self.time.as_secs_f64().max(1e-9)
    }

    /// All rays (closest-hit and shadow) per second.
    pub fn rays_per_second(&self) -> f64 {
        (self.rays + self.shadow_rays) as f64 / self.time.as_secs_f64().max(1e-9)
    }

    /// Adds the stats `s` of more samples (`first`: these hold nothing yet, so their CPU
    /// time becomes `s`'s; afterwards it is known only while every part's is).
    pub fn add(&mut self, s: &RenderStats, first: bool) {
        self.time += s.time;
        self.cpu_time = if first { s.cpu_time } else { self.cpu_time.zip(s.cpu_time).map(|(a, b)| a + b) };
        self.samples += s.samples;
        self.rays += s.rays;
        self.shadow_rays += s.shadow_rays;
        self.dropped_samples += s.dropped_samples;
    }
}

/// Progress of a running render: rows finished out of the total.
pub trait Progress: Sync {
    /// Called after each finished row with the number of rows done and rays traced so far.
    fn rows_done(&self, done: u64, total: u64, rays: u64);
}

impl<P: Progress + ?Sized> Progress for &P {
    fn rows_done(&self, done: u64, total: u64, rays: u64) {
        (**self).rows_done(done, total, rays);
    }
}

/// No progress reporting.
pub struct NoProgress;

impl Progress for NoProgress {
    fn rows_done(&self, _done: u64, _total: u64, _rays: u64) {}
}

/// Renders `scene` and returns the image (of the crop window's size if the film has one).
pub fn render(scene: &Scene, settings: &RenderSettings, progress: &dyn Progress) -> Result<(Image, RenderStats), RenderError> {
    let (width, height) = image_size(scene);
    let mut acc = AccumulationImage::new(width, height);
    let stats = render_passes(scene, settings, 0..1, &mut acc, progress)?;
    Ok((acc.to_image(), stats))
}

/// Width and height of the rendered image: the crop window's if the film has one.
pub fn image_size(scene: &Scene) -> (u32, u32) {
    let (_, _, width, height) = scene.settings.film.region();
    (width, height)
}

/// Renders passes `passes` into `acc`, each of `settings.spp` samples per pixel: pass `k`
/// adds the samples of indices `k * spp .. (k + 1) * spp` of every pixel, in index order.
/// Rendering passes `0..a` and later `a..b` into the same accumulation therefore gives bit
/// for bit the image of rendering `0..b` at once, which is [`render`] with `b * spp`
/// samples per pixel. The stats count only the samples of these passes.
pub fn render_passes(
    scene: &Scene,
    settings: &RenderSettings,
    passes: Range<u32>,
    acc: &mut AccumulationImage,
    progress: &dyn Progress,
) -> Result<RenderStats, RenderError> {
    let samples = pass_samples(settings.spp, passes)?;
    check_accumulation(scene, acc)?;
    let pool = thread_pool(settings.threads)?;
    Ok(sweep(&pool, scene, settings, Sweep { samples, fill: false, cancel: None }, acc, progress))
}

/// Brings every pixel of `acc` to the samples of indices `samples` (`settings.spp` is not
/// used). A pixel that holds `n` samples is taken to hold the first `n` of the range (as
/// this function leaves it) and gets the rest, in index order, so an accumulation built by
/// any sequence of calls with growing `samples.end`, interrupted or not, ends bit for bit as
/// one call would leave it.
///
/// `cancel` is checked before each row: once it is set the rows in flight finish and the
/// others are skipped (see the module documentation); the stats count the samples taken. An
/// error if a pixel already holds more samples than the range has.
pub fn render_samples(
    scene: &Scene,
    settings: &RenderSettings,
    samples: Range<u32>,
    acc: &mut AccumulationImage,
    cancel: &AtomicBool,
    progress: &dyn Progress,
) -> Result<RenderStats, RenderError> {
    check_accumulation(scene, acc)?;
    let len = samples.end.saturating_sub(samples.start);
    let (_, most) = acc.sample_counts();
    if most > len {
        return Err(RenderError::AlreadyHolds { held: most, len, samples });
    }
    let pool = thread_pool(settings.threads)?;
    Ok(sweep(&pool, scene, settings, Sweep { samples, fill: true, cancel: Some(cancel) }, acc, progress))
}

/// Renders whole passes of `settings.spp` samples per pixel into `acc`, from pass
/// `passes.start` on, as long as the next pass is expected to end within `budget` (the mean
/// pass time so far predicts it) and at most up to `passes.end`; always at least one pass.
/// Returns the number of passes rendered and their stats. As with [`render_passes`], the
/// image depends only on how many passes were reached, not on timing.
pub fn render_for(
    scene: &Scene,
    settings: &RenderSettings,
    passes: Range<u32>,
    budget: Duration,
    acc: &mut AccumulationImage,
    progress: &dyn Progress,
) -> Result<(u32, RenderStats), RenderError> {
    check_accumulation(scene, acc)?;
    let pool = thread_pool(settings.threads)?;
    passes_within(settings.spp, passes, budget, |samples| Ok(sweep(&pool, scene, settings, Sweep { samples, fill: false, cancel: None }, acc, progress)))
}

/// The pass loop of [`render_for`], for any renderer of one pass's samples: `render_pass`
/// gets the sample indices of pass `k` (`k * spp .. (k + 1) * spp`) for each pass from
/// `passes.start` on, as long as the next is expected to end within `budget` (the mean pass
/// time so far predicts it), at least one and at most up to `passes.end`. Returns the passes
/// rendered and their stats; an error if the sample indices overflow.
pub fn passes_within<E: From<RenderError>>(
    spp: u32,
    passes: Range<u32>,
    budget: Duration,
    mut render_pass: impl FnMut(Range<u32>) -> Result<RenderStats, E>,
) -> Result<(u32, RenderStats), E> {
    pass_samples(spp, passes.clone())?;
    let mut total = RenderStats::default();
    let mut done = 0u32;
    for pass in passes {
        let stats = render_pass(pass * spp..(pass + 1) * spp)?;
        total.add(&stats, done == 0);
        done += 1;
        let mean_pass = total.time / done;
        if total.time + mean_pass > budget {
            break;
        }
    }
    Ok((done, total))
}

/// The sample indices of `passes` of `spp` samples each, or an error if they overflow.
fn pass_samples(spp: u32, passes: Range<u32>) -> Result<Range<u32>, RenderError> {
    if spp == 0 {
        return Err(RenderError::NoSamples);
    }
    match (passes.start.checked_mul(spp), passes.end.checked_mul(spp)) {
        (Some(a), Some(b)) => Ok(a..b),
        _ => Err(RenderError::TooManySamples { passes, spp }),
    }
}

fn check_accumulation(scene: &Scene, acc: &AccumulationImage) -> Result<(), RenderError> {
    let (width, height) = image_size(scene);
    if (acc.width, acc.height) != (width, height) || acc.pixels.len() != width as usize * height as usize {
        return Err(RenderError::AccumulationSize { acc_width: acc.width, acc_height: acc.height, width, height });
    }
    Ok(())
}

fn thread_pool(threads: usize) -> Result<rayon::ThreadPool, RenderError> {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(RenderError::Threads)
}

/// Which samples one sweep over the image adds.
struct Sweep<'a> {
    /// Sample indices.
    samples: Range<u32>,
    /// Whether a pixel holding `n` samples already has the first `n` of `samples` (and gets
    /// only the rest) rather than getting all of them.
    fill: bool,
    /// Skip the rows not yet started once this is set.
    cancel: Option<&'a AtomicBool>,
}

/// Adds the samples `plan` says to every pixel of `acc` (whose size was checked).
fn sweep(
    pool: &rayon::ThreadPool,
    scene: &Scene,
    settings: &RenderSettings,
    plan: Sweep,
    acc: &mut AccumulationImage,
    progress: &dyn Progress,
) -> RenderStats {
    let Sweep { samples, fill, cancel } = plan;
    let (x0, y0, width, height) = scene.settings.film.region();
    let filter = PixelFilter::new(scene.settings.film.filter);
    let rows_done = AtomicU64::new(0);
    let rays_done = AtomicU64::new(0);
    let start = Instant::now();
    let cpu_start = process_cpu_time();
    let rows: Vec<(PathCounters, u64, u64)> = pool.install(|| {
        acc.pixels
            .par_chunks_mut(width.max(1) as usize)
            .enumerate()
            .map(|(row, pixels)| {
                let y = y0 + row as u32;
                let mut counters = PathCounters::default();
                let mut dropped = 0u64;
                let mut taken = 0u64;
                if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                    return (counters, dropped, taken);
                }
                for (col, acc) in pixels.iter_mut().enumerate() {
                    let x = x0 + col as u32;
                    let first = if fill { samples.start.saturating_add(acc.count()) } else { samples.start };
                    taken += samples.end.saturating_sub(first) as u64;
                    for s in first..samples.end {
                        let mut sampler = Sampler::new(settings.sampler, settings.seed, x, y, s);
                        let pos = Vec2::new(x as f32 + 0.5, y as f32 + 0.5) + filter.sample_offset(&mut sampler);
                        let ray = scene.camera.generate_ray(pos);
                        let l = settings.integrator.li(scene, ray, &mut sampler, &mut counters);
                        // Guard at the sample boundary: no NaN or Inf ever reaches a pixel.
                        if l.is_finite() && l.min_element() >= 0.0 {
                            acc.add(l);
                        } else {
                            dropped += 1;
                            acc.add(Rgb::ZERO);
                        }
                    }
                }
                let done = rows_done.fetch_add(1, Ordering::Relaxed) + 1;
                let rays = rays_done.fetch_add(counters.rays + counters.shadow_rays, Ordering::Relaxed);
                progress.rows_done(done, height as u64, rays + counters.rays + counters.shadow_rays);
                (counters, dropped, taken)
            })
            .collect()
    });
    let time = start.elapsed();
    let mut stats = RenderStats { time, cpu_time: cpu_time_since(cpu_start), ..Default::default() };
    for (c, d, n) in rows {
        stats.rays += c.rays;
        stats.shadow_rays += c.shadow_rays;
        stats.dropped_samples += d;
        stats.samples += n;
    }
    stats
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::demo_scene;
    use crate::scene::BuildOptions;

    #[test]
    fn passes_add_up_to_one_render_bit_for_bit() {
        for sampler in SamplerKind::ALL {
            passes_add_up_with(sampler);
        }
    }

    fn passes_add_up_with(sampler: SamplerKind) {
        let scene = Scene::build(demo_scene(12, 8), &BuildOptions::default()).unwrap();
        let integrator = PathIntegrator::from_desc(&scene.settings.integrator);
        let whole = RenderSettings { spp: 6, seed: 3, threads: 2, integrator, sampler };
        let (expected, _) = render(&scene, &whole, &NoProgress).unwrap();
        let passes = RenderSettings { spp: 2, ..whole.clone() };
        let mut acc = AccumulationImage::new(12, 8);
        let first = render_passes(&scene, &passes, 0..1, &mut acc, &NoProgress).unwrap();
        let rest = render_passes(&scene, &passes, 1..3, &mut acc, &NoProgress).unwrap();
        assert_eq!(first.samples + rest.samples, 12 * 8 * 6);
        assert_eq!(acc.to_image(), expected);
        let one = RenderSettings { spp: 1, ..whole };
        let mut timed = AccumulationImage::new(12, 8);
        let (n, _) = render_for(&scene, &one, 0..6, Duration::from_secs(60), &mut timed, &NoProgress).unwrap();
        assert_eq!(n, 6, "a generous budget renders every allowed pass");
        assert_eq!(timed.to_image(), expected);
        assert!(render_passes(&scene, &passes, 0..1, &mut AccumulationImage::new(3, 3), &NoProgress).is_err());
        assert!(render_passes(&scene, &passes, 0..u32::MAX, &mut acc, &NoProgress).is_err());
    }

    #[test]
    fn cancelled_and_continued_render_equals_one_render_bit_for_bit() {
        let scene = Scene::build(demo_scene(10, 6), &BuildOptions::default()).unwrap();
        let integrator = PathIntegrator::from_desc(&scene.settings.integrator);
        let settings = RenderSettings { spp: 1, seed: 9, threads: 2, integrator, sampler: SamplerKind::Independent };
        let mut expected = AccumulationImage::new(10, 6);
        render_samples(&scene, &settings, 2..7, &mut expected, &AtomicBool::new(false), &NoProgress).unwrap();
        // Cancel after the third row: only the rows already started are finished.
        struct CancelAfter<'a>(&'a AtomicBool);
        impl Progress for CancelAfter<'_> {
            fn rows_done(&self, done: u64, _total: u64, _rays: u64) {
                if done >= 3 {
                    self.0.store(true, Ordering::Relaxed);
                }
            }
        }
        let cancel = AtomicBool::new(false);
        let mut acc = AccumulationImage::new(10, 6);
        let stats = render_samples(&scene, &settings, 2..5, &mut acc, &cancel, &CancelAfter(&cancel)).unwrap();
        let (lo, hi) = acc.sample_counts();
        assert!(lo == 0 && hi == 3, "interrupted: counts {lo}..{hi}");
        assert_eq!(stats.samples, acc.pixels.iter().map(|p| p.count() as u64).sum::<u64>());
        let none = AtomicBool::new(false);
        render_samples(&scene, &settings, 2..5, &mut acc, &none, &NoProgress).unwrap();
        assert_eq!(acc.sample_counts(), (3, 3));
        render_samples(&scene, &settings, 2..7, &mut acc, &none, &NoProgress).unwrap();
        assert_eq!(acc.to_image(), expected.to_image());
        assert!(render_samples(&scene, &settings, 2..4, &mut acc, &none, &NoProgress).is_err(), "more samples than the range");
    }
}
