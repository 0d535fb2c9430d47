//! The chi-square harness itself: it accepts correct samplers and rejects wrong ones.

mod common;

use common::*;
use glam::{Vec2, Vec3};
use portal_sampling::chi2::{
    check_pdf_consistency, integrate_over_sphere, sidak_significance, ChiSquareTest,
};
use portal_sampling::warp::*;
use portal_sampling::Pcg32;

#[test]
fn pcg32_pairs_are_uniform() {
    let mut rng = Pcg32::new(99, 7);
    let result =
        ChiSquareTest::square(64, 64).run(400_000, 0, |_, _| Some(rng.next_vec2()), |_| 1.0);
    assert_chi2("pcg32", &result);
}

#[test]
fn rejects_a_sampler_that_does_not_match_its_pdf() {
    // Cosine-weighted samples claimed to be uniform on the hemisphere.
    let result = ChiSquareTest::sphere(16, 32).run(
        100_000,
        1,
        |u, _| Some(sample_cosine_hemisphere(u)),
        |v| f64::from(uniform_hemisphere_pdf(v)),
    );
    println!("{result}");
    assert!(!result.passes(SIGNIFICANCE));
    // A 2% error in a density is visible with 1e6 samples.
    let result = ChiSquareTest::sphere(16, 32).run(
        1_000_000,
        2,
        |u, _| Some(sample_uniform_sphere(u)),
        |v| f64::from(uniform_sphere_pdf()) * if v.z > 0.0 { 1.02 } else { 0.98 },
    );
    println!("{result}");
    assert!(!result.passes(SIGNIFICANCE));
}

#[test]
fn rejects_samples_outside_the_support() {
    // Uniform sphere samples claimed to be hemispherical: half land where pdf = 0.
    let result = ChiSquareTest::sphere(16, 32).run(
        10_000,
        3,
        |u, _| Some(sample_uniform_sphere(u)),
        |v| f64::from(uniform_hemisphere_pdf(v)),
    );
    println!("{result}");
    assert_eq!(result.p_value, 0.0);
}

#[test]
fn rejects_invalid_points_and_lost_samples() {
    let result = ChiSquareTest::sphere(8, 16).run(
        1_000,
        4,
        |u, _| Some(2.0 * sample_uniform_sphere(u)),
        |_| f64::from(uniform_sphere_pdf()),
    );
    assert_eq!((result.p_value, result.samples_invalid), (0.0, 1_000));
    let result = ChiSquareTest::square(8, 8).run(1_000, 4, |u, _| Some(u + Vec2::X), |_| 1.0);
    assert_eq!(result.p_value, 0.0, "points outside the unit square");
    // A sampler that fails 10% of the time against a pdf that integrates to 1.
    let result = ChiSquareTest::sphere(8, 16).run(
        100_000,
        5,
        |u, u1| (u1 > 0.1).then(|| sample_uniform_sphere(u)),
        |_| f64::from(uniform_sphere_pdf()),
    );
    assert_eq!(
        result.samples_none,
        result.samples_none.clamp(9_000, 11_000)
    );
    assert!(!result.passes(SIGNIFICANCE), "{result}");
    // ... but is fine if the pdf accounts for the failures.
    let result = ChiSquareTest::sphere(8, 16).run(
        100_000,
        5,
        |u, u1| (u1 > 0.1).then(|| sample_uniform_sphere(u)),
        |_| 0.9 * f64::from(uniform_sphere_pdf()),
    );
    assert_chi2("sampler with failures", &result);
}

#[test]
fn negative_or_nan_pdfs_fail() {
    let result = ChiSquareTest::square(8, 8).run(
        1_000,
        6,
        |u, _| Some(u),
        |p| if p.x > 0.5 { 1.0 } else { -1.0 },
    );
    assert_eq!(result.p_value, 0.0);
    let result = ChiSquareTest::square(8, 8).run(1_000, 6, |u, _| Some(u), |_| f64::NAN);
    assert_eq!(result.p_value, 0.0);
}

#[test]
fn gnomonic_chart_counts_what_falls_outside() {
    // A cone wider than the chart: the outside cell expects the mass beyond the chart.
    let cos_max = 0.9f32;
    let test = ChiSquareTest::gnomonic(Vec3::Z, 0.3, 24, 24);
    let pdf = |v: Vec3| f64::from(uniform_cone_pdf(v, cos_max));
    let result = test.run(
        200_000,
        7,
        |u, _| Some(sample_uniform_cone(u, cos_max)),
        pdf,
    );
    assert!(result.samples_outside > 0);
    assert_chi2("partial chart", &result);
}

#[test]
fn integration_helpers() {
    let integral = integrate_over_sphere(|v| f64::from(v.z.max(0.0)), 16);
    assert!(
        (integral - std::f64::consts::PI).abs() < 1e-6,
        "∫ max(cos θ, 0) dω = π, got {integral}"
    );
    assert!(sidak_significance(0.01, 20) < 0.01 / 19.0);
}

#[test]
fn pdf_consistency_reports_mismatches() {
    let wrong = check_pdf_consistency(
        1_000,
        8,
        1e-6,
        |u, _| Some((sample_cosine_hemisphere(u), 0.5)),
        |&v| f64::from(cosine_hemisphere_pdf(v)),
    );
    assert!(!wrong.passes() && wrong.mismatches > 990 && wrong.first_mismatch.is_some());
    let right = check_pdf_consistency(
        1_000,
        8,
        1e-6,
        |u, _| {
            let v = sample_cosine_hemisphere(u);
            Some((v, cosine_hemisphere_pdf(v)))
        },
        |&v| f64::from(cosine_hemisphere_pdf(v)),
    );
    assert!(right.passes() && right.checked == 1_000);
}
