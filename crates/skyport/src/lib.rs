//! skyport: a physically based path tracer for interiors lit by an environment ("dome") light
//! that reaches the inside through openings.
//!
//! The crate follows pbrt-v4's split of concepts, one module each: [`camera`], [`geometry`]
//! (meshes, spheres, the acceleration structure), [`materials`] (textures and BSDFs), [`lights`]
//! (dome and area lights), [`sampler`], [`integrator`], [`film`], and [`scene`] (the renderable
//! scene and the loaders that build it). [`render`] drives the integrator over the film with
//! rayon; [`compare`] measures images against each other; [`demo`] builds the built-in scene.
#![deny(missing_docs)]

pub mod camera;
pub mod compare;
pub mod cpu_time;
pub mod demo;
pub mod diagnostics;
pub mod experiment;
pub mod film;
pub mod geometry;
pub mod image_io;
pub mod integrator;
pub mod lights;
pub mod materials;
pub mod render;
pub mod sampler;
pub mod scene;
pub mod spectrum;

pub use diagnostics::{Diagnostic, SceneError};
pub use glam;
pub use spectrum::Rgb;
