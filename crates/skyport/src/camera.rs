//! The perspective pinhole camera, with Mitsuba's conventions.

use glam::{Mat4, Vec2, Vec3};

use crate::geometry::Ray;
use crate::description::{CameraDesc, FilmDesc, FovAxis};

/// Why a camera cannot be built from its description.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CameraError {
    /// The field of view is not strictly between 0 and 180 degrees.
    #[error("field of view {0} degrees is outside (0, 180)")]
    FieldOfView(f32),
    /// The camera-to-world transform cannot be inverted or has non-finite entries.
    #[error("camera transform is singular or not finite")]
    Transform,
}

/// The numbers [`Camera::generate_ray`] works from, for a renderer that generates the same
/// rays elsewhere (a GPU): the ray through film position `(x, y)` (pixels) has direction
/// `to_world * ((1 - 2x / w) tan_half.x, (1 - 2y / h) tan_half.y, 1)`, normalised, from
/// `to_world`'s origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pinhole {
    /// Camera to world.
    pub to_world: Mat4,
    /// Tangents of the half fields of view along x and y.
    pub tan_half: Vec2,
    /// Film width and height in pixels (`w`, `h`).
    pub film_size: Vec2,
}

/// A pinhole camera generating primary rays for continuous positions on the full image.
#[derive(Clone, Debug)]
pub struct Camera {
    to_world: Mat4,
    origin: Vec3,
    tan_half_x: f32,
    tan_half_y: f32,
    width: f32,
    height: f32,
}

impl Camera {
    /// Builds the camera for a film of the given size. Mitsuba's camera space: looking along
    /// +Z, +Y up, +X to the image's left (so that `lookat` gives the expected image).
    pub fn new(desc: &CameraDesc, film: &FilmDesc) -> Result<Camera, CameraError> {
        if !(desc.fov_degrees > 0.0 && desc.fov_degrees < 180.0) {
            return Err(CameraError::FieldOfView(desc.fov_degrees));
        }
        if !desc.to_world.is_finite() || desc.to_world.determinant().abs() < 1e-20 {
            return Err(CameraError::Transform);
        }
        let (w, h) = (film.width as f32, film.height as f32);
        let tan = (desc.fov_degrees.to_radians() * 0.5).tan();
        let axis = match desc.fov_axis {
            FovAxis::Smaller => if w <= h { FovAxis::X } else { FovAxis::Y },
            FovAxis::Larger => if w >= h { FovAxis::X } else { FovAxis::Y },
            a => a,
        };
        let (tan_half_x, tan_half_y) = match axis {
            FovAxis::X => (tan, tan * h / w),
            FovAxis::Y => (tan * w / h, tan),
            _ => {
                let diag = (w * w + h * h).sqrt();
                (tan * w / diag, tan * h / diag)
            }
        };
        Ok(Camera {
            to_world: desc.to_world,
            origin: desc.to_world.transform_point3(Vec3::ZERO),
            tan_half_x,
            tan_half_y,
            width: w,
            height: h,
        })
    }

    /// The primary ray through `pixel_pos`, in pixels of the full image (x right, y down).
    #[inline]
    pub fn generate_ray(&self, pixel_pos: Vec2) -> Ray {
        let sx = pixel_pos.x / self.width;
        let sy = pixel_pos.y / self.height;
        let local = Vec3::new((1.0 - 2.0 * sx) * self.tan_half_x, (1.0 - 2.0 * sy) * self.tan_half_y, 1.0);
        let d = self.to_world.transform_vector3(local).normalize();
        Ray::new(self.origin, d)
    }

    /// What [`generate_ray`](Self::generate_ray) computes rays from.
    pub fn pinhole(&self) -> Pinhole {
        Pinhole { to_world: self.to_world, tan_half: Vec2::new(self.tan_half_x, self.tan_half_y), film_size: Vec2::new(self.width, self.height) }
    }

    /// The camera's position.
    pub fn origin(&self) -> Vec3 {
        self.origin
    }
}
