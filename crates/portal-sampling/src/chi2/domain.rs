//! Domains a chi-square test bins samples over, each mapped to a 2D coordinate rectangle.

use crate::frame::Frame;
use glam::{DVec3, Vec2, Vec3};
use std::f64::consts::PI;
use std::fmt::Debug;

/// Where a sampled point falls.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Location {
    /// Inside the binned region, at these coordinates.
    Inside([f64; 2]),
    /// A valid point outside the binned region of a partial domain (it counts into a
    /// separate cell).
    Outside,
    /// Not a point of the domain (NaN, a non-unit direction): the test fails.
    Invalid,
}

/// A sampling domain parametrised by a coordinate rectangle.
pub trait Domain {
    /// What a sampler returns.
    type Point: Copy + Debug;
    /// Coordinate ranges `[[x_min, x_max], [y_min, y_max]]` that are binned.
    fn bounds(&self) -> [[f64; 2]; 2];
    /// Coordinates of a sampled point.
    fn locate(&self, point: Self::Point) -> Location;
    /// Point at the given coordinates (inside the bounds).
    fn point(&self, coords: [f64; 2]) -> Self::Point;
    /// Measure of the domain per unit coordinate area at `coords`, so that
    /// `∫ pdf dμ = ∫ pdf(point(c)) · jacobian(c) dc`.
    fn jacobian(&self, coords: [f64; 2]) -> f64;
}

/// Directions ("unit length" to 1e-3) are rejected beyond this deviation.
const UNIT_TOLERANCE: f64 = 1e-3;

fn unit_direction(v: Vec3) -> Option<DVec3> {
    let v = v.as_dvec3();
    let length = v.length();
    (v.is_finite() && (length - 1.0).abs() <= UNIT_TOLERANCE).then(|| v / length)
}

/// All directions, binned in `(cos θ, φ)` (equal-area bins; θ from `+z`, φ from `+x`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SphereDomain;

impl Domain for SphereDomain {
    type Point = Vec3;

    fn bounds(&self) -> [[f64; 2]; 2] {
        [[-1.0, 1.0], [-PI, PI]]
    }

    fn locate(&self, point: Vec3) -> Location {
        match unit_direction(point) {
            Some(d) => Location::Inside([d.z.clamp(-1.0, 1.0), d.y.atan2(d.x)]),
            None => Location::Invalid,
        }
    }

    fn point(&self, [cos_theta, phi]: [f64; 2]) -> Vec3 {
        let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
        DVec3::new(sin_theta * phi.cos(), sin_theta * phi.sin(), cos_theta).as_vec3()
    }

    fn jacobian(&self, _coords: [f64; 2]) -> f64 {
        1.0
    }
}

/// Points of the unit square `[0, 1]^2` (points outside it are invalid).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SquareDomain;

impl Domain for SquareDomain {
    type Point = Vec2;

    fn bounds(&self) -> [[f64; 2]; 2] {
        [[0.0, 1.0], [0.0, 1.0]]
    }

    fn locate(&self, point: Vec2) -> Location {
        if (0.0..=1.0).contains(&point.x) && (0.0..=1.0).contains(&point.y) {
            Location::Inside([f64::from(point.x), f64::from(point.y)])
        } else {
            Location::Invalid
        }
    }

    fn point(&self, [x, y]: [f64; 2]) -> Vec2 {
        Vec2::new(x as f32, y as f32)
    }

    fn jacobian(&self, _coords: [f64; 2]) -> f64 {
        1.0
    }
}

/// Directions near an axis, binned on the tangent plane by gnomonic (central) projection:
/// direction `normalize(x·s + y·t + axis)` has coordinates `(x, y) ∈ [-e, e]^2`. Zooms in
/// on small sources such as distant portals; directions beyond the chart are `Outside`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GnomonicDomain {
    frame: Frame,
    half_extent: f64,
}

impl GnomonicDomain {
    /// Chart around the unit `axis` covering tangent coordinates `[-half_extent, half_extent]^2`
    /// (i.e. up to `atan(half_extent)` from the axis along `s` and `t`).
    pub fn new(axis: Vec3, half_extent: f32) -> Self {
        Self {
            frame: Frame::from_normal(axis.normalize_or(Vec3::Z)),
            half_extent: f64::from(half_extent.abs()),
        }
    }
}

impl Domain for GnomonicDomain {
    type Point = Vec3;

    fn bounds(&self) -> [[f64; 2]; 2] {
        let e = self.half_extent;
        [[-e, e], [-e, e]]
    }

    fn locate(&self, point: Vec3) -> Location {
        let Some(d) = unit_direction(point) else {
            return Location::Invalid;
        };
        let (s, t, n) = (
            self.frame.s.as_dvec3(),
            self.frame.t.as_dvec3(),
            self.frame.n.as_dvec3(),
        );
        let z = d.dot(n);
        if z <= 0.0 {
            return Location::Outside;
        }
        let (x, y) = (d.dot(s) / z, d.dot(t) / z);
        if x.abs() <= self.half_extent && y.abs() <= self.half_extent {
            Location::Inside([x, y])
        } else {
            Location::Outside
        }
    }

    fn point(&self, [x, y]: [f64; 2]) -> Vec3 {
        let local = DVec3::new(x, y, 1.0).normalize();
        self.frame.to_world(local.as_vec3())
    }

    fn jacobian(&self, [x, y]: [f64; 2]) -> f64 {
        (1.0 + x * x + y * y).powf(-1.5)
    }
}
