//! Distribution1D / Distribution2D on non-uniform tables with zero cells and a hot spot.

mod common;

use common::*;
use glam::Vec2;
use portal_sampling::chi2::{check_pdf_consistency, integrate_over_square, ChiSquareTest};
use portal_sampling::{Distribution1D, Distribution2D, DistributionError};

const SAMPLES: usize = 200_000;

/// Zeros (including at both ends), a hot spot and small values.
const VALUES_1D: [f32; 10] = [0.0, 1.0, 5.0, 0.0, 0.0, 20.0, 2.0, 0.5, 0.01, 0.0];

/// 16×8 map: an all-zero row, zero cells, a hot spot and a gradient.
fn map_2d() -> Vec<f32> {
    let (w, h) = (16, 8);
    let mut values = vec![0.0; w * h];
    for y in 0..h {
        for x in 0..w {
            values[y * w + x] = match (x, y) {
                (_, 3) => 0.0,
                (x, _) if x % 5 == 0 => 0.0,
                (11, 6) => 200.0,
                (x, y) => 0.1 + (x + 2 * y) as f32 * 0.05,
            };
        }
    }
    values
}

#[test]
fn construction_errors() {
    assert_eq!(Distribution1D::new(&[]), Err(DistributionError::Empty));
    assert_eq!(
        Distribution1D::new(&[1.0, -1.0]),
        Err(DistributionError::NegativeValue { index: 1 })
    );
    assert_eq!(
        Distribution1D::new(&[f32::NAN]),
        Err(DistributionError::NonFiniteValue { index: 0 })
    );
    assert_eq!(
        Distribution1D::new(&[1.0, f32::INFINITY]),
        Err(DistributionError::NonFiniteValue { index: 1 })
    );
    assert_eq!(
        Distribution2D::new(&[1.0; 6], 4, 2),
        Err(DistributionError::SizeMismatch {
            expected: 8,
            actual: 6
        })
    );
    assert_eq!(
        Distribution2D::new(&[], 0, 3),
        Err(DistributionError::Empty)
    );
    assert_eq!(
        Distribution2D::new(&[1.0, 1.0, -2.0, 1.0], 2, 2),
        Err(DistributionError::NegativeValue { index: 2 })
    );
    assert!(Distribution2D::new(&[1.0; 4], usize::MAX, 2).is_err());
}

#[test]
fn all_zero_is_allowed_but_never_sampled() {
    let d = Distribution1D::new(&[0.0; 4]).unwrap();
    assert_eq!(d.integral(), 0.0);
    assert_eq!(d.sample_continuous(0.3), None);
    assert_eq!(d.sample_discrete(0.3), None);
    assert_eq!((d.pdf(0.3), d.pmf(1), d.invert(0.3)), (0.0, 0.0, None));
    let d = Distribution2D::new(&[0.0; 6], 3, 2).unwrap();
    assert_eq!(
        (
            d.integral(),
            d.sample(Vec2::splat(0.5)),
            d.pdf(Vec2::splat(0.5))
        ),
        (0.0, None, 0.0)
    );
}

#[test]
fn distribution_1d_continuous() {
    let d = Distribution1D::new(&VALUES_1D).unwrap();
    let n = VALUES_1D.len();
    assert_eq!(d.len(), n);
    assert!((d.integral() - VALUES_1D.iter().sum::<f32>() as f64 / n as f64).abs() < 1e-6);
    // x is binned along the square's x axis (bins aligned with the cells); y is a dummy uniform.
    let pdf = |p: Vec2| f64::from(d.pdf(p.x));
    let result = ChiSquareTest::square(4 * n, 4).run(
        SAMPLES,
        1,
        |u, u1| Some(Vec2::new(d.sample_continuous(u.x)?.0, u1)),
        pdf,
    );
    assert_chi2("1D continuous", &result);
    assert_integral("1D continuous", integrate_over_square(pdf, 40), 1.0);
    let report = check_pdf_consistency(
        SAMPLES,
        2,
        0.0,
        |u, _| d.sample_continuous(u.x).map(|(x, p, _)| (x, p)),
        |&x| f64::from(d.pdf(x)),
    );
    assert_consistent("1D continuous", &report);
    // Zero cells and values outside [0, 1] have zero density and are never sampled.
    for (i, &v) in VALUES_1D.iter().enumerate() {
        let centre = (i as f32 + 0.5) / n as f32;
        assert_eq!(d.pdf(centre) == 0.0, v == 0.0);
        assert_eq!(d.pmf(i) == 0.0, v == 0.0);
    }
    assert_eq!((d.pdf(-0.01), d.pdf(1.01), d.pmf(n)), (0.0, 0.0, 0.0));
    for u in uniform_points(SAMPLES, 3)
        .map(|u| u.x)
        .chain([0.0, 0.999_999_94, 1.0, f32::NAN, -3.0])
    {
        let (x, pdf, i) = d.sample_continuous(u).unwrap();
        assert!(
            (0.0..1.0).contains(&x) && VALUES_1D[i] > 0.0 && pdf > 0.0,
            "u {u} -> {x} cell {i}"
        );
        assert_eq!(((x * n as f32) as usize).min(n - 1), i);
    }
}

#[test]
fn distribution_1d_discrete() {
    let d = Distribution1D::new(&VALUES_1D).unwrap();
    let n = VALUES_1D.len();
    assert!(((0..n).map(|i| f64::from(d.pmf(i))).sum::<f64>() - 1.0).abs() < 1e-6);
    // y = the chosen cell (density pmf·n), x = the remapped sample, which must be uniform.
    let pdf = |p: Vec2| f64::from(d.pmf(((p.y * n as f32) as usize).min(n - 1))) * n as f64;
    let sample = |u: Vec2, _| {
        let (i, _, remapped) = d.sample_discrete(u.x)?;
        Some(Vec2::new(remapped, (i as f32 + 0.5) / n as f32))
    };
    assert_chi2(
        "1D discrete",
        &ChiSquareTest::square(8, n).run(SAMPLES, 4, sample, pdf),
    );
    let report = check_pdf_consistency(
        SAMPLES,
        5,
        0.0,
        |u, _| d.sample_discrete(u.x).map(|(i, p, _)| (i, p)),
        |&i| f64::from(d.pmf(i)),
    );
    assert_consistent("1D discrete", &report);
    for u in uniform_points(10_000, 6) {
        let (i, _, remapped) = d.sample_discrete(u.x).unwrap();
        assert!(VALUES_1D[i] > 0.0 && (0.0..1.0).contains(&remapped));
    }
}

#[test]
fn distribution_1d_invert_round_trips() {
    let d = Distribution1D::new(&VALUES_1D).unwrap();
    for u in uniform_points(10_000, 7).map(|u| u.x) {
        let (x, _, _) = d.sample_continuous(u).unwrap();
        let back = d.invert(x).unwrap();
        assert!((back - u).abs() < 1e-5, "{u} -> {x} -> {back}");
    }
    assert_eq!(d.invert(0.05), None, "zero cell");
}

#[test]
fn distribution_2d() {
    let (w, h) = (16, 8);
    let values = map_2d();
    let d = Distribution2D::new(&values, w, h).unwrap();
    assert_eq!((d.width(), d.height()), (w, h));
    let mean = values.iter().map(|&v| f64::from(v)).sum::<f64>() / (w * h) as f64;
    assert!((d.integral() - mean).abs() < 1e-9 * mean);
    let pdf = |uv: Vec2| f64::from(d.pdf(uv));
    let result =
        ChiSquareTest::square(2 * w, 2 * h).run(SAMPLES, 8, |u, _| Some(d.sample(u)?.0), pdf);
    assert_chi2("2D", &result);
    assert_integral("2D", integrate_over_square(pdf, 32), 1.0);
    assert_consistent(
        "2D",
        &check_pdf_consistency(
            SAMPLES,
            9,
            0.0,
            |u, _| d.sample(u),
            |&uv| f64::from(d.pdf(uv)),
        ),
    );
    for y in 0..h {
        for x in 0..w {
            let centre = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
            assert_eq!(
                d.pdf(centre) == 0.0,
                values[y * w + x] == 0.0,
                "cell ({x}, {y})"
            );
        }
    }
    assert_eq!(d.pdf(Vec2::new(0.5, 1.5)), 0.0);
    for u in uniform_points(SAMPLES, 10) {
        let (uv, _) = d.sample(u).unwrap();
        let cell = ((uv.y * h as f32) as usize) * w + (uv.x * w as f32) as usize;
        assert!(values[cell] > 0.0, "{u} -> {uv} in a zero cell");
        let back = d.invert(uv).unwrap();
        assert!(
            (back - u).abs().max_element() < 1e-4,
            "{u} -> {uv} -> {back}"
        );
    }
}

#[test]
fn environment_map_cells_stay_reachable() {
    // 1024×512 sky with a sun 1e5 times brighter and a dim, nearly black ground: every
    // cell with positive weight must own a non-empty range of u that samples it.
    let (w, h) = (1024, 512);
    let mut values = vec![1.0f32; w * h];
    for (i, v) in values.iter_mut().enumerate() {
        let (x, y) = (i % w, i / w);
        if y >= h / 2 {
            *v = if (x + y) % 7 == 0 { 0.0 } else { 1e-3 };
        }
        if (300..302).contains(&x) && (100..102).contains(&y) {
            *v = 1e5;
        }
    }
    let d = Distribution2D::new(&values, w, h).unwrap();
    let mut unreachable = 0;
    for y in 0..h {
        for x in 0..w {
            let centre = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
            if values[y * w + x] == 0.0 {
                assert_eq!(d.invert(centre), None);
                continue;
            }
            let u = d.invert(centre).expect("positive cell");
            let (uv, pdf) = d.sample(u).unwrap();
            let hit = ((uv.x * w as f32) as usize, (uv.y * h as f32) as usize);
            if hit != (x, y) || pdf != d.pdf(centre) {
                unreachable += 1;
            }
        }
    }
    assert_eq!(unreachable, 0);
}

/// The cache hints take any `u` (NaN, negative, 1 and above, a zero table) without
/// panicking, and sampling after them gives what it gave before.
#[test]
fn prefetch_hints_take_any_input_and_change_nothing() {
    let odd = [f32::NAN, -1.0, -0.0, 0.0, 0.5, 0.999_999_9, 1.0, 2.0, f32::INFINITY, f32::NEG_INFINITY];
    let d1 = Distribution1D::new(&VALUES_1D).unwrap();
    let zero1 = Distribution1D::new(&[0.0; 4]).unwrap();
    let d2 = Distribution2D::new(&map_2d(), 16, 8).unwrap();
    let zero2 = Distribution2D::new(&[0.0; 6], 3, 2).unwrap();
    let before: Vec<_> = uniform_points(64, 11).map(|u| (d1.sample_continuous(u.x), d2.sample(u))).collect();
    for &a in &odd {
        d1.prefetch(a);
        d1.prefetch_cells(a);
        zero1.prefetch(a);
        zero1.prefetch_cells(a);
        for &b in &odd {
            d2.prefetch(Vec2::new(a, b));
            d2.prefetch_cells(Vec2::new(a, b));
            zero2.prefetch(Vec2::new(a, b));
            zero2.prefetch_cells(Vec2::new(a, b));
        }
    }
    let after: Vec<_> = uniform_points(64, 11).map(|u| (d1.sample_continuous(u.x), d2.sample(u))).collect();
    assert_eq!(before, after);
}
