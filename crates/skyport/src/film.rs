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

    /// The running sums `(sum, sum of squares, count)`, exactly as accumulated (for saving a
    /// render to resume it later; see [`PixelAccumulator::from_sums`]).
    pub fn sums(&self) -> ([f64; 3], [f64; 3], u32) {
        (self.sum, self.sum_sq, self.count)
    }

    /// An accumulator holding the given running sums, so that adding further samples gives
    /// bit for bit what adding every sample to one accumulator would have.
    pub fn from_sums(sum: [f64; 3], sum_sq: [f64; 3], count: u32) -> Self {
        Self { sum, sum_sq, count }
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

/// The running sums of every pixel of a render in progress, row-major, row 0 at the top.
///
/// Rendering more samples into it continues each pixel's sums in sample order, so an image
/// rendered in passes (even across program runs, through [`AccumulationImage::to_bytes`])
/// is bit-identical to one rendered in one go.
#[derive(Clone, Debug)]
pub struct AccumulationImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// One accumulator per pixel.
    pub pixels: Vec<PixelAccumulator>,
}

/// Magic bytes of [`AccumulationImage::to_bytes`].
const ACCUMULATION_MAGIC: &[u8; 8] = b"SKYACC01";
/// Bytes per pixel in [`AccumulationImage::to_bytes`]: six f64 sums and a u32 count.
const ACCUMULATION_PIXEL_BYTES: usize = 6 * 8 + 4;

impl AccumulationImage {
    /// An image of `width` x `height` pixels with no samples.
    pub fn new(width: u32, height: u32) -> Self {
        Self { width, height, pixels: vec![PixelAccumulator::default(); width as usize * height as usize] }
    }

    /// The finished image: per-pixel means and variances of the means.
    pub fn to_image(&self) -> Image {
        let (pixels, variance) = self.pixels.iter().map(PixelAccumulator::finish).unzip();
        Image { width: self.width, height: self.height, pixels, variance }
    }

    /// The sums as bytes (little-endian, exact), for [`AccumulationImage::from_bytes`].
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(16 + self.pixels.len() * ACCUMULATION_PIXEL_BYTES);
        out.extend_from_slice(ACCUMULATION_MAGIC);
        out.extend_from_slice(&self.width.to_le_bytes());
        out.extend_from_slice(&self.height.to_le_bytes());
        for p in &self.pixels {
            for v in p.sum.iter().chain(&p.sum_sq) {
                out.extend_from_slice(&v.to_le_bytes());
            }
            out.extend_from_slice(&p.count.to_le_bytes());
        }
        out
    }

    /// Reads what [`AccumulationImage::to_bytes`] wrote; an error for anything else.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, String> {
        let header = bytes.get(..16).ok_or("accumulation data is truncated (no header)")?;
        if &header[..8] != ACCUMULATION_MAGIC {
            return Err("not skyport accumulation data (bad magic)".into());
        }
        let u32_at = |b: &[u8], i: usize| u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
        let (width, height) = (u32_at(header, 8), u32_at(header, 12));
        let n = width as usize * height as usize;
        let body = &bytes[16..];
        if body.len() != n.saturating_mul(ACCUMULATION_PIXEL_BYTES) {
            return Err(format!("accumulation data for {width}x{height} pixels has {} bytes, expected {}", body.len(), n * ACCUMULATION_PIXEL_BYTES));
        }
        let pixels = body
            .chunks_exact(ACCUMULATION_PIXEL_BYTES)
            .map(|c| {
                let f = |k: usize| f64::from_le_bytes(c[8 * k..8 * k + 8].try_into().expect("8 bytes"));
                PixelAccumulator::from_sums([f(0), f(1), f(2)], [f(3), f(4), f(5)], u32_at(c, 48))
            })
            .collect();
        Ok(Self { width, height, pixels })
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accumulation_round_trips_through_bytes() {
        let mut acc = AccumulationImage::new(3, 2);
        for (i, p) in acc.pixels.iter_mut().enumerate() {
            p.add(Rgb::new(i as f32 * 0.1, 1.0 / 3.0, 7.5));
            p.add(Rgb::new(0.25, i as f32, 1e-7));
        }
        let back = AccumulationImage::from_bytes(&acc.to_bytes()).unwrap();
        assert_eq!((back.width, back.height), (3, 2));
        assert_eq!(back.to_image(), acc.to_image());
        assert!(back.pixels.iter().zip(&acc.pixels).all(|(a, b)| a.sums() == b.sums()));
        let bytes = acc.to_bytes();
        assert!(AccumulationImage::from_bytes(&bytes[..bytes.len() - 1]).is_err());
        assert!(AccumulationImage::from_bytes(b"not an accumulation").is_err());
    }
}
