//! Parity with Mitsuba 3, BSDF by BSDF, with no Mitsuba at test time.
//!
//! Each case `tools/mitsuba-parity/cases/NAME.xml` is one `<bsdf>` element; `tools/mitsuba-parity/run.sh`
//! tabulated Mitsuba 3's value (`f * |cos|`) and pdf on a grid of direction pairs and its
//! directional albedo into `tests/fixtures/mitsuba-parity/NAME.tsv`. Here each case is read
//! through our Mitsuba loader and compared: value and pdf within 1e-3 relative (1e-6 absolute
//! near zero; the pdf not where Mitsuba's value is zero on the other side of the surface), albedo within 0.5% (plus four combined standard errors of the two Monte Carlo
//! estimates, which at 2^20 samples are a few hundredths of a percent).
//!
//! A case may widen the value and pdf tolerance with a line `parity-tolerance: X (reason)` in
//! its XML comment, where Mitsuba itself approximates (its rational fit of Beckmann's Smith
//! masking is within 0.35% per direction; ours is the exact one, so a Beckmann value, which
//! has two masking factors, may differ by 0.7%).

use std::path::{Path, PathBuf};

use glam::{DVec3, Vec2, Vec3};
use portal_sampling::rng::Pcg32;
use rayon::prelude::*;
use skyport::materials::Material;
use skyport_loaders::mitsuba::load_bsdf;

/// Relative tolerance of value and pdf.
const REL_TOL: f64 = 1e-3;
/// Absolute tolerance near zero (f32 round-off of small values).
const ABS_TOL: f64 = 1e-6;
/// Relative tolerance of the directional albedo.
const ALBEDO_TOL: f64 = 5e-3;
/// Samples of our albedo estimate per viewer direction.
const ALBEDO_SAMPLES: usize = 1 << 20;

fn fixtures_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/mitsuba-parity")
}

fn cases_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tools/mitsuba-parity/cases")
}

/// One tabulated case.
struct Fixture {
    uv: Vec2,
    /// (wo, wi, value, pdf)
    evals: Vec<(Vec3, Vec3, DVec3, f64)>,
    /// (wo, albedo, standard error)
    albedos: Vec<(Vec3, DVec3, DVec3)>,
}

fn parse_fixture(path: &Path) -> Fixture {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut f = Fixture { uv: Vec2::new(0.3, 0.4), evals: Vec::new(), albedos: Vec::new() };
    for (i, line) in text.lines().enumerate() {
        let fields: Vec<&str> = line.split('\t').collect();
        let num = |k: usize| -> f64 {
            fields.get(k).and_then(|s| s.parse().ok()).unwrap_or_else(|| panic!("{}:{}: bad field {k}", path.display(), i + 1))
        };
        let v3 = |k: usize| DVec3::new(num(k), num(k + 1), num(k + 2));
        match fields[0] {
            // Mitsuba's bitmaps put v = 0 on the first (top) row, ours on the bottom row (the OBJ
            // convention; our loaders flip v where Mitsuba's do not): the same texel is our 1 - v.
            "# uv" => f.uv = Vec2::new(num(1) as f32, 1.0 - num(2) as f32),
            "eval" => f.evals.push((v3(1).as_vec3(), v3(4).as_vec3(), v3(7), num(10))),
            "albedo" => f.albedos.push((v3(1).as_vec3(), v3(4), v3(7))),
            s if s.starts_with('#') => {}
            other => panic!("{}:{}: unknown row kind {other:?}", path.display(), i + 1),
        }
    }
    assert!(!f.evals.is_empty() && !f.albedos.is_empty(), "{}: empty fixture", path.display());
    f
}

/// Our albedo: the mean sample weight (delta lobes included) and its standard error.
fn albedo(m: &Material, uv: Vec2, wo: Vec3, seed: u64) -> (DVec3, DVec3) {
    let mut rng = Pcg32::new(seed, 0x5eed);
    let (mut sum, mut sum2) = (DVec3::ZERO, DVec3::ZERO);
    for _ in 0..ALBEDO_SAMPLES {
        let w = m.sample(uv, wo, rng.next_f32(), rng.next_vec2()).map_or(DVec3::ZERO, |s| s.weight.as_dvec3());
        sum += w;
        sum2 += w * w;
    }
    let n = ALBEDO_SAMPLES as f64;
    let mean = sum / n;
    (mean, ((sum2 / n - mean * mean).max(DVec3::ZERO) / n).map(f64::sqrt))
}

fn close(ours: f64, theirs: f64, rel_tol: f64) -> bool {
    (ours - theirs).abs() <= rel_tol * ours.abs().max(theirs.abs()) + ABS_TOL
}

/// The case's `parity-tolerance: X` (relative), or [`REL_TOL`].
fn case_tolerance(xml: &str) -> f64 {
    xml.lines()
        .find_map(|l| l.split("parity-tolerance:").nth(1))
        .and_then(|rest| rest.split_whitespace().next()?.parse().ok())
        .unwrap_or(REL_TOL)
}

/// Compares one case; returns its failures (empty when it agrees) and prints its worst errors.
fn check_case(name: &str) -> Vec<String> {
    let fixture = parse_fixture(&fixtures_dir().join(format!("{name}.tsv")));
    let case = cases_dir().join(format!("{name}.xml"));
    let rel_tol = case_tolerance(&std::fs::read_to_string(&case).unwrap_or_default());
    let material = match load_bsdf(&case) {
        Ok(b) => b.material,
        Err(e) => return vec![format!("{name}: our loader refuses the case: {e}")],
    };
    let mut failures = Vec::new();
    let (mut worst_value, mut worst_pdf, mut worst_albedo) = (0.0f64, 0.0f64, 0.0f64);
    // A viewer from which Mitsuba's sampler never succeeds (behind a one-sided BSDF) has no
    // meaningful pdf: Mitsuba's `principled` returns a density there that nothing samples.
    let unsampled = |wo: Vec3| fixture.albedos.iter().any(|&(w, a, _)| w == wo && a == DVec3::ZERO);
    let rel = |a: f64, b: f64| if a.max(b).abs() > 1e-4 { (a - b).abs() / a.abs().max(b.abs()) } else { 0.0 };
    for &(wo, wi, value, pdf) in &fixture.evals {
        let ours = material.eval(fixture.uv, wo, wi).as_dvec3();
        let ours_pdf = f64::from(material.pdf(fixture.uv, wo, wi));
        for c in 0..3 {
            worst_value = worst_value.max(rel(ours[c], value[c]));
            if value[c].is_finite() && !close(ours[c], value[c], rel_tol) {
                failures.push(format!("{name}: eval wo {wo} wi {wi} channel {c}: ours {} Mitsuba {}", ours[c], value[c]));
            }
        }
        // Mitsuba's microfacet lobes report the density of samples it then discards (mirror
        // directions below the surface, where the value is zero); ours returns no such samples
        // and density zero there, which MIS never sees (the value is zero).
        if unsampled(wo) || (ours_pdf == 0.0 && value == DVec3::ZERO && wo.z * wi.z < 0.0) {
            continue;
        }
        worst_pdf = worst_pdf.max(rel(ours_pdf, pdf));
        if pdf.is_finite() && !close(ours_pdf, pdf, rel_tol) {
            failures.push(format!("{name}: pdf wo {wo} wi {wi}: ours {ours_pdf} Mitsuba {pdf}"));
        }
    }
    for (k, &(wo, theirs, se)) in fixture.albedos.iter().enumerate() {
        let (ours, our_se) = albedo(&material, fixture.uv, wo, 1000 + k as u64);
        for c in 0..3 {
            let tol = ALBEDO_TOL * theirs[c] + 4.0 * (se[c] * se[c] + our_se[c] * our_se[c]).sqrt() + 1e-6;
            worst_albedo = worst_albedo.max(rel(ours[c], theirs[c]));
            if (ours[c] - theirs[c]).abs() > tol {
                failures.push(format!("{name}: albedo wo {wo} channel {c}: ours {} Mitsuba {} (tolerance {tol})", ours[c], theirs[c]));
            }
        }
    }
    println!(
        "{name}: worst relative error value {worst_value:.2e}, pdf {worst_pdf:.2e}, albedo {worst_albedo:.2e} ({} pairs, {} albedos)",
        fixture.evals.len(),
        fixture.albedos.len()
    );
    failures
}

/// Every tabulated case agrees with Mitsuba 3, and every case file has its table.
#[test]
fn every_case_matches_mitsuba() {
    let mut names: Vec<String> = std::fs::read_dir(cases_dir())
        .expect("tools/mitsuba-parity/cases")
        .filter_map(|e| {
            let p = e.ok()?.path();
            (p.extension()? == "xml").then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    assert!(!names.is_empty(), "no parity cases");
    // Cases in parallel (each is deterministic on its own).
    let per_case: Vec<Vec<String>> = names
        .par_iter()
        .map(|name| {
            if !fixtures_dir().join(format!("{name}.tsv")).is_file() {
                return vec![format!("{name}: no table; run tools/mitsuba-parity/run.sh {name}")];
            }
            let f = check_case(name);
            if !f.is_empty() {
                println!("{name}: {} failures, first: {}", f.len(), f[0]);
            }
            f
        })
        .collect();
    let failures: Vec<String> = per_case.into_iter().flatten().collect();
    assert!(failures.is_empty(), "{} disagreements with Mitsuba 3:\n{}", failures.len(), failures.iter().take(40).cloned().collect::<Vec<_>>().join("\n"));
}

/// `normalmap` / `bumpmap` load with their options and their order relative to `twosided`,
/// and an unreadable map is an error naming the file.
#[test]
fn shading_maps_load_and_missing_maps_are_errors() {
    let m = load_bsdf(&cases_dir().join("normalmap-twosided-diffuse.xml")).expect("loads").material;
    let p = m.shading.as_ref().expect("a perturbation");
    assert!(m.two_sided && p.inside_two_sided && p.shadowing && p.flip_invalid_normals);
    let m = load_bsdf(&cases_dir().join("normalmap-noshadow-twosided-diffuse.xml")).expect("loads").material;
    let p = m.shading.as_ref().expect("a perturbation");
    assert!(m.two_sided && !p.inside_two_sided && !p.shadowing && !p.flip_invalid_normals);
    let m = load_bsdf(&cases_dir().join("bumpmap-roughconductor.xml")).expect("loads").material;
    assert!(matches!(&m.shading, Some(p) if matches!(p.map, skyport::materials::ShadingMap::BumpMap { scale, .. } if scale == 0.05)));

    let dir = std::env::temp_dir().join(format!("skyport-parity-maps-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let case = dir.join("missing.xml");
    std::fs::write(
        &case,
        r#"<bsdf version="3.0.0" type="normalmap">
    <texture name="normalmap" type="bitmap"><string name="filename" value="no-such-map.exr"/></texture>
    <bsdf type="diffuse"/>
</bsdf>"#,
    )
    .unwrap();
    let err = load_bsdf(&case).err().expect("a missing map is an error").to_string();
    assert!(err.contains("no-such-map.exr"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
