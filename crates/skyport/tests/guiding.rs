//! Path guiding and the learned dome are unbiased: guided renders agree with unguided ones
//! within their standard errors on box-room (either sampler), with the exact radiance of an
//! interior furnace and with box-room's exact floor irradiance; training is independent of
//! the thread count, so guided renders are too.

mod common;

use std::sync::Arc;

use glam::Vec3;
use skyport::demo::look_at;
use skyport::description::*;
use skyport::film::Image;
use skyport::integrator::guiding::{train, GuidingOptions, Learn};
use skyport::integrator::{DomeSampling, DomeStrategy, PathIntegrator, PortalPick};
use skyport::materials::Material;
use skyport::render::{render, NoProgress, RenderSettings};
use skyport::sampler::SamplerKind;
use skyport::scene::{BuildOptions, Scene};
use skyport::Rgb;

use common::box_room::box_room;

/// As in tests/sobol.rs: Owen's bound on the variance of a scrambled net's mean over the
/// i.i.d. formula the render stores (1 for the independent sampler).
fn variance_bound(sampler: SamplerKind) -> f64 {
    match sampler {
        SamplerKind::Independent => 1.0,
        SamplerKind::Sobol => 3.0,
    }
}

/// The integrator of `scene` with dome strategy `strategy` as built, before any training
/// (`auto` with every candidate equally likely, the learned dome not yet learned).
fn untrained(scene: &Scene, strategy: DomeStrategy) -> PathIntegrator {
    let mut integrator = PathIntegrator::from_desc(&scene.settings.integrator);
    let dome = scene.lights.dome.as_ref().expect("a dome");
    integrator.dome_sampling = DomeSampling::new(strategy, scene.portals.clone(), dome, PortalPick::SolidAngleRadiance, 0.5).unwrap();
    integrator
}

/// `integrator` with a guide of `what` trained for it in `rounds` rounds on `threads` threads
/// (the learned dome: for its dome strategy's learned technique).
fn trained(scene: &Scene, mut integrator: PathIntegrator, what: Learn, rounds: u32, sampler: SamplerKind, seed: u64, threads: usize) -> PathIntegrator {
    // Small split constants: these test images are far smaller than the renders the
    // defaults are made for, and the spatial tree must split to be tested.
    let split = match what {
        Learn::Bounces => 200.0,
        Learn::Dome => 20.0,
    };
    let options = GuidingOptions { spatial_split: split, ..GuidingOptions::new(what, rounds, seed, sampler, threads) };
    let guide = Arc::new(train(scene, &integrator, &options).expect("the guide trains"));
    assert!(guide.stats.spatial_leaves > 6 && guide.stats.quadtree_nodes > guide.stats.spatial_leaves, "the guide must have learned something: {}", guide.stats);
    match what {
        Learn::Bounces => integrator.guide = Some(guide),
        Learn::Dome => {
            assert!(integrator.dome_sampling.has_learned(), "the strategy has a learned technique");
            integrator.dome_sampling = std::mem::take(&mut integrator.dome_sampling).with_learned_dome(Some(guide));
        }
    }
    integrator
}

/// `integrator` with a guide of the bounces.
fn guided(scene: &Scene, integrator: PathIntegrator, rounds: u32, sampler: SamplerKind, seed: u64, threads: usize) -> PathIntegrator {
    trained(scene, integrator, Learn::Bounces, rounds, sampler, seed, threads)
}

fn render_image(scene: &Scene, integrator: PathIntegrator, sampler: SamplerKind, spp: u32, seed: u64, threads: usize) -> Image {
    render(scene, &RenderSettings { spp, seed, threads, integrator, sampler }, &NoProgress).unwrap().0
}

/// `test` agrees with `reference` (independent samples) in every block of a 4 x 4 grid and
/// in the image mean within 4.5 standard errors of the difference, and those errors are
/// small enough to mean something.
fn assert_agree(name: &str, test: &Image, test_sampler: SamplerKind, reference: &Image) {
    let bound = variance_bound(test_sampler);
    for channel in 0..3 {
        let (mt, mr) = (common::block_means(test, 4, channel), common::block_means(reference, 4, channel));
        for (k, ((xt, st), (xr, sr))) in mt.iter().zip(&mr).enumerate() {
            let se = (sr * sr + bound * st * st).sqrt();
            let z = (xt - xr) / se;
            assert!(z.abs() < 4.5, "{name}, channel {channel}, block {k}: {xt:.5} vs {xr:.5} (z = {z:.2}, se {se:.2e})");
            assert!(se < 0.012 * xr.abs().max(1e-3), "{name}, channel {channel}, block {k}: standard error {se:.2e} too large to be useful ({xr:.4})");
        }
    }
    let (mean_t, mean_r) = (test.mean(), reference.mean());
    let se = (reference.mean_standard_error().powi(2) + bound * test.mean_standard_error().powi(2)).sqrt();
    assert!((mean_t - mean_r).abs() < 4.5 * se, "{name}: image means {mean_t} vs {mean_r} (se {se:.2e})");
}

/// Guided box-room (portals mixed with the dome, two diffuse bounces and more) converges to
/// the unguided image, with the independent and with the Sobol sampler.
#[test]
fn guided_box_room_converges_to_the_unguided_image() {
    let scene = Scene::build(box_room(48, 36), &BuildOptions::default()).unwrap();
    let plain = common::integrator_with_strategy(&scene, DomeStrategy::Mix);
    let reference = render_image(&scene, plain.clone(), SamplerKind::Independent, 1024, 1, 0);
    for (sampler, seed) in [(SamplerKind::Independent, 2), (SamplerKind::Sobol, 3)] {
        let integrator = guided(&scene, plain.clone(), 4, sampler, seed, 0);
        let image = render_image(&scene, integrator, sampler, 512, seed, 0);
        assert_agree(&format!("guided box-room ({})", sampler.name()), &image, sampler, &reference);
    }
}

/// box-room with the learned dome in next-event estimation converges to the plain image:
/// `learned` (mixed with the dome's own sampling) and `auto`'s untuned mixture (portals,
/// portal-masked where the dome is an image, learned and the dome's own sampling, equally
/// likely), with either sampler; and with both the learned dome and the guide of the bounces.
#[test]
fn learned_dome_box_room_converges_to_the_plain_image() {
    let scene = Scene::build(box_room(48, 36), &BuildOptions::default()).unwrap();
    let plain = common::integrator_with_strategy(&scene, DomeStrategy::Mix);
    let reference = render_image(&scene, plain.clone(), SamplerKind::Independent, 1024, 1, 0);
    for (strategy, sampler, seed) in [(DomeStrategy::Learned, SamplerKind::Independent, 31), (DomeStrategy::Auto, SamplerKind::Sobol, 32)] {
        let integrator = trained(&scene, untrained(&scene, strategy), Learn::Dome, 4, sampler, seed, 0);
        let image = render_image(&scene, integrator, sampler, 512, seed, 0);
        assert_agree(&format!("learned dome box-room ({}, {})", strategy.name(), sampler.name()), &image, sampler, &reference);
    }
    let both = guided(&scene, trained(&scene, untrained(&scene, DomeStrategy::Auto), Learn::Dome, 3, SamplerKind::Sobol, 33, 0), 3, SamplerKind::Sobol, 33, 0);
    let image = render_image(&scene, both, SamplerKind::Sobol, 512, 33, 0);
    assert_agree("learned dome and guided bounces, box-room", &image, SamplerKind::Sobol, &reference);
}

/// Direct light only, the learned dome mixed with the dome's own sampling: the floor's
/// radiance is its albedo over pi times the exact irradiance through both openings
/// (box-room/SOURCE.md), and the learned dome makes the estimate less noisy than the dome's
/// own sampling alone (measured: standard errors 0.78x and 0.80x the dome's; the bar leaves
/// room for the training's noise).
#[test]
fn learned_dome_matches_the_exact_floor_irradiance() {
    let scene = Scene::build(box_room(48, 36), &BuildOptions::default()).unwrap();
    let mut plain = common::integrator_with_strategy(&scene, DomeStrategy::DOME);
    plain.max_depth = Some(2);
    let mut learned = untrained(&scene, DomeStrategy::Learned);
    learned.max_depth = Some(2);
    let learned = trained(&scene, learned, Learn::Dome, 7, SamplerKind::Independent, 41, 0);
    for (point, e_exact) in common::box_room::FLOOR_IRRADIANCE {
        let expected = f64::from(common::box_room::FLOOR_ALBEDO) / std::f64::consts::PI * e_exact;
        let origin = point + Vec3::Y;
        let (mean, se) = common::estimate_radiance(&scene, &learned, origin, -Vec3::Y, 200_000, 42);
        assert!((mean - expected).abs() < 4.0 * se, "floor {point}: {mean} +- {se}, exact {expected}");
        assert!(se < 0.01 * expected, "standard error {se} too large for a useful test");
        let (_, se_plain) = common::estimate_radiance(&scene, &plain, origin, -Vec3::Y, 200_000, 42);
        assert!(se < 0.85 * se_plain, "floor {point}: the learned dome's standard error {se:.2e} is not below the dome's own {se_plain:.2e} ({})", learned.dome_sampling.learned_dome().unwrap().stats);
    }
}

/// The radiance everywhere inside a closed sphere that emits `le` inwards and reflects
/// diffusely with albedo `a`: `L = le + a L`, so `L = le / (1 - a)`.
fn interior_furnace(albedo: f32, le: f32) -> Scene {
    let desc = SceneDescription {
        source: "<interior furnace>".into(),
        camera: CameraDesc { to_world: look_at(Vec3::new(0.3, -0.2, 0.1), Vec3::new(1.0, 0.4, 0.6), Vec3::Y), fov_degrees: 80.0, fov_axis: FovAxis::X },
        film: FilmDesc { width: 16, height: 12, crop: None, filter: FilterDesc::Box },
        spp: 64,
        integrator: IntegratorDesc { max_depth: -1, rr_depth: 5, hide_emitters: false },
        materials: vec![Material::diffuse(Rgb::splat(albedo))],
        meshes: vec![],
        spheres: vec![SphereDesc { center: Vec3::ZERO, radius: 1.0, flip_normals: true, material: 0, emission: Some(Rgb::splat(le)) }],
        dome: None,
        portals: vec![],
        portal_weight: None,
        sampler: None,
        warnings: vec![],
    };
    Scene::build(desc, &BuildOptions::default()).expect("the interior furnace builds")
}

/// Inside the furnace every pixel sees `le / (1 - a)`: guided renders with either sampler
/// match it per pixel and in the image mean. A wrong mixture pdf (the BSDF's alone) fails
/// this: the guide's directions would be weighted as if the BSDF had drawn them.
#[test]
fn guided_interior_furnace_matches_its_exact_radiance() {
    let (albedo, le) = (0.5, 1.0);
    let exact = f64::from(le / (1.0 - albedo));
    let scene = interior_furnace(albedo, le);
    let plain = PathIntegrator::from_desc(&scene.settings.integrator);
    for (sampler, seed) in [(SamplerKind::Independent, 21), (SamplerKind::Sobol, 22)] {
        let integrator = guided(&scene, plain.clone(), 3, sampler, seed, 0);
        let image = render_image(&scene, integrator, sampler, 1024, seed, 0);
        let bound = variance_bound(sampler);
        let mut worst = 0.0f64;
        for (p, v) in image.pixels.iter().zip(&image.variance) {
            for k in 0..3 {
                let se = (bound * v[k] as f64).sqrt();
                worst = worst.max((p[k] as f64 - exact).abs() / se);
            }
        }
        // 16 * 12 * 3 pixel channels: 5.5 sigma has probability ~4e-8 each.
        assert!(worst < 5.5, "{}: a pixel is {worst:.1} standard errors from {exact}", sampler.name());
        let (mean, se) = (image.mean(), bound.sqrt() * image.mean_standard_error());
        assert!((mean - exact).abs() < 4.0 * se, "{}: image mean {mean} is not {exact} (se {se:.2e})", sampler.name());
        assert!(se < 0.002 * exact, "{}: standard error {se:.2e} too large for a useful test", sampler.name());
    }
}

/// The same training on 1 and on 3 threads gives the same guides (learned dome and bounces)
/// and so the same image bit for bit; that image differs from the unguided one (the guides are
/// in effect).
#[test]
fn guided_images_do_not_depend_on_the_thread_count() {
    let scene = Scene::build(box_room(20, 14), &BuildOptions::default()).unwrap();
    let plain = common::integrator_with_strategy(&scene, DomeStrategy::Mix);
    let learned = untrained(&scene, DomeStrategy::Learned);
    let one = guided(&scene, trained(&scene, learned.clone(), Learn::Dome, 3, SamplerKind::Sobol, 5, 1), 3, SamplerKind::Sobol, 5, 1);
    let three = guided(&scene, trained(&scene, learned, Learn::Dome, 3, SamplerKind::Sobol, 5, 3), 3, SamplerKind::Sobol, 5, 3);
    for (a, b) in [(one.guide.as_ref(), three.guide.as_ref()), (one.dome_sampling.learned_dome(), three.dome_sampling.learned_dome())] {
        let (s1, s3) = (&a.unwrap().stats, &b.unwrap().stats);
        assert_eq!((s1.spatial_leaves, s1.quadtree_nodes, s1.bytes), (s3.spatial_leaves, s3.quadtree_nodes, s3.bytes));
    }
    let image_one = render_image(&scene, one, SamplerKind::Sobol, 8, 5, 1);
    let image_three = render_image(&scene, three, SamplerKind::Sobol, 8, 5, 3);
    assert!(image_one == image_three, "guided renders differ between 1 and 3 threads");
    assert!(image_one != render_image(&scene, plain, SamplerKind::Sobol, 8, 5, 1), "the guide changed nothing");
}
