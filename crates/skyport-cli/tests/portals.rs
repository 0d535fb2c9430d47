//! `skyport portals` and the coverage report of `render`, as a user meets them: the demo's
//! skylight is found and written in Mitsuba 3 syntax that loads back as the same rectangle,
//! pbrt-v4 lists are written on request, and a render reports its portals' coverage (no
//! warning where they cover it all) and writes the coverage map.

mod common;

use common::{ok, scratch, skyport};
use skyport_loaders::load::{load_scene, SceneLoadOptions};

#[test]
fn portals_finds_the_demo_skylight_and_writes_loadable_mitsuba() {
    let dir = scratch("portals");
    let out = dir.join("portals.xml");
    let stderr = ok(&skyport(&["portals", "--demo", "--width", "64", "--height", "48", "-o", out.to_str().unwrap()]));
    assert!(stderr.contains("| P1 |") && stderr.contains("| none |"), "no table:\n{stderr}");
    assert!(stderr.contains("the scene's own 1 portals"), "{stderr}");
    // The written file, included by a scene, gives back one portal over the demo's skylight.
    let scene = dir.join("scene.xml");
    let sensor = r#"<sensor type="perspective"><float name="fov" value="60"/><film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="6"/></film></sensor>"#;
    let dome = r#"<emitter type="constant"/><shape type="sphere"><float name="radius" value="0.1"/></shape>"#;
    std::fs::write(&scene, format!("<scene version=\"3.0.0\">{sensor}{dome}<include filename=\"{}\"/></scene>", out.display())).unwrap();
    let desc = load_scene(&scene, &SceneLoadOptions::default()).expect("the written portals load");
    assert_eq!(desc.portals.len(), 1);
    let truth = skyport::demo::demo_scene(8, 6).portals[0].corners;
    let found = desc.portals[0].corners;
    let err = truth.iter().map(|t| found.iter().map(|c| (*c - *t).length()).fold(f32::INFINITY, f32::min)).fold(0.0, f32::max);
    assert!(err < 0.1, "corners {found:?} vs {truth:?}");
    let n = (found[1] - found[0]).cross(found[3] - found[0]).normalize();
    assert!(n.y < -0.9999, "normal {n} must point down into the room");
}

#[test]
fn portals_writes_pbrt_lists() {
    let dir = scratch("portals-pbrt");
    let out = dir.join("portals.pbrt");
    ok(&skyport(&["portals", "--demo", "--width", "32", "--height", "24", "--spp", "8", "-o", out.to_str().unwrap()]));
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text.matches("\"point3 portal\" [").count(), 1, "{text}");
}

#[test]
fn render_reports_coverage_and_writes_the_map() {
    let dir = scratch("coverage");
    let exr = dir.join("demo.exr");
    let map = dir.join("coverage.png");
    let stderr = ok(&skyport(&[
        "render", "--demo", "--width", "32", "--height", "24", "--spp", "1", "--quiet", "-o", exr.to_str().unwrap(), "--coverage-map",
        map.to_str().unwrap(),
    ]));
    assert!(stderr.contains("portal coverage: 0.0% of the sky light"), "{stderr}");
    assert!(!stderr.contains("skyport portals"), "no warning for a covered scene: {stderr}");
    assert!(map.exists());
}
