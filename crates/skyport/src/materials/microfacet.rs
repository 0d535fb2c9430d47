//! Microfacet distributions (Mitsuba 3's `MicrofacetDistribution`): GGX and Beckmann normal
//! distributions with anisotropic roughness, Smith masking, and
//! visible-normal sampling.
//!
//! All vectors are in the local shading frame (z = macro-surface normal).

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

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
                // Rational fit of 1 / (1 + Λ) (Walter et al. 2007, eq. 27), as Mitsuba uses.
                let a = 1.0 / tan_theta_alpha_2.sqrt();
                if a >= 1.6 {
                    1.0
                } else {
                    let a2 = a * a;
                    (3.535 * a + 2.181 * a2) / (1.0 + 2.276 * a + 2.577 * a2)
                }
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

    /// Samples a microfacet normal visible from `wo` (`wo.z > 0`), as Mitsuba 3 does with its
    /// default `sample_visible`; returns it with its density [`Microfacet::pdf_normal`].
    pub(crate) fn sample_normal(&self, wo: Vec3, u: Vec2) -> Option<(Vec3, f32)> {
        if wo.z <= 0.0 {
            return None;
        }
        let (au, av) = self.alphas();
        let m = match self.kind {
            MicrofacetKind::Ggx => sample_ggx_vndf(wo, au, av, u),
            MicrofacetKind::Beckmann => sample_beckmann_vndf(wo, au, av, u),
        }?;
        let pdf = self.pdf_normal(wo, m);
        is_positive_finite(pdf).then_some((m, pdf))
    }

    /// Density (solid angle of `m`) of the visible normals seen from `wo`,
    /// `D_wo(m) = G1(wo, m) max(0, wo·m) D(m) / cos θo` (Heitz 2018, eq. 1; Heitz & d'Eon 2014,
    /// eq. 2), with which [`Microfacet::sample_normal`] returns `m`. For Beckmann `G1` is the
    /// rational fit, as in Mitsuba 3, so this integrates to one within the fit's 0.35%.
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

/// Visible-normal sampling of GGX (Heitz 2018, "Sampling the GGX Distribution of Visible
/// Normals", JCGT 7(4), listing 1).
fn sample_ggx_vndf(wo: Vec3, au: f32, av: f32, u: Vec2) -> Option<Vec3> {
    // Stretch the view direction to the hemisphere configuration (alpha = 1).
    let vh = Vec3::new(au * wo.x, av * wo.y, wo.z).try_normalize()?;
    // Orthonormal basis around vh.
    let lensq = vh.x * vh.x + vh.y * vh.y;
    let t1 = if lensq > 0.0 {
        Vec3::new(-vh.y, vh.x, 0.0) / lensq.sqrt()
    } else {
        Vec3::X
    };
    let t2 = vh.cross(t1);
    // Uniform point on the disk, warped to the projected visible hemisphere.
    let r = u.x.max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    let p1 = r * phi.cos();
    let mut p2 = r * phi.sin();
    let s = 0.5 * (1.0 + vh.z);
    p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * p2;
    // Reproject onto the hemisphere, then unstretch.
    let nh = p1 * t1 + p2 * t2 + (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt() * vh;
    Vec3::new(au * nh.x, av * nh.y, nh.z.max(0.0))
        .try_normalize()
        .filter(|m| m.z > 0.0)
}

/// Visible-normal sampling of Beckmann: stretch `wo` to the α = 1 configuration, sample the
/// visible slopes there, rotate and unstretch (Heitz & d'Eon 2014, "Importance Sampling
/// Microfacet-Based BSDFs using the Distribution of Visible Normals", §4 and appendix), with
/// the numerical inversion of Jakob 2014 ("An Improved Visible Normal Sampling Routine for
/// the Beckmann Distribution") for the slope along the view.
fn sample_beckmann_vndf(wo: Vec3, au: f32, av: f32, u: Vec2) -> Option<Vec3> {
    let wh = Vec3::new(au * wo.x, av * wo.y, wo.z).try_normalize()?;
    let sin_theta = (1.0 - wh.z * wh.z).max(0.0).sqrt();
    let (cos_phi, sin_phi) = if sin_theta > 0.0 {
        ((wh.x / sin_theta).clamp(-1.0, 1.0), (wh.y / sin_theta).clamp(-1.0, 1.0))
    } else {
        (1.0, 0.0)
    };
    let (sx, sy) = sample_beckmann_visible_slopes_11(wh.z, u)?;
    let (x, y) = ((cos_phi * sx - sin_phi * sy) * au, (sin_phi * sx + cos_phi * sy) * av);
    Vec3::new(-x, -y, 1.0).try_normalize().filter(|m| m.z > 0.0 && m.is_finite())
}

/// Visible slopes of the α = 1 Beckmann surface seen at `cos θ` (view along +x in slope
/// space): the slope along the view inverts the CDF
/// `(1 + erf(x) + tan θ e^{-x²} / √π) / (1 + erf(cot θ) + tan θ e^{-cot² θ} / √π)` by three
/// Newton steps in the erf domain (Jakob 2014, listing 1); the other slope is a Gaussian of
/// variance 1/2.
fn sample_beckmann_visible_slopes_11(cos_theta: f32, u: Vec2) -> Option<(f32, f32)> {
    const INV_SQRT_PI: f32 = 0.564_189_6;
    if cos_theta.is_nan() || cos_theta <= 0.0 {
        return None;
    }
    let u = u.clamp(Vec2::splat(1e-6), Vec2::splat(1.0 - 1e-6));
    let tan_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt() / cos_theta;
    let cot_theta = 1.0 / tan_theta;
    let max_val = erf(cot_theta);
    let tail = if tan_theta > 0.0 { INV_SQRT_PI * tan_theta * (-cot_theta * cot_theta).exp() } else { 0.0 };
    // Initial guess: the exact solution at grazing incidence (θ = π/2).
    let mut x = max_val - (max_val + 1.0) * erf((-u.x.ln()).sqrt());
    let target = u.x * (1.0 + max_val + tail);
    for _ in 0..3 {
        let slope = erfinv(x);
        let value = 1.0 + x + INV_SQRT_PI * tan_theta * (-slope * slope).exp() - target;
        let derivative = 1.0 - slope * tan_theta;
        x -= value / derivative;
    }
    let (sx, sy) = (erfinv(x), erfinv(2.0 * u.y - 1.0));
    (sx.is_finite() && sy.is_finite()).then_some((sx, sy))
}

/// The error function, by Abramowitz & Stegun 7.1.26 (absolute error below 1.5e-7), evaluated
/// in double precision.
pub(crate) fn erf(x: f32) -> f32 {
    let ax = f64::from(x.abs());
    let t = 1.0 / (1.0 + 0.327_591_1 * ax);
    let poly = t * (0.254_829_592 + t * (-0.284_496_736 + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let y = 1.0 - poly * (-ax * ax).exp();
    (y as f32).copysign(x)
}

/// The inverse error function on (-1, 1), Giles 2010 ("Approximating the erfinv function",
/// single-precision coefficients, evaluated in double precision); not finite outside (-1, 1).
pub(crate) fn erfinv(x: f32) -> f32 {
    let x = f64::from(x);
    let w = -((1.0 - x) * (1.0 + x)).ln();
    let p = if w < 5.0 {
        let w = w - 2.5;
        let mut p = 2.810_226_36e-8_f64;
        for c in [3.432_739_39e-7, -3.523_387_7e-6, -4.391_506_54e-6, 2.185_808_7e-4, -1.253_725_03e-3, -4.177_681_64e-3, 2.466_407_27e-1, 1.501_409_41] {
            p = c + p * w;
        }
        p
    } else {
        let w = w.sqrt() - 3.0;
        let mut p = -2.002_142_57e-4_f64;
        for c in [1.009_505_58e-4, 1.349_343_22e-3, -3.673_428_44e-3, 5.739_507_73e-3, -7.622_461_3e-3, 9.438_870_47e-3, 1.001_674_06, 2.832_976_82] {
            p = c + p * w;
        }
        p
    };
    (p * x) as f32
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
        // the accuracy of the rational G1 fit for Beckmann.
        for kind in [MicrofacetKind::Ggx, MicrofacetKind::Beckmann] {
            for (au, av) in [(0.2, 0.2), (0.6, 0.6), (0.15, 0.6)] {
                let m = dist(kind, au, av);
                for theta in [0.0_f32, 0.8, 1.3] {
                    let wo = Vec3::new(theta.sin() * 0.6, theta.sin() * 0.8, theta.cos());
                    let int = integrate_hemisphere(|n| m.smith_g1(wo, n) * wo.dot(n).max(0.0) * m.d(n));
                    let tol = if kind == MicrofacetKind::Ggx { 5e-3 } else { 1e-2 };
                    assert!(
                        (int / wo.z as f64 - 1.0).abs() < tol,
                        "{kind:?} {au} {av} {theta}: {int}"
                    );
                }
            }
        }
    }

    #[test]
    fn erf_and_its_inverse() {
        // Reference values of erf (Abramowitz & Stegun, table 7.1).
        for (x, e) in [(0.1_f32, 0.112_462_9_f32), (0.5, 0.520_499_9), (1.0, 0.842_700_8), (2.0, 0.995_322_3)] {
            assert!((erf(x) - e).abs() < 3e-7 && (erf(-x) + e).abs() < 3e-7, "erf({x}) = {}", erf(x));
        }
        for i in 1..200 {
            let y = -0.995 + 1.99 * i as f32 / 200.0;
            let x = erfinv(y);
            assert!((erf(x) - y).abs() < 2e-6, "erf(erfinv({y})) = {}", erf(x));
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
