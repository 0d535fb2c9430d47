//! PortalSet: combined densities with overlapping and back-facing portals, per selection.

mod common;

use common::*;
use glam::{Vec2, Vec3};
use portal_sampling::chi2::{check_pdf_consistency, ChiSquareTest};
use portal_sampling::warp::{sample_uniform_sphere, uniform_sphere_pdf};
use portal_sampling::{Portal, PortalSelection, PortalSet, PortalStrategy, Viewpoint};

const SAMPLES: usize = 200_000;
const STRATEGIES: [PortalStrategy; 2] = [PortalStrategy::Area, PortalStrategy::SolidAngle];
const WEIGHTS: [f32; 4] = [2.0, 0.5, 7.0, 1.5];
const SHADING_POINT: Vec3 = Vec3::new(0.2, 0.1, 1.0);

/// A: floor window below the point. B: a second window further down that is partly seen
/// through A (directions through both must count both). C: faces away from the point.
/// D: a side window.
fn scene() -> PortalSet {
    PortalSet::new(vec![
        Portal::new(Vec3::new(-1.0, -1.0, 0.0), Vec3::X * 2.0, Vec3::Y * 2.0).unwrap(),
        Portal::new(Vec3::new(0.3, -0.8, -0.6), Vec3::X * 1.5, Vec3::Y * 1.6).unwrap(),
        Portal::new(Vec3::new(1.5, -1.0, 0.5), Vec3::Y * 2.0, Vec3::Z).unwrap(),
        Portal::new(Vec3::new(-0.5, 1.5, 0.8), Vec3::X * 1.2, Vec3::Z * 0.6).unwrap(),
    ])
}

fn check_selection(name: &str, selection: PortalSelection) {
    check_selection_from(name, selection, Viewpoint::point(SHADING_POINT), &[0, 1, 3]);
}

/// Samples, pdf and selection from `from`, where the portals `seen` can be selected (C faces
/// away; the others may be behind the viewpoint's horizon).
fn check_selection_from(name: &str, selection: PortalSelection, from: Viewpoint, seen: &[usize]) {
    let set = scene();
    let p = from.p;
    let [a, b, c, d] = [0, 1, 2, 3].map(|i| set.portals()[i]);
    assert!(a.faces(p) && b.faces(p) && !c.faces(p) && d.faces(p));
    let seen_portals: Vec<Portal> = seen.iter().map(|&i| set.portals()[i]).collect();

    for strategy in STRATEGIES {
        let label = format!("{name} {strategy:?}");
        let pdf = |dir: Vec3| f64::from(set.pdf(from, dir, strategy, selection));
        let test = ChiSquareTest::sphere(48, 96);
        let result = test.run(
            SAMPLES,
            1,
            |u, u1| {
                set.sample(from, strategy, selection, u1, u)
                    .map(|s| s.direction)
            },
            pdf,
        );
        assert_chi2(&label, &result);
        // Sum of the per-bin integrals the chi-square test computed: ∫ pdf over the sphere.
        assert_integral(&label, result.pdf_integral, 1.0);

        let report = check_pdf_consistency(
            SAMPLES,
            2,
            1e-3,
            |u, u1| {
                set.sample(from, strategy, selection, u1, u)
                    .map(|s| (s.direction, s.pdf))
            },
            |&dir| pdf(dir),
        );
        assert_consistent(&label, &report);

        // Unbiased Monte Carlo estimate of ∫ pdf dω over the union of the portals with
        // uniform directions; must be 1 within 4 standard errors.
        let n = 500_000;
        let (mut sum, mut sum_sq) = (0.0f64, 0.0f64);
        for u in uniform_points(n, 3) {
            let value = pdf(sample_uniform_sphere(u)) / f64::from(uniform_sphere_pdf());
            sum += value;
            sum_sq += value * value;
        }
        let mean = sum / n as f64;
        let sigma = ((sum_sq / n as f64 - mean * mean) / n as f64).sqrt();
        println!("{label}: MC ∫pdf = {mean:.5} ± {sigma:.1e}");
        assert!(
            (mean - 1.0).abs() < 4.0 * sigma,
            "{label}: MC ∫pdf = {mean} ± {sigma}"
        );

        // Zero density off the portals seen and through the back-facing one only.
        for u in uniform_points(20_000, 4) {
            let dir = sample_uniform_sphere(u);
            let through = seen_portals
                .iter()
                .any(|portal| portal.intersect(p, dir).is_some());
            assert_eq!(pdf(dir) > 0.0, through, "{label}: {dir}");
        }
        let towards_c = (c.center() - p).normalize();
        assert!([a, b, d]
            .iter()
            .all(|portal| portal.intersect(p, towards_c).is_none()));
        assert_eq!(pdf(towards_c), 0.0);
    }
    // Checked last, so that the end-to-end checks above are the ones that catch mistakes.
    for i in (0..4).filter(|i| !seen.contains(i)) {
        assert_eq!(
            set.selection_probability(from, selection, i),
            0.0,
            "portal {i}, back-facing or behind the horizon, selected"
        );
    }
    let total: f32 = (0..4)
        .map(|i| set.selection_probability(from, selection, i))
        .sum();
    assert!(
        (total - 1.0).abs() < 1e-6,
        "{name}: selection probabilities sum to {total}"
    );
}

#[test]
fn uniform_selection() {
    check_selection("uniform", PortalSelection::Uniform);
    let set = scene();
    for i in [0, 1, 3] {
        let probability = set.selection_probability(SHADING_POINT, PortalSelection::Uniform, i);
        assert!(
            (probability - 1.0 / 3.0).abs() < 1e-6,
            "uniform over the 3 facing portals, not all 4"
        );
    }
}

#[test]
fn solid_angle_selection() {
    check_selection("solid angle", PortalSelection::SolidAngle);
}

/// On a surface that only reflects, facing -y: the side window D lies wholly behind its
/// horizon and is never selected; A and B rise above it (partly), so they stay, with the
/// directions through them below the horizon too (only whole portals are left out).
#[test]
fn portals_behind_the_horizon_are_left_out() {
    let from = Viewpoint::on_reflector(SHADING_POINT, -Vec3::Y);
    let set = scene();
    let [a, b, _, d] = [0, 1, 2, 3].map(|i| set.portals()[i]);
    assert!(d.is_behind(from.p, -Vec3::Y) && !a.is_behind(from.p, -Vec3::Y) && !b.is_behind(from.p, -Vec3::Y));
    // A horizon facing +y hides none of them: each reaches above y = 0.1.
    assert!(!a.is_behind(from.p, Vec3::Y) && !d.is_behind(from.p, Vec3::Y));
    for (name, selection) in [("uniform", PortalSelection::Uniform), ("solid angle", PortalSelection::SolidAngle), ("weighted", PortalSelection::SolidAngleWeighted(&WEIGHTS))] {
        check_selection_from(&format!("{name}, horizon -y"), selection, from, &[0, 1]);
    }
    // Uniform over the two left, and solid angle over them alone.
    for i in [0, 1] {
        assert!((set.selection_probability(from, PortalSelection::Uniform, i) - 0.5).abs() < 1e-6);
    }
    let (sa, sb) = (a.solid_angle_estimate(from.p), b.solid_angle_estimate(from.p));
    assert!((set.selection_probability(from, PortalSelection::SolidAngle, 0) - sa / (sa + sb)).abs() < 1e-6);
    // A horizon that every portal is behind leaves nothing to sample.
    let under = Viewpoint::on_reflector(Vec3::new(0.2, 0.1, 3.0), Vec3::Z);
    assert!(set.sample(under, PortalStrategy::SolidAngle, PortalSelection::SolidAngle, 0.5, Vec2::splat(0.5)).is_none());
    assert!(set.at(under, PortalStrategy::Area, PortalSelection::Uniform).is_empty());
}

#[test]
fn weighted_selection() {
    check_selection("weighted", PortalSelection::SolidAngleWeighted(&WEIGHTS));
    let set = scene();
    let p = SHADING_POINT;
    let weighted: Vec<f32> = [0, 1, 3]
        .iter()
        .map(|&i| set.portals()[i].solid_angle_estimate(p) * WEIGHTS[i])
        .collect();
    let total: f32 = weighted.iter().sum();
    for (k, &i) in [0, 1, 3].iter().enumerate() {
        let probability =
            set.selection_probability(p, PortalSelection::SolidAngleWeighted(&WEIGHTS), i);
        assert!((probability - weighted[k] / total).abs() < 1e-6);
    }
}

#[test]
fn overlapping_portals_both_count() {
    let set = scene();
    let p = SHADING_POINT;
    let (a, b) = (set.portals()[0], set.portals()[1]);
    let through_both = (b.corner() + Vec3::new(0.2, 0.5, 0.0) - p).normalize();
    assert!(a.intersect(p, through_both).is_some() && b.intersect(p, through_both).is_some());
    for selection in [
        PortalSelection::Uniform,
        PortalSelection::SolidAngle,
        PortalSelection::SolidAngleWeighted(&WEIGHTS),
    ] {
        for strategy in STRATEGIES {
            let expected = set.selection_probability(p, selection, 0)
                * a.pdf(p, through_both, strategy)
                + set.selection_probability(p, selection, 1) * b.pdf(p, through_both, strategy);
            let combined = set.pdf(p, through_both, strategy, selection);
            assert!(
                (combined - expected).abs() <= 1e-5 * expected,
                "{selection:?} {strategy:?}: {combined} vs {expected}"
            );
        }
    }
}

#[test]
fn nothing_to_sample() {
    let set = scene();
    let outside = Vec3::new(0.2, 3.0, -5.0); // behind every portal
    let u = Vec2::splat(0.5);
    for strategy in STRATEGIES {
        assert!(PortalSet::new(Vec::new())
            .sample(SHADING_POINT, strategy, PortalSelection::Uniform, 0.5, u)
            .is_none());
        assert!(set
            .sample(outside, strategy, PortalSelection::SolidAngle, 0.5, u)
            .is_none());
        assert_eq!(
            set.pdf(outside, -Vec3::Z, strategy, PortalSelection::SolidAngle),
            0.0
        );
        // Weights of the wrong length, or zero for every facing portal: nothing is selectable.
        for weights in [&[1.0f32, 2.0][..], &[0.0, 0.0, 5.0, f32::NAN]] {
            let selection = PortalSelection::SolidAngleWeighted(weights);
            assert!(set
                .sample(SHADING_POINT, strategy, selection, 0.5, u)
                .is_none());
            assert_eq!(set.pdf(SHADING_POINT, -Vec3::Z, strategy, selection), 0.0);
        }
    }
    // Extreme selection samples still pick a usable portal.
    for u_select in [0.0, 0.999_999_9, 1.0, -1.0, f32::NAN] {
        assert!(set
            .sample(
                SHADING_POINT,
                PortalStrategy::SolidAngle,
                PortalSelection::Uniform,
                u_select,
                u
            )
            .is_some());
    }
}

#[test]
fn views_refilled_in_place_equal_fresh_ones() {
    // A renderer refills one PortalViews per shading point: after a refill at another point
    // (and another strategy), every sample and pdf equals that of views made there afresh,
    // for a set held inline (4 portals) and one spilled to the heap (12).
    let few = scene();
    let many = PortalSet::new((0..12).map(|i| Portal::new(Vec3::new(-1.0 + 0.15 * i as f32, -1.0, -0.1 * i as f32), Vec3::X * 0.5, Vec3::Y * 2.0).unwrap()).collect());
    let points = [SHADING_POINT, Vec3::new(-0.4, 0.3, 0.7), Vec3::new(0.0, 0.0, -5.0), Vec3::new(0.9, -0.2, 2.5)];
    for set in [&few, &many] {
        let mut views = set.at(points[0], PortalStrategy::Area, PortalSelection::Uniform);
        for (k, &p) in points.iter().enumerate().skip(1) {
            for strategy in STRATEGIES {
                let selection = if k % 2 == 0 { PortalSelection::SolidAngle } else { PortalSelection::Uniform };
                set.refill(&mut views, p, strategy, selection);
                let fresh = set.at(p, strategy, selection);
                assert_eq!(views.is_empty(), fresh.is_empty(), "{p}");
                for i in 0..set.len() {
                    assert_eq!(views.selection_probability(i), fresh.selection_probability(i), "{p} portal {i}");
                }
                for j in 0..64 {
                    let u = Vec2::new((j as f32 + 0.5) / 64.0, ((j * 37) % 64) as f32 / 64.0);
                    let (a, b) = (views.sample(u.x, u), fresh.sample(u.x, u));
                    assert_eq!(a.map(|s| (s.direction, s.pdf)), b.map(|s| (s.direction, s.pdf)), "{p} {strategy:?}");
                    let d = sample_uniform_sphere(u);
                    assert_eq!(views.pdf(d), fresh.pdf(d));
                }
            }
        }
    }
}
