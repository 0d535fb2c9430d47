//! The command line as a user meets it: the demo renders, compare measures, and every kind of
//! bad input ends with a clear message naming the file (and line) and exit code 1, never a
//! panic.

mod common;

use std::path::{Path, PathBuf};

use common::{ok, ok_stdout, refused, s, scratch, size, skyport};

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const CAMERA: &str = r#"<sensor type="perspective"><float name="fov" value="60"/>
  <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="6"/></film></sensor>"#;

fn scene_with(body: &str) -> String {
    format!("<scene version=\"3.0.0\">\n{CAMERA}\n{body}\n</scene>\n")
}

#[test]
fn demo_renders_and_compare_measures() {
    let dir = scratch("demo");
    let exr = dir.join("demo.exr");
    let out = skyport(&["render", "--demo", "--width", "32", "--height", "24", "--spp", "2", "--quiet", "-o", exr.to_str().unwrap()]);
    let stderr = ok(&out);
    assert!(exr.exists() && dir.join("demo.png").exists());
    assert!(stderr.contains("samples/s") && stderr.contains("rays/s"), "no summary line:\n{stderr}");
    let map = dir.join("err.png");
    let stdout = ok_stdout(&skyport(&["compare", exr.to_str().unwrap(), exr.to_str().unwrap(), "--error-map", map.to_str().unwrap()]));
    assert!(stdout.contains("relMSE     0.000000e0"), "{stdout}");
    assert!(map.exists());
}

#[test]
fn missing_scene_file() {
    refused(&skyport(&["render", "/nonexistent/scene.xml"]), &["/nonexistent/scene.xml"]);
}

#[test]
fn malformed_xml() {
    let dir = scratch("malformed");
    let p = write(&dir, "bad.xml", "<scene version=\"3.0.0\">\n  <shape type=\"obj\">\n</scene>\n");
    refused(&skyport(&["render", p.to_str().unwrap()]), &["bad.xml:"]);
}

#[test]
fn unknown_required_plugin() {
    let dir = scratch("plugin");
    let p = write(&dir, "plugin.xml", &scene_with("<shape type=\"sphere\"><bsdf type=\"glitter\"/></shape>"));
    refused(&skyport(&["render", p.to_str().unwrap()]), &["plugin.xml:", "glitter"]);
}

#[test]
fn mesh_that_is_not_an_obj() {
    let dir = scratch("notobj");
    std::fs::write(dir.join("mesh.obj"), [0u8, 159, 146, 150, 255, 0, 1, 2]).unwrap();
    let p = write(&dir, "scene.xml", &scene_with("<shape type=\"obj\"><string name=\"filename\" value=\"mesh.obj\"/></shape>"));
    refused(&skyport(&["render", p.to_str().unwrap()]), &["mesh.obj"]);
}

#[test]
fn nan_texel_in_environment_map() {
    let dir = scratch("nan");
    let hdr = dir.join("nan.exr");
    let mut texels = vec![skyport::Rgb::ONE; 8 * 4];
    texels[5] = skyport::Rgb::new(f32::NAN, 0.0, 0.0);
    skyport::image_io::write_exr(&hdr, 8, 4, &texels).unwrap();
    let body = "<shape type=\"sphere\"/><emitter type=\"envmap\"><string name=\"filename\" value=\"nan.exr\"/></emitter>";
    let p = write(&dir, "scene.xml", &scene_with(body));
    refused(&skyport(&["render", p.to_str().unwrap()]), &["nan.exr", "NaN"]);
}

#[test]
fn zero_and_absurd_resolution() {
    let dir = scratch("res");
    for (w, h) in [("0", "6"), ("100000", "100000")] {
        let text = format!(
            "<scene version=\"3.0.0\"><sensor type=\"perspective\"><film type=\"hdrfilm\"><integer name=\"width\" value=\"{w}\"/><integer name=\"height\" value=\"{h}\"/></film></sensor><shape type=\"sphere\"/></scene>"
        );
        let p = write(&dir, "scene.xml", &text);
        refused(&skyport(&["render", p.to_str().unwrap()]), &["scene.xml:", "resolution"]);
    }
    refused(&skyport(&["render", "--demo", "--width", "0", "--height", "10"]), &["resolution"]);
    refused(&skyport(&["render", "--demo", "--width", "99999", "--height", "99999"]), &["resolution"]);
}

#[test]
fn empty_scene() {
    let dir = scratch("empty");
    let p = write(&dir, "empty.xml", "<scene version=\"3.0.0\"/>\n");
    refused(&skyport(&["render", p.to_str().unwrap()]), &["empty.xml", "empty"]);
}

#[test]
fn compare_exact_checks_the_float_bits() {
    let dir = scratch("exact");
    let (a, b, c) = (dir.join("a.exr"), dir.join("b.exr"), dir.join("c.exr"));
    let mut pixels = vec![skyport::Rgb::ONE; 16];
    skyport::image_io::write_exr(&a, 4, 4, &pixels).unwrap();
    skyport::image_io::write_exr_with_attributes(&b, 4, 4, &pixels, &[("skyport.spp", "7".into())]).unwrap();
    pixels[5].y = f32::from_bits(1.0f32.to_bits() + 1);
    skyport::image_io::write_exr(&c, 4, 4, &pixels).unwrap();
    let stdout = ok_stdout(&skyport(&["compare", "--exact", a.to_str().unwrap(), b.to_str().unwrap()]));
    assert!(stdout.contains("bit-identical yes (16 pixels)"), "headers differ, pixels do not:\n{stdout}");
    // One ulp in one channel: MSE rounds to zero in print, --exact does not.
    let out = skyport(&["compare", "--exact", a.to_str().unwrap(), c.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("bit-identical no (1 of 16 pixels differ)"));
    refused(&out, &["1 of 16 pixels"]);
}

#[test]
fn compare_size_mismatch() {
    let dir = scratch("cmp");
    let a = dir.join("a.exr");
    let b = dir.join("b.exr");
    skyport::image_io::write_exr(&a, 4, 4, &[skyport::Rgb::ONE; 16]).unwrap();
    skyport::image_io::write_exr(&b, 2, 4, &[skyport::Rgb::ONE; 8]).unwrap();
    refused(&skyport(&["compare", a.to_str().unwrap(), b.to_str().unwrap()]), &["4x4", "2x4"]);
    refused(&skyport(&["compare", a.to_str().unwrap(), "/nonexistent/ref.exr"]), &["/nonexistent/ref.exr"]);
}

#[test]
fn demo_draws_the_labelled_strip_of_bench() {
    let dir = scratch("demo-strip");
    let out = dir.join("demo");
    let stdout = ok_stdout(&skyport(&["demo", "--width", "16", "--height", "12", "--spp", "1", "--reference-spp", "2", "--quiet", "-o", s(&out)]));
    assert!(stdout.contains("| portal-solid-angle |"), "{stdout}");
    // Dome, portal area, portal solid angle and the reference: four columns of 16 px with 6 px
    // gaps; a 58 px label band above the image and error-map rows of 12 px.
    assert_eq!(size(&out.join("comparison.png")), (4 * 16 + 5 * 6, 58 + 2 * 12 + 3 * 6));
    for name in ["table.md", "dome.png", "portal-area.png", "portal-solid-angle.png", "reference.exr"] {
        assert!(out.join(name).exists(), "no {name}");
    }
    // Any scene file: a pbrt scene without portals compares what it supports (dome sampling,
    // the learned dome, auto) beside the reference.
    let pbrt = Path::new(env!("CARGO_MANIFEST_DIR")).join("../skyport-loaders/tests/fixtures/pbrt/box-room.pbrt");
    let args = ["demo", s(&pbrt), "--width", "16", "--height", "12", "--spp", "1", "--reference-spp", "2", "--quiet", "-o", s(&out)];
    ok(&skyport(&args));
    assert_eq!(size(&out.join("comparison.png")), (4 * 16 + 5 * 6, 58 + 2 * 12 + 3 * 6));
    refused(&skyport(&[&args[..], &["--dome-sampling", "portal-area"]].concat()), &["--dome-sampling portal-area", "no", "--portal"]);
}
