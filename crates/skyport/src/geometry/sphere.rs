//! Analytic spheres.

use glam::{Vec2, Vec3};

use crate::materials::MaterialId;

/// The differential geometry of a point on a [`Sphere`].
#[derive(Clone, Copy, Debug)]
pub struct SphereSurface {
    /// Unit normal (outwards, or inwards when flipped).
    pub n: Vec3,
    /// Texture coordinates.
    pub uv: Vec2,
    /// ∂p/∂u (zero at the poles).
    pub dp_du: Vec3,
    /// ∂p/∂v.
    pub dp_dv: Vec3,
}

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

    /// The differential geometry at a point on the sphere, with Mitsuba 3's parameterisation
    /// (`sphere.cpp`): `u = φ / 2π` with `φ = atan2(y, x)` in [0, 2π), Mitsuba's
    /// `v = θ / π` from the +z pole, stored as `1 - θ / π` in our bottom-up convention (so the
    /// +z pole maps to the top row of an image, as in Mitsuba and pbrt-v4).
    pub fn surface(&self, p: Vec3) -> SphereSurface {
        use std::f32::consts::{FRAC_1_PI, PI, TAU};
        let d = ((p - self.center) / self.radius).normalize_or(Vec3::Z);
        let uv = Vec2::new(
            (d.y.atan2(d.x) * FRAC_1_PI * 0.5).rem_euclid(1.0),
            1.0 - d.z.clamp(-1.0, 1.0).acos() * FRAC_1_PI,
        );
        // ∂p/∂u = 2π r (-y, x, 0); ∂p/∂θ = r (z cos φ, z sin φ, -sin θ), ∂θ/∂v = -π here.
        let dp_du = Vec3::new(-d.y, d.x, 0.0) * (TAU * self.radius);
        let sin_theta = (d.x * d.x + d.y * d.y).sqrt();
        let (cos_phi, sin_phi) = if sin_theta > 0.0 { (d.x / sin_theta, d.y / sin_theta) } else { (1.0, 0.0) };
        let dp_dv = Vec3::new(d.z * cos_phi, d.z * sin_phi, -sin_theta) * (-PI * self.radius);
        SphereSurface { n: if self.flip_normals { -d } else { d }, uv, dp_du, dp_dv }
    }

    /// Surface area.
    pub fn area(&self) -> f32 {
        4.0 * std::f32::consts::PI * self.radius * self.radius
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tangent_follows_plus_u_as_in_mitsuba() {
        let s = Sphere { center: Vec3::new(1.0, 2.0, 3.0), radius: 2.0, flip_normals: false, material: 0, emitter: 0 };
        // Mitsuba 3.9.1's values at this point (printed by its Python API): uv (0.0406858,
        // 0.452073), dp_du (-3.14159, 12.0204, 0), dp_dv (0.91185, 0.238316, -6.2121).
        let d = Vec3::new(0.956_556, 0.25, 0.15);
        let g = s.surface(s.center + d * 2.0);
        assert!((g.uv - Vec2::new(0.040_685_8, 1.0 - 0.452_073)).length() < 1e-5, "{g:?}");
        assert!((g.dp_du - Vec3::new(-3.14159, 12.0204, 0.0)).length() < 1e-3, "{g:?}");
        assert!((g.dp_dv + Vec3::new(0.91185, 0.238_316, -6.2121)).length() < 1e-3, "{g:?}");
        // The tangent runs along +u (eastwards, about +z) at every point off the poles.
        for d in [Vec3::X, Vec3::Y, Vec3::new(-0.6, 0.0, 0.8), Vec3::new(0.3, -0.4, -0.866)] {
            let g = s.surface(s.center + d.normalize() * 2.0);
            let e = Vec3::Z.cross(d).normalize();
            assert!((g.dp_du.normalize() - e).length() < 1e-5, "{d}: {g:?}");
        }
        // At a pole dp_du vanishes (the shading frame falls back to the coordinate system).
        assert_eq!(s.surface(s.center + Vec3::Z * 2.0).dp_du, Vec3::ZERO);
    }
}
