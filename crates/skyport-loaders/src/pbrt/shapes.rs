//! pbrt-v4 shapes as triangle meshes in object space: `trianglemesh`, `bilinearmesh` (each
//! patch split in two triangles) and `disk` (tessellated); `plymesh` goes through
//! [`crate::mesh::ply::load_ply`] and `sphere` stays analytic (see the builder).

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

use super::params::{Loc, ParamList, ParamType};
use crate::mesh::obj::TriangleMesh;
use skyport::SceneError;

const POINT3: &[ParamType] = &[ParamType::Point3];
const NORMAL3: &[ParamType] = &[ParamType::Normal3];

/// Optional per-vertex normals and texture coordinates.
type VertexAttributes = (Option<Vec<Vec3>>, Option<Vec<Vec2>>);

/// Per-vertex `N` and `uv` of a mesh with `n` vertices, checked against the vertex count.
fn vertex_attributes(p: &ParamList, n: usize, what: &str) -> Result<VertexAttributes, SceneError> {
    let normals = match p.vec3s("N", NORMAL3)? {
        Some((v, l)) if v.len() != n => return Err(l.err(format!("{what}: \"N\" has {} normals for {n} vertices", v.len()))),
        Some((v, l)) if v.iter().any(|x| !x.is_finite()) => return Err(l.err(format!("{what}: \"N\" has a value that is not finite"))),
        other => other.map(|(v, _)| v),
    };
    let uvs = match p.vec2s("uv")? {
        Some((v, l)) if v.len() != n => return Err(l.err(format!("{what}: \"uv\" has {} coordinates for {n} vertices", v.len()))),
        other => other.map(|(v, _)| v),
    };
    p.ignore(&["S", "faceIndices", "emissionfilename"]);
    Ok((normals, uvs))
}

fn positions(p: &ParamList, at: &Loc, what: &str) -> Result<(Vec<Vec3>, Loc), SceneError> {
    let (pos, l) = p.vec3s("P", POINT3)?.ok_or_else(|| at.err(format!("{what} needs vertex positions \"point3 P\"")))?;
    if pos.iter().any(|v| !v.is_finite()) {
        return Err(l.err(format!("{what}: \"P\" has a value that is not finite")));
    }
    Ok((pos, l.clone()))
}

fn indices(p: &ParamList, n: usize, per: usize, what: &str, at: &Loc) -> Result<Vec<u32>, SceneError> {
    match p.ints("indices")? {
        Some((idx, l)) => {
            if idx.is_empty() || idx.len() % per != 0 {
                return Err(l.err(format!("{what}: {} indices is not a multiple of {per}", idx.len())));
            }
            if let Some(bad) = idx.iter().find(|&&i| i < 0 || i as usize >= n) {
                return Err(l.err(format!("{what}: index {bad} is out of range ({n} vertices)")));
            }
            Ok(idx.iter().map(|&i| i as u32).collect())
        }
        None if n == per => Ok((0..per as u32).collect()),
        None => Err(at.err(format!("{what} needs \"integer indices\" ({n} vertices)"))),
    }
}

/// `Shape "trianglemesh"`: `P`, `indices` (optional for a single triangle), `N`, `uv`.
pub fn triangle_mesh(p: &ParamList, at: &Loc) -> Result<TriangleMesh, SceneError> {
    let what = "trianglemesh";
    let (positions, _) = positions(p, at, what)?;
    let idx = indices(p, positions.len(), 3, what, at)?;
    let (normals, uvs) = vertex_attributes(p, positions.len(), what)?;
    Ok(TriangleMesh { positions, normals, uvs, indices: idx.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect() })
}

/// `Shape "bilinearmesh"`: patches `p00 p10 p01 p11` (pbrt-v4 book, section 6.6), each split
/// into the triangles (p00, p10, p11) and (p00, p11, p01), which keep the patch's normal
/// orientation (dp/du x dp/dv). Returns the mesh and whether some patch is not planar (then
/// the triangles only approximate it).
pub fn bilinear_mesh(p: &ParamList, at: &Loc) -> Result<(TriangleMesh, bool), SceneError> {
    let what = "bilinearmesh";
    let (positions, _) = positions(p, at, what)?;
    let idx = indices(p, positions.len(), 4, what, at)?;
    let (normals, uvs) = vertex_attributes(p, positions.len(), what)?;
    let mut tris = Vec::with_capacity(idx.len() / 2);
    let mut non_planar = false;
    for q in idx.chunks_exact(4) {
        let [a, b, c, d] = [q[0], q[1], q[2], q[3]];
        let [p00, p10, p01, p11] = [a, b, c, d].map(|i| positions[i as usize]);
        let n = (p10 - p00).cross(p01 - p00);
        let size = (p10 - p00).length().max((p01 - p00).length()).max((p11 - p00).length());
        if n.length() > 0.0 && (p11 - p00).dot(n.normalize()).abs() > 1e-4 * size {
            non_planar = true;
        }
        tris.push([a, b, d]);
        tris.push([a, d, c]);
    }
    Ok((TriangleMesh { positions, normals, uvs, indices: tris }, non_planar))
}

/// `Shape "disk"` (pbrt-v4 book, section 6.3): the annulus `innerradius <= r <= radius` at
/// z = `height`, normal +z, over `phimax` degrees, as a triangle fan of 8 to 256 segments
/// whose radii are enlarged by sqrt(dphi / sin dphi) so that the area is exact. uv as pbrt:
/// u = phi / phimax, v = (radius - r) / (radius - innerradius).
pub fn disk(p: &ParamList, at: &Loc) -> Result<TriangleMesh, SceneError> {
    let height = p.float_or("height", 0.0)?;
    let radius = p.float_or("radius", 1.0)?;
    let inner = p.float_or("innerradius", 0.0)?;
    let phi_max = p.float_or("phimax", 360.0)?.clamp(0.0, 360.0).to_radians();
    if !(radius > 0.0 && inner >= 0.0 && inner < radius && phi_max > 0.0) {
        return Err(at.err(format!("disk: radius {radius}, innerradius {inner}, phimax: need 0 <= innerradius < radius and phimax > 0")));
    }
    let segments = ((phi_max / (2.0 * PI) * 256.0).ceil() as u32).clamp(8, 256);
    let dphi = phi_max / segments as f32;
    let k = (dphi / dphi.sin()).sqrt();
    let (mut positions, mut uvs, mut indices) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..=segments {
        let phi = i as f32 * dphi;
        let (s, c) = phi.sin_cos();
        for (r, v) in [(radius, 0.0), (inner, 1.0)] {
            positions.push(Vec3::new(r * k * c, r * k * s, height));
            uvs.push(Vec2::new(phi / phi_max, v));
        }
    }
    for i in 0..segments {
        let (o0, i0, o1, i1) = (2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3);
        indices.push([o0, o1, i1]);
        if inner > 0.0 {
            indices.push([o0, i1, i0]);
        }
    }
    Ok(TriangleMesh { positions, normals: None, uvs: Some(uvs), indices })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pbrt::params::{Param, Values};
    use std::path::Path;
    use std::sync::Arc;

    fn loc() -> Loc {
        Loc { file: Arc::from(Path::new("t.pbrt")), line: 1 }
    }

    fn list(params: Vec<(ParamType, &str, Vec<f64>)>) -> ParamList {
        ParamList::new(params.into_iter().map(|(t, n, v)| Param::new(t, n.into(), Values::Num(v), loc())).collect())
    }

    fn area(m: &TriangleMesh) -> (f32, Vec3) {
        let mut a = 0.0;
        let mut n = Vec3::ZERO;
        for t in &m.indices {
            let [p0, p1, p2] = t.map(|i| m.positions[i as usize]);
            let c = (p1 - p0).cross(p2 - p0);
            a += 0.5 * c.length();
            n += c;
        }
        (a, n.normalize())
    }

    #[test]
    fn disk_area_and_normal() {
        let d = disk(&list(vec![(ParamType::Float, "radius", vec![2.0]), (ParamType::Float, "innerradius", vec![1.0])]), &loc()).unwrap();
        let (a, n) = area(&d);
        assert!((a - PI * 3.0).abs() < 1e-3 * a, "{a}");
        assert!((n - Vec3::Z).length() < 1e-5);
    }

    #[test]
    fn bilinear_patch_keeps_its_normal() {
        let p = list(vec![(ParamType::Point3, "P", vec![0., 0., 0., 1., 0., 0., 0., 1., 0., 1., 1., 0.])]);
        let (m, non_planar) = bilinear_mesh(&p, &loc()).unwrap();
        let (a, n) = area(&m);
        assert!(!non_planar && (a - 1.0).abs() < 1e-6 && (n - Vec3::Z).length() < 1e-6);
    }
}
