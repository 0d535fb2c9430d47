//! Fresnel equations and mirror/refraction directions in the local shading frame
//! (the functions of Mitsuba 3's `fresnel.h`).

use glam::Vec3;

use crate::Rgb;

/// Result of [`fresnel_dielectric`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct DielectricFresnel {
    /// Unpolarised reflectance in [0, 1] (1 under total internal reflection).
    pub(crate) r: f32,
    /// Signed cosine of the transmitted direction (opposite sign to `cos_theta_i`, 0 under TIR).
    pub(crate) cos_theta_t: f32,
    /// Relative index of refraction in the direction of travel (transmitted / incident side).
    pub(crate) eta_it: f32,
    /// `1 / eta_it`: the factor scaling the tangential part of the refracted direction.
    pub(crate) eta_ti: f32,
}

/// Exact unpolarised Fresnel reflectance of a dielectric interface, with Snell's law for
/// `cos_theta_t` (Born & Wolf, *Principles of Optics*, §1.5.2; Mitsuba 3 `fresnel()`).
///
/// `cos_theta_i` is the cosine of the incident direction with the normal (negative when it
/// arrives from inside), `eta` = interior / exterior index. `eta` must be positive and finite.
pub(crate) fn fresnel_dielectric(cos_theta_i: f32, eta: f32) -> DielectricFresnel {
    let outside = cos_theta_i >= 0.0;
    let (eta_it, eta_ti) = if outside { (eta, 1.0 / eta) } else { (1.0 / eta, eta) };

    // Snell: cos^2 theta_t = 1 - (1 - cos^2 theta_i) / eta_it^2 (negative = TIR).
    let cos_t_sqr = 1.0 - (1.0 - cos_theta_i * cos_theta_i) * eta_ti * eta_ti;
    let cos_i = cos_theta_i.abs();
    let cos_t = cos_t_sqr.max(0.0).sqrt();

    let r = if eta == 1.0 {
        0.0
    } else if cos_i == 0.0 {
        1.0
    } else {
        // Amplitude coefficients r_s, r_p; their squares averaged (unpolarised light).
        let a_s = (cos_i - eta_it * cos_t) / (cos_i + eta_it * cos_t);
        let a_p = (cos_t - eta_it * cos_i) / (cos_t + eta_it * cos_i);
        (0.5 * (a_s * a_s + a_p * a_p)).clamp(0.0, 1.0)
    };
    let cos_theta_t = if cos_theta_i >= 0.0 { -cos_t } else { cos_t };
    DielectricFresnel {
        r,
        cos_theta_t,
        eta_it,
        eta_ti,
    }
}

/// Unpolarised Fresnel reflectance of a conductor with complex index `eta + i k` for light
/// arriving from outside, per channel (K. D. Möller, *Optics*, 1988; Mitsuba 3
/// `fresnel_conductor()`).
pub(crate) fn fresnel_conductor(cos_theta_i: f32, eta: Rgb, k: Rgb) -> Rgb {
    Rgb::new(
        fresnel_conductor_1(cos_theta_i, eta.x, k.x),
        fresnel_conductor_1(cos_theta_i, eta.y, k.y),
        fresnel_conductor_1(cos_theta_i, eta.z, k.z),
    )
}

/// One channel of [`fresnel_conductor`].
fn fresnel_conductor_1(cos_theta_i: f32, eta: f32, k: f32) -> f32 {
    let cos_i = cos_theta_i.clamp(0.0, 1.0);
    let cos2 = cos_i * cos_i;
    let sin2 = 1.0 - cos2;
    let sin4 = sin2 * sin2;

    let temp1 = eta * eta - k * k - sin2;
    let a2pb2 = (temp1 * temp1 + 4.0 * k * k * eta * eta).max(0.0).sqrt();
    let a = (0.5 * (a2pb2 + temp1)).max(0.0).sqrt();

    let term1 = a2pb2 + cos2;
    let term2 = 2.0 * cos_i * a;
    let rs = ratio_or_one(term1 - term2, term1 + term2);

    let term3 = a2pb2 * cos2 + sin4;
    let term4 = term2 * sin2;
    let rp = rs * ratio_or_one(term3 - term4, term3 + term4);

    let f = 0.5 * (rs + rp);
    if f.is_finite() {
        f.clamp(0.0, 1.0)
    } else {
        1.0
    }
}

/// `num / den`, or 1 (total reflection, the limit of the degenerate cases) when `den` vanishes.
#[inline]
fn ratio_or_one(num: f32, den: f32) -> f32 {
    if den > 0.0 {
        num / den
    } else {
        1.0
    }
}

/// Hemispherically averaged (diffuse) Fresnel reflectance `F_dr(eta)`: Egan & Hilgeman (1973)
/// fit for `eta < 1`, d'Eon & Irving (2011) fit otherwise (Mitsuba 3
/// `fresnel_diffuse_reflectance()`).
pub(crate) fn fresnel_diffuse_reflectance(eta: f32) -> f32 {
    if !super::is_positive_finite(eta) {
        return 0.0;
    }
    let r = if eta < 1.0 {
        -1.4399 * (eta * eta) + 0.7099 * eta + 0.6681 + 0.0636 / eta
    } else {
        let i1 = 1.0 / eta;
        let i2 = i1 * i1;
        let i3 = i2 * i1;
        let i4 = i3 * i1;
        let i5 = i4 * i1;
        0.919317 - 3.4793 * i1 + 6.75335 * i2 - 7.80989 * i3 + 4.98554 * i4 - 1.36881 * i5
    };
    r.clamp(0.0, 1.0)
}

/// Mirror direction about the shading normal (local frame).
#[inline]
pub(crate) fn reflect(w: Vec3) -> Vec3 {
    Vec3::new(-w.x, -w.y, w.z)
}

/// Mirror direction of `w` about the unit normal `m`: `2 (w·m) m - w`.
#[inline]
pub(crate) fn reflect_about(w: Vec3, m: Vec3) -> Vec3 {
    2.0 * w.dot(m) * m - w
}

/// Refracted direction about the shading normal from [`fresnel_dielectric`]'s `cos_theta_t`
/// and `eta_ti` (Snell's law in vector form; Mitsuba 3 `refract()`).
#[inline]
pub(crate) fn refract(w: Vec3, cos_theta_t: f32, eta_ti: f32) -> Vec3 {
    Vec3::new(-eta_ti * w.x, -eta_ti * w.y, cos_theta_t)
}

/// Refracted direction of `w` through a microfacet of unit normal `m`, from
/// [`fresnel_dielectric`]`(w·m, ..)`'s `cos_theta_t` and `eta_ti`:
/// `m (η_ti (w·m) + cos θt) - η_ti w` (Walter et al. 2007, eq. 40; Mitsuba 3 `refract()`).
#[inline]
pub(crate) fn refract_about(w: Vec3, m: Vec3, cos_theta_t: f32, eta_ti: f32) -> Vec3 {
    m * (w.dot(m) * eta_ti + cos_theta_t) - w * eta_ti
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f32, b: f32, tol: f32) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn dielectric_normal_incidence() {
        for eta in [1.1_f32, 1.333, 1.5, 2.419] {
            let expected = ((eta - 1.0) / (eta + 1.0)).powi(2);
            let f = fresnel_dielectric(1.0, eta);
            assert!(close(f.r, expected, 1e-6), "eta {eta}: {} vs {expected}", f.r);
            assert!(close(f.cos_theta_t, -1.0, 1e-6));
            // From inside, same reflectance at normal incidence.
            let g = fresnel_dielectric(-1.0, eta);
            assert!(close(g.r, expected, 1e-6));
            assert!(close(g.cos_theta_t, 1.0, 1e-6));
            assert!(close(g.eta_it, 1.0 / eta, 1e-6));
        }
    }

    #[test]
    fn dielectric_total_internal_reflection() {
        let eta = 1.5_f32;
        let critical = (1.0 / eta).asin();
        // Just beyond the critical angle from inside: TIR.
        for theta in [critical + 1e-3, critical + 0.2, 1.5] {
            let f = fresnel_dielectric(-theta.cos(), eta);
            assert_eq!(f.r, 1.0, "theta {theta}");
            assert_eq!(f.cos_theta_t, 0.0);
        }
        // Just below: partial transmission.
        let f = fresnel_dielectric(-(critical - 0.02).cos(), eta);
        assert!(f.r < 1.0 && f.r > 0.0);
    }

    #[test]
    fn dielectric_matches_textbook_values() {
        // Brewster angle: r_p = 0 so R = r_s^2 / 2; compare with the closed form there.
        let eta = 1.5_f32;
        let tb = eta.atan();
        let f = fresnel_dielectric(tb.cos(), eta);
        let tt = (tb.sin() / eta).asin();
        let rs = ((tb.cos() - eta * tt.cos()) / (tb.cos() + eta * tt.cos())).powi(2);
        assert!(close(f.r, 0.5 * rs, 1e-5));
        // Refracted direction obeys Snell's law and is unit length.
        let wi = Vec3::new(tb.sin(), 0.0, tb.cos());
        let t = refract(wi, f.cos_theta_t, f.eta_ti);
        assert!(close(t.length(), 1.0, 1e-5));
        assert!(close(t.x.abs() * eta, wi.x, 1e-5));
        // Grazing and index-matched special cases.
        assert_eq!(fresnel_dielectric(0.0, 1.5).r, 1.0);
        assert_eq!(fresnel_dielectric(0.3, 1.0).r, 0.0);
    }

    #[test]
    fn conductor_normal_incidence() {
        let eta = Rgb::new(0.2, 0.92, 1.1);
        let k = Rgb::new(3.9, 2.45, 2.14);
        let f = fresnel_conductor(1.0, eta, k);
        for c in 0..3 {
            let (n, kk) = (eta[c], k[c]);
            let expected = ((n - 1.0).powi(2) + kk * kk) / ((n + 1.0).powi(2) + kk * kk);
            assert!(close(f[c], expected, 1e-5), "{} vs {expected}", f[c]);
        }
        // Grazing incidence reflects everything; a perfect mirror (0, 1) reflects everything.
        assert!(close(fresnel_conductor(0.0, eta, k).x, 1.0, 1e-6));
        let m = fresnel_conductor(0.4, Rgb::ZERO, Rgb::ONE);
        assert!(close(m.x, 1.0, 1e-6));
    }

    #[test]
    fn conductor_with_zero_k_equals_dielectric() {
        for cos in [1.0_f32, 0.8, 0.5, 0.2, 0.05] {
            let c = fresnel_conductor(cos, Rgb::splat(1.5), Rgb::ZERO).x;
            let d = fresnel_dielectric(cos, 1.5).r;
            assert!(close(c, d, 1e-5), "cos {cos}: {c} vs {d}");
        }
    }

    #[test]
    fn diffuse_reflectance_fits() {
        // Numerically integrate 2 ∫ F(mu) mu dmu and compare with the fits.
        for eta in [0.6_f32, 1.0 / 1.5, 1.33, 1.5, 2.0] {
            let n = 20_000;
            let mut sum = 0.0_f64;
            for i in 0..n {
                let mu = (i as f64 + 0.5) / n as f64;
                sum += 2.0 * fresnel_dielectric(mu as f32, eta).r as f64 * mu / n as f64;
            }
            let fit = fresnel_diffuse_reflectance(eta);
            assert!(
                close(fit, sum as f32, 0.01 * sum as f32 + 2e-3),
                "eta {eta}: {fit} vs {sum}"
            );
        }
    }

    #[test]
    fn refraction_through_a_microfacet_obeys_snell() {
        let m = Vec3::new(0.2, -0.1, 1.0).normalize();
        let w = Vec3::new(-0.5, 0.3, 0.8).normalize();
        let f = fresnel_dielectric(w.dot(m), 1.5);
        let t = refract_about(w, m, f.cos_theta_t, f.eta_ti);
        assert!((t.length() - 1.0).abs() < 1e-5);
        let sin_i = w.cross(m).length();
        let sin_t = t.cross(m).length();
        assert!((sin_i - 1.5 * sin_t).abs() < 1e-5 && t.dot(m) < 0.0);
    }
}
