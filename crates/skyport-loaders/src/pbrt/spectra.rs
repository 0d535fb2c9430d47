//! pbrt-v4 spectra as linear sRGB: named spectra (`metal-*-eta/k`, `glass-*`, `stdillum-D65`),
//! blackbody emitters and sampled emission spectra.

use skyport::materials::conductor_ior;
use skyport::Rgb;

/// The element of a pbrt-v4 named metal spectrum (`metal-Cu-eta` -> `Cu`) and whether it is
/// the `eta` (true) or `k` (false) half.
pub fn metal_name(name: &str) -> Option<(&str, bool)> {
    let rest = name.strip_prefix("metal-")?;
    if let Some(el) = rest.strip_suffix("-eta") {
        Some((el, true))
    } else {
        rest.strip_suffix("-k").map(|el| (el, false))
    }
}

/// pbrt-v4's named conductor spectra mapped to the conductor table (the same measured data,
/// projected on sRGB): `metal-Ag`, `-Al`, `-Au`, `-Cu` (and any other element the table knows).
pub fn named_metal(name: &str) -> Option<Rgb> {
    let (element, is_eta) = metal_name(name)?;
    let (eta, k) = conductor_ior(element)?;
    Some(if is_eta { eta } else { k })
}

/// pbrt-v4's named glasses at the sodium d line (587.6 nm; Schott catalogue n_d). Dispersion
/// is not modelled.
pub fn named_glass(name: &str) -> Option<f32> {
    Some(match name {
        "glass-BK7" => 1.5168,
        "glass-BAF10" => 1.6700,
        "glass-FK51A" => 1.4866,
        "glass-LASF9" => 1.8503,
        _ => return None,
    })
}

/// CIE 1931 colour matching functions, the multi-lobe Gaussian fit of Wyman, Sloan and
/// Shirley 2013 ("Simple Analytic Approximations to the CIE XYZ Color Matching Functions",
/// JCGT 2(2), equation 2).
fn cie_xyz(lambda: f32) -> [f32; 3] {
    let g = |mu: f32, s1: f32, s2: f32| {
        let t = (lambda - mu) / if lambda < mu { s1 } else { s2 };
        (-0.5 * t * t).exp()
    };
    [
        1.056 * g(599.8, 37.9, 31.0) + 0.362 * g(442.0, 16.0, 26.7) - 0.065 * g(501.1, 20.4, 26.2),
        0.821 * g(568.8, 46.9, 40.5) + 0.286 * g(530.9, 16.3, 31.1),
        1.217 * g(437.0, 11.8, 36.0) + 0.681 * g(459.0, 26.0, 13.8),
    ]
}

/// The emission spectrum `s(lambda)` as linear sRGB with luminance 1: pbrt-v4 scales emitters
/// so that their spectrum has one nit (`scale /= SpectrumToPhotometric(L)`), and its default
/// sensor maps XYZ to sRGB (IEC 61966-2-1 matrix). `None` when the spectrum has no luminance.
fn emission_rgb(s: impl Fn(f32) -> f32) -> Option<Rgb> {
    let mut xyz = [0.0f64; 3];
    for l in 360..=830 {
        let v = s(l as f32) as f64;
        let c = cie_xyz(l as f32);
        for k in 0..3 {
            xyz[k] += v * c[k] as f64;
        }
    }
    if !(xyz[1] > 0.0 && xyz[1].is_finite()) {
        return None;
    }
    let [x, y, z] = xyz.map(|v| (v / xyz[1]) as f32);
    let rgb = Rgb::new(
        3.240_454_2 * x - 1.537_138_5 * y - 0.498_531_4 * z,
        -0.969_266 * x + 1.876_010_8 * y + 0.041_556 * z,
        0.055_643_4 * x - 0.204_025_9 * y + 1.057_225_2 * z,
    );
    Some(rgb.max(Rgb::ZERO))
}

/// A blackbody emitter at `kelvin` (Planck's law, pbrt-v4 book, section 4.4.1), as sRGB of
/// luminance 1.
pub fn blackbody(kelvin: f32) -> Option<Rgb> {
    if !(kelvin > 0.0 && kelvin.is_finite()) {
        return None;
    }
    const C: f64 = 299_792_458.0;
    const H: f64 = 6.626_070_15e-34;
    const KB: f64 = 1.380_649e-23;
    emission_rgb(|nm| {
        let l = nm as f64 * 1e-9;
        (2.0 * H * C * C / (l.powi(5) * ((H * C / (l * KB * kelvin as f64)).exp() - 1.0))) as f32
    })
}

/// A sampled emission spectrum ((nm, value) pairs, piecewise linear, zero outside) as sRGB of
/// luminance 1.
pub fn sampled_emission(samples: &[(f32, f32)]) -> Option<Rgb> {
    if samples.windows(2).any(|w| w[1].0 <= w[0].0) {
        return None;
    }
    emission_rgb(|l| {
        let i = samples.partition_point(|s| s.0 <= l);
        match (i.checked_sub(1).map(|j| samples[j]), samples.get(i)) {
            (Some(a), _) if a.0 == l => a.1,
            (Some(a), Some(b)) => a.1 + (b.1 - a.1) * (l - a.0) / (b.0 - a.0),
            _ => 0.0,
        }
    })
}

/// Named illuminants: `stdillum-D65`, the white of sRGB, is (1, 1, 1).
pub fn named_illuminant(name: &str) -> Option<Rgb> {
    (name == "stdillum-D65").then_some(Rgb::ONE)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blackbody_colours() {
        // 6504 K is close to D65, i.e. near-white; low temperatures are red.
        let w = blackbody(6504.0).unwrap();
        assert!((w - Rgb::ONE).abs().max_element() < 0.08, "{w}");
        let r = blackbody(2000.0).unwrap();
        assert!(r.x > r.y && r.y > r.z, "{r}");
        assert!((skyport::spectrum::luminance(r) - 1.0).abs() < 0.02);
    }

    #[test]
    fn named() {
        assert!(named_metal("metal-Cu-eta").is_some() && named_metal("metal-Au-k").is_some());
        assert!(named_metal("metal-Xx-eta").is_none() && named_metal("glass-BK7").is_none());
        assert_eq!(named_glass("glass-BK7"), Some(1.5168));
        let flat = sampled_emission(&[(300.0, 1.0), (900.0, 1.0)]).unwrap();
        assert!((skyport::spectrum::luminance(flat) - 1.0).abs() < 0.03, "{flat}");
    }
}
