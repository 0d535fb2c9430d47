//! Shared assertions for the sampling tests (Mitsuba 3's `test_chi2` pattern).
#![allow(dead_code)]

use glam::Vec2;
use portal_sampling::chi2::{Chi2Result, PdfConsistency};
use portal_sampling::Pcg32;

/// Significance of every chi-square test (fixed seeds make them deterministic).
pub const SIGNIFICANCE: f64 = 0.01;

/// Tolerance for "the pdf integrates to 1": the adaptive quadrature is accurate to
/// ~1e-5 for smooth densities and ~1e-4 where a support boundary cuts through bins,
/// while the mistakes we guard against (missing Jacobian factors, wrong normalisation,
/// probability lost to unusable portals) change the integral by far more than 1e-3.
pub const INTEGRAL_TOLERANCE: f64 = 1e-3;

pub fn assert_chi2(name: &str, result: &Chi2Result) {
    println!("{name}: {result}");
    assert!(result.passes(SIGNIFICANCE), "{name}: {result}");
}

pub fn assert_integral(name: &str, integral: f64, expected: f64) {
    println!("{name}: integral {integral:.7}");
    assert!(
        (integral - expected).abs() <= INTEGRAL_TOLERANCE,
        "{name}: pdf integrates to {integral}, expected {expected}"
    );
}

pub fn assert_consistent(name: &str, report: &PdfConsistency) {
    println!("{name}: {report:?}");
    assert!(report.passes(), "{name}: {report:?}");
}

/// Uniform samples for property checks.
pub fn uniform_points(count: usize, seed: u64) -> impl Iterator<Item = Vec2> {
    let mut rng = Pcg32::new(seed, 11);
    (0..count).map(move |_| rng.next_vec2())
}
