//! The film: per-pixel accumulation of radiance samples in linear float, the reconstruction
//! filter, and the finished image with its per-pixel standard error.

use glam::Vec2;

use crate::sampler::Sampler;
use crate::scene::description::FilterDesc;
use crate::Rgb;

/// Filter importance sampling (pbrt-v4, section 8.8): the sample position inside the pixel's
/// footprint is drawn from the filter itself, so every sample has weight 1 and each pixel
/// only needs its own samples (which keeps rendering deterministic under any threading).
#[derive(Clone, Copy, Debug)]
pub struct PixelFilter {
    desc: FilterDesc,
}

impl PixelFilter {
    /// The filter described by `desc`.
    pub fn new(desc: FilterDesc) -> Self {
        Self { desc }
    }

    /// An offset from the pixel centre, in pixels.
    pub fn sample_offset(&self, sampler: &mut Sampler) -> Vec2 {
        match self.desc {
            FilterDesc::Box => sampler.next_2d() - Vec2::splat(0.5),
            FilterDesc::Gaussian { stddev } => {
                // Truncated at 4 sigma like Mitsuba 3's gaussian; each axis by Box-Muller with
                // rejection of the tails, which gives exactly the truncated density.
                let radius = 4.0 * stddev;
                let mut axis = || {
                    for _ in 0..32 {
                        let u = sampler.next_2d();
                        let r = (-2.0 * (1.0 - u.x).ln()).sqrt();
                        let v = r * (std::f32::consts::TAU * u.y).cos() * stddev;
                        if v.abs() <= radius {
                            return v;
                        }
                    }
                    0.0
                };
                Vec2::new(axis(), axis())
            }
        }
    }
}

/// Running sums of one pixel's samples.
#[derive(Clone, Copy, Debug, Default)]
pub struct PixelAccumulator {
    sum: [f64; 3],
    sum_sq: [f64; 3],
    count: u32,
}

impl PixelAccumulator {
    /// Adds one radiance sample.
    #[inline]
    pub fn add(&mut self, c: Rgb) {
        for (k, v) in c.to_array().into_iter().enumerate() {
            let v = v as f64;
            self.sum[k] += v;
            self.sum_sq[k] += v * v;
        }
        self.count += 1;
    }

    /// The pixel's mean and the variance of that mean (sample variance / n).
    pub fn finish(&self) -> (Rgb, Rgb) {
        if self.count == 0 {
            return (Rgb::ZERO, Rgb::ZERO);
        }
        let n = self.count as f64;
        let mut mean = [0.0f32; 3];
        let mut var = [0.0f32; 3];
        for k in 0..3 {
            let m = self.sum[k] / n;
            mean[k] = m as f32;
            if self.count > 1 {
                var[k] = (((self.sum_sq[k] - n * m * m) / (n - 1.0)).max(0.0) / n) as f32;
            }
        }
        (Rgb::from_array(mean), Rgb::from_array(var))
    }
}

/// A finished image in linear RGB, row-major, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Pixel means.
    pub pixels: Vec<Rgb>,
    /// Per-pixel variance of the mean (squared standard error), per channel.
    pub variance: Vec<Rgb>,
}

impl Image {
    /// The pixel at (x, y).
    pub fn pixel(&self, x: u32, y: u32) -> Rgb {
        self.pixels[(y * self.width + x) as usize]
    }

    /// Mean over all pixels and channels.
    pub fn mean(&self) -> f64 {
        let s: f64 = self.pixels.iter().map(|p| (p.x + p.y + p.z) as f64).sum();
        s / (3.0 * self.pixels.len().max(1) as f64)
    }

    /// Standard error of [`Image::mean`], from the per-pixel variances (pixels independent).
    pub fn mean_standard_error(&self) -> f64 {
        let n = 3.0 * self.pixels.len().max(1) as f64;
        let v: f64 = self.variance.iter().map(|v| (v.x + v.y + v.z) as f64).sum();
        v.sqrt() / n
    }
}
