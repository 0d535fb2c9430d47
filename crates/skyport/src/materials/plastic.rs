//! Coated diffuse materials: Mitsuba 3's `plastic` (smooth dielectric coating) and
//! `roughplastic` (microfacet coating) over a Lambertian base, one model whose roughness is
//! optional. Front-sided (`wo.z > 0`).
//!
//! Sampling chooses the specular lobe with probability
//! `p_spec = F w / (F w + (1 - F)(1 - w))`, where `F` is the coating's reflectance towards the
//! viewer and `w = mean(specular) / (mean(diffuse) + mean(specular))` (Mitsuba 3's
//! `specular_sampling_weight`). For `plastic` the specular lobe is a delta: a specular sample
//! has `pdf = p_spec`, `delta = true`, and `pdf()` returns the diffuse part alone,
//! `(1 - p_spec) cos θi / π`, which is also the `pdf` of a diffuse sample.

use std::f32::consts::FRAC_1_PI;

use portal_sampling::warp::{cosine_hemisphere_pdf, sample_cosine_hemisphere};
use glam::{Vec2, Vec3};

use super::fresnel::{fresnel_dielectric, fresnel_diffuse_reflectance, reflect, reflect_about};
use super::microfacet::half_vector;
use super::{is_positive_finite, BsdfModel, BsdfSample, Microfacet, Texture};
use crate::Rgb;

/// Mitsuba's `specular_sampling_weight` = mean(specular) / (mean(diffuse) + mean(specular)).
fn specular_sampling_weight(diffuse: &Texture, specular: &Texture) -> f32 {
    let (d, s) = (diffuse.mean().max(0.0), specular.mean().max(0.0));
    if d + s > 0.0 {
        s / (d + s)
    } else {
        0.5
    }
}

/// Probability of choosing the specular lobe given the coating's reflectance `f` towards the
/// viewer and the sampling weight `w`.
fn specular_probability(f: f32, w: f32) -> f32 {
    let (ps, pd) = (f * w, (1.0 - f) * (1.0 - w));
    if ps + pd > 0.0 {
        ps / (ps + pd)
    } else {
        f
    }
}

/// The base albedo after internal inter-reflections under the coating,
/// `ρ / (1 - F_dr,int)` or, with `nonlinear`, `ρ / (1 - ρ F_dr,int)` (Mitsuba 3 plastic;
/// Weidlich & Wilkie 2007 for the geometric series).
fn diffuse_albedo(rho: Rgb, fdr_int: f32, nonlinear: bool) -> Rgb {
    let denom = if nonlinear {
        Rgb::ONE - rho * fdr_int
    } else {
        Rgb::splat(1.0 - fdr_int)
    };
    let out = rho / denom.max(Rgb::splat(1e-6));
    if out.is_finite() {
        out
    } else {
        Rgb::ZERO
    }
}

/// Hemispherical reflectance of the coating seen from inside, for `roughplastic`.
///
/// Mitsuba integrates it numerically for the rough interface; this is the smooth value, from
/// the accurate d'Eon & Irving fit of the external one and reciprocity,
/// `1 - F_dr,int = (1 - F_dr,ext) / η²` (Hapke 1993, §10.B), so that the diffuse
/// term integrates to `(1 - F(cos θo)) ρ` as Mitsuba's table-based one does (the
/// Egan & Hilgeman fit that `plastic` uses is 0.1% off there).
fn smooth_internal_reflectance(eta: f32) -> f32 {
    if eta >= 1.0 {
        1.0 - (1.0 - fresnel_diffuse_reflectance(eta)) / (eta * eta)
    } else {
        fresnel_diffuse_reflectance(1.0 / eta)
    }
}

/// A Lambertian base under a dielectric coating (Mitsuba 3's `plastic` and `roughplastic`).
///
/// Approximation for the rough coating: Mitsuba 3 tabulates the coating's external
/// transmittance `t(cos θ)` and internal diffuse reflectance by integrating the rough
/// dielectric BSDF; here they are the smooth-interface values `t(cos θ) = 1 - F(cos θ)` and
/// `smooth_internal_reflectance`, exact as α → 0. Since the rough specular albedo slightly
/// exceeds the smooth `F` where `F` is convex in the angle, the total albedo for white
/// materials can exceed 1 by a few tenths of a percent.
#[derive(Clone, Debug)]
pub struct Plastic {
    /// Microfacet distribution of the coating (`roughplastic`); `None` for a smooth coating
    /// (`plastic`), whose specular lobe is a delta.
    pub distribution: Option<Microfacet>,
    /// Interior over exterior index of refraction of the coating.
    pub eta: f32,
    /// Albedo of the diffuse base.
    pub diffuse_reflectance: Texture,
    /// Multiplier of the specular reflection.
    pub specular_reflectance: Texture,
    /// Mitsuba's `nonlinear`: account for colour shifts from internal scattering.
    pub nonlinear: bool,
}

impl BsdfModel for Plastic {
    /// `f · cos θi` = `F(wo·h) D G / (4 cos θo) · specular` (Walter et al. 2007, eq. 20; rough
    /// coating only) + `ρ_eff t(cos θo) t(cos θi) cos θi / (π η²)` (Mitsuba 3 `plastic` and
    /// `roughplastic`).
    fn eval(&self, uv: Vec2, wo: Vec3, wi: Vec3) -> Rgb {
        if wo.z <= 0.0 || wi.z <= 0.0 || !is_positive_finite(self.eta) {
            return Rgb::ZERO;
        }
        match &self.distribution {
            None => self.eval_diffuse(uv, wo, wi),
            Some(distribution) => match self.eval_microfacet(distribution, uv, wo, wi) {
                Some(spec) => spec + self.eval_diffuse(uv, wo, wi),
                None => Rgb::ZERO,
            },
        }
    }

    /// Mixture pdf `p_spec p_microfacet(wi) + (1 - p_spec) cos θi / π`; for the smooth coating
    /// the diffuse part `(1 - p_spec) cos θi / π` alone.
    fn pdf(&self, _uv: Vec2, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 || !is_positive_finite(self.eta) {
            return 0.0;
        }
        let p_spec = self.p_spec(wo);
        let p_diffuse = (1.0 - p_spec) * cosine_hemisphere_pdf(wi);
        match &self.distribution {
            Some(distribution) => p_spec * distribution.pdf_reflection(wo, wi) + p_diffuse,
            None => p_diffuse,
        }
    }

    /// Picks a lobe with `u_lobe`: the smooth coating's specular delta (weight
    /// `F specular / p_spec`), or a microfacet or cosine-weighted diffuse direction sampled
    /// with `u` (weight `eval / pdf` of the mixture).
    fn sample(&self, uv: Vec2, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 || !is_positive_finite(self.eta) {
            return None;
        }
        let p_spec = self.p_spec(wo);
        let wi = if u_lobe < p_spec {
            match &self.distribution {
                None => {
                    let f_o = fresnel_dielectric(wo.z, self.eta).r;
                    let weight = self.specular_reflectance.eval(uv) * (f_o / p_spec);
                    return Some(BsdfSample {
                        wi: reflect(wo),
                        weight,
                        pdf: p_spec,
                        delta: true,
                        eta: 1.0,
                    });
                }
                Some(distribution) => {
                    let (m, _) = distribution.sample_normal(wo, u)?;
                    reflect_about(wo, m)
                }
            }
        } else {
            sample_cosine_hemisphere(u)
        };
        if wi.z <= 0.0 {
            return None;
        }
        let pdf = self.pdf(uv, wo, wi);
        if !is_positive_finite(pdf) {
            return None;
        }
        let weight = self.eval(uv, wo, wi) / pdf;
        Some(BsdfSample {
            wi,
            weight,
            pdf,
            delta: false,
            eta: 1.0,
        })
    }
}

impl Plastic {
    /// Probability of sampling the specular lobe: `F w / (F w + t (1 - w))` with `F = 1 - t`
    /// the coating's reflectance towards the viewer.
    fn p_spec(&self, wo: Vec3) -> f32 {
        let f_o = fresnel_dielectric(wo.z, self.eta).r;
        specular_probability(f_o, specular_sampling_weight(&self.diffuse_reflectance, &self.specular_reflectance))
    }

    /// Rough coating's specular part of `f · cos θi`, `F(wo·h) D G / (4 cos θo) · specular`
    /// (Walter et al. 2007, eq. 20); `None` without a half vector.
    fn eval_microfacet(&self, distribution: &Microfacet, uv: Vec2, wo: Vec3, wi: Vec3) -> Option<Rgb> {
        let h = half_vector(wo, wi)?;
        let d = distribution.d(h);
        Some(if d > 0.0 {
            let f = fresnel_dielectric(wo.dot(h), self.eta).r;
            let g = distribution.g(wo, wi, h);
            self.specular_reflectance.eval(uv) * (f * d * g / (4.0 * wo.z))
        } else {
            Rgb::ZERO
        })
    }

    /// Diffuse part of `f · cos θi`: `ρ_eff t(cos θo) t(cos θi) cos θi / (π η²)` with
    /// `t = 1 - F` (Mitsuba 3 `plastic`).
    fn eval_diffuse(&self, uv: Vec2, wo: Vec3, wi: Vec3) -> Rgb {
        let t_o = 1.0 - fresnel_dielectric(wo.z, self.eta).r;
        let t_i = 1.0 - fresnel_dielectric(wi.z, self.eta).r;
        let diff = diffuse_albedo(self.diffuse_reflectance.eval(uv), self.internal_reflectance(), self.nonlinear);
        diff * (t_o * t_i * wi.z * FRAC_1_PI / (self.eta * self.eta))
    }

    /// `F_dr,int`, the coating's hemispherical reflectance seen from inside: `F_dr(1 / η)` as
    /// Mitsuba 3 `plastic` has it for the smooth coating, [`smooth_internal_reflectance`] for
    /// the rough one.
    fn internal_reflectance(&self) -> f32 {
        match self.distribution {
            None => fresnel_diffuse_reflectance(1.0 / self.eta),
            Some(_) => smooth_internal_reflectance(self.eta),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampling_weight_and_probability() {
        // Mitsuba: w = s_mean / (d_mean + s_mean) = 1 / 1.5 for a 0.5 base under a white coating.
        let (d, s) = (Texture::Constant(Rgb::splat(0.5)), Texture::Constant(Rgb::ONE));
        let w = specular_sampling_weight(&d, &s);
        assert!((w - 2.0 / 3.0).abs() < 1e-6);
        let f = 0.04;
        let p = specular_probability(f, w);
        assert!((p - f * w / (f * w + (1.0 - f) * (1.0 - w))).abs() < 1e-7);
        // Degenerate inputs stay finite probabilities.
        let black = Texture::Constant(Rgb::ZERO);
        assert_eq!(specular_sampling_weight(&black, &black), 0.5);
        assert_eq!(specular_probability(0.0, 1.0), 0.0);
        assert_eq!(specular_probability(1.0, 0.0), 1.0);
    }

    #[test]
    fn internal_reflectance_reciprocity() {
        // 1 - F_dr,int = (1 - F_dr,ext) / η², against a direct integration of 2 ∫ F(μ) μ dμ
        // from inside (η → 1/η).
        for eta in [1.33_f32, 1.49, 2.0] {
            let n = 100_000;
            let exact: f64 = (0..n)
                .map(|i| {
                    let mu = (i as f64 + 0.5) / n as f64;
                    2.0 * fresnel_dielectric(mu as f32, 1.0 / eta).r as f64 * mu / n as f64
                })
                .sum();
            let approx = smooth_internal_reflectance(eta) as f64;
            assert!((approx - exact).abs() < 2e-4, "eta {eta}: {approx} vs {exact}");
        }
    }

    #[test]
    fn nonlinear_albedo() {
        let rho = Rgb::new(0.9, 0.5, 0.0);
        let lin = diffuse_albedo(rho, 0.6, false);
        let non = diffuse_albedo(rho, 0.6, true);
        assert!((lin.x - 0.9 / 0.4).abs() < 1e-5 && (non.x - 0.9 / (1.0 - 0.54)).abs() < 1e-5);
        assert_eq!(non.z, 0.0);
    }
}
