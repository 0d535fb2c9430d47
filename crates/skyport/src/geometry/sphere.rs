//! Analytic spheres.

use glam::{Vec2, Vec3};

use crate::materials::MaterialId;

/// A sphere; its normals point outwards unless flipped.
#[derive(Clone, Copy, Debug)]
pub struct Sphere {
    /// Centre.
    pub center: Vec3,
    /// Radius.
    pub radius: f32,
    /// Normals point inwards.
    pub flip_normals: bool,
    /// Material.
    pub material: MaterialId,
    /// Area light index or [`crate::geometry::mesh::NO_EMITTER`].
    pub emitter: u32,
}

impl Sphere {
    /// Nearest intersection distance in (t_min, t_max) of the ray `o + t d` (unit `d`).
    /// Uses the numerically stable form of the quadratic (pbrt-v4, section 6.2.2; Haines et
    /// al. 2019, "Precision Improvements for Ray/Sphere Intersection").
    #[inline]
    pub fn intersect(&self, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Option<f32> {
        let f = o - self.center;
        let b = -f.dot(d);
        let l = f + d * b; // closest approach
        let discr = self.radius * self.radius - l.length_squared();
        if discr < 0.0 {
            return None;
        }
        let sq = discr.sqrt();
        let q = b + b.signum() * sq;
        let c = f.length_squared() - self.radius * self.radius;
        let (mut t0, mut t1) = if q == 0.0 { (0.0, 0.0) } else { (c / q, q) };
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        if t0 > t_min && t0 < t_max {
            Some(t0)
        } else if t1 > t_min && t1 < t_max {
            Some(t1)
        } else {
            None
        }
    }

    /// Outward (or flipped) unit normal and spherical uv at a point on the sphere.
    pub fn normal_uv(&self, p: Vec3) -> (Vec3, Vec2) {
        let n = ((p - self.center) / self.radius).normalize_or_zero();
        let uv = Vec2::new(
            (n.y.atan2(n.x) * std::f32::consts::FRAC_1_PI * 0.5).rem_euclid(1.0),
            n.z.clamp(-1.0, 1.0).acos() * std::f32::consts::FRAC_1_PI,
        );
        (if self.flip_normals { -n } else { n }, uv)
    }

    /// Surface area.
    pub fn area(&self) -> f32 {
        4.0 * std::f32::consts::PI * self.radius * self.radius
    }
}
