//! Microfacet distributions (Mitsuba 3's `MicrofacetDistribution`): GGX and Beckmann normal
//! distributions with anisotropic roughness, Smith masking, and visible-normal sampling.
//!
//! All vectors are in the local shading frame (z = macro-surface normal).

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

use portal_sampling::warp::sample_concentric_disk;

use super::special_functions::{erf, erfinv};
use super::{is_positive_finite, Microfacet, MicrofacetKind};

/// Smallest roughness used (Mitsuba 3 clamps alpha to 1e-4: the samplers are singular at 0).
const MIN_ALPHA: f32 = 1e-4;

impl Microfacet {
    /// Roughnesses clamped to the usable range.
    #[inline]
    fn alphas(&self) -> (f32, f32) {
        let clamp = |a: f32| if a.is_finite() { a.max(MIN_ALPHA) } else { 1.0 };
        (clamp(self.alpha_u), clamp(self.alpha_v))
    }

    /// Normal distribution `D(m)` (per unit solid angle of `m`, with ∫ D(m) cos θm dω = 1).
    pub(crate) fn d(&self, m: Vec3) -> f32 {
        if m.z <= 0.0 {
            return 0.0;
        }
        let (au, av) = self.alphas();
        let cos2 = m.z * m.z;
        let xy = (m.x / au).powi(2) + (m.y / av).powi(2);
        let d = match self.kind {
            // Beckmann: exp(-tan²θ / α²) / (π α_u α_v cos⁴θ) (Walter et al. 2007, eq. 25).
            MicrofacetKind::Beckmann => (-xy / cos2).exp() / (PI * au * av * cos2 * cos2),
            // GGX: 1 / (π α_u α_v (x²/α_u² + y²/α_v² + z²)²) (Walter et al. 2007, eq. 33).
            MicrofacetKind::Ggx => 1.0 / (PI * au * av * (xy + cos2).powi(2)),
        };
        // Mitsuba's guard against denormal garbage in the tails.
        if d.is_finite() && d * m.z > 1e-20 {
            d
        } else {
            0.0
        }
    }

    /// Smith's masking function `G1(v, m)` for direction `v` and microfacet normal `m`.
    pub(crate) fn smith_g1(&self, v: Vec3, m: Vec3) -> f32 {
        // Back-facing microfacets are never visible (Walter et al. 2007, χ⁺ in eq. 23).
        if v.dot(m) * v.z <= 0.0 {
            return 0.0;
        }
        let (au, av) = self.alphas();
        let xy_alpha_2 = (au * v.x).powi(2) + (av * v.y).powi(2);
        if xy_alpha_2 == 0.0 {
            return 1.0;
        }
        let tan_theta_alpha_2 = xy_alpha_2 / (v.z * v.z);
        let g = match self.kind {
            MicrofacetKind::Beckmann => {
                // Exact 1 / (1 + Λ), Λ = (erf(a) - 1) / 2 + e^{-a²} / (2 a √π), a = 1 / (α tan θ)
                // (Walter et al. 2007, eq. 27, before its rational fit). Mitsuba 3 uses the fit
                // (within 0.35%), which does not normalise the visible normals its sampler draws;
                // the exact form keeps sampling, pdf and value consistent.
                let a = 1.0 / tan_theta_alpha_2.sqrt();
                let lambda = 0.5 * (erf(a) - 1.0) + (-a * a).exp() / (2.0 * a * std::f32::consts::PI.sqrt());
                1.0 / (1.0 + lambda.max(0.0))
            }
            // Exact GGX: 2 / (1 + sqrt(1 + α² tan²θ)) (Heitz 2014, eq. 86).
            MicrofacetKind::Ggx => 2.0 / (1.0 + (1.0 + tan_theta_alpha_2).sqrt()),
        };
        if g.is_finite() {
            g.clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// Separable shadowing-masking `G(wo, wi, m) = G1(wo, m) G1(wi, m)` (Heitz 2014, eq. 98).
    #[inline]
    pub(crate) fn g(&self, wo: Vec3, wi: Vec3, m: Vec3) -> f32 {
        self.smith_g1(wo, m) * self.smith_g1(wi, m)
    }

    /// Samples a visible microfacet normal seen from `wo` (`wo.z > 0`), with density
    /// [`Microfacet::pdf_normal`]: the view is stretched to unit roughness, a slope is drawn
    /// from the visible-slope distribution there, rotated back and unstretched (Heitz & d'Eon
    /// 2014, "Importance sampling microfacet-based BSDFs using the distribution of visible
    /// normals", §4; Mitsuba 3's parameterisation of the unit square, so that quadratures over
    /// it agree with Mitsuba's tables).
    pub(crate) fn sample_normal(&self, wo: Vec3, u: Vec2) -> Option<(Vec3, f32)> {
        if wo.z <= 0.0 {
            return None;
        }
        let (au, av) = self.alphas();
        let stretched = Vec3::new(au * wo.x, av * wo.y, wo.z).try_normalize()?;
        let sin2 = stretched.x * stretched.x + stretched.y * stretched.y;
        let (cos_phi, sin_phi) = if sin2 > 4.0 * f32::EPSILON {
            let inv = sin2.sqrt().recip();
            ((stretched.x * inv).clamp(-1.0, 1.0), (stretched.y * inv).clamp(-1.0, 1.0))
        } else {
            (1.0, 0.0)
        };
        let slope = match self.kind {
            MicrofacetKind::Ggx => ggx_visible_slope(stretched.z, u),
            MicrofacetKind::Beckmann => beckmann_visible_slope(stretched.z, u),
        };
        let (sx, sy) = ((cos_phi * slope.x - sin_phi * slope.y) * au, (sin_phi * slope.x + cos_phi * slope.y) * av);
        let m = Vec3::new(-sx, -sy, 1.0).try_normalize().filter(|m| m.z > 0.0 && m.is_finite())?;
        let pdf = self.pdf_normal(wo, m);
        is_positive_finite(pdf).then_some((m, pdf))
    }

    /// Density (solid angle of `m`) with which [`Microfacet::sample_normal`] returns `m`:
    /// `D_wo(m) = G1(wo, m) max(0, wo·m) D(m) / cos θo` (Heitz 2018, eq. 1).
    pub(crate) fn pdf_normal(&self, wo: Vec3, m: Vec3) -> f32 {
        if wo.z <= 0.0 {
            return 0.0;
        }
        self.smith_g1(wo, m) * wo.dot(m).max(0.0) * self.d(m) / wo.z
    }

    /// Solid-angle density of the reflected direction `wi` when `wi` is the mirror image of `wo`
    /// about a normal drawn by [`Microfacet::sample_normal`]: `p(m) / (4 wo·m)` (Walter et al.
    /// 2007, eq. 14). Both directions must be above the surface.
    pub(crate) fn pdf_reflection(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let Some(m) = half_vector(wo, wi) else { return 0.0 };
        let wo_m = wo.dot(m);
        if wo_m <= 0.0 {
            return 0.0;
        }
        let pdf = self.pdf_normal(wo, m) / (4.0 * wo_m);
        if pdf.is_finite() {
            pdf
        } else {
            0.0
        }
    }
}

/// Normalised `wo + wi`, if it is not degenerate.
#[inline]
pub(crate) fn half_vector(wo: Vec3, wi: Vec3) -> Option<Vec3> {
    let h = wo + wi;
    let len2 = h.length_squared();
    (len2 > 1e-12 && len2.is_finite()).then(|| h / len2.sqrt())
}

/// A slope of the unit-roughness GGX distribution of visible normals for a view at
/// `cos_theta` in the x-z plane: a concentric-disk point warped onto the projected visible
/// hemisphere and converted to a slope (Heitz 2018, "Sampling the GGX distribution of
/// visible normals", JCGT 7(4), with Shirley & Chiu's concentric map, as Mitsuba 3).
fn ggx_visible_slope(cos_theta: f32, u: Vec2) -> Vec2 {
    let mut p = sample_concentric_disk(u);
    let s = 0.5 * (1.0 + cos_theta);
    p.y = (1.0 - s) * (1.0 - p.x * p.x).max(0.0).sqrt() + s * p.y;
    let z = (1.0 - p.length_squared()).max(0.0).sqrt();
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let norm = 1.0 / (sin_theta * p.y + cos_theta * z);
    Vec2::new((cos_theta * p.y - sin_theta * z) * norm, p.x * norm)
}

/// A slope of the unit-roughness Beckmann distribution of visible normals for a view at
/// `cos_theta` in the x-z plane: the x slope by inverting its CDF
/// `(1 + erf(x) + tan θ e^{-x²}/√π) / (1 + erf(cot θ) + tan θ e^{-cot² θ}/√π)` with three
/// Newton steps in the erf domain from the grazing-angle solution, the y slope a unit Gaussian
/// (Heitz & d'Eon 2014, §5.2; Mitsuba 3's continuous inversion).
fn beckmann_visible_slope(cos_theta: f32, u: Vec2) -> Vec2 {
    const INV_SQRT_PI: f32 = 0.564_189_6;
    let tan_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt() / cos_theta;
    let cot_theta = 1.0 / tan_theta;
    let max_value = erf(cot_theta);
    let u = u.clamp(Vec2::splat(1e-6), Vec2::splat(1.0 - 1e-6));
    let mut x = max_value - (max_value + 1.0) * erf((-u.x.ln()).sqrt());
    let target = u.x * (1.0 + max_value + INV_SQRT_PI * tan_theta * (-cot_theta * cot_theta).exp());
    for _ in 0..3 {
        let slope = erfinv(x);
        let value = 1.0 + x + INV_SQRT_PI * tan_theta * (-slope * slope).exp() - target;
        let derivative = 1.0 - slope * tan_theta;
        x -= value / derivative;
    }
    Vec2::new(erfinv(x), erfinv(2.0 * u.y - 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dist(kind: MicrofacetKind, au: f32, av: f32) -> Microfacet {
        Microfacet {
            kind,
            alpha_u: au,
            alpha_v: av,
        }
    }

    /// ∫ f(ω) over the upper hemisphere by a midpoint rule in (cos θ, φ).
    fn integrate_hemisphere(f: impl Fn(Vec3) -> f32) -> f64 {
        let (nt, np) = (600, 300);
        let mut sum = 0.0_f64;
        for i in 0..nt {
            // Denser near the pole, where peaked lobes live: cos θ = 1 - t².
            let t0 = i as f64 / nt as f64;
            let t1 = (i + 1) as f64 / nt as f64;
            let tm = 0.5 * (t0 + t1);
            let cos_t = 1.0 - tm * tm;
            let dcos = (t1 * t1) - (t0 * t0);
            let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
            for j in 0..np {
                let phi = 2.0 * std::f64::consts::PI * (j as f64 + 0.5) / np as f64;
                let w = Vec3::new((sin_t * phi.cos()) as f32, (sin_t * phi.sin()) as f32, cos_t as f32);
                sum += f(w) as f64 * dcos * 2.0 * std::f64::consts::PI / np as f64;
            }
        }
        sum
    }

    #[test]
    fn d_projected_area_normalised() {
        for kind in [MicrofacetKind::Ggx, MicrofacetKind::Beckmann] {
            for (au, av) in [(0.1, 0.1), (0.3, 0.3), (0.8, 0.8), (0.1, 0.5)] {
                let m = dist(kind, au, av);
                let int = integrate_hemisphere(|w| m.d(w) * w.z);
                assert!((int - 1.0).abs() < 5e-3, "{kind:?} {au} {av}: {int}");
            }
        }
    }

    #[test]
    fn visible_normals_normalised() {
        // ∫ G1(wo, m) max(0, wo·m) D(m) dm = cos θo (Heitz 2014, eq. 18); exact for GGX, to
        // the midpoint rule's accuracy for both (Beckmann's G1 is the exact one).
        for kind in [MicrofacetKind::Ggx, MicrofacetKind::Beckmann] {
            for (au, av) in [(0.2, 0.2), (0.6, 0.6), (0.15, 0.6)] {
                let m = dist(kind, au, av);
                for theta in [0.0_f32, 0.8, 1.3] {
                    let wo = Vec3::new(theta.sin() * 0.6, theta.sin() * 0.8, theta.cos());
                    let int = integrate_hemisphere(|n| m.smith_g1(wo, n) * wo.dot(n).max(0.0) * m.d(n));
                    let tol = 5e-3;
                    assert!(
                        (int / wo.z as f64 - 1.0).abs() < tol,
                        "{kind:?} {au} {av} {theta}: {int}"
                    );
                }
            }
        }
    }

    #[test]
    fn g1_limits() {
        let m = dist(MicrofacetKind::Ggx, 0.5, 0.5);
        assert_eq!(m.smith_g1(Vec3::Z, Vec3::Z), 1.0);
        // Back-facing microfacet.
        assert_eq!(
            m.smith_g1(
                Vec3::new(0.9, 0.0, 0.1).normalize(),
                Vec3::new(-0.9, 0.0, 0.2).normalize()
            ),
            0.0
        );
        // Grazing view: strongly masked.
        let g = m.smith_g1(Vec3::new(0.999, 0.0, 0.0447).normalize(), Vec3::Z);
        assert!(g > 0.0 && g < 0.2);
    }

    #[test]
    fn samplers_stay_finite_at_extremes() {
        for kind in [MicrofacetKind::Ggx, MicrofacetKind::Beckmann] {
            for (au, av) in [(0.0, 0.0), (1e-6, 2.0), (f32::NAN, 0.3)] {
                let m = dist(kind, au, av);
                for u in [Vec2::ZERO, Vec2::new(0.999_999_9, 0.5), Vec2::new(0.5, 0.999_999_9)] {
                    for wo in [Vec3::Z, Vec3::new(0.9999, 0.0, 0.01).normalize()] {
                        if let Some((n, pdf)) = m.sample_normal(wo, u) {
                            assert!(n.is_finite() && pdf.is_finite() && pdf > 0.0);
                        }
                        assert!(m.d(wo).is_finite());
                    }
                }
            }
        }
    }
}
