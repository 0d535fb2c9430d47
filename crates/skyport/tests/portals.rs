//! Portals are a sampling strategy only: every dome strategy converges to the same image,
//! including when an opening has no portal, and each matches the exact direct lighting.
//! (On box-room, built in code: these tests run on a fresh clone.)

mod common;

use std::f32::consts::PI;

use glam::Vec3;
use skyport::diagnostics::Diagnostic;
use common::box_room::{box_room, FLOOR_ALBEDO, FLOOR_IRRADIANCE, WINDOW};
use skyport::integrator::DomeStrategy;
use skyport::description::PortalDesc;
use skyport::scene::{BuildOptions, Scene};

#[test]
fn every_strategy_converges_to_the_dome_image_on_box_room() {
    let scene = Scene::build(box_room(48, 36), &BuildOptions::default()).unwrap();
    assert_eq!(scene.portals.len(), 2);
    let reference = common::render_with_strategy(&scene, DomeStrategy::DOME, 1024, 1);
    for (strategy, spp) in [(DomeStrategy::PORTAL_AREA, 256), (DomeStrategy::PORTAL_SOLID_ANGLE, 256), (DomeStrategy::Mix, 256)] {
        let img = common::render_with_strategy(&scene, strategy, spp, 2);
        common::assert_images_agree(strategy.name(), &img, &reference);
    }
}

/// The window alone has a portal: the skylight's light must still arrive (through BSDF
/// sampling, and through the dome half of the mixture).
#[test]
fn an_opening_without_portal_still_receives_light() {
    let mut desc = box_room(48, 36);
    desc.portals = vec![PortalDesc { corners: WINDOW, origin: Diagnostic::new("test", None, "window") }];
    let scene = Scene::build(desc, &BuildOptions::default()).unwrap();
    let reference = common::render_with_strategy(&scene, DomeStrategy::DOME, 1024, 3);
    for strategy in [DomeStrategy::PORTAL_SOLID_ANGLE, DomeStrategy::Mix] {
        let img = common::render_with_strategy(&scene, strategy, 512, 4);
        common::assert_images_agree(&format!("{} with the window portal only", strategy.name()), &img, &reference);
    }
}

/// box-room/SOURCE.md's exact floor irradiance, for each strategy (direct light only).
#[test]
fn each_strategy_matches_the_exact_floor_irradiance() {
    let mut desc = box_room(8, 6);
    desc.integrator.max_depth = 2;
    let scene = Scene::build(desc, &BuildOptions::default()).unwrap();
    for strategy in DomeStrategy::ALL {
        let integrator = common::integrator_with_strategy(&scene, strategy);
        // The dome's own sampling, and the learned dome (half the dome's own sampling, learned
        // from this 8 x 6 image's few paths), need more samples for the same standard error.
        let n = if matches!(strategy, DomeStrategy::DOME | DomeStrategy::Learned) { 1_000_000 } else { 100_000 };
        for (point, e_exact) in FLOOR_IRRADIANCE {
            let expected = f64::from(FLOOR_ALBEDO) / PI as f64 * e_exact;
            let (mean, se) = common::estimate_radiance(&scene, &integrator, point + Vec3::Y, -Vec3::Y, n, 5);
            assert!((mean - expected).abs() < 4.0 * se, "{}: floor {point}: {mean} +- {se}, exact {expected}", strategy.name());
            assert!(se < 0.004 * expected, "{}: standard error {se} too large", strategy.name());
        }
    }
}

/// A portal that faces away from every visible point gets a warning, and a degenerate one is
/// reported and ignored; neither changes the image's expectation.
#[test]
fn bad_portals_are_reported() {
    let mut desc = box_room(32, 24);
    // The skylight with its corners in the wrong order: the normal points up, out of the room.
    let outward = [Vec3::new(1.0, 3.0, 1.5), Vec3::new(1.0, 3.0, 2.5), Vec3::new(2.0, 3.0, 2.5), Vec3::new(2.0, 3.0, 1.5)];
    let degenerate = [Vec3::new(1.0, 3.0, 1.5); 4];
    desc.portals = vec![
        PortalDesc { corners: outward, origin: Diagnostic::new("test.xml", Some(7), "portal 'outward'") },
        PortalDesc { corners: degenerate, origin: Diagnostic::new("test.xml", Some(9), "portal 'flat'") },
    ];
    let scene = Scene::build(desc, &BuildOptions::default()).unwrap();
    let text: Vec<String> = scene.warnings.iter().map(|w| w.to_string()).collect();
    assert!(text.iter().any(|w| w.starts_with("test.xml:7: portal 'outward'") && w.contains("inner side")), "{text:?}");
    assert!(text.iter().any(|w| w.starts_with("test.xml:9: portal 'flat'") && w.contains("ignored")), "{text:?}");
    assert_eq!(scene.portals.len(), 1);
}
