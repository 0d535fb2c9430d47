//! Portal-masked environment sampling: the rectified Jacobian, summed-area windows,
//! windowed sampling, single portals and sets under a sky with a small bright sun, the
//! variance gain over solid-angle sampling, and degenerate inputs.

mod common;

use common::*;
use glam::{DVec3, Vec2, Vec3};
use portal_sampling::chi2::{
    check_pdf_consistency, integrate_over_square, Chi2Result, ChiSquareTest, Domain, Location,
};
use portal_sampling::rectified::{jacobian, rectify, unrectify, SUPERSAMPLES};
use portal_sampling::warp::sample_uniform_sphere;
use portal_sampling::{
    Frame, MaskedEnvError, MaskedEnvPortal, MaskedEnvSet, Pcg32, Portal, RectifiedEnvMap,
    SummedAreaTable, Viewpoint, Window, WindowedDistribution,
};
use std::f64::consts::{PI, TAU};
use std::hint::black_box;
use std::sync::Arc;
use std::time::Instant;

const SAMPLES: usize = 200_000;
const RESOLUTION: [usize; 2] = [128, 128];
const CHART_DEPTH: u32 = 4;

/// Direction towards the sun from inside the room: out through the wall window, upwards.
fn sun() -> Vec3 {
    Vec3::new(0.3, -1.0, 0.45).normalize()
}

/// Angular radius of the sun disc (1°) and its radiance, 1000× the sky's.
const SUN_RADIUS: f64 = 1.0 * PI / 180.0;
const SUN_RADIANCE: f32 = 1000.0;

/// Sky gradient above the horizon (z up), a dim ground below.
fn sky(d: Vec3) -> f32 {
    if d.z >= 0.0 {
        1.0 + 2.0 * d.z + 0.5 * d.x
    } else {
        0.3
    }
}

/// Whether `d` lies in the sun disc; tested by chord length, which `f32` resolves far
/// better than the cosine of a 1° angle.
fn in_sun(d: Vec3) -> bool {
    let chord = (2.0 * (0.5 * SUN_RADIUS).sin()) as f32;
    (d - sun()).length_squared() < chord * chord
}

fn luminance(d: Vec3) -> f32 {
    sky(d) + if in_sun(d) { SUN_RADIANCE } else { 0.0 }
}

/// Solid angle of the sun disc, `2π(1 − cos r)`.
fn sun_solid_angle() -> f64 {
    TAU * (1.0 - SUN_RADIUS.cos())
}

/// A 2 × 1.2 window in the wall y = 0, room at y > 0 (normal +y), x ∈ [−1, 1], z ∈ [0.8, 2].
fn wall_window() -> Portal {
    Portal::new(Vec3::new(-1.0, 0.0, 0.8), Vec3::Z * 1.2, Vec3::X * 2.0).unwrap()
}

/// Shading points: (name, point, how much of the sun disc is seen through the window).
#[derive(Clone, Copy, Debug, PartialEq)]
enum SunSeen {
    All,
    Part,
    None,
}

fn shading_points() -> Vec<(&'static str, Vec3, SunSeen)> {
    vec![
        ("sun visible", Vec3::new(0.0, 1.5, 0.5), SunSeen::All),
        ("sun hidden", Vec3::new(-0.8, 1.0, 1.8), SunSeen::None),
        ("sun on the border", Vec3::new(0.0, 2.0, 1.1), SunSeen::Part),
        ("grazing", Vec3::new(2.5, 0.05, 1.4), SunSeen::None),
        ("far", Vec3::new(0.3, 8.0, 1.0), SunSeen::None),
    ]
}

/// Directions on the rim of the sun disc, to classify what a point sees of it.
fn sun_rim() -> impl Iterator<Item = Vec3> {
    let frame = Frame::from_normal(sun());
    (0..64).map(move |k| {
        let phi = TAU * k as f64 / 64.0;
        let (s, c) = (SUN_RADIUS.sin(), SUN_RADIUS.cos());
        let local = DVec3::new(s * phi.cos(), s * phi.sin(), c).as_vec3();
        frame.to_world(local)
    })
}

fn sun_seen(portal: &Portal, p: Vec3) -> SunSeen {
    let hits = sun_rim()
        .chain([sun()])
        .filter(|&d| portal.intersect(p, d).is_some())
        .count();
    match hits {
        0 => SunSeen::None,
        65 => SunSeen::All,
        _ => SunSeen::Part,
    }
}

/// A chi-square test of directions from `p`: a gnomonic chart around the given corners
/// (zoomed in for resolution), or the whole sphere if they spread too far.
enum Chart {
    Sphere(ChiSquareTest<portal_sampling::chi2::SphereDomain>),
    Gnomonic(ChiSquareTest<portal_sampling::chi2::GnomonicDomain>),
}

impl Chart {
    fn around(corners: &[Vec3], p: Vec3) -> Self {
        let axis = corners
            .iter()
            .map(|&c| (c - p).normalize())
            .sum::<Vec3>()
            .normalize();
        Self::cone(axis, corners.iter().map(|&c| c - p))
    }

    /// Chart around `axis` that holds every one of `directions` (with a 10% margin).
    fn cone(axis: Vec3, directions: impl Iterator<Item = Vec3>) -> Self {
        let frame = Frame::from_normal(axis);
        let mut extent = 0.0f32;
        for d in directions {
            let local = frame.to_local(d);
            if local.z < 0.3 * local.length() {
                return Self::Sphere(ChiSquareTest::sphere(48, 96).with_max_depth(CHART_DEPTH));
            }
            extent = extent.max((local.x / local.z).abs().max((local.y / local.z).abs()));
        }
        Self::Gnomonic(
            ChiSquareTest::gnomonic(axis, 1.1 * extent, 40, 40).with_max_depth(CHART_DEPTH),
        )
    }

    fn run(
        self,
        seed: u64,
        sample: impl FnMut(Vec2, f32) -> Option<Vec3>,
        pdf: impl Fn(Vec3) -> f64,
    ) -> Chi2Result {
        match self {
            Self::Sphere(test) => test.run(SAMPLES, seed, sample, pdf),
            Self::Gnomonic(test) => test.run(SAMPLES, seed, sample, pdf),
        }
    }
}

/// Directions binned by their rectified angles `(α, β)` (computed here, in `f64`) inside
/// a window of `map`: each chart coordinate runs over the window's (partial) texels, one
/// unit per texel, so that bins are whole fractions of texels and the density, constant
/// per texel in `(α, β)`, jumps only on bin edges, where the quadrature has no nodes. The
/// sun's 1000-fold steps are then integrated exactly. A margin of 1e-6 rad on each side
/// catches directions that rounding puts just outside the window.
#[derive(Clone, Debug, PartialEq)]
struct TexelChart {
    axes: [DVec3; 3],
    /// Angles at the integer coordinates: window edges (with margin) and texel edges.
    edges: [Vec<f64>; 2],
}

impl TexelChart {
    /// The chart over the box that holds `windows`, with their edges as segment edges.
    fn new(map: &RectifiedEnvMap, windows: &[Window]) -> ChiSquareTest<Self> {
        let frame = map.frame();
        let axes = [frame.s, frame.t, -frame.n].map(|a| a.as_dvec3());
        let angle = |s: f64| PI * (s - 0.5);
        let edges = |axis: usize, n: usize| {
            let bounds: Vec<[f64; 2]> = windows
                .iter()
                .map(|w| [f64::from(w.min()[axis]), f64::from(w.max()[axis])])
                .collect();
            let lo = bounds.iter().map(|b| b[0]).fold(1.0, f64::min);
            let hi = bounds.iter().map(|b| b[1]).fold(0.0, f64::max);
            let texel_edges = ((lo * n as f64) as usize..=(hi * n as f64).ceil() as usize)
                .map(|k| k as f64 / n as f64);
            let mut inner: Vec<f64> = texel_edges
                .chain(bounds.iter().flatten().copied())
                .filter(|&s| lo < s && s < hi)
                .collect();
            inner.sort_by(f64::total_cmp);
            inner.dedup();
            std::iter::once(angle(lo) - 1e-6)
                .chain(inner.into_iter().map(angle))
                .chain([angle(hi) + 1e-6])
                .collect::<Vec<_>>()
        };
        let [w, h] = map.resolution();
        let edges = [edges(0, w), edges(1, h)];
        // At least 24 bins per axis, each a whole fraction of a (partial) texel.
        let bins = |edges: &Vec<f64>| {
            let segments = edges.len() - 1;
            segments * 24usize.div_ceil(segments)
        };
        let resolution = [bins(&edges[0]), bins(&edges[1])];
        ChiSquareTest::new(Self { axes, edges }, resolution).with_max_depth(2)
    }

    /// Chart coordinate of an angle along `axis`, if inside the chart.
    fn coordinate(&self, axis: usize, angle: f64) -> Option<f64> {
        let edges = &self.edges[axis];
        if !(edges[0]..=edges[edges.len() - 1]).contains(&angle) {
            return None;
        }
        let k = (edges.partition_point(|&e| e <= angle) - 1).min(edges.len() - 2);
        Some(k as f64 + (angle - edges[k]) / (edges[k + 1] - edges[k]))
    }

    /// Angle at a chart coordinate along `axis`, and its derivative.
    fn angle(&self, axis: usize, c: f64) -> (f64, f64) {
        let edges = &self.edges[axis];
        let k = (c as usize).min(edges.len() - 2);
        let width = edges[k + 1] - edges[k];
        (edges[k] + (c - k as f64) * width, width)
    }
}

impl Domain for TexelChart {
    type Point = Vec3;

    fn bounds(&self) -> [[f64; 2]; 2] {
        self.edges
            .each_ref()
            .map(|edges| [0.0, (edges.len() - 1) as f64])
    }

    fn locate(&self, point: Vec3) -> Location {
        let d = point.as_dvec3();
        if !(d.is_finite() && (d.length() - 1.0).abs() < 1e-3) {
            return Location::Invalid;
        }
        let [x, y, z] = self.axes.map(|a| a.dot(d));
        let coordinates = (z > 0.0).then(|| {
            Some([
                self.coordinate(0, x.atan2(z))?,
                self.coordinate(1, y.atan2(z))?,
            ])
        });
        coordinates
            .flatten()
            .map_or(Location::Outside, Location::Inside)
    }

    fn point(&self, [cx, cy]: [f64; 2]) -> Vec3 {
        let [s, t, out] = self.axes;
        let (alpha, beta) = (self.angle(0, cx).0, self.angle(1, cy).0);
        (s * alpha.tan() + t * beta.tan() + out)
            .normalize()
            .as_vec3()
    }

    fn jacobian(&self, [cx, cy]: [f64; 2]) -> f64 {
        let ((alpha, dalpha), (beta, dbeta)) = (self.angle(0, cx), self.angle(1, cy));
        // dω = da db / (1 + a² + b²)^(3/2) on the plane z = 1, a = tan α, b = tan β.
        let (a, b) = (alpha.tan(), beta.tan());
        dalpha * dbeta * (1.0 + a * a) * (1.0 + b * b) / (1.0 + a * a + b * b).powf(1.5)
    }
}

// ---------------------------------------------------------------------------------------
// The rectified parameterisation.

#[test]
fn jacobian_integrates_to_two_pi_over_the_hemisphere() {
    // ∫∫ J dα dβ = ∫ π² J ds dt over the unit square = 2π.
    let integral = integrate_over_square(|st| PI * PI * f64::from(jacobian(unrectify(st))), 32);
    println!("∫ J = {integral:.8} (2π = {TAU:.8})");
    assert!((integral - TAU).abs() < 1e-5 * TAU, "∫ J = {integral}");
}

#[test]
fn jacobian_matches_solid_angles_of_small_cells() {
    // The cell [α0, α1] × [β0, β1] is the rectangle [tan α0, tan α1] × [tan β0, tan β1]
    // on the plane z = 1, whose solid angle is exact by inclusion–exclusion of corner
    // rectangles, Ω([0, a] × [0, b]) = atan(ab / √(1 + a² + b²)).
    let corner = |a: f64, b: f64| (a * b / (1.0 + a * a + b * b).sqrt()).atan();
    let direction = |alpha: f64, beta: f64| DVec3::new(alpha.tan(), beta.tan(), 1.0).normalize();
    let mut rng = Pcg32::new(7, 1);
    let delta = 1e-3;
    for _ in 0..2000 {
        let alpha = 1.45 * (2.0 * f64::from(rng.next_f32()) - 1.0);
        let beta = 1.45 * (2.0 * f64::from(rng.next_f32()) - 1.0);
        let (a0, a1) = ((alpha - 0.5 * delta).tan(), (alpha + 0.5 * delta).tan());
        let (b0, b1) = ((beta - 0.5 * delta).tan(), (beta + 0.5 * delta).tan());
        let cell = corner(a1, b1) - corner(a0, b1) - corner(a1, b0) + corner(a0, b0);
        let j = f64::from(jacobian(direction(alpha, beta).as_vec3()));
        let relative = (j * delta * delta - cell).abs() / cell;
        assert!(
            relative < 1e-3,
            "α {alpha}, β {beta}: J δ² = {} vs Ω = {cell}",
            j * delta * delta
        );
        // Finite differences: |∂ω/∂α × ∂ω/∂β|.
        let h = 1e-5;
        let d_alpha = (direction(alpha + h, beta) - direction(alpha - h, beta)) / (2.0 * h);
        let d_beta = (direction(alpha, beta + h) - direction(alpha, beta - h)) / (2.0 * h);
        let fd = d_alpha.cross(d_beta).length();
        assert!(
            (j - fd).abs() < 1e-4 * fd,
            "α {alpha}, β {beta}: J {j} vs {fd}"
        );
    }
    // Scale invariance: J of a non-unit direction is that of the unit one.
    let d = Vec3::new(0.3, -0.7, 0.4);
    assert!((jacobian(d * 5.0) - jacobian(d.normalize())).abs() < 1e-5 * jacobian(d));
}

#[test]
fn rectify_inverts_unrectify() {
    for u in uniform_points(10_000, 1) {
        let st = u * 0.998 + Vec2::splat(0.001);
        let d = unrectify(st);
        assert!((d.length() - 1.0).abs() < 1e-6 && d.z > 0.0);
        let back = rectify(d).unwrap();
        assert!(
            (back - st).abs().max_element() < 1e-6,
            "{st} → {d} → {back}"
        );
    }
    assert_eq!(rectify(Vec3::new(0.2, 0.3, 0.0)), None);
    assert_eq!(rectify(Vec3::new(0.2, 0.3, -1.0)), None);
    assert_eq!(rectify(Vec3::NAN), None);
}

// ---------------------------------------------------------------------------------------
// Summed-area tables and windowed sampling.

/// Values with zeros, of very different sizes, on a grid that is not a power of two.
fn test_values(width: usize, height: usize, seed: u64) -> Vec<f64> {
    let mut rng = Pcg32::new(seed, 2);
    (0..width * height)
        .map(|_| {
            let u = f64::from(rng.next_f32());
            if u < 0.2 {
                0.0
            } else {
                10.0 * u.powi(4)
            }
        })
        .collect()
}

/// Length of the overlap of `[a0, a1]` and `[b0, b1]`.
fn overlap(a0: f64, a1: f64, b0: f64, b1: f64) -> f64 {
    (a1.min(b1) - a0.max(b0)).max(0.0)
}

fn brute_force_integral(values: &[f64], width: usize, height: usize, window: &Window) -> f64 {
    let (min, max) = (window.min().as_dvec2(), window.max().as_dvec2());
    let mut sum = 0.0;
    for row in 0..height {
        for column in 0..width {
            let (x0, y0) = (column as f64 / width as f64, row as f64 / height as f64);
            let (x1, y1) = (
                (column + 1) as f64 / width as f64,
                (row + 1) as f64 / height as f64,
            );
            sum += values[row * width + column]
                * overlap(x0, x1, min.x, max.x)
                * overlap(y0, y1, min.y, max.y);
        }
    }
    sum
}

/// Windows of every kind on a `width × height` grid: whole, random, inside one cell,
/// across one edge, on cell edges, degenerate.
fn test_windows(width: usize, height: usize) -> Vec<(&'static str, Window)> {
    let (cw, ch) = (1.0 / width as f32, 1.0 / height as f32);
    vec![
        ("full", Window::FULL),
        (
            "partial cells",
            Window::new(Vec2::new(0.13, 0.21), Vec2::new(0.77, 0.58)),
        ),
        (
            "inside one cell",
            Window::new(
                Vec2::new(5.2 * cw, 3.3 * ch),
                Vec2::new(5.5 * cw, 3.45 * ch),
            ),
        ),
        (
            "across one edge",
            Window::new(
                Vec2::new(6.9 * cw, 1.5 * ch),
                Vec2::new(7.05 * cw, 2.6 * ch),
            ),
        ),
        (
            "on cell edges",
            Window::new(Vec2::new(2.0 * cw, 1.0 * ch), Vec2::new(9.0 * cw, 4.0 * ch)),
        ),
        (
            "corner",
            Window::new(Vec2::new(0.9, 0.0), Vec2::new(1.0, 0.07)),
        ),
    ]
}

#[test]
fn summed_area_integrals_match_brute_force() {
    let (width, height) = (13, 9);
    let values = test_values(width, height, 3);
    let table = SummedAreaTable::new(&values, width, height).unwrap();
    let mut windows = test_windows(width, height);
    let mut rng = Pcg32::new(4, 3);
    for _ in 0..2000 {
        let (a, b) = (rng.next_vec2(), rng.next_vec2());
        windows.push(("random", Window::new(a.min(b), a.max(b))));
    }
    let total: f64 = values.iter().sum::<f64>() / (width * height) as f64;
    for (name, window) in windows {
        let exact = brute_force_integral(&values, width, height, &window);
        let integral = table.integral(&window);
        assert!(
            (integral - exact).abs() <= 1e-12 * total,
            "{name} {window:?}: {integral} vs {exact}"
        );
    }
    assert!((table.total() - total).abs() <= 1e-12 * total);
    let empty = Window::new(Vec2::new(0.4, 0.4), Vec2::new(0.4, 0.9));
    assert!(empty.is_empty() && table.integral(&empty) == 0.0);
    assert_eq!(
        Window::new(Vec2::new(0.6, 0.1), Vec2::new(0.2, 0.5)).area(),
        0.0
    );
    assert_eq!(Window::new(Vec2::NAN, Vec2::splat(2.0)), Window::FULL);
}

/// Chi-square domain: points of one window, binned over it.
#[derive(Clone, Copy, Debug)]
struct WindowDomain(Window);

impl Domain for WindowDomain {
    type Point = Vec2;

    fn bounds(&self) -> [[f64; 2]; 2] {
        let (min, max) = (self.0.min(), self.0.max());
        [
            [f64::from(min.x), f64::from(max.x)],
            [f64::from(min.y), f64::from(max.y)],
        ]
    }

    fn locate(&self, point: Vec2) -> Location {
        if self.0.contains(point) {
            Location::Inside([f64::from(point.x), f64::from(point.y)])
        } else {
            Location::Invalid
        }
    }

    fn point(&self, [x, y]: [f64; 2]) -> Vec2 {
        Vec2::new(x as f32, y as f32)
    }

    fn jacobian(&self, _: [f64; 2]) -> f64 {
        1.0
    }
}

#[test]
fn windowed_sampling_matches_its_pdf() {
    let (width, height) = (13, 9);
    let values = test_values(width, height, 3);
    let distribution = WindowedDistribution::new(&values, width, height).unwrap();
    for (name, window) in test_windows(width, height) {
        let test = ChiSquareTest::new(WindowDomain(window), [24, 24]);
        let result = test.run(
            SAMPLES,
            5,
            |u, _| distribution.sample(&window, u).map(|(point, _)| point),
            |point| f64::from(distribution.pdf(&window, point)),
        );
        assert_chi2(name, &result);
        assert_integral(name, result.pdf_integral, 1.0);
        let report = check_pdf_consistency(
            20_000,
            6,
            0.0,
            |u, _| distribution.sample(&window, u),
            |&point| f64::from(distribution.pdf(&window, point)),
        );
        assert_consistent(name, &report);
    }
    // Zero mass: a window over zero cells, and an empty window.
    let zero_column: Vec<f64> = (0..width * height)
        .map(|i| if i % width == 4 { 0.0 } else { 1.0 })
        .collect();
    let distribution = WindowedDistribution::new(&zero_column, width, height).unwrap();
    let inside_zeros = Window::new(
        Vec2::new(4.1 / width as f32, 0.2),
        Vec2::new(4.9 / width as f32, 0.8),
    );
    let empty = Window::new(Vec2::splat(0.5), Vec2::new(0.5, 0.7));
    for window in [inside_zeros, empty] {
        assert_eq!(distribution.integral(&window), 0.0);
        assert!(distribution.sample(&window, Vec2::splat(0.3)).is_none());
        assert_eq!(distribution.pdf(&window, Vec2::new(0.5, 0.6)), 0.0);
    }
    // Samples stay in the window, even for u at the ends.
    let window = test_windows(width, height)[3].1;
    for u in [Vec2::ZERO, Vec2::ONE, Vec2::splat(0.999_999_9), Vec2::NAN] {
        let (point, pdf) = distribution.sample(&window, u).unwrap();
        assert!(window.contains(point) && pdf > 0.0, "{u}: {point}");
    }
}

// ---------------------------------------------------------------------------------------
// One portal.

fn masked_window() -> MaskedEnvPortal {
    MaskedEnvPortal::build(wall_window(), RESOLUTION, luminance).unwrap()
}

#[test]
fn the_test_points_see_the_sun_as_intended() {
    let portal = wall_window();
    for (name, p, seen) in shading_points() {
        assert!(portal.faces(p), "{name}");
        assert_eq!(sun_seen(&portal, p), seen, "{name}");
    }
}

#[test]
fn every_texel_has_positive_weight() {
    for (name, masked) in [
        ("sky", masked_window()),
        ("black but a tiny sun", tiny_sun_only()),
    ] {
        let table = masked.map().distribution();
        let [w, h] = masked.map().resolution();
        assert_eq!([w, h], RESOLUTION);
        let positive = (0..h).all(|row| (0..w).all(|column| table.value(column, row) > 0.0));
        assert!(positive, "{name}: a texel has zero weight");
        // So every direction through the portal can be sampled.
        let p = shading_points()[0].1;
        for u in uniform_points(20_000, 12) {
            let d = sample_uniform_sphere(u);
            let through = masked.portal().intersect(p, d).is_some();
            assert_eq!(masked.pdf(p, d) > 0.0, through, "{name}: {d}");
        }
    }
}

/// A black environment but for a disc of 0.2° around one supersample direction: most
/// texels see nothing, and only the defensive floor keeps them sampleable.
fn tiny_sun_only() -> MaskedEnvPortal {
    let portal = wall_window();
    let map = RectifiedEnvMap::for_portal(&portal, [1, 1], |_| 0.0).unwrap();
    // The first supersample of texel (70, 60).
    let first = 0.5 / SUPERSAMPLES as f32;
    let st = Vec2::new((70.0 + first) / RESOLUTION[0] as f32, (60.0 + first) / RESOLUTION[1] as f32);
    let centre = map.to_world(unrectify(st));
    let chord = (2.0 * (0.1f64.to_radians()).sin()) as f32;
    MaskedEnvPortal::build(portal, RESOLUTION, move |d| {
        if (d - centre).length_squared() < chord * chord {
            1.0
        } else {
            0.0
        }
    })
    .unwrap()
}

fn check_point(name: &str) {
    let masked = masked_window();
    let portal = *masked.portal();
    let (_, p, seen) = shading_points().into_iter().find(|c| c.0 == name).unwrap();
    let pdf = |d: Vec3| f64::from(masked.pdf(p, d));
    let sample = |u: Vec2, _| masked.sample(p, u).map(|s| s.direction);

    // Over the window's texels: chi-square, unit integral, no sample lost.
    let window = masked.window(p).unwrap();
    let result = TexelChart::new(masked.map(), &[window]).run(SAMPLES, 1, sample, pdf);
    assert_chi2(name, &result);
    assert_integral(name, result.pdf_integral, 1.0);
    assert_eq!(result.samples_none, 0, "{name}: samples missed the portal");
    // A gnomonic chart independent of the parameterisation: around the portal, or zoomed
    // on the sun (where the density changes 1000-fold within texels; no adaptive
    // quadrature resolves that over the whole portal in a reasonable time).
    let chart = if seen == SunSeen::None {
        Chart::around(&portal.corners(), p)
    } else {
        Chart::cone(sun(), sun_rim().map(|d| 1.5 * d - 0.5 * sun()))
    };
    let result = chart.run(2, sample, pdf);
    assert_chi2(&format!("{name}, gnomonic"), &result);
    if seen == SunSeen::None {
        assert_integral(name, result.pdf_integral, 1.0);
    }

    let report = check_pdf_consistency(
        SAMPLES,
        3,
        0.0,
        |u, _| masked.sample(p, u).map(|s| (s.direction, s.pdf)),
        |&d| pdf(d),
    );
    assert_consistent(name, &report);

    // Samples pass through the portal; the density is zero off it.
    for u in uniform_points(20_000, 4) {
        let s = masked.sample(p, u).unwrap();
        assert!(portal.intersect(p, s.direction).is_some(), "{name}: {s:?}");
        assert!((s.point - (p + s.direction * s.distance)).length() < 1e-5);
        assert!(s.pdf > 0.0 && s.pdf.is_finite());
        let d = sample_uniform_sphere(u);
        assert_eq!(
            pdf(d) > 0.0,
            portal.intersect(p, d).is_some(),
            "{name}: {d}"
        );
    }
}

macro_rules! point_tests {
    ($($test:ident => $name:literal),* $(,)?) => {
        $(#[test] fn $test() { check_point($name); })*
        #[test]
        fn every_point_has_a_test() {
            let covered = [$($name),*];
            assert!(shading_points().iter().all(|c| covered.contains(&c.0)));
        }
    };
}

point_tests! {
    masked_portal_sun_visible => "sun visible",
    masked_portal_sun_hidden => "sun hidden",
    masked_portal_sun_on_the_border => "sun on the border",
    masked_portal_grazing => "grazing",
    masked_portal_far => "far",
}

#[test]
fn uniform_sky_is_sampled_nearly_uniformly_in_solid_angle() {
    // For constant radiance the texels hold J's mean over the texel, so the density is
    // 1/Ω up to J's variation inside a texel: the method reduces to solid-angle sampling
    // (which the paper's "ambient" results rely on). Without the Jacobian in the table it
    // would follow 1/J across the window instead.
    // Not from the grazing point: its window is one texel tall there, over which J
    // changes by a factor of ~2 (still unbiased, just less uniform).
    let masked = MaskedEnvPortal::build(wall_window(), RESOLUTION, |_| 1.0).unwrap();
    for (name, p, _) in shading_points().into_iter().filter(|c| c.0 != "grazing") {
        let solid_angle = masked.portal().solid_angle(p);
        let deviation = uniform_points(20_000, 10)
            .filter_map(|u| masked.sample(p, u))
            .map(|s| (s.pdf * solid_angle - 1.0).abs())
            .fold(0.0, f32::max);
        println!("{name}: |pdf Ω − 1| ≤ {deviation:.4}");
        assert!(deviation < 0.05, "{name}: |pdf Ω − 1| up to {deviation}");
    }
}

// ---------------------------------------------------------------------------------------
// Several portals.

/// A: the wall window. B: parallel to A, further out (same orientation, so it shares A's
/// table), partly seen through A. C: a skylight whose normal points out of the room, so
/// every point below it sees its back.
fn three_portals() -> Vec<Portal> {
    vec![
        wall_window(),
        Portal::new(Vec3::new(0.2, -0.5, 0.6), Vec3::Z * 1.0, Vec3::X * 1.5).unwrap(),
        Portal::new(Vec3::new(-1.0, 0.5, 3.0), Vec3::X * 2.0, Vec3::Y * 1.5).unwrap(),
    ]
}

#[test]
fn masked_set_of_three_portals() {
    let set = MaskedEnvSet::new(three_portals(), RESOLUTION, luminance).unwrap();
    assert_eq!(set.table_count(), 2, "A and B share one table");
    assert!(Arc::ptr_eq(set.portals()[0].map(), set.portals()[1].map()));
    let [a, b, c] = [0, 1, 2].map(|i| *set.portals()[i].portal());
    let p = Vec3::new(0.0, 1.5, 0.5);
    assert!(a.faces(p) && b.faces(p) && !c.faces(p));
    let name = "set";
    let pdf = |d: Vec3| f64::from(set.pdf(p, d));
    let sample = |u: Vec2, u1: f32| set.sample(p, u1, u).map(|s| s.direction);
    let [wa, wb] = [0, 1].map(|i| set.portals()[i].window(p).unwrap());
    let result = TexelChart::new(set.portals()[0].map(), &[wa, wb]).run(SAMPLES, 1, sample, pdf);
    assert_chi2(name, &result);
    assert_integral(name, result.pdf_integral, 1.0);
    assert_eq!(result.samples_none, 0);
    let result = Chart::cone(sun(), sun_rim().map(|d| 1.5 * d - 0.5 * sun())).run(3, sample, pdf);
    assert_chi2(&format!("{name}, sun"), &result);

    let report = check_pdf_consistency(
        SAMPLES,
        2,
        0.0,
        |u, u1| set.sample(p, u1, u).map(|s| (s.direction, s.pdf)),
        |&d| pdf(d),
    );
    assert_consistent(name, &report);

    // Zero density off A and B; directions through both count both.
    let mut both = 0;
    for u in uniform_points(50_000, 4) {
        let d = sample_uniform_sphere(u);
        let (through_a, through_b) = (a.intersect(p, d).is_some(), b.intersect(p, d).is_some());
        assert_eq!(pdf(d) > 0.0, through_a || through_b, "{d}");
        if through_a && through_b {
            both += 1;
            let expected = set.selection_probability(p, 0) * set.portals()[0].pdf(p, d)
                + set.selection_probability(p, 1) * set.portals()[1].pdf(p, d);
            assert!((set.pdf(p, d) - expected).abs() <= 1e-5 * expected);
        }
    }
    assert!(both > 0, "A and B must overlap as seen from p");
    assert!(c.intersect(p, (c.center() - p).normalize()).is_none());
    assert_eq!(set.pdf(p, (c.center() - p).normalize()), 0.0);

    // Selection by visible energy; the back-facing skylight never.
    assert_eq!(set.selection_probability(p, 2), 0.0);
    let energies = [0, 1].map(|i| set.portals()[i].window_energy(p));
    let total: f64 = energies.iter().sum();
    for (i, energy) in energies.iter().enumerate() {
        let expected = (energy / total) as f32;
        assert!((set.selection_probability(p, i) - expected).abs() < 1e-6);
    }
    assert_eq!(set.selection_probability(p, 3), 0.0);
}

/// On a surface that only reflects, facing -x: B (x ≥ 0.2) lies wholly behind the horizon
/// and is left out, A (x from -1 to 1) rises above it and takes all the selection; the
/// samples follow A's own density alone.
#[test]
fn masked_set_leaves_out_portals_behind_the_horizon() {
    let set = MaskedEnvSet::new(three_portals(), RESOLUTION, luminance).unwrap();
    let [a, b, _] = [0, 1, 2].map(|i| *set.portals()[i].portal());
    let p = Vec3::new(0.0, 1.5, 0.5);
    let from = Viewpoint::on_reflector(p, -Vec3::X);
    assert!(b.is_behind(p, -Vec3::X) && !a.is_behind(p, -Vec3::X));
    let name = "set, horizon -x";
    let pdf = |d: Vec3| f64::from(set.pdf(from, d));
    let sample = |u: Vec2, u1: f32| set.sample(from, u1, u).map(|s| s.direction);
    let wa = set.portals()[0].window(p).unwrap();
    let result = TexelChart::new(set.portals()[0].map(), &[wa]).run(SAMPLES, 5, sample, pdf);
    assert_chi2(name, &result);
    assert_integral(name, result.pdf_integral, 1.0);
    let report = check_pdf_consistency(SAMPLES, 6, 0.0, |u, u1| set.sample(from, u1, u).map(|s| (s.direction, s.pdf)), |&d| pdf(d));
    assert_consistent(name, &report);
    for u in uniform_points(50_000, 7) {
        let d = sample_uniform_sphere(u);
        assert_eq!(pdf(d) > 0.0, a.intersect(p, d).is_some(), "{d}");
        if a.intersect(p, d).is_some() {
            assert_eq!(set.pdf(from, d), set.portals()[0].pdf(p, d), "A's own density, {d}");
        }
    }
    assert_eq!(set.selection_probability(from, 1), 0.0);
    assert_eq!(set.selection_probability(from, 0), 1.0);
}

// ---------------------------------------------------------------------------------------
// Variance and cost against solid-angle sampling.

/// `∫_portal L dω` from `p`: the sky by a 1000² midpoint rule over the rectangle
/// (`dω = h A / |q − p|³ du dv`), the sun exactly, as its disc lies inside the window.
fn reference_integral(portal: &Portal, p: Vec3) -> f64 {
    assert_eq!(sun_seen(portal, p), SunSeen::All);
    let n = 1000;
    let h = f64::from(portal.normal().dot(p - portal.corner()));
    let mut sum = 0.0;
    for i in 0..n {
        for j in 0..n {
            let uv = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
            let offset = (portal.point_at(uv) - p).as_dvec3();
            let r = offset.length();
            sum += f64::from(sky((offset / r).as_vec3())) * h / (r * r * r);
        }
    }
    sum * f64::from(portal.area()) / (n * n) as f64 + f64::from(SUN_RADIANCE) * sun_solid_angle()
}

/// Mean and variance of `L / pdf` over `n` samples.
fn estimate(
    n: usize,
    seed: u64,
    mut sample: impl FnMut(Vec2) -> Option<(Vec3, f32)>,
) -> (f64, f64) {
    let (mut sum, mut sum_sq) = (0.0f64, 0.0f64);
    for u in uniform_points(n, seed) {
        let value = sample(u).map_or(0.0, |(d, pdf)| f64::from(luminance(d)) / f64::from(pdf));
        sum += value;
        sum_sq += value * value;
    }
    let mean = sum / n as f64;
    (mean, sum_sq / n as f64 - mean * mean)
}

#[test]
fn variance_is_far_below_solid_angle_sampling() {
    let portal = wall_window();
    let p = shading_points()[0].1;
    let reference = reference_integral(&portal, p);
    let n = 200_000;
    let (sa_mean, sa_var) = estimate(n, 8, |u| {
        portal
            .sample_solid_angle(p, u)
            .map(|s| (s.direction, s.pdf))
    });
    let check = |name: &str, mean: f64, var: f64| {
        let sigma = (var / n as f64).sqrt();
        println!(
            "{name}: ∫ L dω = {mean:.5} ± {sigma:.1e} (σ² {var:.3e}), reference {reference:.5}"
        );
        assert!(
            (mean - reference).abs() < 4.0 * sigma,
            "{name}: {mean} ± {sigma} vs {reference}"
        );
    };
    check("solid angle", sa_mean, sa_var);
    let mut variances = Vec::new();
    for resolution in [RESOLUTION, [256, 256]] {
        let masked = MaskedEnvPortal::build(portal, resolution, luminance).unwrap();
        let (mean, var) = estimate(n, 8, |u| masked.sample(p, u).map(|s| (s.direction, s.pdf)));
        check(&format!("masked {resolution:?}"), mean, var);
        let ratio = sa_var / var;
        println!("variance ratio solid angle / masked {resolution:?}: {ratio:.1}");
        assert!(ratio >= 20.0, "variance ratio {ratio} at {resolution:?}");
        variances.push(var);
    }
    // A finer table must not be worse: it is, if texels partly covered by the sun are
    // tabulated with too few directions.
    assert!(
        variances[1] < variances[0],
        "variance by resolution: {variances:?}"
    );
}

#[test]
fn cost_relative_to_solid_angle_sampling() {
    // Timings are noisy on shared machines: reported (run with --nocapture), not asserted.
    let masked = masked_window();
    let portal = *masked.portal();
    let p = shading_points()[0].1;
    let points: Vec<Vec2> = uniform_points(200_000, 9).collect();
    let directions: Vec<Vec3> = points
        .iter()
        .filter_map(|&u| masked.sample(p, u).map(|s| s.direction))
        .collect();
    let time = |f: &dyn Fn() -> f32| {
        let start = Instant::now();
        black_box(f());
        start.elapsed().as_secs_f64() * 1e9 / points.len() as f64
    };
    let sum_pdf = |s: Option<portal_sampling::PortalSample>| s.map_or(0.0, |s| s.pdf);
    let masked_sample = time(&|| {
        points
            .iter()
            .map(|&u| sum_pdf(masked.sample(p, black_box(u))))
            .sum()
    });
    let sa_sample = time(&|| {
        points
            .iter()
            .map(|&u| sum_pdf(portal.sample_solid_angle(p, black_box(u))))
            .sum()
    });
    let masked_pdf = time(&|| {
        directions
            .iter()
            .map(|&d| masked.pdf(p, black_box(d)))
            .sum()
    });
    let sa_pdf = time(&|| {
        directions
            .iter()
            .map(|&d| portal.pdf_solid_angle(p, black_box(d)))
            .sum()
    });
    println!(
        "masked / solid angle: sample {:.2}× ({masked_sample:.0} vs {sa_sample:.0} ns), \
         pdf {:.2}× ({masked_pdf:.0} vs {sa_pdf:.0} ns)",
        masked_sample / sa_sample,
        masked_pdf / sa_pdf
    );
}

// ---------------------------------------------------------------------------------------
// Degenerate inputs.

#[test]
fn nothing_to_sample() {
    let u = Vec2::splat(0.4);
    // A black environment: no energy anywhere.
    let black = MaskedEnvPortal::build(wall_window(), [16, 16], |_| 0.0).unwrap();
    let p = Vec3::new(0.0, 1.5, 0.5);
    assert_eq!(black.window_energy(p), 0.0);
    assert!(black.sample(p, u).is_none());
    assert_eq!(black.pdf(p, (wall_window().center() - p).normalize()), 0.0);
    let black_set = MaskedEnvSet::new(three_portals(), [16, 16], |_| 0.0).unwrap();
    assert!(black_set.sample(p, 0.5, u).is_none());
    assert_eq!(black_set.pdf(p, -Vec3::Y), 0.0);
    let empty = MaskedEnvSet::new(Vec::new(), [16, 16], luminance).unwrap();
    assert!(empty.is_empty() && empty.table_count() == 0);
    assert!(empty.sample(p, 0.5, u).is_none());
    assert_eq!(empty.pdf(p, -Vec3::Y), 0.0);

    let masked = MaskedEnvPortal::build(wall_window(), [64, 64], luminance).unwrap();
    let towards = |q: Vec3| (wall_window().center() - q).normalize();
    // Behind the portal, in its plane, not finite.
    for q in [
        Vec3::new(0.0, -1.0, 1.0),
        Vec3::new(3.0, 0.0, 1.0),
        Vec3::new(0.0, 1e-7, 1.0),
        Vec3::NAN,
        Vec3::new(0.0, f32::INFINITY, 1.0),
    ] {
        assert!(
            masked.window(q).is_none() && masked.sample(q, u).is_none(),
            "{q}"
        );
        assert_eq!(masked.pdf(q, towards(q)), 0.0, "{q}");
        assert_eq!(masked.pdf(q, Vec3::NAN), 0.0);
    }
    // Grazing views, down to a window too thin to hold any energy: no NaN, no panic, and
    // whatever is sampled is consistent.
    for height in [1e-1f32, 1e-3, 1e-4, 3e-5] {
        let q = Vec3::new(3.0, height, 1.4);
        let energy = masked.window_energy(q);
        assert!(energy >= 0.0 && energy.is_finite());
        for u in uniform_points(2000, 5) {
            if let Some(s) = masked.sample(q, u) {
                assert!(s.pdf > 0.0 && s.pdf.is_finite() && s.direction.is_finite());
                assert_eq!(masked.pdf(q, s.direction), s.pdf, "height {height}");
            }
            assert!(masked.pdf(q, sample_uniform_sphere(u)).is_finite());
        }
    }
    // Extreme and NaN sample values.
    for v in [Vec2::ZERO, Vec2::ONE, Vec2::splat(-1.0), Vec2::NAN] {
        let s = masked.sample(p, v).unwrap();
        assert_eq!(masked.pdf(p, s.direction), s.pdf);
    }
}

#[test]
fn bad_inputs_are_rejected() {
    let portal = wall_window();
    assert_eq!(
        RectifiedEnvMap::for_portal(&portal, [0, 8], luminance),
        Err(MaskedEnvError::ZeroResolution)
    );
    for bad in [f32::NAN, -1.0, f32::INFINITY] {
        assert!(matches!(
            RectifiedEnvMap::for_portal(&portal, [4, 4], |_| bad),
            Err(MaskedEnvError::InvalidLuminance { .. })
        ));
    }
    let skewed = Frame {
        s: Vec3::X,
        t: Vec3::new(0.1, 1.0, 0.0),
        n: Vec3::Z,
    };
    let left_handed = Frame {
        s: Vec3::X,
        t: Vec3::Y,
        n: -Vec3::Z,
    };
    for frame in [skewed, left_handed] {
        assert_eq!(
            RectifiedEnvMap::new(frame, [4, 4], luminance),
            Err(MaskedEnvError::InvalidFrame)
        );
    }
    // A map of another orientation cannot serve the portal; a rotated one of the same can.
    let skylight = three_portals()[2];
    let other = Arc::new(RectifiedEnvMap::for_portal(&skylight, [4, 4], luminance).unwrap());
    assert_eq!(
        MaskedEnvPortal::new(portal, other),
        Err(MaskedEnvError::OrientationMismatch)
    );
    let swapped = Portal::new(portal.corner(), portal.edge_v(), -portal.edge_u()).unwrap();
    let map = Arc::new(RectifiedEnvMap::for_portal(&swapped, [4, 4], luminance).unwrap());
    assert!(MaskedEnvPortal::new(portal, map).is_ok());
}
