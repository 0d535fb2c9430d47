//! Finding openings: `find_portals` finds box-room's window and skylight (corners within 2%
//! of the room's size), the demo's skylight, Sponza's roof and the living room's windows
//! with their reveals; it is deterministic whatever the thread count; rendering with the
//! found portals converges to the dome image; an outdoor scene gets none; and the coverage
//! of a scene's own portals is measured (the living room's leave about a third uncovered);
//! `auto` finds the portals of a scene that has none and stays unbiased.

mod common;

use glam::Vec3;
use skyport::demo::demo_scene;
use skyport::description::{PortalDesc, SceneDescription};
use skyport::diagnostics::Diagnostic;
use skyport::integrator::{setup, DomeStrategy, IntegratorOptions, TechniqueKind};
use skyport::render::{render, NoProgress, RenderSettings};
use skyport::sampler::SamplerKind;
use skyport::openings::{find_portals, measure_coverage, EscapeOptions, FoundPortals, COVERAGE_PATHS};
use skyport::scene::{BuildOptions, Scene};
use portal_sampling::{Escape, Portal};

use common::box_room::{box_room, SKYLIGHT, WINDOW};

fn build(desc: SceneDescription) -> Scene {
    Scene::build(desc, &BuildOptions::default()).expect("scene builds")
}

fn found(scene: &Scene, threads: usize) -> FoundPortals {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| find_portals(scene, &EscapeOptions::default())).expect("the scene has a dome")
}

/// The largest distance from a corner of `truth` to the nearest corner of `portal`, and
/// the cosine between their normals.
fn corner_error(portal: &Portal, truth: [Vec3; 4]) -> (f32, f32) {
    let corners = portal.corners();
    let error = truth.iter().map(|t| corners.iter().map(|c| (*c - *t).length()).fold(f32::INFINITY, f32::min)).fold(0.0, f32::max);
    let normal = (truth[1] - truth[0]).cross(truth[3] - truth[0]).normalize();
    (error, portal.normal().dot(normal))
}

/// The found portal nearest `truth` (by corner error).
fn nearest(portals: &[Portal], truth: [Vec3; 4]) -> (f32, f32) {
    portals.iter().map(|p| corner_error(p, truth)).min_by(|a, b| a.0.total_cmp(&b.0)).expect("at least one portal")
}

#[test]
fn finds_both_openings_of_box_room_within_two_percent() {
    let scene = build(box_room(64, 48));
    let result = found(&scene, 0);
    let portals = result.portals();
    assert_eq!(portals.len(), 2, "window and skylight: {portals:?}");
    // 2% of the room's 4 m.
    for (name, truth) in [("window", WINDOW), ("skylight", SKYLIGHT)] {
        let (error, cos) = nearest(&portals, truth);
        assert!(error < 0.08, "{name}: corners {error:.4} m from the true ones");
        assert!(cos > 0.9999, "{name}: normal off by acos {cos}");
    }
    assert!(result.coverage.uncovered_share() < 0.005, "found portals leave {:.3} uncovered", result.coverage.uncovered_share());
    assert!(!result.placement.outdoors);
    // The room's own portals cover the same light.
    let own = result.coverage_of(scene.portals.portals());
    assert!(own.uncovered_share() < 0.005, "own portals leave {:.3}", own.uncovered_share());
}

#[test]
fn the_found_portals_do_not_depend_on_the_thread_count() {
    let scene = build(box_room(64, 48));
    let (a, b) = (found(&scene, 1), found(&scene, 2));
    assert_eq!(a.portals(), b.portals());
    assert_eq!(a.coverage, b.coverage);
    assert_eq!(a.rays, b.rays);
}

/// The found portals replace box-room's own; portal sampling through them converges to the
/// dome image (they are only a sampling strategy).
#[test]
fn rendering_with_the_found_portals_is_unbiased() {
    let scene = build(box_room(48, 36));
    let portals = found(&scene, 0).portals();
    let mut desc = box_room(48, 36);
    desc.portals = portals
        .iter()
        .enumerate()
        .map(|(i, p)| PortalDesc { corners: p.corners(), origin: Diagnostic::new("found", None, format!("found portal {i}")) })
        .collect();
    let with_found = build(desc);
    assert_eq!(with_found.portals.len(), 2);
    assert!(with_found.warnings.is_empty(), "{:?}", with_found.warnings);
    let reference = common::render_with_strategy(&with_found, DomeStrategy::DOME, 1024, 1);
    for strategy in [DomeStrategy::PORTAL_SOLID_ANGLE, DomeStrategy::Mix] {
        let img = common::render_with_strategy(&with_found, strategy, 256, 2);
        common::assert_images_agree(strategy.name(), &img, &reference);
    }
}

#[test]
fn finds_the_demo_skylight() {
    let desc = demo_scene(64, 48);
    let truth = desc.portals[0].corners;
    let scene = build(desc);
    let portals = found(&scene, 0).portals();
    assert_eq!(portals.len(), 1, "{portals:?}");
    let (error, cos) = corner_error(&portals[0], truth);
    let size = (truth[2] - truth[0]).length();
    assert!(error < 0.02 * 5.0 && cos > 0.9999, "corners {error:.4} off (skylight diagonal {size:.2}), normal cos {cos}");
}

/// A floor and a few objects under the open sky: no enclosure, no portals.
#[test]
fn an_outdoor_scene_gets_no_portals() {
    let mut desc = demo_scene(64, 48);
    desc.meshes.retain(|m| m.name == "floor" || m.name.ends_with("block"));
    desc.portals.clear();
    let result = found(&build(desc), 0);
    assert!(result.placement.outdoors, "enclosed share {}", result.placement.enclosed_share);
    assert!(result.portals().is_empty());
    assert!(result.placement.enclosed_share < 0.5);
}

/// `auto` in a scene without portals looks for the openings itself: in box-room with its
/// portals removed it finds the window and the skylight, its pilot gives portal sampling
/// through them weight, and the image converges to the dome image (the found portals are
/// only a sampling strategy); with `find_portals` off it finds none, and outdoors it finds
/// none and samples without portals.
#[test]
fn auto_finds_the_portals_of_a_scene_without_any_and_stays_unbiased() {
    let mut desc = box_room(48, 36);
    desc.portals.clear();
    let scene = build(desc);
    assert!(scene.portals.is_empty());
    let options = IntegratorOptions { threads: 2, ..IntegratorOptions::new(DomeStrategy::Auto) };
    let integrator = setup(&scene, &options).expect("sets up");
    let ds = &integrator.dome_sampling;
    let search = ds.portal_search().expect("auto searched for openings");
    assert_eq!((search.found, ds.portals().len()), (2, 2), "window and skylight: {search}");
    assert!(search.uncovered < 0.005, "{search}");
    let portal_weight = ds.weights().get(TechniqueKind::PortalSolidAngle);
    assert!(portal_weight > 0.5, "the pilot should choose the found portals: {}", ds.weights());
    let reference = common::render_with_strategy(&scene, DomeStrategy::DOME, 1024, 1);
    let settings = RenderSettings { spp: 256, seed: 2, threads: 0, integrator, sampler: SamplerKind::Independent };
    let image = render(&scene, &settings, &NoProgress).expect("renders").0;
    common::assert_images_agree("auto over found portals", &image, &reference);

    let off = setup(&scene, &IntegratorOptions { find_portals: false, ..options }).expect("sets up");
    assert!(off.dome_sampling.portal_search().is_none() && off.dome_sampling.portals().is_empty());

    let mut outdoors = demo_scene(64, 48);
    outdoors.meshes.retain(|m| m.name == "floor" || m.name.ends_with("block"));
    outdoors.portals.clear();
    let outdoors = build(outdoors);
    let integrator = setup(&outdoors, &options).expect("sets up");
    let ds = &integrator.dome_sampling;
    assert_eq!(ds.portal_search().map(|s| s.found), Some(0));
    assert!(ds.portals().is_empty());
    assert_eq!(ds.weights().get(TechniqueKind::PortalSolidAngle), 0.0);
}

/// The weighted share of `escapes` for which `hit` holds, and its standard error (of a
/// ratio estimator: `sqrt(Σ w² (x - R)²) / Σ w`).
fn share_and_error(escapes: &[Escape], hit: impl Fn(&Escape) -> bool) -> (f64, f64) {
    let total: f64 = escapes.iter().map(|e| e.weight).sum();
    let share = escapes.iter().filter(|e| hit(e)).map(|e| e.weight).sum::<f64>() / total;
    let var: f64 = escapes.iter().map(|e| (e.weight * (f64::from(u8::from(hit(e))) - share)).powi(2)).sum();
    (share, var.sqrt() / total)
}

/// Coverage of box-room's own portals with the skylight's left out: the light that crosses
/// no portal is the skylight's, as much as crosses the found skylight portal on independent
/// paths (another seed), within their standard errors.
#[test]
fn coverage_counts_the_light_of_an_opening_without_portal() {
    let mut desc = box_room(64, 48);
    desc.portals.retain(|p| p.corners == WINDOW);
    let scene = build(desc);
    assert_eq!(scene.portals.len(), 1);
    let (coverage, set) = measure_coverage(&scene, COVERAGE_PATHS).expect("portals and a dome");
    let window = scene.portals.portals()[0];
    let (share, se) = share_and_error(&set.escapes, |e| window.intersect(e.origin, e.direction).is_none());
    assert!((share - coverage.uncovered_share()).abs() < 1e-9);
    let full = build(box_room(64, 48));
    let pool = rayon::ThreadPoolBuilder::new().build().unwrap();
    let other = pool.install(|| find_portals(&full, &EscapeOptions { seed: 99, ..EscapeOptions::default() })).unwrap();
    let skylight = *other.portals().iter().find(|p| corner_error(p, SKYLIGHT).0 < 0.08).expect("skylight found");
    let (expected, se_expected) = share_and_error(&other.escapes.escapes, |e| skylight.intersect(e.origin, e.direction).is_some());
    assert!(share > 0.1, "the skylight carries a real share: {share}");
    let z = (share - expected) / (se * se + se_expected * se_expected).sqrt();
    assert!(z.abs() < 4.5, "uncovered {share:.4} vs skylight share {expected:.4} (z = {z:.2})");
}

#[test]
#[ignore = "needs ../shared/scenes"]
fn finds_the_sponza_roof() {
    let desc = skyport_loaders_scene("sponza/scene.xml");
    let scene = build(desc);
    let result = found(&scene, 0);
    let portals = result.portals();
    assert_eq!(portals.len(), 1, "{portals:?}");
    let roof = portals[0];
    assert!(roof.normal().dot(Vec3::NEG_Y) > 0.9999, "normal {}", roof.normal());
    // In the roof's rim heights (1291 ... 1304, SOURCE.md) or just above, and covering the
    // opening seen from straight above: x [-968, 837], z [-231.5, 155.8].
    let c = roof.corners();
    let (lo, hi) = (c.iter().fold(Vec3::INFINITY, |a, &b| a.min(b)), c.iter().fold(Vec3::NEG_INFINITY, |a, &b| a.max(b)));
    assert!((1285.0..1340.0).contains(&lo.y), "plane at y = {}", lo.y);
    assert!(lo.x < -960.0 && hi.x > 830.0 && lo.z < -225.0 && hi.z > 150.0, "{lo} .. {hi}");
    // At most 1.2x SOURCE.md's recommended 1900 x 466 (at 160 x 90 light from roof tiles
    // above the rim lifts the plane to y = 1326, where it is 1.09x; at 640 x 360 it lies at
    // y = 1308 and is 0.84x).
    assert!((hi.x - lo.x) * (hi.z - lo.z) < 1.2 * 1900.0 * 466.0, "{lo} .. {hi}");
    assert!(result.coverage.uncovered_share() < 0.02, "uncovered {}", result.coverage.uncovered_share());
}

#[test]
#[ignore = "needs ../shared/scenes"]
fn finds_the_living_room_windows_with_their_reveals() {
    let scene = build(skyport_loaders_scene("living-room/scene-with-portals.xml"));
    let result = found(&scene, 0);
    let own = result.coverage_of(scene.portals.portals());
    // The hand-placed portals on the inner wall faces miss the reveals: about a third.
    assert!((0.25..0.5).contains(&own.uncovered_share()), "own portals leave {:.3}", own.uncovered_share());
    assert!(result.coverage.uncovered_share() < 0.02, "found portals leave {:.4}", result.coverage.uncovered_share());
    // Each window W1-W4 (SOURCE.md) is crossed by a found portal: a ray from the room
    // through the window's centre, straight out.
    let windows = [
        (Vec3::new(0.5, 1.5, -2.533), Vec3::NEG_X),
        (Vec3::new(0.5, 1.5, -0.588), Vec3::NEG_X),
        (Vec3::new(0.7625, 1.5, -0.5), Vec3::Z),
        (Vec3::new(3.0, 1.5, -0.5), Vec3::Z),
    ];
    for (k, (o, d)) in windows.iter().enumerate() {
        assert!(result.portals().iter().any(|p| p.intersect(*o, *d).is_some()), "window W{} has no portal", k + 1);
    }
}

/// A scene of `../shared/scenes` (Mitsuba XML) at 160 x 90.
fn skyport_loaders_scene(path: &str) -> SceneDescription {
    let mut desc = skyport_loaders::load_scene(&common::shared_scenes().join(path), &Default::default()).expect("scene loads");
    desc.film.width = 160;
    desc.film.height = 90;
    desc.film.crop = None;
    desc
}
