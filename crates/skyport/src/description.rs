//! The scene as loaders produce it: plain data in world space, before acceleration structures
//! and light distributions are built (see [`crate::scene::Scene::build`]).

use std::path::PathBuf;
use std::sync::Arc;

use glam::{Mat4, Vec2, Vec3};

use crate::materials::{Bitmap, Material, MaterialId};
use crate::sampler::SamplerKind;
use crate::{Diagnostic, Rgb};

/// Which image axis the camera's field of view spans (Mitsuba's `fov_axis`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FovAxis {
    /// Horizontal (Mitsuba's default).
    X,
    /// Vertical.
    Y,
    /// The image diagonal.
    Diagonal,
    /// The smaller of the two image extents.
    Smaller,
    /// The larger of the two image extents.
    Larger,
}

/// A perspective pinhole camera.
#[derive(Clone, Debug)]
pub struct CameraDesc {
    /// Camera to world, Mitsuba's convention: the camera looks along local +Z, local +Y is
    /// up in the image and local +X is the image's left.
    pub to_world: Mat4,
    /// Full field of view in degrees along `fov_axis`.
    pub fov_degrees: f32,
    /// The axis `fov_degrees` refers to.
    pub fov_axis: FovAxis,
}

/// The pixel reconstruction filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FilterDesc {
    /// One pixel wide box.
    Box,
    /// Gaussian of the given standard deviation in pixels (Mitsuba: 0.5), truncated at 4 sigma.
    Gaussian {
        /// Standard deviation in pixels.
        stddev: f32,
    },
}

/// A sub-rectangle of the full image to render (Mitsuba's `crop_*`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CropWindow {
    /// Left column of the crop in the full image.
    pub offset_x: u32,
    /// Top row of the crop in the full image.
    pub offset_y: u32,
    /// Crop width in pixels.
    pub width: u32,
    /// Crop height in pixels.
    pub height: u32,
}

/// The image to produce.
#[derive(Clone, Debug)]
pub struct FilmDesc {
    /// Full image width in pixels.
    pub width: u32,
    /// Full image height in pixels.
    pub height: u32,
    /// Optional crop window; the output then has the crop's size.
    pub crop: Option<CropWindow>,
    /// Reconstruction filter.
    pub filter: FilterDesc,
}

impl FilmDesc {
    /// The rendered region of the film, `(x0, y0, width, height)`: the crop window if there
    /// is one, else the whole image.
    pub fn region(&self) -> (u32, u32, u32, u32) {
        match self.crop {
            Some(c) => (c.offset_x, c.offset_y, c.width, c.height),
            None => (0, 0, self.width, self.height),
        }
    }
}

/// Path tracer settings (Mitsuba's `path` integrator).
#[derive(Clone, Copy, Debug)]
pub struct IntegratorDesc {
    /// Longest path in vertices, Mitsuba's meaning: 1 = emitters seen directly, 2 = direct
    /// lighting, -1 = unbounded.
    pub max_depth: i32,
    /// Depth from which Russian roulette starts (Mitsuba's `rr_depth`, default 5).
    pub rr_depth: u32,
    /// Emitters hit directly by camera rays are black (Mitsuba's `hide_emitters`).
    pub hide_emitters: bool,
}

impl Default for IntegratorDesc {
    fn default() -> Self {
        Self { max_depth: -1, rr_depth: 5, hide_emitters: false }
    }
}

/// A triangle mesh in world space.
#[derive(Clone, Debug, Default)]
pub struct MeshDesc {
    /// Name for messages (file name or id).
    pub name: String,
    /// Vertex positions, world space.
    pub positions: Vec<Vec3>,
    /// Per-vertex shading normals (world space, unit), if the mesh has them and
    /// `face_normals` was not requested.
    pub normals: Option<Vec<Vec3>>,
    /// Per-vertex texture coordinates (OBJ convention: v = 0 at the image bottom).
    pub uvs: Option<Vec<Vec2>>,
    /// Triangles as indices into the vertex arrays, counter-clockwise = front face.
    pub indices: Vec<[u32; 3]>,
    /// The material of every triangle.
    pub material: MaterialId,
    /// Radiance emitted from the front side when the shape carries an `area` emitter.
    pub emission: Option<Rgb>,
}

/// An analytic sphere.
#[derive(Clone, Debug)]
pub struct SphereDesc {
    /// Centre, world space.
    pub center: Vec3,
    /// Radius, world space.
    pub radius: f32,
    /// Normals point inwards (Mitsuba's `flip_normals`).
    pub flip_normals: bool,
    /// The material.
    pub material: MaterialId,
    /// Radiance emitted from the front side when the shape carries an `area` emitter.
    pub emission: Option<Rgb>,
}

/// The environment ("dome") light at infinity.
#[derive(Clone, Debug)]
pub enum DomeDesc {
    /// Uniform radiance from every direction (Mitsuba's `constant`).
    Constant {
        /// Radiance.
        radiance: Rgb,
    },
    /// A latitude-longitude image (Mitsuba's `envmap`).
    EnvMap {
        /// The image, linear RGB, row 0 = straight up.
        image: Arc<Bitmap>,
        /// Radiance multiplier.
        scale: f32,
        /// Map to world rotation (Mitsuba's `to_world`).
        to_world: Mat4,
        /// The file, for messages.
        source: PathBuf,
    },
}

/// A portal rectangle over an opening, as written in the scene.
#[derive(Clone, Debug)]
pub struct PortalDesc {
    /// Corners p0..p3, counter-clockwise seen from inside (normal into the room).
    pub corners: [Vec3; 4],
    /// Where it was defined, for messages.
    pub origin: Diagnostic,
}

/// Everything a loader produces.
#[derive(Clone, Debug)]
pub struct SceneDescription {
    /// The scene file, for messages.
    pub source: PathBuf,
    /// The camera.
    pub camera: CameraDesc,
    /// The film.
    pub film: FilmDesc,
    /// Samples per pixel from the scene's sampler.
    pub spp: u32,
    /// Integrator settings.
    pub integrator: IntegratorDesc,
    /// Materials, indexed by [`MaterialId`].
    pub materials: Vec<Material>,
    /// Triangle meshes.
    pub meshes: Vec<MeshDesc>,
    /// Analytic spheres.
    pub spheres: Vec<SphereDesc>,
    /// The dome light, if any.
    pub dome: Option<DomeDesc>,
    /// Portals over the openings.
    pub portals: Vec<PortalDesc>,
    /// The scene's `portal_weight` (Mitsuba 3): probability of portal sampling in the
    /// mixture strategy.
    pub portal_weight: Option<f32>,
    /// The sampler the scene names, if it names one the renderer has (else the renderer's
    /// default, [`SamplerKind::Sobol`]).
    pub sampler: Option<SamplerKind>,
    /// Warnings collected while loading (unknown parameters, approximations).
    pub warnings: Vec<Diagnostic>,
}
