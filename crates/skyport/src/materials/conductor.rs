//! Metals: Mitsuba 3's `conductor` (smooth mirror) and `roughconductor` (Cook–Torrance
//! microfacet reflection), one model whose roughness is optional. Front-sided: it expects
//! `wo.z > 0`.

use glam::{Vec2, Vec3};

use super::fresnel::{fresnel_conductor, reflect, reflect_about};
use super::microfacet::half_vector;
use super::{is_positive_finite, BsdfModel, BsdfSample, Microfacet, Texture};
use crate::Rgb;

/// A metal (Mitsuba 3's `conductor` and `roughconductor`).
#[derive(Clone, Debug)]
pub struct Conductor {
    /// Microfacet distribution (`roughconductor`); `None` for a smooth mirror (`conductor`).
    pub distribution: Option<Microfacet>,
    /// Real part of the complex index of refraction, relative to the exterior.
    pub eta: Rgb,
    /// Imaginary part (absorption).
    pub k: Rgb,
    /// Extra multiplier (not physical; Mitsuba's `specular_reflectance`).
    pub specular_reflectance: Texture,
}

impl BsdfModel for Conductor {
    /// `f · cos θi = F(wo·h) D(h) G(wo, wi, h) / (4 cos θo)` (Cook & Torrance 1982; Walter et
    /// al. 2007, eq. 20, times cos θi); zero for the smooth mirror (a delta).
    fn eval(&self, uv: Vec2, wo: Vec3, wi: Vec3) -> Rgb {
        let Some(distribution) = &self.distribution else { return Rgb::ZERO };
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        let Some(h) = half_vector(wo, wi) else { return Rgb::ZERO };
        let d = distribution.d(h);
        if d == 0.0 {
            return Rgb::ZERO;
        }
        let g = distribution.g(wo, wi, h);
        let f = fresnel_conductor(wo.dot(h), self.eta, self.k);
        self.specular_reflectance.eval(uv) * f * (d * g / (4.0 * wo.z))
    }

    /// Solid-angle pdf of the sampled microfacet reflection; zero for the mirror.
    #[inline]
    fn pdf(&self, _uv: Vec2, wo: Vec3, wi: Vec3) -> f32 {
        match &self.distribution {
            Some(distribution) => distribution.pdf_reflection(wo, wi),
            None => 0.0,
        }
    }

    /// The mirror direction, or `wo` reflected about a sampled microfacet normal.
    fn sample(&self, uv: Vec2, wo: Vec3, _u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        match &self.distribution {
            Some(distribution) => self.sample_microfacet(distribution, uv, wo, u),
            None => self.sample_mirror(uv, wo),
        }
    }
}

impl Conductor {
    /// Smooth conductor: the mirror direction, weight `F_conductor(cos θo) · specular_reflectance`
    /// (a Dirac delta, so the weight is the reflected fraction; pdf 1).
    fn sample_mirror(&self, uv: Vec2, wo: Vec3) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let weight = self.specular_reflectance.eval(uv) * fresnel_conductor(wo.z, self.eta, self.k);
        Some(BsdfSample {
            wi: reflect(wo),
            weight,
            pdf: 1.0,
            delta: true,
            eta: 1.0,
        })
    }

    /// Samples a microfacet normal of `distribution` and reflects `wo` about it.
    fn sample_microfacet(&self, distribution: &Microfacet, uv: Vec2, wo: Vec3, u: Vec2) -> Option<BsdfSample> {
        let (m, pdf_m) = distribution.sample_normal(wo, u)?;
        let wo_m = wo.dot(m);
        let wi = reflect_about(wo, m);
        if wo_m <= 0.0 || wi.z <= 0.0 {
            return None;
        }
        // Jacobian of the reflection mapping: dω_m / dω_i = 1 / (4 wo·m) (Walter et al. 2007, eq. 14).
        let pdf = pdf_m / (4.0 * wo_m);
        if !is_positive_finite(pdf) {
            return None;
        }
        // eval / pdf simplified for visible normals: G1(wi, m) (Heitz 2018, eq. 19).
        let ratio = distribution.smith_g1(wi, m);
        let weight = self.specular_reflectance.eval(uv) * fresnel_conductor(wo_m, self.eta, self.k) * ratio;
        Some(BsdfSample {
            wi,
            weight,
            pdf,
            delta: false,
            eta: 1.0,
        })
    }
}
