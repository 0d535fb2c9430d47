//! No NaN or infinity ever reaches the film: the renderer drops non-finite (and negative)
//! samples at the sample boundary, renders them as zero and counts them in
//! `RenderStats::dropped_samples`. The scenes here are built by hand with materials that make
//! the integrator produce NaN (no loader accepts such values).

use skyport::demo::demo_scene;
use skyport::film::AccumulationImage;
use skyport::integrator::PathIntegrator;
use skyport::materials::Material;
use skyport::render::{render, render_passes, NoProgress, RenderSettings};
use skyport::scene::{BuildOptions, Scene};
use skyport::description::SceneDescription;
use skyport::Rgb;

fn with_materials(material: Material) -> SceneDescription {
    let mut desc = demo_scene(16, 12);
    for m in &mut desc.materials {
        *m = material.clone();
    }
    desc
}

fn settings(scene: &Scene, spp: u32) -> RenderSettings {
    RenderSettings { spp, seed: 5, threads: 2, integrator: PathIntegrator::from_desc(&scene.settings.integrator), sampler: Default::default() }
}

/// The demo room with every mesh emitting `radiance` (materials sanitise their own values,
/// so an emitter is where a NaN can enter a path).
fn emitting(radiance: Rgb) -> Scene {
    let mut desc = demo_scene(16, 12);
    for mesh in &mut desc.meshes {
        mesh.emission = Some(radiance);
    }
    Scene::build(desc, &BuildOptions::default()).unwrap()
}

#[test]
fn nan_radiance_is_dropped_and_counted() {
    let scene = emitting(Rgb::new(f32::NAN, 1.0, 1.0));
    let (image, stats) = render(&scene, &settings(&scene, 4), &NoProgress).unwrap();
    assert!(image.pixels.iter().chain(&image.variance).all(|p| p.is_finite()), "a NaN reached the film");
    assert!(stats.dropped_samples > 0, "the NaN samples were not counted");
    assert!(stats.dropped_samples <= stats.samples);
}

#[test]
fn overflowing_and_nan_material_values_never_reach_the_film() {
    // Radiance that overflows to infinity on the way to the camera.
    let scene = emitting(Rgb::splat(f32::MAX));
    let mut acc = AccumulationImage::new(16, 12);
    let stats = render_passes(&scene, &settings(&scene, 2), 0..2, &mut acc, &NoProgress).unwrap();
    assert!(acc.to_image().pixels.iter().all(|p| p.is_finite() && p.min_element() >= 0.0), "an infinity reached the film");
    assert!(stats.dropped_samples > 0, "the infinite samples were not counted");
    assert_eq!(stats.samples, 16 * 12 * 4);
    // NaN and infinite albedos: the materials' own guards (or the film's) keep them out.
    for albedo in [Rgb::new(f32::NAN, 0.5, 0.5), Rgb::splat(f32::INFINITY), Rgb::new(-1.0, 0.5, 0.5)] {
        let scene = Scene::build(with_materials(Material::diffuse(albedo)), &BuildOptions::default()).unwrap();
        let (image, _) = render(&scene, &settings(&scene, 2), &NoProgress).unwrap();
        assert!(image.pixels.iter().chain(&image.variance).all(|p| p.is_finite() && p.min_element() >= 0.0), "albedo {albedo:?} reached the film");
    }
}

#[test]
fn a_clean_scene_drops_nothing() {
    let scene = Scene::build(demo_scene(16, 12), &BuildOptions::default()).unwrap();
    let (_, stats) = render(&scene, &settings(&scene, 4), &NoProgress).unwrap();
    assert_eq!(stats.dropped_samples, 0);
}

#[test]
fn an_all_occluded_scene_renders_black_and_finite() {
    // The demo room inside a closed sphere: no light from the dome reaches the camera.
    let mut desc = demo_scene(16, 12);
    desc.spheres.push(skyport::description::SphereDesc {
        center: skyport::glam::Vec3::ZERO,
        radius: 1e4,
        flip_normals: true,
        material: 0,
        emission: None,
    });
    let scene = Scene::build(desc, &BuildOptions::default()).unwrap();
    let (image, stats) = render(&scene, &settings(&scene, 4), &NoProgress).unwrap();
    assert!(image.pixels.iter().all(|p| *p == Rgb::ZERO), "light leaked into a closed scene");
    assert_eq!(stats.dropped_samples, 0);
}
