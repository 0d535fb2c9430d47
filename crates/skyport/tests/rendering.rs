//! End-to-end checks of the renderer: white furnace, exact direct lighting in box-room,
//! env-map and camera orientation, determinism across thread counts.

mod common;

use std::f32::consts::PI;
use std::sync::Arc;

use glam::{Mat4, Vec3};
use skyport::demo::{demo_scene, look_at};
use skyport::integrator::PathIntegrator;
use skyport::lights::dome::EnvMap;
use skyport::materials::{Bitmap, Blend, Bsdf, Conductor, Dielectric, Material, Texture, ThinDielectric};
use skyport::render::{render, NoProgress, RenderSettings};
use skyport::description::*;
use skyport_loaders::mitsuba::{self, LoadOptions};
use skyport::geometry::Ray;
use skyport::scene::{BuildOptions, Scene};
use skyport::Rgb;

fn settings(scene: &Scene, spp: u32, seed: u64, threads: usize) -> RenderSettings {
    RenderSettings { spp, seed, threads, integrator: PathIntegrator::from_desc(&scene.settings.integrator), sampler: Default::default() }
}

fn furnace_scene(material: Material) -> Scene {
    sphere_under_white_dome("furnace", 24, 64, material, vec![])
}

/// A unit sphere of `material` at the origin (with `meshes` of the same material) under a white
/// dome, seen from z = -4 on a `size`² film.
fn sphere_under_white_dome(name: &str, size: u32, spp: u32, material: Material, meshes: Vec<MeshDesc>) -> Scene {
    let desc = SceneDescription {
        source: name.into(),
        camera: CameraDesc { to_world: look_at(Vec3::new(0.0, 0.0, -4.0), Vec3::ZERO, Vec3::Y), fov_degrees: 35.0, fov_axis: FovAxis::X },
        film: FilmDesc { width: size, height: size, crop: None, filter: FilterDesc::Box },
        spp,
        integrator: IntegratorDesc { max_depth: -1, rr_depth: 5, hide_emitters: false },
        materials: vec![material],
        meshes,
        spheres: vec![SphereDesc { center: Vec3::ZERO, radius: 1.0, flip_normals: false, material: 0, emission: None }],
        dome: Some(DomeDesc::Constant { radiance: Rgb::ONE }),
        portals: vec![],
        portal_weight: None,
        sampler: None,
        warnings: vec![],
    };
    Scene::build(desc, &BuildOptions::default()).expect("sphere scene builds")
}

/// White furnace: a sphere of albedo 1 under a uniform dome of radiance 1 is invisible: every
/// pixel estimates 1. Checked per pixel against its own standard error and for the image mean.
/// 256 spp: with fewer, the rare Russian-roulette events of the delta BSDFs make the sampled
/// variance (and so the standard error) unreliable.
fn assert_furnace(name: &str, material: Material) {
    let scene = furnace_scene(material);
    let (img, _) = render(&scene, &settings(&scene, 256, 7, 0), &NoProgress).unwrap();
    let mut worst = 0.0f64;
    for (p, v) in img.pixels.iter().zip(&img.variance) {
        for k in 0..3 {
            let se = (v[k] as f64).sqrt();
            let err = (p[k] as f64 - 1.0).abs();
            if se < 1e-6 {
                assert!(err < 1e-4, "{name}: zero-variance pixel is {} instead of 1", p[k]);
            } else {
                worst = worst.max(err / se);
            }
        }
    }
    // 24*24*3 pixel channels: a 6-sigma excursion has probability ~1e-9 each.
    assert!(worst < 6.0, "{name}: a pixel is {worst:.1} standard errors from 1");
    let (mean, se) = (img.mean(), img.mean_standard_error());
    assert!((mean - 1.0).abs() < 4.0 * se + 1e-6, "{name}: image mean {mean} is not 1 (se {se})");
}

#[test]
fn white_furnace_diffuse() {
    assert_furnace("diffuse", Material::diffuse(Rgb::ONE));
}

#[test]
fn white_furnace_mirror() {
    let (eta, k) = skyport::materials::conductor_ior("none").unwrap();
    let bsdf = Bsdf::Conductor(Conductor { distribution: None, eta, k, specular_reflectance: Texture::Constant(Rgb::ONE) });
    assert_furnace("conductor none", Material { bsdf, two_sided: false, opacity: None, shading: None });
}

#[test]
fn white_furnace_dielectric() {
    let one = Texture::Constant(Rgb::ONE);
    let bsdf = Bsdf::Dielectric(Dielectric { distribution: None, eta: 1.5, specular_reflectance: one.clone(), specular_transmittance: one });
    assert_furnace("dielectric", Material { bsdf, two_sided: false, opacity: None, shading: None });
}

#[test]
fn white_furnace_thin_dielectric() {
    let one = Texture::Constant(Rgb::ONE);
    let bsdf = Bsdf::ThinDielectric(ThinDielectric { eta: 1.5, specular_reflectance: one.clone(), specular_transmittance: one });
    assert_furnace("thindielectric", Material { bsdf, two_sided: false, opacity: None, shading: None });
}

/// box-room/SOURCE.md: exact irradiance on the floor under a uniform dome of radiance 1,
/// direct light only. With a floor albedo of 0.5 the reflected radiance is 0.5 / pi * E.
#[test]
#[ignore = "needs ../shared/scenes"]
fn box_room_direct_lighting_matches_exact_irradiance() {
    let shared = common::shared_scenes();
    let desc = mitsuba::load(&shared.join("box-room/scene.xml"), &LoadOptions::default()).expect("box-room loads");
    let scene = Scene::build(desc, &BuildOptions::default()).unwrap();
    let mut integrator = PathIntegrator::from_desc(&scene.settings.integrator);
    integrator.max_depth = Some(2);
    for (point, e_exact) in [(Vec3::new(1.5, 0.0, 2.0), 0.218254), (Vec3::new(2.0, 0.0, 2.0), 0.262926)] {
        let expected = 0.5 / PI as f64 * e_exact;
        let origin = point + Vec3::new(0.0, 1.0, 0.0);
        let (mean, se) = common::estimate_radiance(&scene, &integrator, origin, -Vec3::Y, 1_000_000, 11);
        assert!((mean - expected).abs() < 4.0 * se, "floor {point}: {mean} +- {se}, exact {expected}");
        // The tolerance must be meaningful: well under 1% of the value.
        assert!(se < 0.004 * expected, "standard error {se} too large for a useful test");
    }
}

/// Orientation: an env map that is black but for one bright texel must appear where
/// Mitsuba's lat-long convention puts it, and the camera's image left must be its local +X.
#[test]
fn env_map_and_camera_orientation_match_mitsuba() {
    let (w, h) = (64u32, 32u32);
    let mut texels = vec![Rgb::ZERO; (w * h) as usize];
    // The texel whose centre is direction d (Mitsuba: u = atan2(x, -z) / 2pi, v = acos(y) / pi).
    let d = Vec3::new(0.5, 0.2, 0.8).normalize();
    let uv = EnvMap::direction_to_uv(d);
    let (tx, ty) = ((uv.x * w as f32) as u32, (uv.y * h as f32) as u32);
    texels[(ty * w + tx) as usize] = Rgb::splat(1000.0);
    let centre = EnvMap::uv_to_direction(glam::Vec2::new((tx as f32 + 0.5) / w as f32, (ty as f32 + 0.5) / h as f32));
    let image = Arc::new(Bitmap::new(w, h, texels));
    // Camera at the origin looking along +z: local +X (the image's left) is world +x.
    let desc = SceneDescription {
        source: "orientation".into(),
        camera: CameraDesc { to_world: look_at(Vec3::ZERO, Vec3::Z, Vec3::Y), fov_degrees: 100.0, fov_axis: FovAxis::X },
        film: FilmDesc { width: 64, height: 64, crop: None, filter: FilterDesc::Box },
        spp: 4,
        integrator: IntegratorDesc::default(),
        materials: vec![],
        meshes: vec![],
        spheres: vec![],
        dome: Some(DomeDesc::EnvMap { image, scale: 1.0, to_world: Mat4::IDENTITY, source: "test".into() }),
        portals: vec![],
        portal_weight: None,
        sampler: None,
        warnings: vec![],
    };
    let scene = Scene::build(desc, &BuildOptions::default()).unwrap();
    let (img, _) = render(&scene, &settings(&scene, 4, 1, 0), &NoProgress).unwrap();
    let (mut bx, mut by, mut best) = (0, 0, 0.0);
    for y in 0..img.height {
        for x in 0..img.width {
            if img.pixel(x, y).x > best {
                best = img.pixel(x, y).x;
                (bx, by) = (x, y);
            }
        }
    }
    assert!(best > 0.0, "the bright texel is not visible");
    // Where a pinhole camera (x left, y up, z forward) sees `centre`.
    let t = (100.0f32.to_radians() * 0.5).tan();
    let px = (1.0 - centre.x / centre.z / t) * 0.5 * 64.0;
    let py = (1.0 - centre.y / centre.z / t) * 0.5 * 64.0;
    assert!((bx as f32 + 0.5 - px).abs() <= 2.0 && (by as f32 + 0.5 - py).abs() <= 2.0, "bright pixel at ({bx}, {by}), expected near ({px}, {py})");
    assert!(px < 32.0 && py < 32.0, "+x must be on the image's left, +y at the top");
}

/// The shared sun map: SOURCE.md gives the sun direction in Mitsuba's convention.
#[test]
#[ignore = "needs ../shared/scenes"]
fn sun_direction_of_shared_sky_matches_its_source() {
    let shared = common::shared_scenes();
    let img = skyport::image_io::read_image(&shared.join("env/rustig_koppie_puresky_1k.hdr"), skyport::image_io::ColorEncoding::Linear).unwrap();
    let (i, _) = img.texels().enumerate().max_by(|a, b| skyport::spectrum::luminance(a.1).total_cmp(&skyport::spectrum::luminance(b.1))).unwrap();
    let (x, y) = ((i as u32 % img.width()) as f32, (i as u32 / img.width()) as f32);
    let d = EnvMap::uv_to_direction(glam::Vec2::new((x + 0.5) / img.width() as f32, (y + 0.5) / img.height() as f32));
    let expected = Vec3::new(-0.506, 0.473, 0.721).normalize();
    assert!(d.dot(expected) > 0.9995, "sun towards {d}, SOURCE.md says {expected}");
}

/// The same seed gives bit-identical images with 1 and 2 threads.
#[test]
fn deterministic_across_thread_counts() {
    let scene = Scene::build(demo_scene(40, 30), &BuildOptions::default()).unwrap();
    let (a, _) = render(&scene, &settings(&scene, 4, 42, 1), &NoProgress).unwrap();
    let (b, _) = render(&scene, &settings(&scene, 4, 42, 2), &NoProgress).unwrap();
    assert!(a.pixels.iter().zip(&b.pixels).all(|(p, q)| p.to_array().map(f32::to_bits) == q.to_array().map(f32::to_bits)));
    let (c, _) = render(&scene, &settings(&scene, 4, 43, 2), &NoProgress).unwrap();
    assert_ne!(a.pixels, c.pixels, "a different seed must give a different image");
}

/// A blend of two lossless materials is invisible in the white furnace.
#[test]
fn white_furnace_blend() {
    let (eta, k) = skyport::materials::conductor_ior("none").unwrap();
    let mirror = Material {
        bsdf: Bsdf::Conductor(Conductor { distribution: None, eta, k, specular_reflectance: Texture::Constant(Rgb::ONE) }),
        two_sided: true,
        opacity: None,
        shading: None,
    };
    let bsdf = Bsdf::Blend(Blend { weight: Texture::Constant(Rgb::splat(0.35)), first: Box::new(Material::diffuse(Rgb::ONE)), second: Box::new(mirror) });
    assert_furnace("blend diffuse/mirror", Material { bsdf, two_sided: false, opacity: None, shading: None });
}

/// A scene with a masked black sphere of radius 1 at the origin and, when `with_quad`, a
/// masked black square (two triangles) in the plane z = 3, both of opacity `alpha`, under a
/// white dome.
fn masked_scene(alpha: f32, with_quad: bool) -> Scene {
    let black = Material { opacity: Some(Texture::Constant(Rgb::splat(alpha))), ..Material::diffuse(Rgb::ZERO) };
    let meshes = if with_quad {
        vec![MeshDesc {
            name: "quad".into(),
            positions: vec![Vec3::new(-2.0, -2.0, 3.0), Vec3::new(2.0, -2.0, 3.0), Vec3::new(2.0, 2.0, 3.0), Vec3::new(-2.0, 2.0, 3.0)],
            normals: None,
            uvs: None,
            indices: vec![[0, 1, 2], [0, 2, 3]],
            material: 0,
            emission: None,
        }]
    } else {
        vec![]
    };
    sphere_under_white_dome("mask", 8, 1, black, meshes)
}

/// Masks are crossed with probability 1 - opacity at every crossing, on spheres (two
/// crossings) and triangles alike, by closest-hit and shadow rays, and the same seed gives the
/// same decision: along a ray through the sphere and the square, the first surface
/// hit is the square with probability α, the sphere's near side with (1 - α) α and its far side
/// with (1 - α)² α; the ray is occluded with probability 1 - (1 - α)³. Tolerances: four
/// binomial standard errors.
#[test]
fn masks_cross_every_shape_with_probability_one_minus_opacity() {
    let alpha = 0.4_f64;
    let scene = masked_scene(alpha as f32, true);
    // Off the square's diagonal, where both triangles would be crossed.
    let ray = Ray::new(Vec3::new(0.1, -0.2, 5.0), -Vec3::Z);
    let n = 200_000u64;
    let (mut hits, mut occluded) = ([0u64; 4], 0u64);
    for seed in 0..n {
        let slot = match scene.intersect(&ray, f32::INFINITY, seed) {
            Some(si) if (si.t - 2.0).abs() < 1e-3 => 0,
            Some(si) if (3.0..5.0).contains(&si.t) => 1,
            Some(si) if (5.0..7.0).contains(&si.t) => 2,
            Some(si) => panic!("unexpected hit at t = {}", si.t),
            None => 3,
        };
        hits[slot] += 1;
        occluded += scene.occluded(&ray, f32::INFINITY, seed) as u64;
        if seed < 100 {
            assert_eq!(scene.intersect(&ray, f32::INFINITY, seed).map(|si| si.t), scene.intersect(&ray, f32::INFINITY, seed).map(|si| si.t));
        }
    }
    let q = 1.0 - alpha;
    let expected = [alpha, q * alpha, q * q * alpha, q * q * q];
    for (k, (&h, p)) in hits.iter().zip(expected).enumerate() {
        let f = h as f64 / n as f64;
        let tol = 4.0 * (p * (1.0 - p) / n as f64).sqrt();
        assert!((f - p).abs() < tol, "crossing {k}: frequency {f}, expected {p} (tol {tol:.1e})");
    }
    let (f, p) = (occluded as f64 / n as f64, 1.0 - q * q * q);
    assert!((f - p).abs() < 4.0 * (p * (1.0 - p) / n as f64).sqrt(), "occluded {f}, expected {p}");
}

/// A masked black sphere under a white dome: a camera path through its centre sees the dome
/// with probability (1 - α)² (both crossings passed), so the radiance is exactly that.
#[test]
fn masked_black_sphere_transmits_one_minus_opacity_squared() {
    let alpha = 0.5;
    let scene = masked_scene(alpha, false);
    let integrator = PathIntegrator::from_desc(&scene.settings.integrator);
    let (mean, se) = common::estimate_radiance(&scene, &integrator, Vec3::new(0.0, 0.0, -4.0), Vec3::Z, 100_000, 3);
    let expected = f64::from((1.0 - alpha) * (1.0 - alpha));
    assert!((mean - expected).abs() < 4.0 * se, "{mean} ± {se}, expected {expected}");
}

/// Renders `desc` with every accelerator of this build at `spp` (portal solid angle where the
/// scene has portals) and checks each against obvhs: the backends share the triangle test,
/// so the paths are the same but where a ray meets two triangles at exactly the same distance
/// (coincident geometry): at least `identical` of the pixels must be bit for bit the same,
/// and every 8x8 grid block's mean must agree within 4 combined standard errors.
fn assert_accelerators_agree(name: &str, desc: SceneDescription, spp: u32, identical: f64) {
    use skyport::geometry::AccelKind;
    use skyport::integrator::DomeStrategy;
    let render_with = |accel: AccelKind| {
        let scene = Scene::build(desc.clone(), &BuildOptions { accel }).unwrap();
        let strategy = if scene.portals.is_empty() { DomeStrategy::DOME } else { DomeStrategy::PORTAL_SOLID_ANGLE };
        common::render_with_strategy(&scene, strategy, spp, 5)
    };
    let reference = render_with(AccelKind::Obvhs);
    for &accel in AccelKind::AVAILABLE.iter().filter(|&&k| k != AccelKind::Obvhs) {
        let img = render_with(accel);
        let same = img.pixels.iter().zip(&reference.pixels).filter(|(p, q)| p.to_array().map(f32::to_bits) == q.to_array().map(f32::to_bits)).count();
        let share = same as f64 / img.pixels.len() as f64;
        assert!(share >= identical, "{name}: {accel} renders {share:.4} of the pixels as obvhs does, expected {identical}");
        for channel in 0..3 {
            for (k, ((a, sa), (b, sb))) in common::block_means(&img, 8, channel).into_iter().zip(common::block_means(&reference, 8, channel)).enumerate() {
                let tolerance = 4.0 * (sa * sa + sb * sb).sqrt() + 1e-6 * b.abs();
                assert!((a - b).abs() <= tolerance, "{name}: {accel} block {k} channel {channel}: {a} vs obvhs {b} (tolerance {tolerance})");
            }
        }
    }
}

#[test]
fn every_accelerator_renders_box_room_and_the_demo_as_obvhs_does() {
    assert_accelerators_agree("box-room", common::box_room::box_room(64, 48), 8, 0.999);
    assert_accelerators_agree("demo", demo_scene(64, 48), 8, 0.999);
}

#[test]
#[ignore = "needs ../shared/scenes"]
fn every_accelerator_renders_sponza_as_obvhs_does() {
    let mut desc = mitsuba::load(&common::shared_scenes().join("sponza/scene-with-portals.xml"), &LoadOptions::default()).expect("sponza loads");
    desc.film.width = 96;
    desc.film.height = 54;
    desc.film.crop = None;
    assert_accelerators_agree("sponza", desc, 4, 0.99);
}
