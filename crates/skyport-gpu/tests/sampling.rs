//! The GPU's dome and portal sampling (the WGSL routines, samples read back) against the
//! CPU's pdf of the same strategy: a chi-square test of the samples (portal-sampling's
//! harness), the pdf each sample returns against the CPU's pdf of its direction, and the
//! GPU's pdf integrated over the sphere. On the demo room with a second portal (a window),
//! under a constant dome and under a procedural sky with a sun, rotated.

mod common;

use glam::{Vec2, Vec3};
use portal_sampling::chi2::{sidak_significance, ChiSquareTest};
use portal_sampling::Pcg32;
use skyport::description::{DomeDesc, PortalDesc};
use skyport::diagnostics::Diagnostic;
use skyport::integrator::dome_sampling::ShadingContext;
use skyport::integrator::{setup, DomeStrategy, IntegratorOptions, PortalPick};
use skyport::scene::{BuildOptions, Scene};
use skyport::Rgb;
use skyport_gpu::{probe, GpuScene};

const SAMPLES: usize = 100_000;

fn scene(dome: DomeDesc) -> Scene {
    let mut desc = skyport::demo::demo_scene(32, 24);
    let v = Vec3::new;
    let x = 5.0;
    desc.portals.push(PortalDesc {
        corners: [v(x, 0.8, 1.0), v(x, 0.8, 2.5), v(x, 1.8, 2.5), v(x, 1.8, 1.0)],
        origin: Diagnostic::new(&desc.source, None, "window portal"),
    });
    desc.dome = Some(dome);
    Scene::build(desc, &BuildOptions::default()).expect("scene builds")
}

#[test]
fn gpu_dome_and_portal_samples_follow_the_cpus_pdf() {
    let gpu = common::gpu();
    let domes = [("constant dome", DomeDesc::Constant { radiance: Rgb::ONE }), ("sky with a sun", common::sky())];
    let configs: Vec<(DomeStrategy, PortalPick)> = vec![
        (DomeStrategy::DOME, PortalPick::default()),
        (DomeStrategy::PORTAL_AREA, PortalPick::Uniform),
        (DomeStrategy::PORTAL_SOLID_ANGLE, PortalPick::Uniform),
        (DomeStrategy::PORTAL_SOLID_ANGLE, PortalPick::SolidAngle),
        (DomeStrategy::PORTAL_SOLID_ANGLE, PortalPick::SolidAngleRadiance),
        (DomeStrategy::Mix, PortalPick::SolidAngleRadiance),
    ];
    let points = [Vec3::new(1.0, 1.0, 1.0), Vec3::new(2.3, 2.6, 2.0), Vec3::new(4.6, 1.3, 1.7)];
    let n = Vec3::Y;
    let tests = domes.len() * configs.len() * points.len();
    let significance = sidak_significance(0.01, tests);
    for (dome_name, dome_desc) in domes {
        let scene = scene(dome_desc);
        let dome = scene.lights.dome.as_ref().unwrap();
        assert_eq!(scene.portals.len(), 2);
        for &(strategy, pick) in &configs {
            let mut options = IntegratorOptions::new(strategy);
            options.portal_pick = pick;
            options.threads = 2;
            let sampling = setup(&scene, &options).unwrap().dome_sampling;
            let uploaded = GpuScene::new(&gpu, &scene, &sampling).unwrap();
            for (k, &p) in points.iter().enumerate() {
                let name = format!("{dome_name}, {} ({}), point {k}", strategy.name(), pick.name());
                let seed = 11 + k as u64;
                // The harness's random numbers, drawn ahead so that the GPU takes them in one batch.
                let mut rng = Pcg32::new(seed, 0xc2);
                let inputs: Vec<(Vec3, f32, Vec2)> = (0..SAMPLES)
                    .map(|_| {
                        let u = rng.next_vec2();
                        (p, rng.next_f32(), u)
                    })
                    .collect();
                let samples = probe::dome_samples(&gpu, &uploaded, &inputs).unwrap();
                // The GPU samples every portal facing a point (it has no horizon).
                let at = ShadingContext { p, n, reflects_only: false };
                let cpu_pdf = |d: Vec3| sampling.pdf(dome, &at, d) as f64;
                let mut next = samples.iter();
                let result = ChiSquareTest::sphere(32, 64).run(
                    SAMPLES,
                    seed,
                    |_, _| next.next().filter(|s| s.pdf > 0.0).map(|s| s.direction),
                    cpu_pdf,
                );
                assert!(result.p_value > significance, "{name}: {result}");
                // Each sample's pdf is the CPU's pdf of its direction (directions on a
                // portal's border may fall either side of it in the two: at most 0.1%).
                let (mut checked, mut mismatches, mut worst) = (0usize, 0usize, 0.0f64);
                for s in samples.iter().filter(|s| s.pdf > 0.0) {
                    let cpu = cpu_pdf(s.direction);
                    checked += 1;
                    let rel = ((s.pdf as f64 - cpu) / cpu).abs().max(((s.pdf_evaluated as f64 - cpu) / cpu).abs());
                    if rel.is_nan() || rel >= 2e-3 {
                        mismatches += 1;
                    } else {
                        worst = worst.max(rel);
                    }
                }
                eprintln!("{name}: p = {:.3}, {checked} samples, pdf mismatches {mismatches}, largest agreeing error {worst:.1e}", result.p_value);
                assert!(checked > SAMPLES / 2, "{name}: only {checked} samples");
                assert!(mismatches * 1000 <= checked, "{name}: {mismatches} of {checked} pdfs differ from the CPU's");
            }
            // The GPU's pdf integrates to one (midpoint rule over equal-area cells).
            let p = points[1];
            let (rt, rp) = (256usize, 512usize);
            let directions: Vec<Vec3> = (0..rt * rp)
                .map(|i| {
                    let (it, ip) = (i / rp, i % rp);
                    let z = 1.0 - 2.0 * (it as f32 + 0.5) / rt as f32;
                    let phi = std::f32::consts::TAU * (ip as f32 + 0.5) / rp as f32;
                    let r = (1.0 - z * z).max(0.0).sqrt();
                    Vec3::new(r * phi.cos(), r * phi.sin(), z)
                })
                .collect();
            let pdfs = probe::dome_pdfs(&gpu, &uploaded, p, &directions).unwrap();
            let integral: f64 = pdfs.iter().map(|&x| x as f64).sum::<f64>() * 4.0 * std::f64::consts::PI / (rt * rp) as f64;
            eprintln!("{dome_name}, {} ({}): pdf integral {integral:.4}", strategy.name(), pick.name());
            assert!((integral - 1.0).abs() < 0.02, "{dome_name}, {}: the GPU's pdf integrates to {integral}", strategy.name());
        }
    }
}

/// The GPU's BSDF samples (diffuse, rough conductors, dielectrics and plastics, from both sides)
/// against the CPU material's pdf: chi-square, and each sample's pdf against the CPU's.
#[test]
fn gpu_bsdf_samples_follow_the_cpus_pdf() {
    use skyport::materials::{Blend, Bsdf, Conductor, Dielectric, Material, Microfacet, MicrofacetKind, Plastic, Texture};
    let gpu = common::gpu();
    let glass = |distribution: Option<Microfacet>| Material {
        bsdf: Bsdf::Dielectric(Dielectric { distribution, eta: 1.5, specular_reflectance: Texture::Constant(Rgb::ONE), specular_transmittance: Texture::Constant(Rgb::ONE) }),
        two_sided: false,
        opacity: None,
        shading: None,
    };
    let conductor = |distribution: Option<Microfacet>| Material {
        bsdf: Bsdf::Conductor(Conductor { distribution, eta: Rgb::new(0.2, 0.42, 1.37), k: Rgb::new(3.9, 2.4, 1.9), specular_reflectance: Texture::Constant(Rgb::ONE) }),
        two_sided: true,
        opacity: None,
        shading: None,
    };
    let plastic = |distribution: Option<Microfacet>, nonlinear: bool| Material {
        bsdf: Bsdf::Plastic(Plastic::new(distribution, 1.5, Texture::Constant(Rgb::new(0.6, 0.3, 0.1)), Texture::Constant(Rgb::ONE), nonlinear)),
        two_sided: true,
        opacity: None,
        shading: None,
    };
    let mut desc = skyport::demo::demo_scene(8, 8);
    let materials = [
        ("diffuse", Material::diffuse(Rgb::splat(0.5))),
        ("roughconductor ggx 0.3", conductor(Some(Microfacet { kind: MicrofacetKind::Ggx, alpha_u: 0.3, alpha_v: 0.3 }))),
        ("roughconductor ggx 0.05", conductor(Some(Microfacet { kind: MicrofacetKind::Ggx, alpha_u: 0.05, alpha_v: 0.05 }))),
        ("roughconductor beckmann 0.2", conductor(Some(Microfacet { kind: MicrofacetKind::Beckmann, alpha_u: 0.2, alpha_v: 0.2 }))),
        ("roughconductor ggx 0.1 x 0.4", conductor(Some(Microfacet { kind: MicrofacetKind::Ggx, alpha_u: 0.1, alpha_v: 0.4 }))),
        ("roughdielectric ggx 0.3", glass(Some(Microfacet { kind: MicrofacetKind::Ggx, alpha_u: 0.3, alpha_v: 0.3 }))),
        ("roughdielectric beckmann 0.15", glass(Some(Microfacet { kind: MicrofacetKind::Beckmann, alpha_u: 0.15, alpha_v: 0.15 }))),
        ("roughplastic ggx 0.2", plastic(Some(Microfacet { kind: MicrofacetKind::Ggx, alpha_u: 0.2, alpha_v: 0.2 }), false)),
        ("roughplastic beckmann 0.3 nonlinear", plastic(Some(Microfacet { kind: MicrofacetKind::Beckmann, alpha_u: 0.3, alpha_v: 0.3 }), true)),
        (
            "blendbsdf 0.3 of roughconductor over diffuse",
            Material {
                bsdf: Bsdf::Blend(Blend {
                    weight: Texture::Constant(Rgb::splat(0.3)),
                    first: Box::new(Material::diffuse(Rgb::splat(0.5))),
                    second: Box::new(conductor(Some(Microfacet { kind: MicrofacetKind::Ggx, alpha_u: 0.2, alpha_v: 0.2 }))),
                }),
                two_sided: true,
                opacity: None,
                shading: None,
            },
        ),
    ];
    let first = desc.materials.len() as u32;
    desc.materials.extend(materials.iter().map(|(_, m)| m.clone()));
    let scene = Scene::build(desc, &BuildOptions::default()).unwrap();
    let uploaded = GpuScene::new(&gpu, &scene, &skyport::integrator::DomeSampling::dome()).unwrap();
    // Normal, moderate, grazing, and from behind.
    let wos = [Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.6, 0.0, 0.8), Vec3::new(-0.3, 0.9, 0.3).normalize(), Vec3::new(0.5, 0.3, -0.81).normalize()];
    let tests = materials.len() * wos.len();
    let significance = sidak_significance(0.01, tests);
    let uv = Vec2::splat(0.5);
    for (k, (name, material)) in materials.iter().enumerate() {
        for (j, &wo) in wos.iter().enumerate() {
            let label = format!("{name}, wo {j}");
            let seed = 100 + j as u64;
            let mut rng = Pcg32::new(seed, 0xc2);
            let inputs: Vec<(Vec3, f32, Vec2)> = (0..SAMPLES)
                .map(|_| {
                    let u = rng.next_vec2();
                    (wo, rng.next_f32(), u)
                })
                .collect();
            let samples = probe::bsdf_samples(&gpu, &uploaded, first + k as u32, &inputs).unwrap();
            let cpu_pdf = |wi: Vec3| material.pdf(uv, wo, wi) as f64;
            // A sampler loses the samples that would leave below the horizon (the CPU's as
            // much as the GPU's): their share is 1 - the pdf's integral. The chi-square test
            // then bins the others against the pdf conditioned on being kept.
            let test = ChiSquareTest::sphere(32, 64);
            let integral = test.integrate(cpu_pdf);
            let kept: Vec<Vec3> = samples.iter().filter(|s| s.pdf > 0.0).map(|s| s.wi).collect();
            let (lost, expected_lost) = ((SAMPLES - kept.len()) as f64, SAMPLES as f64 * (1.0 - integral).max(0.0));
            assert!(
                (lost - expected_lost).abs() <= 5.0 * expected_lost.max(1.0).sqrt() + 1e-3 * SAMPLES as f64,
                "{label}: {lost} samples lost where the pdf's integral {integral} expects {expected_lost:.1}"
            );
            let mut next = kept.iter();
            let result = test.run(kept.len(), seed, |_, _| next.next().copied(), |wi| cpu_pdf(wi) / integral);
            let mismatches = samples
                .iter()
                .filter(|s| s.pdf > 0.0)
                .filter(|s| {
                    let cpu = cpu_pdf(s.wi);
                    let rel = ((s.pdf as f64 - cpu) / cpu).abs().max(((s.pdf_evaluated as f64 - cpu) / cpu).abs());
                    rel.is_nan() || rel >= 2e-3
                })
                .count();
            eprintln!("{label}: p = {:.3}, pdf integral {integral:.4}, {lost} of {SAMPLES} samples lost, pdf mismatches {mismatches}", result.p_value);
            assert!(result.p_value > significance, "{label}: {result}");
            assert!(mismatches * 1000 <= SAMPLES, "{label}: {mismatches} pdfs differ from the CPU's");
        }
    }
}
