//! Rendering a scene: the path integrator over every pixel, in parallel with rayon.
//!
//! Rows are the unit of parallel work: each pixel's samples come from its own random
//! streams, so the image is bit-identical for any number of threads.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use glam::Vec2;
use rayon::prelude::*;

use crate::film::{Image, PixelAccumulator, PixelFilter};
use crate::integrator::{PathCounters, PathIntegrator};
use crate::sampler::Sampler;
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
}

/// Counts and timings of a render.
#[derive(Clone, Copy, Debug, Default)]
pub struct RenderStats {
    /// Wall-clock time of the render itself (not loading).
    pub time: Duration,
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
}

/// Progress of a running render: rows finished out of the total.
pub trait Progress: Sync {
    /// Called after each finished row with the number of rows done and rays traced so far.
    fn rows_done(&self, done: u64, total: u64, rays: u64);
}

/// No progress reporting.
pub struct NoProgress;

impl Progress for NoProgress {
    fn rows_done(&self, _done: u64, _total: u64, _rays: u64) {}
}

/// Renders `scene` and returns the image (of the crop window's size if the film has one).
pub fn render(scene: &Scene, settings: &RenderSettings, progress: &dyn Progress) -> Result<(Image, RenderStats), String> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(settings.threads)
        .build()
        .map_err(|e| format!("cannot start worker threads: {e}"))?;
    let film = &scene.settings.film;
    let (x0, y0, width, height) = match film.crop {
        Some(c) => (c.offset_x, c.offset_y, c.width, c.height),
        None => (0, 0, film.width, film.height),
    };
    let filter = PixelFilter::new(film.filter);
    let rows_done = AtomicU64::new(0);
    let rays_done = AtomicU64::new(0);
    let start = Instant::now();
    let rows: Vec<(Vec<Rgb>, Vec<Rgb>, PathCounters, u64)> = pool.install(|| {
        (0..height)
            .into_par_iter()
            .map(|row| {
                let y = y0 + row;
                let mut counters = PathCounters::default();
                let mut dropped = 0u64;
                let mut means = Vec::with_capacity(width as usize);
                let mut variances = Vec::with_capacity(width as usize);
                for col in 0..width {
                    let x = x0 + col;
                    let mut acc = PixelAccumulator::default();
                    for s in 0..settings.spp {
                        let mut sampler = Sampler::new(settings.seed, x, y, s);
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
                    let (m, v) = acc.finish();
                    means.push(m);
                    variances.push(v);
                }
                let done = rows_done.fetch_add(1, Ordering::Relaxed) + 1;
                let rays = rays_done.fetch_add(counters.rays + counters.shadow_rays, Ordering::Relaxed);
                progress.rows_done(done, height as u64, rays + counters.rays + counters.shadow_rays);
                (means, variances, counters, dropped)
            })
            .collect()
    });
    let time = start.elapsed();
    let mut stats = RenderStats { time, samples: width as u64 * height as u64 * settings.spp as u64, ..Default::default() };
    let mut pixels = Vec::with_capacity((width * height) as usize);
    let mut variance = Vec::with_capacity((width * height) as usize);
    for (m, v, c, d) in rows {
        pixels.extend(m);
        variance.extend(v);
        stats.rays += c.rays;
        stats.shadow_rays += c.shadow_rays;
        stats.dropped_samples += d;
    }
    Ok((Image { width, height, pixels, variance }, stats))
}
