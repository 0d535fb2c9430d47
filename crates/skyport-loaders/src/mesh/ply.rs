//! Stanford PLY meshes (through `ply-rs-bw`), ASCII and binary: `vertex` elements with
//! `x y z`, optional `nx ny nz` and texture coordinates (`u v`, `s t`, `texture_u texture_v`
//! or `texture_s texture_t`), `face` elements with a `vertex_indices` (or `vertex_index`) list;
//! quads and polygons are split into fans. Errors name the file and, for syntax errors, the line.

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use glam::{Vec2, Vec3};
use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{DefaultElement, Encoding, Header, Property, PropertyType, ScalarType};

use super::obj::TriangleMesh;
use skyport::SceneError;

/// Loads a PLY file into a triangle mesh.
pub fn load_ply(path: &Path) -> Result<TriangleMesh, SceneError> {
    let file = File::open(path).map_err(|e| SceneError::new(path, None, format!("cannot open mesh: {e}")))?;
    let file_len = file.metadata().map_or(u64::MAX, |m| m.len());
    let mut reader = Reader::new(BufReader::with_capacity(1 << 16, file));
    let parser = Parser::<DefaultElement>::new();
    let parse_err = |e: ply_rs_bw::parser::ParseError| {
        let line = e.line().map(|l| l as u32);
        let msg = e.to_string();
        let msg = match msg.split_once(": ") {
            Some((head, rest)) if head.starts_with("Line ") => rest.to_string(),
            _ => msg,
        };
        SceneError::new(path, line, format!("PLY parse error: {msg}"))
    };
    let header = parser.read_header(&mut reader).map_err(parse_err)?;
    check_element_counts(path, &header, file_len)?;
    let payload = parser.read_payload(&mut reader, &header).map_err(parse_err)?;

    let err = |msg: String| SceneError::new(path, None, msg);
    let vertices = payload.get("vertex").ok_or_else(|| err("PLY file has no `vertex` element".into()))?;
    let faces = payload.get("face").ok_or_else(|| err("PLY file has no `face` element".into()))?;

    let scalar = |e: &DefaultElement, name: &str| e.get(name).and_then(Property::to_f32_lossy);
    let mut positions = Vec::with_capacity(vertices.len());
    for (i, v) in vertices.iter().enumerate() {
        match (scalar(v, "x"), scalar(v, "y"), scalar(v, "z")) {
            (Some(x), Some(y), Some(z)) => positions.push(Vec3::new(x, y, z)),
            _ => return Err(err(format!("vertex {i} lacks a numeric x, y or z property"))),
        }
    }
    let normals = vertices
        .iter()
        .map(|v| Some(Vec3::new(scalar(v, "nx")?, scalar(v, "ny")?, scalar(v, "nz")?)))
        .collect::<Option<Vec<_>>>();
    let uvs = [("u", "v"), ("s", "t"), ("texture_u", "texture_v"), ("texture_s", "texture_t")]
        .iter()
        .find(|(a, b)| vertices.first().is_some_and(|v| v.contains_key(*a) && v.contains_key(*b)))
        .and_then(|(a, b)| {
            vertices.iter().map(|v| Some(Vec2::new(scalar(v, a)?, scalar(v, b)?))).collect::<Option<Vec<_>>>()
        });

    let n = positions.len();
    let mut indices = Vec::with_capacity(faces.len());
    for (f, face) in faces.iter().enumerate() {
        let list = face
            .get("vertex_indices")
            .or_else(|| face.get("vertex_index"))
            .ok_or_else(|| err(format!("face {f} has no `vertex_indices` list")))?;
        let idx = list
            .to_u32_list()
            .ok_or_else(|| err(format!("face {f}: `vertex_indices` is not a list of non-negative integers")))?;
        if let Some(&bad) = idx.iter().find(|&&i| i as usize >= n) {
            return Err(err(format!("face {f}: vertex index {bad} out of range ({n} vertices)")));
        }
        for k in 1..idx.len().saturating_sub(1) {
            indices.push([idx[0], idx[k], idx[k + 1]]);
        }
    }
    let mesh = TriangleMesh { positions, normals, uvs, indices };
    mesh.validate(path)?;
    Ok(mesh)
}

/// Rejects a header whose element counts the file cannot hold: each entry takes at least
/// one byte per property in ASCII and its scalars' sizes in binary, and an element without
/// properties cannot have entries (found by fuzzing: a propertyless element of 2e15
/// entries made the parser loop for ever).
fn check_element_counts(path: &Path, header: &Header, file_len: u64) -> Result<(), SceneError> {
    let size = |t: &ScalarType| match t {
        ScalarType::Char | ScalarType::UChar => 1u64,
        ScalarType::Short | ScalarType::UShort => 2,
        ScalarType::Int | ScalarType::UInt | ScalarType::Float => 4,
        ScalarType::Double => 8,
    };
    for (name, element) in &header.elements {
        if element.count == 0 {
            continue;
        }
        if element.properties.is_empty() {
            return Err(SceneError::new(path, None, format!("PLY element `{name}` declares {} entries but no properties", element.count)));
        }
        let entry_bytes: u64 = element
            .properties
            .values()
            .map(|p| match (&header.encoding, &p.data_type) {
                (Encoding::Ascii, _) => 1,
                (_, PropertyType::Scalar(t)) => size(t),
                (_, PropertyType::List(count, _)) => size(count),
            })
            .sum();
        if (element.count as u64).saturating_mul(entry_bytes) > file_len {
            return Err(SceneError::new(
                path,
                None,
                format!("PLY element `{name}` declares {} entries, more than the file's {file_len} bytes can hold", element.count),
            ));
        }
    }
    Ok(())
}
