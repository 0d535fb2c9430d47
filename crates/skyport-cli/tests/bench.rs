//! `skyport bench`, `skyport reference` and `render --reference/--time-limit` as a user runs
//! them, on the built-in demo scene at a tiny size: the table's numbers are `skyport
//! compare`'s on the written images, the pictures are PNGs of the expected size, a resumed
//! reference equals one uninterrupted render bit for bit, and bad arguments fail clearly.

mod common;

use std::path::{Path, PathBuf};

use common::{ok, ok_stdout, pixels, refused, s, scratch, size, skyport};

const W: &str = "32";
const H: &str = "24";

/// A demo reference of `spp` samples in `dir`.
fn reference(dir: &Path, spp: u32) -> PathBuf {
    let path = dir.join("ref.exr");
    ok(&skyport(&["reference", "--demo", "--width", W, "--height", H, "--spp", &spp.to_string(), "--quiet", "-o", s(&path)]));
    path
}

fn bench(dir: &Path, reference: &Path, extra: &[&str]) -> PathBuf {
    let out = dir.join("bench");
    let mut args = vec!["bench", "--demo", "--width", W, "--height", H, "--reference", s(reference), "--quiet", "-o", s(&out)];
    args.extend_from_slice(extra);
    ok(&skyport(&args));
    out
}

/// `skyport compare`'s value of `name` (e.g. "relMSE") in its output.
fn compare_value(stdout: &str, name: &str) -> String {
    stdout.lines().find_map(|l| l.strip_prefix(name).filter(|r| r.starts_with(' ')).map(|r| r.trim().to_string())).unwrap_or_else(|| panic!("no {name} in:\n{stdout}"))
}

#[test]
fn table_numbers_equal_compare_on_the_written_images() {
    let dir = scratch("table");
    let reference = reference(&dir, 32);
    let out = bench(&dir, &reference, &["--spp", "1,4", "--time-budget", "200ms"]);
    let csv = std::fs::read_to_string(out.join("table.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        &header[..11],
        ["budget", "strategy", "sampler", "guiding", "spp", "seconds", "samples/s", "MSE", "relMSE", "time to unit variance", "mean ratio"]
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3 * 7, "three budgets times the demo's seven strategies:\n{csv}");
    for row in &rows {
        let image = out.join("images").join(format!("{}-{}.exr", row[1], row[0]));
        let stdout = ok_stdout(&skyport(&["compare", s(&image), s(&reference)]));
        let num = |i: usize| row[i].parse::<f64>().unwrap();
        assert_eq!((row[2], row[3]), ("sobol", "off"), "the default sampler, unguided: {row:?}");
        assert_eq!(format!("{:.6e}", num(7)), compare_value(&stdout, "MSE"), "{row:?}");
        assert_eq!(format!("{:.6e}", num(8)), compare_value(&stdout, "relMSE"), "{row:?}");
        assert_eq!(format!("{:.6}", num(10)), compare_value(&stdout, "mean ratio"), "{row:?}");
        assert!((num(9) - num(8) * num(5)).abs() <= 1e-12 * num(9).abs(), "time to unit variance = relMSE x seconds: {row:?}");
        if row[1] == "dome" {
            assert_eq!((num(11), num(12)), (1.0, 1.0), "the baseline's ratios are 1: {row:?}");
        }
    }
    let md = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert!(md.contains("| strategy | sampler | guiding | spp | seconds | samples/s | MSE | relMSE | time to unit variance | mean ratio |"), "{md}");
    assert!(md.contains("Equal samples: 4 spp") && md.contains("Equal time: 0.2 s"), "{md}");

    // The equal-time image is a plain render of the samples it reached: the order is fixed.
    let timed = rows.iter().find(|r| r[0] == "0.2s" && r[1] == "portal-solid-angle").unwrap();
    let plain = dir.join("plain.exr");
    ok(&skyport(&["render", "--demo", "--width", W, "--height", H, "--spp", timed[4], "--dome-sampling", "portal-solid-angle", "--quiet", "-o", s(&plain)]));
    assert_eq!(pixels(&plain), pixels(&out.join("images/portal-solid-angle-0.2s.exr")));
}

#[test]
fn plot_and_strip_are_pngs_of_the_expected_size() {
    let dir = scratch("pictures");
    let reference = reference(&dir, 8);
    let out = bench(&dir, &reference, &["--dome-sampling", "dome,portal-solid-angle", "--spp", "1,2,4"]);
    assert_eq!(size(&out.join("convergence.png")), (1400, 560));
    // Three columns (two strategies and the reference) of 32 px with 6 px gaps; a 58 px label
    // band above the image and error-map rows of 24 px.
    assert_eq!(size(&out.join("strip.png")), (3 * 32 + 4 * 6, 58 + 2 * 24 + 3 * 6));
    let md = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert!(md.contains("equal-time ratio (dome / this)") && !md.contains("| mix |"), "{md}");
}

/// `--sampler` and `--guiding` lists cross with the strategies; the labels then name them,
/// and a guided bench image is the plain guided render of the same options bit for bit.
#[test]
fn bench_crosses_samplers_and_guiding_with_the_strategies() {
    let dir = scratch("crossed");
    let reference = reference(&dir, 8);
    let out = bench(&dir, &reference, &["--dome-sampling", "portal-solid-angle", "--sampler", "independent,sobol", "--guiding", "off,on", "--spp", "2"]);
    let csv = std::fs::read_to_string(out.join("table.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().skip(1).map(|l| l.split(',').collect()).collect();
    let crossed: Vec<(&str, &str)> = rows.iter().map(|r| (r[2], r[3])).collect();
    assert_eq!(crossed, [("independent", "off"), ("independent", "on"), ("sobol", "off"), ("sobol", "on")], "{csv}");
    let md = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert!(md.contains("equal-time ratio (portal-solid-angle independent / this)"), "{md}");
    // Four columns and the reference in the strip.
    assert_eq!(size(&out.join("strip.png")).0, 5 * 32 + 6 * 6);
    let guided = dir.join("guided.exr");
    ok(&skyport(&["render", "--demo", "--width", W, "--height", H, "--spp", "2", "--dome-sampling", "portal-solid-angle", "--sampler", "sobol", "--guiding", "on", "--quiet", "-o", s(&guided)]));
    let benched = pixels(&out.join("images/portal-solid-angle-sobol-guided-2spp.exr"));
    assert_eq!(pixels(&guided), benched, "the bench's guided image is the guided render");
    assert_ne!(pixels(&out.join("images/portal-solid-angle-sobol-2spp.exr")), benched, "guiding changed the image");
    // The learned dome's image (its training included) is the plain render's bit for bit.
    let learned_out = dir.join("learned");
    ok(&skyport(&["bench", "--demo", "--width", W, "--height", H, "--reference", s(&reference), "--quiet", "-o", s(&learned_out), "--dome-sampling", "dome,learned", "--spp", "2"]));
    let learned = dir.join("learned.exr");
    ok(&skyport(&["render", "--demo", "--width", W, "--height", H, "--spp", "2", "--dome-sampling", "learned", "--quiet", "-o", s(&learned)]));
    assert_eq!(pixels(&learned), pixels(&learned_out.join("images/learned-2spp.exr")), "the bench's learned-dome image is the render's");
    assert_ne!(pixels(&learned), pixels(&learned_out.join("images/dome-2spp.exr")), "the learned dome changed the image");
    // One value, not a list, where a command renders once.
    let listed = skyport(&["render", "--demo", "--width", W, "--height", H, "--spp", "1", "--guiding", "off,on", "--quiet", "-o", s(&guided)]);
    assert_eq!(listed.status.code(), Some(2), "{}", String::from_utf8_lossy(&listed.stderr));
}

#[test]
fn resumed_reference_equals_one_uninterrupted_render() {
    let dir = scratch("resume");
    let path = dir.join("ref.exr");
    let reference = |spp: &str, pass: &str| skyport(&["reference", "--demo", "--width", W, "--height", H, "--spp", spp, "--pass-spp", pass, "--quiet", "-o", s(&path)]);
    ok(&reference("3", "2"));
    assert!(dir.join("ref.exr.state").exists());
    let stderr = ok(&reference("7", "3"));
    assert!(stderr.contains("3 done"), "it resumed: {stderr}");
    let plain = dir.join("plain.exr");
    ok(&skyport(&["render", "--demo", "--width", W, "--height", H, "--spp", "7", "--seed", "1000003", "--dome-sampling", "auto", "--quiet", "-o", s(&plain)]));
    assert_eq!(pixels(&path), pixels(&plain), "passes 0..3 then 3..7 equal one 7-spp render bit for bit");

    // Done already: nothing to render, the image stays.
    ok(&reference("7", "3"));
    assert_eq!(pixels(&path), pixels(&plain));
    // Other settings, or fewer samples than saved: refused, with the way out.
    let other_seed = skyport(&["reference", "--demo", "--width", W, "--height", H, "--spp", "9", "--seed", "5", "--quiet", "-o", s(&path)]);
    refused(&other_seed, &["seed was '1000003', now '5'", "--restart"]);
    refused(&reference("4", "1"), &["already has 7 spp", "--restart"]);
    std::fs::write(dir.join("ref.exr.state"), b"garbage").unwrap();
    refused(&reference("8", "1"), &["ref.exr.state", "not a skyport reference state", "--restart"]);
}

#[test]
fn render_measures_against_a_reference_and_stops_at_the_time_limit() {
    let dir = scratch("render");
    let reference = reference(&dir, 16);
    let image = dir.join("img.exr");
    let out = skyport(&["render", "--demo", "--width", W, "--height", H, "--time-limit", "300ms", "--reference", s(&reference), "--quiet", "-o", s(&image)]);
    let stderr = ok(&out);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stderr.contains("spp reached"), "{stderr}");
    let compared = ok_stdout(&skyport(&["compare", s(&image), s(&reference)]));
    assert_eq!(compare_value(&stdout, "relMSE"), compare_value(&compared, "relMSE"));
    assert_eq!(compare_value(&stdout, "mean ratio"), compare_value(&compared, "mean ratio"));

    let mismatch = skyport(&["render", "--demo", "--width", "16", "--height", "12", "--spp", "1", "--reference", s(&reference), "--quiet", "-o", s(&image)]);
    refused(&mismatch, &["ref.exr", "32x24", "16x12"]);
}

#[test]
fn bad_bench_arguments_fail_clearly() {
    let dir = scratch("bad");
    let reference = reference(&dir, 2);
    let out = dir.join("out");
    let sized = |w: &str, h: &str, extra: &[&str]| {
        let mut args = vec!["bench", "--demo", "--width", w, "--height", h, "--quiet", "-o", s(&out)];
        args.extend_from_slice(extra);
        skyport(&args)
    };
    let run = |extra: &[&str]| sized(W, H, extra);
    refused(&run(&[]), &["--reference", "skyport reference"]);
    refused(&run(&["--reference", "/nonexistent/ref.exr"]), &["/nonexistent/ref.exr", "does not exist"]);
    refused(&sized("16", "12", &["--reference", s(&reference)]), &["32x24", "16x12"]);
    let unknown = run(&["--reference", s(&reference), "--dome-sampling", "dome,portals"]);
    let stderr = String::from_utf8_lossy(&unknown.stderr);
    assert_eq!(unknown.status.code(), Some(2), "clap rejects it:\n{stderr}");
    assert!(stderr.contains("unknown dome sampling 'portals'") && stderr.contains("portal-solid-angle"), "{stderr}");
    refused(&run(&["--reference", s(&reference), "--time-budget", "10parsecs"]), &["--time-budget", "10parsecs", "unit"]);
    refused(&run(&["--reference", s(&reference), "--time-budget", "0s"]), &["positive"]);
    refused(&run(&["--reference", s(&reference), "--spp", "0"]), &["at least 1"]);
    let not_an_image = dir.join("ref.txt");
    std::fs::write(&not_an_image, "not an image").unwrap();
    refused(&run(&["--reference", s(&not_an_image)]), &["ref.txt"]);
}

/// A scene fixture of the library's tests.
fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../skyport-loaders/tests/fixtures").join(name)
}

#[test]
fn reference_and_bench_read_every_scene_format() {
    let dir = scratch("formats");
    // pbrt-v4: the reference is the plain render of the same options, bit for bit.
    let pbrt = fixture("pbrt/box-room.pbrt");
    let size = ["--width", "16", "--height", "12"];
    let reference = dir.join("pbrt-ref.exr");
    ok(&skyport(&[&["reference", s(&pbrt), "--spp", "3", "--max-depth", "3", "--quiet", "-o", s(&reference)][..], &size].concat()));
    let plain = dir.join("pbrt-plain.exr");
    // A reference without portals samples the dome by itself; a render would look for openings.
    ok(&skyport(&[&["render", s(&pbrt), "--spp", "3", "--max-depth", "3", "--seed", "1000003", "--dome-sampling", "dome", "--quiet", "-o", s(&plain)][..], &size].concat()));
    assert_eq!(pixels(&reference), pixels(&plain), "reference of a pbrt scene != its render");
    let out = dir.join("pbrt-bench");
    ok(&skyport(&[&["bench", s(&pbrt), "--max-depth", "3", "--reference", s(&reference), "--spp", "1", "--quiet", "-o", s(&out)][..], &size].concat()));
    let csv = std::fs::read_to_string(out.join("table.csv")).unwrap();
    assert!(csv.contains("1spp,dome,") && csv.lines().nth(1).is_some_and(|l| l.split(',').nth(4) == Some("1")), "{csv}");

    // A plain OBJ lit by --env, with a portal added on the command line.
    let obj = fixture("quad.obj");
    let portal = "0,0,1,1,0,1,1,1,1,0,1,1";
    let reference = dir.join("obj-ref.exr");
    let obj_reference = |env: &str| {
        skyport(&[&["reference", s(&obj), "--env", env, "--portal", portal, "--dome-sampling", "portal-solid-angle", "--spp", "2", "--quiet", "-o", s(&reference)][..], &size].concat())
    };
    ok(&obj_reference("constant:1"));
    let out = dir.join("obj-bench");
    let bench = [&["bench", s(&obj), "--env", "constant:1", "--portal", portal, "--dome-sampling", "dome,portal-area", "--reference", s(&reference)][..], &["--spp", "1", "--quiet", "-o", s(&out)], &size].concat();
    ok(&skyport(&bench));
    let csv = std::fs::read_to_string(out.join("table.csv")).unwrap();
    assert!(csv.contains("1spp,dome,sobol,off,1,") && csv.contains("1spp,portal-area,sobol,off,1,"), "{csv}");
    // The reference's state names the dome: another --env does not continue it.
    refused(&obj_reference("constant:2"), &["env was 'constant:1', now 'constant:2'", "--restart"]);
}
