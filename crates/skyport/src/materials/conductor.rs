//! Metals: Mitsuba 3's `conductor` (smooth mirror) and `roughconductor` (Cook–Torrance
//! microfacet reflection). Both are front-sided: they expect `wo.z > 0`.

use glam::{Vec2, Vec3};

use super::fresnel::{fresnel_conductor, reflect, reflect_about};
use super::microfacet::half_vector;
use super::{is_positive_finite, BsdfSample, Microfacet, MicrofacetKind, Texture};
use crate::Rgb;

/// Smooth conductor: the mirror direction, weight `F_conductor(cos θo) · specular_reflectance`
/// (a Dirac delta, so the weight is the reflected fraction; pdf 1).
pub(crate) fn sample_smooth(uv: Vec2, wo: Vec3, eta: Rgb, k: Rgb, specular: &Texture) -> Option<BsdfSample> {
    if wo.z <= 0.0 {
        return None;
    }
    let weight = specular.eval(uv) * fresnel_conductor(wo.z, eta, k);
    Some(BsdfSample {
        wi: reflect(wo),
        weight,
        pdf: 1.0,
        delta: true,
        eta: 1.0,
    })
}

/// Rough conductor parameters, borrowed from [`super::Bsdf::RoughConductor`].
pub(crate) struct RoughConductor<'a> {
    /// Microfacet distribution.
    pub(crate) distribution: &'a Microfacet,
    /// Real part of the complex IOR.
    pub(crate) eta: Rgb,
    /// Imaginary part of the complex IOR.
    pub(crate) k: Rgb,
    /// Multiplier.
    pub(crate) specular: &'a Texture,
}

impl RoughConductor<'_> {
    /// `f · cos θi = F(wo·h) D(h) G(wo, wi, h) / (4 cos θo)` (Cook & Torrance 1982; Walter et
    /// al. 2007, eq. 20, times cos θi).
    pub(crate) fn eval(&self, uv: Vec2, wo: Vec3, wi: Vec3) -> Rgb {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        let Some(h) = half_vector(wo, wi) else { return Rgb::ZERO };
        let d = self.distribution.d(h);
        if d == 0.0 {
            return Rgb::ZERO;
        }
        let g = self.distribution.g(wo, wi, h);
        let f = fresnel_conductor(wo.dot(h), self.eta, self.k);
        self.specular.eval(uv) * f * (d * g / (4.0 * wo.z))
    }

    /// Solid-angle pdf of [`RoughConductor::sample`].
    #[inline]
    pub(crate) fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.distribution.pdf_reflection(wo, wi)
    }

    /// Samples a microfacet normal and reflects `wo` about it.
    pub(crate) fn sample(&self, uv: Vec2, wo: Vec3, u: Vec2) -> Option<BsdfSample> {
        let (m, pdf_m) = self.distribution.sample_normal(wo, u)?;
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
        // eval / pdf simplified: G1(wi) for visible normals (Heitz 2018, eq. 19), else
        // G (wo·m) / (cos θo cos θm) (Walter et al. 2007, eq. 41).
        let ratio = match self.distribution.kind {
            MicrofacetKind::Ggx => self.distribution.smith_g1(wi, m),
            MicrofacetKind::Beckmann => self.distribution.g(wo, wi, m) * wo_m / (wo.z * m.z),
        };
        let weight = self.specular.eval(uv) * fresnel_conductor(wo_m, self.eta, self.k) * ratio;
        Some(BsdfSample {
            wi,
            weight,
            pdf,
            delta: false,
            eta: 1.0,
        })
    }
}
