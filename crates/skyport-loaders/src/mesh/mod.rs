//! Plain mesh formats: Wavefront OBJ, Stanford PLY and glTF 2.0.

pub mod gltf;
pub mod obj;
pub mod ply;
