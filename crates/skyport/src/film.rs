//! The film: per-pixel accumulation of radiance samples in linear float, the reconstruction
//! filter, and the finished image with its per-pixel standard error.

use glam::Vec2;

use crate::sampler::Sampler;
use crate::description::FilterDesc;
use crate::Rgb;

/// The pixel `(column, row)` of path `path` of `paths` spread evenly over a `width` x
/// `height` image, in order (the pilot and escape passes).
pub fn spread_over_pixels(path: u32, paths: u32, width: u32, height: u32) -> (u32, u32) {
    let pixels = u64::from(width) * u64::from(height);
    let index = (u64::from(path) * 2 + 1) * pixels / (2 * u64::from(paths.max(1)));
    let width = u64::from(width.max(1));
    ((index % width) as u32, (index / width) as u32)
}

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

/// Fractional bits of the fixed-point sums of [`PixelAccumulator`]: a sample's value `v` is
/// added as the integer `round(v * 2^64)`. Values from 2^-41 (about 4.5e-13) up are exact; the
/// sum of a pixel saturates at 2^63 (about 9.2e18), far beyond any radiance.
pub const SUM_FRACTION_BITS: i32 = 64;

/// Running sums of one pixel's samples.
///
/// The sum of the values is a fixed-point integer (see [`SUM_FRACTION_BITS`]), so adding is
/// exact and associative: the mean is the same bit for bit whatever the order and grouping of
/// the samples, which makes passes, resumed renders and merges of renders split across
/// machines ([`PixelAccumulator::merge`]) identical to one render. The sum of squares, used
/// only for the variance estimate, is a plain `f64`: equal bit for bit when samples are added
/// in the same order, equal to rounding after a merge.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PixelAccumulator {
    sum: [i128; 3],
    sum_sq: [f64; 3],
    count: u32,
}

/// `v` in the fixed point of the sums (saturating; NaN becomes 0).
#[inline]
fn to_fixed(v: f64) -> i128 {
    (v * 2f64.powi(SUM_FRACTION_BITS)).round() as i128
}

impl PixelAccumulator {
    /// Adds one radiance sample (finite: the renderer drops others before they get here; a
    /// NaN channel would add 0 to the sum and NaN to the variance).
    #[inline]
    pub fn add(&mut self, c: Rgb) {
        for (k, v) in c.to_array().into_iter().enumerate() {
            let v = v as f64;
            self.sum[k] = self.sum[k].saturating_add(to_fixed(v));
            self.sum_sq[k] += v * v;
        }
        self.count = self.count.saturating_add(1);
    }

    /// Adds the samples of `other` (of the same pixel, other sample indices): the mean is bit
    /// for bit that of adding each of its samples here.
    pub fn merge(&mut self, other: &PixelAccumulator) {
        for k in 0..3 {
            self.sum[k] = self.sum[k].saturating_add(other.sum[k]);
            self.sum_sq[k] += other.sum_sq[k];
        }
        self.count = self.count.saturating_add(other.count);
    }

    /// Number of samples added.
    pub fn count(&self) -> u32 {
        self.count
    }

    /// The running sums `(sum, sum of squares, count)`, exactly as accumulated: the sum in the
    /// fixed point of [`SUM_FRACTION_BITS`] (for saving a render to resume it later; see
    /// [`PixelAccumulator::from_sums`]).
    pub fn sums(&self) -> ([i128; 3], [f64; 3], u32) {
        (self.sum, self.sum_sq, self.count)
    }

    /// An accumulator holding the given running sums, so that adding further samples gives
    /// bit for bit what adding every sample to one accumulator would have.
    pub fn from_sums(sum: [i128; 3], sum_sq: [f64; 3], count: u32) -> Self {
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
            let m = self.sum[k] as f64 * 2f64.powi(-SUM_FRACTION_BITS) / n;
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

/// Magic bytes of [`AccumulationImage::to_bytes`] (version 2: fixed-point sums).
const ACCUMULATION_MAGIC: &[u8; 8] = b"SKYACC02";
/// Bytes per pixel in [`AccumulationImage::to_bytes`]: three i128 sums, three f64 sums of
/// squares and a u32 count.
const ACCUMULATION_PIXEL_BYTES: usize = 3 * 16 + 3 * 8 + 4;

/// Why accumulations cannot be merged, or accumulation data cannot be read.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FilmError {
    /// [`AccumulationImage::merge`] of accumulations of different sizes.
    #[error("cannot merge a {other_width}x{other_height} accumulation into a {width}x{height} one")]
    MergeSize {
        /// Width of the accumulation merged into.
        width: u32,
        /// Height of the accumulation merged into.
        height: u32,
        /// Width of the accumulation merged.
        other_width: u32,
        /// Height of the accumulation merged.
        other_height: u32,
    },
    /// The data is shorter than the header.
    #[error("accumulation data is truncated (no header)")]
    Truncated,
    /// The data does not start with the accumulation magic bytes.
    #[error("not skyport accumulation data (bad magic)")]
    BadMagic,
    /// The pixel data is not of the length the header's size needs.
    #[error("accumulation data for {width}x{height} pixels has {len} bytes, expected {expected}")]
    BodySize {
        /// Width from the header.
        width: u32,
        /// Height from the header.
        height: u32,
        /// Bytes of pixel data present.
        len: usize,
        /// Bytes of pixel data the size needs.
        expected: usize,
    },
}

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
            for v in &p.sum {
                out.extend_from_slice(&v.to_le_bytes());
            }
            for v in &p.sum_sq {
                out.extend_from_slice(&v.to_le_bytes());
            }
            out.extend_from_slice(&p.count.to_le_bytes());
        }
        out
    }

    /// Adds the samples of `other`, an accumulation of the same image with other sample
    /// indices (another pass of a split render): see [`PixelAccumulator::merge`].
    pub fn merge(&mut self, other: &AccumulationImage) -> Result<(), FilmError> {
        if (self.width, self.height) != (other.width, other.height) || self.pixels.len() != other.pixels.len() {
            return Err(FilmError::MergeSize { width: self.width, height: self.height, other_width: other.width, other_height: other.height });
        }
        for (a, b) in self.pixels.iter_mut().zip(&other.pixels) {
            a.merge(b);
        }
        Ok(())
    }

    /// The smallest and largest number of samples of any pixel (`(0, 0)` without pixels).
    /// They differ only in a render interrupted in the middle of a pass.
    pub fn sample_counts(&self) -> (u32, u32) {
        let min = self.pixels.iter().map(|p| p.count).min().unwrap_or(0);
        let max = self.pixels.iter().map(|p| p.count).max().unwrap_or(0);
        (min, max)
    }

    /// Reads what [`AccumulationImage::to_bytes`] wrote; an error for anything else.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, FilmError> {
        let header = bytes.get(..16).ok_or(FilmError::Truncated)?;
        if &header[..8] != ACCUMULATION_MAGIC {
            return Err(FilmError::BadMagic);
        }
        let u32_at = |b: &[u8], i: usize| u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
        let (width, height) = (u32_at(header, 8), u32_at(header, 12));
        let n = width as usize * height as usize;
        let body = &bytes[16..];
        if body.len() != n.saturating_mul(ACCUMULATION_PIXEL_BYTES) {
            return Err(FilmError::BodySize { width, height, len: body.len(), expected: n.saturating_mul(ACCUMULATION_PIXEL_BYTES) });
        }
        let pixels = body
            .chunks_exact(ACCUMULATION_PIXEL_BYTES)
            .map(|c| {
                let i = |k: usize| i128::from_le_bytes(c[16 * k..16 * k + 16].try_into().expect("16 bytes"));
                let f = |k: usize| f64::from_le_bytes(c[48 + 8 * k..56 + 8 * k].try_into().expect("8 bytes"));
                PixelAccumulator::from_sums([i(0), i(1), i(2)], [f(0), f(1), f(2)], u32_at(c, 72))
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

    #[test]
    fn merged_sums_equal_one_accumulator_bit_for_bit() {
        // Values of very different magnitudes, where f64 addition would depend on the order.
        let values: Vec<Rgb> = (0..200).map(|i| Rgb::new(1e-7 * i as f32, 3.7e4 / (1 + i) as f32, (i % 7) as f32 * 0.1 + 1e-3)).collect();
        let mut whole = PixelAccumulator::default();
        values.iter().for_each(|&v| whole.add(v));
        let mut parts = [PixelAccumulator::default(); 3];
        for (i, &v) in values.iter().enumerate() {
            parts[i % 3].add(v);
        }
        let mut merged = parts[2];
        merged.merge(&parts[0]);
        merged.merge(&parts[1]);
        assert_eq!(merged.finish().0, whole.finish().0);
        assert_eq!(merged.count(), 200);
        let mut a = AccumulationImage::new(2, 1);
        assert!(a.merge(&AccumulationImage::new(1, 2)).is_err());
        a.pixels[0] = parts[0];
        assert_eq!(a.sample_counts(), (0, parts[0].count()));
    }
}
