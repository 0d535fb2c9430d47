//! Glass: Mitsuba 3's `dielectric` (smooth interface), `roughdielectric` (microfacet
//! interface, Walter et al. 2007, "Microfacet Models for Refraction through Rough Surfaces")
//! and `thindielectric` (thin sheet). All are inherently two-sided: `wo.z < 0` means the
//! viewer is inside / behind.

use glam::{Vec2, Vec3};

use super::fresnel::{fresnel_dielectric, reflect, reflect_about, refract, refract_about};
use super::{is_positive_finite, BsdfModel, BsdfSample, Microfacet, Texture};
use crate::Rgb;

/// Glass interface (Mitsuba 3's `dielectric` and `roughdielectric`), relative index `eta` =
/// interior / exterior; smooth and rough variants differ by the optional distribution.
///
/// Smooth: reflects with probability `F` and refracts otherwise (always reflects under total
/// internal reflection), so the weight is the texture multiplier alone, except that refraction
/// scales radiance by `eta_ti² = (η_incident / η_transmitted)²` (Veach 1997, §5.2; Mitsuba 3
/// in radiance mode). Rough: a microfacet normal visible from `wo` is sampled, then reflection
/// with probability `F(wo·m)` or refraction through it; the same `eta_ti²` radiance scaling
/// is part of the transmitted value.
#[derive(Clone, Debug)]
pub struct Dielectric {
    /// Microfacet distribution (`roughdielectric`); `None` for a smooth interface
    /// (`dielectric`), whose two lobes are deltas.
    pub distribution: Option<Microfacet>,
    /// Interior over exterior index of refraction.
    pub eta: f32,
    /// Multiplier of the reflected part.
    pub specular_reflectance: Texture,
    /// Multiplier of the transmitted part.
    pub specular_transmittance: Texture,
}

impl BsdfModel for Dielectric {
    /// Rough: `F D G / (4 |cos θo|)` for reflection (Walter et al. 2007, eq. 20) and
    /// `|(wi·m)(wo·m)| (1 - F) D G η² / (|cos θo| (wo·m + η wi·m)²) / η²` for refraction (eq. 21,
    /// times the radiance scaling 1/η²), both times `|cos θi|`; zero when smooth (deltas).
    fn eval(&self, uv: Vec2, wo: Vec3, wi: Vec3) -> Rgb {
        let Some(distribution) = &self.distribution else { return Rgb::ZERO };
        let Some(h) = RoughHalfVector::new(self.eta, wo, wi) else { return Rgb::ZERO };
        let d = distribution.d(h.m);
        if d == 0.0 {
            return Rgb::ZERO;
        }
        let g = distribution.g(wo, wi, h.m);
        let f = fresnel_dielectric(h.wo_m, self.eta).r;
        if h.reflect {
            self.specular_reflectance.eval(uv) * (f * d * g / (4.0 * wo.z.abs()))
        } else {
            // eta² from eq. 21 and the radiance scaling 1 / eta² cancel.
            let denom = h.wo_m + h.eta * h.wi_m;
            let value = ((1.0 - f) * d * g * h.wo_m * h.wi_m / (wo.z * denom * denom)).abs();
            self.specular_transmittance.eval(uv) * value
        }
    }

    /// Rough: `p(m) · (F or 1 - F) · |∂ωm/∂ωi|` with the visible-normal density `p(m)` and the
    /// half-vector Jacobians `1 / (4 wi·m)` (reflection, Walter et al. 2007, eq. 14) and
    /// `η² |wi·m| / (wo·m + η wi·m)²` (refraction, eq. 17); zero when smooth.
    fn pdf(&self, _uv: Vec2, wo: Vec3, wi: Vec3) -> f32 {
        let Some(distribution) = &self.distribution else { return 0.0 };
        let Some(h) = RoughHalfVector::new(self.eta, wo, wi) else { return 0.0 };
        // Microfacets seen from the wrong side by either direction: G vanishes there (Walter
        // et al. 2007, χ⁺ in eq. 23), and the sampler never produces such pairs.
        if h.wo_m * wo.z <= 0.0 || h.wi_m * wi.z <= 0.0 {
            return 0.0;
        }
        let f = fresnel_dielectric(h.wo_m, self.eta).r;
        let p_lobe = if h.reflect { f } else { 1.0 - f };
        let p_m = distribution.pdf_normal(wo * wo.z.signum(), h.m);
        let pdf = p_m * p_lobe * h.jacobian().abs();
        if pdf.is_finite() {
            pdf
        } else {
            0.0
        }
    }

    /// Smooth: reflection with probability `F`, refraction otherwise (chosen by `u_lobe`).
    /// Rough: a visible normal `m` from `u`, then the same choice with `F(wo·m)`.
    fn sample(&self, uv: Vec2, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if !is_positive_finite(self.eta) || !wo.is_finite() {
            return None;
        }
        if let Some(distribution) = &self.distribution {
            return self.sample_rough(distribution, uv, wo, u_lobe, u);
        }
        let f = fresnel_dielectric(wo.z, self.eta);
        reflect_or_transmit(uv, wo, &self.specular_reflectance, f.r, u_lobe, |pdf| {
            let wi = refract(wo, f.cos_theta_t, f.eta_ti);
            let weight = self.specular_transmittance.eval(uv) * (f.eta_ti * f.eta_ti);
            BsdfSample {
                wi,
                weight,
                pdf,
                delta: true,
                eta: f.eta_it,
            }
        })
    }
}

impl Dielectric {
    /// `roughdielectric` sampling (Walter et al. 2007, §5.3, with visible normals as Mitsuba
    /// 3 by default): the weight `eval / pdf` simplifies to `G1(wi, m)` times the multiplier
    /// (and `eta_ti²` for refraction).
    fn sample_rough(&self, distribution: &Microfacet, uv: Vec2, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wo.z == 0.0 {
            return None;
        }
        let (m, pdf_m) = distribution.sample_normal(wo * wo.z.signum(), u)?;
        let wo_m = wo.dot(m);
        let f = fresnel_dielectric(wo_m, self.eta);
        let reflect = u_lobe < f.r;
        let (wi, weight, p_lobe, eta) = if reflect {
            (reflect_about(wo, m), self.specular_reflectance.eval(uv), f.r, 1.0)
        } else {
            let wi = refract_about(wo, m, f.cos_theta_t, f.eta_ti);
            let weight = self.specular_transmittance.eval(uv) * (f.eta_ti * f.eta_ti);
            (wi, weight, 1.0 - f.r, f.eta_it)
        };
        // A direction on the wrong side of the macro-surface for its lobe has G1 = 0.
        let g1 = distribution.smith_g1(wi, m);
        if g1 == 0.0 || (wi.z * wo.z > 0.0) != reflect {
            return None;
        }
        let h = RoughHalfVector { reflect, eta: if reflect { 1.0 } else { f.eta_it }, m, wo_m, wi_m: wi.dot(m) };
        let pdf = pdf_m * p_lobe * h.jacobian().abs();
        if !is_positive_finite(pdf) {
            return None;
        }
        Some(BsdfSample {
            wi: wi.normalize(),
            weight: weight * g1,
            pdf,
            delta: false,
            eta,
        })
    }
}

/// The generalised half vector of a rough interface for a pair `(wo, wi)` (Walter et al.
/// 2007, eq. 13 for reflection, eq. 16 for refraction), oriented into the upper hemisphere.
struct RoughHalfVector {
    /// Both directions on the same side.
    reflect: bool,
    /// Relative index of the side of `wi` over the side of `wo` (1 for reflection).
    eta: f32,
    /// The microfacet normal, `m.z > 0`.
    m: Vec3,
    /// `wo·m`.
    wo_m: f32,
    /// `wi·m`.
    wi_m: f32,
}

impl RoughHalfVector {
    /// `m ∝ ±(wo + η wi)` (η = 1 for reflection); `None` for grazing or degenerate pairs.
    fn new(eta_int_ext: f32, wo: Vec3, wi: Vec3) -> Option<Self> {
        if wo.z == 0.0 || !is_positive_finite(eta_int_ext) {
            return None;
        }
        let reflect = wo.z * wi.z > 0.0;
        let eta = match (reflect, wo.z > 0.0) {
            (true, _) => 1.0,
            (false, true) => eta_int_ext,
            (false, false) => 1.0 / eta_int_ext,
        };
        let m = (wo + wi * eta).try_normalize()?;
        let m = if m.z < 0.0 { -m } else { m };
        (m.z > 0.0).then(|| Self { reflect, eta, m, wo_m: wo.dot(m), wi_m: wi.dot(m) })
    }

    /// `∂ωm / ∂ωi`, signed: `1 / (4 wi·m)` for reflection (Walter et al. 2007, eq. 14),
    /// `η² (wi·m) / (wo·m + η wi·m)²` for refraction (eq. 17).
    fn jacobian(&self) -> f32 {
        if self.reflect {
            1.0 / (4.0 * self.wi_m)
        } else {
            let denom = self.wo_m + self.eta * self.wi_m;
            self.eta * self.eta * self.wi_m / (denom * denom)
        }
    }
}

/// Thin glass sheet (Mitsuba 3's `thindielectric`): both faces of a slab, with all
/// inter-reflections summed, `R' = R + T² R / (1 - R²) = 2R / (1 + R)`, and transmission
/// straight through (`wi = -wo`, no refraction offset).
#[derive(Clone, Debug)]
pub struct ThinDielectric {
    /// Interior over exterior index of refraction.
    pub eta: f32,
    /// Multiplier of the reflected part.
    pub specular_reflectance: Texture,
    /// Multiplier of the transmitted part.
    pub specular_transmittance: Texture,
}

impl BsdfModel for ThinDielectric {
    /// Zero: both components are deltas.
    fn eval(&self, _uv: Vec2, _wo: Vec3, _wi: Vec3) -> Rgb {
        Rgb::ZERO
    }

    /// Zero: both components are deltas.
    fn pdf(&self, _uv: Vec2, _wo: Vec3, _wi: Vec3) -> f32 {
        0.0
    }

    /// Reflection with probability `R'`, straight transmission otherwise (chosen by `u_lobe`).
    fn sample(&self, uv: Vec2, wo: Vec3, u_lobe: f32, _u: Vec2) -> Option<BsdfSample> {
        if !is_positive_finite(self.eta) || !wo.is_finite() {
            return None;
        }
        let r = thin_reflectance(wo.z.abs(), self.eta);
        reflect_or_transmit(uv, wo, &self.specular_reflectance, r, u_lobe, |pdf| BsdfSample {
            wi: -wo,
            weight: self.specular_transmittance.eval(uv),
            pdf,
            delta: true,
            eta: 1.0,
        })
    }
}

/// The lobe choice both glass models share: the mirror reflection, weighted by `reflectance`,
/// with probability `r` (when `u_lobe < r`), else `transmit(1 - r)`, the transmitted delta
/// sample given its probability.
fn reflect_or_transmit(
    uv: Vec2,
    wo: Vec3,
    reflectance: &Texture,
    r: f32,
    u_lobe: f32,
    transmit: impl FnOnce(f32) -> BsdfSample,
) -> Option<BsdfSample> {
    Some(if u_lobe < r {
        BsdfSample {
            wi: reflect(wo),
            weight: reflectance.eval(uv),
            pdf: r,
            delta: true,
            eta: 1.0,
        }
    } else {
        transmit(1.0 - r)
    })
}

/// Total reflectance of a thin slab, `2R / (1 + R)` with `R` the single-interface Fresnel term.
#[inline]
pub(crate) fn thin_reflectance(cos_theta: f32, eta: f32) -> f32 {
    let r = fresnel_dielectric(cos_theta, eta).r;
    (2.0 * r / (1.0 + r)).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thin_sheet_series() {
        for cos in [1.0_f32, 0.7, 0.2] {
            let r = fresnel_dielectric(cos, 1.5).r;
            let t = 1.0 - r;
            let series = r + t * t * r / (1.0 - r * r);
            assert!((thin_reflectance(cos, 1.5) - series).abs() < 1e-6);
        }
    }

    #[test]
    fn refraction_from_both_sides() {
        let one = Texture::Constant(Rgb::ONE);
        let glass = Dielectric { distribution: None, eta: 1.5, specular_reflectance: one.clone(), specular_transmittance: one };
        let wo = Vec3::new(0.5, 0.0, 0.75_f32.sqrt());
        // u_lobe = 0.999: refraction (R is small at 30°).
        let s = glass.sample(Vec2::ZERO, wo, 0.999, Vec2::ZERO).unwrap();
        assert!(s.wi.z < 0.0 && (s.wi.length() - 1.0).abs() < 1e-5);
        assert!((s.weight.x - 1.0 / 2.25).abs() < 1e-5);
        assert!((s.eta - 1.5).abs() < 1e-6);
        // Viewed from inside along the refracted direction, refraction leads back to `wo`.
        let back = glass.sample(Vec2::ZERO, s.wi, 0.999, Vec2::ZERO).unwrap();
        assert!((back.wi - wo).length() < 1e-5);
        assert!((back.eta - 1.0 / 1.5).abs() < 1e-6);
        assert!((back.weight.x - 2.25).abs() < 1e-4);
        // Beyond the critical angle from inside: always reflects.
        let grazing_inside = Vec3::new(0.9, 0.0, -(1.0_f32 - 0.81).sqrt());
        let r = glass.sample(Vec2::ZERO, grazing_inside, 0.999_999, Vec2::ZERO).unwrap();
        assert_eq!(r.pdf, 1.0);
        assert!(r.wi.z < 0.0);
    }
}
