//! All triangles of a scene in one flat store, with the per-vertex attributes needed to shade
//! a hit (shading normals, texture coordinates) and the per-triangle material and emitter.

use glam::{Vec2, Vec3};

use crate::materials::MaterialId;
use crate::description::MeshDesc;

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

/// Largest vertex coordinate magnitude a triangle may have (1e8: 100 000 km in metres, 1000 km
/// in centimetres). Beyond it `f32` cannot hold unit-sized detail, and obvhs's quantised
/// CWBVH boxes lost triangles (found by fuzzing: slivers reaching 2.7e11 beside a 4 m room
/// made rays miss its walls); bounding-box arithmetic overflows near 1e19.
pub const MAX_COORDINATE: f32 = 1e8;

/// What [`TriangleSoup::push_mesh`] left out of a mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SkippedTriangles {
    /// Triangles with out-of-range indices or non-finite or out-of-range vertices: the
    /// mesh is damaged, worth a warning.
    pub invalid: usize,
    /// Triangles of zero area or repeating an earlier one: invisible, dropped silently.
    pub degenerate: usize,
}

/// `v` with its subnormal components set to 0.
fn flush_subnormals(v: Vec3) -> Vec3 {
    Vec3::from_array(v.to_array().map(|x| if x.is_subnormal() { 0.0 } else { x }))
}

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
    /// counted in the returned [`SkippedTriangles`]: triangles with out-of-range indices; with vertices that
    /// are non-finite or beyond [`MAX_COORDINATE`] (where bounding-box and intersection
    /// arithmetic would overflow); of zero area (no ray can hit them, no light leaves them);
    /// and exact repeats of an earlier triangle of the mesh (the same three positions). Many
    /// coincident triangles would otherwise make the BVH a chain deeper than its traversal
    /// stack.
    pub fn push_mesh(&mut self, mesh: &MeshDesc, emitter: u32) -> SkippedTriangles {
        let mut skipped = SkippedTriangles::default();
        let mut seen = std::collections::HashSet::new();
        let nv = mesh.positions.len();
        for tri in &mesh.indices {
            if tri.iter().any(|&i| i as usize >= nv) {
                skipped.invalid += 1;
                continue;
            }
            let [a, b, c] = tri.map(|i| i as usize);
            // Subnormal coordinates (below 1.2e-38) become 0: they carry no geometry, and
            // in a BVH's bounds arithmetic they made a node's box miss its triangle (found by
            // fuzzing: glTF indices read as positions).
            let p = [mesh.positions[a], mesh.positions[b], mesh.positions[c]].map(flush_subnormals);
            if !p.iter().all(|v| v.is_finite() && v.abs().max_element() <= MAX_COORDINATE) {
                skipped.invalid += 1;
                continue;
            }
            // The positions' bits, rotated to start at the smallest, identify the triangle
            // (the same winding); `+ 0.0` makes -0.0 and 0.0 one value.
            let bits = p.map(|v| (v + Vec3::ZERO).to_array().map(f32::to_bits));
            let first = (0..3).min_by_key(|&k| bits[k]).unwrap_or(0);
            let key = [bits[first], bits[(first + 1) % 3], bits[(first + 2) % 3]];
            if (p[1] - p[0]).cross(p[2] - p[0]) == Vec3::ZERO || !seen.insert(key) {
                skipped.degenerate += 1;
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
