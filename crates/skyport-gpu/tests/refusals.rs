//! What the GPU backend does not cover is refused with an error naming it, never rendered
//! differently.

mod common;

use skyport::integrator::{setup, DomeStrategy, IntegratorOptions};
use skyport::materials::{Blend, Bsdf, Material, Texture};
use skyport::scene::{BuildOptions, Scene};
use skyport::Rgb;
use skyport_gpu::{GpuError, GpuScene};

fn refusal(scene: &Scene, strategy: DomeStrategy) -> String {
    let gpu = common::gpu();
    let mut options = IntegratorOptions::new(strategy);
    options.threads = 2;
    let sampling = setup(scene, &options).unwrap().dome_sampling;
    match GpuScene::new(&gpu, scene, &sampling) {
        Err(e @ GpuError::Unsupported(_)) => e.to_string(),
        Err(e) => panic!("expected a refusal, got {e}"),
        Ok(_) => panic!("the scene was accepted"),
    }
}

#[test]
fn unsupported_materials_lights_and_strategies_are_refused_by_name() {
    let material = |bsdf| Material { bsdf, two_sided: true, opacity: None, shading: None };
    let mut desc = skyport::demo::demo_scene(16, 12);
    let blend = || Blend { weight: Texture::Constant(Rgb::splat(0.5)), first: Box::new(Material::diffuse(Rgb::ONE)), second: Box::new(Material::diffuse(Rgb::ZERO)) };
    let nested = Blend { first: Box::new(material(Bsdf::Blend(blend()))), ..blend() };
    desc.materials[4] = material(Bsdf::Blend(nested));
    let scene = Scene::build(desc, &BuildOptions::default()).unwrap();
    let message = refusal(&scene, DomeStrategy::DOME);
    assert!(message.contains("a blendbsdf inside a blendbsdf"), "{message}");

    let mut desc = skyport::demo::demo_scene(16, 12);
    desc.meshes[0].emission = Some(Rgb::ONE);
    let scene = Scene::build(desc, &BuildOptions::default()).unwrap();
    let message = refusal(&scene, DomeStrategy::DOME);
    assert!(message.contains("area lights"), "{message}");

    let mut desc = skyport::demo::demo_scene(16, 12);
    desc.dome = Some(common::sky());
    let scene = Scene::build(desc, &BuildOptions::default()).unwrap();
    let message = refusal(&scene, DomeStrategy::PORTAL_MASKED);
    assert!(message.contains("portal-masked"), "{message}");
}
