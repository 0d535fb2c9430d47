//! The scene loaders of skyport: each format parsed into a [`skyport::description::SceneDescription`],
//! the plain data the renderer builds its scene from (pbrt-v4's `parser.cpp` / `BasicScene`
//! split: parsing here, rendering in `skyport`).
//!
//! [`load_scene`] picks the loader by the file's extension: [`mitsuba`] (`.xml`, the 0.6
//! dialect of Bitterli's scenes and the 3.x dialect), [`pbrt`] (`.pbrt`, pbrt-v4), and the
//! plain meshes of [`mesh`] (`.obj`, `.ply`, `.gltf`, `.glb`), which it lights with `--env`.
//! Every problem with the input is a [`skyport::SceneError`] naming the file, the line where
//! known, and what is wrong. [`write`] writes portals back in the Mitsuba 3 and pbrt-v4 syntax.
#![deny(missing_docs)]

pub mod load;
pub mod mesh;
pub mod mitsuba;
pub mod pbrt;
pub mod write;

pub use load::{dome_from_env, load_scene, CameraSpec, EnvSpec, SceneLoadOptions, SpecError};
