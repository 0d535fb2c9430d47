//! All triangles of a scene in one flat store, with the per-vertex attributes needed to shade
//! a hit (shading normals, texture coordinates) and the per-triangle material and emitter.

use glam::{Vec2, Vec3};
use portal_sampling::frame::Frame;

use crate::materials::MaterialId;
use crate::description::MeshDesc;

/// Texture coordinates of the vertices of a triangle whose mesh has none.
const DEFAULT_UVS: [Vec2; 3] = [Vec2::ZERO, Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0)];

/// Marks a triangle that belongs to no area light.
pub const NO_EMITTER: u32 = u32::MAX;

/// The scene's triangles, flattened from its meshes.
#[derive(Clone, Debug, Default)]
pub struct TriangleSoup {
    /// Vertex positions of each triangle.
    pub positions: Vec<[Vec3; 3]>,
    /// What shading a hit on each triangle reads (normals, texture coordinates, material),
    /// one cache line a triangle: a hit waits for one miss, not one per attribute array.
    shading: Vec<TriangleShading>,
    /// Area light of each triangle, or [`NO_EMITTER`] (read only where the triangle's
    /// shading record says it has one).
    emitters: Vec<u32>,
}

/// One triangle's shading attributes, in one 64-byte line.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct TriangleShading {
    /// Vertex normals (zero where the mesh has none).
    normals: [Vec3; 3],
    /// Vertex texture coordinates (zero where the mesh has none).
    uvs: [Vec2; 3],
    /// The material id in the low bits, [`HAS_NORMALS`], [`HAS_UVS`] and [`HAS_EMITTER`]
    /// in the top three.
    tag: u32,
}

const HAS_NORMALS: u32 = 1 << 31;
const HAS_UVS: u32 = 1 << 30;
const HAS_EMITTER: u32 = 1 << 29;
/// Material ids below this fit beside the flags of [`TriangleShading::tag`].
const MATERIAL_LIMIT: u32 = 1 << 29;

impl TriangleShading {
    #[inline(always)]
    fn normals(&self) -> Option<[Vec3; 3]> {
        (self.tag & HAS_NORMALS != 0).then_some(self.normals)
    }

    #[inline(always)]
    fn uvs(&self) -> Option<[Vec2; 3]> {
        (self.tag & HAS_UVS != 0).then_some(self.uvs)
    }

    /// Texture coordinates at barycentric weights `(b1, b2)` ([`TriangleSoup::uv`]).
    #[inline(always)]
    fn uv_at(&self, b1: f32, b2: f32) -> Vec2 {
        let [uv0, uv1, uv2] = self.uvs().unwrap_or(DEFAULT_UVS);
        uv0 * (1.0 - b1 - b2) + uv1 * b1 + uv2 * b2
    }

    #[inline(always)]
    fn material(&self) -> MaterialId {
        self.tag & (MATERIAL_LIMIT - 1)
    }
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
            let uv = mesh.uvs.as_ref().and_then(|uv| Some([*uv.get(a)?, *uv.get(b)?, *uv.get(c)?]));
            // Ids come from the scene's material list, which never holds 2^29 entries.
            assert!(mesh.material < MATERIAL_LIMIT, "material id {} beyond {MATERIAL_LIMIT}", mesh.material);
            let tag = mesh.material
                | if n.is_some() { HAS_NORMALS } else { 0 }
                | if uv.is_some() { HAS_UVS } else { 0 }
                | if emitter != NO_EMITTER { HAS_EMITTER } else { 0 };
            self.positions.push(p);
            self.shading.push(TriangleShading { normals: n.unwrap_or([Vec3::ZERO; 3]), uvs: uv.unwrap_or([Vec2::ZERO; 3]), tag });
            self.emitters.push(emitter);
        }
        skipped
    }

    /// Shading normals of triangle `i`'s vertices (`None` where its mesh has none).
    #[inline]
    pub fn normals(&self, i: usize) -> Option<[Vec3; 3]> {
        self.shading[i].normals()
    }

    /// Texture coordinates of triangle `i`'s vertices (`None` where its mesh has none).
    #[inline]
    pub fn uvs(&self, i: usize) -> Option<[Vec2; 3]> {
        self.shading[i].uvs()
    }

    /// Material of triangle `i`.
    #[inline]
    pub fn material(&self, i: usize) -> MaterialId {
        self.shading[i].material()
    }

    /// Materials of all triangles, in order.
    pub fn materials(&self) -> impl ExactSizeIterator<Item = MaterialId> + '_ {
        (0..self.len()).map(|i| self.material(i))
    }

    /// Area light of triangle `i`, or [`NO_EMITTER`].
    #[inline]
    pub fn emitter(&self, i: usize) -> u32 {
        self.emitter_of(i, &self.shading[i])
    }

    /// [`emitter`](Self::emitter) of triangle `i` whose shading record `sh` is at hand.
    #[inline]
    fn emitter_of(&self, i: usize, sh: &TriangleShading) -> u32 {
        if sh.tag & HAS_EMITTER != 0 {
            self.emitters[i]
        } else {
            NO_EMITTER
        }
    }

    /// Texture coordinates at barycentric weights `(b1, b2)` of triangle `i`'s vertices 1
    /// and 2. Without UVs the vertices get (0, 0), (1, 0), (1, 1) (pbrt-v4's default).
    #[inline]
    pub fn uv(&self, i: usize, b1: f32, b2: f32) -> Vec2 {
        self.shading[i].uv_at(b1, b2)
    }

    /// What a hit at barycentric weights `(b1, b2)` on triangle `i` reads for shading, from
    /// its one shading record: the vertex normals, the texture coordinates there, the
    /// material and the area light.
    #[inline]
    pub fn hit_attributes(&self, i: usize, b1: f32, b2: f32) -> HitAttributes {
        let sh = &self.shading[i];
        HitAttributes { normals: sh.normals(), uvs: sh.uvs(), uv: sh.uv_at(b1, b2), material: sh.material(), emitter: self.emitter_of(i, sh) }
    }

    /// The position's partial derivatives `(dp_du, dp_dv)` on triangle `i` (constant over
    /// it), as Mitsuba 3's mesh computes them: from the vertex UVs by solving
    /// `[p1 - p0, p2 - p0] = [dp_du, dp_dv] [uv1 - uv0, uv2 - uv0]` (pbrt-v4, eq. 6.7); where
    /// the mesh has no UVs or they are degenerate (zero determinant), the orthonormal
    /// basis of the face normal (Mitsuba's `coordinate_system`).
    #[inline]
    pub fn partials(&self, i: usize) -> (Vec3, Vec3) {
        let [p0, p1, p2] = self.positions[i];
        partials([p0, p1, p2], self.uvs(i), (p1 - p0).cross(p2 - p0).normalize_or(Vec3::Z))
    }

    /// Surface area of triangle `i`.
    pub fn area(&self, i: usize) -> f32 {
        let [a, b, c] = self.positions[i];
        0.5 * (b - a).cross(c - a).length()
    }
}

/// [`TriangleSoup::hit_attributes`].
#[derive(Clone, Copy, Debug)]
pub struct HitAttributes {
    /// Vertex normals, if the mesh has them.
    pub normals: Option<[Vec3; 3]>,
    /// Vertex texture coordinates, if the mesh has them.
    pub uvs: Option<[Vec2; 3]>,
    /// Texture coordinates at the hit ([`TriangleSoup::uv`]).
    pub uv: Vec2,
    /// The triangle's material.
    pub material: MaterialId,
    /// The triangle's area light, or [`NO_EMITTER`].
    pub emitter: u32,
}

/// [`TriangleSoup::partials`] of a triangle with vertices `p` and texture coordinates
/// `uvs`, given its unit face normal (by its winding), which a hit has already computed.
#[inline]
pub fn partials([p0, p1, p2]: [Vec3; 3], uvs: Option<[Vec2; 3]>, face_normal: Vec3) -> (Vec3, Vec3) {
    let (dp0, dp1) = (p1 - p0, p2 - p0);
    if let Some([uv0, uv1, uv2]) = uvs {
        let (duv0, duv1) = (uv1 - uv0, uv2 - uv0);
        let det = duv0.x * duv1.y - duv0.y * duv1.x;
        if det != 0.0 {
            let inv = 1.0 / det;
            let dp_du = (dp0 * duv1.y - dp1 * duv0.y) * inv;
            let dp_dv = (dp1 * duv0.x - dp0 * duv1.x) * inv;
            if dp_du.is_finite() && dp_dv.is_finite() {
                return (dp_du, dp_dv);
            }
        }
    }
    let f = Frame::from_normal(face_normal);
    (f.s, f.t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::SurfaceInteraction;

    fn soup(uvs: Option<Vec<Vec2>>) -> TriangleSoup {
        // A triangle in the plane x + z = 1 (tilted), UVs running along +x' and +y.
        let mesh = MeshDesc {
            name: "t".into(),
            positions: vec![Vec3::new(0.0, 0.0, 1.0), Vec3::new(2.0, 0.0, -1.0), Vec3::new(0.0, 3.0, 1.0)],
            normals: None,
            uvs,
            indices: vec![[0, 1, 2]],
            material: 0,
            emission: None,
        };
        let mut s = TriangleSoup::default();
        s.push_mesh(&mesh, NO_EMITTER);
        s
    }

    fn frame_at(s: &TriangleSoup) -> Frame {
        let [p0, p1, p2] = s.positions[0];
        let n = (p1 - p0).cross(p2 - p0).normalize();
        let (dp_du, dp_dv) = s.partials(0);
        let si = SurfaceInteraction { t: 1.0, p: p0, ng: n, ns: n, uv: s.uv(0, 0.2, 0.3), dp_du, dp_dv, material: 0, emitter: NO_EMITTER };
        si.shading_frame()
    }

    #[test]
    fn the_tangent_follows_plus_u() {
        // u grows from vertex 0 to vertex 1 (by 0.5), v from vertex 0 to vertex 2 (by 1.5).
        let s = soup(Some(vec![Vec2::new(0.1, 0.2), Vec2::new(0.6, 0.2), Vec2::new(0.1, 1.7)]));
        let (dp_du, dp_dv) = s.partials(0);
        assert!((dp_du - Vec3::new(4.0, 0.0, -4.0)).length() < 1e-5, "{dp_du}");
        assert!((dp_dv - Vec3::new(0.0, 2.0, 0.0)).length() < 1e-5, "{dp_dv}");
        let f = frame_at(&s);
        assert!((f.s - Vec3::new(1.0, 0.0, -1.0).normalize()).length() < 1e-6, "{f:?}");
        // Mirrored UVs (u decreasing along the edge) turn the tangent around.
        let s = soup(Some(vec![Vec2::new(0.6, 0.2), Vec2::new(0.1, 0.2), Vec2::new(0.6, 1.7)]));
        assert!((frame_at(&s).s + Vec3::new(1.0, 0.0, -1.0).normalize()).length() < 1e-6);
    }

    #[test]
    fn missing_or_degenerate_uvs_use_the_face_normals_coordinate_system() {
        let n = Vec3::new(1.0, 0.0, 1.0).normalize();
        let expected = Frame::from_normal(n);
        for uvs in [None, Some(vec![Vec2::ZERO; 3]), Some(vec![Vec2::ZERO, Vec2::X, Vec2::X * 2.0])] {
            let s = soup(uvs.clone());
            let f = frame_at(&s);
            assert!((f.s - expected.s).length() < 1e-6 && (f.t - expected.t).length() < 1e-6, "{uvs:?}: {f:?}");
        }
        // Without UVs the texture coordinates are pbrt's default.
        assert_eq!(soup(None).uv(0, 0.25, 0.5), Vec2::new(0.75, 0.5));
    }
}
