//! Glass: Mitsuba 3's `dielectric` (smooth interface) and `thindielectric` (thin sheet).
//! Both are inherently two-sided: `wo.z < 0` means the viewer is inside / behind.

use glam::{Vec2, Vec3};

use super::fresnel::{fresnel_dielectric, reflect, refract};
use super::{is_positive_finite, BsdfModel, BsdfSample, Texture};
use crate::Rgb;

/// Smooth glass interface (Mitsuba 3's `dielectric`), relative index `eta` = interior /
/// exterior.
///
/// Reflects with probability `F` and refracts otherwise (always reflects under total internal
/// reflection), so the weight is the texture multiplier alone, except that refraction scales
/// radiance by `eta_ti² = (η_incident / η_transmitted)²` (Veach 1997, §5.2; Mitsuba 3 in
/// radiance mode).
#[derive(Clone, Debug)]
pub struct Dielectric {
    /// Interior over exterior index of refraction.
    pub eta: f32,
    /// Multiplier of the reflected part.
    pub specular_reflectance: Texture,
    /// Multiplier of the transmitted part.
    pub specular_transmittance: Texture,
}

impl BsdfModel for Dielectric {
    /// Zero: both components are deltas.
    fn eval(&self, _uv: Vec2, _wo: Vec3, _wi: Vec3) -> Rgb {
        Rgb::ZERO
    }

    /// Zero: both components are deltas.
    fn pdf(&self, _uv: Vec2, _wo: Vec3, _wi: Vec3) -> f32 {
        0.0
    }

    /// Reflection with probability `F`, refraction otherwise (chosen by `u_lobe`).
    fn sample(&self, uv: Vec2, wo: Vec3, u_lobe: f32, _u: Vec2) -> Option<BsdfSample> {
        if !is_positive_finite(self.eta) || !wo.is_finite() {
            return None;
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
        let glass = Dielectric { eta: 1.5, specular_reflectance: one.clone(), specular_transmittance: one };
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
