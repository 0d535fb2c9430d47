//! What the GPU tests share: the device (the tests fail, saying why, where none exists:
//! CI installs lavapipe) and scenes.

#![allow(dead_code)]

use std::sync::Arc;

use glam::Mat4;
use skyport::description::DomeDesc;
use skyport::materials::Bitmap;
use skyport::Rgb;
use skyport::integrator::{setup, DomeStrategy, IntegratorOptions};
use skyport::render::RenderSettings;
use skyport::sampler::SamplerKind;
use skyport::scene::{BuildOptions, Scene};
use skyport_gpu::Gpu;

/// The GPU; panics with the reason where there is none (these tests prove the backend, so
/// a machine without an adapter must not pass them silently).
pub fn gpu() -> Gpu {
    match Gpu::new() {
        Ok(gpu) => {
            eprintln!("GPU adapter: {}", gpu.description());
            gpu
        }
        Err(e) => panic!("{e}"),
    }
}

/// The built-in demo room at `width x height`.
pub fn demo(width: u32, height: u32) -> Scene {
    Scene::build(skyport::demo::demo_scene(width, height), &BuildOptions::default()).expect("demo scene builds")
}

/// A scene of ../shared/scenes (beside the repository), at `width x height`.
pub fn shared(path: &str, width: u32, height: u32) -> Scene {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/scenes").join(path);
    let options = skyport_loaders::SceneLoadOptions {
        defaults: vec![("resx".into(), width.to_string()), ("resy".into(), height.to_string())],
        ..Default::default()
    };
    let mut desc = skyport_loaders::load_scene(&root, &options).unwrap_or_else(|e| panic!("{}: {e}", root.display()));
    // Scenes without the resx / resy defaults: the film itself, as `--width` / `--height`.
    desc.film.width = width;
    desc.film.height = height;
    desc.film.crop = None;
    Scene::build(desc, &BuildOptions::default()).expect("scene builds")
}

/// Render settings of `strategy` for `scene` (set up as the CLI does, on 2 threads).
pub fn settings(scene: &Scene, strategy: DomeStrategy, sampler: SamplerKind, seed: u64) -> RenderSettings {
    let mut options = IntegratorOptions::new(strategy);
    options.threads = 2;
    options.seed = seed;
    options.sampler = sampler;
    RenderSettings { spp: 1, seed, threads: 2, integrator: setup(scene, &options).expect("integrator"), sampler }
}

/// A 64 x 32 sky: a gradient from the horizon up, a dim ground and a sun 2000x the sky.
pub fn sky() -> DomeDesc {
    let (w, h) = (64u32, 32u32);
    let texels = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let up = 1.0 - (y as f32 + 0.5) / h as f32 * 2.0;
            let sun = if (x as i32 - 20).abs() <= 1 && (y as i32 - 9).abs() <= 1 { 2000.0 } else { 0.0 };
            if up > 0.0 {
                Rgb::new(0.4 + 0.6 * up + sun, 0.5 + 0.5 * up + sun, 0.9 + sun)
            } else {
                Rgb::splat(0.05)
            }
        })
        .collect();
    DomeDesc::EnvMap {
        image: Arc::new(Bitmap::new(w, h, texels)),
        scale: 1.5,
        to_world: Mat4::from_rotation_y(0.5),
        source: "procedural sky".into(),
    }
}

