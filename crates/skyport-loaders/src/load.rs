//! One entry point for every scene format: [`load_scene`] picks the loader by the file's
//! extension (`.xml` Mitsuba, `.pbrt` pbrt-v4, `.obj` / `.ply` / `.gltf` / `.glb` plain meshes)
//! and applies the command line's `--env` and `--camera`.
//!
//! A plain mesh is a scene of its own: its triangles (OBJ and PLY with a grey two-sided
//! diffuse material of albedo 0.5; glTF with its materials, see [`crate::mesh::gltf`]), the
//! dome from `--env` (a uniform dome of radiance 1 if none is given), the glTF's own camera or
//! `--camera`, else a camera framing the bounding box; 640 x 480 pixels, 16 samples per pixel.

pub(crate) mod common;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Mat4, Vec3};

use skyport::image_io::{read_image, ColorEncoding};
use skyport::materials::Material;
use skyport::description::{CameraDesc, DomeDesc, FilmDesc, FilterDesc, FovAxis, IntegratorDesc, MeshDesc, SceneDescription, SphereDesc};
use crate::mesh::obj::load_obj;
use crate::mesh::ply::load_ply;
use crate::mesh::gltf;
use crate::{mitsuba, pbrt};
use skyport::{Diagnostic, Rgb, SceneError};

/// Why an `--env` or `--camera` given as text (or a camera made to frame a mesh) is
/// unusable. The messages quote the text as given.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpecError {
    /// `constant:` is followed by something other than comma-separated numbers.
    #[error("--env '{0}': expected constant:R or constant:R,G,B with numbers")]
    EnvNotNumbers(String),
    /// `constant:` is followed by neither one nor three numbers.
    #[error("--env '{0}': expected one or three numbers after constant:")]
    EnvCount(String),
    /// The constant radiance is negative or not finite.
    #[error("--env '{0}': the radiance must be finite and non-negative")]
    EnvRadiance(String),
    /// The camera text is not a comma-separated list of numbers.
    #[error("--camera '{0}': not a list of numbers")]
    CameraNotNumbers(String),
    /// The camera text does not have ten finite numbers.
    #[error("--camera '{text}': expected 10 finite numbers eye,target,up,fov; got {count}")]
    CameraCount {
        /// The text as given.
        text: String,
        /// How many numbers it has.
        count: usize,
    },
    /// The field of view is not strictly between 0 and 180 degrees.
    #[error("camera fov {0} must be between 0 and 180 degrees")]
    FieldOfView(f32),
    /// The eye equals the target, or up is parallel to the view direction.
    #[error("camera: degenerate (eye equals target, or up is parallel to the view direction)")]
    Degenerate,
}

/// The environment given on the command line: `FILE` (a lat-long image) or `constant:R`
/// (`constant:R,G,B`), uniform radiance.
#[derive(Clone, Debug, PartialEq)]
pub enum EnvSpec {
    /// A latitude-longitude image file (Mitsuba's orientation).
    File(PathBuf),
    /// Uniform radiance.
    Constant(Rgb),
}

impl EnvSpec {
    /// Parses `constant:R`, `constant:R,G,B` or a file name.
    pub fn parse(text: &str) -> Result<EnvSpec, SpecError> {
        let Some(values) = text.strip_prefix("constant:") else { return Ok(EnvSpec::File(PathBuf::from(text))) };
        let v: Vec<f32> = values
            .split(',')
            .map(|s| s.trim().parse::<f32>())
            .collect::<Result<_, _>>()
            .map_err(|_| SpecError::EnvNotNumbers(text.into()))?;
        let rgb = match v.as_slice() {
            [r] => Rgb::splat(*r),
            [r, g, b] => Rgb::new(*r, *g, *b),
            _ => return Err(SpecError::EnvCount(text.into())),
        };
        if !rgb.is_finite() || rgb.min_element() < 0.0 {
            return Err(SpecError::EnvRadiance(text.into()));
        }
        Ok(EnvSpec::Constant(rgb))
    }
}

/// A camera given on the command line: `eye,target,up,fov` (ten numbers; fov is vertical, in
/// degrees).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraSpec {
    /// Camera position.
    pub eye: Vec3,
    /// The point looked at.
    pub target: Vec3,
    /// The up direction.
    pub up: Vec3,
    /// Vertical field of view in degrees.
    pub fov_degrees: f32,
}

impl CameraSpec {
    /// Parses `ex,ey,ez,tx,ty,tz,ux,uy,uz,fov`.
    pub fn parse(text: &str) -> Result<CameraSpec, SpecError> {
        let v: Vec<f32> = text
            .split(',')
            .map(|s| s.trim().parse::<f32>())
            .collect::<Result<_, _>>()
            .map_err(|_| SpecError::CameraNotNumbers(text.into()))?;
        if v.len() != 10 || v.iter().any(|x| !x.is_finite()) {
            return Err(SpecError::CameraCount { text: text.into(), count: v.len() });
        }
        let spec = CameraSpec {
            eye: Vec3::new(v[0], v[1], v[2]),
            target: Vec3::new(v[3], v[4], v[5]),
            up: Vec3::new(v[6], v[7], v[8]),
            fov_degrees: v[9],
        };
        spec.camera()?;
        Ok(spec)
    }

    /// The camera: Mitsuba's look-at (the image's left is up x dir), vertical field of view.
    pub fn camera(&self) -> Result<CameraDesc, SpecError> {
        if !(self.fov_degrees > 0.0 && self.fov_degrees < 180.0) {
            return Err(SpecError::FieldOfView(self.fov_degrees));
        }
        // pbrt's LookAt world-from-camera has the columns normalize(up x dir), up', dir, eye:
        // exactly Mitsuba's look-at matrix.
        let t = pbrt::parser::look_at(self.eye, self.target, self.up)
            .ok_or(SpecError::Degenerate)?;
        Ok(CameraDesc { to_world: t.inv, fov_degrees: self.fov_degrees, fov_axis: FovAxis::Y })
    }
}

/// Options of [`load_scene`].
#[derive(Clone, Debug, Default)]
pub struct SceneLoadOptions {
    /// Mitsuba `<default>` overrides (`-D name=value`); other formats warn that they are unused.
    pub defaults: Vec<(String, String)>,
    /// Replaces the scene's environment (portals are kept); the dome of a plain mesh.
    pub env: Option<EnvSpec>,
    /// Replaces the scene's camera.
    pub camera: Option<CameraSpec>,
}

/// Loads a scene of any supported format, chosen by the file extension.
pub fn load_scene(path: &Path, options: &SceneLoadOptions) -> Result<SceneDescription, SceneError> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let mut desc = match ext.as_str() {
        "xml" => {
            let env_override = match &options.env {
                Some(EnvSpec::File(f)) => Some(f.clone()),
                _ => None,
            };
            let mut desc = mitsuba::load(path, &mitsuba::LoadOptions { defaults: options.defaults.clone(), env_override })?;
            if let Some(EnvSpec::Constant(radiance)) = options.env {
                if desc.dome.is_some() {
                    desc.warnings.push(Diagnostic::new(path, None, "the scene's environment is replaced by --env constant"));
                }
                desc.dome = Some(DomeDesc::Constant { radiance });
            }
            return with_camera(desc, path, options);
        }
        "pbrt" => pbrt::load(path, &pbrt::LoadOptions { env: options.env.clone() })?,
        "gltf" | "glb" => {
            let mut desc = gltf::load(path)?;
            desc.dome = Some(mesh_dome(path, options, &mut desc.warnings)?);
            desc
        }
        "obj" | "ply" => {
            let mesh = if ext == "obj" { load_obj(path)? } else { load_ply(path)? };
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let meshes = vec![MeshDesc {
                name,
                positions: mesh.positions,
                normals: mesh.normals.map(|n| n.iter().map(|v| v.normalize_or_zero()).collect()),
                uvs: mesh.uvs,
                indices: mesh.indices,
                material: 0,
                emission: None,
            }];
            let mut warnings = Vec::new();
            let dome = Some(mesh_dome(path, options, &mut warnings)?);
            let camera = frame_bounds(&meshes, &[]).map_err(|e| SceneError::new(path, None, e.to_string()))?;
            mesh_scene(path, camera, 640, 480, vec![Material::diffuse(Rgb::splat(0.5))], meshes, dome, warnings)
        }
        _ => {
            return Err(SceneError::new(
                path,
                None,
                "unknown scene format (expected .xml Mitsuba, .pbrt pbrt-v4, or a .obj, .ply, .gltf or .glb mesh)",
            ))
        }
    };
    if !options.defaults.is_empty() {
        desc.warnings.push(Diagnostic::new(path, None, "-D sets Mitsuba <default> parameters: it has no effect on this file"));
    }
    with_camera(desc, path, options)
}

fn with_camera(mut desc: SceneDescription, path: &Path, options: &SceneLoadOptions) -> Result<SceneDescription, SceneError> {
    if let Some(spec) = &options.camera {
        desc.camera = spec.camera().map_err(|e| SceneError::new(path, None, format!("--camera: {e}")))?;
    }
    Ok(desc)
}

/// The dome of a plain mesh: `--env`, or a uniform dome of radiance 1 with a warning.
fn mesh_dome(path: &Path, options: &SceneLoadOptions, warnings: &mut Vec<Diagnostic>) -> Result<DomeDesc, SceneError> {
    match &options.env {
        Some(env) => dome_from_env(env),
        None => {
            warnings.push(Diagnostic::new(path, None, "no --env given: lit by a uniform dome of radiance 1 (constant:1)"));
            Ok(DomeDesc::Constant { radiance: Rgb::ONE })
        }
    }
}

/// The dome an [`EnvSpec`] describes (an image is read as a lat-long map, Mitsuba's
/// orientation, no rotation).
pub fn dome_from_env(env: &EnvSpec) -> Result<DomeDesc, SceneError> {
    match env {
        EnvSpec::Constant(radiance) => Ok(DomeDesc::Constant { radiance: *radiance }),
        EnvSpec::File(f) => {
            if !f.is_file() {
                return Err(SceneError::new(f, None, "environment map given with --env not found"));
            }
            let image = read_image(f, ColorEncoding::Auto)?;
            Ok(DomeDesc::EnvMap { image: Arc::new(image), scale: 1.0, to_world: Mat4::IDENTITY, source: f.clone() })
        }
    }
}

/// A camera looking at the centre of the bounding box of `meshes` and `spheres` from the
/// direction (1, 0.6, 1), far enough for the bounding sphere to fit a 45 degree vertical
/// field of view. Where that camera is not representable (coordinates so large that the
/// distance overflows, or so far from the origin that the eye rounds onto the centre), the
/// camera frames the box [-1, 1]^3 instead: the scene still loads, and `--camera` can fix it.
/// Errs only if even that box cannot be framed.
pub fn frame_bounds(meshes: &[MeshDesc], spheres: &[SphereDesc]) -> Result<CameraDesc, SpecError> {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for p in meshes.iter().flat_map(|m| m.positions.iter()) {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    for s in spheres {
        lo = lo.min(s.center - s.radius);
        hi = hi.max(s.center + s.radius);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        (lo, hi) = (Vec3::splat(-1.0), Vec3::ONE);
    }
    let framing = |lo: Vec3, hi: Vec3| {
        let center = 0.5 * (lo + hi);
        let radius = (0.5 * (hi - lo).length()).max(1e-3);
        let fov = 45.0f32;
        let distance = 1.05 * radius / (0.5 * fov.to_radians()).sin();
        let eye = center + distance * Vec3::new(1.0, 0.6, 1.0).normalize();
        CameraSpec { eye, target: center, up: Vec3::Y, fov_degrees: fov }.camera()
    };
    framing(lo, hi).or_else(|_| framing(Vec3::splat(-1.0), Vec3::ONE))
}

/// A description for a plain mesh file.
#[allow(clippy::too_many_arguments)]
pub(crate) fn mesh_scene(
    path: &Path,
    camera: CameraDesc,
    width: u32,
    height: u32,
    materials: Vec<Material>,
    meshes: Vec<MeshDesc>,
    dome: Option<DomeDesc>,
    warnings: Vec<Diagnostic>,
) -> SceneDescription {
    SceneDescription {
        source: path.to_path_buf(),
        camera,
        film: FilmDesc { width, height, crop: None, filter: FilterDesc::Gaussian { stddev: 0.5 } },
        spp: 16,
        integrator: IntegratorDesc::default(),
        materials,
        meshes,
        spheres: Vec::new(),
        dome,
        portals: Vec::new(),
        portal_weight: None,
        sampler: None,
        warnings,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_env_and_camera() {
        assert_eq!(EnvSpec::parse("constant:2").unwrap(), EnvSpec::Constant(Rgb::splat(2.0)));
        assert_eq!(EnvSpec::parse("constant:1,0.5,0").unwrap(), EnvSpec::Constant(Rgb::new(1.0, 0.5, 0.0)));
        assert_eq!(EnvSpec::parse("sky.hdr").unwrap(), EnvSpec::File("sky.hdr".into()));
        assert!(EnvSpec::parse("constant:x").is_err() && EnvSpec::parse("constant:-1").is_err());
        let c = CameraSpec::parse("0,1,0, 0,1,5, 0,1,0, 60").unwrap();
        assert_eq!(c.fov_degrees, 60.0);
        let d = c.camera().unwrap();
        // Looking down +z with +y up: the camera's +x (the image's left) is world +x.
        assert!((d.to_world.x_axis.truncate() - Vec3::X).length() < 1e-6);
        assert!(CameraSpec::parse("0,0,0,0,0,0,0,1,0,60").is_err());
        assert!(CameraSpec::parse("1,2,3").is_err());
    }
}
