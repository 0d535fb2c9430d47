//! What a ray hit: position, normals, texture coordinates, material and emitter.

use glam::{Vec2, Vec3};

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
    /// Texture coordinates.
    pub uv: Vec2,
    /// Material.
    pub material: MaterialId,
    /// Area light index or [`crate::geometry::mesh::NO_EMITTER`].
    pub emitter: u32,
}
