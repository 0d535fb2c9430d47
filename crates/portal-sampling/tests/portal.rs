//! Single-portal sampling (area and solid angle) from near, far, grazing and tiny views.

mod common;

use common::*;
use glam::{EulerRot, Quat, Vec2, Vec3};
use portal_sampling::chi2::{check_pdf_consistency, ChiSquareTest};
use portal_sampling::warp::{sample_uniform_cone, sample_uniform_sphere};
use portal_sampling::{Frame, Portal, PortalStrategy, SphericalRectangle};
use std::f64::consts::TAU;

const SAMPLES: usize = 200_000;
const STRATEGIES: [PortalStrategy; 2] = [PortalStrategy::Area, PortalStrategy::SolidAngle];

/// A tilted `width × height` window; `local(x, y, h)` is the point at portal coordinates
/// `(x, y)` (world units along the edges) and height `h` into the room.
struct Scene {
    portal: Portal,
    rotation: Quat,
}

impl Scene {
    fn new(width: f32, height: f32) -> Self {
        let rotation = Quat::from_euler(EulerRot::XYZ, 0.4, -0.7, 0.25);
        let corner = Vec3::new(0.5, 1.5, -2.0);
        let portal = Portal::new(
            corner,
            rotation * Vec3::X * width,
            rotation * Vec3::Y * height,
        )
        .unwrap();
        Self { portal, rotation }
    }

    fn local(&self, x: f32, y: f32, h: f32) -> Vec3 {
        self.portal.corner() + self.rotation * Vec3::new(x, y, h)
    }
}

/// The view cases: (name, portal size, shading point in portal coordinates, falls back).
fn cases() -> Vec<(&'static str, Scene, Vec3, bool)> {
    let window = || Scene::new(2.0, 1.0);
    let mut cases = Vec::new();
    let mut add = |name, scene: Scene, p: Vec3, fallback| {
        let world = scene.local(p.x, p.y, p.z);
        cases.push((name, scene, world, fallback));
    };
    add("near", window(), Vec3::new(0.6, 0.3, 0.25), false);
    add("far", window(), Vec3::new(4.0, -0.5, 6.0), false);
    add("grazing", window(), Vec3::new(2.3, 0.5, 0.05), false);
    add("grazing far", window(), Vec3::new(4.0, 0.5, 0.08), false);
    add(
        "small solid angle",
        window(),
        Vec3::new(1.0, 0.5, 28.0),
        false,
    );
    add(
        "tiny portal",
        Scene::new(0.01, 0.01),
        Vec3::new(0.3, 0.2, 2.0),
        true,
    );
    add("edge-on", window(), Vec3::new(5.0, 0.5, 0.02), true);
    cases
}

/// Chi-square test adapted to the view: the whole sphere for a close portal, otherwise a
/// gnomonic chart around the portal that contains all of it.
enum View {
    Sphere(ChiSquareTest<portal_sampling::chi2::SphereDomain>),
    Chart(ChiSquareTest<portal_sampling::chi2::GnomonicDomain>),
}

fn view_of(portal: &Portal, p: Vec3) -> View {
    let axis = (portal.center() - p).normalize();
    let frame = Frame::from_normal(axis);
    let corners = portal.corners().map(|c| frame.to_local(c - p));
    if corners.iter().any(|c| c.z < 0.2 * c.length()) {
        return View::Sphere(ChiSquareTest::sphere(48, 96));
    }
    let extent = corners
        .iter()
        .map(|c| (c.x / c.z).abs().max((c.y / c.z).abs()))
        .fold(0.0, f32::max);
    View::Chart(ChiSquareTest::gnomonic(axis, 1.1 * extent, 40, 40))
}

/// Chi-square fit and unit integral for one view, both strategies.
fn check_view(view: &str) {
    for (name, scene, p, _) in cases().into_iter().filter(|c| c.0 == view) {
        let portal = &scene.portal;
        for strategy in STRATEGIES {
            let label = format!("{name} {strategy:?}");
            let sample = |u: Vec2, _| portal.sample(p, strategy, u).map(|s| s.direction);
            let pdf = |d: Vec3| f64::from(portal.pdf(p, d, strategy));
            let result = match view_of(portal, p) {
                View::Sphere(test) => test.run(SAMPLES, 1, sample, pdf),
                View::Chart(test) => test.run(SAMPLES, 1, sample, pdf),
            };
            assert_chi2(&label, &result);
            // The chi-square test integrates the pdf over every bin to get its expected
            // counts; their sum is the integral over the whole chart or sphere.
            assert_integral(&label, result.pdf_integral, 1.0);
        }
    }
}

/// One test per view so that they run in parallel.
macro_rules! view_tests {
    ($($test:ident => $view:literal),* $(,)?) => {
        $(#[test] fn $test() { check_view($view); })*
        #[test]
        fn every_view_has_a_chi2_test() {
            let covered = [$($view),*];
            assert!(cases().iter().all(|c| covered.contains(&c.0)));
        }
    };
}

view_tests! {
    chi2_near => "near",
    chi2_far => "far",
    chi2_grazing => "grazing",
    chi2_grazing_far => "grazing far",
    chi2_small_solid_angle => "small solid angle",
    chi2_tiny_portal_fallback => "tiny portal",
    chi2_edge_on_fallback => "edge-on",
}

#[test]
fn returned_pdf_matches_pdf_evaluation() {
    for (name, scene, p, _) in cases() {
        let portal = &scene.portal;
        for strategy in STRATEGIES {
            // 1e-3: at the 0.2° elevation of "edge-on" an f32 direction fixes the distance
            // to its hit point only to ~1e-4 (an ulp of angle over the cosine); formula
            // mistakes are O(1).
            let report = check_pdf_consistency(
                SAMPLES,
                2,
                1e-3,
                |u, _| portal.sample(p, strategy, u).map(|s| (s.direction, s.pdf)),
                |&d| f64::from(portal.pdf(p, d, strategy)),
            );
            assert_consistent(&format!("{name} {strategy:?}"), &report);
        }
    }
}

#[test]
fn samples_lie_on_the_portal() {
    for (name, scene, p, _) in cases() {
        let portal = &scene.portal;
        // Rounding of world-space points: relative to the coordinates, not the portal size.
        let size = portal.edge_u().length().max(portal.edge_v().length())
            + portal.corner().abs().max_element();
        for strategy in STRATEGIES {
            for u in uniform_points(20_000, 3).chain([
                Vec2::ZERO,
                Vec2::splat(0.999_999_9),
                Vec2::new(1.0, 0.0),
            ]) {
                let s = portal.sample(p, strategy, u).unwrap();
                let local = s.point - portal.corner();
                let su = local.dot(portal.edge_u()) / portal.edge_u().length_squared();
                let sv = local.dot(portal.edge_v()) / portal.edge_v().length_squared();
                assert!(
                    local.dot(portal.normal()).abs() < 1e-6 * size,
                    "{name}: {s:?} off the plane"
                );
                let slack = 1e-6 * size / portal.edge_u().length().min(portal.edge_v().length());
                assert!(
                    (-slack..=1.0 + slack).contains(&su) && (-slack..=1.0 + slack).contains(&sv),
                    "{name}: {s:?}"
                );
                assert!((s.distance - (s.point - p).length()).abs() < 1e-5 * s.distance);
                assert!(
                    (s.direction.length() - 1.0).abs() < 1e-5 && s.pdf > 0.0 && s.pdf.is_finite()
                );
            }
        }
    }
}

#[test]
fn pdf_is_zero_off_the_portal_and_behind_it() {
    for (name, scene, p, _) in cases() {
        let portal = &scene.portal;
        let behind = p - 2.0 * portal.normal() * portal.normal().dot(p - portal.corner());
        let in_plane = portal.corner() + 0.3 * portal.edge_u() + 0.2 * portal.edge_v() * 10.0;
        let mut missed = 0;
        for u in uniform_points(100_000, 4) {
            let d = sample_uniform_sphere(u);
            for strategy in STRATEGIES {
                if portal.intersect(p, d).is_none() {
                    missed += 1;
                    assert_eq!(portal.pdf(p, d, strategy), 0.0, "{name}: {d}");
                }
                assert_eq!(portal.pdf(behind, d, strategy), 0.0);
                assert_eq!(portal.pdf(in_plane, d, strategy), 0.0);
            }
        }
        assert!(missed > 0);
        for strategy in STRATEGIES {
            assert!(portal.sample(behind, strategy, Vec2::splat(0.5)).is_none());
            assert!(portal
                .sample(in_plane, strategy, Vec2::splat(0.5))
                .is_none());
        }
        assert_eq!(portal.solid_angle(behind), 0.0);
    }
}

#[test]
fn fallback_happens_exactly_where_expected() {
    for (name, scene, p, fallback) in cases() {
        assert_eq!(
            scene.portal.uses_area_fallback(p),
            fallback,
            "{name}: solid angle {}",
            scene.portal.solid_angle(p)
        );
    }
}

#[test]
fn solid_angle_matches_monte_carlo() {
    // Hit-or-miss estimate with uniform directions in a cone around the portal (or the
    // whole sphere), intersected in f64 without any slack: independent of the solid-angle
    // formula and of `Portal::intersect`; allowed 4 standard errors.
    for (name, scene, p, _) in cases() {
        let portal = &scene.portal;
        let axis = (portal.center() - p).normalize();
        let cos_max = portal
            .corners()
            .iter()
            .map(|c| axis.dot((*c - p).normalize()))
            .fold(1.0f32, f32::min);
        let cos_cone = (cos_max.acos() * 1.01 + 1e-6).cos();
        let (cone, cone_solid_angle) = if cos_cone > 0.0 {
            (cos_cone, TAU * (1.0 - f64::from(cos_cone)))
        } else {
            (-1.0, 2.0 * TAU)
        };
        let frame = Frame::from_normal(axis);
        let n = 1_000_000;
        let hits = uniform_points(n, 5)
            .filter(|&u| hits_exactly(portal, p, frame.to_world(sample_uniform_cone(u, cone))))
            .count();
        let fraction = hits as f64 / n as f64;
        let estimate = cone_solid_angle * fraction;
        let sigma = cone_solid_angle * (fraction * (1.0 - fraction) / n as f64).sqrt();
        let solid_angle = f64::from(portal.solid_angle(p));
        println!("{name}: solid angle {solid_angle:.6e}, MC {estimate:.6e} ± {sigma:.1e}");
        assert!(
            (solid_angle - estimate).abs() < 4.0 * sigma,
            "{name}: {solid_angle} vs {estimate} ± {sigma}"
        );
    }
}

#[test]
fn solid_angle_matches_closed_form_over_a_corner() {
    // Rectangle a × b seen from height d above a corner: Ω = atan(ab / (d √(a² + b² + d²))).
    for (a, b, d) in [
        (1.0f64, 2.0, 0.5),
        (3.0, 0.2, 4.0),
        (1e-3, 1e-3, 1.0),
        (1e-2, 2e-2, 50.0),
        (100.0, 100.0, 1e-3),
    ] {
        let portal = Portal::new(Vec3::ZERO, Vec3::X * a as f32, Vec3::Y * b as f32).unwrap();
        let exact = (a * b / (d * (a * a + b * b + d * d).sqrt())).atan();
        let p = Vec3::new(0.0, 0.0, d as f32);
        let rect = SphericalRectangle::new(p, &portal).unwrap();
        let relative = (f64::from(rect.solid_angle()) - exact).abs() / exact;
        assert!(
            relative < 2e-6,
            "{a}×{b} at {d}: {} vs {exact}",
            rect.solid_angle()
        );
        assert_eq!(rect.solid_angle(), portal.solid_angle(p));
        // Seen from the other side the solid angle is the same.
        let below = SphericalRectangle::new(-p, &portal).unwrap();
        assert!((below.solid_angle() - rect.solid_angle()).abs() <= 1e-6 * rect.solid_angle());
    }
    assert!(SphericalRectangle::new(
        Vec3::new(5.0, 5.0, 0.0),
        &Portal::new(Vec3::ZERO, Vec3::X, Vec3::Y).unwrap()
    )
    .is_none());
}

#[test]
fn spherical_rectangle_works_from_behind() {
    // The parametrisation flips its frame for viewpoints behind the rectangle.
    let portal = Portal::new(Vec3::ZERO, Vec3::X * 2.0, Vec3::Y).unwrap();
    let p = Vec3::new(0.4, 0.7, -0.6);
    let rect = SphericalRectangle::new(p, &portal).unwrap();
    let test = ChiSquareTest::sphere(32, 64);
    let pdf = |d: Vec3| {
        let hit = Portal::new(Vec3::ZERO, Vec3::Y, Vec3::X * 2.0)
            .unwrap()
            .intersect(p, d);
        if hit.is_some() {
            1.0 / f64::from(rect.solid_angle())
        } else {
            0.0
        }
    };
    let result = test.run(
        SAMPLES,
        6,
        |u, _| Some((rect.sample(u) - p).normalize()),
        pdf,
    );
    assert_chi2("from behind", &result);
}

/// Ray–rectangle test in f64 with no tolerance.
fn hits_exactly(portal: &Portal, p: Vec3, d: Vec3) -> bool {
    let (p, d) = (p.as_dvec3(), d.as_dvec3());
    let (corner, eu, ev) = (
        portal.corner().as_dvec3(),
        portal.edge_u().as_dvec3(),
        portal.edge_v().as_dvec3(),
    );
    let n = eu.cross(ev).normalize();
    let t = n.dot(corner - p) / n.dot(d);
    let q = p + d * t - corner;
    let (s, r) = (
        q.dot(eu) / eu.length_squared(),
        q.dot(ev) / ev.length_squared(),
    );
    t > 0.0 && (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&r)
}

/// The estimate by which portals are selected: 0 exactly where the point does not face the
/// portal, positive wherever it does (tiny, distant and grazing views included), at most 2π,
/// within 3% of the exact solid angle for a portal 100 times its size away, and within a
/// small factor of it anywhere in front of a window (so the selection stays close to the
/// exact solid angle's).
#[test]
fn solid_angle_estimate_is_positive_where_seen_and_close_to_the_exact_one() {
    let portal = Portal::new(Vec3::new(-1.0, -0.5, 0.0), Vec3::X * 2.0, Vec3::Y * 1.0).unwrap();
    let mut rng = portal_sampling::Pcg32::new(21, 4);
    let (mut low, mut high) = (f32::INFINITY, 0.0f32);
    for _ in 0..200_000 {
        let u = rng.next_vec2();
        let distance = 10f32.powf(6.0 * rng.next_f32() - 3.0);
        let d = sample_uniform_sphere(u);
        let p = portal.center() + distance * d;
        let (estimate, exact) = (portal.solid_angle_estimate(p), portal.solid_angle(p));
        if !portal.faces(p) {
            assert_eq!(estimate, 0.0, "{p}");
            continue;
        }
        assert!(estimate > 0.0 && estimate <= TAU as f32, "{p}: {estimate}");
        if exact > 0.0 {
            let ratio = estimate / exact;
            if distance >= 100.0 * 2.24 {
                assert!((ratio - 1.0).abs() < 3e-2, "far at {p}: {estimate} against {exact}");
            }
            low = low.min(ratio);
            high = high.max(ratio);
        }
    }
    println!("estimate / exact solid angle within [{low}, {high}]");
    assert!(low > 0.2 && high < 4.0, "estimate / exact solid angle within [{low}, {high}]");
}
