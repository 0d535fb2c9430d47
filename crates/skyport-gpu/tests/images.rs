//! The GPU image agrees with the CPU image of the same scene and settings within their
//! standard errors (independent seeds): the image mean, and the mean of every block of
//! pixels, for every dome strategy the backend supports, with no non-finite pixel.

mod common;

use std::sync::atomic::AtomicBool;

use skyport::film::{AccumulationImage, Image};
use skyport::integrator::DomeStrategy;
use skyport::render::{render_samples, NoProgress};
use skyport::sampler::SamplerKind;
use skyport::scene::Scene;
use skyport_gpu::{Gpu, GpuRenderer, GpuScene};

/// Block side in pixels.
const BLOCK: u32 = 8;

/// z-scores of the difference of two independent estimates, per block of pixels and
/// channel: (mean a - mean b) / sqrt(var a + var b).
fn block_z(a: &Image, b: &Image) -> Vec<f64> {
    let mut z = Vec::new();
    for by in 0..a.height / BLOCK {
        for bx in 0..a.width / BLOCK {
            for c in 0..3 {
                let (mut ma, mut mb, mut va, mut vb) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
                for y in by * BLOCK..(by + 1) * BLOCK {
                    for x in bx * BLOCK..(bx + 1) * BLOCK {
                        let i = (y * a.width + x) as usize;
                        ma += a.pixels[i][c] as f64;
                        mb += b.pixels[i][c] as f64;
                        va += a.variance[i][c] as f64;
                        vb += b.variance[i][c] as f64;
                    }
                }
                let n = (BLOCK * BLOCK) as f64;
                let sd = ((va + vb) / (n * n)).sqrt();
                if sd > 0.0 {
                    z.push((ma - mb) / n / sd);
                }
            }
        }
    }
    z
}

fn cpu_image(scene: &Scene, strategy: DomeStrategy, sampler: SamplerKind, spp: u32, seed: u64) -> Image {
    let settings = common::settings(scene, strategy, sampler, seed);
    let (w, h) = skyport::render::image_size(scene);
    let mut acc = AccumulationImage::new(w, h);
    render_samples(scene, &settings, 0..spp, &mut acc, &AtomicBool::new(false), &NoProgress).unwrap();
    acc.to_image()
}

fn gpu_image(gpu: &Gpu, scene: &Scene, strategy: DomeStrategy, sampler: SamplerKind, spp: u32, seed: u64) -> Image {
    let settings = common::settings(scene, strategy, sampler, seed);
    let uploaded = GpuScene::new(gpu, scene, &settings.integrator.dome_sampling).unwrap();
    let mut renderer = GpuRenderer::new(gpu, &uploaded, &settings).unwrap();
    let (w, h) = skyport::render::image_size(scene);
    let mut acc = AccumulationImage::new(w, h);
    let stats = renderer.render_samples(0..spp, &mut acc).unwrap();
    assert_eq!(stats.dropped_samples, 0, "{}: non-finite samples", strategy.name());
    acc.to_image()
}

/// Asserts that the two images agree: the image means within 4 standard errors, and at
/// most 1% of the blocks (+1) beyond 4 (a normal z exceeds 4 with probability 6e-5).
fn assert_agree(name: &str, cpu: &Image, gpu: &Image) {
    assert!(gpu.pixels.iter().all(|p| p.is_finite()), "{name}: non-finite pixel");
    let se = (cpu.mean_standard_error().powi(2) + gpu.mean_standard_error().powi(2)).sqrt();
    let z_mean = (gpu.mean() - cpu.mean()) / se;
    let z = block_z(cpu, gpu);
    let outliers = z.iter().filter(|z| z.abs() > 4.0).count();
    let chi2 = z.iter().map(|z| z * z).sum::<f64>() / z.len() as f64;
    eprintln!(
        "{name}: mean cpu {:.5} gpu {:.5} (z {z_mean:.2}), blocks {} with |z| > 4: {outliers}, mean z^2 {chi2:.3}",
        cpu.mean(),
        gpu.mean(),
        z.len()
    );
    assert!(z_mean.abs() < 4.0, "{name}: image means differ by {z_mean:.2} standard errors");
    assert!(outliers <= z.len() / 100 + 1, "{name}: {outliers} of {} blocks differ by more than 4 standard errors", z.len());
}

const STRATEGIES: [DomeStrategy; 4] = [DomeStrategy::DOME, DomeStrategy::PORTAL_AREA, DomeStrategy::PORTAL_SOLID_ANGLE, DomeStrategy::Mix];

/// Independent samples, so that the per-pixel variances the z-scores use are unbiased (a
/// Sobol render's sample variance overstates its error).
fn check_scene(name: &str, scene: &Scene, spp: u32) {
    let gpu = common::gpu();
    for strategy in STRATEGIES {
        let cpu = cpu_image(scene, strategy, SamplerKind::Independent, spp, 1);
        let gpu_img = gpu_image(&gpu, scene, strategy, SamplerKind::Independent, spp, 2);
        assert_agree(&format!("{name}, {}", strategy.name()), &cpu, &gpu_img);
    }
}

#[test]
fn demo_room_gpu_image_agrees_with_the_cpu_for_every_supported_strategy() {
    check_scene("demo room", &common::demo(64, 48), 64);
}

#[test]
#[ignore = "needs ../shared/scenes"]
fn box_room_gpu_image_agrees_with_the_cpu_for_every_supported_strategy() {
    check_scene("box-room", &common::shared("box-room/scene-with-portals.xml", 64, 48), 64);
}

#[test]
fn demo_room_under_a_sky_with_a_sun_gpu_image_agrees_with_the_cpu() {
    let mut desc = skyport::demo::demo_scene(64, 48);
    desc.dome = Some(common::sky());
    let scene = Scene::build(desc, &skyport::scene::BuildOptions::default()).unwrap();
    check_scene("demo room under a sky with a sun", &scene, 64);
}

#[test]
fn demo_room_with_conductors_and_plastics_gpu_image_agrees_with_the_cpu() {
    use skyport::materials::{Bsdf, Conductor, Material, Microfacet, MicrofacetKind, Texture};
    use skyport::Rgb;
    let conductor = |distribution: Option<Microfacet>, two_sided: bool| Material {
        bsdf: Bsdf::Conductor(Conductor {
            distribution,
            eta: Rgb::new(0.2, 0.42, 1.37),
            k: Rgb::new(3.9, 2.4, 1.9),
            specular_reflectance: Texture::Constant(Rgb::ONE),
        }),
        two_sided,
        opacity: None,
        shading: None,
    };
    let mut desc = skyport::demo::demo_scene(64, 48);
    // Anisotropic on the sphere: its tangent frame (from dp/du) must be the CPU's.
    desc.materials[4] = conductor(Some(Microfacet { kind: MicrofacetKind::Ggx, alpha_u: 0.05, alpha_v: 0.4 }), false);
    desc.materials.push(conductor(None, true));
    desc.materials.push(conductor(Some(Microfacet { kind: MicrofacetKind::Beckmann, alpha_u: 0.15, alpha_v: 0.15 }), true));
    let (tall, low) = (desc.meshes.len() - 2, desc.meshes.len() - 1);
    desc.meshes[tall].material = 5;
    desc.meshes[low].material = 6;
    // Plastic walls: smooth and rough.
    use skyport::materials::Plastic;
    let plastic = |distribution| Material {
        bsdf: Bsdf::Plastic(Plastic::new(distribution, 1.5, Texture::Constant(Rgb::new(0.7, 0.15, 0.12)), Texture::Constant(Rgb::ONE), false)),
        two_sided: true,
        opacity: None,
        shading: None,
    };
    desc.materials[2] = plastic(None);
    // A blend with a delta lobe on the floor: 30% mirror over diffuse.
    use skyport::materials::Blend;
    desc.materials[1] = Material {
        bsdf: Bsdf::Blend(Blend { weight: Texture::Constant(Rgb::splat(0.3)), first: Box::new(Material::diffuse(Rgb::new(0.55, 0.5, 0.45))), second: Box::new(conductor(None, true)) }),
        two_sided: true,
        opacity: None,
        shading: None,
    };
    desc.materials[3] = plastic(Some(Microfacet { kind: MicrofacetKind::Ggx, alpha_u: 0.2, alpha_v: 0.2 }));
    let scene = Scene::build(desc, &skyport::scene::BuildOptions::default()).unwrap();
    check_scene("demo room with conductors and plastics", &scene, 64);
}

#[test]
fn demo_room_with_glass_gpu_image_agrees_with_the_cpu() {
    use skyport::materials::{Bsdf, Dielectric, Material, Microfacet, MicrofacetKind, Texture, ThinDielectric};
    use skyport::Rgb;
    let material = |bsdf| Material { bsdf, two_sided: false, opacity: None, shading: None };
    let glass = |distribution| Bsdf::Dielectric(Dielectric { distribution, eta: 1.5, specular_reflectance: Texture::Constant(Rgb::ONE), specular_transmittance: Texture::Constant(Rgb::new(0.9, 0.95, 1.0)) });
    let mut desc = skyport::demo::demo_scene(64, 48);
    desc.materials[4] = material(glass(None));
    desc.materials.push(material(glass(Some(Microfacet { kind: MicrofacetKind::Ggx, alpha_u: 0.2, alpha_v: 0.2 }))));
    desc.materials.push(material(Bsdf::ThinDielectric(ThinDielectric { eta: 1.5, specular_reflectance: Texture::Constant(Rgb::ONE), specular_transmittance: Texture::Constant(Rgb::ONE) })));
    let (tall, low) = (desc.meshes.len() - 2, desc.meshes.len() - 1);
    desc.meshes[tall].material = 5;
    desc.meshes[low].material = 6;
    // Lifted off the floor: a face in the floor's plane would make which of the two a ray
    // meets first a matter of rounding, which the two backends need not share.
    for mesh in [tall, low] {
        desc.meshes[mesh].positions.iter_mut().for_each(|p| p.y += 0.01);
    }
    let scene = Scene::build(desc, &skyport::scene::BuildOptions::default()).unwrap();
    check_scene("demo room with glass", &scene, 64);
}

#[test]
fn sobol_gpu_image_agrees_with_the_cpu() {
    let gpu = common::gpu();
    let scene = common::demo(64, 48);
    let strategy = DomeStrategy::PORTAL_SOLID_ANGLE;
    let cpu = cpu_image(&scene, strategy, SamplerKind::Sobol, 64, 1);
    let gpu_img = gpu_image(&gpu, &scene, strategy, SamplerKind::Sobol, 64, 2);
    assert_agree("demo room, sobol, portal-solid-angle", &cpu, &gpu_img);
}

#[test]
#[allow(clippy::single_range_in_vec_init)]
fn tiles_and_passes_give_the_same_image_bit_for_bit() {
    let gpu = common::gpu();
    let scene = common::demo(40, 30);
    let settings = common::settings(&scene, DomeStrategy::PORTAL_SOLID_ANGLE, SamplerKind::Sobol, 3);
    let uploaded = GpuScene::new(&gpu, &scene, &settings.integrator.dome_sampling).unwrap();
    let render = |tile: Option<u32>, passes: Vec<std::ops::Range<u32>>| {
        let mut renderer = GpuRenderer::new(&gpu, &uploaded, &settings).unwrap();
        if let Some(t) = tile {
            renderer.set_tile_size(t);
        }
        let mut acc = AccumulationImage::new(40, 30);
        for p in passes {
            renderer.render_samples(p, &mut acc).unwrap();
        }
        acc
    };
    let whole = render(None, vec![0..8]);
    let tiled = render(Some(173), vec![0..8]);
    let passes = render(None, vec![0..3, 3..8]);
    assert!(whole.pixels.iter().zip(&tiled.pixels).all(|(a, b)| a.sums() == b.sums()), "tiles change the image");
    assert!(whole.pixels.iter().zip(&passes.pixels).all(|(a, b)| a.sums() == b.sums()), "passes change the image");
    assert!(whole.to_image().mean() > 0.0);
}

#[test]
#[ignore = "needs ../shared/scenes"]
fn living_room_gpu_image_agrees_with_the_cpu() {
    let scene = common::shared("living-room/scene-with-portals.xml", 64, 36);
    let gpu = common::gpu();
    for strategy in [DomeStrategy::DOME, DomeStrategy::PORTAL_SOLID_ANGLE] {
        let cpu = cpu_image(&scene, strategy, SamplerKind::Independent, 128, 1);
        let gpu_img = gpu_image(&gpu, &scene, strategy, SamplerKind::Independent, 128, 2);
        assert_agree(&format!("living room, {}", strategy.name()), &cpu, &gpu_img);
    }
}

/// Unbounded paths (Russian roulette alone ends them, which the host checks every 8 bounces),
/// hidden emitters, a gaussian pixel filter and a crop window, as the CPU renders them.
#[test]
fn unbounded_paths_hidden_emitters_gaussian_filter_and_crop_agree_with_the_cpu() {
    use skyport::description::{CropWindow, FilterDesc};
    let mut desc = skyport::demo::demo_scene(80, 60);
    desc.integrator.max_depth = -1;
    desc.integrator.rr_depth = 2;
    desc.integrator.hide_emitters = true;
    desc.film.filter = FilterDesc::Gaussian { stddev: 0.5 };
    desc.film.crop = Some(CropWindow { offset_x: 8, offset_y: 4, width: 64, height: 48 });
    let scene = Scene::build(desc, &skyport::scene::BuildOptions::default()).unwrap();
    let gpu = common::gpu();
    let strategy = DomeStrategy::PORTAL_SOLID_ANGLE;
    let cpu = cpu_image(&scene, strategy, SamplerKind::Independent, 64, 1);
    let gpu_img = gpu_image(&gpu, &scene, strategy, SamplerKind::Independent, 64, 2);
    assert_eq!((gpu_img.width, gpu_img.height), (64, 48));
    assert_agree("demo room, unbounded, hidden emitters, gaussian, cropped", &cpu, &gpu_img);
}
