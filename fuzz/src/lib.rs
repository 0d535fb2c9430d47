//! The bodies of skyport's fuzz targets, shared by the libFuzzer binaries (`fuzz_targets/`)
//! and the stable replay test (`tests/replay.rs`).
//!
//! Each body feeds the bytes to a loader the way skyport calls it: the bytes become a file in
//! a scratch folder (the loaders read files, resolving relative names against the scene's
//! folder) and go through [`load_scene`], the entry point of `skyport render`. A scene that
//! loads is then built and rendered at no more than 8 x 8 pixels, 1 sample per pixel, so
//! that whatever the loader accepted also goes through the acceleration structure, the light
//! distributions, the portals and the integrator. The one property checked beyond "no panic,
//! no hang, no abort" is skyport's promise that no NaN or infinity reaches the film.
//!
//! The scratch folder holds a few small files that scenes may reference by name, so that the
//! seeds (and inputs derived from them) reach the mesh and image loaders: `quad.obj`,
//! `quad.ply`, `tex.png`, `env.exr`, `env-square.exr`, `env.hdr`, `v3-materials-0.6.xml` and
//! `box-room-geometry.pbrt`.

use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use skyport::image_io::{self, ColorEncoding};
use skyport::integrator::dome_sampling::DEFAULT_PORTAL_WEIGHT;
use skyport::integrator::{setup, DomeStrategy, IntegratorOptions, PortalPick};
use skyport::render::{render, NoProgress, RenderSettings};
use skyport_loaders::load::{load_scene, SceneLoadOptions};
use skyport_loaders::pbrt::tokenizer::Tokenizer;
use skyport::scene::{BuildOptions, Scene};
use skyport::description::SceneDescription;
use skyport::Rgb;

/// Largest film side the bodies render (larger films are shrunk: the loaders are under test,
/// not the time a big render takes).
const MAX_SIDE: u32 = 8;
/// Longest path the bodies trace.
const MAX_DEPTH: i32 = 6;

/// A Mitsuba XML scene (`.xml`).
pub fn mitsuba_xml(data: &[u8]) {
    scene_file("fuzz.xml", data);
}

/// A pbrt-v4 scene (`.pbrt`): every token first, then the whole loader.
pub fn pbrt(data: &[u8]) {
    let mut tokens = Tokenizer::new(data, Arc::from(Path::new("fuzz.pbrt")));
    while let Ok(Some(_)) = tokens.next() {}
    scene_file("fuzz.pbrt", data);
}

/// A Wavefront OBJ mesh (`.obj`), rendered as a plain-mesh scene.
pub fn obj(data: &[u8]) {
    scene_file("fuzz.obj", data);
}

/// A Stanford PLY mesh (`.ply`), rendered as a plain-mesh scene.
pub fn ply(data: &[u8]) {
    scene_file("fuzz.ply", data);
}

/// A glTF 2.0 scene: binary `.glb` when the bytes start with its magic, else `.gltf` JSON.
pub fn gltf(data: &[u8]) {
    scene_file(if data.starts_with(b"glTF") { "fuzz.glb" } else { "fuzz.gltf" }, data);
}

/// An image file (format guessed from its bytes: PNG, JPEG, Radiance HDR, OpenEXR), read the
/// three ways skyport reads images: checked texture/environment (every encoding), with alpha,
/// and unchecked for `compare`.
pub fn image(data: &[u8]) {
    let path = write_scratch("fuzz-image", data);
    for encoding in [ColorEncoding::Auto, ColorEncoding::Srgb, ColorEncoding::Linear] {
        if let Ok(decoded) = image_io::read_image_channels(&path, encoding) {
            let ok = |t: Rgb| t.is_finite() && t.min_element() >= 0.0;
            assert!(decoded.rgb.texels().all(ok), "read_image_channels let a NaN, infinite or negative texel through");
            assert_eq!(decoded.rgb.len(), decoded.rgb.width() as usize * decoded.rgb.height() as usize);
        }
    }
    let _ = image_io::read_image_alpha(&path);
    if let Ok((w, h, texels)) = image_io::read_rgb(&path) {
        assert_eq!(texels.len(), w as usize * h as usize);
    }
}

/// Writes `data` as `name` in the scratch folder and loads, builds and renders it.
fn scene_file(name: &str, data: &[u8]) {
    let path = write_scratch(name, data);
    if let Ok(desc) = load_scene(&path, &SceneLoadOptions::default()) {
        render_small(desc);
    }
}

/// Builds the scene (shrunk to at most 8 x 8 pixels) and renders 1 sample per pixel with the
/// mixture of portal and dome sampling when there are portals (`skyport render` defaults to
/// `auto`, whose pilot and 256^2 tables would cost more per input than all the rest).
fn render_small(mut desc: SceneDescription) {
    let film = &mut desc.film;
    if film.width > MAX_SIDE || film.height > MAX_SIDE || film.crop.is_some() {
        film.width = film.width.min(MAX_SIDE);
        film.height = film.height.min(MAX_SIDE);
        film.crop = None;
    }
    if desc.integrator.max_depth < 0 || desc.integrator.max_depth > MAX_DEPTH {
        desc.integrator.max_depth = MAX_DEPTH;
    }
    let Ok(scene) = Scene::build(desc, &BuildOptions::default()) else { return };
    let strategy = if scene.portals.is_empty() { DomeStrategy::DOME } else { DomeStrategy::Mix };
    let weight = scene.settings.portal_weight.filter(|w| (0.0..=1.0).contains(w)).unwrap_or(DEFAULT_PORTAL_WEIGHT);
    let options = IntegratorOptions { portal_pick: PortalPick::SolidAngleRadiance, portal_weight: weight, threads: 1, ..IntegratorOptions::new(strategy) };
    let Ok(integrator) = setup(&scene, &options) else { return };
    let settings = RenderSettings { spp: 1, seed: 0, threads: 1, integrator, sampler: Default::default() };
    if let Ok((image, _)) = render(&scene, &settings, &NoProgress) {
        assert!(image.pixels.iter().all(|p| p.is_finite()), "a NaN or infinity reached the film");
    }
}

/// Writes `data` to `name` in the scratch folder; returns its path.
fn write_scratch(name: &str, data: &[u8]) -> PathBuf {
    let path = scratch().join(name);
    std::fs::write(&path, data).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
    path
}

/// This process's scratch folder (in the temporary folder; set TMPDIR=/dev/shm for speed),
/// created on first use with the files scenes may reference.
fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("skyport-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("cannot create {}: {e}", dir.display()));
        let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("../crates/skyport/tests/fixtures");
        for (from, to) in [
            ("quad.obj", "quad.obj"),
            ("quad.ply", "quad.ply"),
            ("v3-materials-0.6.xml", "v3-materials-0.6.xml"),
            ("pbrt/box-room-geometry.pbrt", "box-room-geometry.pbrt"),
        ] {
            // Missing fixtures only make the seeds reach less; they are no reason to stop.
            let _ = std::fs::copy(fixtures.join(from), dir.join(to));
        }
        let texels: Vec<Rgb> = (0..8).map(|i| Rgb::new(i as f32 / 8.0, 0.5, 1.0 - i as f32 / 8.0)).collect();
        let _ = image_io::write_png(&dir.join("tex.png"), 4, 2, &texels, 0.0);
        let _ = image_io::write_exr(&dir.join("env.exr"), 4, 2, &texels);
        let _ = image_io::write_exr(&dir.join("env-square.exr"), 2, 2, &texels[..4]);
        std::fs::write(dir.join("env.hdr"), radiance_hdr(4, 2, &texels)).unwrap_or_else(|e| panic!("cannot write env.hdr: {e}"));
        dir
    })
}

/// A flat (uncompressed) Radiance HDR file of `texels`.
fn radiance_hdr(width: u32, height: u32, texels: &[Rgb]) -> Vec<u8> {
    let mut out = format!("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {height} +X {width}\n").into_bytes();
    for t in texels {
        let m = t.max_element();
        if m < 1e-32 {
            out.extend([0, 0, 0, 0]);
            continue;
        }
        let e = m.log2().floor() as i32 + 1;
        let scale = 256.0 / 2f32.powi(e);
        out.extend([(t.x * scale) as u8, (t.y * scale) as u8, (t.z * scale) as u8, (e + 128) as u8]);
    }
    out
}
