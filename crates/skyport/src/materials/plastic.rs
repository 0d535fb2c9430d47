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
use std::sync::Arc;

use portal_sampling::warp::{cosine_hemisphere_pdf, sample_cosine_hemisphere};
use glam::{Vec2, Vec3};
use rayon::prelude::*;

use super::fresnel::{fresnel_dielectric, fresnel_diffuse_reflectance, reflect, reflect_about, refract_about};
use super::microfacet::half_vector;
use super::quadrature::gauss_legendre;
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

/// Resolution of the rough coating's transmittance table over `cos θ` (Mitsuba 3's
/// `MI_ROUGH_TRANSMITTANCE_RES`).
const TRANSMITTANCE_RES: usize = 64;

/// The coating: its index of refraction and, when rough, its microfacet distribution with the
/// two integrals of the rough interface that the diffuse layer needs (Mitsuba 3
/// `roughplastic`): the external transmittance `t(cos θ)`, the albedo of the rough
/// dielectric's transmission lobe, tabulated over `cos θ`, and the internal diffuse
/// reflectance `F_dr,int = 2 ∫ R(μ, 1/η) μ dμ`, `R(μ, η)` the albedo of its reflection lobe.
#[derive(Clone, Debug)]
struct Coating {
    eta: f32,
    distribution: Option<Microfacet>,
    /// `t` at `cos θ = i / (RES - 1)`, rough coatings only.
    transmittance: Option<Arc<[f32; TRANSMITTANCE_RES]>>,
    internal_reflectance: f32,
}

/// `E[g(m)]` over the visible normals `m` seen from `wo` (density `D_wo(m) = G1(wo, m)
/// max(0, wo·m) D(m) / cos θo`, Heitz 2018 eq. 1), by the product of the Gauss-Legendre
/// `rule` with itself over the visible-normal sampler's unit square (Mitsuba 3's
/// `eval_reflectance` / `eval_transmittance`, which use the same parameterisation of the square).
fn visible_normal_mean(distribution: &Microfacet, wo: Vec3, rule: &[(f64, f64)], g: impl Fn(Vec3) -> f32) -> f32 {
    let mut sum = 0.0f64;
    for &(x, wx) in rule {
        for &(y, wy) in rule {
            let u = Vec2::new((0.5 * x + 0.5) as f32, (0.5 * y + 0.5) as f32);
            let Some((m, _)) = distribution.sample_normal(wo, u) else { continue };
            let w = g(m);
            if w.is_finite() {
                sum += wx * wy * f64::from(w);
            }
        }
    }
    (0.25 * sum) as f32
}

/// Quadrature nodes per dimension (Mitsuba 3's): 32 from outside, 128 from inside, where total
/// internal reflection makes the integrand discontinuous.
fn nodes(eta: f32) -> usize {
    if eta > 1.0 {
        32
    } else {
        128
    }
}

/// Directional albedo of a rough dielectric interface's reflection lobe seen from `wo`:
/// `E[F(wo·m) G1(wr, m)]` over visible normals, `wr` the mirror direction about `m`.
fn reflection_albedo(distribution: &Microfacet, wo: Vec3, eta: f32, rule: &[(f64, f64)]) -> f32 {
    visible_normal_mean(distribution, wo, rule, |m| {
        let wr = reflect_about(wo, m);
        if wr.z <= 0.0 {
            return 0.0;
        }
        fresnel_dielectric(wo.dot(m), eta).r * distribution.smith_g1(wr, m)
    })
}

/// Directional albedo of a rough dielectric interface's transmission lobe seen from `wo`:
/// `E[(1 - F(wo·m)) G1(wt, m)]` over visible normals, `wt` the refracted direction
/// (Walter et al. 2007, eq. 40 integrated; Mitsuba 3's `eval_transmittance`).
fn transmission_albedo(distribution: &Microfacet, wo: Vec3, eta: f32, rule: &[(f64, f64)]) -> f32 {
    visible_normal_mean(distribution, wo, rule, |m| {
        let cos_om = wo.dot(m);
        let f = fresnel_dielectric(cos_om, eta);
        let wt = refract_about(wo, m, f.cos_theta_t, f.eta_ti);
        if wt.z * wo.z >= 0.0 {
            return 0.0;
        }
        (1.0 - f.r) * distribution.smith_g1(wt, m)
    })
}

impl Coating {
    fn new(distribution: Option<Microfacet>, eta: f32) -> Self {
        let eta_ok = is_positive_finite(eta);
        match distribution {
            // Smooth: Mitsuba 3 `plastic` takes `F_dr(1/η)` from the Egan & Hilgeman fit.
            None => Self { eta, distribution, transmittance: None, internal_reflectance: if eta_ok { fresnel_diffuse_reflectance(1.0 / eta) } else { 0.0 } },
            Some(d) if eta_ok => {
                let mu = |i: usize| (i as f32 / (TRANSMITTANCE_RES - 1) as f32).max(1e-6);
                let dir = |mu: f32| Vec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
                let (outside, inside) = (gauss_legendre(nodes(eta)), gauss_legendre(nodes(1.0 / eta)));
                let (t, internal): (Vec<f32>, Vec<f64>) = (0..TRANSMITTANCE_RES)
                    .into_par_iter()
                    .map(|i| {
                        let t = transmission_albedo(&d, dir(mu(i)), eta, &outside);
                        (t, f64::from(reflection_albedo(&d, dir(mu(i)), 1.0 / eta, &inside) * mu(i)))
                    })
                    .unzip();
                let t: [f32; TRANSMITTANCE_RES] = t.try_into().expect("one value per node");
                let internal: f64 = internal.iter().sum();
                // Mitsuba 3's rule: twice the mean of R(μ, 1/η) μ over the same 64 nodes.
                let internal_reflectance = (2.0 * internal / TRANSMITTANCE_RES as f64) as f32;
                Self { eta, distribution, transmittance: Some(Arc::new(t)), internal_reflectance }
            }
            Some(_) => Self { eta, distribution, transmittance: None, internal_reflectance: 0.0 },
        }
    }

    /// Transmittance into the coating from direction cosine `cos_theta` (> 0): `1 - F` for the
    /// smooth interface, the table linearly interpolated for the rough one.
    fn transmittance(&self, cos_theta: f32) -> f32 {
        match &self.transmittance {
            None => 1.0 - fresnel_dielectric(cos_theta, self.eta).r,
            Some(t) => {
                let x = cos_theta.clamp(0.0, 1.0) * (TRANSMITTANCE_RES - 1) as f32;
                let i = (x as usize).min(TRANSMITTANCE_RES - 2);
                let w = x - i as f32;
                (1.0 - w) * t[i] + w * t[i + 1]
            }
        }
    }
}

/// A Lambertian base under a dielectric coating (Mitsuba 3's `plastic` and `roughplastic`).
///
/// The rough coating's transmittance and internal reflectance are Mitsuba 3's integrals of
/// the rough interface, computed once in [`Plastic::new`] (a few milliseconds), so the
/// coating's index and roughness are fixed at construction.
#[derive(Clone, Debug)]
pub struct Plastic {
    coating: Coating,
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
        if wo.z <= 0.0 || wi.z <= 0.0 || !is_positive_finite(self.coating.eta) {
            return Rgb::ZERO;
        }
        match &self.coating.distribution {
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
        if wo.z <= 0.0 || wi.z <= 0.0 || !is_positive_finite(self.coating.eta) {
            return 0.0;
        }
        let p_spec = self.p_spec(wo);
        let p_diffuse = (1.0 - p_spec) * cosine_hemisphere_pdf(wi);
        match &self.coating.distribution {
            Some(distribution) => p_spec * distribution.pdf_reflection(wo, wi) + p_diffuse,
            None => p_diffuse,
        }
    }

    /// Picks a lobe with `u_lobe`: the smooth coating's specular delta (weight
    /// `F specular / p_spec`), or a microfacet or cosine-weighted diffuse direction sampled
    /// with `u` (weight `eval / pdf` of the mixture).
    fn sample(&self, uv: Vec2, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 || !is_positive_finite(self.coating.eta) {
            return None;
        }
        let p_spec = self.p_spec(wo);
        let wi = if u_lobe < p_spec {
            match &self.coating.distribution {
                None => {
                    let f_o = fresnel_dielectric(wo.z, self.coating.eta).r;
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
    /// A coated diffuse material: `distribution` `None` for the smooth coating (`plastic`),
    /// `eta` the coating's interior over exterior index of refraction.
    pub fn new(distribution: Option<Microfacet>, eta: f32, diffuse_reflectance: Texture, specular_reflectance: Texture, nonlinear: bool) -> Self {
        Self { coating: Coating::new(distribution, eta), diffuse_reflectance, specular_reflectance, nonlinear }
    }

    /// The coating's microfacet distribution (`None` for a smooth coating).
    pub fn distribution(&self) -> Option<&Microfacet> {
        self.coating.distribution.as_ref()
    }

    /// The coating's interior over exterior index of refraction.
    pub fn eta(&self) -> f32 {
        self.coating.eta
    }

    /// The coating's hemispherical internal reflectance (what the diffuse albedo is divided
    /// by), for a port of the model to another processor.
    pub fn internal_reflectance(&self) -> f32 {
        self.coating.internal_reflectance
    }

    /// The rough coating's transmittance at `cos theta = i / 63`, `i = 0..64` (interpolated
    /// linearly between), or `None` where it is the smooth Fresnel term; for a port.
    pub fn transmittance_table(&self) -> Option<&[f32]> {
        self.coating.transmittance.as_deref().map(|t| &t[..])
    }

    /// The weight of specular sampling before the Fresnel term (Mitsuba's
    /// `specular_sampling_weight`), for a port.
    pub fn specular_sampling_weight(&self) -> f32 {
        specular_sampling_weight(&self.diffuse_reflectance, &self.specular_reflectance)
    }

    /// Probability of sampling the specular lobe: `(1 - t) w / ((1 - t) w + t (1 - w))` with
    /// `t` the coating's transmittance from the viewer (Mitsuba 3).
    fn p_spec(&self, wo: Vec3) -> f32 {
        let f_o = 1.0 - self.coating.transmittance(wo.z);
        specular_probability(f_o, specular_sampling_weight(&self.diffuse_reflectance, &self.specular_reflectance))
    }

    /// Rough coating's specular part of `f · cos θi`, `F(wo·h) D G / (4 cos θo) · specular`
    /// (Walter et al. 2007, eq. 20); `None` without a half vector.
    fn eval_microfacet(&self, distribution: &Microfacet, uv: Vec2, wo: Vec3, wi: Vec3) -> Option<Rgb> {
        let h = half_vector(wo, wi)?;
        let d = distribution.d(h);
        Some(if d > 0.0 {
            let f = fresnel_dielectric(wo.dot(h), self.coating.eta).r;
            let g = distribution.g(wo, wi, h);
            self.specular_reflectance.eval(uv) * (f * d * g / (4.0 * wo.z))
        } else {
            Rgb::ZERO
        })
    }

    /// Diffuse part of `f · cos θi`: `ρ_eff t(cos θo) t(cos θi) cos θi / (π η²)` (Mitsuba 3
    /// `plastic` and `roughplastic`).
    fn eval_diffuse(&self, uv: Vec2, wo: Vec3, wi: Vec3) -> Rgb {
        let c = &self.coating;
        let (t_o, t_i) = (c.transmittance(wo.z), c.transmittance(wi.z));
        let diff = diffuse_albedo(self.diffuse_reflectance.eval(uv), c.internal_reflectance, self.nonlinear);
        diff * (t_o * t_i * wi.z * FRAC_1_PI / (c.eta * c.eta))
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
    fn nonlinear_albedo() {
        let rho = Rgb::new(0.9, 0.5, 0.0);
        let lin = diffuse_albedo(rho, 0.6, false);
        let non = diffuse_albedo(rho, 0.6, true);
        assert!((lin.x - 0.9 / 0.4).abs() < 1e-5 && (non.x - 0.9 / (1.0 - 0.54)).abs() < 1e-5);
        assert_eq!(non.z, 0.0);
    }
}
