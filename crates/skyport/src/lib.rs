//! skyport: a physically based path tracer for interiors lit by an environment ("dome") light
//! that reaches the inside through openings.
//!
//! The crate follows pbrt-v4's split of concepts, one module each. At the bottom,
//! [`description`]: the scene as plain data, what the loaders (the `skyport-loaders` crate)
//! produce, depending only on maths, [`spectrum`] and [`materials`]. Then [`camera`],
//! [`geometry`] (meshes, spheres, the acceleration structure), [`lights`] (dome and area
//! lights), [`sampler`], [`film`], and [`scene`] (the renderable scene built from a
//! description); [`integrator`] (the path tracer, the dome techniques, its set-up from options
//! and a scene); [`render`] drives it over the film with rayon; [`experiment`] compares
//! strategies on top of that; [`compare`] measures images against each other; [`demo`] builds
//! the built-in scene.
#![deny(missing_docs)]

pub mod camera;
pub mod compare;
pub mod cpu_time;
pub mod demo;
pub mod description;
pub mod diagnostics;
pub mod experiment;
pub mod film;
pub mod geometry;
pub mod image_io;
pub mod integrator;
pub mod lights;
pub mod materials;
pub mod openings;
pub mod render;
pub mod sampler;
pub mod scene;
pub mod spectrum;

pub use diagnostics::{Diagnostic, SceneError};
pub use glam;
pub use spectrum::Rgb;
