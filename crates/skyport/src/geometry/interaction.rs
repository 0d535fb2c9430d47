//! What a ray hit: position, normals, texture coordinates and their partial derivatives,
//! material and emitter; and the shading frame built from them.

use glam::{Vec2, Vec3};
use portal_sampling::frame::Frame;

use crate::materials::MaterialId;

/// A ray-surface hit, ready for shading.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceInteraction {
    /// Ray distance.
    pub t: f32,
    /// Hit position.
    pub p: Vec3,
    /// Unit geometric normal (front side = counter-clockwise winding, or outwards for spheres).
    pub ng: Vec3,
    /// Unit shading normal, on the same side as `ng`.
    pub ns: Vec3,
    /// Texture coordinates (v = 0 at the bottom row of an image, the OBJ convention).
    pub uv: Vec2,
    /// Partial derivative of the position along `u` (Mitsuba 3's `dp_du`; not normalised):
    /// the direction anisotropic BSDFs and normal maps take as their first tangent.
    pub dp_du: Vec3,
    /// Partial derivative of the position along `v` (Mitsuba's `dp_dv`, negated because our
    /// `v` runs the other way; not normalised).
    pub dp_dv: Vec3,
    /// Material.
    pub material: MaterialId,
    /// Area light index or [`crate::geometry::mesh::NO_EMITTER`].
    pub emitter: u32,
}

impl SurfaceInteraction {
    /// The shading frame as Mitsuba 3 builds it (`SurfaceInteraction::initialize_sh_frame`):
    /// `n` = the shading normal, `s` = `dp_du` made orthogonal to it (Gram–Schmidt),
    /// `t = n × s`; where `dp_du` is zero or parallel to `n`, the frame of
    /// [`Frame::from_normal`] (Mitsuba's `coordinate_system`, Duff et al. 2017).
    #[inline]
    pub fn shading_frame(&self) -> Frame {
        frame_from_tangent(self.ns, self.dp_du)
    }
}

/// Orthonormal right-handed frame with normal `n` (unit) and first tangent `tangent` made
/// orthogonal to `n` (Gram–Schmidt); [`Frame::from_normal`] where that is degenerate (zero,
/// non-finite, or parallel to `n` to within rounding).
#[inline]
pub fn frame_from_tangent(n: Vec3, tangent: Vec3) -> Frame {
    let s = tangent - n * n.dot(tangent);
    let len2 = s.length_squared();
    // Relative threshold: a tangent within float rounding of `n` has no usable direction.
    if len2 > 1e-10 * tangent.length_squared() && len2 > 0.0 && len2.is_finite() {
        let s = s * len2.sqrt().recip();
        Frame { s, t: n.cross(s), n }
    } else {
        Frame::from_normal(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn si(ns: Vec3, dp_du: Vec3) -> SurfaceInteraction {
        SurfaceInteraction { t: 1.0, p: Vec3::ZERO, ng: ns, ns, uv: Vec2::ZERO, dp_du, dp_dv: Vec3::ZERO, material: 0, emitter: 0 }
    }

    #[test]
    fn tangent_is_dp_du_made_orthogonal() {
        let n = Vec3::new(0.0, 0.6, 0.8);
        let f = si(n, Vec3::new(2.0, 1.0, 0.0)).shading_frame();
        // dp_du minus its normal part (0.6 * (0, 0.6, 0.8)), normalised.
        let expected = (Vec3::new(2.0, 1.0, 0.0) - n * 0.6).normalize();
        assert!((f.s - expected).length() < 1e-6, "{f:?}");
        assert!((f.s.cross(f.t) - n).length() < 1e-6 && f.s.dot(n).abs() < 1e-6);
    }

    #[test]
    fn degenerate_tangents_fall_back_to_the_coordinate_system() {
        let n = Vec3::new(0.0, 0.6, 0.8);
        for d in [Vec3::ZERO, n * 3.0, Vec3::NAN, Vec3::splat(f32::INFINITY)] {
            assert_eq!(si(n, d).shading_frame(), Frame::from_normal(n), "{d:?}");
        }
    }
}
