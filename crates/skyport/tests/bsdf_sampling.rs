//! BSDF sampling tests, modelled on Mitsuba 3's BSDF test suite: chi-square goodness of fit of
//! `sample()` against `pdf()`, pdf normalisation, sample/pdf/eval consistency, energy
//! conservation and known Fresnel values.
//!
//! All random numbers come from fixed seeds, so the outcome is deterministic.

use glam::{Vec2, Vec3};
use portal_sampling::chi2::{integrate_over_sphere, ChiSquareTest};
use portal_sampling::rng::Pcg32;
use portal_sampling::frame::Frame;
use skyport::materials::{conductor_ior, Blend, Bsdf, BsdfSample, Conductor, Dielectric, Diffuse, Material, Microfacet, MicrofacetKind, Perturbation, Plastic, Principled, PrincipledThin, SamplingRates, ShadingMap, Texture, ThinDielectric, ThinSamplingRates};
use skyport::Rgb;

// ---------------------------------------------------------------------------------------------
// Directions
// ---------------------------------------------------------------------------------------------

/// A generator with a fixed seed.
fn seeded(seed: u64) -> Pcg32 {
    Pcg32::new(seed, 0xb5df)
}

/// Direction at polar angle `theta_deg` from the normal, azimuth `phi` (radians).
fn dir(theta_deg: f32, phi: f32) -> Vec3 {
    let t = theta_deg.to_radians();
    Vec3::new(t.sin() * phi.cos(), t.sin() * phi.sin(), t.cos())
}

/// The viewer directions tested for every BSDF: near normal, 45°, grazing (85°). The
/// azimuth is off-axis so that anisotropic lobes are seen obliquely.
fn front_directions() -> [Vec3; 3] {
    [dir(3.0, 0.4), dir(45.0, 0.9), dir(85.0, 2.2)]
}

fn flip(v: Vec3) -> Vec3 {
    Vec3::new(v.x, v.y, -v.z)
}

// ---------------------------------------------------------------------------------------------
// Chi-square test over the sphere (`portal_sampling::chi2`, after Mitsuba 3's `ChiSquareTest`)
// ---------------------------------------------------------------------------------------------

/// Family-wise significance level; each test uses the Šidák-corrected level.
const SIGNIFICANCE: f64 = 0.01;
/// Number of chi-square tests in this file (for the Šidák correction).
const CHI2_TESTS: usize = 142;
/// Non-delta samples per chi-square test.
const CHI2_SAMPLES: usize = 1_000_000;

/// Chi-square test of `sample()`'s non-delta directions against `pdf()` over the sphere
/// (64 bins in cos θ × 128 in φ, equal solid angle), and the normalisation test:
/// `P = ∫ pdf dω` must equal the probability that `sample()` returns a non-delta direction.
///
/// The chi-square test sees only non-delta samples (a draw that fails or hits a delta lobe
/// is redrawn), so they are tested against the conditional density `pdf / P`; the mass `P`
/// is tested on its own: the redraw count gives a (negative-binomial) estimate of it, whose
/// standard error is `P sqrt((1 - P) / N)`; tolerance 4 standard errors plus 1e-4 (the
/// quadrature error bound of `integrate_over_sphere` is 1e-6).
fn check_sampling(name: &str, m: &Material, wo: Vec3, seed: u64) {
    let uv = Vec2::new(0.3, 0.7);
    let pdf = |w: Vec3| f64::from(m.pdf(uv, wo, w));
    let integral = integrate_over_sphere(pdf, 16);
    assert!(integral > 0.0, "{name}, wo = {wo}: pdf vanishes");
    assert!(integral <= 1.0 + 1e-4, "{name}, wo = {wo}: ∫pdf = {integral} > 1");

    let mut redraw = seeded(seed ^ 0x5eed_5eed);
    let mut draws = 0_usize;
    let result = ChiSquareTest::sphere(64, 128).run(
        CHI2_SAMPLES,
        seed,
        |mut u, mut u_lobe| loop {
            draws += 1;
            match m.sample(uv, wo, u_lobe, u) {
                Some(s) if !s.delta => return Some(s.wi),
                _ if draws > 1000 * CHI2_SAMPLES => return None,
                _ => (u, u_lobe) = (redraw.next_vec2(), redraw.next_f32()),
            }
        },
        |w| pdf(w) / integral,
    );
    assert!(
        result.passes_sidak(SIGNIFICANCE, CHI2_TESTS),
        "{name}, wo = {wo}: {result}"
    );

    let p_smooth = CHI2_SAMPLES as f64 / draws as f64;
    let tol = 4.0 * p_smooth * ((1.0 - p_smooth) / CHI2_SAMPLES as f64).sqrt() + 1e-4;
    assert!(
        (integral - p_smooth).abs() <= tol,
        "{name}, wo = {wo}: ∫pdf = {integral:.5} but P(non-delta sample) = {p_smooth:.5} (tol {tol:.1e})"
    );
}

/// `sample().pdf == pdf(sample().wi)` and `sample().weight == eval(wi) / pdf(wi)` for
/// non-delta samples; finite values everywhere.
fn check_consistency(name: &str, m: &Material, wo: Vec3, seed: u64) {
    let mut rng = seeded(seed);
    let uv = Vec2::new(0.3, 0.7);
    let mut checked = 0;
    for _ in 0..20_000 {
        let Some(s) = m.sample(uv, wo, rng.next_f32(), rng.next_vec2()) else {
            continue;
        };
        assert!(s.wi.is_finite() && s.weight.is_finite() && s.pdf.is_finite() && s.pdf > 0.0);
        assert!((s.wi.length() - 1.0).abs() < 1e-4, "{name}: |wi| = {}", s.wi.length());
        if s.delta {
            continue;
        }
        checked += 1;
        let pdf = m.pdf(uv, wo, s.wi);
        let eval = m.eval(uv, wo, s.wi);
        assert!(
            (pdf - s.pdf).abs() <= 1e-3 * s.pdf,
            "{name}, wo = {wo}, wi = {}: sample pdf {} vs pdf() {pdf}",
            s.wi,
            s.pdf
        );
        let expected = eval / pdf;
        assert!(
            (expected - s.weight).abs().max_element() <= 1e-3 * expected.max_element().max(1e-3),
            "{name}, wo = {wo}, wi = {}: weight {} vs eval/pdf {expected}",
            s.wi,
            s.weight
        );
    }
    assert!(checked > 0 || !m.has_smooth_component(), "{name}: no smooth samples");
}

// ---------------------------------------------------------------------------------------------
// Materials under test
// ---------------------------------------------------------------------------------------------

fn white() -> Texture {
    Texture::Constant(Rgb::ONE)
}

fn material(bsdf: Bsdf, two_sided: bool) -> Material {
    Material {
        bsdf,
        two_sided,
        opacity: None,
        shading: None,
    }
}

fn diffuse(albedo: f32) -> Material {
    material(
        Bsdf::Diffuse(Diffuse {
            reflectance: Texture::Constant(Rgb::splat(albedo)),
        }),
        true,
    )
}

fn rough_conductor(kind: MicrofacetKind, alpha_u: f32, alpha_v: f32, metal: &str) -> Material {
    let (eta, k) = conductor_ior(metal).unwrap();
    material(
        Bsdf::Conductor(Conductor {
            distribution: Some(Microfacet { kind, alpha_u, alpha_v }),
            eta,
            k,
            specular_reflectance: white(),
        }),
        true,
    )
}

fn plastic(diffuse: f32, nonlinear: bool) -> Material {
    material(
        Bsdf::Plastic(Plastic::new(None, 1.49, Texture::Constant(Rgb::new(diffuse, 0.8 * diffuse, 0.5 * diffuse)), white(), nonlinear)),
        false,
    )
}

fn rough_plastic(kind: MicrofacetKind, alpha: f32, diffuse: f32) -> Material {
    material(
        Bsdf::Plastic(Plastic::new(Some(Microfacet { kind, alpha_u: alpha, alpha_v: alpha }), 1.49, Texture::Constant(Rgb::splat(diffuse)), white(), false)),
        false,
    )
}

fn dielectric(eta: f32) -> Material {
    material(
        Bsdf::Dielectric(Dielectric {
            distribution: None,
            eta,
            specular_reflectance: white(),
            specular_transmittance: white(),
        }),
        false,
    )
}

fn thin_dielectric(eta: f32) -> Material {
    material(
        Bsdf::ThinDielectric(ThinDielectric {
            eta,
            specular_reflectance: white(),
            specular_transmittance: white(),
        }),
        false,
    )
}

fn rough_dielectric(kind: MicrofacetKind, alpha_u: f32, alpha_v: f32, eta: f32) -> Material {
    material(
        Bsdf::Dielectric(Dielectric {
            distribution: Some(Microfacet { kind, alpha_u, alpha_v }),
            eta,
            specular_reflectance: white(),
            specular_transmittance: white(),
        }),
        false,
    )
}

/// `blendbsdf` of two materials with a constant weight (of `second`).
fn blend(weight: f32, first: Material, second: Material) -> Material {
    material(
        Bsdf::Blend(Blend {
            weight: Texture::Constant(Rgb::splat(weight)),
            first: Box::new(first),
            second: Box::new(second),
        }),
        false,
    )
}

/// The blends under test: smooth + smooth (one-sided), delta-and-smooth + transmissive.
fn blends() -> Vec<(String, Material)> {
    let mut one_sided_diffuse = diffuse(0.8);
    one_sided_diffuse.two_sided = false;
    vec![
        ("blend diffuse/roughconductor".into(), blend(0.3, one_sided_diffuse, rough_conductor(MicrofacetKind::Ggx, 0.2, 0.2, "Au"))),
        ("blend plastic/roughdielectric".into(), blend(0.6, plastic(0.5, false), rough_dielectric(MicrofacetKind::Beckmann, 0.3, 0.3, 1.5))),
    ]
}

/// A `principled` material: base colour (0.8, 0.5, 0.3), roughness 0.5, η = 1.5 and every
/// other parameter at Mitsuba's default, then `edit`; two-sided unless it transmits.
fn principled(edit: impl FnOnce(&mut Principled)) -> Material {
    let c = |v: f32| Texture::Constant(Rgb::splat(v));
    let mut p = Principled {
        base_color: Texture::Constant(Rgb::new(0.8, 0.5, 0.3)),
        roughness: c(0.5),
        anisotropic: c(0.0),
        metallic: c(0.0),
        spec_trans: c(0.0),
        spec_tint: c(0.0),
        sheen: c(0.0),
        sheen_tint: c(0.0),
        flatness: c(0.0),
        clearcoat: c(0.0),
        clearcoat_gloss: c(0.0),
        eta: 1.5,
        sampling_rates: SamplingRates::default(),
    };
    edit(&mut p);
    let two_sided = !p.has_transmission();
    material(Bsdf::Principled(p), two_sided)
}

fn grey(v: f32) -> Texture {
    Texture::Constant(Rgb::splat(v))
}

/// `principled` without transmission: one setting per lobe (diffuse and retro-reflection,
/// metal, anisotropic tinted specular, clearcoat, sheen with the fake subsurface).
fn principled_reflective() -> Vec<(String, Material)> {
    vec![
        ("principled diffuse".into(), principled(|p| p.roughness = grey(0.7))),
        (
            "principled metallic".into(),
            principled(|p| {
                p.metallic = grey(1.0);
                p.roughness = grey(0.3);
            }),
        ),
        (
            "principled anisotropic".into(),
            principled(|p| {
                p.metallic = grey(0.5);
                p.anisotropic = grey(0.9);
                p.roughness = grey(0.4);
                p.spec_tint = grey(0.5);
            }),
        ),
        (
            "principled clearcoat".into(),
            principled(|p| {
                p.clearcoat = grey(1.0);
                p.clearcoat_gloss = grey(0.3);
                p.sampling_rates.clearcoat = 2.0;
            }),
        ),
        (
            "principled sheen".into(),
            principled(|p| {
                p.sheen = grey(1.0);
                p.sheen_tint = grey(0.5);
                p.flatness = grey(0.5);
                p.roughness = grey(0.9);
            }),
        ),
    ]
}

/// `principled` with transmission (inherently two-sided): nearly clear rough glass, and
/// every lobe at once with non-default sampling rates.
fn principled_transmissive() -> Vec<(String, Material)> {
    vec![
        (
            "principled glass".into(),
            principled(|p| {
                p.spec_trans = grey(0.95);
                p.roughness = grey(0.3);
            }),
        ),
        (
            "principled everything".into(),
            principled(|p| {
                p.roughness = grey(0.35);
                p.anisotropic = grey(0.5);
                p.metallic = grey(0.2);
                p.spec_trans = grey(0.4);
                p.spec_tint = grey(0.4);
                p.sheen = grey(0.3);
                p.sheen_tint = grey(0.2);
                p.flatness = grey(0.3);
                p.clearcoat = grey(0.6);
                p.clearcoat_gloss = grey(0.3);
                p.eta = 1.4;
                p.sampling_rates = SamplingRates { diffuse: 0.7, specular: 1.3, clearcoat: 0.5 };
            }),
        ),
    ]
}

/// A `principledthin` material (inherently two-sided): base colour (0.8, 0.5, 0.3),
/// roughness 0.5, η = 1.5 and every other parameter at Mitsuba's default, then `edit`.
fn principled_thin(edit: impl FnOnce(&mut PrincipledThin)) -> Material {
    let mut p = PrincipledThin {
        base_color: Texture::Constant(Rgb::new(0.8, 0.5, 0.3)),
        roughness: grey(0.5),
        anisotropic: grey(0.0),
        spec_trans: grey(0.0),
        spec_tint: grey(0.0),
        sheen: grey(0.0),
        sheen_tint: grey(0.0),
        flatness: grey(0.0),
        diff_trans: grey(0.0),
        eta: grey(1.5),
        sampling_rates: ThinSamplingRates::default(),
    };
    edit(&mut p);
    material(Bsdf::PrincipledThin(p), false)
}

/// `principledthin` settings: a leaf (diffuse transmission, sheen, a little specular sheet)
/// and a rough anisotropic pane with non-default sampling rates.
fn principled_thin_materials() -> Vec<(String, Material)> {
    vec![
        (
            "principledthin leaf".into(),
            principled_thin(|p| {
                p.roughness = grey(0.6);
                p.spec_trans = grey(0.3);
                p.spec_tint = grey(0.5);
                p.diff_trans = grey(1.2);
                p.sheen = grey(0.6);
                p.flatness = grey(0.4);
            }),
        ),
        (
            "principledthin pane".into(),
            principled_thin(|p| {
                p.roughness = grey(0.35);
                p.anisotropic = grey(0.5);
                p.spec_trans = grey(0.9);
                p.diff_trans = grey(0.4);
                p.eta = grey(1.33);
                p.sampling_rates = ThinSamplingRates {
                    specular_reflection: 0.5,
                    specular_transmission: 2.0,
                    diffuse_reflection: 1.5,
                    diffuse_transmission: 0.7,
                };
            }),
        ),
    ]
}

/// The roughness settings of the microfacet tests (incl. anisotropic ones).
const ROUGHNESS: [(f32, f32); 4] = [(0.1, 0.1), (0.3, 0.3), (0.7, 0.7), (0.1, 0.4)];

/// Every material with a non-delta component, with a label; `true` when it is two-sided.
fn smooth_materials() -> Vec<(String, Material)> {
    let mut out = vec![("diffuse".to_string(), diffuse(0.7))];
    for kind in [MicrofacetKind::Ggx, MicrofacetKind::Beckmann] {
        for (au, av) in ROUGHNESS {
            out.push((
                format!("roughconductor {kind:?} {au}/{av}"),
                rough_conductor(kind, au, av, "Au"),
            ));
        }
    }
    out.push(("plastic".into(), plastic(0.6, false)));
    out.push(("plastic nonlinear".into(), plastic(0.9, true)));
    for kind in [MicrofacetKind::Ggx, MicrofacetKind::Beckmann] {
        out.push((format!("roughplastic {kind:?}"), rough_plastic(kind, 0.3, 0.5)));
    }
    out.extend(principled_reflective());
    out.push(("normalmap roughconductor".into(), normal_mapped(rough_conductor(MicrofacetKind::Ggx, 0.05, 0.4, "Au"), TILT, true)));
    out.push(("twosided normalmap diffuse".into(), inside_two_sided(normal_mapped(diffuse(0.7), TILT, true))));
    out
}

/// A normal map's colour for a normal tilted by 26° (x and y components).
const TILT: Rgb = Rgb::new(0.7, 0.4, 0.9);

/// `m` under a constant normal map of colour `c` (Mitsuba's `normalmap` with its defaults,
/// the shadowing term switched by `shadowing`).
fn normal_mapped(m: Material, c: Rgb, shadowing: bool) -> Material {
    let map = ShadingMap::NormalMap(Texture::Constant(c));
    Material { shading: Some(Perturbation { map, flip_invalid_normals: true, shadowing, inside_two_sided: false }), ..m }
}

/// A normal-mapped two-sided material as `twosided(normalmap(X))` (`m`'s map inside).
fn inside_two_sided(mut m: Material) -> Material {
    m.two_sided = true;
    if let Some(p) = &mut m.shading {
        p.inside_two_sided = true;
    }
    m
}

// ---------------------------------------------------------------------------------------------
// Sampling tests
// ---------------------------------------------------------------------------------------------

#[test]
fn chi2_diffuse() {
    let m = diffuse(0.7);
    for (i, wo) in front_directions().into_iter().enumerate() {
        check_sampling("diffuse", &m, wo, 10 + i as u64);
    }
    // Two-sided: from below, the lobe is mirrored into the lower hemisphere.
    check_sampling("diffuse (below)", &m, flip(dir(45.0, 0.9)), 13);
}

#[test]
fn chi2_rough_conductor_ggx() {
    for (j, (au, av)) in ROUGHNESS.into_iter().enumerate() {
        let m = rough_conductor(MicrofacetKind::Ggx, au, av, "Cu");
        for (i, wo) in front_directions().into_iter().enumerate() {
            check_sampling(&format!("GGX {au}/{av}"), &m, wo, 100 + 10 * j as u64 + i as u64);
        }
    }
    let m = rough_conductor(MicrofacetKind::Ggx, 0.3, 0.3, "Cu");
    check_sampling("GGX 0.3 (below)", &m, flip(dir(45.0, 0.9)), 150);
}

#[test]
fn chi2_rough_conductor_beckmann() {
    for (j, (au, av)) in ROUGHNESS.into_iter().enumerate() {
        let m = rough_conductor(MicrofacetKind::Beckmann, au, av, "Al");
        for (i, wo) in front_directions().into_iter().enumerate() {
            check_sampling(&format!("Beckmann {au}/{av}"), &m, wo, 200 + 10 * j as u64 + i as u64);
        }
    }
    let m = rough_conductor(MicrofacetKind::Beckmann, 0.3, 0.3, "Al");
    check_sampling("Beckmann 0.3 (below)", &m, flip(dir(45.0, 0.9)), 250);
}

/// Strongly anisotropic roughness (the issue's `alpha_u` 0.05 / `alpha_v` 0.4, and the
/// transposed kind), both distributions.
const ANISOTROPIC: [(f32, f32); 2] = [(0.05, 0.4), (0.5, 0.08)];

#[test]
fn chi2_rough_conductor_anisotropic() {
    for (k, kind) in [MicrofacetKind::Ggx, MicrofacetKind::Beckmann].into_iter().enumerate() {
        for (j, (au, av)) in ANISOTROPIC.into_iter().enumerate() {
            let m = rough_conductor(kind, au, av, "Cu");
            for (i, wo) in front_directions().into_iter().enumerate() {
                let seed = 2600 + 100 * k as u64 + 10 * j as u64 + i as u64;
                check_sampling(&format!("{kind:?} {au}/{av}"), &m, wo, seed);
            }
        }
    }
}

/// White furnace for anisotropic lobes: the directional albedo of a perfect rough mirror by
/// quadrature of `eval` equals the mean sample weight (4 standard errors plus the quadrature
/// bound), and stays at most 1.
#[test]
fn anisotropic_furnace() {
    for kind in [MicrofacetKind::Ggx, MicrofacetKind::Beckmann] {
        for (au, av) in ANISOTROPIC {
            let m = rough_conductor(kind, au, av, "none");
            for (j, wo) in front_directions().into_iter().enumerate() {
                let uv = Vec2::new(0.3, 0.7);
                let quadrature = integrate_over_sphere(|w| f64::from(m.eval(uv, wo, w).x), 16);
                let (a, se) = albedo(&m, wo, 200_000, 9100 + j as u64, weight);
                let (a, se) = (f64::from(a.x), f64::from(se.x));
                assert!(
                    (a - quadrature).abs() <= 4.0 * se + 1e-4,
                    "{kind:?} {au}/{av}, wo = {wo}: sampled albedo {a} ± {se}, quadrature {quadrature}"
                );
                assert!(quadrature <= 1.0 + 1e-4, "{kind:?} {au}/{av}, wo = {wo}: albedo {quadrature} > 1");
            }
        }
    }
}

/// The anisotropy has an orientation: `alpha_u` acts along the frame's first tangent (local
/// x), so turning both directions by 90° about the normal swaps the roles of the roughnesses.
#[test]
fn alpha_u_acts_along_the_first_tangent() {
    let quarter = |v: Vec3| Vec3::new(-v.y, v.x, v.z);
    let uv = Vec2::new(0.3, 0.7);
    for kind in [MicrofacetKind::Ggx, MicrofacetKind::Beckmann] {
        let (a, b) = (rough_conductor(kind, 0.05, 0.4, "Cu"), rough_conductor(kind, 0.4, 0.05, "Cu"));
        let (wo, wi) = (dir(40.0, 0.3), dir(50.0, 3.0));
        let (fa, fb) = (a.eval(uv, quarter(wo), quarter(wi)), b.eval(uv, wo, wi));
        assert!((fa - fb).abs().max_element() <= 1e-5 * fb.max_element(), "{kind:?}: {fa} vs {fb}");
        assert!((a.pdf(uv, quarter(wo), quarter(wi)) - b.pdf(uv, wo, wi)).abs() <= 1e-5 * b.pdf(uv, wo, wi));
        // ... and the lobe is elongated across the smooth direction: a highlight displaced
        // along y (alpha_v = 0.4) is much brighter than the same displacement along x.
        let (along_x, along_y) = (a.eval(uv, dir(30.0, 0.0), dir(40.0, std::f32::consts::PI)), a.eval(uv, dir(30.0, 0.0), dir(30.0, 2.97)));
        assert!(along_y.x > 10.0 * along_x.x, "{kind:?}: {along_x} vs {along_y}");
    }
}

#[test]
fn chi2_normal_mapped() {
    let cases = [
        ("normalmap roughconductor", normal_mapped(rough_conductor(MicrofacetKind::Ggx, 0.05, 0.4, "Cu"), TILT, true)),
        ("normalmap diffuse", normal_mapped(diffuse(0.8), TILT, true)),
    ];
    for (j, (name, m)) in cases.iter().enumerate() {
        for (i, wo) in front_directions().into_iter().enumerate() {
            check_sampling(name, m, wo, 2900 + 10 * j as u64 + i as u64);
        }
    }
}

/// Direction pairs over both hemispheres.
fn direction_pairs() -> Vec<(Vec3, Vec3)> {
    let mut rng = seeded(31);
    let sphere = |u: Vec2| {
        let z = 1.0 - 2.0 * u.x;
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * (6.283_185 * u.y).cos(), r * (6.283_185 * u.y).sin(), z)
    };
    (0..2000).map(|_| (sphere(rng.next_vec2()), sphere(rng.next_vec2()))).collect()
}

#[test]
fn a_flat_normal_map_gives_the_unperturbed_bsdf_exactly() {
    let uv = Vec2::new(0.3, 0.7);
    let flat = Rgb::new(0.5, 0.5, 1.0);
    for (name, m) in smooth_materials().into_iter().filter(|(_, m)| m.shading.is_none()).chain([("dielectric".to_string(), dielectric(1.5))]) {
        for two_sided_inside in [false, true] {
            let mapped = normal_mapped(m.clone(), flat, true);
            let mapped = if two_sided_inside { inside_two_sided(mapped) } else { mapped };
            let base = if two_sided_inside { Material { two_sided: true, ..m.clone() } } else { m.clone() };
            for (wo, wi) in direction_pairs() {
                assert_eq!(mapped.eval(uv, wo, wi), base.eval(uv, wo, wi), "{name}: {wo} {wi}");
                assert_eq!(mapped.pdf(uv, wo, wi), base.pdf(uv, wo, wi), "{name}: {wo} {wi}");
            }
            let mut rng = seeded(5);
            for (wo, _) in direction_pairs().into_iter().take(500) {
                let (ul, u) = (rng.next_f32(), rng.next_vec2());
                let (a, b) = (mapped.sample(uv, wo, ul, u), base.sample(uv, wo, ul, u));
                assert_eq!(a.map(|s| (s.wi, s.weight, s.pdf)), b.map(|s| (s.wi, s.weight, s.pdf)), "{name}: {wo}");
            }
        }
    }
}

#[test]
fn a_tilted_normal_map_is_the_bsdf_in_the_tilted_frame() {
    let uv = Vec2::new(0.3, 0.7);
    let n = (TILT * 2.0 - Rgb::ONE).normalize();
    // The tilted frame: the unperturbed tangent x made orthogonal to n.
    let s = (Vec3::X - n * n.x).normalize();
    let frame = Frame { s, t: n.cross(s), n };
    for (name, m) in [("roughconductor", rough_conductor(MicrofacetKind::Ggx, 0.05, 0.4, "Cu")), ("roughplastic", rough_plastic(MicrofacetKind::Beckmann, 0.3, 0.5))] {
        let mapped = normal_mapped(m.clone(), TILT, false);
        let (mut compared, mut rejected) = (0, 0);
        for (wo, wi) in direction_pairs() {
            // Viewers the map faces (no flip); lights on the same side of both frames.
            if wo.z <= 0.0 || wo.dot(n) <= 0.0 {
                continue;
            }
            let (wo_p, wi_p) = (frame.to_local(wo), frame.to_local(wi));
            let (ours, expected) = (mapped.eval(uv, wo, wi), m.eval(uv, wo_p, wi_p));
            if wi.z * wi_p.z > 0.0 {
                assert!((ours - expected).abs().max_element() <= 1e-5 * expected.max_element().max(1e-3), "{name}: {ours} vs {expected}");
                let (p, q) = (mapped.pdf(uv, wo, wi), m.pdf(uv, wo_p, wi_p));
                assert!((p - q).abs() <= 1e-5 * q.max(1e-3), "{name}: pdf {p} vs {q}");
                compared += 1;
            } else {
                assert_eq!(ours, Rgb::ZERO, "{name}: a light below one of the two surfaces");
                rejected += usize::from(expected != Rgb::ZERO);
            }
        }
        assert!(compared > 100 && rejected > 0, "{name}: {compared} compared, {rejected} rejected");
    }
}

/// `twosided(normalmap(X))` sees the map mirrored on the back; `normalmap(twosided(X))` does
/// not (the back side sees the same tilted normal, from behind).
#[test]
fn two_sided_order_of_a_normal_map() {
    let uv = Vec2::new(0.3, 0.7);
    let inner = inside_two_sided(normal_mapped(diffuse(0.8), TILT, true));
    let outer = normal_mapped(diffuse(0.8), TILT, true);
    let outer = Material { two_sided: true, ..outer };
    let mut differ = 0;
    for (wo, wi) in direction_pairs() {
        assert_eq!(inner.eval(uv, flip(wo), flip(wi)), inner.eval(uv, wo, wi));
        differ += usize::from(outer.eval(uv, flip(wo), flip(wi)) != outer.eval(uv, wo, wi));
    }
    assert!(differ > 100, "{differ}");
}

#[test]
fn chi2_plastic_diffuse_part() {
    for (name, m) in [
        ("plastic", plastic(0.6, false)),
        ("plastic nonlinear", plastic(0.9, true)),
    ] {
        for (i, wo) in front_directions().into_iter().enumerate() {
            check_sampling(name, &m, wo, 300 + i as u64);
        }
    }
}

#[test]
fn chi2_rough_plastic() {
    for kind in [MicrofacetKind::Ggx, MicrofacetKind::Beckmann] {
        for alpha in [0.1_f32, 0.4] {
            let m = rough_plastic(kind, alpha, 0.5);
            for (i, wo) in front_directions().into_iter().enumerate() {
                check_sampling(&format!("roughplastic {kind:?} {alpha}"), &m, wo, 400 + i as u64);
            }
        }
    }
}

#[test]
fn chi2_rough_dielectric() {
    // Outside and inside (wo.z < 0), index above and below one (total internal reflection).
    let mut seed = 600;
    for kind in [MicrofacetKind::Ggx, MicrofacetKind::Beckmann] {
        for (alpha, eta) in [(0.1_f32, 1.5_f32), (0.5, 1.5), (0.3, 1.0 / 1.33)] {
            let m = rough_dielectric(kind, alpha, alpha, eta);
            let name = format!("roughdielectric {kind:?} {alpha} eta {eta}");
            for wo in front_directions() {
                check_sampling(&name, &m, wo, seed);
                seed += 1;
            }
            for wo in [flip(dir(30.0, 0.4)), flip(dir(70.0, 2.0))] {
                check_sampling(&format!("{name} (inside)"), &m, wo, seed);
                seed += 1;
            }
        }
    }
    // Anisotropic.
    let m = rough_dielectric(MicrofacetKind::Ggx, 0.1, 0.4, 1.5);
    check_sampling("roughdielectric GGX 0.1/0.4", &m, dir(45.0, 0.9), 690);
    check_sampling("roughdielectric GGX 0.1/0.4 (inside)", &m, flip(dir(45.0, 0.9)), 691);
}

#[test]
fn chi2_blend() {
    for (i, (name, m)) in blends().into_iter().enumerate() {
        check_sampling(&name, &m, dir(45.0, 0.9), 700 + i as u64);
        check_sampling(&name, &m, dir(80.0, 2.0), 710 + i as u64);
    }
    // From behind only the rough dielectric's inside is seen (the plastic is one-sided).
    let (name, m) = blends().remove(1);
    check_sampling(&format!("{name} (behind)"), &m, flip(dir(45.0, 0.9)), 720);
}

/// Every transmissive or blended material with a non-delta component.
fn transmissive_and_blended() -> Vec<(String, Material)> {
    let mut out = blends();
    for kind in [MicrofacetKind::Ggx, MicrofacetKind::Beckmann] {
        for (au, av) in ROUGHNESS {
            out.push((format!("roughdielectric {kind:?} {au}/{av}"), rough_dielectric(kind, au, av, 1.5)));
        }
        out.push((format!("roughdielectric {kind:?} eta < 1"), rough_dielectric(kind, 0.3, 0.3, 0.75)));
    }
    out
}

#[test]
fn rough_dielectric_and_blend_consistency() {
    for (i, (name, m)) in transmissive_and_blended().into_iter().enumerate() {
        for (j, wo) in front_directions().into_iter().enumerate() {
            check_consistency(&name, &m, wo, 9000 + 10 * i as u64 + j as u64);
            check_consistency(&format!("{name} (inside)"), &m, flip(wo), 9500 + 10 * i as u64 + j as u64);
        }
    }
}

#[test]
fn blend_sidedness_and_flags() {
    let (wo, wi) = (dir(30.0, 0.2), dir(50.0, 2.0));
    let mut one_sided = diffuse(0.8);
    one_sided.two_sided = false;
    let conductor = rough_conductor(MicrofacetKind::Ggx, 0.3, 0.3, "Au");
    // Weight 0 is the first, 1 the second.
    for (w, expected) in [(0.0, &one_sided), (1.0, &conductor)] {
        let b = blend(w, one_sided.clone(), conductor.clone());
        assert_eq!(b.eval(Vec2::ZERO, wo, wi), expected.eval(Vec2::ZERO, wo, wi));
        assert_eq!(b.pdf(Vec2::ZERO, wo, wi), expected.pdf(Vec2::ZERO, wo, wi));
    }
    // From behind, a one-sided nested material is black and a two-sided one is not; a
    // two-sided blend mirrors both.
    let b = blend(0.5, one_sided.clone(), conductor.clone());
    assert_eq!(b.eval(Vec2::ZERO, flip(wo), flip(wi)), conductor.eval(Vec2::ZERO, flip(wo), flip(wi)) * 0.5);
    let mut two = b.clone();
    two.two_sided = true;
    assert_eq!(two.eval(Vec2::ZERO, flip(wo), flip(wi)), b.eval(Vec2::ZERO, wo, wi));
    let mut behind_black = blend(0.5, one_sided.clone(), {
        let mut c = conductor.clone();
        c.two_sided = false;
        c
    });
    assert!(behind_black.sample(Vec2::ZERO, flip(wo), 0.3, Vec2::new(0.4, 0.6)).is_none());
    behind_black.two_sided = true;
    assert!(behind_black.sample(Vec2::ZERO, flip(wo), 0.3, Vec2::new(0.4, 0.6)).is_some());
    // Flags are the union of the nested ones.
    assert!(b.has_smooth_component() && !b.has_transmission());
    let glassy = blend(0.5, dielectric(1.5), thin_dielectric(1.5));
    assert!(!glassy.has_smooth_component() && glassy.has_transmission());
    let r = rough_dielectric(MicrofacetKind::Ggx, 0.2, 0.2, 1.5);
    assert!(r.has_smooth_component() && r.has_transmission());
}

#[test]
fn chi2_principled_reflective() {
    for (k, (name, m)) in principled_reflective().into_iter().enumerate() {
        for (i, wo) in front_directions().into_iter().enumerate() {
            check_sampling(&name, &m, wo, 500 + 10 * k as u64 + i as u64);
        }
    }
}

/// The whole mixture, viewer outside and inside: reflection and transmission both integrate
/// into `∫ pdf = 1` (no delta lobes), less what the sampler loses below the horizon.
#[test]
fn chi2_principled_transmissive() {
    for (k, (name, m)) in principled_transmissive().into_iter().enumerate() {
        for (i, wo) in front_directions().into_iter().enumerate() {
            check_sampling(&name, &m, wo, 600 + 10 * k as u64 + i as u64);
            check_sampling(&format!("{name} (inside)"), &m, flip(wo), 650 + 10 * k as u64 + i as u64);
        }
    }
}

/// The thin sheet from both faces: reflection, specular and diffuse transmission together.
#[test]
fn chi2_principled_thin() {
    for (k, (name, m)) in principled_thin_materials().into_iter().enumerate() {
        for (i, wo) in front_directions().into_iter().enumerate() {
            check_sampling(&name, &m, wo, 700 + 10 * k as u64 + i as u64);
            check_sampling(&format!("{name} (behind)"), &m, flip(wo), 750 + 10 * k as u64 + i as u64);
        }
    }
}

#[test]
fn principled_thin_consistency_and_symmetry() {
    let uv = Vec2::new(0.3, 0.7);
    for (k, (name, m)) in principled_thin_materials().into_iter().enumerate() {
        assert!(m.has_smooth_component() && m.has_transmission(), "{name}");
        for (j, wo) in front_directions().into_iter().enumerate() {
            check_consistency(&name, &m, wo, 9200 + 10 * k as u64 + j as u64);
            check_consistency(&format!("{name} (behind)"), &m, flip(wo), 9300 + 10 * k as u64 + j as u64);
            // The same response from the other face: f(-wo, -wi) = f(wo, wi).
            for wi in [dir(20.0, 1.0), flip(dir(50.0, 4.0))] {
                assert_eq!(m.eval(uv, wo, wi), m.eval(uv, -wo, -wi), "{name}");
                assert_eq!(m.pdf(uv, wo, wi), m.pdf(uv, -wo, -wi), "{name}");
            }
        }
    }
}

#[test]
fn principled_transmissive_consistency() {
    for (k, (name, m)) in principled_transmissive().into_iter().enumerate() {
        assert!(m.has_smooth_component() && m.has_transmission(), "{name}");
        for (j, wo) in front_directions().into_iter().enumerate() {
            check_consistency(&name, &m, wo, 9000 + 10 * k as u64 + j as u64);
            check_consistency(&format!("{name} (inside)"), &m, flip(wo), 9500 + 10 * k as u64 + j as u64);
        }
    }
}

#[test]
fn sample_pdf_eval_consistency() {
    for (i, (name, m)) in smooth_materials().into_iter().enumerate() {
        for (j, wo) in front_directions().into_iter().enumerate() {
            check_consistency(&name, &m, wo, 1000 + 10 * i as u64 + j as u64);
            if m.two_sided {
                check_consistency(
                    &format!("{name} (below)"),
                    &m,
                    flip(wo),
                    5000 + 10 * i as u64 + j as u64,
                );
            }
        }
    }
}

#[test]
fn one_sided_materials_are_black_from_behind() {
    for (name, mut m) in smooth_materials() {
        m.two_sided = false;
        let wo = flip(dir(30.0, 0.2));
        let mut rng = seeded(7);
        for _ in 0..100 {
            assert!(
                m.sample(Vec2::ZERO, wo, rng.next_f32(), rng.next_vec2()).is_none(),
                "{name}"
            );
        }
        assert_eq!(m.eval(Vec2::ZERO, wo, flip(dir(20.0, 1.0))), Rgb::ZERO, "{name}");
        assert_eq!(m.eval(Vec2::ZERO, wo, dir(20.0, 1.0)), Rgb::ZERO, "{name}");
        assert_eq!(m.pdf(Vec2::ZERO, wo, flip(dir(20.0, 1.0))), 0.0, "{name}");
    }
}

#[test]
fn component_flags() {
    let (eta, k) = conductor_ior("Ag").unwrap();
    let conductor = material(
        Bsdf::Conductor(Conductor {
            distribution: None,
            eta,
            k,
            specular_reflectance: white(),
        }),
        false,
    );
    assert!(!conductor.has_smooth_component() && !conductor.has_transmission());
    assert!(!dielectric(1.5).has_smooth_component() && dielectric(1.5).has_transmission());
    assert!(!thin_dielectric(1.5).has_smooth_component() && thin_dielectric(1.5).has_transmission());
    for (name, m) in smooth_materials() {
        assert!(m.has_smooth_component() && !m.has_transmission(), "{name}");
    }
    // Delta-only materials have nothing to evaluate.
    let (wo, wi) = (dir(30.0, 0.0), dir(30.0, std::f32::consts::PI));
    for m in [&conductor, &dielectric(1.5), &thin_dielectric(1.5)] {
        assert_eq!(m.eval(Vec2::ZERO, wo, wi), Rgb::ZERO);
        assert_eq!(m.pdf(Vec2::ZERO, wo, wi), 0.0);
    }
}

#[test]
fn no_nan_or_inf_anywhere() {
    let mut mats = smooth_materials();
    let (eta, k) = conductor_ior("Cu").unwrap();
    mats.push((
        "conductor".into(),
        material(
            Bsdf::Conductor(Conductor {
                distribution: None,
                eta,
                k,
                specular_reflectance: white(),
            }),
            true,
        ),
    ));
    mats.push(("dielectric".into(), dielectric(1.5)));
    mats.push(("thindielectric".into(), thin_dielectric(1.5)));
    mats.push(("dielectric eta 1".into(), dielectric(1.0)));
    mats.push(("dielectric eta 0".into(), dielectric(0.0)));
    mats.push((
        "roughconductor alpha 0".into(),
        rough_conductor(MicrofacetKind::Ggx, 0.0, 0.0, "Au"),
    ));
    mats.push((
        "roughplastic alpha 0".into(),
        rough_plastic(MicrofacetKind::Beckmann, 0.0, 1.0),
    ));
    mats.push((
        "roughplastic alpha 3".into(),
        rough_plastic(MicrofacetKind::Ggx, 3.0, 1.0),
    ));
    let extreme = |name: &str, edit: fn(&mut Principled)| (name.to_string(), principled(edit));
    mats.extend(principled_transmissive());
    mats.push(extreme("principled roughness 0", |p| p.roughness = grey(0.0)));
    mats.push(extreme("principled glass roughness 0 eta 1.001", |p| {
        p.roughness = grey(0.0);
        p.spec_trans = grey(1.0);
        p.eta = 1.001;
    }));
    mats.push(extreme("principled glass eta 0.6", |p| {
        p.spec_trans = grey(1.0);
        p.eta = 0.6;
    }));
    mats.push(extreme("principled out of range", |p| {
        p.anisotropic = grey(5.0);
        p.metallic = grey(-1.0);
        p.clearcoat = grey(f32::NAN);
        p.clearcoat_gloss = grey(1.0);
        p.spec_trans = grey(2.0);
        p.base_color = Texture::Constant(Rgb::new(-1.0, f32::INFINITY, 0.5));
    }));
    mats.push(extreme("principled zero sampling rates", |p| {
        p.metallic = grey(1.0);
        p.sampling_rates = SamplingRates { diffuse: 0.0, specular: 0.0, clearcoat: 0.0 };
    }));
    mats.push(extreme("principled eta 0", |p| p.eta = 0.0));
    mats.extend(principled_thin_materials());
    let thin = |name: &str, edit: fn(&mut PrincipledThin)| (name.to_string(), principled_thin(edit));
    mats.push(thin("principledthin eta 0", |p| p.eta = grey(0.0)));
    mats.push(thin("principledthin eta 0.3 roughness 0", |p| {
        p.eta = grey(0.3);
        p.roughness = grey(0.0);
        p.spec_trans = grey(1.0);
    }));
    mats.push(thin("principledthin out of range", |p| {
        p.diff_trans = grey(7.0);
        p.spec_trans = grey(f32::NAN);
        p.anisotropic = grey(-3.0);
        p.sampling_rates = ThinSamplingRates {
            specular_reflection: 0.0,
            specular_transmission: 0.0,
            diffuse_reflection: 0.0,
            diffuse_transmission: 0.0,
        };
    }));
    mats.extend(transmissive_and_blended());
    mats.push(("roughdielectric alpha 0".into(), rough_dielectric(MicrofacetKind::Beckmann, 0.0, 0.0, 1.5)));
    mats.push(("roughdielectric alpha 3".into(), rough_dielectric(MicrofacetKind::Ggx, 3.0, 3.0, 1.5)));
    mats.push(("roughdielectric eta 1".into(), rough_dielectric(MicrofacetKind::Ggx, 0.3, 0.3, 1.0)));
    mats.push(("roughdielectric eta 0".into(), rough_dielectric(MicrofacetKind::Ggx, 0.3, 0.3, 0.0)));
    mats.push(("blend weight NaN".into(), blend(f32::NAN, diffuse(0.5), dielectric(1.5))));
    let mut rng = seeded(99);
    let mut dirs = vec![
        Vec3::Z,
        -Vec3::Z,
        Vec3::X,
        Vec3::new(1.0, 0.0, 1e-7).normalize(),
        Vec3::new(0.6, 0.8, -1e-8),
    ];
    for _ in 0..200 {
        let z = 2.0 * rng.next_f32() - 1.0;
        let phi = 2.0 * std::f32::consts::PI * rng.next_f32();
        let s = (1.0 - z * z).max(0.0).sqrt();
        dirs.push(Vec3::new(s * phi.cos(), s * phi.sin(), z));
    }
    let us = [0.0_f32, 0.5, 0.999_999_9];
    for (name, m) in &mats {
        for &wo in &dirs {
            for &wi in dirs.iter().step_by(7) {
                let e = m.eval(Vec2::ZERO, wo, wi);
                let p = m.pdf(Vec2::ZERO, wo, wi);
                assert!(
                    e.is_finite() && e.min_element() >= 0.0,
                    "{name}: eval({wo}, {wi}) = {e}"
                );
                assert!(p.is_finite() && p >= 0.0, "{name}: pdf({wo}, {wi}) = {p}");
            }
            for &a in &us {
                for &b in &us {
                    for &c in &us {
                        if let Some(s) = m.sample(Vec2::ZERO, wo, a, Vec2::new(b, c)) {
                            assert!(
                                s.wi.is_finite() && s.weight.is_finite() && s.pdf.is_finite() && s.pdf > 0.0,
                                "{name}: sample({wo}) = {s:?}"
                            );
                        }
                    }
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Energy
// ---------------------------------------------------------------------------------------------

/// Monte Carlo albedo (mean sample weight per channel, 0 for failed samples) and its
/// standard error. `transform` may rescale a sample's weight first.
fn albedo(m: &Material, wo: Vec3, n: usize, seed: u64, transform: impl Fn(&BsdfSample) -> Rgb) -> (Rgb, Rgb) {
    let mut rng = seeded(seed);
    let (mut sum, mut sum2) = (glam::DVec3::ZERO, glam::DVec3::ZERO);
    for _ in 0..n {
        let w = m
            .sample(Vec2::new(0.3, 0.7), wo, rng.next_f32(), rng.next_vec2())
            .map_or(Rgb::ZERO, |s| transform(&s))
            .as_dvec3();
        sum += w;
        sum2 += w * w;
    }
    let mean = sum / n as f64;
    let var = (sum2 / n as f64 - mean * mean).max(glam::DVec3::ZERO);
    (mean.as_vec3(), (var / n as f64).as_vec3().map(f32::sqrt))
}

fn weight(s: &BsdfSample) -> Rgb {
    s.weight
}

/// Allowance for `plastic`, which (as Mitsuba's) takes the internal diffuse reflectance from
/// the Egan & Hilgeman fit: at η = 1.5 it is 0.08% above the value reciprocity demands
/// (0.5968 vs 0.5963), which makes a white plastic reflect up to 0.12% too much.
const PLASTIC_FIT_EXCESS: f32 = 2e-3;

#[test]
fn energy_bounded_with_unit_reflectance() {
    let mut mats: Vec<(String, Material, f32)> = Vec::new();
    for kind in [MicrofacetKind::Ggx, MicrofacetKind::Beckmann] {
        for (au, av) in ROUGHNESS {
            let m = rough_conductor(kind, au, av, "none");
            mats.push((format!("roughconductor none {kind:?} {au}/{av}"), m, 0.0));
        }
        for alpha in [0.1, 0.3, 0.5] {
            let m = rough_plastic(kind, alpha, 1.0);
            // Mitsuba's rough transmittance includes the interface's masking loss: no excess.
            mats.push((format!("roughplastic {kind:?} {alpha}"), m, 0.0));
        }
    }
    for nonlinear in [false, true] {
        let m = material(
            Bsdf::Plastic(Plastic::new(None, 1.5, white(), white(), nonlinear)),
            false,
        );
        mats.push((format!("plastic nonlinear={nonlinear}"), m, PLASTIC_FIT_EXCESS));
    }
    for (i, (name, m, allowance)) in mats.iter().enumerate() {
        for (j, wo) in front_directions().into_iter().enumerate() {
            let (a, se) = albedo(m, wo, 200_000, 7000 + 10 * i as u64 + j as u64, weight);
            assert!(
                (a - 4.0 * se).max_element() <= 1.0 + allowance,
                "{name}, wo = {wo}: albedo {a} (standard error {se}) exceeds 1"
            );
        }
    }
}

/// The `principled` settings whose albedo is bounded by 1 (the Disney model is not energy
/// conserving in general: its retro-reflection, sheen and clearcoat add to the other lobes):
/// white metal (Schlick `F` ≤ 1 over single-scattering GGX), smooth-diffuse white
/// (roughness 0 has no retro-reflection and `(1 - F_l/2)(1 - F_v/2) ≤ 1`) without a specular
/// lobe, and white glass from either side once the 1/η² radiance scaling of transmitted samples
/// is undone.
#[test]
fn principled_energy_bounded() {
    let undo = |s: &BsdfSample| s.weight * s.eta * s.eta;
    let mut mats = Vec::new();
    for roughness in [0.1, 0.4, 0.9] {
        mats.push((
            format!("white metal {roughness}"),
            principled(|p| {
                p.base_color = white();
                p.metallic = grey(1.0);
                p.roughness = grey(roughness);
                p.anisotropic = grey(0.6);
            }),
        ));
        mats.push((
            format!("white glass {roughness}"),
            principled(|p| {
                p.base_color = white();
                p.spec_trans = grey(1.0);
                p.roughness = grey(roughness);
            }),
        ));
    }
    mats.push((
        "white smooth diffuse".into(),
        principled(|p| {
            p.base_color = white();
            p.roughness = grey(0.0);
            p.eta = 1.0;
        }),
    ));
    for (i, (name, m)) in mats.iter().enumerate() {
        for (j, wo) in front_directions().into_iter().enumerate() {
            for w in [wo, flip(wo)] {
                if !m.has_transmission() && w.z < 0.0 {
                    continue;
                }
                let (a, se) = albedo(m, w, 200_000, 9700 + 10 * i as u64 + j as u64, undo);
                assert!(
                    (a - 4.0 * se).max_element() <= 1.0,
                    "{name}, wo = {w}: albedo {a} (standard error {se}) exceeds 1"
                );
                // Not black either: a grazing view of smooth diffuse still reflects half.
                assert!(a.min_element() > 0.3, "{name}, wo = {w}: albedo {a}");
            }
        }
    }
    // principledthin: a white pane whose transmission has the reflection's roughness (the
    // scale 0.65 η - 0.35 is 1 at η = 27/13), so that F + (1 - F) covers one GGX lobe, and a
    // white smooth-diffuse sheet transmitting half, (1 - t) f_d + t ≤ 1.
    let thin_mats = [
        (
            "white thin pane",
            principled_thin(|p| {
                p.base_color = white();
                p.spec_trans = grey(1.0);
                p.roughness = grey(0.4);
                p.eta = grey(27.0 / 13.0);
            }),
        ),
        (
            "white thin diffuse",
            principled_thin(|p| {
                p.base_color = white();
                p.roughness = grey(0.0);
                p.diff_trans = grey(1.0);
            }),
        ),
    ];
    for (i, (name, m)) in thin_mats.iter().enumerate() {
        for (j, wo) in front_directions().into_iter().enumerate() {
            for w in [wo, flip(wo)] {
                let (a, se) = albedo(m, w, 200_000, 9900 + 10 * i as u64 + j as u64, weight);
                assert!((a - 4.0 * se).max_element() <= 1.0, "{name}, wo = {w}: albedo {a} ± {se} exceeds 1");
                assert!(a.min_element() > 0.3, "{name}, wo = {w}: albedo {a}");
            }
        }
    }
    // Glass with spec_trans = 1 and index 1.5: the reflected share is small at normal
    // incidence and the transmitted share carries the radiance scaling 1/η².
    let glass = principled(|p| {
        p.base_color = white();
        p.spec_trans = grey(1.0);
        p.roughness = grey(0.2);
    });
    let (raw, _) = albedo(&glass, Vec3::Z, 100_000, 9800, weight);
    assert!(raw.x < 0.5, "radiance-mode albedo {raw}");
}

#[test]
fn energy_conserved() {
    // Diffuse with albedo 1 and the perfect mirror reflect everything.
    let (eta, k) = conductor_ior("none").unwrap();
    let mirror = material(
        Bsdf::Conductor(Conductor {
            distribution: None,
            eta,
            k,
            specular_reflectance: white(),
        }),
        false,
    );
    for (name, m) in [("diffuse", diffuse(1.0)), ("conductor none", mirror)] {
        for (j, wo) in front_directions().into_iter().enumerate() {
            let (a, se) = albedo(&m, wo, 100_000, 8000 + j as u64, weight);
            assert!(
                (a - Rgb::ONE).abs().max_element() <= 4.0 * se.max_element() + 1e-5,
                "{name}: {a} ± {se}"
            );
        }
    }
    // Thin dielectric: R' + T' = 1 from either side.
    let thin = thin_dielectric(1.5);
    for (j, wo) in front_directions().into_iter().enumerate() {
        for w in [wo, flip(wo)] {
            let (a, se) = albedo(&thin, w, 100_000, 8100 + j as u64, weight);
            assert!(
                (a - Rgb::ONE).abs().max_element() <= 4.0 * se.max_element() + 1e-5,
                "thin: {a} ± {se}"
            );
        }
    }
    // Smooth dielectric: R + T = 1 from outside and inside once the radiance scaling
    // eta_ti² = 1 / bs.eta² of refracted samples is undone; with it, the mean weight is
    // R + T / bs.eta² (so > 1 from inside, as radiance concentrates in the denser medium).
    let undo = |s: &BsdfSample| s.weight * s.eta * s.eta;
    for eta in [1.33_f32, 1.5, 2.4] {
        let glass = dielectric(eta);
        for (j, wo) in front_directions().into_iter().enumerate() {
            for w in [wo, flip(wo)] {
                let (a, se) = albedo(&glass, w, 100_000, 8200 + j as u64, undo);
                assert!(
                    (a - Rgb::ONE).abs().max_element() <= 4.0 * se.max_element() + 1e-5,
                    "glass {eta}, wo {w}: R + T = {a} ± {se}"
                );
                // And the raw radiance-mode weights: E[w] = R + (1 - R) eta_ti².
                let (raw, se) = albedo(&glass, w, 100_000, 8300 + j as u64, weight);
                let r = fresnel_reference(w.z, eta);
                let eta_ti = if w.z > 0.0 { 1.0 / eta } else { eta };
                let expected = r + (1.0 - r) * eta_ti * eta_ti;
                assert!(
                    (raw.x - expected).abs() <= 4.0 * se.x + 1e-4,
                    "glass {eta}, wo {w}: {raw} vs {expected}"
                );
            }
        }
    }
}

/// Mitsuba 3.9.1's directional albedo (mean sample weight, radiance mode, 2^22 samples) of
/// `roughdielectric` with int_ior 1.5 / ext_ior 1 at θo = 45° (outside) and 135° (inside),
/// φ = 0.9 rad: (distribution, alpha, θo, raw mean weight, its standard error, mean weight
/// with the radiance scaling undone, i.e. R + T, and its standard error). Made with
/// `sample()` in `llvm_ad_rgb`, as `tools/mitsuba-parity/generate.py` does.
const MITSUBA_ROUGH_GLASS_ALBEDO: [(MicrofacetKind, f32, f32, f64, f64, f64, f64); 12] = [
    (MicrofacetKind::Ggx, 0.1, 45.0, 0.47117, 0.00006, 0.99679, 0.00002),
    (MicrofacetKind::Ggx, 0.1, 135.0, 1.22233, 0.00024, 0.97034, 0.00006),
    (MicrofacetKind::Ggx, 0.3, 45.0, 0.45592, 0.00006, 0.97135, 0.00006),
    (MicrofacetKind::Ggx, 0.3, 135.0, 1.26801, 0.00033, 0.82325, 0.00013),
    (MicrofacetKind::Ggx, 0.7, 45.0, 0.40287, 0.00005, 0.87482, 0.00009),
    (MicrofacetKind::Ggx, 0.7, 135.0, 1.06610, 0.00040, 0.57888, 0.00018),
    (MicrofacetKind::Beckmann, 0.1, 45.0, 0.47277, 0.00006, 1.00000, 0.00000),
    (MicrofacetKind::Beckmann, 0.1, 135.0, 1.18891, 0.00022, 0.99544, 0.00002),
    (MicrofacetKind::Beckmann, 0.3, 45.0, 0.47133, 0.00006, 0.99517, 0.00003),
    (MicrofacetKind::Beckmann, 0.3, 135.0, 1.40676, 0.00030, 0.95565, 0.00008),
    (MicrofacetKind::Beckmann, 0.7, 45.0, 0.45122, 0.00006, 0.96673, 0.00008),
    (MicrofacetKind::Beckmann, 0.7, 135.0, 1.34394, 0.00040, 0.77096, 0.00016),
];

#[test]
fn rough_dielectric_furnace() {
    // A rough glass of unit multipliers scatters R + T <= 1 (once the radiance scaling of
    // refraction is undone): the single-scattering microfacet model loses the energy of
    // paths bouncing between microfacets, more for rougher surfaces and from inside, where
    // total internal reflection feeds such paths. The loss must be Mitsuba's: both the raw
    // radiance-mode weights and R + T agree with its albedo to four combined standard errors
    // (1e-5 absolute for rounding of the table). For Beckmann, Mitsuba's weights use the
    // rational fit of Smith's G1 (Walter et al. 2007, eq. 27, within 0.35%) where ours use the
    // exact form, so 0.35% of the value is allowed on top.
    let undo = |s: &BsdfSample| s.weight * s.eta * s.eta;
    for (i, &(kind, alpha, theta, raw_ref, raw_se, rt_ref, rt_se)) in MITSUBA_ROUGH_GLASS_ALBEDO.iter().enumerate() {
        let m = rough_dielectric(kind, alpha, alpha, 1.5);
        let wo = dir(theta, 0.9);
        let (rt, se) = albedo(&m, wo, 1_000_000, 8500 + i as u64, undo);
        let name = format!("roughdielectric {kind:?} {alpha}, θo = {theta}");
        let fit = if kind == MicrofacetKind::Beckmann { 3.5e-3 } else { 0.0 };
        assert!(f64::from(rt.x - 4.0 * se.x) <= 1.0 + 1e-5, "{name}: R + T = {rt} ± {se} exceeds 1");
        let tol = 4.0 * (f64::from(se.x).powi(2) + rt_se * rt_se).sqrt() + 1e-5 + fit * rt_ref;
        assert!((f64::from(rt.x) - rt_ref).abs() <= tol, "{name}: R + T = {} vs Mitsuba {rt_ref} (tol {tol:.1e})", rt.x);
        let (raw, se) = albedo(&m, wo, 1_000_000, 8600 + i as u64, weight);
        let tol = 4.0 * (f64::from(se.x).powi(2) + raw_se * raw_se).sqrt() + 1e-5 + fit * raw_ref;
        assert!((f64::from(raw.x) - raw_ref).abs() <= tol, "{name}: albedo {} vs Mitsuba {raw_ref} (tol {tol:.1e})", raw.x);
    }
}

#[test]
fn blend_furnace() {
    // A blend of two lossless materials is lossless, whatever the weight; and the albedo of
    // a blend is the weighted albedo of its parts.
    let (eta, k) = conductor_ior("none").unwrap();
    let mirror = material(Bsdf::Conductor(Conductor { distribution: None, eta, k, specular_reflectance: white() }), false);
    for (j, w) in [0.0_f32, 0.3, 0.8].into_iter().enumerate() {
        let m = blend(w, diffuse(1.0), mirror.clone());
        for (i, wo) in front_directions().into_iter().enumerate() {
            let (a, se) = albedo(&m, wo, 100_000, 8700 + 10 * j as u64 + i as u64, weight);
            assert!((a - Rgb::ONE).abs().max_element() <= 4.0 * se.max_element() + 1e-5, "blend {w}: {a} ± {se}");
        }
    }
    let (first, second) = (plastic(0.7, false), rough_conductor(MicrofacetKind::Beckmann, 0.3, 0.3, "Cu"));
    let m = blend(0.4, first.clone(), second.clone());
    let wo = dir(45.0, 0.9);
    let (a, se_a) = albedo(&m, wo, 400_000, 8800, weight);
    let (a0, se0) = albedo(&first, wo, 400_000, 8801, weight);
    let (a1, se1) = albedo(&second, wo, 400_000, 8802, weight);
    let expected = a0 * 0.6 + a1 * 0.4;
    let se = (se_a * se_a + se0 * se0 * 0.36 + se1 * se1 * 0.16).map(f32::sqrt);
    assert!((a - expected).abs().max_element() <= 4.0 * se.max_element() + 1e-5, "blend: {a} vs {expected} ± {se}");
}

// ---------------------------------------------------------------------------------------------
// Fresnel through the public interface
// ---------------------------------------------------------------------------------------------

/// Textbook unpolarised dielectric Fresnel reflectance (f64), for `cos_i` signed as in the
/// renderer (negative = from inside).
fn fresnel_reference(cos_i: f32, eta: f32) -> f32 {
    let (cos_i, eta) = (cos_i as f64, eta as f64);
    let (n1, n2) = if cos_i > 0.0 { (1.0, eta) } else { (eta, 1.0) };
    let ci = cos_i.abs();
    let st = n1 / n2 * (1.0 - ci * ci).max(0.0).sqrt();
    if st >= 1.0 {
        return 1.0;
    }
    let ct = (1.0 - st * st).sqrt();
    let rs = (n1 * ci - n2 * ct) / (n1 * ci + n2 * ct);
    let rp = (n2 * ci - n1 * ct) / (n2 * ci + n1 * ct);
    (0.5 * (rs * rs + rp * rp)) as f32
}

#[test]
fn fresnel_known_values() {
    // Dielectric at normal incidence: ((η - 1) / (η + 1))², the probability of reflection.
    for eta in [1.33_f32, 1.5, 2.419] {
        let r0 = ((eta - 1.0) / (eta + 1.0)).powi(2);
        let s = dielectric(eta).sample(Vec2::ZERO, Vec3::Z, 0.0, Vec2::ZERO).unwrap();
        assert!(s.delta && (s.pdf - r0).abs() < 1e-6 && s.wi == Vec3::Z, "{eta}: {s:?}");
        // The refracted lobe gets the rest and scales radiance by 1/η².
        let t = dielectric(eta).sample(Vec2::ZERO, Vec3::Z, 0.999, Vec2::ZERO).unwrap();
        assert!((t.pdf - (1.0 - r0)).abs() < 1e-6 && (t.wi + Vec3::Z).length() < 1e-6);
        assert!((t.weight.x - 1.0 / (eta * eta)).abs() < 1e-6 && t.eta == eta);
        // Thin sheet: 2R / (1 + R).
        let thin = thin_dielectric(eta)
            .sample(Vec2::ZERO, Vec3::Z, 0.0, Vec2::ZERO)
            .unwrap();
        assert!((thin.pdf - 2.0 * r0 / (1.0 + r0)).abs() < 1e-6);
    }
    // At oblique angles, from both sides, against the textbook formula.
    for eta in [1.33_f32, 1.5] {
        for theta in [10.0_f32, 30.0, 40.0, 60.0, 80.0] {
            for wo in [dir(theta, 0.3), flip(dir(theta, 0.3))] {
                let s = dielectric(eta).sample(Vec2::ZERO, wo, 0.0, Vec2::ZERO).unwrap();
                let r = fresnel_reference(wo.z, eta);
                assert!((s.pdf - r).abs() < 2e-5, "eta {eta}, wo {wo}: {} vs {r}", s.pdf);
            }
        }
    }
    // Total internal reflection beyond the critical angle: reflection with probability 1.
    let eta = 1.5_f32;
    let critical = (1.0 / eta).asin().to_degrees();
    for theta in [critical + 0.5, 60.0, 89.0] {
        let wo = flip(dir(theta, 1.0));
        for u in [0.0_f32, 0.5, 0.999_999] {
            let s = dielectric(eta).sample(Vec2::ZERO, wo, u, Vec2::ZERO).unwrap();
            assert_eq!(s.pdf, 1.0);
            assert!(s.wi.z < 0.0 && (s.wi - Vec3::new(-wo.x, -wo.y, wo.z)).length() < 1e-6);
            assert_eq!(s.weight, Rgb::ONE);
        }
    }
    // Conductor at normal incidence: ((η - 1)² + k²) / ((η + 1)² + k²) per channel.
    for metal in ["Au", "Cu", "Al", "Ag", "Cr", "W", "Ni", "Ti", "Pt", "Fe"] {
        let (eta, k) = conductor_ior(metal).unwrap();
        let m = material(
            Bsdf::Conductor(Conductor {
                distribution: None,
                eta,
                k,
                specular_reflectance: white(),
            }),
            false,
        );
        let s = m.sample(Vec2::ZERO, Vec3::Z, 0.5, Vec2::ZERO).unwrap();
        assert!(s.delta && s.pdf == 1.0 && s.wi == Vec3::Z);
        for c in 0..3 {
            let expected = ((eta[c] - 1.0).powi(2) + k[c] * k[c]) / ((eta[c] + 1.0).powi(2) + k[c] * k[c]);
            assert!(
                (s.weight[c] - expected).abs() < 1e-5,
                "{metal}[{c}]: {} vs {expected}",
                s.weight[c]
            );
        }
    }
    // Gold is yellow, silver is neutral and bright.
    let (eta, k) = conductor_ior("Au").unwrap();
    let gold = material(
        Bsdf::Conductor(Conductor {
            distribution: None,
            eta,
            k,
            specular_reflectance: white(),
        }),
        false,
    );
    let g = gold.sample(Vec2::ZERO, Vec3::Z, 0.5, Vec2::ZERO).unwrap().weight;
    assert!(g.x > g.y && g.y > g.z);
}

/// What next-event estimation relies on when it traces the shadow ray before evaluating the
/// BSDF (`PathIntegrator::li`): a material without transmission and without a perturbed
/// normal is zero wherever `wo` and `wi` lie on different sides of its surface, one-sided or
/// two-sided, seen from the front or from behind.
#[test]
fn reflecting_materials_are_zero_across_their_surface() {
    let mut all = smooth_materials();
    all.extend(blends());
    all.extend(principled_transmissive());
    all.extend(principled_thin_materials());
    all.push(("roughdielectric".into(), rough_dielectric(MicrofacetKind::Ggx, 0.3, 0.3, 1.5)));
    let mut one_sided = diffuse(0.8);
    one_sided.two_sided = false;
    all.push(("one-sided diffuse".into(), one_sided));
    let mut rng = seeded(71);
    let (mut reflecting, mut transmitting) = (0, 0);
    for (name, m) in &all {
        if m.shading.is_some() {
            continue;
        }
        if m.has_transmission() {
            // The counterpart: these do scatter across (else the test could not fail).
            let crossing = (0..2000).any(|_| {
                let wo = portal_sampling::warp::sample_uniform_sphere(rng.next_vec2());
                let wi = portal_sampling::warp::sample_uniform_sphere(rng.next_vec2());
                wo.z * wi.z < 0.0 && m.eval(Vec2::new(0.3, 0.7), wo, wi) != Rgb::ZERO
            });
            assert!(crossing, "{name}: has_transmission() but nothing crosses its surface");
            transmitting += 1;
            continue;
        }
        reflecting += 1;
        for _ in 0..2000 {
            let wo = portal_sampling::warp::sample_uniform_sphere(rng.next_vec2());
            let wi = portal_sampling::warp::sample_uniform_sphere(rng.next_vec2());
            if wo.z * wi.z <= 0.0 {
                assert_eq!(m.eval(Vec2::new(0.3, 0.7), wo, wi), Rgb::ZERO, "{name}: wo {wo}, wi {wi}");
            }
        }
    }
    assert!(reflecting >= 10 && transmitting >= 3, "{reflecting} reflecting, {transmitting} transmitting materials checked");
}
