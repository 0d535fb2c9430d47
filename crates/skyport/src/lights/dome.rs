//! The dome: radiance arriving from infinitely far away, uniform (`constant`) or from a
//! latitude-longitude image (`envmap`), with its own importance sampling.

use std::f32::consts::{FRAC_1_PI, PI};
use std::sync::Arc;

use glam::{Mat3, Vec2, Vec3};
use portal_sampling::distribution::{Distribution2D, DistributionError};
use portal_sampling::warp;

use crate::materials::Bitmap;
use crate::description::DomeDesc;
use crate::spectrum::luminance;
use crate::{Rgb, SceneError};

/// A direction sampled on the dome.
#[derive(Clone, Copy, Debug)]
pub struct DomeSample {
    /// Unit direction towards the dome, world space.
    pub direction: Vec3,
    /// Solid-angle pdf.
    pub pdf: f32,
    /// Radiance arriving from that direction, read with [`Dome::resolve`].
    pub radiance: SampleRadiance,
}

/// The radiance of a dome sample, read only where it is needed: an environment map's texels
/// are a cache miss, which next-event estimation need not pay for a sample whose shadow ray
/// is blocked (most of them, inside a room).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SampleRadiance {
    /// Known already (a constant dome).
    Known(Rgb),
    /// The environment map's radiance at its coordinates `uv` (where its own sampling
    /// landed, so that no direction has to be converted back).
    EnvMapAt(Vec2),
    /// The dome's radiance in the sample's direction (what other techniques sampled).
    Towards(Vec3),
}

/// A direction towards the dome with the map coordinates its radiance and pdf look up (for
/// an environment map), converted once: an escaped ray and a portal sample need both, and
/// each conversion costs an `atan2` and an `acos` ([`Dome::towards`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DomeDirection {
    /// Unit direction, world space.
    pub d: Vec3,
    /// Its coordinates in the environment map (none for a constant dome).
    uv: Option<Vec2>,
}

/// An environment light at infinity.
pub enum Dome {
    /// The same radiance from every direction.
    Constant {
        /// Radiance.
        radiance: Rgb,
    },
    /// A latitude-longitude image.
    EnvMap(EnvMap),
}

impl Dome {
    /// Builds the dome and, for an image, its sampling distribution.
    pub fn new(desc: &DomeDesc) -> Result<Dome, SceneError> {
        Ok(match desc {
            DomeDesc::Constant { radiance } => Dome::Constant { radiance: *radiance },
            DomeDesc::EnvMap { image, scale, to_world, source } => {
                Dome::EnvMap(EnvMap::new(image.clone(), *scale, Mat3::from_mat4(*to_world)).map_err(|e| SceneError::new(source, None, e.to_string()))?)
            }
        })
    }

    /// Radiance arriving from world direction `d` (unit).
    #[inline]
    pub fn radiance(&self, d: Vec3) -> Rgb {
        match self {
            Dome::Constant { radiance } => *radiance,
            Dome::EnvMap(m) => m.radiance(d),
        }
    }

    /// The radiance of a sample of this dome (see [`SampleRadiance`]).
    #[inline]
    pub fn resolve(&self, radiance: SampleRadiance) -> Rgb {
        match (radiance, self) {
            (SampleRadiance::Known(c), _) => c,
            (SampleRadiance::EnvMapAt(uv), Dome::EnvMap(m)) => m.radiance_at(uv),
            (SampleRadiance::Towards(d), _) => self.radiance(d),
            // A map coordinate of a constant dome: only a mixed-up caller makes one.
            (SampleRadiance::EnvMapAt(_), Dome::Constant { radiance }) => *radiance,
        }
    }

    /// Samples a direction with the dome's own strategy: uniform over the sphere for a
    /// constant dome, the image's luminance distribution for an env map.
    pub fn sample(&self, u: Vec2) -> Option<DomeSample> {
        match self {
            Dome::Constant { radiance } => {
                let direction = warp::sample_uniform_sphere(u);
                Some(DomeSample { direction, pdf: warp::uniform_sphere_pdf(), radiance: SampleRadiance::Known(*radiance) })
            }
            Dome::EnvMap(m) => m.sample(u),
        }
    }

    /// Starts loading what [`Dome::sample`] with `u` reads first into the cache (a hint: no
    /// effect on any result), so that its misses overlap the caller's work before it.
    #[inline]
    pub fn prefetch_sample(&self, u: Vec2) {
        if let Dome::EnvMap(m) = self {
            m.distribution.prefetch(u);
        }
    }

    /// The second step of [`prefetch_sample`](Self::prefetch_sample), once its loads have
    /// arrived.
    #[inline]
    pub fn prefetch_sample_cells(&self, u: Vec2) {
        if let Dome::EnvMap(m) = self {
            m.distribution.prefetch_cells(u);
        }
    }

    /// Solid-angle pdf of [`Dome::sample`] producing `d`.
    pub fn pdf(&self, d: Vec3) -> f32 {
        self.pdf_towards(&self.towards(d))
    }

    /// Unit world direction `d` with what this dome looks up for it.
    #[inline]
    pub fn towards(&self, d: Vec3) -> DomeDirection {
        match self {
            Dome::Constant { .. } => DomeDirection { d, uv: None },
            Dome::EnvMap(m) => DomeDirection { d, uv: Some(EnvMap::direction_to_uv(m.to_local * d)) },
        }
    }

    /// Starts loading what [`pdf_towards`](Self::pdf_towards) and
    /// [`radiance_towards`](Self::radiance_towards) read for `d` into the cache (a hint: no
    /// effect on any result), so that their misses overlap each other and the caller's work.
    #[inline]
    pub fn prefetch_towards(&self, d: &DomeDirection) {
        if let (Dome::EnvMap(m), Some(uv)) = (self, d.uv) {
            m.distribution.prefetch_pdf(uv);
            // The bitmap's own prefetch counts v from the bottom row.
            m.image.prefetch(Vec2::new(uv.x, 1.0 - uv.y));
        }
    }

    /// [`pdf`](Self::pdf) of a converted direction.
    #[inline]
    pub fn pdf_towards(&self, d: &DomeDirection) -> f32 {
        match (self, d.uv) {
            (Dome::EnvMap(m), Some(uv)) => m.pdf_at(uv),
            (Dome::EnvMap(m), None) => m.pdf(d.d),
            (Dome::Constant { .. }, _) => warp::uniform_sphere_pdf(),
        }
    }

    /// [`radiance`](Self::radiance) of a converted direction.
    #[inline]
    pub fn radiance_towards(&self, d: &DomeDirection) -> Rgb {
        self.resolve(self.sample_radiance(d))
    }

    /// The radiance of `d`, to be read with [`resolve`](Self::resolve) once it is needed.
    #[inline]
    pub fn sample_radiance(&self, d: &DomeDirection) -> SampleRadiance {
        match (self, d.uv) {
            (Dome::Constant { radiance }, _) => SampleRadiance::Known(*radiance),
            (Dome::EnvMap(_), Some(uv)) => SampleRadiance::EnvMapAt(uv),
            (Dome::EnvMap(_), None) => SampleRadiance::Towards(d.d),
        }
    }
}

/// A lat-long environment image with Mitsuba's orientation: in map space, +Y is up (row 0),
/// and the image's u coordinate is `atan2(x, -z) / 2 pi` (Mitsuba 3 `envmap.cpp`).
pub struct EnvMap {
    image: Arc<Bitmap>,
    scale: f32,
    to_world: Mat3,
    to_local: Mat3,
    distribution: Distribution2D,
}

/// Why an environment map cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EnvMapError {
    /// The image has no texels, or not width x height of them.
    #[error("environment image is empty or inconsistent")]
    Image,
    /// The radiance scale is negative, NaN or infinite.
    #[error("environment scale {0} is not a finite non-negative number")]
    Scale(f32),
    /// `to_world` is not a rotation (or not finite).
    #[error("environment to_world must be a rotation")]
    NotRotation,
    /// The texel weights could not form a sampling distribution.
    #[error("environment distribution: {0}")]
    Distribution(DistributionError),
}

impl EnvMap {
    /// Builds the sampling distribution: texel luminance times sin(theta) of the texel row,
    /// so that sampling is proportional to radiance per solid angle (pbrt-v3, section 14.2.4).
    pub fn new(image: Arc<Bitmap>, scale: f32, to_world: Mat3) -> Result<EnvMap, EnvMapError> {
        let (w, h) = (image.width() as usize, image.height() as usize);
        if w == 0 || h == 0 {
            return Err(EnvMapError::Image);
        }
        if !(scale.is_finite() && scale >= 0.0) {
            return Err(EnvMapError::Scale(scale));
        }
        if !to_world.is_finite() || (to_world.determinant().abs() - 1.0).abs() > 1e-3 {
            return Err(EnvMapError::NotRotation);
        }
        // The radiance is the bilinear interpolant of the texels, so a cell next to a bright
        // texel (the sun) sees up to half of it; weighting cells by their own texel alone
        // gives those directions a tiny pdf and the renders fireflies. Each cell's weight is
        // instead the integral of the interpolated luminance over it. Maps of up to 2^20
        // texels get two cells per texel on each axis, which follow the interpolant closer
        // (radiance over pdf at most 4x its mean in a cell, against 16x with one).
        let s = if w * h <= 1 << 20 { 2 } else { 1 };
        let lum: Vec<f32> = image.texels().map(|t| luminance(t).max(0.0)).collect();
        // The integral over sub-cell `k` of `s` of a texel, as weights of (previous, this,
        // next) texel: the interpolant is linear between texel centres.
        let kernel = |k: usize| -> [f32; 3] {
            match (s, k) {
                (1, _) => [0.125, 0.75, 0.125],
                (_, 0) => [0.25, 0.75, 0.0],
                _ => [0.0, 0.75, 0.25],
            }
        };
        // Along u (wrapping), then along v (clamped, as `lookup`).
        let mut along_u = vec![0.0f32; s * w * h];
        for y in 0..h {
            for x in 0..w {
                let (l, r) = ((x + w - 1) % w, (x + 1) % w);
                for k in 0..s {
                    let [a, b, c] = kernel(k);
                    along_u[y * s * w + s * x + k] = a * lum[y * w + l] + b * lum[y * w + x] + c * lum[y * w + r];
                }
            }
        }
        let (cw, ch) = (s * w, s * h);
        let mut weights = Vec::with_capacity(cw * ch);
        for y in 0..h {
            let (up, down) = (y.saturating_sub(1), (y + 1).min(h - 1));
            for k in 0..s {
                let [a, b, c] = kernel(k);
                let sin_theta = (((s * y + k) as f32 + 0.5) / ch as f32 * PI).sin();
                for x in 0..cw {
                    let cell = a * along_u[up * cw + x] + b * along_u[y * cw + x] + c * along_u[down * cw + x];
                    weights.push(cell * sin_theta);
                }
            }
        }
        let distribution = Distribution2D::new(&weights, cw, ch).map_err(EnvMapError::Distribution)?;
        Ok(EnvMap { image, scale, to_world, to_local: to_world.inverse(), distribution })
    }

    /// Map-space direction to the image's (u, v) in [0,1)^2, v = 0 at the top row.
    #[inline]
    pub fn direction_to_uv(d: Vec3) -> Vec2 {
        let u = (d.x.atan2(-d.z) * (0.5 * FRAC_1_PI)).rem_euclid(1.0);
        let v = d.y.clamp(-1.0, 1.0).acos() * FRAC_1_PI;
        Vec2::new(u, v)
    }

    /// Inverse of [`EnvMap::direction_to_uv`].
    #[inline]
    pub fn uv_to_direction(uv: Vec2) -> Vec3 {
        let (sin_t, cos_t) = (uv.y * PI).sin_cos();
        let (sin_p, cos_p) = (uv.x * 2.0 * PI).sin_cos();
        Vec3::new(sin_t * sin_p, cos_t, -sin_t * cos_p)
    }

    /// Radiance from world direction `d`, bilinearly interpolated (wrapping in u, clamped in v).
    pub fn radiance(&self, d: Vec3) -> Rgb {
        self.radiance_at(Self::direction_to_uv(self.to_local * d))
    }

    /// Radiance at map coordinates `uv` (as [`EnvMap::radiance`] of their direction).
    #[inline]
    pub fn radiance_at(&self, uv: Vec2) -> Rgb {
        self.lookup(uv) * self.scale
    }

    fn lookup(&self, uv: Vec2) -> Rgb {
        let (w, h) = (self.image.width() as i64, self.image.height() as i64);
        let x = uv.x * w as f32 - 0.5;
        let y = (uv.y * h as f32 - 0.5).clamp(0.0, (h - 1) as f32);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let y1 = (y0 + 1).min(h - 1);
        // Columns x0 and x0 + 1, wrapped (one division, and none inside the image).
        let xa = if (0..w).contains(&x0) { x0 } else { x0.rem_euclid(w) };
        let xb = if xa + 1 == w { 0 } else { xa + 1 };
        let i = |x: i64, y: i64| (y * w + x) as usize;
        let [t00, t10, t01, t11] = self.image.get4([i(xa, y0), i(xb, y0), i(xa, y1), i(xb, y1)]);
        t00.lerp(t10, fx).lerp(t01.lerp(t11, fx), fy)
    }

    /// Samples a direction proportionally to luminance (per solid angle).
    pub fn sample(&self, u: Vec2) -> Option<DomeSample> {
        let (uv, pdf_uv) = self.distribution.sample(u)?;
        let sin_theta = (uv.y * PI).sin();
        if sin_theta <= 0.0 || pdf_uv <= 0.0 {
            return None;
        }
        let direction = self.to_world * Self::uv_to_direction(uv);
        // d omega = 2 pi^2 sin(theta) du dv.
        let pdf = pdf_uv / (2.0 * PI * PI * sin_theta);
        Some(DomeSample { direction, pdf, radiance: SampleRadiance::EnvMapAt(uv) })
    }

    /// Solid-angle pdf of [`EnvMap::sample`] producing world direction `d`.
    pub fn pdf(&self, d: Vec3) -> f32 {
        self.pdf_at(Self::direction_to_uv(self.to_local * d))
    }

    /// [`pdf`](Self::pdf) of the direction with map coordinates `uv`.
    #[inline]
    pub fn pdf_at(&self, uv: Vec2) -> f32 {
        let sin_theta = (uv.y * PI).sin();
        if sin_theta <= 0.0 {
            return 0.0;
        }
        self.distribution.pdf(uv) / (2.0 * PI * PI * sin_theta)
    }

    /// The image (row 0 at the top: +Y of map space), before [`scale`](Self::scale).
    pub fn image(&self) -> &Bitmap {
        &self.image
    }

    /// The factor the texels are multiplied by.
    pub fn scale(&self) -> f32 {
        self.scale
    }

    /// The distribution over map coordinates that [`sample`](Self::sample) draws from:
    /// cells of the bilinearly interpolated luminance times `sin theta` (see
    /// [`new`](Self::new)), possibly finer than the texels.
    pub fn distribution(&self) -> &Distribution2D {
        &self.distribution
    }

    /// Width and height of the image in texels.
    pub fn resolution(&self) -> (u32, u32) {
        (self.image.width(), self.image.height())
    }

    /// The map-to-world rotation.
    pub fn to_world(&self) -> Mat3 {
        self.to_world
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use portal_sampling::Pcg32;

    /// A sun of one texel: the radiance (bilinear) over the pdf stays within a small factor of
    /// the sky's power in every direction, also in the cells beside the sun that the
    /// interpolation makes bright. Weighting each cell by its own texel (the sampling before
    /// this test) gave ratios of 10^4 there: the fireflies of the sunny living room.
    #[test]
    fn radiance_over_pdf_is_bounded_beside_a_one_texel_sun() {
        let (w, h) = (64u32, 32u32);
        let sun = (20 * w + 40) as usize;
        let texels = (0..(w * h) as usize).map(|i| Rgb::splat(if i == sun { 1e4 } else { 1e-3 })).collect();
        let map = EnvMap::new(Arc::new(Bitmap::new(w, h, texels)), 1.0, Mat3::IDENTITY).unwrap();
        // The power: the mean of radiance / pdf over the map's own samples (its expectation).
        let mut rng = Pcg32::new(3, 5);
        let resolve = |r: SampleRadiance| match r {
            SampleRadiance::EnvMapAt(uv) => map.radiance_at(uv),
            other => panic!("an env map's own sample is read at its uv, not {other:?}"),
        };
        let n = 200_000;
        let power: f64 = (0..n).filter_map(|_| map.sample(rng.next_vec2())).map(|s| f64::from(resolve(s.radiance).x / s.pdf)).sum::<f64>() / n as f64;
        // Directions over the sun's 5 x 5 texel neighbourhood and everywhere else.
        let mut worst = 0.0f64;
        for k in 0..400_000 {
            let uv = if k % 2 == 0 {
                Vec2::new((37.5 + 5.0 * rng.next_f32()) / w as f32, (17.5 + 5.0 * rng.next_f32()) / h as f32)
            } else {
                rng.next_vec2()
            };
            let d = EnvMap::uv_to_direction(uv);
            let pdf = map.pdf(d);
            if pdf > 0.0 {
                worst = worst.max(f64::from(map.radiance(d).x / pdf));
            }
        }
        // With two cells per texel, the interpolant over a cell beside the sun varies from 0
        // to twice its mean on each axis: 4, times the spread of sin(theta) across a cell.
        assert!(worst < 5.0 * power, "max radiance/pdf {worst} against a power of {power}");
    }
}
