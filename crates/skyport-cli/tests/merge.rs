//! `render --pass I/N` and `skyport merge`: the passes hold disjoint sample indices whose
//! union is `0..spp`, and merging them (in any order) equals the single render bit for bit;
//! renders that do not belong together are refused with a clear message.

mod common;

use std::process::Output;

use common::{attribute, ok, pixels, refused, scratch, skyport};

fn render(size: (&str, &str), seed: &str, extra: &[&str]) -> Output {
    let base = ["render", "--demo", "--width", size.0, "--height", size.1, "--seed", seed, "--spp", "10", "--quiet"];
    skyport(&[&base[..], extra].concat())
}

#[test]
fn merged_passes_equal_the_single_render_bit_for_bit() {
    let dir = scratch("exact");
    let p = |n: &str| dir.join(n).to_str().unwrap().to_string();
    ok(&render(("24", "16"), "7", &["-o", &p("full.exr")]));
    let mut ranges = Vec::new();
    for i in 1..=3 {
        let stderr = ok(&render(("24", "16"), "7", &["--pass", &format!("{i}/3"), "-o", &p(&format!("p{i}.exr"))]));
        assert!(stderr.contains(&format!("pass {i}/3")), "{stderr}");
        assert!(dir.join(format!("p{i}.exr.state")).exists(), "a pass keeps its exact sums beside its image");
        ranges.push(attribute(&dir.join(format!("p{i}.exr")), "skyport.samples"));
    }
    assert_eq!(ranges, ["0..3", "3..6", "6..10"], "disjoint sample indices whose union is 0..spp");
    let stderr = ok(&skyport(&["merge", &p("p2.exr"), &p("p3.exr"), &p("p1.exr"), "-o", &p("merged.exr")]));
    assert!(stderr.contains("exact sums"), "{stderr}");
    assert_eq!(pixels(&dir.join("merged.exr")), pixels(&dir.join("full.exr")), "merged passes != single render");
    assert_eq!(attribute(&dir.join("merged.exr"), "skyport.spp"), "10");
    assert_eq!(attribute(&dir.join("merged.exr"), "skyport.samples"), "0..10");
    assert!(dir.join("merged.png").exists());
    // State files merge directly too; two of three passes give a partial image of 7 spp.
    ok(&skyport(&["merge", &p("p1.exr.state"), &p("p3.exr.state"), "-o", &p("partial.exr")]));
    assert_eq!(attribute(&dir.join("partial.exr"), "skyport.samples"), "0..3,6..10");
    assert_eq!(attribute(&dir.join("partial.exr"), "skyport.spp"), "7");

    // Without the states: the float means, weighted by sample count, agree to rounding.
    let floats = scratch("floats");
    for i in 1..=3 {
        std::fs::copy(dir.join(format!("p{i}.exr")), floats.join(format!("p{i}.exr"))).unwrap();
    }
    let f = |n: &str| floats.join(n).to_str().unwrap().to_string();
    let stderr = ok(&skyport(&["merge", &f("p1.exr"), &f("p2.exr"), &f("p3.exr"), "-o", &f("merged.exr")]));
    assert!(stderr.contains("float means") && stderr.contains("note: no state"), "{stderr}");
    let (a, b) = (pixels(&floats.join("merged.exr")), pixels(&dir.join("full.exr")));
    for (x, y) in a.iter().zip(&b) {
        assert!((*x - *y).abs().max_element() <= 1e-5 * y.max_element().max(1.0), "{x} vs {y}");
    }
}

/// Guided passes train the same guide (its seeds come from the render's seed and settings,
/// not the pass), so they merge into the guided single render bit for bit; a pass with
/// another number of training rounds is refused.
#[test]
fn guided_passes_merge_into_the_guided_render() {
    let dir = scratch("guided");
    let p = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let guided = ["--guiding", "on", "--dome-sampling", "dome"];
    ok(&render(("24", "16"), "7", &[&guided[..], &["-o", &p("full.exr")]].concat()));
    for i in 1..=2 {
        ok(&render(("24", "16"), "7", &[&guided[..], &["--pass", &format!("{i}/2"), "-o", &p(&format!("p{i}.exr"))]].concat()));
    }
    ok(&skyport(&["merge", &p("p2.exr"), &p("p1.exr"), "-o", &p("merged.exr")]));
    assert_eq!(pixels(&dir.join("merged.exr")), pixels(&dir.join("full.exr")), "merged guided passes != guided render");
    ok(&render(("24", "16"), "7", &["--dome-sampling", "dome", "-o", &p("plain.exr")]));
    assert_ne!(pixels(&dir.join("plain.exr")), pixels(&dir.join("full.exr")), "the guide is in effect");
    ok(&render(("24", "16"), "7", &[&guided[..], &["--guiding-rounds", "3", "--pass", "2/2", "-o", &p("other.exr")]].concat()));
    refused(&skyport(&["merge", &p("p1.exr"), &p("other.exr"), "-o", &p("m.exr")]), &["different settings", "guiding"]);
}

#[test]
fn merge_refuses_renders_that_do_not_belong_together() {
    let dir = scratch("refuse");
    let p = |n: &str| dir.join(n).to_str().unwrap().to_string();
    ok(&render(("24", "16"), "7", &["--pass", "1/2", "-o", &p("a.exr")]));
    ok(&render(("24", "16"), "8", &["--pass", "2/2", "-o", &p("seed.exr")]));
    ok(&render(("16", "16"), "7", &["--pass", "2/2", "-o", &p("size.exr")]));
    refused(&skyport(&["merge", &p("a.exr"), &p("seed.exr"), "-o", &p("m.exr")]), &["different settings", "seed '7' vs '8'"]);
    refused(&skyport(&["merge", &p("a.exr"), &p("size.exr"), "-o", &p("m.exr")]), &["is 16x16", "is 24x16"]);
    refused(&skyport(&["merge", &p("a.exr"), &p("a.exr.state"), "-o", &p("m.exr")]), &["overlap", "count samples twice"]);
    skyport::image_io::write_exr(&dir.join("foreign.exr"), 24, 16, &[skyport::Rgb::ONE; 24 * 16]).unwrap();
    refused(&skyport(&["merge", &p("a.exr"), &p("foreign.exr"), "-o", &p("m.exr")]), &["no skyport sample counts"]);
    refused(&skyport(&["merge", &p("a.exr"), &p("missing.exr"), "-o", &p("m.exr")]), &["missing.exr"]);
    refused(&skyport(&["merge", &p("a.exr"), "-o", &p("m.png")]), &["must be an .exr"]);
    for bad in ["0/3", "4/3", "x", "1/0"] {
        let out = render(("24", "16"), "7", &["--pass", bad, "-o", &p("bad.exr")]);
        assert_eq!(out.status.code(), Some(2), "--pass {bad}: clap rejects it");
        assert!(String::from_utf8_lossy(&out.stderr).contains("expected I/N"));
    }
    refused(&render(("24", "16"), "7", &["--pass", "1/11", "-o", &p("bad.exr")]), &["has no samples", "at most 10 passes"]);
}

/// `--sampler sobol` passes merge into the single sobol render bit for bit, and never with
/// passes of the independent sampler (the sampler is in the render identity).
#[test]
fn sobol_passes_merge_exactly_and_not_with_independent_ones() {
    let dir = scratch("sobol");
    let p = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let sobol = ["--sampler", "sobol"];
    ok(&render(("24", "16"), "7", &[&sobol[..], &["-o", &p("full.exr")]].concat()));
    for i in 1..=2 {
        ok(&render(("24", "16"), "7", &[&sobol[..], &["--pass", &format!("{i}/2"), "-o", &p(&format!("p{i}.exr"))]].concat()));
    }
    ok(&skyport(&["merge", &p("p2.exr"), &p("p1.exr"), "-o", &p("merged.exr")]));
    assert_eq!(pixels(&dir.join("merged.exr")), pixels(&dir.join("full.exr")), "merged sobol passes != single render");
    ok(&render(("24", "16"), "7", &["--sampler", "independent", "--pass", "2/2", "-o", &p("independent.exr")]));
    assert_ne!(pixels(&dir.join("independent.exr")), pixels(&dir.join("p2.exr")), "--sampler is in effect");
    refused(&skyport(&["merge", &p("p1.exr"), &p("independent.exr"), "-o", &p("m.exr")]), &["different settings", "sampler"]);
    let out = render(("24", "16"), "7", &["--sampler", "halton", "-o", &p("bad.exr")]);
    assert_eq!(out.status.code(), Some(2), "clap rejects an unknown sampler");
    assert!(String::from_utf8_lossy(&out.stderr).contains("one of: independent, sobol"));
}
