//! The pbrt-v4 loader: box-room in pbrt's format renders as its Mitsuba version, pbrt's camera
//! orientation, portal lights, the directives and their errors, and fuzzing of the tokenizer
//! and parser (random bytes, token soup, every truncation of a valid file never panic).

// The renderer crate's test helpers (rendering, shared scenes), one copy for both crates.
#[path = "../../skyport/tests/common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Mat3, Vec2, Vec3};
use portal_sampling::rng::SplitMix64;
use skyport::film::Image;
use skyport::image_io::write_exr;
use skyport::lights::Dome;
use skyport::materials::{Bsdf, Conductor, Diffuse, MicrofacetKind, Plastic, Texture};
use skyport::description::{DomeDesc, SceneDescription};
use skyport_loaders::mitsuba;
use skyport_loaders::pbrt::envmap::equal_area_square_to_sphere;
use skyport_loaders::pbrt::tokenizer::Tokenizer;
use skyport_loaders::pbrt::{self, LoadOptions};
use skyport::scene::{BuildOptions, Scene};
use skyport::{Rgb, SceneError};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/pbrt")).join(name)
}

fn load_text(text: &str) -> Result<SceneDescription, SceneError> {
    pbrt::load_bytes(text.as_bytes(), &fixture("inline.pbrt"), &LoadOptions::default())
}



/// At equal seed and spp, the same scene renders with the same random numbers: the relMSE
/// must be far below what independent renders would show (a tenth of it).
fn assert_same_image(name: &str, a: &Image, b: &Image) -> f64 {
    let (rel, noise) = common::rel_mse_and_noise_level(a, b);
    eprintln!("{name}: relMSE {rel:.3e}, independent-render level {noise:.3e}");
    assert!(rel < 0.1 * noise, "{name}: relMSE {rel:.3e} is not below a tenth of the noise level {noise:.3e}");
    rel
}

#[test]
#[ignore = "needs ../shared/scenes"]
fn box_room_in_pbrt_renders_as_its_mitsuba_version() {
    let shared = common::shared_scenes();
    let mitsuba = mitsuba::load(&shared.join("box-room/scene.xml"), &mitsuba::LoadOptions::default()).unwrap();
    let pbrt = pbrt::load(&fixture("box-room.pbrt"), &LoadOptions::default()).unwrap();
    assert!(pbrt.warnings.is_empty(), "{:?}", pbrt.warnings);
    assert_eq!(pbrt.spp, 64);
    assert_eq!((pbrt.film.width, pbrt.film.height), (320, 240));
    assert_eq!(pbrt.integrator.max_depth, mitsuba.integrator.max_depth);
    assert!(pbrt.camera.to_world.abs_diff_eq(mitsuba.camera.to_world, 1e-6), "{} vs {}", pbrt.camera.to_world, mitsuba.camera.to_world);
    let tris = |d: &SceneDescription| d.meshes.iter().map(|m| m.indices.len()).sum::<usize>();
    assert_eq!(tris(&pbrt), tris(&mitsuba));
    let (a, b) = (common::render_at(pbrt, 32, 24, 16, 7), common::render_at(mitsuba.clone(), 32, 24, 16, 7));
    assert_same_image("box-room.pbrt vs scene.xml", &a, &b);

    // The test sees a mirrored camera: without the exporter's `Scale -1 1 1` pbrt shows the
    // room mirrored, and so must we.
    let text = std::fs::read_to_string(fixture("box-room.pbrt")).unwrap().replace("Scale -1 1 1", "");
    let mirrored = pbrt::load_bytes(text.as_bytes(), &fixture("box-room.pbrt"), &LoadOptions::default()).unwrap();
    let m = common::render_at(mirrored, 32, 24, 16, 7);
    let (rel, noise) = common::rel_mse_and_noise_level(&m, &b);
    assert!(rel > 10.0 * noise, "the mirrored room must differ: relMSE {rel:.3e}, noise {noise:.3e}");
}

/// pbrt-v4's camera space has +x on the image's right and +y up (book, section 5.2: raster
/// y runs down from screen y up; screen x = camera x / z). LookAt from the origin along +z
/// with up +y gives right = up x dir = +x: a red light at world +x must be on the right and a
/// green one at +y at the top.
#[test]
fn orientation_matches_pbrt() {
    let scene = |pre: &str| {
        format!(
            r#"{pre}
LookAt 0 0 0  0 0 1  0 1 0
Camera "perspective" "float fov" 60
Film "rgb" "integer xresolution" 48 "integer yresolution" 32
Integrator "path" "integer maxdepth" 0
WorldBegin
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [4 0 0]
  Translate 1.5 0 5
  Shape "sphere" "float radius" 0.6
AttributeEnd
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [0 4 0]
  Translate 0 1.2 5
  Shape "sphere" "float radius" 0.6
AttributeEnd
"#
        )
    };
    let centroid = |img: &Image, k: usize| {
        let (mut sx, mut sy, mut s) = (0.0, 0.0, 0.0);
        for y in 0..img.height {
            for x in 0..img.width {
                let v = img.pixel(x, y)[k] as f64;
                sx += v * (x as f64 + 0.5);
                sy += v * (y as f64 + 0.5);
                s += v;
            }
        }
        assert!(s > 0.0, "channel {k} is black");
        (sx / s / img.width as f64, sy / s / img.height as f64)
    };
    let img = common::render_at(load_text(&scene("")).unwrap(), 48, 32, 4, 1);
    let (rx, ry) = centroid(&img, 0);
    let (gx, gy) = centroid(&img, 1);
    assert!(rx > 0.6 && (ry - 0.5).abs() < 0.1, "red at ({rx:.2}, {ry:.2}) must be on the right");
    assert!((gx - 0.5).abs() < 0.1 && gy < 0.4, "green at ({gx:.2}, {gy:.2}) must be at the top");
    // An exporter's mirror moves red to the left.
    let img = common::render_at(load_text(&scene("Scale -1 1 1")).unwrap(), 48, 32, 4, 1);
    let (rx, _) = centroid(&img, 0);
    assert!(rx < 0.4, "with Scale -1 1 1 red at {rx:.2} must be on the left");
}

/// A square image in pbrt-v4's equal-area layout, bright (radiance `top`) where the map's
/// direction has z > 0.5 and `rest` elsewhere.
fn write_equal_area(path: &Path, n: u32, top: f32, rest: f32) {
    let mut px = Vec::new();
    for y in 0..n {
        for x in 0..n {
            let d = equal_area_square_to_sphere(Vec2::new((x as f32 + 0.5) / n as f32, (y as f32 + 0.5) / n as f32));
            px.push(Rgb::splat(if d.z > 0.5 { top } else { rest }));
        }
    }
    write_exr(path, n, n, &px).unwrap();
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("skyport-pbrt-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn portal_lights_with_one_map_are_one_dome_and_portals() {
    let dir = temp_dir("portals");
    for f in ["box-room-portals.pbrt", "box-room-geometry.pbrt"] {
        std::fs::copy(fixture(f), dir.join(f)).unwrap();
    }
    write_equal_area(&dir.join("sky-equal-area.exr"), 32, 3.0, 1.0);
    let desc = pbrt::load(&dir.join("box-room-portals.pbrt"), &LoadOptions::default()).unwrap();
    assert_eq!(desc.portals.len(), 2);
    assert_eq!(desc.portals[0].corners[0], Vec3::new(4.0, 0.9, 1.0));
    assert_eq!(desc.portals[1].corners[2], Vec3::new(2.0, 3.0, 2.5));
    assert!(desc.portals[0].origin.line == Some(18), "{:?}", desc.portals[0].origin);
    // `Rotate -90 1 0 0` takes the map's +z to world +y: the sky is bright overhead.
    let dome = Dome::new(desc.dome.as_ref().unwrap()).unwrap();
    let (up, side, down) = (dome.radiance(Vec3::Y).x, dome.radiance(Vec3::X).x, dome.radiance(-Vec3::Y).x);
    assert!((up - 3.0).abs() < 1e-3 && (side - 1.0).abs() < 1e-3 && (down - 1.0).abs() < 1e-3, "{up} {side} {down}");
    // Both portals face the camera's view of the room: no warnings about them.
    let scene = Scene::build(desc, &BuildOptions::default()).unwrap();
    assert!(scene.warnings.iter().all(|w| !w.message.contains("portal")), "{:?}", scene.warnings);
    assert_eq!(scene.portals.len(), 2);

    // Two different maps are refused.
    let text = std::fs::read_to_string(dir.join("box-room-portals.pbrt")).unwrap();
    let other = text.replacen("\"sky-equal-area.exr\"", "\"sky-equal-area.exr\" \"float scale\" 2", 1);
    let e = pbrt::load_bytes(other.as_bytes(), &dir.join("x.pbrt"), &LoadOptions::default()).unwrap_err();
    assert!(e.0.message.contains("only one environment") && e.0.line == Some(20), "{e}");
    // A lat-long (non-square) map is refused with the way out.
    write_exr(&dir.join("latlong.exr"), 8, 4, &[Rgb::ONE; 32]).unwrap();
    let ll = text.replace("sky-equal-area.exr", "latlong.exr");
    let e = pbrt::load_bytes(ll.as_bytes(), &dir.join("x.pbrt"), &LoadOptions::default()).unwrap_err();
    assert!(e.0.message.contains("not square") && e.0.message.contains("equal-area"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn directives_and_graphics_state() {
    let d = load_text(
        r#"
LookAt 0 0 -5  0 0 0  0 1 0
Camera "perspective" "float fov" 45 "float shutterclose" 1
Film "rgb" "integer xresolution" 40 "integer yresolution" 20 "float cropwindow" [0.25 0.75 0 0.5]
WorldBegin
CoordSysTransform "camera"
CoordinateSystem "cam"
Identity
Texture "checks" "spectrum" "constant" "rgb value" [0.1 0.2 0.3]
MakeNamedMaterial "gold" "string type" "conductor" "spectrum eta" "metal-Au-eta" "spectrum k" "metal-Au-k" "float roughness" 0.04
Material "diffuse" "texture reflectance" "checks"
ObjectBegin "tri"
  Shape "trianglemesh" "point3 P" [0 0 0 1 0 0 0 1 0]
ObjectEnd
AttributeBegin
  Translate 10 0 0
  ObjectInstance "tri"
  Scale -1 1 1
  ObjectInstance "tri"
AttributeEnd
AttributeBegin
  ReverseOrientation
  NamedMaterial "gold"
  Transform [1 0 0 0  0 1 0 0  0 0 1 0  0 0 7 1]
  Shape "bilinearmesh" "point3 P" [0 0 0 1 0 0 0 1 0 1 1 0]
  Attribute "shape" "float radius" 0.25
  Shape "sphere"
AttributeEnd
CoordSysTransform "cam"
Shape "disk" "float radius" 1
"#,
    )
    .unwrap();
    assert_eq!(d.warnings, vec![], "{:?}", d.warnings);
    let crop = d.film.crop.unwrap();
    assert_eq!((crop.offset_x, crop.offset_y, crop.width, crop.height), (10, 0, 20, 10));
    // World shapes come first (the patch, the disk), then the two flattened instances:
    // translated, then translated and mirrored (kept front-facing +z by the handedness rule).
    let normal = |m: &skyport::description::MeshDesc, t: usize| {
        let [a, b, c] = m.indices[t].map(|i| m.positions[i as usize]);
        (b - a).cross(c - a).normalize()
    };
    let (patch, disk, inst) = (&d.meshes[0], &d.meshes[1], &d.meshes[2..]);
    assert_eq!(inst[0].positions[1], Vec3::new(11.0, 0.0, 0.0));
    assert_eq!(inst[1].positions[1], Vec3::new(9.0, 0.0, 0.0));
    assert!((normal(&inst[0], 0) - Vec3::Z).length() < 1e-6 && (normal(&inst[1], 0) - Vec3::Z).length() < 1e-6);
    // `Transform` is column-major (pbrt-v4 transposes it): translation by z = 7.
    // ReverseOrientation flips the patch's front side to -z and the sphere's normals.
    assert_eq!(patch.positions[0], Vec3::new(0.0, 0.0, 7.0));
    assert!((normal(patch, 0) + Vec3::Z).length() < 1e-6 && (normal(patch, 1) + Vec3::Z).length() < 1e-6);
    assert_eq!(d.spheres.len(), 1);
    assert!(d.spheres[0].flip_normals && (d.spheres[0].radius - 0.25).abs() < 1e-6, "Attribute radius");
    assert_eq!(d.spheres[0].center, Vec3::new(0.0, 0.0, 7.0));
    match &d.materials[patch.material as usize].bsdf {
        Bsdf::Conductor(Conductor { distribution: Some(distribution), eta, .. }) => {
            assert!((distribution.alpha_u - 0.2).abs() < 1e-6, "alpha = sqrt(roughness)");
            assert_eq!(*eta, skyport::materials::conductor_ior("Au").unwrap().0);
        }
        other => panic!("gold: {other:?}"),
    }
    match &d.materials[inst[0].material as usize].bsdf {
        Bsdf::Diffuse(Diffuse { reflectance: Texture::Constant(c) }) => assert_eq!(*c, Rgb::new(0.1, 0.2, 0.3)),
        other => panic!("textured diffuse: {other:?}"),
    }
    // The disk sits in the camera's coordinate system: centred on the eye, facing the view.
    let centre = disk.positions.iter().copied().sum::<Vec3>() / disk.positions.len() as f32;
    assert!((centre - Vec3::new(0.0, 0.0, -5.0)).length() < 0.05, "{centre}");
    let n = normal(disk, 0);
    assert!((Mat3::from_mat4(d.camera.to_world) * Vec3::Z - Vec3::Z).length() < 1e-6 && n.z.abs() > 0.999, "{n}");
}

#[test]
fn malformed_input_names_file_and_line() {
    let cases: &[(&str, u32, &str)] = &[
        ("WorldBegin\n\nShape \"sphere\" \"float radius\" [1\n", 3, "not closed"),
        ("WorldBegin\nShape \"sphere\"\n  \"float radius\" \"big\"\n", 3, "expected a number"),
        ("WorldBegin\nShape \"sphere\" \"float\" 1\n", 2, "type name"),
        ("WorldBegin\nShape \"sphere\" \"flaot radius\" 1\n", 2, "unknown parameter type"),
        ("WorldBegin\nShape \"sphere\" \"integer radius\" 1\n", 2, "wrong type"),
        ("WorldBegin\nFrobnicate\n", 2, "unknown directive"),
        ("Shape \"sphere\"\n", 1, "after WorldBegin"),
        ("WorldBegin\nCamera \"perspective\"\n", 2, "before WorldBegin"),
        ("WorldBegin\n\nNamedMaterial \"nope\"\nShape \"sphere\"\n", 3, "no MakeNamedMaterial"),
        ("WorldBegin\nShape \"cone\"\n", 2, "not supported"),
        ("WorldBegin\nLightSource \"spot\"\n", 2, "not supported"),
        ("WorldBegin\nShape \"trianglemesh\" \"point3 P\" [0 0 0 1 0 0 0 1 0] \"integer indices\" [0 1 3]\n", 2, "out of range"),
        ("WorldBegin\nShape \"trianglemesh\" \"point3 P\" [0 0 0 1 0 0 0 1 0] \"normal N\" [0 0 1]\n", 2, "normals for 3"),
        ("\n\"dangling", 2, "unterminated"),
        ("WorldBegin\nMaterial \"diffuse\" \"rgb reflectance\" [2 0 0]\nShape \"sphere\"\n", 2, "[0, 1]"),
        ("WorldBegin\nInclude \"missing.pbrt\"\n", 2, "cannot read"),
        ("WorldBegin\nObjectInstance \"ghost\"\n", 2, "no object"),
        ("Scale 0 1 1\n", 1, "singular"),
        ("WorldBegin\nAttributeBegin\nTransformEnd\n", 3, "does not match"),
        ("WorldBegin\nShape \"sphere\" \"bool alpha\" maybe\n", 2, "true or false"),
    ];
    for (text, line, want) in cases {
        let e = load_text(text).unwrap_err();
        assert_eq!(e.0.line, Some(*line), "{text:?}: {e}");
        assert!(e.0.file.ends_with("inline.pbrt"), "{text:?}: {e}");
        assert!(e.0.message.contains(want), "{text:?}: '{e}' should mention '{want}'");
    }
    // An error inside an included file names that file.
    let dir = temp_dir("include");
    std::fs::write(dir.join("inner.pbrt"), "Shape \"sphere\"\n\n  \"float radius\" [ 1 2 ]\n").unwrap();
    let e = pbrt::load_bytes(b"WorldBegin\nInclude \"inner.pbrt\"\n", &dir.join("main.pbrt"), &LoadOptions::default()).unwrap_err();
    assert!(e.0.file.ends_with("inner.pbrt") && e.0.line == Some(3), "{e}");
    // Unsupported parameters are warnings naming file and line.
    let d = load_text("WorldBegin\nShape \"sphere\"\n \"float wobble\" 3\n").unwrap();
    assert!(d.warnings.iter().any(|w| w.line == Some(3) && w.message.contains("wobble")), "{:?}", d.warnings);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Emitters: blackbody and rgb area lights, imaging ratio, coateddiffuse.
#[test]
fn emitters_and_materials_map_as_documented() {
    let d = load_text(
        r#"Camera "perspective" "float shutterclose" 2
Film "rgb" "float iso" 50
WorldBegin
LightSource "infinite" "blackbody L" 6504 "float scale" 2
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [1 2 3] "float scale" 0.5
  Material "coateddiffuse" "rgb reflectance" [0.2 0.3 0.4] "float roughness" 0.09
  Shape "disk"
AttributeEnd
"#,
    )
    .unwrap();
    // exposure 2 x iso 50 / 100 = 1: the emitters keep their values.
    assert!((d.meshes[0].emission.unwrap() - Rgb::new(0.5, 1.0, 1.5)).length() < 1e-6);
    match &d.dome {
        Some(DomeDesc::Constant { radiance }) => {
            assert!((skyport::spectrum::luminance(*radiance) - 2.0).abs() < 0.05, "{radiance}");
            assert!((radiance.x - radiance.z).abs() < 0.2, "6504 K is near white: {radiance}");
        }
        other => panic!("{other:?}"),
    }
    match &d.materials[d.meshes[0].material as usize].bsdf {
        Bsdf::Plastic(p @ Plastic { nonlinear, .. }) if p.distribution().is_some() => {
            assert!((p.distribution().unwrap().alpha_u - 0.3).abs() < 1e-6 && p.eta() == 1.5 && *nonlinear);
        }
        other => panic!("{other:?}"),
    }
    assert!(d.warnings.iter().any(|w| w.message.contains("coateddiffuse")), "the approximation is reported");
}

/// `mix` becomes a blend of the two named materials, a rough `dielectric` a GGX rough
/// dielectric; a `mix` that contains itself is a located error.
#[test]
fn mix_and_rough_dielectric_map_onto_blend_and_roughdielectric() {
    let d = load_text(
        r#"Camera "perspective"
WorldBegin
MakeNamedMaterial "glass" "string type" "dielectric" "float eta" 1.5 "float roughness" 0.04
MakeNamedMaterial "red" "string type" "diffuse" "rgb reflectance" [0.8 0.1 0.1]
MakeNamedMaterial "both" "string type" "mix" "string materials" ["red" "glass"] "float amount" 0.3
NamedMaterial "both"
Shape "disk"
"#,
    )
    .unwrap();
    match &d.materials[d.meshes[0].material as usize].bsdf {
        Bsdf::Blend(b) => {
            assert!(matches!(b.weight, Texture::Constant(w) if (w.x - 0.3).abs() < 1e-6));
            assert!(matches!(&b.first.bsdf, Bsdf::Diffuse(_)));
            match &b.second.bsdf {
                // roughness 0.04 remapped: alpha = sqrt(0.04) = 0.2.
                Bsdf::Dielectric(g) => {
                    let m = g.distribution.expect("rough");
                    assert!(m.kind == MicrofacetKind::Ggx && (m.alpha_u - 0.2).abs() < 1e-6 && g.eta == 1.5);
                }
                other => panic!("{other:?}"),
            }
        }
        other => panic!("{other:?}"),
    }
    let e = load_text(
        r#"Camera "perspective"
WorldBegin
MakeNamedMaterial "loop" "string type" "mix" "string materials" ["loop" "loop"]
NamedMaterial "loop"
Shape "disk"
"#,
    )
    .unwrap_err();
    assert!(e.to_string().contains("contains itself") && e.0.line == Some(3), "{e}");
}

// --- Fuzzing: never panic, always a located error or a scene. ---

/// Runs the tokenizer and the whole loader on `bytes`; a panic fails the test, naming the
/// input (catch_unwind only reports it).
fn must_not_panic(bytes: &[u8], what: &str) {
    let path = fixture("fuzz.pbrt");
    let result = std::panic::catch_unwind(|| {
        let mut t = Tokenizer::new(bytes, Arc::from(path.as_path()));
        while let Ok(Some(_)) = t.next() {}
        if let Err(e) = pbrt::load_bytes(bytes, &path, &LoadOptions::default()) {
            assert!(e.0.file == path || e.0.file.starts_with(fixture("")), "error about an unexpected file: {e}");
        }
    });
    assert!(result.is_ok(), "{what}: panicked on input {:?}", String::from_utf8_lossy(&bytes[..bytes.len().min(300)]));
}

#[test]
fn fuzz_random_bytes_never_panic() {
    let mut rng = SplitMix64(1);
    let alphabet = b"[]\"\\#\n \t.-+e0123456789abcxyzSWAT";
    for i in 0..3000 {
        let len = rng.below(120);
        let bytes: Vec<u8> = (0..len)
            .map(|_| if i % 2 == 0 { rng.next_u64() as u8 } else { alphabet[rng.below(alphabet.len())] })
            .collect();
        must_not_panic(&bytes, "random bytes");
    }
}

#[test]
fn fuzz_token_soup_never_panics() {
    const WORDS: &[&str] = &[
        "WorldBegin", "AttributeBegin", "AttributeEnd", "TransformBegin", "TransformEnd", "ObjectBegin", "ObjectEnd",
        "ObjectInstance", "Shape", "Material", "MakeNamedMaterial", "NamedMaterial", "Texture", "LightSource",
        "AreaLightSource", "Camera", "Film", "Sampler", "Integrator", "PixelFilter", "Translate", "Scale", "Rotate", "LookAt",
        "Transform", "ConcatTransform", "CoordinateSystem", "CoordSysTransform", "ReverseOrientation", "Identity",
        "Attribute", "ActiveTransform", "Import", "Include", "[", "]", "0", "1", "-1", "2.5", "1e30", "-0", "true", "false",
        "\"sphere\"", "\"trianglemesh\"", "\"bilinearmesh\"", "\"disk\"", "\"plymesh\"", "\"diffuse\"", "\"conductor\"",
        "\"infinite\"", "\"perspective\"", "\"rgb\"", "\"float radius\"", "\"point3 P\"", "\"integer indices\"",
        "\"normal N\"", "\"rgb L\"", "\"point3 portal\"", "\"string type\"", "\"texture reflectance\"", "\"float fov\"",
        "\"imagemap\"", "\"spectrum\"", "\"float\"", "\"shape\"", "\"camera\"", "\"a\"", "\"\"", "\"x y z\"",
    ];
    let mut rng = SplitMix64(2);
    for _ in 0..3000 {
        let n = rng.below(60);
        let mut text = String::from(if rng.below(2) == 0 { "WorldBegin\n" } else { "" });
        for _ in 0..n {
            text.push_str(WORDS[rng.below(WORDS.len())]);
            text.push(if rng.below(5) == 0 { '\n' } else { ' ' });
        }
        must_not_panic(text.as_bytes(), "token soup");
    }
}

#[test]
fn fuzz_every_truncation_of_a_valid_file_never_panics() {
    let geometry = std::fs::read_to_string(fixture("box-room-geometry.pbrt")).unwrap();
    let main = std::fs::read_to_string(fixture("box-room.pbrt")).unwrap();
    let text = main.replace("Include \"box-room-geometry.pbrt\"", &geometry)
        + "AttributeBegin\n  Texture \"t\" \"float\" \"constant\" \"float value\" 0.5\n  Shape \"sphere\" \"texture alpha\" \"t\"\n\
           ObjectBegin \"o\"\n Shape \"disk\"\nObjectEnd\nObjectInstance \"o\"\nAttributeEnd\n";
    assert!(pbrt::load_bytes(text.as_bytes(), &fixture("fuzz.pbrt"), &LoadOptions::default()).is_ok());
    let bytes = text.as_bytes();
    for cut in 0..bytes.len() {
        must_not_panic(&bytes[..cut], &format!("truncation at byte {cut}"));
    }
}

/// pbrt-v4's `Sampler` is read as what it names: `independent` as independent, pbrt's
/// Sobol samplers as ours, its other stratified and low-discrepancy designs as ours with a
/// warning; no `Sampler` leaves the choice to the renderer (its default, Sobol).
#[test]
fn sampler_types_map_to_sampler_kinds() {
    use skyport::sampler::SamplerKind;
    for (line, expected, warning) in [
        (r#"Sampler "independent" "integer pixelsamples" 8"#, Some(SamplerKind::Independent), false),
        (r#"Sampler "zsobol" "integer pixelsamples" 8"#, Some(SamplerKind::Sobol), false),
        (r#"Sampler "halton" "integer pixelsamples" 8"#, Some(SamplerKind::Sobol), true),
        (r#"Sampler "stratified" "integer xsamples" 2 "integer ysamples" 4"#, Some(SamplerKind::Sobol), true),
        ("", None, false),
    ] {
        let d = load_text(&format!("{line}\nWorldBegin\nShape \"trianglemesh\" \"point3 P\" [0 0 0 1 0 0 0 1 0]\n")).expect("loads");
        assert_eq!(d.sampler, expected, "{line}");
        assert_eq!(d.spp, if line.is_empty() { 16 } else { 8 }, "{line}");
        let warned = d.warnings.iter().any(|w| w.message.contains("Sampler \""));
        assert_eq!(warned, warning, "{line}: {:?}", d.warnings);
    }
}
