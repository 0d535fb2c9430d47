//! Planar geometry of fitting a rectangle to weighted points: convex hull, the orientation of
//! the minimum-area enclosing rectangle (rotating calipers, Toussaint 1983), and boxes that
//! leave out a given weight of outliers.

use glam::{DVec2, Vec2};

/// A weighted point in a plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WeightedPoint {
    /// Position.
    pub p: DVec2,
    /// Weight (non-negative).
    pub w: f64,
}

/// A rectangle in a plane: centre, unit axes `axis_u` and `axis_v` (perpendicular), half sizes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rectangle2 {
    /// Centre.
    pub center: DVec2,
    /// Unit direction of the first side.
    pub axis_u: DVec2,
    /// Unit direction of the second side (perpendicular to `axis_u`).
    pub axis_v: DVec2,
    /// Half the side lengths along `axis_u` and `axis_v`.
    pub half: DVec2,
}

impl Rectangle2 {
    /// Area.
    pub fn area(&self) -> f64 {
        4.0 * self.half.x * self.half.y
    }

    /// Whether `p` lies inside (borders included, to a rounding error of 1e-9 of the size).
    pub fn contains(&self, p: DVec2) -> bool {
        let d = p - self.center;
        let slack = 1e-9 * (self.half.x + self.half.y + self.center.abs().max_element());
        d.dot(self.axis_u).abs() <= self.half.x + slack && d.dot(self.axis_v).abs() <= self.half.y + slack
    }
}

/// Cross product of `b - a` and `c - a` (positive: counter-clockwise turn).
fn turn(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

/// Convex hull of `points`, counter-clockwise, without collinear points (Andrew's monotone
/// chain).
pub fn convex_hull(points: &[DVec2]) -> Vec<DVec2> {
    let mut sorted: Vec<DVec2> = points.iter().copied().filter(|p| p.is_finite()).collect();
    sorted.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    sorted.dedup();
    if sorted.len() < 3 {
        return sorted;
    }
    let mut hull: Vec<DVec2> = Vec::with_capacity(2 * sorted.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> = if pass == 0 { Box::new(sorted.iter()) } else { Box::new(sorted.iter().rev()) };
        for &p in iter {
            while hull.len() >= start + 2 && turn(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0 {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// The unit direction of one side of the minimum-area rectangle enclosing `points`: one of
/// its sides lies on an edge of the convex hull (Freeman and Shapira 1975), so every hull
/// edge is tried. `None` for fewer than two distinct points.
pub fn min_area_orientation(points: &[DVec2]) -> Option<DVec2> {
    let hull = convex_hull(points);
    if hull.len() < 2 {
        return None;
    }
    let mut best: Option<(f64, DVec2)> = None;
    for i in 0..hull.len() {
        let edge = hull[(i + 1) % hull.len()] - hull[i];
        let Some(u) = edge.try_normalize() else { continue };
        let v = u.perp();
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for &p in &hull {
            let q = DVec2::new(p.dot(u), p.dot(v));
            lo = lo.min(q);
            hi = hi.max(q);
        }
        let area = (hi - lo).x * (hi - lo).y;
        if best.is_none_or(|(a, _)| area < a) {
            best = Some((area, u));
        }
    }
    best.map(|(_, u)| u)
}

/// Of `values` with weights, the smallest value whose cumulative weight from below reaches
/// `fraction` of the total (`values` sorted in place by value).
pub fn weighted_quantile(values: &mut [(f64, f64)], fraction: f64) -> Option<f64> {
    values.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = values.iter().map(|v| v.1).sum();
    if values.is_empty() || !(total > 0.0) {
        return None;
    }
    let target = fraction.clamp(0.0, 1.0) * total;
    let mut sum = 0.0;
    for &(value, w) in values.iter() {
        sum += w;
        if sum >= target {
            return Some(value);
        }
    }
    values.last().map(|v| v.0)
}

/// The rectangle with sides along `axis_u` and its perpendicular that holds all of `points`
/// but at most `trim` of their weight beyond each of its four sides (outliers such as rays
/// that cross the plane at grazing angles; at most a quarter of the weight per side).
pub fn trimmed_box(points: &[WeightedPoint], axis_u: DVec2, trim: f64) -> Option<Rectangle2> {
    let axis_v = axis_u.perp();
    let total: f64 = points.iter().map(|p| p.w).sum();
    if points.is_empty() || !(total > 0.0) {
        return None;
    }
    let trim = trim.clamp(0.0, 0.25 * total);
    // The smallest value with more than `trim` of the weight at or below it.
    let beyond = |values: &mut Vec<(f64, f64)>| -> Option<f64> {
        values.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut sum = 0.0;
        values.iter().find(|v| {
            sum += v.1;
            sum > trim
        }).map(|v| v.0)
    };
    let along = |axis: DVec2| -> Option<(f64, f64)> {
        let mut values: Vec<(f64, f64)> = points.iter().map(|p| (p.p.dot(axis), p.w)).collect();
        let lo = beyond(&mut values)?;
        let mut flipped: Vec<(f64, f64)> = values.iter().map(|&(x, w)| (-x, w)).collect();
        let hi = -beyond(&mut flipped)?;
        Some((lo, hi))
    };
    let (u0, u1) = along(axis_u)?;
    let (v0, v1) = along(axis_v)?;
    let center = axis_u * (0.5 * (u0 + u1)) + axis_v * (0.5 * (v0 + v1));
    Some(Rectangle2 { center, axis_u, axis_v, half: DVec2::new(0.5 * (u1 - u0), 0.5 * (v1 - v0)) })
}

/// The smallest of the trimmed boxes ([`trimmed_box`]) along `preferred` directions (e.g.
/// the axes of the building), or along the minimum-area orientation of the points where
/// that is smaller by more than [`ROTATION_GAIN`] (so that sampling noise does not tilt
/// a rectangle that the building's axes fit).
pub fn smallest_box(points: &[WeightedPoint], preferred: &[Vec2], trim: f64) -> Option<Rectangle2> {
    let positions: Vec<DVec2> = points.iter().filter(|p| p.w > 0.0).map(|p| p.p).collect();
    let smallest = |boxes: &mut dyn Iterator<Item = Rectangle2>| boxes.min_by(|a, b| a.area().total_cmp(&b.area()));
    let aligned = smallest(&mut preferred.iter().filter_map(|a| a.as_dvec2().try_normalize()).filter_map(|axis| trimmed_box(points, axis, trim)));
    let rotated = min_area_orientation(&positions).and_then(|axis| trimmed_box(points, axis, trim));
    match (aligned, rotated) {
        (Some(a), Some(r)) if r.area() < (1.0 - ROTATION_GAIN) * a.area() => Some(r),
        (Some(a), _) => Some(a),
        (None, r) => r,
    }
}

/// Relative area a rotated rectangle must save over one along the preferred directions.
pub const ROTATION_GAIN: f64 = 0.03;
