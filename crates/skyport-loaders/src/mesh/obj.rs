//! Wavefront OBJ meshes (through `tobj`): triangulated, one index per vertex, all objects and
//! groups of the file merged into one mesh (as Mitsuba's `obj` shape does; `usemtl` and
//! `mtllib` are ignored). Errors name the file and, where it can be found, the line.

use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

use glam::{Vec2, Vec3};

use skyport::SceneError;

/// A triangle mesh as read from a file, in the file's own coordinates.
#[derive(Clone, Debug, Default)]
pub struct TriangleMesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Per-vertex normals (as stored, not normalised), when every vertex has one.
    pub normals: Option<Vec<Vec3>>,
    /// Per-vertex texture coordinates (OBJ convention: v = 0 at the image bottom), when every
    /// vertex has them.
    pub uvs: Option<Vec<Vec2>>,
    /// Triangles, counter-clockwise = front.
    pub indices: Vec<[u32; 3]>,
}

impl TriangleMesh {
    /// Checks the invariants loaders promise: at least one triangle, indices in range, all
    /// positions, normals and uvs finite. Errors name `path` (no line).
    pub fn validate(&self, path: &Path) -> Result<(), SceneError> {
        if self.indices.is_empty() {
            return Err(SceneError::new(path, None, "mesh has no triangles"));
        }
        let n = self.positions.len();
        if let Some((t, tri)) = self.indices.iter().enumerate().find(|(_, t)| t.iter().any(|&i| i as usize >= n)) {
            return Err(SceneError::new(
                path,
                None,
                format!("triangle {t} has vertex index out of range ({tri:?}, {n} vertices)"),
            ));
        }
        if let Some(i) = self.positions.iter().position(|p| !p.is_finite()) {
            return Err(SceneError::new(path, None, format!("vertex {i} position is not finite ({})", self.positions[i])));
        }
        if let Some(normals) = &self.normals {
            if normals.len() != n {
                return Err(SceneError::new(path, None, "normal count differs from vertex count"));
            }
            if let Some(i) = normals.iter().position(|p| !p.is_finite()) {
                return Err(SceneError::new(path, None, format!("vertex {i} normal is not finite ({})", normals[i])));
            }
        }
        if let Some(uvs) = &self.uvs {
            if uvs.len() != n {
                return Err(SceneError::new(path, None, "texture coordinate count differs from vertex count"));
            }
            if let Some(i) = uvs.iter().position(|p| !p.is_finite()) {
                return Err(SceneError::new(path, None, format!("vertex {i} uv is not finite ({})", uvs[i])));
            }
        }
        Ok(())
    }
}

/// A `BufRead` adapter that counts the lines consumed, so that a parse error can be located.
struct LineCounter<R> {
    inner: R,
    newlines: u64,
    partial: bool,
}

impl<R: Read> Read for LineCounter<BufReader<R>> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.count(&buf[..n]);
        Ok(n)
    }
}

impl<R: Read> BufRead for LineCounter<BufReader<R>> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        self.inner.fill_buf()
    }
    fn consume(&mut self, amt: usize) {
        let counted = {
            let buf = self.inner.buffer();
            let amt = amt.min(buf.len());
            let nl = buf[..amt].iter().filter(|&&b| b == b'\n').count() as u64;
            let partial = amt > 0 && buf[amt - 1] != b'\n';
            (nl, partial, amt > 0)
        };
        self.newlines += counted.0;
        if counted.2 {
            self.partial = counted.1;
        }
        self.inner.consume(amt);
    }
}

impl<R> LineCounter<R> {
    fn count(&mut self, bytes: &[u8]) {
        self.newlines += bytes.iter().filter(|&&b| b == b'\n').count() as u64;
        if let Some(&last) = bytes.last() {
            self.partial = last != b'\n';
        }
    }
    /// The 1-based number of the line read last.
    fn last_line(&self) -> u32 {
        (self.newlines + u64::from(self.partial)).max(1) as u32
    }
}

/// Loads an OBJ file: every face triangulated (fans), one index per vertex.
pub fn load_obj(path: &Path) -> Result<TriangleMesh, SceneError> {
    let file = File::open(path).map_err(|e| SceneError::new(path, None, format!("cannot open mesh: {e}")))?;
    let mut reader = LineCounter { inner: BufReader::with_capacity(1 << 16, file), newlines: 0, partial: false };
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ignore_points: true, ignore_lines: true };
    let result = tobj::load_obj_buf(&mut reader, &options, |_| Err(tobj::LoadError::GenericFailure));
    let (models, _materials) = match result {
        Ok(m) => m,
        Err(e) => return Err(obj_error(path, e, reader.last_line())),
    };

    let total_vertices: usize = models.iter().map(|m| m.mesh.positions.len() / 3).sum();
    let total_triangles: usize = models.iter().map(|m| m.mesh.indices.len() / 3).sum();
    let all_normals = models.iter().all(|m| m.mesh.normals.len() == m.mesh.positions.len());
    let all_uvs = models.iter().all(|m| m.mesh.texcoords.len() / 2 == m.mesh.positions.len() / 3);
    let mut mesh = TriangleMesh {
        positions: Vec::with_capacity(total_vertices),
        normals: all_normals.then(|| Vec::with_capacity(total_vertices)),
        uvs: all_uvs.then(|| Vec::with_capacity(total_vertices)),
        indices: Vec::with_capacity(total_triangles),
    };
    for model in &models {
        let m = &model.mesh;
        let base = mesh.positions.len() as u32;
        mesh.positions.extend(m.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])));
        if let Some(normals) = &mut mesh.normals {
            normals.extend(m.normals.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])));
        }
        if let Some(uvs) = &mut mesh.uvs {
            uvs.extend(m.texcoords.chunks_exact(2).map(|p| Vec2::new(p[0], p[1])));
        }
        mesh.indices.extend(m.indices.chunks_exact(3).map(|t| [t[0] + base, t[1] + base, t[2] + base]));
    }
    if mesh.indices.is_empty() {
        return Err(SceneError::new(path, None, "mesh has no triangles (no `f` lines: is this an OBJ file?)"));
    }
    if mesh.positions.iter().any(|p| !p.is_finite())
        || mesh.normals.as_ref().is_some_and(|n| n.iter().any(|p| !p.is_finite()))
        || mesh.uvs.as_ref().is_some_and(|n| n.iter().any(|p| !p.is_finite()))
    {
        let (line, what) = find_non_finite_line(path).unwrap_or((None, "value"));
        return Err(SceneError::new(path, line, format!("{what} is not a finite number (NaN or infinity)")));
    }
    mesh.validate(path)?;
    Ok(mesh)
}

fn obj_error(path: &Path, e: tobj::LoadError, line: u32) -> SceneError {
    use tobj::LoadError as E;
    match e {
        E::ReadError => SceneError::new(path, Some(line), "cannot read line (not a text OBJ file?)"),
        E::FaceVertexOutOfBounds | E::FaceTexCoordOutOfBounds | E::FaceNormalOutOfBounds | E::FaceColorOutOfBounds => {
            // tobj finds these at the end of an object; locate the face ourselves.
            let line = find_out_of_range_face(path);
            SceneError::new(path, line, format!("{e} (face refers to a vertex that does not exist)"))
        }
        E::OpenFileFailed => SceneError::new(path, None, "cannot open mesh"),
        E::GenericFailure => SceneError::new(path, Some(line), "OBJ parse error"),
        other => SceneError::new(path, Some(line), format!("OBJ parse error: {other}")),
    }
}

/// Error path only: the first `f` line whose index is out of range, counting elements as read.
fn find_out_of_range_face(path: &Path) -> Option<u32> {
    let reader = BufReader::new(File::open(path).ok()?);
    let (mut nv, mut nvt, mut nvn) = (0i64, 0i64, 0i64);
    for (i, line) in reader.lines().enumerate() {
        let line = line.ok()?;
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => nv += 1,
            Some("vt") => nvt += 1,
            Some("vn") => nvn += 1,
            Some("f") => {
                for w in words {
                    for (k, idx) in w.split('/').enumerate() {
                        if idx.is_empty() {
                            continue;
                        }
                        let Ok(idx) = idx.parse::<i64>() else { return Some(i as u32 + 1) };
                        let count = [nv, nvt, nvn][k.min(2)];
                        let ok = if idx > 0 { idx <= count } else { idx < 0 && -idx <= count };
                        if !ok {
                            return Some(i as u32 + 1);
                        }
                    }
                }
            }
            _ => {}
        }
    }
    None
}

/// Error path only: the first `v`/`vt`/`vn` line with a number that is not finite.
fn find_non_finite_line(path: &Path) -> Option<(Option<u32>, &'static str)> {
    let reader = BufReader::new(File::open(path).ok()?);
    for (i, line) in reader.lines().enumerate() {
        let line = line.ok()?;
        let mut words = line.split_whitespace();
        let what = match words.next() {
            Some("v") => "vertex position",
            Some("vt") => "texture coordinate",
            Some("vn") => "normal",
            _ => continue,
        };
        if words.any(|w| w.parse::<f32>().is_ok_and(|v| !v.is_finite())) {
            return Some((Some(i as u32 + 1), what));
        }
    }
    None
}
