//! Lambertian reflection: Mitsuba 3's `diffuse` (and `roughdiffuse`, approximated by it).
//! Front-sided: it expects `wo.z > 0`.

use std::f32::consts::FRAC_1_PI;

use glam::{Vec2, Vec3};
use portal_sampling::warp::{cosine_hemisphere_pdf, sample_cosine_hemisphere};

use super::{is_positive_finite, BsdfModel, BsdfSample, Texture};
use crate::Rgb;

/// Lambertian reflection (Mitsuba 3's `diffuse`).
#[derive(Clone, Debug)]
pub struct Diffuse {
    /// Albedo.
    pub reflectance: Texture,
}

impl BsdfModel for Diffuse {
    /// Lambert: `ρ / π · cos θi`.
    fn eval(&self, uv: Vec2, wo: Vec3, wi: Vec3) -> Rgb {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        self.reflectance.eval(uv) * (wi.z * FRAC_1_PI)
    }

    /// `cos θi / π`.
    fn pdf(&self, _uv: Vec2, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        cosine_hemisphere_pdf(wi)
    }

    /// Cosine-weighted hemisphere (Malley's method): weight = ρ.
    fn sample(&self, uv: Vec2, wo: Vec3, _u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let wi = sample_cosine_hemisphere(u);
        let pdf = cosine_hemisphere_pdf(wi);
        if wi.z <= 0.0 || !is_positive_finite(pdf) {
            return None;
        }
        Some(BsdfSample {
            wi,
            weight: self.reflectance.eval(uv),
            pdf,
            delta: false,
            eta: 1.0,
        })
    }
}
