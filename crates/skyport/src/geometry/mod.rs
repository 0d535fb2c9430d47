//! Geometry: rays, triangle meshes, analytic spheres, the acceleration structure and the
//! surface interaction a hit produces.

pub mod accel;
pub mod interaction;
pub mod mesh;
pub mod ray;
pub mod sphere;
pub mod triangle;

pub use accel::{Accel, AccelKind, TriangleHit};
pub use interaction::SurfaceInteraction;
pub use mesh::TriangleSoup;
pub use ray::Ray;
pub use sphere::Sphere;
