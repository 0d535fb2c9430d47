//! Mitsuba 3's `principledthin`: the Disney BSDF for a thin sheet (Burley 2015, §5.3, "thin
//! surface"): no refraction offset, the same response from both faces.
//!
//! Lobes: specular reflection (GGX, Fresnel of the sheet's `eta` with the tint blend, weight
//! `spec_trans`), specular transmission (the mirror image of a GGX reflection through the
//! sheet, roughness scaled by `0.65 η - 0.35`, Burley 2015, fig. 15; weight `spec_trans`,
//! tinted by `base_color`), diffuse with retro-reflection, fake subsurface and sheen (weight
//! `(1 - spec_trans)(1 - diff_trans / 2)`) and Lambertian transmission (weight
//! `(1 - spec_trans) diff_trans / 2`).
//!
//! As in Mitsuba, the specular lobes are there only where `spec_trans > 0`, and sampling picks
//! a lobe with probabilities proportional to `spec_trans/2 ·` each specular rate,
//! `(1 - spec_trans)(1 - diff_trans/2) ·` the diffuse-reflection rate and
//! `(1 - spec_trans) diff_trans/2 ·` the diffuse-transmission rate.

use std::f32::consts::FRAC_1_PI;

use glam::{Vec2, Vec3};
use portal_sampling::warp::{cosine_hemisphere_pdf, sample_cosine_hemisphere};

use super::lobes::{facing, lerp, main_alphas, schlick, schlick_r0, schlick_weight, tint_colour};
use crate::materials::fresnel::{fresnel_dielectric, reflect_about};
use crate::materials::{is_positive_finite, BsdfModel, BsdfSample, Microfacet, MicrofacetKind, Texture};
use crate::Rgb;

/// Mitsuba 3's `principledthin` BSDF. Scalar parameters are grey textures (first channel),
/// clamped where they are evaluated: to [0, 1], `diff_trans` to [0, 2]; `eta` is positive.
#[derive(Clone, Debug)]
pub struct PrincipledThin {
    /// `base_color`: albedo of the diffuse lobes, tint of the transmission and the tinted lobes.
    pub base_color: Texture,
    /// `roughness` of the specular lobes and the retro-reflection.
    pub roughness: Texture,
    /// `anisotropic`, as in [`super::Principled`].
    pub anisotropic: Texture,
    /// `spec_trans`: weight of the specular lobes (reflection and transmission).
    pub spec_trans: Texture,
    /// `spec_tint`: share of the specular reflection tinted towards the base colour.
    pub spec_tint: Texture,
    /// `sheen` weight.
    pub sheen: Texture,
    /// `sheen_tint`: share of the sheen tinted towards the base colour.
    pub sheen_tint: Texture,
    /// `flatness`: blend from the diffuse lobe to the fake subsurface.
    pub flatness: Texture,
    /// `diff_trans` in [0, 2]: twice the Lambertian transmission's share of the diffuse part.
    pub diff_trans: Texture,
    /// `eta`: the sheet's index of refraction relative to its surroundings.
    pub eta: Texture,
    /// The lobes' sampling rates.
    pub sampling_rates: ThinSamplingRates,
}

/// Relative rates of `principledthin`'s lobes in sampling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThinSamplingRates {
    /// `specular_reflectance_sampling_rate`.
    pub specular_reflection: f32,
    /// `specular_transmittance_sampling_rate`.
    pub specular_transmission: f32,
    /// `diffuse_reflectance_sampling_rate`.
    pub diffuse_reflection: f32,
    /// `diffuse_transmittance_sampling_rate`.
    pub diffuse_transmission: f32,
}

impl Default for ThinSamplingRates {
    /// Mitsuba's defaults: 1 each.
    fn default() -> Self {
        Self { specular_reflection: 1.0, specular_transmission: 1.0, diffuse_reflection: 1.0, diffuse_transmission: 1.0 }
    }
}

/// The parameters at one point.
struct ThinParams {
    base: Rgb,
    roughness: f32,
    /// Main specular reflection.
    reflection: Microfacet,
    /// Transmission, with the roughness scaled by the index.
    transmission: Microfacet,
    spec_trans: f32,
    spec_tint: f32,
    sheen: f32,
    sheen_tint: f32,
    flatness: f32,
    /// `diff_trans / 2`, in [0, 1].
    diff_trans: f32,
    eta: f32,
}

impl PrincipledThin {
    /// The parameters at `uv`; `None` where `eta` is not positive and finite.
    fn params(&self, uv: Vec2) -> Option<ThinParams> {
        let grey = |t: &Texture, max: f32| {
            let v = t.eval(uv).x;
            if v.is_finite() {
                v.clamp(0.0, max)
            } else {
                0.0
            }
        };
        let eta = self.eta.eval(uv).x;
        if !is_positive_finite(eta) {
            return None;
        }
        let base = self.base_color.eval(uv);
        let roughness = grey(&self.roughness, 1.0);
        let anisotropic = grey(&self.anisotropic, 1.0);
        let ggx = |(alpha_u, alpha_v): (f32, f32)| Microfacet { kind: MicrofacetKind::Ggx, alpha_u, alpha_v };
        Some(ThinParams {
            base: if base.is_finite() { base.max(Rgb::ZERO) } else { Rgb::ZERO },
            roughness,
            reflection: ggx(main_alphas(roughness, anisotropic)),
            // Burley 2015, fig. 15: the transmitted lobe narrows with the index.
            transmission: ggx(main_alphas((0.65 * eta - 0.35) * roughness, anisotropic)),
            spec_trans: grey(&self.spec_trans, 1.0),
            spec_tint: grey(&self.spec_tint, 1.0),
            sheen: grey(&self.sheen, 1.0),
            sheen_tint: grey(&self.sheen_tint, 1.0),
            flatness: grey(&self.flatness, 1.0),
            diff_trans: 0.5 * grey(&self.diff_trans, 2.0),
            eta,
        })
    }

    /// Probabilities of (specular reflection, specular transmission, diffuse reflection,
    /// diffuse transmission) (Mitsuba 3 `principledthin::sample`); `None` when all vanish.
    fn lobe_probabilities(&self, p: &ThinParams) -> Option<[f32; 4]> {
        let r = &self.sampling_rates;
        let diffuse = 1.0 - p.spec_trans;
        let probs = [
            0.5 * p.spec_trans * r.specular_reflection,
            0.5 * p.spec_trans * r.specular_transmission,
            r.diffuse_reflection * diffuse * (1.0 - p.diff_trans),
            r.diffuse_transmission * diffuse * p.diff_trans,
        ];
        let total: f32 = probs.iter().sum();
        (total > 0.0 && total.is_finite()).then(|| probs.map(|x| x / total))
    }
}

/// The sheet is symmetric: both directions mirrored so that the viewer is in front.
#[inline]
fn to_front(wo: Vec3, wi: Vec3) -> (Vec3, Vec3) {
    if wo.z < 0.0 {
        (-wo, -wi)
    } else {
        (wo, wi)
    }
}

/// The half vector of the viewer and the light mirrored to the viewer's side: transmission is
/// a reflection turned through the sheet.
#[inline]
fn thin_half_vector(wo: Vec3, wi: Vec3) -> Option<Vec3> {
    (wo + Vec3::new(wi.x, wi.y, wi.z.abs())).try_normalize()
}

impl BsdfModel for PrincipledThin {
    /// With the viewer mirrored to the front (`cos θo > 0`), `h` from [`thin_half_vector`]:
    /// - reflection `spec_trans F_thin D G / (4 cos θo)`, `F_thin = lerp(F, F_schlick(c_tint R0), spec_tint)`
    ///   (Walter et al. 2007, eq. 20; Mitsuba 3 `thin_fresnel`);
    /// - transmission `spec_trans base (1 - F) D' G' / (4 cos θo)` with the scaled roughness;
    /// - diffuse, retro-reflection, fake subsurface and sheen as in [`super::Principled`],
    ///   times `(1 - spec_trans)(1 - diff_trans/2)`;
    /// - Lambertian transmission `(1 - spec_trans) diff_trans/2 · base/π |cos θi|`.
    fn eval(&self, uv: Vec2, wo: Vec3, wi: Vec3) -> Rgb {
        if wo.z == 0.0 || !wo.is_finite() || !wi.is_finite() {
            return Rgb::ZERO;
        }
        let Some(p) = self.params(uv) else { return Rgb::ZERO };
        let (wo, wi) = to_front(wo, wi);
        let (cos_o, cos_i) = (wo.z, wi.z);
        let (reflect, refract) = (cos_i > 0.0, cos_i < 0.0);
        let Some(h) = thin_half_vector(wo, wi) else { return Rgb::ZERO };
        let mut value = Rgb::ZERO;
        if p.spec_trans > 0.0 {
            let f = fresnel_dielectric(wo.dot(h), p.eta).r;
            if reflect && facing(h, wo, wi, true) {
                let tinted = schlick(tint_colour(p.base) * schlick_r0(p.eta), wo.dot(h), p.eta);
                let f_thin = Rgb::splat(f).lerp(tinted, p.spec_tint);
                let dg = p.reflection.d(h) * p.reflection.g(wo, wi, h);
                value += f_thin * (p.spec_trans * dg / (4.0 * cos_o));
            }
            if refract && facing(h, wo, wi, false) {
                let dg = p.transmission.d(h) * p.transmission.g(wo, wi, h);
                value += p.base * (p.spec_trans * (1.0 - f) * dg / (4.0 * cos_o));
            }
        }
        let diffuse = 1.0 - p.spec_trans;
        if reflect && p.spec_trans < 1.0 && p.diff_trans < 1.0 {
            let weight = diffuse * (1.0 - p.diff_trans);
            let (f_l, f_v) = (schlick_weight(cos_i), schlick_weight(cos_o));
            let f_diffuse = (1.0 - 0.5 * f_v) * (1.0 - 0.5 * f_l);
            let cos_d = h.dot(wi);
            let rr = 2.0 * p.roughness * cos_d * cos_d;
            let f_retro = rr * (f_l + f_v + f_l * f_v * (rr - 1.0));
            let shape = if p.flatness > 0.0 {
                // Burley 2015, §5.3 / Burley 2012, §5.3: Hanrahan-Krueger-like subsurface.
                let f_ss90 = 0.5 * rr;
                let f_ss = lerp(1.0, f_ss90, f_l) * lerp(1.0, f_ss90, f_v);
                let ss = 1.25 * (f_ss * (1.0 / (cos_i + cos_o) - 0.5) + 0.5);
                lerp(f_diffuse + f_retro, ss, p.flatness)
            } else {
                f_diffuse + f_retro
            };
            value += p.base * (weight * cos_i * FRAC_1_PI * shape);
            if p.sheen > 0.0 {
                let tint = Rgb::ONE.lerp(tint_colour(p.base), p.sheen_tint);
                value += tint * (p.sheen * weight * schlick_weight(cos_d.abs()) * cos_i);
            }
        }
        if refract && p.spec_trans < 1.0 && p.diff_trans > 0.0 {
            value += p.base * (diffuse * p.diff_trans * FRAC_1_PI * -cos_i);
        }
        value
    }

    /// The lobe probabilities times the visible-normal GGX densities (through `1 / (4 |wi'·h|)`,
    /// `wi'` the light mirrored to the viewer's side; Walter et al. 2007, eq. 14) and the
    /// cosine densities on either side.
    fn pdf(&self, uv: Vec2, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z == 0.0 || !wo.is_finite() || !wi.is_finite() {
            return 0.0;
        }
        let Some(p) = self.params(uv) else { return 0.0 };
        let Some([p_refl, p_trans, p_diffuse, p_diff_trans]) = self.lobe_probabilities(&p) else { return 0.0 };
        let (wo, wi) = to_front(wo, wi);
        let (reflect, refract) = (wi.z > 0.0, wi.z < 0.0);
        let mut pdf = 0.0;
        if p.spec_trans > 0.0 {
            if let Some(h) = thin_half_vector(wo, wi) {
                let jacobian = (1.0 / (4.0 * Vec3::new(wi.x, wi.y, wi.z.abs()).dot(h))).abs();
                if reflect && facing(h, wo, wi, true) {
                    pdf += p_refl * p.reflection.pdf_normal(wo, h) * jacobian;
                }
                if refract && facing(h, wo, wi, false) {
                    pdf += p_trans * p.transmission.pdf_normal(wo, h) * jacobian;
                }
            }
        }
        if reflect {
            pdf += p_diffuse * cosine_hemisphere_pdf(wi);
        } else if refract {
            pdf += p_diff_trans * cosine_hemisphere_pdf(-wi);
        }
        if pdf.is_finite() {
            pdf
        } else {
            0.0
        }
    }

    /// Chooses a lobe by `u_lobe` (order: specular reflection, specular transmission, diffuse
    /// reflection, diffuse transmission), draws from it with `u`; weight `eval / pdf`.
    fn sample(&self, uv: Vec2, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wo.z == 0.0 || !wo.is_finite() {
            return None;
        }
        let p = self.params(uv)?;
        let probs = self.lobe_probabilities(&p)?;
        let flip = wo.z < 0.0;
        let front_wo = if flip { -wo } else { wo };
        let wi = if u_lobe < probs[0] {
            let (m, _) = p.reflection.sample_normal(front_wo, u)?;
            let wi = reflect_about(front_wo, m);
            (wi.z > 0.0 && facing(m, front_wo, wi, true)).then_some(wi)?
        } else if u_lobe < probs[0] + probs[1] {
            let (m, _) = p.transmission.sample_normal(front_wo, u)?;
            let r = reflect_about(front_wo, m);
            let wi = Vec3::new(r.x, r.y, -r.z);
            (wi.z < 0.0 && facing(m, front_wo, wi, false)).then_some(wi)?
        } else if u_lobe < probs[0] + probs[1] + probs[2] {
            sample_cosine_hemisphere(u)
        } else {
            -sample_cosine_hemisphere(u)
        };
        let wi = if flip { -wi } else { wi }.try_normalize()?;
        let pdf = self.pdf(uv, wo, wi);
        if !is_positive_finite(pdf) {
            return None;
        }
        let weight = self.eval(uv, wo, wi) / pdf;
        weight.is_finite().then_some(BsdfSample { wi, weight, pdf, delta: false, eta: 1.0 })
    }
}
