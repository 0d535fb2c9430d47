//! The pieces of the Disney BSDF that Mitsuba 3's `principled` and `principledthin` share
//! (Mitsuba's `principledhelpers.h`): Schlick's Fresnel approximation, the principled Fresnel
//! blend, the GTR1 clearcoat distribution, the roughness mapping, and
//! the side tests for micro- and macro-surface.
//!
//! Local shading frame, z = shading normal. `wo` is the viewer, `wi` the light, as everywhere
//! in [`crate::materials`].

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

use crate::spectrum::luminance;
use crate::Rgb;

/// Smallest microfacet roughness of the main lobes (Mitsuba's clamp in `calc_dist_params`).
const MIN_ALPHA: f32 = 1e-3;

/// Schlick's weight `(1 - cos)⁵`, the argument clamped to [0, 1] (Schlick 1994, eq. 24).
#[inline]
pub(super) fn schlick_weight(cos: f32) -> f32 {
    let m = (1.0 - cos).clamp(0.0, 1.0);
    let m2 = m * m;
    m2 * m2 * m
}

/// `(1 - t) a + t b`.
#[inline]
pub(super) fn lerp(a: f32, b: f32, t: f32) -> f32 {
    a + t * (b - a)
}

/// Schlick's weight for the micro-surface cosine `cos` (signed: negative from inside) at the
/// relative index `eta` (interior / exterior): it uses the transmitted angle when light
/// arrives from the denser side, as Burley 2015 (§5.2) does for `eta < 1`.
fn schlick_weight_eta(cos: f32, eta: f32) -> f32 {
    let eta_it = if cos >= 0.0 { eta } else { 1.0 / eta };
    if eta_it > 1.0 {
        schlick_weight(cos.abs())
    } else {
        // Snell: cos²θt = 1 - (1 - cos²θi) / η_it² (0 under total internal reflection).
        let cos_t2 = 1.0 - (1.0 - cos * cos) / (eta_it * eta_it);
        schlick_weight(cos_t2.max(0.0).sqrt())
    }
}

/// Schlick's Fresnel approximation `R0 + (1 - R0)(1 - cos)⁵` per channel (Schlick 1994, eq. 24),
/// with the angle chosen by [`schlick_weight_eta`].
#[inline]
pub(super) fn schlick(r0: Rgb, cos: f32, eta: f32) -> Rgb {
    r0 + (Rgb::ONE - r0) * schlick_weight_eta(cos, eta)
}

/// Normal-incidence reflectance `((η - 1) / (η + 1))²` of a dielectric (Schlick 1994, eq. 24).
#[inline]
pub(super) fn schlick_r0(eta: f32) -> f32 {
    ((eta - 1.0) / (eta + 1.0)).powi(2)
}

/// The base colour normalised by its luminance (white where it has none): the hue of the
/// tinted lobes (Burley 2012, §5.4 "spec_tint", "sheen_tint").
#[inline]
pub(super) fn tint_colour(base: Rgb) -> Rgb {
    let lum = luminance(base);
    if lum > 0.0 {
        base / lum
    } else {
        Rgb::ONE
    }
}

/// The Fresnel term of the main specular reflection: the exact dielectric `f_dielectric` for the
/// untinted share, Schlick with `R0 = base` for the metallic share and with a tinted
/// `R0 = c_tint R0(η)` for the `spec_tint` share (Burley 2012, §5.3; Mitsuba 3
/// `principled_fresnel`). From inside (`front = false`) only the dielectric reflection of the
/// transmissive share `bsdf` is left.
#[allow(clippy::too_many_arguments)]
pub(super) fn principled_fresnel(
    f_dielectric: f32,
    metallic: f32,
    spec_tint: f32,
    base: Rgb,
    cos: f32,
    front: bool,
    bsdf: f32,
    eta: f32,
) -> Rgb {
    if !front {
        return Rgb::splat(bsdf * f_dielectric);
    }
    let eta_it = if cos >= 0.0 { eta } else { 1.0 / eta };
    let metal = metallic * schlick(base, cos, eta);
    let tinted = (1.0 - metallic) * spec_tint * schlick(tint_colour(base) * schlick_r0(eta_it), cos, eta);
    Rgb::splat((1.0 - metallic) * (1.0 - spec_tint) * f_dielectric) + metal + tinted
}

/// The main lobes' GGX roughnesses from `roughness` and `anisotropic`: `α = roughness²`,
/// stretched by `aspect = sqrt(1 - 0.9 anisotropic)` to `(α / aspect, α · aspect)` along the
/// tangent and bitangent, each at least 0.001 (Burley 2012, addenda "anisotropic").
pub(super) fn main_alphas(roughness: f32, anisotropic: f32) -> (f32, f32) {
    let a = roughness * roughness;
    let aspect = (1.0 - 0.9 * anisotropic).max(0.0).sqrt();
    ((a / aspect).max(MIN_ALPHA), (a * aspect).max(MIN_ALPHA))
}

/// The clearcoat's GTR1 roughness: `clearcoat_gloss` maps [0, 1] to α from 0.1 down to 0.001
/// (Burley 2012, §5.5).
#[inline]
pub(super) fn clearcoat_alpha(gloss: f32) -> f32 {
    lerp(0.1, 0.001, gloss)
}

/// The isotropic GTR1 ("generalised Trowbridge-Reitz", γ = 1) distribution of the clearcoat.
#[derive(Clone, Copy, Debug)]
pub(super) struct Gtr1 {
    /// α² - 1.
    alpha2_m1: f32,
    /// ln α².
    log_alpha2: f32,
}

impl Gtr1 {
    /// The distribution of roughness `alpha` in (0, 1).
    pub(super) fn new(alpha: f32) -> Self {
        let alpha2 = alpha * alpha;
        Self { alpha2_m1: alpha2 - 1.0, log_alpha2: alpha2.ln() }
    }

    /// `D(m) = (α² - 1) / (π ln α² (1 + (α² - 1) cos²θm))`, with ∫ D cos θm dω = 1
    /// (Burley 2012, addenda eq. 4); zero below the surface and in the denormal tail.
    pub(super) fn d(&self, m: Vec3) -> f32 {
        let c = m.z;
        let d = self.alpha2_m1 / (PI * self.log_alpha2 * (1.0 + self.alpha2_m1 * c * c));
        if d.is_finite() && d * c > 1e-20 {
            d
        } else {
            0.0
        }
    }

    /// Density `D(m) cos θm` of [`Gtr1::sample`].
    pub(super) fn pdf(&self, m: Vec3) -> f32 {
        if m.z < 0.0 {
            0.0
        } else {
            m.z * self.d(m)
        }
    }

    /// A normal with density `D(m) cos θm`: `φ = 2π u.x`,
    /// `cos²θ = (1 - α^(2(1 - u.y))) / (1 - α²)` (Burley 2012, addenda eq. 5).
    pub(super) fn sample(&self, u: Vec2) -> Vec3 {
        let phi = 2.0 * PI * u.x;
        let cos2 = ((self.log_alpha2 * (1.0 - u.y)).exp() - 1.0) / self.alpha2_m1;
        let cos = cos2.clamp(0.0, 1.0).sqrt();
        let sin = (1.0 - cos2).clamp(0.0, 1.0).sqrt();
        Vec3::new(phi.cos() * sin, phi.sin() * sin, cos)
    }
}

/// True when the microfacet `m` (upper hemisphere) is seen from the viewer's side by `wo`
/// and, for reflection, by `wi` from the same side, for refraction from the other
/// (Walter et al. 2007, the χ⁺ factors of eq. 23; Mitsuba 3 `mac_mic_compatibility`).
#[inline]
pub(super) fn facing(m: Vec3, wo: Vec3, wi: Vec3, reflection: bool) -> bool {
    let m = if wo.z < 0.0 { -m } else { m };
    wo.dot(m) > 0.0 && if reflection { wi.dot(m) > 0.0 } else { wi.dot(m) < 0.0 }
}

/// The relative index of refraction for a `specular` value: the inverse of Burley's
/// `specular = 12.5 R0` (Burley 2012, §5.3), `η = 2 / (1 - sqrt(0.08 specular)) - 1`.
pub fn eta_from_specular(specular: f32) -> f32 {
    2.0 / (1.0 - (0.08 * specular).sqrt()) - 1.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schlick_limits() {
        // Normal incidence gives R0, grazing gives 1; from the denser side beyond the critical
        // angle (transmitted angle used) it is 1 too.
        let r0 = Rgb::new(0.2, 0.5, 0.9);
        assert!((schlick(r0, 1.0, 1.5) - r0).abs().max_element() < 1e-6);
        assert!((schlick(r0, 0.0, 1.5) - Rgb::ONE).abs().max_element() < 1e-6);
        assert!((schlick(r0, -0.3, 1.5) - Rgb::ONE).abs().max_element() < 1e-6);
        assert!((schlick_r0(1.5) - 0.04).abs() < 1e-6);
        // specular = 0.5 is R0 = 0.04, i.e. η = 1.5.
        assert!((eta_from_specular(0.5) - 1.5).abs() < 1e-5);
    }

    #[test]
    fn gtr1_normalised_and_sampled() {
        for alpha in [0.001_f32, 0.02, 0.1, 0.5] {
            let d = Gtr1::new(alpha);
            // ∫ D cos θ dω = 2π ∫ D(μ) μ dμ by the midpoint rule, denser near μ = 1 (μ = 1 - t²).
            let n = 200_000;
            let mut sum = 0.0_f64;
            for i in 0..n {
                let t = (i as f64 + 0.5) / n as f64;
                let mu = 1.0 - t * t;
                let m = Vec3::new((1.0 - mu * mu).sqrt() as f32, 0.0, mu as f32);
                sum += 2.0 * std::f64::consts::PI * d.d(m) as f64 * mu * 2.0 * t / n as f64;
            }
            assert!((sum - 1.0).abs() < 2e-3, "alpha {alpha}: {sum}");
            // The sampler's cos²θ inverts the CDF of D cos θ: the median of cos²θ is at u = 0.5.
            let m = d.sample(Vec2::new(0.3, 0.5));
            assert!((m.length() - 1.0).abs() < 1e-5 && m.z > 0.0);
        }
    }

    #[test]
    fn anisotropy_mapping() {
        let (ax, ay) = main_alphas(0.5, 0.0);
        assert_eq!((ax, ay), (0.25, 0.25));
        let (ax, ay) = main_alphas(0.5, 1.0);
        assert!((ax - 0.25 / 0.1_f32.sqrt()).abs() < 1e-6 && (ay - 0.25 * 0.1_f32.sqrt()).abs() < 1e-6);
        assert_eq!(main_alphas(0.0, 0.5), (1e-3, 1e-3));
    }
}
