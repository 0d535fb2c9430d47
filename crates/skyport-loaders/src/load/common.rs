//! Pieces the pbrt-v4, glTF and plain-mesh loaders share: reading every image a scene needs
//! once and in parallel, and moving a mesh into world space with pbrt's orientation rules.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use glam::{Mat3, Mat4, Vec2, Vec3};
use rayon::prelude::*;

use skyport::image_io::{read_image, ColorEncoding};
use skyport::materials::Bitmap;
use crate::mesh::obj::TriangleMesh;
use skyport::{Diagnostic, SceneError};

/// Index of a requested image in [`ImageRequests::load`]'s result.
pub(crate) type ImageId = usize;

/// The images a scene refers to, each (file, encoding) read once.
#[derive(Default)]
pub(crate) struct ImageRequests {
    list: Vec<(PathBuf, ColorEncoding, Diagnostic)>,
    index: HashMap<(PathBuf, ColorEncoding), ImageId>,
}

impl ImageRequests {
    /// Asks for `path` decoded with `encoding`; `origin` is where the scene names it (errors
    /// reading the image are reported there).
    pub(crate) fn request(&mut self, path: PathBuf, encoding: ColorEncoding, origin: Diagnostic) -> ImageId {
        let key = (std::fs::canonicalize(&path).unwrap_or(path), encoding);
        if let Some(&id) = self.index.get(&key) {
            return id;
        }
        self.list.push((key.0.clone(), encoding, origin));
        self.index.insert(key, self.list.len() - 1);
        self.list.len() - 1
    }

    /// Reads every requested image in parallel, in request order.
    pub(crate) fn load(self) -> Result<Vec<Arc<Bitmap>>, SceneError> {
        self.list
            .into_par_iter()
            .map(|(path, encoding, origin)| {
                read_image(&path, encoding).map(Arc::new).map_err(|e| {
                    let msg = if origin.file == e.path() { e.message_without_path() } else { e.to_string() };
                    SceneError::new(&origin.file, origin.line, msg)
                })
            })
            .collect()
    }
}

/// A mesh in world space.
pub(crate) struct WorldMesh {
    /// Positions.
    pub positions: Vec<Vec3>,
    /// Unit shading normals, if the mesh has usable ones.
    pub normals: Option<Vec<Vec3>>,
    /// Texture coordinates as the mesh had them (v = 0 at the image bottom).
    pub uvs: Option<Vec<Vec2>>,
    /// Triangles, counter-clockwise = front.
    pub indices: Vec<[u32; 3]>,
}

/// Moves `mesh` to world space by `m`: positions by `m`, normals by its inverse transpose
/// (negated when `reverse`), and the winding swapped when `reverse` differs from whether `m`
/// mirrors, so that the front side is the one pbrt-v4 gives (book, section 6.5.3: the normal
/// is flipped when `reverseOrientation ^ transformSwapsHandedness`). Errors (via `at`) when a
/// transformed position is not finite.
pub(crate) fn mesh_to_world(mesh: TriangleMesh, m: Mat4, reverse: bool, at: &dyn Fn(String) -> SceneError) -> Result<WorldMesh, SceneError> {
    let TriangleMesh { positions, normals, uvs, mut indices } = mesh;
    let positions: Vec<Vec3> = positions.iter().map(|&p| m.transform_point3(p)).collect();
    if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
        return Err(at(format!("vertex {i} is not finite after the transform")));
    }
    let linear = Mat3::from_mat4(m);
    let normal_matrix = linear.inverse().transpose();
    let sign = if reverse { -1.0 } else { 1.0 };
    let normals = normals
        .map(|n| n.iter().map(|&v| sign * (normal_matrix * v).normalize_or_zero()).collect::<Vec<_>>())
        // A zero normal cannot give a shading frame: use face normals for the whole mesh.
        .filter(|n| n.iter().all(|v| v.length_squared() > 0.5));
    if reverse != (linear.determinant() < 0.0) {
        for t in &mut indices {
            t.swap(1, 2);
        }
    }
    Ok(WorldMesh { positions, normals, uvs, indices })
}
