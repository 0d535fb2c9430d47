//! Plain meshes as scenes: the glTF export of box-room renders as its Mitsuba version (and so
//! does the same file as .glb), OBJ with `--env` / `--camera`, the glTF material mapping and
//! errors that name the file and line or node.

// The renderer crate's test helpers (rendering, shared scenes), one copy for both crates.
#[path = "../../skyport/tests/common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};

use glam::Vec3;
use skyport::image_io::write_png;
use skyport::materials::{Bsdf, Conductor, Diffuse, Texture};
use skyport::description::{DomeDesc, SceneDescription};
use skyport_loaders::load::{load_scene, CameraSpec, EnvSpec, SceneLoadOptions};
use skyport_loaders::mitsuba;
use skyport::Rgb;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/gltf")).join(name)
}

fn constant_env() -> SceneLoadOptions {
    SceneLoadOptions { env: Some(EnvSpec::Constant(Rgb::ONE)), ..Default::default() }
}



fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("skyport-mesh-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The same glTF as binary glTF: the JSON without the buffer's URI, then the buffer as the
/// BIN chunk (glTF 2.0 specification, section 4.4).
fn to_glb(gltf: &Path) -> Vec<u8> {
    let text = std::fs::read_to_string(gltf).unwrap();
    let start = text.find("\"uri\": \"data:application/octet-stream;base64,").expect("an embedded buffer");
    let b64_start = start + "\"uri\": \"data:application/octet-stream;base64,".len();
    let b64_end = b64_start + text[b64_start..].find('"').unwrap();
    let bin = decode_base64(&text[b64_start..b64_end]);
    // Drop `"byteLength": N, "uri": "..."`'s uri member (and the comma before it).
    let before = text[..start].trim_end().trim_end_matches(',').to_string();
    let mut json = (before + &text[b64_end + 1..]).into_bytes();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut bin = bin;
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

fn decode_base64(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64"),
    };
    let bytes: Vec<u8> = s.bytes().filter(|&c| c != b'=').map(val).collect();
    bytes
        .chunks(4)
        .flat_map(|c| {
            let n = c.iter().enumerate().fold(0u32, |a, (i, &v)| a | (v as u32) << (18 - 6 * i));
            let out = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
            out.into_iter().take(c.len() - 1)
        })
        .collect()
}

#[test]
#[ignore = "needs ../shared/scenes"]
fn box_room_gltf_and_glb_render_as_the_mitsuba_version() {
    let shared = common::shared_scenes();
    let mitsuba = mitsuba::load(&shared.join("box-room/scene.xml"), &mitsuba::LoadOptions::default()).unwrap();
    let gltf = load_scene(&fixture("box-room.gltf"), &constant_env()).unwrap();
    assert!(gltf.warnings.is_empty(), "{:?}", gltf.warnings);
    assert_eq!((gltf.film.width, gltf.film.height), (640, 480), "from the camera's aspect ratio");
    assert!(gltf.camera.to_world.abs_diff_eq(mitsuba.camera.to_world, 1e-5), "{} vs {}", gltf.camera.to_world, mitsuba.camera.to_world);
    assert!((gltf.camera.fov_degrees - 70.0).abs() < 1e-4);
    for m in &gltf.materials {
        assert!(matches!(m.bsdf, Bsdf::Diffuse(_)) && m.two_sided, "roughness 1, metallic 0: Lambertian");
    }
    // glTF carries no render settings: use the XML's filter and path length.
    let with_settings = |mut d: SceneDescription| {
        d.film.filter = mitsuba.film.filter;
        d.integrator = mitsuba.integrator;
        d
    };
    let a = common::render_at(with_settings(gltf), 32, 24, 16, 3);
    let b = common::render_at(mitsuba.clone(), 32, 24, 16, 3);
    let (rel, noise) = common::rel_mse_and_noise_level(&a, &b);
    eprintln!("box-room.gltf vs scene.xml: relMSE {rel:.3e}, independent-render level {noise:.3e}");
    assert!(rel < 0.1 * noise, "relMSE {rel:.3e} is not below a tenth of the noise level {noise:.3e}");

    let dir = temp_dir("glb");
    let glb = dir.join("box-room.glb");
    std::fs::write(&glb, to_glb(&fixture("box-room.gltf"))).unwrap();
    let g = common::render_at(with_settings(load_scene(&glb, &constant_env()).unwrap()), 32, 24, 16, 3);
    assert_eq!(g.pixels, a.pixels, "the .glb holds the same scene");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
#[ignore = "needs ../shared/scenes"]
fn obj_with_env_and_camera() {
    let shared = common::shared_scenes();
    let obj = shared.join("box-room/box-room.obj");
    // No camera: one framing the bounding box from outside, looking at its centre.
    let d = load_scene(&obj, &constant_env()).unwrap();
    assert_eq!(d.meshes[0].indices.len(), 24);
    let eye = d.camera.to_world.w_axis.truncate();
    let forward = d.camera.to_world.z_axis.truncate().normalize();
    assert!(eye.x > 4.0 && eye.y > 3.0 && eye.z > 4.0, "{eye}");
    assert!(forward.dot((Vec3::new(2.0, 1.5, 2.0) - eye).normalize()) > 0.9999);
    assert!(matches!(d.dome, Some(DomeDesc::Constant { radiance }) if radiance == Rgb::ONE));
    // --camera inside the room, like scene.xml's: the window is lit.
    let camera = CameraSpec::parse("0.6,1.4,0.6,3.2,1.0,3.0,0,1,0,70").unwrap();
    let options = SceneLoadOptions { camera: Some(camera), env: Some(EnvSpec::Constant(Rgb::splat(2.0))), ..Default::default() };
    let d = load_scene(&obj, &options).unwrap();
    let img = common::render_at(d, 16, 12, 4, 1);
    assert!(img.mean() > 0.05, "the room receives light: {}", img.mean());
    // Without --env a plain mesh gets a uniform dome of 1, with a warning.
    let d = load_scene(&obj, &SceneLoadOptions::default()).unwrap();
    assert!(d.warnings.iter().any(|w| w.message.contains("--env")), "{:?}", d.warnings);
}

/// Writes a one-triangle glTF with the given material JSON (and extra top-level members).
fn triangle_gltf(dir: &Path, name: &str, material: &str, extra: &str) -> PathBuf {
    // Positions (0,0,0) (1,0,0) (0,1,0) and uvs, little-endian f32, base64.
    let floats: [f32; 15] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0];
    let bytes: Vec<u8> = floats.iter().flat_map(|f| f.to_le_bytes()).collect();
    let b64 = encode_base64(&bytes);
    let text = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
 "nodes": [{{"name": "tri", "mesh": 0}}],
 "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "TEXCOORD_0": 1}}, "material": 0}}]}}],
 "materials": [{material}],
 "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}},
               {{"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}}],
 "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 36}}, {{"buffer": 0, "byteOffset": 36, "byteLength": 24}}],
 "buffers": [{{"byteLength": 60, "uri": "data:application/octet-stream;base64,{b64}"}}]{extra}}}"#
    );
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn encode_base64(bytes: &[u8]) -> String {
    const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16 | (*c.get(1).unwrap_or(&0) as u32) << 8 | *c.get(2).unwrap_or(&0) as u32;
        for i in 0..4 {
            if i <= c.len() {
                s.push(A[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

#[test]
fn gltf_materials_map_as_documented() {
    let dir = temp_dir("materials");
    let load = |material: &str| {
        let p = triangle_gltf(&dir, "m.gltf", material, "");
        load_scene(&p, &constant_env()).unwrap()
    };
    let d = load(r#"{"pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.6, 0.3, 1], "metallicFactor": 1, "roughnessFactor": 0.5}}"#);
    match &d.materials[0].bsdf {
        Bsdf::Conductor(Conductor { distribution: Some(distribution), eta, k, .. }) => {
            assert!((distribution.alpha_u - 0.25).abs() < 1e-6, "alpha = roughness^2");
            // Normal-incidence Fresnel reflectance ((eta-1)^2 + k^2) / ((eta+1)^2 + k^2) = F0.
            let f0 = ((*eta - 1.0) * (*eta - 1.0) + *k * *k) / ((*eta + 1.0) * (*eta + 1.0) + *k * *k);
            assert!((f0 - Rgb::new(0.9, 0.6, 0.3)).abs().max_element() < 1e-4, "{f0}");
        }
        other => panic!("metal: {other:?}"),
    }
    assert!(!d.materials[0].two_sided, "glTF materials are single-sided unless doubleSided");
    let d = load(r#"{"pbrMetallicRoughness": {"metallicFactor": 0, "roughnessFactor": 0.3}, "emissiveFactor": [1, 0.5, 0]}"#);
    assert!(matches!(&d.materials[0].bsdf, Bsdf::Plastic(p) if p.distribution().is_some_and(|d| (d.alpha_u - 0.09).abs() < 1e-6) && p.eta() == 1.5));
    assert_eq!(d.meshes[0].emission, Some(Rgb::new(1.0, 0.5, 0.0)));

    // A base colour texture file is read through image_io as sRGB; uv v is flipped to the
    // OBJ convention (glTF's v = 0 is the image's top row).
    write_png(&dir.join("red.png"), 2, 2, &[Rgb::new(1.0, 0.0, 0.0); 4], 0.0).unwrap();
    let p = triangle_gltf(
        &dir,
        "t.gltf",
        r#"{"pbrMetallicRoughness": {"metallicFactor": 0, "roughnessFactor": 1, "baseColorTexture": {"index": 0}, "baseColorFactor": [0.5, 1, 1, 1]}}"#,
        r#", "textures": [{"source": 0}], "images": [{"uri": "red.png"}]"#,
    );
    let d = load_scene(&p, &constant_env()).unwrap();
    match &d.materials[0].bsdf {
        Bsdf::Diffuse(Diffuse { reflectance: Texture::Bitmap(b) }) => assert!((b.get(0) - Rgb::new(0.5, 0.0, 0.0)).length() < 1e-6),
        other => panic!("{other:?}"),
    }
    assert_eq!(d.meshes[0].uvs.as_ref().unwrap()[2], glam::Vec2::new(0.0, 0.0));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn malformed_gltf_names_file_line_or_node() {
    let dir = temp_dir("errors");
    let bad_json = dir.join("bad.gltf");
    std::fs::write(&bad_json, "{\n  \"asset\": {\"version\": \"2.0\"},\n  \"nodes\": [ oops ]\n}\n").unwrap();
    let e = load_scene(&bad_json, &constant_env()).unwrap_err();
    assert!(e.0.file == bad_json && e.0.line == Some(3), "{e}");

    let p = triangle_gltf(&dir, "idx.gltf", "{}", "");
    let text = std::fs::read_to_string(&p).unwrap().replace(r#""material": 0}"#, r#""material": 0, "indices": 2}"#).replace(
        r#"{"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}"#,
        r#"{"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}, {"bufferView": 1, "componentType": 5125, "count": 3, "type": "SCALAR"}"#,
    );
    std::fs::write(&p, text).unwrap();
    let e = load_scene(&p, &constant_env()).unwrap_err();
    assert!(e.0.message.contains("node 0 'tri'") && e.0.message.contains("primitive 0") && e.0.message.contains("out of range"), "{e}");

    let missing = triangle_gltf(&dir, "missing.gltf", "{}", "");
    let text = std::fs::read_to_string(&missing).unwrap();
    let start = text.find("data:").unwrap();
    let end = start + text[start..].find('"').unwrap();
    std::fs::write(&missing, format!("{}nowhere.bin{}", &text[..start], &text[end..])).unwrap();
    let e = load_scene(&missing, &constant_env()).unwrap_err();
    assert!(e.0.message.contains("buffer 0") && e.0.message.contains("nowhere.bin"), "{e}");

    let e = load_scene(&dir.join("scene.fbx"), &constant_env()).unwrap_err();
    assert!(e.0.message.contains("unknown scene format"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
