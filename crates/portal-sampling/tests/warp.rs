//! Every warp: chi-square fit, unit integral, samples inside the support, zero density outside.

mod common;

use common::*;
use glam::{Vec2, Vec3};
use portal_sampling::chi2::{integrate_over_sphere, integrate_over_square, ChiSquareTest};
use portal_sampling::warp::*;

const SAMPLES: usize = 200_000;

/// Sphere-domain checks for a direction warp with density `pdf`.
fn check_direction_warp(name: &str, sample: impl Fn(Vec2) -> Vec3, pdf: impl Fn(Vec3) -> f32) {
    let result = ChiSquareTest::sphere(32, 64).run(
        SAMPLES,
        1,
        |u, _| Some(sample(u)),
        |v| f64::from(pdf(v)),
    );
    assert_chi2(name, &result);
    assert_integral(name, integrate_over_sphere(|v| f64::from(pdf(v)), 16), 1.0);
    for u in uniform_points(SAMPLES, 2).chain([
        Vec2::ZERO,
        Vec2::new(0.0, 0.999),
        Vec2::splat(0.999_999_9),
    ]) {
        let v = sample(u);
        assert!(
            (v.length() - 1.0).abs() < 1e-5,
            "{name}: {u} -> {v} is not unit"
        );
        assert!(pdf(v) > 0.0, "{name}: {u} -> {v} outside the support");
    }
}

#[test]
fn uniform_sphere() {
    check_direction_warp("uniform sphere", sample_uniform_sphere, |_| {
        uniform_sphere_pdf()
    });
}

#[test]
fn uniform_hemisphere() {
    check_direction_warp(
        "uniform hemisphere",
        sample_uniform_hemisphere,
        uniform_hemisphere_pdf,
    );
    assert_eq!(uniform_hemisphere_pdf(Vec3::new(0.6, 0.0, -0.8)), 0.0);
    assert_eq!(uniform_hemisphere_pdf(Vec3::X), 0.0);
}

#[test]
fn cosine_hemisphere() {
    check_direction_warp(
        "cosine hemisphere",
        sample_cosine_hemisphere,
        cosine_hemisphere_pdf,
    );
    assert_eq!(cosine_hemisphere_pdf(Vec3::new(0.6, 0.0, -0.8)), 0.0);
}

#[test]
fn uniform_cone_wide() {
    for cos_max in [0.7, -0.3] {
        check_direction_warp(
            &format!("cone {cos_max}"),
            |u| sample_uniform_cone(u, cos_max),
            |v| uniform_cone_pdf(v, cos_max),
        );
        let outside = Vec3::new((1.0f32 - 0.69 * 0.69).sqrt(), 0.0, 0.69).normalize();
        assert_eq!(uniform_cone_pdf(outside, 0.7), 0.0);
    }
}

#[test]
fn uniform_cone_narrow() {
    // A 2.6° cone is invisible at sphere-bin resolution: zoom in with a gnomonic chart.
    let cos_max = 0.999f32;
    let half_extent = 1.2 * (1.0 - cos_max * cos_max).sqrt() / cos_max;
    let test = ChiSquareTest::gnomonic(Vec3::Z, half_extent, 40, 40);
    let pdf = |v: Vec3| f64::from(uniform_cone_pdf(v, cos_max));
    assert_chi2(
        "narrow cone",
        &test.run(
            SAMPLES,
            3,
            |u, _| Some(sample_uniform_cone(u, cos_max)),
            pdf,
        ),
    );
    assert_integral("narrow cone", test.integrate(pdf), 1.0);
    for u in uniform_points(10_000, 4) {
        assert!(uniform_cone_pdf(sample_uniform_cone(u, cos_max), cos_max) > 0.0);
    }
}

#[test]
fn concentric_disk() {
    // Disk [-1, 1]^2 rescaled to the unit square: density 4/π inside the inscribed disk.
    let to_square = |p: Vec2| 0.5 * (p + Vec2::ONE);
    let pdf = |q: Vec2| 4.0 * f64::from(concentric_disk_pdf(2.0 * q - Vec2::ONE));
    let result = ChiSquareTest::square(40, 40).run(
        SAMPLES,
        5,
        |u, _| Some(to_square(sample_concentric_disk(u))),
        pdf,
    );
    assert_chi2("concentric disk", &result);
    assert_integral("concentric disk", integrate_over_square(pdf, 32), 1.0);
    for u in uniform_points(SAMPLES, 6) {
        assert!(concentric_disk_pdf(sample_concentric_disk(u)) > 0.0);
    }
    assert_eq!(concentric_disk_pdf(Vec2::new(0.8, 0.7)), 0.0);
    assert_eq!(sample_concentric_disk(Vec2::splat(0.5)), Vec2::ZERO);
}

#[test]
fn uniform_triangle() {
    // Barycentrics (b0, b1) fill the lower-left half of the unit square with density 2.
    let pdf = |b: Vec2| f64::from(uniform_triangle_pdf(Vec3::new(b.x, b.y, 1.0 - b.x - b.y)));
    let sample = |u: Vec2| {
        let b = sample_uniform_triangle(u);
        Vec2::new(b.x, b.y)
    };
    assert_chi2(
        "uniform triangle",
        &ChiSquareTest::square(32, 32).run(SAMPLES, 7, |u, _| Some(sample(u)), pdf),
    );
    assert_integral("uniform triangle", integrate_over_square(pdf, 32), 1.0);
    for u in uniform_points(SAMPLES, 8) {
        let b = sample_uniform_triangle(u);
        assert!(
            b.min_element() >= 0.0 && (b.element_sum() - 1.0).abs() < 1e-6,
            "{u} -> {b}"
        );
        assert!(uniform_triangle_pdf(b) > 0.0);
    }
    assert_eq!(uniform_triangle_pdf(Vec3::new(0.7, 0.6, -0.3)), 0.0);
}
