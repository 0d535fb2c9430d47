//! Shape plugins: `obj` and `ply` meshes (loaded later, in parallel), `rectangle` and `cube`
//! (generated), `sphere` (analytic); their BSDF and `area` emitter.

use std::path::PathBuf;

use glam::{Mat3, Mat4, Vec2, Vec3};

use super::values::Props;
use super::xml::Elem;
use super::Builder;
use skyport::materials::MaterialId;
use skyport::description::{MeshDesc, SphereDesc};
use crate::mesh::obj::{load_obj, TriangleMesh};
use crate::mesh::ply::load_ply;
use skyport::{Rgb, SceneError};

/// Where a mesh's triangles come from.
pub(super) enum MeshSource {
    Obj(PathBuf),
    Ply(PathBuf),
    Generated(TriangleMesh),
}

/// A mesh shape, ready to be loaded and transformed to world space.
pub(super) struct ShapeJob<'a> {
    pub elem: &'a Elem,
    pub name: String,
    pub source: MeshSource,
    pub to_world: Mat4,
    pub face_normals: bool,
    pub flip_normals: bool,
    pub flip_tex_coords: bool,
    pub material: MaterialId,
    pub emission: Option<Rgb>,
}

impl ShapeJob<'_> {
    /// Loads (if needed) and transforms the mesh. Runs on a rayon worker.
    pub(super) fn run(self) -> Result<MeshDesc, SceneError> {
        let mesh = match self.source {
            MeshSource::Obj(path) => load_obj(&path)?,
            MeshSource::Ply(path) => load_ply(&path)?,
            MeshSource::Generated(m) => m,
        };
        let TriangleMesh { positions, normals, uvs, mut indices } = mesh;
        let m = self.to_world;
        let positions: Vec<Vec3> = positions.iter().map(|&p| m.transform_point3(p)).collect();
        let normal_matrix = Mat3::from_mat4(m).inverse().transpose();
        let normals = if self.face_normals {
            None
        } else {
            normals.map(|n| {
                let sign = if self.flip_normals { -1.0 } else { 1.0 };
                n.iter().map(|&v| sign * (normal_matrix * v).normalize_or_zero()).collect::<Vec<_>>()
            })
        };
        // A zero normal cannot give a shading frame: fall back to face normals for the mesh.
        let normals = normals.filter(|n| n.iter().all(|v| v.length_squared() > 0.5));
        let uvs = if self.flip_tex_coords {
            uvs
        } else {
            uvs.map(|u| u.iter().map(|t| Vec2::new(t.x, 1.0 - t.y)).collect())
        };
        if self.flip_normals {
            for t in &mut indices {
                t.swap(1, 2);
            }
        }
        if positions.iter().any(|p| !p.is_finite()) {
            return Err(self.elem.err(format!("shape \"{}\": transformed positions are not finite", self.name)));
        }
        Ok(MeshDesc {
            name: self.name,
            positions,
            normals,
            uvs,
            indices,
            material: self.material,
            emission: self.emission,
        })
    }
}

/// A parsed shape element: a mesh to load or a sphere.
pub(super) enum Shape<'a> {
    Mesh(ShapeJob<'a>),
    Sphere(SphereDesc),
}

impl<'a> Builder<'a> {
    pub(super) fn shape(&mut self, e: &'a Elem) -> Result<Shape<'a>, SceneError> {
        let ty = e.req_attr("type")?;
        let p = Props::new(e, &self.ids, &mut self.warnings)?;

        // BSDF: at most one, inline or by reference.
        let bsdfs = p.objects("bsdf");
        let material = match bsdfs.as_slice() {
            [] => self.default_material(),
            [b] => self.material_id(b)?,
            _ => return Err(e.err(format!("{} has {} BSDFs; one expected", e.describe(), bsdfs.len()))),
        };
        // Area emitter.
        let mut emission = None;
        for em in p.objects("emitter") {
            let ety = em.req_attr("type")?;
            if ety != "area" {
                return Err(em.err(format!("emitter type \"{ety}\" cannot be attached to a shape (only area)")));
            }
            if emission.is_some() {
                return Err(em.err("a shape can carry only one area emitter"));
            }
            let ep = Props::new(em, &self.ids, &mut self.warnings)?;
            let radiance = ep
                .color("radiance")?
                .ok_or_else(|| em.err("<emitter type=\"area\"> is missing the \"radiance\" parameter"))?;
            if radiance.min_element() < 0.0 {
                return Err(em.err("area emitter radiance must not be negative"));
            }
            ep.finish(&mut self.warnings)?;
            emission = Some(radiance);
        }
        for tag in ["medium", "sensor", "shape"] {
            if let Some(m) = p.objects(tag).first() {
                return Err(m.err(format!("{} inside a shape is not supported", m.describe())));
            }
        }
        let (to_world, to_world_elem) = match p.transform("to_world")? {
            Some((m, el)) => (m, Some(el)),
            None => (Mat4::IDENTITY, None),
        };
        let flip_normals = p.bool_or("flip_normals", false)?;
        let name = e.attr("id").map(str::to_string);

        let shape = match ty {
            "obj" | "ply" => {
                let (filename, at) = p
                    .string("filename")?
                    .ok_or_else(|| e.err(format!("{} is missing the \"filename\" parameter", e.describe())))?;
                let path = self.resolve_file(at, filename, "mesh")?;
                let face_normals = p.bool_or("face_normals", false)?;
                let flip_tex_coords = p.bool_or("flip_tex_coords", true)?;
                p.ignore(&["collapse"]);
                let source = if ty == "obj" { MeshSource::Obj(path) } else { MeshSource::Ply(path) };
                self.check_invertible(to_world, to_world_elem.unwrap_or(e))?;
                Shape::Mesh(ShapeJob {
                    elem: e,
                    name: name.unwrap_or_else(|| filename.to_string()),
                    source,
                    to_world,
                    face_normals,
                    flip_normals,
                    flip_tex_coords,
                    material,
                    emission,
                })
            }
            "rectangle" | "cube" => {
                self.check_invertible(to_world, to_world_elem.unwrap_or(e))?;
                let mesh = if ty == "rectangle" { rectangle() } else { cube() };
                Shape::Mesh(ShapeJob {
                    elem: e,
                    name: name.unwrap_or_else(|| format!("{ty} (line {})", e.line)),
                    source: MeshSource::Generated(mesh),
                    to_world,
                    face_normals: false,
                    flip_normals,
                    flip_tex_coords: true,
                    material,
                    emission,
                })
            }
            "sphere" => {
                let center = p.vec3("center")?.unwrap_or(Vec3::ZERO);
                let radius = p.float_or("radius", 1.0)?;
                if radius <= 0.0 {
                    return Err(e.err("sphere radius must be positive"));
                }
                let lin = Mat3::from_mat4(to_world);
                let (c0, c1, c2) = (lin.x_axis, lin.y_axis, lin.z_axis);
                let s = c0.length();
                let tol = 1e-4 * s.max(1e-30);
                let uniform = s > 0.0
                    && (c1.length() - s).abs() <= tol
                    && (c2.length() - s).abs() <= tol
                    && c0.dot(c1).abs() <= tol * s
                    && c0.dot(c2).abs() <= tol * s
                    && c1.dot(c2).abs() <= tol * s;
                if !uniform {
                    return Err(to_world_elem.unwrap_or(e).err(
                        "sphere: to_world must be a rotation, translation and uniform scale (non-uniform scale or shear would make an ellipsoid)",
                    ));
                }
                Shape::Sphere(SphereDesc {
                    center: to_world.transform_point3(center),
                    radius: radius * s,
                    flip_normals,
                    material,
                    emission,
                })
            }
            "serialized" => {
                return Err(e.err("shape type \"serialized\" is unsupported (convert the mesh to OBJ or PLY)"))
            }
            other => {
                return Err(e.err(format!(
                    "unknown or unsupported shape type \"{other}\" (supported: obj, ply, rectangle, cube, sphere)"
                )))
            }
        };
        p.finish(&mut self.warnings)?;
        Ok(shape)
    }

    fn check_invertible(&self, m: Mat4, at: &Elem) -> Result<(), SceneError> {
        let det = Mat3::from_mat4(m).determinant();
        let scale = Mat3::from_mat4(m).to_cols_array().iter().fold(0.0f32, |a, v| a.max(v.abs()));
        let invertible = det.is_finite() && det.abs() > 1e-12 * scale.powi(3);
        if scale == 0.0 || !invertible {
            return Err(at.err("to_world is singular (zero scale or degenerate matrix)"));
        }
        Ok(())
    }
}

/// Mitsuba's `rectangle`: [-1, 1]^2 in local XY, normal +Z, uv (0, 0) at (-1, -1) in Mitsuba's
/// convention (image top-left), i.e. v flipped for the OBJ convention used here.
fn rectangle() -> TriangleMesh {
    let positions = vec![Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 0.0), Vec3::new(-1.0, 1.0, 0.0)];
    let uvs = positions.iter().map(|p| Vec2::new(0.5 * p.x + 0.5, 0.5 - 0.5 * p.y)).collect();
    TriangleMesh { positions, normals: Some(vec![Vec3::Z; 4]), uvs: Some(uvs), indices: vec![[0, 1, 2], [0, 2, 3]] }
}

/// Mitsuba's `cube`: [-1, 1]^3, outward normals, 4 vertices per face.
fn cube() -> TriangleMesh {
    let (mut positions, mut normals, mut uvs, mut indices) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let n = Vec3::from_array(std::array::from_fn(|i| if i == axis { sign } else { 0.0 }));
            // Two tangents with t x b = n.
            let t = Vec3::from_array(std::array::from_fn(|i| if i == (axis + 1) % 3 { 1.0 } else { 0.0 }));
            let b = n.cross(t);
            let base = positions.len() as u32;
            for (u, v) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                positions.push(n + u * t + v * b);
                normals.push(n);
                uvs.push(Vec2::new(0.5 * u + 0.5, 0.5 * v + 0.5));
            }
            indices.push([base, base + 1, base + 2]);
            indices.push([base, base + 2, base + 3]);
        }
    }
    TriangleMesh { positions, normals: Some(normals), uvs: Some(uvs), indices }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_faces_point_outwards() {
        let c = cube();
        assert_eq!(c.indices.len(), 12);
        for t in &c.indices {
            let [a, b, d] = t.map(|i| c.positions[i as usize]);
            let n = (b - a).cross(d - a);
            let centroid = (a + b + d) / 3.0;
            assert!(n.dot(centroid) > 0.0);
            assert!((c.normals.as_ref().unwrap()[t[0] as usize] - n.normalize()).length() < 1e-6);
        }
    }

    #[test]
    fn rectangle_faces_plus_z() {
        let r = rectangle();
        for t in &r.indices {
            let [a, b, d] = t.map(|i| r.positions[i as usize]);
            assert!((b - a).cross(d - a).z > 0.0);
        }
    }
}
