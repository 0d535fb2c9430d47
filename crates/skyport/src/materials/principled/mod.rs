//! The Disney BSDF as Mitsuba 3's `principled` plugin implements it (Burley 2012, "Physically
//! Based Shading at Disney"; Burley 2015, "Extending the Disney BRDF to a BSDF with Integrated
//! Subsurface Scattering").
//!
//! Lobes, weighted by `brdf = (1 - metallic)(1 - spec_trans)` and
//! `bsdf = (1 - metallic) spec_trans`:
//! - diffuse with retro-reflection, blended by `flatness` with the Hanrahan-Krueger-like
//!   "fake subsurface" (front side, weight `brdf`);
//! - sheen (front side, weight `sheen (1 - metallic)`);
//! - the main GGX specular reflection with the principled Fresnel blend (both sides;
//!   anisotropic through [`lobes::main_alphas`]);
//! - the specular transmission through a rough dielectric of index `eta` (both sides, weight
//!   `bsdf`, tinted by `sqrt(base_color)`);
//! - the GTR1 clearcoat (front side, weight `clearcoat / 4`).
//!
//! As in Mitsuba, the clearcoat term is `clearcoat/4 · F D G |cos θi|`, without the microfacet
//! denominator `4 cos θo cos θi` of Burley's paper.
//!
//! Sampling picks diffuse (cosine hemisphere), clearcoat (GTR1 normals), transmission or
//! reflection (both through visible GGX normals) with Mitsuba's probabilities: on the front
//! side proportional to `brdf · diffuse rate`, `clearcoat/4 · clearcoat rate`,
//! `specular rate · bsdf (1 - F)` and `specular rate (1 - bsdf (1 - F))`, `F` the dielectric
//! Fresnel term of the sampled normal; from inside, reflection with `F` and transmission with
//! `1 - F`. [`Principled::pdf`](BsdfModel::pdf) is the exact mixture density of that sampler,
//! so sample weights are `eval / pdf`.

mod lobes;
mod thin;

use std::f32::consts::FRAC_1_PI;

use glam::{Vec2, Vec3};
use portal_sampling::warp::{cosine_hemisphere_pdf, sample_cosine_hemisphere};

use super::fresnel::{fresnel_dielectric, reflect_about, refract_about};
use super::{is_positive_finite, BsdfModel, BsdfSample, Microfacet, MicrofacetKind, Texture};
use crate::Rgb;
use lobes::{
    clearcoat_alpha, facing, lerp, main_alphas, principled_fresnel, schlick, schlick_weight, tint_colour, Gtr1,
};
pub use lobes::eta_from_specular;
pub use thin::{PrincipledThin, ThinSamplingRates};

/// The clearcoat's masking: Smith GGX with "a fixed roughness of 0.25" (Burley 2012, §5.5).
const CLEARCOAT_MASKING: Microfacet = Microfacet { kind: MicrofacetKind::Ggx, alpha_u: 0.25, alpha_v: 0.25 };

/// Mitsuba 3's `principled` BSDF. Scalar parameters are grey textures (their first channel is
/// read) and are clamped to [0, 1] where they are evaluated, as the model defines them there.
#[derive(Clone, Debug)]
pub struct Principled {
    /// `base_color`: albedo of the diffuse and sheen lobes, the metallic `R0`, the tint.
    pub base_color: Texture,
    /// `roughness` of the main specular lobes (GGX α = roughness²) and of the retro-reflection.
    pub roughness: Texture,
    /// `anisotropic`: 0 isotropic, 1 the most elongated along the tangent.
    pub anisotropic: Texture,
    /// `metallic`: share of the Schlick metal lobe.
    pub metallic: Texture,
    /// `spec_trans`: share of the non-metallic part that is rough glass.
    pub spec_trans: Texture,
    /// `spec_tint`: share of the dielectric reflection tinted towards the base colour.
    pub spec_tint: Texture,
    /// `sheen` weight.
    pub sheen: Texture,
    /// `sheen_tint`: share of the sheen tinted towards the base colour.
    pub sheen_tint: Texture,
    /// `flatness`: blend from the diffuse lobe to the fake subsurface.
    pub flatness: Texture,
    /// `clearcoat` weight.
    pub clearcoat: Texture,
    /// `clearcoat_gloss`: 0 gives clearcoat α = 0.1, 1 gives α = 0.001.
    pub clearcoat_gloss: Texture,
    /// Interior over exterior index of refraction (Mitsuba's `eta`, or from `specular` by
    /// [`eta_from_specular`]); positive.
    pub eta: f32,
    /// Mitsuba's `diffuse_reflectance_sampling_rate`, `main_specular_sampling_rate` and
    /// `clearcoat_sampling_rate`, non-negative.
    pub sampling_rates: SamplingRates,
}

/// Relative rates of the lobes in sampling (they change the variance, never the mean).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SamplingRates {
    /// Rate of the cosine-hemisphere (diffuse) technique.
    pub diffuse: f32,
    /// Rate of the main specular techniques (reflection and transmission).
    pub specular: f32,
    /// Rate of the clearcoat technique.
    pub clearcoat: f32,
}

impl Default for SamplingRates {
    /// Mitsuba's defaults: 1 each.
    fn default() -> Self {
        Self { diffuse: 1.0, specular: 1.0, clearcoat: 1.0 }
    }
}

impl Principled {
    /// True when the material can transmit (Mitsuba's `m_has_spec_trans`: `spec_trans` is a
    /// texture or a non-zero constant); then it scatters from both faces.
    pub fn has_transmission(&self) -> bool {
        !matches!(self.spec_trans, Texture::Constant(c) if c.x <= 0.0)
    }

    /// The parameters at `uv`.
    fn params(&self, uv: Vec2) -> Params {
        let scalar = |t: &Texture| {
            let v = t.eval(uv).x;
            if v.is_finite() {
                v.clamp(0.0, 1.0)
            } else {
                0.0
            }
        };
        let base = self.base_color.eval(uv);
        let base = if base.is_finite() { base.max(Rgb::ZERO) } else { Rgb::ZERO };
        let metallic = scalar(&self.metallic);
        let spec_trans = if self.has_transmission() { scalar(&self.spec_trans) } else { 0.0 };
        let roughness = scalar(&self.roughness);
        let (alpha_u, alpha_v) = main_alphas(roughness, scalar(&self.anisotropic));
        Params {
            base,
            roughness,
            distribution: Microfacet { kind: MicrofacetKind::Ggx, alpha_u, alpha_v },
            metallic,
            brdf: (1.0 - metallic) * (1.0 - spec_trans),
            bsdf: (1.0 - metallic) * spec_trans,
            spec_tint: scalar(&self.spec_tint),
            sheen: scalar(&self.sheen),
            sheen_tint: scalar(&self.sheen_tint),
            flatness: scalar(&self.flatness),
            clearcoat: scalar(&self.clearcoat),
            clearcoat_alpha: clearcoat_alpha(scalar(&self.clearcoat_gloss)),
        }
    }

    /// Probabilities of (diffuse, clearcoat, transmission, reflection) for a viewer on the
    /// front side or not, with dielectric reflectance `f` of the microfacet (Mitsuba 3
    /// `principled::sample`); `None` when no lobe can be sampled.
    fn lobe_probabilities(&self, p: &Params, front: bool, f: f32) -> Option<[f32; 4]> {
        let rates = &self.sampling_rates;
        let probs = if front {
            [
                p.brdf * rates.diffuse,
                0.25 * p.clearcoat * rates.clearcoat,
                rates.specular * p.bsdf * (1.0 - f),
                rates.specular * (1.0 - p.bsdf * (1.0 - f)),
            ]
        } else {
            let t = if self.has_transmission() { 1.0 - f } else { 0.0 };
            [0.0, 0.0, t, f]
        };
        let total: f32 = probs.iter().sum();
        (total > 0.0 && total.is_finite()).then(|| probs.map(|x| x.max(0.0) / total))
    }

    /// The generalised half vector of `(wo, wi)` (Walter et al. 2007, eq. 16), in the upper
    /// hemisphere: `wo + wi` for reflection, `wo + η wi` for refraction (η relative to the
    /// viewer's side).
    fn half_vector(&self, wo: Vec3, wi: Vec3, reflect: bool, eta_path: f32) -> Option<Vec3> {
        let h = (wo + wi * if reflect { 1.0 } else { eta_path }).try_normalize()?;
        Some(if h.z < 0.0 { -h } else { h })
    }

    /// `|∂ωh / ∂ωi|`: `1 / (4 |wi·h|)` for reflection (Walter et al. 2007, eq. 14),
    /// `η² |wi·h| / (wo·h + η wi·h)²` for refraction (eq. 17).
    fn half_vector_jacobian(wo: Vec3, wi: Vec3, h: Vec3, reflect: bool, eta_path: f32) -> f32 {
        let (oh, ih) = (wo.dot(h), wi.dot(h));
        if reflect {
            (1.0 / (4.0 * ih)).abs()
        } else {
            (eta_path * eta_path * ih / (oh + eta_path * ih).powi(2)).abs()
        }
    }
}

/// The parameters at one point, clamped, with the derived lobe weights.
struct Params {
    base: Rgb,
    roughness: f32,
    distribution: Microfacet,
    metallic: f32,
    /// `(1 - metallic)(1 - spec_trans)`: weight of diffuse and retro-reflection.
    brdf: f32,
    /// `(1 - metallic) spec_trans`: weight of the specular transmission.
    bsdf: f32,
    spec_tint: f32,
    sheen: f32,
    sheen_tint: f32,
    flatness: f32,
    clearcoat: f32,
    clearcoat_alpha: f32,
}

impl BsdfModel for Principled {
    /// The sum of the lobes (Mitsuba 3 `principled::eval`), each times `|cos θi|`:
    /// - reflection `F_p D G / (4 |cos θo|)` (Walter et al. 2007, eq. 20), `F_p` from
    ///   [`lobes::principled_fresnel`];
    /// - transmission `sqrt(base) bsdf (1 - F) D G |wo·h| |wi·h| / (|cos θo| (wo·h + η wi·h)²)`
    ///   (Walter et al. 2007, eq. 21, radiance scaled by 1/η²; Burley 2015, §4.2 tint);
    /// - clearcoat `clearcoat/4 · F_schlick(0.04) D_GTR1 G_0.25 |cos θi|` (Mitsuba's form);
    /// - diffuse `brdf base/π lerp(f_d + f_retro, f_ss, flatness) |cos θi|` (Burley 2015,
    ///   eqs. 4-5; Burley 2012, §5.3 for the subsurface);
    /// - sheen `sheen (1 - metallic) lerp(1, c_tint, sheen_tint) (1 - cos θd)⁵ |cos θi|`
    ///   (Burley 2012, §5.4).
    fn eval(&self, uv: Vec2, wo: Vec3, wi: Vec3) -> Rgb {
        let (cos_o, cos_i) = (wo.z, wi.z);
        if cos_o == 0.0 || !wo.is_finite() || !wi.is_finite() || !is_positive_finite(self.eta) {
            return Rgb::ZERO;
        }
        let reflect = cos_o * cos_i > 0.0;
        let refract = cos_o * cos_i < 0.0;
        if !reflect && !refract {
            return Rgb::ZERO;
        }
        let p = self.params(uv);
        let front = cos_o > 0.0;
        let eta_path = if front { self.eta } else { 1.0 / self.eta };
        let Some(h) = self.half_vector(wo, wi, reflect, eta_path) else { return Rgb::ZERO };
        let fr = fresnel_dielectric(wo.dot(h), self.eta);
        let dist = &p.distribution;
        let d = dist.d(h);
        let g = dist.g(wo, wi, h);
        let reflection_ok = reflect && facing(h, wo, wi, true);
        let mut value = Rgb::ZERO;

        if reflection_ok && fr.r > 0.0 {
            let f = principled_fresnel(fr.r, p.metallic, p.spec_tint, p.base, wo.dot(h), front, p.bsdf, self.eta);
            value += f * (d * g / (4.0 * cos_o.abs()));
        }
        if refract && p.bsdf > 0.0 && fr.r < 1.0 && facing(h, wo, wi, false) {
            let (oh, ih) = (wo.dot(h), wi.dot(h));
            let t = (1.0 - fr.r) * d * g * oh * ih / (cos_o * (oh + eta_path * ih).powi(2));
            value += p.base.map(f32::sqrt) * (p.bsdf * t.abs());
        }
        if !front || !reflect {
            return value;
        }
        if p.clearcoat > 0.0 && reflection_ok {
            let f_cc = schlick(Rgb::splat(0.04), wo.dot(h), self.eta).x;
            let d_cc = Gtr1::new(p.clearcoat_alpha).d(h);
            let g_cc = CLEARCOAT_MASKING.g(wo, wi, h);
            value += Rgb::splat(0.25 * p.clearcoat * f_cc * d_cc * g_cc * cos_i.abs());
        }
        let cos_d = h.dot(wi);
        if p.brdf > 0.0 {
            let (f_l, f_v) = (schlick_weight(cos_i.abs()), schlick_weight(cos_o.abs()));
            let f_diffuse = (1.0 - 0.5 * f_v) * (1.0 - 0.5 * f_l);
            let rr = 2.0 * p.roughness * cos_d * cos_d;
            let f_retro = rr * (f_l + f_v + f_l * f_v * (rr - 1.0));
            let shape = if p.flatness > 0.0 {
                let f_ss90 = 0.5 * rr;
                let f_ss = lerp(1.0, f_ss90, f_l) * lerp(1.0, f_ss90, f_v);
                let ss = 1.25 * (f_ss * (1.0 / (cos_i.abs() + cos_o.abs()) - 0.5) + 0.5);
                lerp(f_diffuse + f_retro, ss, p.flatness)
            } else {
                f_diffuse + f_retro
            };
            value += p.base * (p.brdf * cos_i.abs() * FRAC_1_PI * shape);
        }
        // Not gated by `brdf > 0`: Mitsuba's vectorised variants add the sheen whenever
        // `1 - metallic > 0` (its scalar variant skips it when `spec_trans = 1`).
        if p.sheen > 0.0 && p.metallic < 1.0 {
            let tint = Rgb::ONE.lerp(tint_colour(p.base), p.sheen_tint);
            value += tint * (p.sheen * (1.0 - p.metallic) * schlick_weight(cos_d.abs()) * cos_i.abs());
        }
        value
    }

    /// The mixture density of [`Principled::sample`]: the lobe probabilities (with `F` of the
    /// half vector of `(wo, wi)`) times the visible-normal GGX, GTR1 and cosine densities,
    /// the microfacet ones through [`Principled::half_vector_jacobian`]. Zero from inside
    /// when the point does not transmit (nothing is sampled there).
    fn pdf(&self, uv: Vec2, wo: Vec3, wi: Vec3) -> f32 {
        let (cos_o, cos_i) = (wo.z, wi.z);
        if cos_o == 0.0 || !wo.is_finite() || !wi.is_finite() || !is_positive_finite(self.eta) {
            return 0.0;
        }
        let reflect = cos_o * cos_i > 0.0;
        let refract = cos_o * cos_i < 0.0;
        if !reflect && !refract {
            return 0.0;
        }
        let p = self.params(uv);
        let front = cos_o > 0.0;
        if !front && p.bsdf <= 0.0 {
            return 0.0;
        }
        let eta_path = if front { self.eta } else { 1.0 / self.eta };
        let Some(h) = self.half_vector(wo, wi, reflect, eta_path) else { return 0.0 };
        let fr = fresnel_dielectric(wo.dot(h), self.eta);
        let Some([p_diffuse, p_clearcoat, p_trans, p_reflect]) = self.lobe_probabilities(&p, front, fr.r) else {
            return 0.0;
        };
        let jacobian = Self::half_vector_jacobian(wo, wi, h, reflect, eta_path);
        let wo_up = if front { wo } else { -wo };
        let visible = p.distribution.pdf_normal(wo_up, h);
        let mut pdf = 0.0;
        if reflect {
            if facing(h, wo, wi, true) {
                pdf += p_reflect * visible * jacobian;
                if p_clearcoat > 0.0 {
                    pdf += p_clearcoat * Gtr1::new(p.clearcoat_alpha).pdf(h) * jacobian;
                }
            }
            pdf += p_diffuse * cosine_hemisphere_pdf(wi);
        } else if p_trans > 0.0 && facing(h, wo, wi, false) {
            pdf += p_trans * visible * jacobian;
        }
        if pdf.is_finite() {
            pdf
        } else {
            0.0
        }
    }

    /// Chooses a lobe by `u_lobe` with [`Principled::lobe_probabilities`] (order: diffuse,
    /// clearcoat, transmission, reflection; `F` of a visible GGX normal drawn with `u`), then
    /// draws `wi` from it with `u`; weight `eval / pdf` (Mitsuba 3 `principled::sample`).
    fn sample(&self, uv: Vec2, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        let cos_o = wo.z;
        if cos_o == 0.0 || !wo.is_finite() || !is_positive_finite(self.eta) {
            return None;
        }
        let p = self.params(uv);
        let front = cos_o > 0.0;
        if !front && p.bsdf <= 0.0 {
            return None;
        }
        let wo_up = if front { wo } else { -wo };
        let m = p.distribution.sample_normal(wo_up, u).map(|(m, _)| m);
        // Without a microfacet only the diffuse and clearcoat lobes (front side) can be chosen,
        // and their probabilities do not depend on F.
        let fr = m.map(|m| fresnel_dielectric(wo.dot(m), self.eta));
        let probs = self.lobe_probabilities(&p, front, fr.map_or(1.0, |f| f.r))?;
        let (wi, eta) = if u_lobe < probs[0] {
            (sample_cosine_hemisphere(u), 1.0)
        } else if u_lobe < probs[0] + probs[1] {
            let m_cc = Gtr1::new(p.clearcoat_alpha).sample(u);
            let wi = reflect_about(wo, m_cc);
            if !(wi.z * cos_o > 0.0 && facing(m_cc, wo, wi, true)) {
                return None;
            }
            (wi, 1.0)
        } else {
            let (m, fr) = (m?, fr?);
            if u_lobe < probs[0] + probs[1] + probs[2] {
                let wi = refract_about(wo, m, fr.cos_theta_t, fr.eta_ti);
                if !(wi.z * cos_o < 0.0 && facing(m, wo, wi, false)) {
                    return None;
                }
                (wi, fr.eta_it)
            } else {
                let wi = reflect_about(wo, m);
                if !(wi.z * cos_o > 0.0 && facing(m, wo, wi, true)) {
                    return None;
                }
                (wi, 1.0)
            }
        };
        let wi = wi.try_normalize()?;
        let pdf = self.pdf(uv, wo, wi);
        if !is_positive_finite(pdf) {
            return None;
        }
        let weight = self.eval(uv, wo, wi) / pdf;
        weight.is_finite().then_some(BsdfSample { wi, weight, pdf, delta: false, eta })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn constant(v: f32) -> Texture {
        Texture::Constant(Rgb::splat(v))
    }

    fn principled() -> Principled {
        Principled {
            base_color: Texture::Constant(Rgb::new(0.8, 0.5, 0.3)),
            roughness: constant(0.5),
            anisotropic: constant(0.0),
            metallic: constant(0.0),
            spec_trans: constant(0.0),
            spec_tint: constant(0.0),
            sheen: constant(0.0),
            sheen_tint: constant(0.0),
            flatness: constant(0.0),
            clearcoat: constant(0.0),
            clearcoat_gloss: constant(0.0),
            eta: 1.5,
            sampling_rates: SamplingRates::default(),
        }
    }

    #[test]
    fn values_from_mitsuba() {
        // A spot value of Mitsuba 3.9.1 (scalar_rgb) for the default parameters and base colour
        // (0.8, 0.5, 0.3), wo = (0.3, 0.2, 0.932738), wi = (-0.5, 0.1, 0.860233).
        let wo = Vec3::new(0.3, 0.2, 0.932_738);
        let wi = Vec3::new(-0.5, 0.1, 0.860_233);
        let m = principled();
        let v = m.eval(Vec2::ZERO, wo, wi);
        let expected = Rgb::new(0.240_986, 0.158_838, 0.104_073);
        assert!((v - expected).abs().max_element() < 2e-4 * expected.max_element(), "{v} vs {expected}");
        let p = m.pdf(Vec2::ZERO, wo, wi);
        assert!((p - 0.408_645).abs() < 2e-4 * 0.408_645, "{p}");
    }

    #[test]
    fn back_side_without_transmission_is_black() {
        let m = principled();
        assert!(!m.has_transmission());
        let wo = Vec3::new(0.3, 0.0, -0.954);
        assert_eq!(m.eval(Vec2::ZERO, wo, Vec3::new(-0.3, 0.0, -0.954)), Rgb::ZERO);
        assert_eq!(m.pdf(Vec2::ZERO, wo, Vec3::new(-0.3, 0.0, -0.954)), 0.0);
        assert!(m.sample(Vec2::ZERO, wo, 0.5, Vec2::new(0.3, 0.3)).is_none());
    }
}
