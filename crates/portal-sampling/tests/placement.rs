//! Portal placement from escaping rays: the rectangle fits (hull, minimum-area orientation,
//! trimmed boxes), openings found from synthetic escapes (a window, a skylight, a deep
//! window whose reveal holds origins), the outdoor case, and coverage shares.

use glam::{DVec2, Vec2, Vec3};
use portal_sampling::placement::rectangle::{convex_hull, min_area_orientation, smallest_box, trimmed_box, weighted_quantile, WeightedPoint};
use portal_sampling::placement::{place_portals, Coverage, Escape, PlacementOptions};
use portal_sampling::{Pcg32, Portal};

const AXES: [Vec3; 3] = [Vec3::X, Vec3::Y, Vec3::Z];

fn rng(seed: u64) -> Pcg32 {
    Pcg32::new(seed, 7)
}

#[test]
fn convex_hull_keeps_only_the_corners() {
    let mut points = vec![DVec2::new(0.0, 0.0), DVec2::new(2.0, 0.0), DVec2::new(2.0, 1.0), DVec2::new(0.0, 1.0)];
    let mut r = rng(1);
    for _ in 0..200 {
        points.push(DVec2::new(2.0 * f64::from(r.next_f32()), f64::from(r.next_f32())));
    }
    // Collinear points on an edge are dropped too.
    points.push(DVec2::new(1.0, 0.0));
    let hull = convex_hull(&points);
    assert_eq!(hull.len(), 4, "{hull:?}");
    // Counter-clockwise: positive signed area.
    let area: f64 = (0..hull.len()).map(|i| hull[i].perp_dot(hull[(i + 1) % hull.len()])).sum::<f64>() / 2.0;
    assert!((area - 2.0).abs() < 1e-12, "area {area}");
}

#[test]
fn minimum_area_rectangle_of_a_rotated_rectangle_is_that_rectangle() {
    let angle = 30f64.to_radians();
    let (u, v) = (DVec2::from_angle(angle), DVec2::from_angle(angle).perp());
    let mut r = rng(2);
    let points: Vec<WeightedPoint> = (0..4000)
        .map(|_| {
            let (a, b) = (f64::from(r.next_f32()) - 0.5, f64::from(r.next_f32()) - 0.5);
            WeightedPoint { p: DVec2::new(3.0, -1.0) + u * (2.0 * a) + v * (0.5 * b), w: 1.0 }
        })
        .collect();
    let positions: Vec<DVec2> = points.iter().map(|p| p.p).collect();
    let axis = min_area_orientation(&positions).unwrap();
    // The orientation is the rectangle's up to a quarter turn.
    let folded = (axis.y.atan2(axis.x).to_degrees() - 30.0).rem_euclid(90.0);
    assert!(folded.min(90.0 - folded) < 1.0, "axis {axis} ({folded} degrees off)");
    // No preferred axes: the rotated box; its area within 1% of the true 1.0.
    let rect = smallest_box(&points, &[], 0.0).unwrap();
    assert!((rect.area() - 1.0).abs() < 0.01, "area {}", rect.area());
    assert!(positions.iter().all(|&p| rect.contains(p)));
    // World axes preferred: the rotated box still wins, being 3% or more smaller.
    let rect = smallest_box(&points, &[Vec2::X, Vec2::Y], 0.0).unwrap();
    assert!((rect.area() - 1.0).abs() < 0.01, "area {}", rect.area());
}

#[test]
fn trimmed_box_leaves_out_the_given_weight_of_outliers() {
    let mut points: Vec<WeightedPoint> = (0..1000).map(|i| WeightedPoint { p: DVec2::new((i % 100) as f64 / 99.0, (i / 100) as f64 / 9.0), w: 1.0 }).collect();
    points.push(WeightedPoint { p: DVec2::new(50.0, 0.5), w: 1.0 });
    let all = trimmed_box(&points, DVec2::X, 0.0).unwrap();
    assert!((all.half.x - 25.0).abs() < 1e-9);
    let trimmed = trimmed_box(&points, DVec2::X, 1.0).unwrap();
    assert!((trimmed.half.x - 0.5).abs() < 1e-9 && (trimmed.half.y - 0.5).abs() < 1e-9, "{trimmed:?}");
}

#[test]
fn weighted_quantile_picks_by_weight() {
    let mut values = vec![(3.0, 1.0), (1.0, 1.0), (2.0, 2.0)];
    assert_eq!(weighted_quantile(&mut values, 0.25), Some(1.0));
    assert_eq!(weighted_quantile(&mut values, 0.5), Some(2.0));
    assert_eq!(weighted_quantile(&mut values, 0.76), Some(3.0));
    assert_eq!(weighted_quantile(&mut [], 0.5), None);
}

/// A uniform point on the rectangle `corner + s·a + t·b`.
fn on_rect(r: &mut Pcg32, corner: Vec3, a: Vec3, b: Vec3) -> Vec3 {
    corner + a * r.next_f32() + b * r.next_f32()
}

/// Escapes from random points of a room (x [0.5, 3], y [0, 2.5], z [-1, 2]) through a window
/// in x = 0 (y [1, 2], z [0, 1], normal +x) and a skylight in y = 3 (x [2, 3], z [0, 1],
/// normal -y), exits on the openings.
fn room_escapes(n: usize, seed: u64) -> Vec<Escape> {
    let mut r = rng(seed);
    (0..n)
        .map(|i| {
            let o = Vec3::new(0.5 + 2.5 * r.next_f32(), 2.5 * r.next_f32(), -1.0 + 3.0 * r.next_f32());
            let q = if i % 3 == 0 {
                on_rect(&mut r, Vec3::new(2.0, 3.0, 0.0), Vec3::X, Vec3::Z)
            } else {
                on_rect(&mut r, Vec3::new(0.0, 1.0, 0.0), Vec3::Y, Vec3::Z)
            };
            Escape { origin: o, direction: (q - o).normalize(), weight: 1.0, throughput: 1.0, exit: Some(q) }
        })
        .collect()
}

/// Largest distance from a true corner to the nearest corner of `p`.
fn corner_error(p: &Portal, truth: [Vec3; 4]) -> f32 {
    truth.iter().map(|t| p.corners().iter().map(|c| (*c - *t).length()).fold(f32::INFINITY, f32::min)).fold(0.0, f32::max)
}

#[test]
fn finds_a_window_and_a_skylight() {
    let escapes = room_escapes(6000, 3);
    let placement = place_portals(&escapes, &PlacementOptions::new(AXES, 5.0));
    assert!(!placement.outdoors);
    assert_eq!(placement.portals.len(), 2, "{:?}", placement.portals);
    let window = [Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 2.0, 0.0), Vec3::new(0.0, 2.0, 1.0), Vec3::new(0.0, 1.0, 1.0)];
    let skylight = [Vec3::new(2.0, 3.0, 0.0), Vec3::new(3.0, 3.0, 0.0), Vec3::new(3.0, 3.0, 1.0), Vec3::new(2.0, 3.0, 1.0)];
    // The window carries two thirds of the escapes: first.
    let (w, s) = (placement.portals[0].portal, placement.portals[1].portal);
    assert!(corner_error(&w, window) < 0.02, "window {:?}", w.corners());
    assert!(corner_error(&s, skylight) < 0.02, "skylight {:?}", s.corners());
    assert!(w.normal().dot(Vec3::X) > 0.9999 && s.normal().dot(Vec3::NEG_Y) > 0.9999);
    // Every escape crosses one of them.
    let coverage = Coverage::measure(&escapes, &[w, s]);
    assert!(coverage.uncovered_share() < 2e-3, "uncovered {}", coverage.uncovered_share());
}

/// A window in a wall 0.3 thick (inner face x = 0, outer face x = -0.3, y [1, 2], z [0, 1])
/// whose reveal also sends light out: the portal goes to the outer face, where it covers
/// the reveal's escapes too; at the inner face it would miss them.
#[test]
fn origins_in_a_reveal_push_the_portal_to_the_outer_face() {
    let mut r = rng(4);
    let inside = |p: Vec3| (1.0..=2.0).contains(&p.y) && (0.0..=1.0).contains(&p.z);
    let mut escapes = Vec::new();
    while escapes.len() < 6000 {
        let o = if escapes.len() % 5 == 0 {
            // On the reveal's floor (y = 1, x in (-0.3, 0)).
            Vec3::new(-0.3 * r.next_f32(), 1.0, r.next_f32())
        } else {
            Vec3::new(0.5 + 2.5 * r.next_f32(), 2.5 * r.next_f32(), -1.0 + 3.0 * r.next_f32())
        };
        let q = on_rect(&mut r, Vec3::new(-0.3, 1.0, 0.0), Vec3::Y, Vec3::Z);
        let d = (q - o).normalize();
        // Through the tube: it must also cross the inner face inside the opening.
        if o.x > 0.0 && !inside(o + d * (o.x / -d.x)) {
            continue;
        }
        escapes.push(Escape { origin: o, direction: d, weight: 1.0, throughput: 1.0, exit: Some(q) });
    }
    let placement = place_portals(&escapes, &PlacementOptions::new(AXES, 5.0));
    assert_eq!(placement.portals.len(), 1, "{:?}", placement.portals);
    let p = placement.portals[0].portal;
    let outer = [Vec3::new(-0.3, 1.0, 0.0), Vec3::new(-0.3, 2.0, 0.0), Vec3::new(-0.3, 2.0, 1.0), Vec3::new(-0.3, 1.0, 1.0)];
    assert!(corner_error(&p, outer) < 0.03, "portal {:?}", p.corners());
    let coverage = Coverage::measure(&escapes, &[p]);
    assert!(coverage.uncovered_share() < 3e-3, "uncovered {}", coverage.uncovered_share());
    // The inner-face portal leaves the reveal's fifth out.
    let inner = Portal::from_corners([Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 2.0, 0.0), Vec3::new(0.0, 2.0, 1.0), Vec3::new(0.0, 1.0, 1.0)]).unwrap();
    let share = Coverage::measure(&escapes, &[inner]).uncovered_share();
    assert!((share - 0.2).abs() < 0.01, "inner face leaves {share}");
}

#[test]
fn outdoors_no_portals() {
    let escapes: Vec<Escape> = room_escapes(1000, 5).into_iter().map(|e| Escape { exit: None, ..e }).collect();
    let placement = place_portals(&escapes, &PlacementOptions::new(AXES, 5.0));
    assert!(placement.outdoors && placement.portals.is_empty() && placement.enclosed_share == 0.0);
}

#[test]
fn coverage_shares_by_weight_and_nearest_portal() {
    let a = Portal::from_corners([Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 1.0, 1.0), Vec3::new(0.0, 0.0, 1.0)]).unwrap();
    // b behind a along -x (parallel, further out): rays through both count for a.
    let b = Portal::from_corners([Vec3::new(-1.0, 0.0, 0.0), Vec3::new(-1.0, 1.0, 0.0), Vec3::new(-1.0, 1.0, 1.0), Vec3::new(-1.0, 0.0, 1.0)]).unwrap();
    let e = |o: Vec3, d: Vec3, w: f64| Escape { origin: o, direction: d.normalize(), weight: w, throughput: 1.0, exit: None };
    let escapes = [
        e(Vec3::new(1.0, 0.5, 0.5), Vec3::NEG_X, 2.0),  // through a, then b
        e(Vec3::new(-0.5, 0.5, 0.5), Vec3::NEG_X, 1.0), // beyond a: through b only
        e(Vec3::new(1.0, 0.5, 0.5), Vec3::X, 1.0),      // away from both
        e(Vec3::new(1.0, 5.0, 0.5), Vec3::NEG_X, 0.0),  // no weight: not counted
    ];
    let c = Coverage::measure(&escapes, &[a, b]);
    assert_eq!(c.total, 4.0);
    assert_eq!(c.through, vec![2.0, 1.0]);
    assert_eq!(c.uncovered, 1.0);
    assert_eq!((c.share(0), c.share(1), c.uncovered_share()), (0.5, 0.25, 0.25));
}
