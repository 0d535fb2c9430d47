//! All triangles of a scene in one flat store, with the per-vertex attributes needed to shade
//! a hit (shading normals, texture coordinates) and the per-triangle material and emitter.

use glam::{Vec2, Vec3};

use crate::materials::MaterialId;
use crate::scene::description::MeshDesc;

/// Marks a triangle that belongs to no area light.
pub const NO_EMITTER: u32 = u32::MAX;

/// The scene's triangles, flattened from its meshes.
#[derive(Clone, Debug, Default)]
pub struct TriangleSoup {
    /// Vertex positions of each triangle.
    pub positions: Vec<[Vec3; 3]>,
    /// Shading normals of each triangle's vertices (`None` where the mesh has none).
    pub normals: Vec<Option<[Vec3; 3]>>,
    /// Texture coordinates of each triangle's vertices (zero where the mesh has none).
    pub uvs: Vec<[Vec2; 3]>,
    /// Material of each triangle.
    pub materials: Vec<MaterialId>,
    /// Area light of each triangle, or [`NO_EMITTER`].
    pub emitters: Vec<u32>,
}

/// Largest vertex coordinate magnitude a triangle may have (1e15, a tenth of a light year in
/// metres): squared extents and cross products of edges stay far from `f32::MAX`.
pub const MAX_COORDINATE: f32 = 1e15;

impl TriangleSoup {
    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// True when there are no triangles.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Appends a mesh's triangles, tagged with `emitter` (or [`NO_EMITTER`]). Skipped, and
    /// counted in the returned number: triangles with out-of-range indices; with vertices that
    /// are non-finite or beyond [`MAX_COORDINATE`] (where bounding-box and intersection
    /// arithmetic would overflow); of zero area (no ray can hit them, no light leaves them);
    /// and exact repeats of an earlier triangle of the mesh (the same three positions). Many
    /// coincident triangles would otherwise make the BVH a chain deeper than its traversal
    /// stack.
    pub fn push_mesh(&mut self, mesh: &MeshDesc, emitter: u32) -> usize {
        let mut skipped = 0;
        let mut seen = std::collections::HashSet::new();
        let nv = mesh.positions.len();
        for tri in &mesh.indices {
            if tri.iter().any(|&i| i as usize >= nv) {
                skipped += 1;
                continue;
            }
            let [a, b, c] = tri.map(|i| i as usize);
            let p = [mesh.positions[a], mesh.positions[b], mesh.positions[c]];
            if !p.iter().all(|v| v.is_finite() && v.abs().max_element() <= MAX_COORDINATE) {
                skipped += 1;
                continue;
            }
            // The positions' bits, rotated to start at the smallest, identify the triangle
            // (the same winding); `+ 0.0` makes -0.0 and 0.0 one value.
            let bits = p.map(|v| (v + Vec3::ZERO).to_array().map(f32::to_bits));
            let first = (0..3).min_by_key(|&k| bits[k]).unwrap_or(0);
            let key = [bits[first], bits[(first + 1) % 3], bits[(first + 2) % 3]];
            if (p[1] - p[0]).cross(p[2] - p[0]) == Vec3::ZERO || !seen.insert(key) {
                skipped += 1;
                continue;
            }
            let n = mesh.normals.as_ref().and_then(|ns| {
                let n = [*ns.get(a)?, *ns.get(b)?, *ns.get(c)?];
                n.iter().all(|v| v.is_finite() && v.length_squared() > 0.0).then_some(n)
            });
            let uv = mesh
                .uvs
                .as_ref()
                .and_then(|uv| Some([*uv.get(a)?, *uv.get(b)?, *uv.get(c)?]))
                .unwrap_or([Vec2::ZERO, Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0)]);
            self.positions.push(p);
            self.normals.push(n);
            self.uvs.push(uv);
            self.materials.push(mesh.material);
            self.emitters.push(emitter);
        }
        skipped
    }

    /// Surface area of triangle `i`.
    pub fn area(&self, i: usize) -> f32 {
        let [a, b, c] = self.positions[i];
        0.5 * (b - a).cross(c - a).length()
    }
}
