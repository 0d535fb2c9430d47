//! Scene loading: the shared scenes (exact counts, portals and warnings), the Mitsuba dialects
//! and features on small fixtures, and one test per kind of bad input (each asserting that the
//! error names the file, the line and what is wrong).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use skyport::image_io::{self, ColorEncoding, ImageError};
use skyport::materials::{Bsdf, Conductor, Dielectric, Diffuse, MicrofacetKind, Plastic, Texture};
use skyport::description::{DomeDesc, FilterDesc, FovAxis, SceneDescription};
use skyport_loaders::mitsuba::{load, LoadOptions};
use skyport_loaders::mesh::{obj, ply};
use skyport::{Rgb, SceneError};

// ---------------------------------------------------------------------------------------------
// helpers

/// `../shared/scenes` beside the repository; the tests that need it are ignored by default
/// and fail without it (CI runs them with `--include-ignored`).
fn shared() -> PathBuf {
    let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/scenes"));
    assert!(p.is_dir(), "{} not found: this test needs ../shared/scenes beside the repository", p.display());
    p
}

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures")).join(name)
}

/// A fresh directory under the system temp dir, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        let p = std::env::temp_dir().join(format!("skyport-scene-loading-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }
    fn write(&self, name: &str, content: impl AsRef<[u8]>) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, content).unwrap();
        p
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

const IDENTITY: [f32; 16] = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];

const QUAD_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";

/// A valid Mitsuba 3 scene with `body` inserted after the sensor.
fn scene_v3(film: &str, body: &str) -> String {
    scene_v3_sensor(film, "", body)
}

/// [`scene_v3`] with `sensor` (a sampler, say) inserted in the sensor after the film.
fn scene_v3_sensor(film: &str, sensor: &str, body: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <film type="hdrfilm">
{film}
        </film>
{sensor}
    </sensor>
{body}
</scene>
"#
    )
}

const FILM: &str = r#"            <integer name="width" value="8"/>
            <integer name="height" value="8"/>"#;

const SHAPE: &str = r#"    <shape type="obj">
        <string name="filename" value="quad.obj"/>
    </shape>"#;

/// 1-based line of the first occurrence of `needle` in `text`.
fn line_of(text: &str, needle: &str) -> u32 {
    let pos = text.find(needle).unwrap_or_else(|| panic!("{needle} not in text"));
    text[..pos].matches('\n').count() as u32 + 1
}

fn load_ok(path: &Path) -> SceneDescription {
    load(path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{} should load: {e}", path.display()))
}

fn load_err(path: &Path, options: &LoadOptions) -> SceneError {
    match load(path, options) {
        Ok(_) => panic!("{} should not load", path.display()),
        Err(e) => e,
    }
}

/// The error names `file`, `line` (when given) and contains every piece of `what`.
fn assert_error(e: &SceneError, file: &Path, line: Option<u32>, what: &[&str]) {
    let d = &e.0;
    assert_eq!(d.file, file, "error names the wrong file: {e}");
    assert_eq!(d.line, line, "error names the wrong line: {e}");
    for w in what {
        assert!(d.message.contains(w), "error message lacks {w:?}: {e}");
    }
    // The displayed form carries file and line too.
    let shown = e.to_string();
    assert!(shown.starts_with(&file.display().to_string()), "{shown}");
    if let Some(l) = line {
        assert!(shown.contains(&format!(":{l}:")), "{shown}");
    }
}

/// The warnings are exactly `expected` (file name, line, message fragment), in any order.
fn assert_warnings(scene: &SceneDescription, expected: &[(&str, u32, &str)]) {
    let got: Vec<String> = scene.warnings.iter().map(|w| w.to_string()).collect();
    assert_eq!(scene.warnings.len(), expected.len(), "warnings: {got:#?}");
    for (file, line, fragment) in expected {
        assert!(
            scene.warnings.iter().any(|w| w.file.file_name().is_some_and(|f| f == *file)
                && w.line == Some(*line)
                && w.message.contains(fragment)),
            "missing warning {file}:{line}: {fragment}; got {got:#?}"
        );
    }
}

fn triangles(scene: &SceneDescription) -> usize {
    scene.meshes.iter().map(|m| m.indices.len()).sum()
}

fn assert_close(a: Rgb, b: Rgb, tol: f32) {
    assert!((a - b).abs().max_element() <= tol, "{a} != {b}");
}

fn assert_corners(got: &[Rgb; 4], want: [[f32; 3]; 4]) {
    for (g, w) in got.iter().zip(want) {
        assert_close(*g, Rgb::from_array(w), 1e-4 * (1.0 + Rgb::from_array(w).abs().max_element()));
    }
}

// ---------------------------------------------------------------------------------------------
// shared scenes

#[test]
#[ignore = "needs ../shared/scenes"]
fn box_room_loads() {
    let s = shared();
    let scene = load_ok(&s.join("box-room/scene.xml"));
    assert_eq!(triangles(&scene), 24);
    assert_eq!(scene.meshes.len(), 3);
    assert_eq!((scene.film.width, scene.film.height), (320, 240));
    assert_eq!(scene.film.filter, FilterDesc::Box);
    assert_eq!(scene.spp, 64);
    assert_eq!(scene.integrator.max_depth, 8);
    assert_eq!(scene.camera.fov_axis, FovAxis::Y);
    assert_eq!(scene.camera.fov_degrees, 70.0);
    assert!(matches!(scene.dome, Some(DomeDesc::Constant { radiance }) if radiance == Rgb::ONE));
    assert!(scene.portals.is_empty());
    for m in &scene.materials {
        assert!(m.two_sided && matches!(m.bsdf, Bsdf::Diffuse(_)));
    }
    assert_warnings(&scene, &[]);
}

#[test]
#[ignore = "needs ../shared/scenes"]
fn box_room_with_portals() {
    let s = shared();
    let scene = load_ok(&s.join("box-room/scene-with-portals.xml"));
    assert_eq!(triangles(&scene), 24);
    assert_eq!(scene.portals.len(), 2);
    // box-room/SOURCE.md, counter-clockwise seen from inside.
    assert_corners(&scene.portals[0].corners, [[4.0, 0.9, 1.0], [4.0, 0.9, 3.0], [4.0, 2.1, 3.0], [4.0, 2.1, 1.0]]);
    assert_corners(&scene.portals[1].corners, [[1.0, 3.0, 1.5], [2.0, 3.0, 1.5], [2.0, 3.0, 2.5], [1.0, 3.0, 2.5]]);
    assert!(scene.portals[0].origin.file.ends_with("box-room/portals.xml"));
    assert_warnings(&scene, &[]);
}

#[test]
#[ignore = "needs ../shared/scenes"]
fn sponza_loads_fast() {
    let s = shared();
    let t = std::time::Instant::now();
    let scene = load_ok(&s.join("sponza/scene.xml"));
    let elapsed = t.elapsed();
    // sponza/SOURCE.md: meshes/ = sponza.obj split by material, 262,267 triangles; no banner.
    assert_eq!(triangles(&scene), 262_267);
    assert_eq!(scene.meshes.len(), 27);
    assert_eq!((scene.film.width, scene.film.height), (640, 360));
    assert_eq!(scene.camera.fov_axis, FovAxis::Y);
    let masked = scene.materials.iter().filter(|m| m.opacity.is_some()).count();
    assert_eq!(masked, 3, "leaf, chain, Material__57 are masked");
    assert_warnings(&scene, &[]);
    // Release builds load in well under a second on two cores; allow slack for debug/loaded CI.
    let limit = if cfg!(debug_assertions) { 30.0 } else { 3.0 };
    assert!(elapsed.as_secs_f64() < limit, "sponza took {elapsed:?}");
    eprintln!("sponza loaded in {elapsed:?}");
}

#[test]
#[ignore = "needs ../shared/scenes"]
fn sponza_with_portals() {
    let s = shared();
    let scene = load_ok(&s.join("sponza/scene-with-portals.xml"));
    assert_eq!(triangles(&scene), 262_267);
    assert_eq!(scene.portals.len(), 1);
    assert_corners(
        &scene.portals[0].corners,
        [[-1015.0, 1305.0, -270.0], [885.0, 1305.0, -270.0], [885.0, 1305.0, 196.0], [-1015.0, 1305.0, 196.0]],
    );
    // Counter-clockwise seen from below: the normal points down into the atrium.
    let c = &scene.portals[0].corners;
    let n = (c[1] - c[0]).cross(c[3] - c[0]).normalize();
    assert_close(n, Rgb::new(0.0, -1.0, 0.0), 1e-6);
    assert_warnings(&scene, &[]);
}

#[test]
#[ignore = "needs ../shared/scenes"]
fn sponza_textures_are_cached() {
    let s = shared();
    let scene = load_ok(&s.join("sponza/scene.xml"));
    let mut bitmaps = Vec::new();
    for m in &scene.materials {
        if let Bsdf::Diffuse(Diffuse { reflectance: Texture::Bitmap(b) }) = &m.bsdf {
            assert!(b.width() > 0 && b.len() == (b.width() * b.height()) as usize);
            bitmaps.push(b.clone());
        }
    }
    assert!(bitmaps.len() >= 20);
    // The opacity maps are grey and in [0, 1].
    for m in &scene.materials {
        if let Some(Texture::Bitmap(b)) = &m.opacity {
            assert!(b.texels().all(|t| t.x == t.y && t.y == t.z && (0.0..=1.0).contains(&t.x)));
        }
    }
}

#[test]
#[ignore = "needs ../shared/scenes"]
fn living_room_0_6_dialect() {
    let s = shared();
    let path = s.join("living-room/scene.xml");
    let scene = load_ok(&path);
    assert_eq!(triangles(&scene), 143_163);
    assert_eq!(scene.meshes.len(), 65);
    assert_eq!((scene.film.width, scene.film.height), (1280, 720));
    assert_eq!(scene.camera.fov_axis, FovAxis::X);
    assert_eq!(scene.camera.fov_degrees, 90.0);
    assert_eq!(scene.spp, 100, "sampleCount default of the file");
    assert_eq!(scene.integrator.max_depth, 65, "maxDepth of the SPPM block");
    // 16 shapes have faceNormals.
    assert_eq!(scene.meshes.iter().filter(|m| m.normals.is_none()).count(), 16);
    match &scene.dome {
        Some(DomeDesc::EnvMap { image, scale, to_world, source }) => {
            assert_eq!((image.width(), image.height()), (2048, 1024));
            assert_eq!(*scale, 1.0);
            assert!(source.ends_with("textures/Sky 19.exr"));
            // Rotation by 90 degrees about +Y: local +X -> world -Z, local +Z -> world +X.
            assert_close(to_world.transform_vector3(Rgb::X), Rgb::new(0.0, 0.0, -1.0), 1e-6);
            assert_close(to_world.transform_vector3(Rgb::Z), Rgb::new(1.0, 0.0, 0.0), 1e-6);
        }
        other => panic!("expected an envmap, got {other:?}"),
    }
    // BrushedStainlessSteel: roughconductor, ggx, alpha 0.02, extEta 1.
    assert!(scene.materials.iter().any(|m| matches!(&m.bsdf,
        Bsdf::Conductor(Conductor { distribution: Some(distribution), eta, .. })
            if distribution.kind == MicrofacetKind::Ggx && distribution.alpha_u == 0.02
                && (eta.x - 1.65746).abs() < 1e-5)));
    let src = std::fs::read_to_string(&path).unwrap();
    assert_warnings(
        &scene,
        &[
            ("scene.xml", line_of(&src, "<integrator type=\"$method\">"), "integrator \"sppm\" not supported"),
            ("scene.xml", line_of(&src, "<bsdf type=\"roughdiffuse\""), "Oren–Nayar not implemented, using Lambertian"),
            ("scene.xml", line_of(&src, "<texture name=\"opacity\""), "opacity taken from the colour's luminance"),
        ],
    );
}

#[test]
#[ignore = "needs ../shared/scenes"]
fn living_room_with_portals() {
    let s = shared();
    let scene = load_ok(&s.join("living-room/scene-with-portals.xml"));
    assert_eq!(triangles(&scene), 143_163);
    assert_eq!((scene.film.width, scene.film.height), (320, 180));
    assert_eq!(scene.integrator.max_depth, 8);
    assert_eq!(scene.spp, 64);
    assert_eq!(scene.portals.len(), 5);
    // living-room/SOURCE.md corners (W1, W3 given there; W2, W4, F from the table).
    assert_corners(&scene.portals[0].corners, [[0.0, 0.0, -3.023], [0.0, 2.49, -3.023], [0.0, 2.49, -2.043], [0.0, 0.0, -2.043]]);
    assert_corners(&scene.portals[1].corners, [[0.0, 0.0, -1.078], [0.0, 2.49, -1.078], [0.0, 2.49, -0.098], [0.0, 0.0, -0.098]]);
    assert_corners(&scene.portals[2].corners, [[0.255, 0.0, 0.0], [0.255, 2.49, 0.0], [1.27, 2.49, 0.0], [1.27, 0.0, 0.0]]);
    assert_corners(&scene.portals[3].corners, [[2.5, 0.0, 0.0], [2.5, 2.49, 0.0], [3.5, 2.49, 0.0], [3.5, 0.0, 0.0]]);
    assert_corners(&scene.portals[4].corners, [[1.33, 0.0, 0.0], [1.33, 0.9, 0.0], [2.45, 0.9, 0.0], [2.45, 0.0, 0.0]]);
    let src = std::fs::read_to_string(s.join("living-room/scene-320x180.xml")).unwrap();
    assert_warnings(
        &scene,
        &[("scene-320x180.xml", line_of(&src, "<texture name=\"opacity\""), "opacity taken from the colour's luminance")],
    );
}

#[test]
#[ignore = "needs ../shared/scenes"]
fn classroom_needs_env_override() {
    let s = shared();
    let path = s.join("classroom/scene.xml");
    let src = std::fs::read_to_string(&path).unwrap();
    let sunsky_line = line_of(&src, "<emitter type=\"sunsky\"");

    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &path, Some(sunsky_line), &["sunsky is not supported: pass --env FILE", "env/", ".hdr"]);

    let env = s.join("env/kloofendal_48d_partly_cloudy_puresky_1k.hdr");
    let options = LoadOptions { env_override: Some(env.clone()), ..Default::default() };
    let scene = load(&path, &options).unwrap();
    assert_eq!(triangles(&scene), 103_832);
    assert_eq!(scene.meshes.len(), 79);
    assert_eq!(scene.integrator.max_depth, 17);
    match &scene.dome {
        Some(DomeDesc::EnvMap { image, source, to_world, .. }) => {
            assert_eq!((image.width(), image.height()), (1024, 512));
            assert_eq!(source, &env);
            assert_eq!(to_world.to_cols_array(), IDENTITY);
        }
        other => panic!("expected the --env map, got {other:?}"),
    }
    // ChairStainless: a smooth conductor with explicit eta and k (extEta 1).
    assert!(scene.materials.iter().any(|m| matches!(&m.bsdf, Bsdf::Conductor(Conductor { distribution: None, eta, k, .. })
        if (eta.x - 1.65746).abs() < 1e-5 && (k.z - 4.837).abs() < 1e-5)));
    assert_warnings(
        &scene,
        &[
            ("scene.xml", line_of(&src, "<integrator type=\"$method\">"), "integrator \"sppm\" not supported"),
            ("scene.xml", sunsky_line, "sunsky is not supported: replaced by the environment map"),
        ],
    );
}

#[test]
#[ignore = "needs ../shared/scenes"]
fn env_override_replaces_constant_and_envmap() {
    let s = shared();
    let env = s.join("env/blender_city_1k.exr");
    let options = LoadOptions { env_override: Some(env.clone()), ..Default::default() };
    let scene = load(&s.join("box-room/scene.xml"), &options).unwrap();
    assert!(matches!(&scene.dome, Some(DomeDesc::EnvMap { source, .. }) if *source == env));
    assert_eq!(scene.warnings.len(), 1);
    assert!(scene.warnings[0].message.contains("constant emitter replaced by the environment map"));
    // The living room's envmap keeps its rotation; only the file changes.
    let scene = load(&s.join("living-room/scene-with-portals.xml"), &options).unwrap();
    match &scene.dome {
        Some(DomeDesc::EnvMap { source, to_world, .. }) => {
            assert_eq!(source, &env);
            assert_close(to_world.transform_vector3(Rgb::X), Rgb::new(0.0, 0.0, -1.0), 1e-6);
        }
        other => panic!("{other:?}"),
    }
}

// ---------------------------------------------------------------------------------------------
// dialects and features (fixtures)

#[test]
fn legacy_names_map_to_mitsuba_3() {
    let path = fixture("legacy-0.6.xml");
    let scene = load_ok(&path);
    let src = std::fs::read_to_string(&path).unwrap();
    assert_eq!(scene.spp, 16);
    assert_eq!(scene.integrator.max_depth, 5);
    assert_eq!(scene.integrator.rr_depth, 3);
    assert!(scene.integrator.hide_emitters);
    assert_eq!(scene.camera.fov_axis, FovAxis::Y);
    assert_eq!(scene.film.filter, FilterDesc::Gaussian { stddev: 0.25 });
    let crop = scene.film.crop.expect("crop");
    assert_eq!((crop.offset_x, crop.offset_y, crop.width, crop.height), (8, 4, 16, 12));
    // lookAt from (1, 2, 3) towards -Z with up +Y: left = -X, up = +Y, dir = -Z.
    let m = scene.camera.to_world;
    assert_close(m.transform_vector3(Rgb::X), Rgb::new(-1.0, 0.0, 0.0), 1e-6);
    assert_close(m.transform_vector3(Rgb::Y), Rgb::new(0.0, 1.0, 0.0), 1e-6);
    assert_close(m.transform_vector3(Rgb::Z), Rgb::new(0.0, 0.0, -1.0), 1e-6);
    assert_close(m.transform_point3(Rgb::ZERO), Rgb::new(1.0, 2.0, 3.0), 1e-6);

    let mats = &scene.materials;
    let mesh_mat = |i: usize| &mats[scene.meshes[i].material as usize];
    match &mesh_mat(0).bsdf {
        Bsdf::Plastic(p @ Plastic { diffuse_reflectance, specular_reflectance, nonlinear, .. }) if p.distribution().is_some() => {
            let (distribution, eta) = (p.distribution().unwrap(), p.eta());
            assert_eq!(distribution.kind, MicrofacetKind::Ggx);
            assert_eq!((distribution.alpha_u, distribution.alpha_v), (0.2, 0.2));
            assert!((eta - 1.5).abs() < 1e-6, "intIOR / extIOR (vacuum)");
            assert!(nonlinear);
            // srgb 0.5 decoded to linear.
            assert!(matches!(diffuse_reflectance, Texture::Constant(c) if (c.x - 0.214_041).abs() < 1e-4));
            // Wavelength list averaged.
            assert!(matches!(specular_reflectance, Texture::Constant(c) if (c.x - 0.7).abs() < 1e-6));
        }
        other => panic!("{other:?}"),
    }
    assert!(mesh_mat(0).two_sided);
    assert!(scene.meshes[0].normals.is_none(), "faceNormals");
    assert!(scene.meshes[1].normals.is_some());
    // quad.obj scaled by 2.
    assert_close(scene.meshes[0].positions[2], Rgb::new(2.0, 2.0, 0.0), 1e-6);
    assert_eq!(scene.meshes[0].indices.len(), 2, "quad triangulated");
    // A 0.6 conductor without material is copper.
    assert!(matches!(&mesh_mat(1).bsdf, Bsdf::Conductor(Conductor { distribution: None, eta, .. }) if (eta.x - 0.200_438).abs() < 1e-4));
    match &mesh_mat(2).bsdf {
        Bsdf::Conductor(Conductor { distribution: Some(distribution), eta, k, .. }) => {
            assert_eq!(distribution.kind, MicrofacetKind::Beckmann);
            assert_eq!((distribution.alpha_u, distribution.alpha_v), (0.1, 0.3));
            assert_close(*eta, Rgb::new(1.0, 2.0, 3.0), 1e-6);
            assert_close(*k, Rgb::new(4.0, 5.0, 6.0), 1e-6);
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(&mesh_mat(3).bsdf, Bsdf::Dielectric(Dielectric { eta, .. }) if (eta - 1.5046).abs() < 1e-6));
    assert!(matches!(scene.dome, Some(DomeDesc::Constant { radiance }) if radiance == Rgb::splat(2.0)));
    assert_warnings(&scene, &[("legacy-0.6.xml", line_of(&src, "name=\"specularReflectance\""), "wavelength list")]);
}

#[test]
fn v3_features_and_transform_order() {
    let path = fixture("v3-main.xml");
    let scene = load(&path, &LoadOptions::default()).unwrap();
    let src = std::fs::read_to_string(&path).unwrap();
    assert_eq!(scene.portal_weight, Some(0.75));
    assert_eq!(scene.spp, 8);
    assert_eq!((scene.film.width, scene.film.height), (32, 32));
    // lookat along +Z with up +Y is the identity.
    let m = scene.camera.to_world;
    assert_close(m.transform_vector3(Rgb::X), Rgb::X, 1e-6);
    assert_close(m.transform_vector3(Rgb::Y), Rgb::Y, 1e-6);
    assert_close(m.transform_vector3(Rgb::Z), Rgb::Z, 1e-6);

    // rectangle: scale 0.5 then translate (0, 2, 0); area emitter; default material.
    let light = scene.meshes.iter().find(|m| m.name == "light").unwrap();
    assert_eq!(light.emission, Some(Rgb::new(10.0, 9.0, 8.0)));
    assert_close(light.positions[0], Rgb::new(-0.5, 1.5, 0.0), 1e-6);
    let def = &scene.materials[light.material as usize];
    assert!(!def.two_sided && matches!(def.bsdf, Bsdf::Diffuse(Diffuse { reflectance: Texture::Constant(c) }) if c == Rgb::splat(0.5)));
    // cube: 12 triangles, material from the included 0.6 file (diffuseReflectance upgraded).
    let cube = scene.meshes.iter().find(|m| m.name == "box").unwrap();
    assert_eq!(cube.indices.len(), 12);
    match &scene.materials[cube.material as usize].bsdf {
        Bsdf::Plastic(p @ Plastic { diffuse_reflectance: Texture::Constant(c), .. }) if p.distribution().is_none() => {
            assert_close(*c, Rgb::new(0.8, 0.1, 0.1), 1e-6);
            assert!((p.eta() - 1.5 / 1.000_277).abs() < 1e-5, "0.6 ext_ior default is air");
        }
        other => panic!("{other:?}"),
    }
    // ply, flipped: winding reversed and normals negated.
    let q = scene.meshes.iter().find(|m| m.name == "plyquad").unwrap();
    assert_eq!(q.indices, vec![[0, 2, 1], [0, 3, 2]]);
    assert!(q.normals.as_ref().unwrap().iter().all(|n| *n == Rgb::new(0.0, 0.0, -1.0)));
    assert_eq!(q.uvs.as_ref().unwrap()[2].to_array(), [1.0, 1.0]);
    assert_eq!(q.material, cube.material, "the same bsdf element gives the same material");

    // Sphere: translate x 1, then rotate 90 about y, then scale 2 (each applied after the
    // previous): the centre goes (1,0,0) -> (0,0,-1) -> (0,0,-2); the radius doubles.
    assert_eq!(scene.spheres.len(), 1);
    let s = &scene.spheres[0];
    assert_close(s.center, Rgb::new(0.0, 0.0, -2.0), 1e-5);
    assert!((s.radius - 1.0).abs() < 1e-6);
    let sm = &scene.materials[s.material as usize];
    assert!(sm.two_sided);
    assert!(matches!(&sm.opacity, Some(Texture::Constant(c)) if *c == Rgb::splat(0.25)));

    // Mirrored portal matrix: corners reordered so that local +Z (here world -Z) is the normal.
    let c = &scene.portals[0].corners;
    let n = (c[1] - c[0]).cross(c[3] - c[0]).normalize();
    assert_close(n, Rgb::new(0.0, 0.0, -1.0), 1e-6);

    assert_warnings(
        &scene,
        &[
            ("v3-main.xml", line_of(&src, "name=\"bogus\""), "unknown parameter \"bogus\""),
            ("v3-main.xml", line_of(&src, "<transform name=\"to_world\">\n            <matrix value=\"1 0 0 0  0 1 0 0  0 0 -1"), "points against X x Y"),
        ],
    );
}

#[test]
fn params_defaults_and_cli_override() {
    let path = fixture("v3-main.xml");
    let scene = load_ok(&path);
    assert_eq!(scene.spp, 8);
    let options = LoadOptions {
        defaults: vec![("spp".into(), "128".into()), ("res".into(), "48".into()), ("unused".into(), "1".into())],
        ..Default::default()
    };
    let scene = load(&path, &options).unwrap();
    assert_eq!(scene.spp, 128);
    assert_eq!((scene.film.width, scene.film.height), (48, 48));
    assert!(scene.warnings.iter().any(|w| w.message.contains("\"unused\" given with -D is not used")));
    // 0.6 file: its camelCase default name is used as written.
    let options = LoadOptions { defaults: vec![("sampleCount".into(), "3".into())], ..Default::default() };
    assert_eq!(load(&fixture("legacy-0.6.xml"), &options).unwrap().spp, 3);
}

#[test]
fn mesh_loaders() {
    let o = obj::load_obj(&fixture("quad.obj")).unwrap();
    assert_eq!(o.indices.len(), 2);
    assert_eq!(o.positions.len(), 4);
    assert!(o.normals.is_some() && o.uvs.is_some());
    let p = ply::load_ply(&fixture("quad.ply")).unwrap();
    assert_eq!(p.indices, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(p.positions, o.positions);
    assert_eq!(p.uvs, o.uvs);

    // Binary little-endian PLY with u v names and a vertex_index list.
    let dir = TempDir::new("ply");
    let mut bytes = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
property float z\nproperty float u\nproperty float v\nelement face 1\nproperty list uchar uint vertex_index\nend_header\n"
        .to_vec();
    for v in [[0.0f32, 0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, 0.0, 1.0]] {
        for x in v {
            bytes.extend(x.to_le_bytes());
        }
    }
    bytes.push(3);
    for i in [0u32, 1, 2] {
        bytes.extend(i.to_le_bytes());
    }
    let b = ply::load_ply(&dir.write("tri.ply", bytes)).unwrap();
    assert_eq!(b.indices, vec![[0, 1, 2]]);
    assert!(b.normals.is_none());
    assert_eq!(b.uvs.as_ref().unwrap().len(), 3);

    let bad = dir.write("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 7\n");
    let e = obj::load_obj(&bad).unwrap_err();
    assert_error(&e, &bad, Some(5), &["out of bounds"]);
    let nan = dir.write("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
    let e = obj::load_obj(&nan).unwrap_err();
    assert_error(&e, &nan, Some(2), &["vertex position", "not a finite number"]);
}

#[test]
fn images_round_trip_and_are_cached() {
    let dir = TempDir::new("images");
    let px = vec![Rgb::new(0.0, 0.5, 1.0), Rgb::new(0.25, 0.25, 0.25), Rgb::splat(2.0), Rgb::ZERO];
    let exr = dir.0.join("t.exr");
    image_io::write_exr(&exr, 2, 2, &px).unwrap();
    let (w, h, back) = image_io::read_exr_rgb(&exr).unwrap();
    assert_eq!((w, h), (2, 2));
    assert_eq!(back, px);
    let png = dir.0.join("t.png");
    image_io::write_png(&png, 2, 2, &px, 0.0).unwrap();
    let srgb = image_io::read_image(&png, ColorEncoding::Auto).unwrap();
    assert!((srgb.get(0).y - 0.5).abs() < 0.01 && srgb.get(2) == Rgb::ONE);
    let raw = image_io::read_image(&png, ColorEncoding::Linear).unwrap();
    assert!((raw.get(0).y - 0.735).abs() < 0.01, "raw keeps the sRGB-encoded value");
    assert!(matches!(image_io::read_image_alpha(&png), Err(ImageError::NoAlpha { .. })));

    dir.write("quad.obj", QUAD_OBJ);
    let body = r#"
    <bsdf type="diffuse" id="a"><texture type="bitmap" name="reflectance"><string name="filename" value="t.png"/></texture></bsdf>
    <bsdf type="diffuse" id="b"><texture type="bitmap" name="reflectance"><string name="filename" value="t.png"/></texture></bsdf>
    <bsdf type="diffuse" id="c"><texture type="bitmap" name="reflectance"><string name="filename" value="t.png"/><boolean name="raw" value="true"/></texture></bsdf>
    <shape type="obj"><string name="filename" value="quad.obj"/><ref id="a"/></shape>
    <emitter type="envmap"><string name="filename" value="t.exr"/><float name="scale" value="3"/></emitter>"#;
    let scene = load_ok(&dir.write("scene.xml", scene_v3(FILM, body)));
    let tex = |i: usize| match &scene.materials[i].bsdf {
        Bsdf::Diffuse(Diffuse { reflectance: Texture::Bitmap(b) }) => b.clone(),
        other => panic!("{other:?}"),
    };
    assert!(Arc::ptr_eq(&tex(0), &tex(1)), "same file and encoding: one image");
    assert!(!Arc::ptr_eq(&tex(0), &tex(2)));
    assert_eq!(tex(0).to_rgb_vec(), srgb.to_rgb_vec());
    assert_eq!(tex(2).to_rgb_vec(), raw.to_rgb_vec());
    assert!(matches!(&scene.dome, Some(DomeDesc::EnvMap { image, scale, .. }) if image.to_rgb_vec() == px && *scale == 3.0));
}

// ---------------------------------------------------------------------------------------------
// bad input: each error names the file, the line and what is wrong

#[test]
fn error_missing_files() {
    let dir = TempDir::new("missing");
    let nothing = dir.0.join("nothing.xml");
    let e = load_err(&nothing, &LoadOptions::default());
    assert_error(&e, &nothing, None, &["cannot read scene file"]);

    let text = scene_v3(FILM, "    <shape type=\"obj\">\n        <string name=\"filename\" value=\"gone.obj\"/>\n    </shape>");
    let path = dir.write("mesh.xml", &text);
    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &path, Some(line_of(&text, "gone.obj")), &["mesh file not found", "gone.obj"]);

    let text = scene_v3(FILM, &format!("    <include filename=\"gone.xml\"/>\n{SHAPE}"));
    let path = dir.write("include.xml", &text);
    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &path, Some(line_of(&text, "<include")), &["cannot read included file", "gone.xml"]);

    dir.write("quad.obj", QUAD_OBJ);
    let text = scene_v3(
        FILM,
        &format!("    <bsdf type=\"diffuse\" id=\"d\">\n        <texture type=\"bitmap\" name=\"reflectance\">\n            <string name=\"filename\" value=\"gone.png\"/>\n        </texture>\n    </bsdf>\n{SHAPE}"),
    );
    let path = dir.write("texture.xml", &text);
    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &path, Some(line_of(&text, "gone.png")), &["texture file not found", "gone.png"]);
}

#[test]
fn error_malformed_xml() {
    let dir = TempDir::new("malformed");
    let text = "<?xml version=\"1.0\"?>\n<scene version=\"3.0.0\">\n    <shape type=\"obj\">\n    </shap>\n</scene>\n";
    let path = dir.write("bad.xml", text);
    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &path, Some(4), &["malformed XML", "shap"]);
}

#[test]
fn error_include_cycle() {
    let dir = TempDir::new("cycle");
    let a = dir.write("a.xml", "<scene version=\"3.0.0\">\n    <include filename=\"b.xml\"/>\n</scene>\n");
    let b = dir.write("b.xml", "<scene version=\"3.0.0\">\n\n    <include filename=\"a.xml\"/>\n</scene>\n");
    let e = load_err(&a, &LoadOptions::default());
    assert_error(&e, &b, Some(3), &["include cycle"]);
}

#[test]
fn error_unknown_bsdf() {
    let dir = TempDir::new("bsdf");
    dir.write("quad.obj", QUAD_OBJ);
    let text = scene_v3(
        FILM,
        "    <shape type=\"obj\">\n        <string name=\"filename\" value=\"quad.obj\"/>\n        <bsdf type=\"velvet\"/>\n    </shape>",
    );
    let path = dir.write("scene.xml", &text);
    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &path, Some(line_of(&text, "velvet")), &["unknown or unsupported bsdf type \"velvet\""]);
}

#[test]
fn error_unknown_reference() {
    let dir = TempDir::new("ref");
    dir.write("quad.obj", QUAD_OBJ);
    let text = scene_v3(
        FILM,
        "    <shape type=\"obj\">\n        <string name=\"filename\" value=\"quad.obj\"/>\n        <ref id=\"nosuch\"/>\n    </shape>",
    );
    let path = dir.write("scene.xml", &text);
    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &path, Some(line_of(&text, "nosuch")), &["unknown id \"nosuch\""]);
}

#[test]
fn error_mesh_is_not_an_obj() {
    let dir = TempDir::new("notobj");
    // Binary content (a PNG) named .obj.
    let png = dir.0.join("real.png");
    image_io::write_png(&png, 4, 4, &[Rgb::splat(0.3); 16], 0.0).unwrap();
    std::fs::copy(&png, dir.0.join("mesh.obj")).unwrap();
    let text = scene_v3(FILM, "    <shape type=\"obj\">\n        <string name=\"filename\" value=\"mesh.obj\"/>\n    </shape>");
    let path = dir.write("scene.xml", &text);
    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &dir.0.join("mesh.obj"), Some(1), &["not a text OBJ file"]);

    // Text that is not an OBJ: no faces.
    dir.write("mesh.obj", "<html>\n<body>not a mesh</body>\n</html>\n");
    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &dir.0.join("mesh.obj"), None, &["no triangles", "is this an OBJ file"]);

    // A malformed face line.
    dir.write("mesh.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n");
    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &dir.0.join("mesh.obj"), Some(4), &["face parse error"]);
}

#[test]
fn error_nan_texel() {
    let dir = TempDir::new("nan");
    let mut px = vec![Rgb::splat(1.0); 6];
    px[4] = Rgb::new(0.5, f32::NAN, 0.5); // x 1, y 1 in a 3 x 2 image
    let exr = dir.0.join("sky.exr");
    image_io::write_exr(&exr, 3, 2, &px).unwrap();
    match image_io::read_image(&exr, ColorEncoding::Auto) {
        Err(ImageError::BadTexel { x: 1, y: 1, what: "NaN", path, .. }) => assert_eq!(path, exr),
        other => panic!("{other:?}"),
    }
    px[4] = Rgb::new(0.5, -1.0, 0.5);
    image_io::write_exr(&dir.0.join("neg.exr"), 3, 2, &px).unwrap();
    assert!(matches!(image_io::read_image(&dir.0.join("neg.exr"), ColorEncoding::Auto), Err(ImageError::BadTexel { what: "negative", .. })));

    dir.write("quad.obj", QUAD_OBJ);
    let text = scene_v3(FILM, &format!("{SHAPE}\n    <emitter type=\"envmap\">\n        <string name=\"filename\" value=\"sky.exr\"/>\n    </emitter>"));
    let path = dir.write("scene.xml", &text);
    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &path, Some(line_of(&text, "<emitter type=\"envmap\"")), &["sky.exr", "texel (x 1, y 1) is NaN"]);
}

#[test]
fn error_zero_resolution() {
    let dir = TempDir::new("zero");
    dir.write("quad.obj", QUAD_OBJ);
    let text = scene_v3("            <integer name=\"width\" value=\"0\"/>", SHAPE);
    let path = dir.write("scene.xml", &text);
    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &path, Some(line_of(&text, "<film")), &["resolution 0 x 576", "at least 1"]);
}

#[test]
fn error_absurd_resolution() {
    let dir = TempDir::new("absurd");
    dir.write("quad.obj", QUAD_OBJ);
    let text = scene_v3("            <integer name=\"width\" value=\"20000\"/>\n            <integer name=\"height\" value=\"20000\"/>", SHAPE);
    let path = dir.write("scene.xml", &text);
    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &path, Some(line_of(&text, "<film")), &["20000 x 20000", "too large"]);
    let text = scene_v3("            <integer name=\"width\" value=\"40000\"/>\n            <integer name=\"height\" value=\"1\"/>", SHAPE);
    let path = dir.write("scene.xml", &text);
    assert_error(&load_err(&path, &LoadOptions::default()), &path, Some(line_of(&text, "<film")), &["too large"]);
}

#[test]
fn error_bad_number() {
    let dir = TempDir::new("number");
    dir.write("quad.obj", QUAD_OBJ);
    let text = scene_v3(FILM, &format!("{SHAPE}\n    <emitter type=\"constant\">\n        <rgb name=\"radiance\" value=\"1, nan, 1\"/>\n    </emitter>"));
    let path = dir.write("scene.xml", &text);
    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &path, Some(line_of(&text, "nan, 1")), &["\"nan\" is not a finite number"]);
}

#[test]
fn error_empty_scene() {
    let dir = TempDir::new("empty");
    let text = scene_v3(FILM, "    <emitter type=\"constant\"/>");
    let path = dir.write("scene.xml", &text);
    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &path, Some(line_of(&text, "<scene")), &["scene has no shapes"]);
}

#[test]
fn error_skewed_portal() {
    let dir = TempDir::new("skew");
    dir.write("quad.obj", QUAD_OBJ);
    let text = scene_v3(
        FILM,
        &format!("{SHAPE}\n    <emitter type=\"portal\">\n        <transform name=\"to_world\">\n            <matrix value=\"1 0.5 0 0  0 1 0 0  0 0 1 0  0 0 0 1\"/>\n        </transform>\n    </emitter>"),
    );
    let path = dir.write("scene.xml", &text);
    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &path, Some(line_of(&text, "<transform name=\"to_world\">")), &["portal", "shear"]);

    let text = text.replace("1 0.5 0 0  0 1 0 0", "1 0 0 0  0 0 0 0");
    let path = dir.write("scene.xml", &text);
    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &path, Some(line_of(&text, "<transform name=\"to_world\">")), &["portal", "degenerate"]);
}

#[test]
fn error_undefined_param() {
    let dir = TempDir::new("param");
    dir.write("quad.obj", QUAD_OBJ);
    let text = scene_v3("            <integer name=\"width\" value=\"$resx\"/>", SHAPE);
    let path = dir.write("scene.xml", &text);
    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &path, Some(line_of(&text, "$resx")), &["undefined parameter \"$resx\""]);
    // Defined on the command line, it loads.
    let options = LoadOptions { defaults: vec![("resx".into(), "16".into())], ..Default::default() };
    assert_eq!(load(&path, &options).unwrap().film.width, 16);
}

#[test]
fn error_two_domes() {
    let dir = TempDir::new("domes");
    dir.write("quad.obj", QUAD_OBJ);
    let text = scene_v3(FILM, &format!("{SHAPE}\n    <emitter type=\"constant\"/>\n    <emitter type=\"constant\" id=\"second\"/>"));
    let path = dir.write("scene.xml", &text);
    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &path, Some(line_of(&text, "id=\"second\"")), &["only one environment emitter"]);
}

#[test]
fn error_non_uniform_sphere() {
    let dir = TempDir::new("sphere");
    let text = scene_v3(FILM, "    <shape type=\"sphere\">\n        <transform name=\"to_world\">\n            <scale x=\"1\" y=\"2\" z=\"1\"/>\n        </transform>\n    </shape>");
    let path = dir.write("scene.xml", &text);
    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &path, Some(line_of(&text, "<transform")), &["sphere", "uniform scale"]);
}

#[test]
fn error_reference_cycle() {
    let dir = TempDir::new("refcycle");
    dir.write("quad.obj", QUAD_OBJ);
    let text = scene_v3(
        FILM,
        "    <bsdf type=\"twosided\" id=\"loop\">\n        <ref id=\"loop\"/>\n    </bsdf>\n    <shape type=\"obj\">\n        <string name=\"filename\" value=\"quad.obj\"/>\n        <ref id=\"loop\"/>\n    </shape>",
    );
    let path = dir.write("scene.xml", &text);
    let e = load_err(&path, &LoadOptions::default());
    assert_error(&e, &path, Some(line_of(&text, "id=\"loop\"")), &["reference cycle"]);
}

/// Truncated and corrupted copies of a valid scene give errors, never panics.
#[test]
fn damaged_scenes_never_panic() {
    let dir = TempDir::new("damaged");
    for f in ["quad.obj", "quad.ply", "v3-materials-0.6.xml"] {
        std::fs::copy(fixture(f), dir.0.join(f)).unwrap();
    }
    let text = std::fs::read_to_string(fixture("v3-main.xml")).unwrap();
    let mut variants: Vec<String> = (0..text.len()).step_by(23).filter(|&i| text.is_char_boundary(i)).map(|i| text[..i].to_string()).collect();
    for (from, to) in [
        ("0.5", "-1"),
        ("0.5", "1e40"),
        ("\"$spp\"", "\"-3\""),
        ("\"$res\"", "\"99999999999999999999\""),
        ("value=\"0, 2, 0\"", "value=\"0, 2\""),
        ("angle=\"90\"", "angle=\"x\""),
        ("type=\"mask\"", "type=\"twosided\""),
        ("y=\"1\"", "y=\"0\""),
        ("id=\"red\"", "id=\"box\""),
        ("quad.ply", "quad.obj"),
        ("quad.ply", "v3-main.xml"),
        ("3.0.0", "x"),
    ] {
        variants.push(text.replacen(from, to, 1));
    }
    let path = dir.0.join("scene.xml");
    let mut errors = 0;
    for v in &variants {
        std::fs::write(&path, v).unwrap();
        let r = std::panic::catch_unwind(|| load(&path, &LoadOptions::default()));
        match r {
            Err(_) => panic!("loader panicked on:\n{v}"),
            Ok(Err(e)) => {
                assert_eq!(e.0.file.parent(), Some(dir.0.as_path()), "{e}");
                errors += 1;
            }
            Ok(Ok(_)) => {}
        }
    }
    assert!(errors > variants.len() / 2);
}

#[test]
fn transform_value_forms() {
    let dir = TempDir::new("forms");
    let text = scene_v3(
        FILM,
        r#"    <shape type="sphere">
        <point name="center" value="1, 0, 0"/>
        <transform name="to_world">
            <matrix value="2 0 0  0 2 0  0 0 2"/>
            <rotate value="0, 0, 1" angle="90"/>
            <translate value="1, 2, 3"/>
        </transform>
    </shape>"#,
    );
    let scene = load_ok(&dir.write("scene.xml", text));
    // (1,0,0) -> scale 2 -> (2,0,0) -> 90 degrees about z -> (0,2,0) -> + (1,2,3).
    assert_close(scene.spheres[0].center, Rgb::new(1.0, 4.0, 3.0), 1e-5);
    assert!((scene.spheres[0].radius - 2.0).abs() < 1e-6);
    assert_warnings(&scene, &[]);
}

/// `<sampler type=...>` is read as what it names: `independent` as independent, stratified
/// and low-discrepancy samplers as the Owen-scrambled Sobol sampler (with a warning), others
/// as independent (with a warning); no sampler leaves the choice to the renderer.
#[test]
fn sampler_types_map_to_sampler_kinds() {
    use skyport::sampler::SamplerKind;
    let dir = TempDir::new("sampler");
    dir.write("quad.obj", QUAD_OBJ);
    for (ty, expected, warning) in [
        ("independent", Some(SamplerKind::Independent), None),
        ("stratified", Some(SamplerKind::Sobol), Some("approximated by the Owen-scrambled Sobol sampler")),
        ("ldsampler", Some(SamplerKind::Sobol), Some("approximated by the Owen-scrambled Sobol sampler")),
        ("multijitter", Some(SamplerKind::Sobol), Some("approximated by the Owen-scrambled Sobol sampler")),
        ("fancy", Some(SamplerKind::Independent), Some("not supported: using independent")),
        ("", None, None),
    ] {
        let sampler = if ty.is_empty() { String::new() } else { format!(r#"<sampler type="{ty}"><integer name="sample_count" value="16"/></sampler>"#) };
        let scene = load_ok(&dir.write("scene.xml", scene_v3_sensor(FILM, &sampler, SHAPE)));
        assert_eq!(scene.sampler, expected, "sampler \"{ty}\"");
        let warned = scene.warnings.iter().find(|w| w.message.contains("sampler \""));
        match warning {
            Some(w) => assert!(warned.is_some_and(|d| d.message.contains(w)), "sampler \"{ty}\": {:?}", scene.warnings),
            None => assert!(warned.is_none(), "sampler \"{ty}\": {warned:?}"),
        }
    }
}

/// `blendbsdf`: nested BSDFs (textured ones too: the texture walk reaches them), a textured
/// weight, `roughdielectric` inside; a missing weight, a wrong count of nested BSDFs and a
/// nested mask are errors naming the line.
#[test]
fn blendbsdf_nested_textures_and_errors() {
    let dir = TempDir::new("blendbsdf");
    let px = vec![Rgb::new(0.0, 0.5, 1.0), Rgb::splat(0.25), Rgb::splat(1.0), Rgb::ZERO];
    image_io::write_exr(&dir.0.join("t.exr"), 2, 2, &px).unwrap();
    dir.write("quad.obj", QUAD_OBJ);
    let body = r#"
    <bsdf type="blendbsdf" id="blend">
        <texture type="bitmap" name="weight"><string name="filename" value="t.exr"/></texture>
        <bsdf type="twosided"><bsdf type="diffuse"><texture type="bitmap" name="reflectance"><string name="filename" value="t.exr"/></texture></bsdf></bsdf>
        <bsdf type="roughdielectric"><string name="distribution" value="ggx"/><float name="alpha" value="0.2"/></bsdf>
    </bsdf>
    <shape type="obj"><string name="filename" value="quad.obj"/><ref id="blend"/></shape>"#;
    let scene = load_ok(&dir.write("scene.xml", scene_v3(FILM, body)));
    let Bsdf::Blend(b) = &scene.materials[0].bsdf else { panic!("{:?}", scene.materials[0].bsdf) };
    assert!(matches!(&b.weight, Texture::Bitmap(bm) if bm.width() == 2 && bm.len() == 4), "weight texture resolved");
    assert!(b.first.two_sided);
    assert!(matches!(&b.first.bsdf, Bsdf::Diffuse(Diffuse { reflectance: Texture::Bitmap(bm) }) if bm.to_rgb_vec() == px), "nested texture resolved");
    assert!(matches!(&b.second.bsdf, Bsdf::Dielectric(Dielectric { distribution: Some(m), .. }) if m.kind == MicrofacetKind::Ggx && m.alpha_u == 0.2));

    let cases = [
        (r#"<bsdf type="blendbsdf" id="x"><bsdf type="diffuse"/><bsdf type="diffuse"/></bsdf>"#, "needs a \"weight\""),
        (r#"<bsdf type="blendbsdf" id="x"><float name="weight" value="0.5"/><bsdf type="diffuse"/></bsdf>"#, "exactly two nested BSDFs"),
        (
            r#"<bsdf type="blendbsdf" id="x"><float name="weight" value="0.5"/><bsdf type="mask"><bsdf type="diffuse"/></bsdf><bsdf type="diffuse"/></bsdf>"#,
            "nested mask",
        ),
    ];
    for (i, (bsdf, what)) in cases.into_iter().enumerate() {
        let text = scene_v3(FILM, &format!("    {bsdf}\n    <shape type=\"obj\"><string name=\"filename\" value=\"quad.obj\"/><ref id=\"x\"/></shape>"));
        let path = dir.write(&format!("bad{i}.xml"), &text);
        let e = load_err(&path, &LoadOptions::default());
        assert_error(&e, &path, Some(line_of(&text, "blendbsdf")), &[what]);
    }
}
