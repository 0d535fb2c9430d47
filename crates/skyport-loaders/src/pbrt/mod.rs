//! pbrt-v4 scene loader producing a [`SceneDescription`] (pbrt-v4 file-format documentation
//! and book; each convention below names its source).
//!
//! Loading runs like the Mitsuba loader's: (1) [`parser`] reads the files into records with
//! their transforms; (2) every PLY mesh and image is read once, in parallel; (3) the builder
//! turns records into cameras, meshes, materials and lights. Errors and warnings name the
//! file and line.
//!
//! Supported: `Camera "perspective"` (fov on the shorter image axis, pinhole), `Film "rgb"`
//! (resolution, `cropwindow`, `pixelbounds`, `iso` x exposure as an emitter scale),
//! `PixelFilter` `box`/`gaussian`, any `Sampler` (its sample count), `Integrator` `path` /
//! `volpath` (`maxdepth`; pbrt's maxdepth + 1 is skyport's Mitsuba-style max_depth); shapes
//! `trianglemesh`, `plymesh`, `bilinearmesh`, `sphere`, `disk` (with `alpha`); the materials
//! and textures of `materials`; `LightSource "infinite"` (`L`, `filename` as an equal-area
//! square image, `scale`, `illuminance`, `portal`) and `AreaLightSource "diffuse"` (`L`,
//! `scale`); `ObjectBegin/End/Instance` (flattened), `Include`, `Import`, `Attribute`,
//! named coordinate systems, `ReverseOrientation`.
//!
//! Conventions:
//! - pbrt-v4 cameras look down +z with +y up and +x to the image's right (raster y runs
//!   down from screen y up: book, section 5.2); skyport's camera space has +x to the left, so
//!   `to_world = world_from_camera * diag(-1, 1, 1)`. A file's image is therefore pbrt's
//!   image, including the mirroring that exporters undo with `Scale -1 1 1`.
//! - Portals: pbrt-v4's `"point3 portal" [p0 p1 p2 p3]` is in world space with the frame
//!   `FromXY(p03, p01)` whose +z leaves the scene (book, section 12.5.3), so the corners are
//!   counter-clockwise seen from inside: skyport's order, taken as written. Several
//!   `LightSource "infinite"` with the same map but one portal each become one dome and
//!   several portals.
//! - pbrt-v4's portal light is zero outside its portal (it masks the sky); skyport's dome
//!   stays the full environment and portals only steer sampling, so skyport is unbiased for
//!   light that enters elsewhere (e.g. an opening without a portal) where pbrt is dark.

pub mod envmap;
mod materials;
mod params;
pub mod parser;
mod shapes;
mod spectra;
pub mod tokenizer;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3};
use rayon::prelude::*;

use self::materials::{Alpha, MaterialBuilder};
use self::params::{FloatValue, Loc, ParamList, SpectrumValue};
use self::parser::{LightRecord, ParsedScene, Record, ShapeRecord, TextureKind, Transform};
use skyport::image_io::ColorEncoding;
use skyport::materials::Bitmap;
use skyport::sampler::SamplerKind;
use skyport::description::{
    CameraDesc, CropWindow, DomeDesc, FilmDesc, FilterDesc, FovAxis, IntegratorDesc, MeshDesc, PortalDesc, SceneDescription,
    SphereDesc,
};
use crate::load::common::{mesh_to_world, ImageRequests};
use crate::load::{dome_from_env, EnvSpec};
use crate::mesh::obj::TriangleMesh;
use crate::mesh::ply::load_ply;
use skyport::{Diagnostic, Rgb, SceneError};

/// Options of [`load`].
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// An environment that replaces the scene's infinite lights (their portals are kept).
    pub env: Option<EnvSpec>,
}

/// Loads a pbrt-v4 scene file.
pub fn load(path: &Path, options: &LoadOptions) -> Result<SceneDescription, SceneError> {
    build(parser::parse_file(path)?, path, options)
}

/// Loads pbrt-v4 scene text as if it were the file `path` (for messages and relative names).
pub fn load_bytes(bytes: &[u8], path: &Path, options: &LoadOptions) -> Result<SceneDescription, SceneError> {
    build(parser::parse_bytes(bytes, path)?, path, options)
}

/// The infinite light to build (one, possibly from several identical `LightSource`s).
struct DomePlan<'a> {
    light: &'a LightRecord,
    file: Option<PathBuf>,
}

fn build(mut scene: ParsedScene, path: &Path, options: &LoadOptions) -> Result<SceneDescription, SceneError> {
    let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut warnings = std::mem::take(&mut scene.warnings);
    if scene.world_begin.is_none() {
        warnings.push(Diagnostic::new(path, None, "the file has no WorldBegin: it describes no world"));
    }

    // Step 2: read PLY meshes and images in parallel.
    let mut requests = ImageRequests::default();
    let mut texture_ids: Vec<((TextureKind, String), usize)> = Vec::new();
    let mut names: Vec<_> = scene.textures.iter().collect();
    names.sort_by(|a, b| a.0 .1.cmp(&b.0 .1));
    for ((kind, name), t) in names {
        let rec = &t.texture;
        if rec.ty != "imagemap" {
            continue;
        }
        let (file, at) = rec
            .params
            .string("filename")?
            .ok_or_else(|| rec.loc.err(format!("Texture \"{name}\": imagemap needs \"string filename\"")))?;
        let file_path = resolve_existing(&base_dir, at, file, "texture image")?;
        // pbrt-v4 textures.cpp: PNG files default to sRGB, everything else to linear.
        let is_png = file_path.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"));
        let encoding = match rec.params.string("encoding")? {
            None => if is_png { ColorEncoding::Srgb } else { ColorEncoding::Linear },
            Some(("sRGB", _)) => ColorEncoding::Srgb,
            Some(("linear", _)) => ColorEncoding::Linear,
            Some((other, l)) => return Err(l.err(format!("Texture \"{name}\": encoding \"{other}\" is not supported (sRGB or linear)"))),
        };
        let id = requests.request(file_path, encoding, rec.loc.diag(""));
        texture_ids.push(((*kind, name.clone()), id));
    }
    let dome_plan = dome_plan(&scene, &base_dir, options)?;
    let env_image = match &dome_plan {
        Some(DomePlan { light, file: Some(f) }) => Some((f.clone(), requests.request(f.clone(), ColorEncoding::Auto, light.light.loc.diag("")))),
        _ => None,
    };
    let mut ply_files: Vec<(PathBuf, Loc)> = Vec::new();
    let all_shapes = scene.shapes.iter().chain(scene.objects.values().flat_map(|(s, _)| s.iter()));
    for s in all_shapes {
        if s.shape.ty == "plymesh" {
            let (file, at) = s
                .shape
                .params
                .string("filename")?
                .ok_or_else(|| s.shape.loc.err("plymesh needs \"string filename\""))?;
            let p = resolve_existing(&base_dir, at, file, "PLY mesh")?;
            if !ply_files.iter().any(|(q, _)| *q == p) {
                ply_files.push((p, at.clone()));
            }
        }
    }
    let (images, plys) = rayon::join(
        || requests.load(),
        || ply_files.par_iter().map(|(p, _)| load_ply(p).map(|m| (p.clone(), Arc::new(m)))).collect::<Result<Vec<_>, _>>(),
    );
    let images = images?;
    let plys: HashMap<PathBuf, Arc<TriangleMesh>> = plys?.into_iter().collect();
    let tex_images: HashMap<(TextureKind, String), Arc<Bitmap>> =
        texture_ids.into_iter().map(|(k, id)| (k, images[id].clone())).collect();

    // Step 3: assemble.
    let camera_params = scene.camera.as_ref().map(|(r, _)| &r.params);
    let film = film(scene.film.as_ref(), scene.filter.as_ref(), &mut warnings)?;
    let imaging_ratio = imaging_ratio(scene.film.as_ref(), camera_params, &mut warnings)?;
    let camera = camera(scene.camera.as_ref(), &film, path, &mut warnings)?;
    let (spp, sampler_kind) = sampler(scene.sampler.as_ref(), &mut warnings)?;
    let integrator = integrator(scene.integrator.as_ref(), &mut warnings)?;

    let mut mb = MaterialBuilder::new(&scene, &tex_images);
    let mut out = Shapes { meshes: Vec::new(), spheres: Vec::new(), warnings: Vec::new(), base_dir: &base_dir, plys: &plys, imaging_ratio };
    for s in &scene.shapes {
        out.shape(s, None, &mut mb)?;
    }
    for inst in &scene.instances {
        let (shapes, _) = scene
            .objects
            .get(&inst.name)
            .ok_or_else(|| inst.loc.err(format!("ObjectInstance \"{}\": no object of that name is defined", inst.name)))?;
        for s in shapes {
            out.shape(s, Some((&inst.to_world, &inst.loc)), &mut mb)?;
        }
    }
    warnings.append(&mut out.warnings);
    let Shapes { meshes, spheres, .. } = out;

    let (dome, portals) = lights(&scene, dome_plan, env_image.map(|(file, i)| (file, &images[i])), options, imaging_ratio, &mut warnings)?;
    warnings.append(&mut mb.warnings);
    for rec in [&scene.film, &scene.filter, &scene.sampler, &scene.integrator].into_iter().flatten() {
        warnings.extend(rec.params.unused(&format!("\"{}\"", rec.ty)));
    }
    if let Some((c, _)) = &scene.camera {
        warnings.extend(c.params.unused(&format!("Camera \"{}\"", c.ty)));
    }
    let mut seen = std::collections::HashSet::new();
    warnings.retain(|w| seen.insert((w.file.clone(), w.line, w.message.clone())));
    Ok(SceneDescription {
        source: path.to_path_buf(),
        camera,
        film,
        spp,
        integrator,
        materials: mb.materials,
        meshes,
        spheres,
        dome,
        portals,
        portal_weight: None,
        sampler: sampler_kind,
        warnings,
    })
}

/// A file named in the scene that must exist.
fn resolve_existing(base_dir: &Path, at: &Loc, name: &str, what: &str) -> Result<PathBuf, SceneError> {
    let p = parser::resolve_name(base_dir, at, name);
    if !p.is_file() {
        return Err(at.err(format!("{what} file not found: {}", p.display())));
    }
    Ok(p)
}

fn camera(rec: Option<&(Record, Transform)>, film: &FilmDesc, path: &Path, warnings: &mut Vec<Diagnostic>) -> Result<CameraDesc, SceneError> {
    let Some((rec, camera_from_world)) = rec else {
        warnings.push(Diagnostic::new(path, None, "no Camera: using pbrt's default, a perspective camera at the origin looking down +z"));
        return Ok(CameraDesc { to_world: Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)), fov_degrees: 90.0, fov_axis: FovAxis::Smaller });
    };
    if rec.ty != "perspective" {
        return Err(rec.loc.err(format!("Camera \"{}\" is not supported (only perspective)", rec.ty)));
    }
    let p = &rec.params;
    let fov = p.float_or("fov", 90.0)?;
    if !(fov > 0.0 && fov < 180.0) {
        return Err(rec.loc.err(format!("Camera fov {fov} must be between 0 and 180 degrees")));
    }
    if p.float_or("lensradius", 0.0)? > 0.0 {
        warnings.push(rec.loc.diag("Camera: depth of field (lensradius) is not supported, rendered as a pinhole"));
    }
    let film_ratio = film.width as f32 / film.height as f32;
    // pbrt-v4 PerspectiveCamera::Create: fov spans the shorter side of the frame.
    let fov_axis = match p.float("frameaspectratio")? {
        None => FovAxis::Smaller,
        Some(frame) => {
            if (frame - film_ratio).abs() > 1e-3 * film_ratio {
                return Err(p.loc_of("frameaspectratio").unwrap_or(&rec.loc).err(format!(
                    "Camera frameaspectratio {frame} differs from the film's {film_ratio}: non-square pixels are not supported"
                )));
            }
            if frame > 1.0 { FovAxis::Y } else { FovAxis::X }
        }
    };
    if let Some((sw, l)) = p.floats("screenwindow")? {
        let aspect = film_ratio.max(1.0);
        let default = if film_ratio > 1.0 { [-aspect, aspect, -1.0, 1.0] } else { [-1.0, 1.0, -1.0 / film_ratio, 1.0 / film_ratio] };
        if sw.len() != 4 || sw.iter().zip(default).any(|(a, b)| (a - b).abs() > 1e-4) {
            return Err(l.err("Camera \"screenwindow\" other than the full frame is not supported"));
        }
    }
    p.ignore(&["focaldistance", "shutteropen", "shutterclose"]);
    // pbrt-v4: camera space +x is the image's right (book, section 5.2); ours is the left.
    let to_world = camera_from_world.inv * Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0));
    Ok(CameraDesc { to_world, fov_degrees: fov, fov_axis })
}

fn film(rec: Option<&Record>, filter: Option<&Record>, warnings: &mut Vec<Diagnostic>) -> Result<FilmDesc, SceneError> {
    // pbrt-v4 defaults: 1280 x 720, gaussian filter of radius 1.5 and sigma 0.5.
    let mut film = FilmDesc { width: 1280, height: 720, crop: None, filter: FilterDesc::Gaussian { stddev: 0.5 } };
    if let Some(f) = filter {
        let p = &f.params;
        film.filter = match f.ty.as_str() {
            "box" => {
                let r = p.floats("radius")?.map(|(v, _)| v);
                if r.is_some_and(|r| r.iter().any(|&x| (x - 0.5).abs() > 1e-6)) {
                    warnings.push(f.loc.diag("PixelFilter \"box\": only radius 0.5 (one pixel) is supported"));
                }
                FilterDesc::Box
            }
            "gaussian" => {
                p.ignore(&["radius"]);
                FilterDesc::Gaussian { stddev: p.float_or("sigma", 0.5)? }
            }
            other => {
                p.ignore(&["radius", "B", "C", "tau"]);
                warnings.push(f.loc.diag(format!("PixelFilter \"{other}\" is not supported: using gaussian (sigma 0.5)")));
                FilterDesc::Gaussian { stddev: 0.5 }
            }
        };
    }
    let Some(rec) = rec else { return Ok(film) };
    if rec.ty != "rgb" {
        warnings.push(rec.loc.diag(format!("Film \"{}\" is rendered as \"rgb\"", rec.ty)));
    }
    let p = &rec.params;
    let w = p.int("xresolution")?.map_or(1280, |(v, _)| v);
    let h = p.int("yresolution")?.map_or(720, |(v, _)| v);
    if !(1..=32768).contains(&w) || !(1..=32768).contains(&h) || w * h > 1 << 28 {
        return Err(rec.loc.err(format!("film resolution {w} x {h} is invalid (1 ..= 32768 per side, at most 2^28 pixels)")));
    }
    film.width = w as u32;
    film.height = h as u32;
    let bounds = if let Some((v, l)) = p.ints("pixelbounds")? {
        Some((v, l.clone()))
    } else if let Some((c, l)) = p.floats("cropwindow")? {
        if c.len() != 4 {
            return Err(l.err("cropwindow needs 4 values x0 x1 y0 y1"));
        }
        // pbrt-v4 FilmBaseParameters: pixel bounds = ceil(resolution * crop window).
        let px = |f: f32, n: i64| (f.clamp(0.0, 1.0) * n as f32).ceil() as i64;
        Some((vec![px(c[0], w), px(c[1], w), px(c[2], h), px(c[3], h)], l.clone()))
    } else {
        None
    };
    if let Some((b, l)) = bounds {
        if b.len() != 4 || b[0] < 0 || b[2] < 0 || b[1] > w || b[3] > h || b[0] >= b[1] || b[2] >= b[3] {
            return Err(l.err(format!("crop bounds {b:?} do not lie inside the {w} x {h} film")));
        }
        film.crop = Some(CropWindow { offset_x: b[0] as u32, offset_y: b[2] as u32, width: (b[1] - b[0]) as u32, height: (b[3] - b[2]) as u32 });
    }
    if p.float_or("maxcomponentvalue", f32::INFINITY)?.is_finite() {
        warnings.push(rec.loc.diag("Film: maxcomponentvalue (sample clamping) is not applied"));
    }
    if p.float_or("whitebalance", 0.0)? != 0.0 {
        warnings.push(rec.loc.diag("Film: whitebalance is not applied"));
    }
    if let Some((s, l)) = p.string("sensor")? {
        if s != "cie1931" {
            warnings.push(l.diag(format!("Film: sensor \"{s}\" is not modelled (cie1931 used)")));
        }
    }
    p.ignore(&["filename", "savefp16", "diagonal", "iso", "writefp16"]);
    Ok(film)
}

/// pbrt-v4 `PixelSensor`: images are scaled by exposure time (shutterclose - shutteropen) x
/// ISO / 100; applied here to every emitter, which scales the image the same way.
fn imaging_ratio(film: Option<&Record>, camera: Option<&ParamList>, warnings: &mut Vec<Diagnostic>) -> Result<f32, SceneError> {
    let iso = match film {
        Some(f) => f.params.float_or("iso", 100.0)?,
        None => 100.0,
    };
    let exposure = match camera {
        Some(c) => c.float_or("shutterclose", 1.0)? - c.float_or("shutteropen", 0.0)?,
        None => 1.0,
    };
    let ratio = exposure * iso / 100.0;
    if !(ratio > 0.0 && ratio.is_finite()) {
        let at = film.map(|f| f.loc.clone());
        match at {
            Some(l) => return Err(l.err(format!("exposure x iso / 100 = {ratio} must be positive"))),
            None => warnings.push(Diagnostic::new("scene", None, "camera shutter interval is not positive")),
        }
    }
    Ok(ratio)
}

/// pbrt-v4's `Sampler`: its sample count and the kind it names (`independent` as
/// independent; pbrt's stratified and low-discrepancy samplers as the Owen-scrambled Sobol
/// sampler, with a warning where the points differ; no `Sampler` leaves the choice to the
/// renderer).
fn sampler(rec: Option<&Record>, warnings: &mut Vec<Diagnostic>) -> Result<(u32, Option<SamplerKind>), SceneError> {
    let Some(rec) = rec else { return Ok((16, None)) };
    let p = &rec.params;
    let spp = if rec.ty == "stratified" {
        let x = p.int("xsamples")?.map_or(4, |(v, _)| v);
        let y = p.int("ysamples")?.map_or(4, |(v, _)| v);
        p.ignore(&["jitter"]);
        x.saturating_mul(y)
    } else {
        p.int("pixelsamples")?.map_or(16, |(v, _)| v)
    };
    p.ignore(&["seed", "randomization"]);
    if !(1..=1 << 24).contains(&spp) {
        return Err(rec.loc.err(format!("Sampler: {spp} samples per pixel is invalid (1 ..= 16777216)")));
    }
    let kind = match rec.ty.as_str() {
        "independent" => SamplerKind::Independent,
        // pbrt-v4's default, Owen-scrambled Sobol points as ours.
        "zsobol" | "sobol" | "paddedsobol" => SamplerKind::Sobol,
        "halton" | "stratified" | "pmj02bn" => {
            warnings.push(rec.loc.diag(format!("Sampler \"{}\" approximated by the Owen-scrambled Sobol sampler", rec.ty)));
            SamplerKind::Sobol
        }
        other => {
            warnings.push(rec.loc.diag(format!("Sampler \"{other}\" not supported: using the Owen-scrambled Sobol sampler")));
            SamplerKind::Sobol
        }
    };
    Ok((spp as u32, Some(kind)))
}

fn integrator(rec: Option<&Record>, warnings: &mut Vec<Diagnostic>) -> Result<IntegratorDesc, SceneError> {
    // pbrt-v4's default integrator is volpath with maxdepth 5.
    let mut desc = IntegratorDesc { max_depth: 6, ..IntegratorDesc::default() };
    let Some(rec) = rec else { return Ok(desc) };
    let p = &rec.params;
    match rec.ty.as_str() {
        "path" | "volpath" => {}
        "bdpt" | "mlt" | "sppm" | "lightpath" | "simplepath" | "simplevolpath" | "randomwalk" => warnings.push(rec.loc.diag(format!(
            "Integrator \"{}\" is not supported: using the path tracer with its maxdepth (same expected image)",
            rec.ty
        ))),
        other => return Err(rec.loc.err(format!("Integrator \"{other}\" is not supported (path, volpath)"))),
    }
    // pbrt-v4 PathIntegrator: maxdepth counts bounces (0 = emitters seen directly), one less
    // than Mitsuba's max_depth, which counts path vertices.
    if let Some((d, l)) = p.int("maxdepth")? {
        if !(0..i32::MAX as i64).contains(&d) {
            return Err(l.err(format!("maxdepth {d} must be >= 0")));
        }
        desc.max_depth = d as i32 + 1;
    }
    if p.bool_or("regularize", false)? {
        warnings.push(rec.loc.diag("Integrator: regularize is not supported, ignored"));
    }
    p.ignore(&[
        "lightsampler", "visualizestrategies", "visualizeweights", "samplelights", "samplebsdf", "bootstrapsamples", "chains",
        "mutationsperpixel", "largestepprobability", "sigma", "photonsperiteration", "iterations", "radius", "seed",
    ]);
    Ok(desc)
}

/// The spectrum of an emitter as linear sRGB.
fn emission(v: SpectrumValue, l: &Loc) -> Result<Rgb, SceneError> {
    let rgb = match v {
        SpectrumValue::Rgb(c) => Some(c),
        SpectrumValue::Blackbody(t) => spectra::blackbody(t),
        SpectrumValue::Named(n) => {
            return spectra::named_illuminant(&n)
                .ok_or_else(|| l.err(format!("named spectrum \"{n}\" is not supported for emission (stdillum-D65, or rgb/blackbody)")))
        }
        SpectrumValue::Samples(s) => spectra::sampled_emission(&s),
        SpectrumValue::Texture(_) => return Err(l.err("textured emission is not supported")),
    };
    let rgb = rgb.ok_or_else(|| l.err("the emission spectrum has no luminance or is invalid"))?;
    if rgb.min_element() < 0.0 || !rgb.is_finite() {
        return Err(l.err(format!("emission {rgb} must be finite and non-negative")));
    }
    Ok(rgb)
}

/// Chooses the dome among the `infinite` lights: identical ones (same radiance, file, scale
/// and transform) are one dome; different ones are an error.
fn dome_plan<'a>(scene: &'a ParsedScene, base_dir: &Path, options: &LoadOptions) -> Result<Option<DomePlan<'a>>, SceneError> {
    let mut plan: Option<DomePlan> = None;
    for l in &scene.lights {
        let rec = &l.light;
        if rec.ty != "infinite" {
            return Err(rec.loc.err(format!(
                "LightSource \"{}\" is not supported (only \"infinite\" and AreaLightSource \"diffuse\")",
                rec.ty
            )));
        }
        let file = match rec.params.string("filename")? {
            Some(_) if options.env.is_some() => None,
            Some((f, at)) => Some(resolve_existing(base_dir, at, f, "environment map")?),
            None => None,
        };
        match &plan {
            None => plan = Some(DomePlan { light: l, file }),
            Some(first) => {
                if (!same_environment(first.light, l) || first.file != file) && options.env.is_none() {
                    return Err(rec.loc.err(format!(
                        "only one environment is supported: this infinite light differs from the one at {}:{}",
                        first.light.light.loc.file.display(),
                        first.light.light.loc.line
                    )));
                }
            }
        }
    }
    Ok(plan)
}

fn same_environment(a: &LightRecord, b: &LightRecord) -> bool {
    let pa = &a.light.params;
    let pb = &b.light.params;
    let key = |p: &ParamList| -> Option<(Option<SpectrumValue>, Option<String>, f32, f32)> {
        Some((
            p.spectrum("L", true).ok()?.map(|(v, _)| v),
            p.string("filename").ok()?.map(|(s, _)| s.to_string()),
            p.float_or("scale", 1.0).ok()?,
            p.float_or("illuminance", -1.0).ok()?,
        ))
    };
    let close = a.to_world.m.abs_diff_eq(b.to_world.m, 1e-5);
    key(pa).is_some() && key(pa) == key(pb) && close
}

fn lights(
    scene: &ParsedScene,
    plan: Option<DomePlan>,
    image: Option<(PathBuf, &Arc<Bitmap>)>,
    options: &LoadOptions,
    imaging_ratio: f32,
    warnings: &mut Vec<Diagnostic>,
) -> Result<(Option<DomeDesc>, Vec<PortalDesc>), SceneError> {
    let mut portals = Vec::new();
    let mut without_portal = None;
    for l in &scene.lights {
        let p = &l.light.params;
        match p.vec3s("portal", &[params::ParamType::Point3])? {
            Some((pts, at)) => {
                if pts.len() != 4 {
                    return Err(at.err(format!("\"portal\" needs 4 points, found {}", pts.len())));
                }
                portals.push(PortalDesc { corners: [pts[0], pts[1], pts[2], pts[3]], origin: at.diag("infinite light portal") });
            }
            None => without_portal = Some(&l.light.loc),
        }
    }
    if let (Some(at), false) = (without_portal, portals.is_empty()) {
        warnings.push(at.diag(
            "an infinite light without a portal next to portal lights: pbrt-v4 adds them (the sky through the portals counts twice \
             there); skyport renders one environment",
        ));
    }
    let Some(plan) = plan else {
        if let Some(env) = &options.env {
            return Ok((Some(dome_from_env(env)?), portals));
        }
        return Ok((None, portals));
    };
    let rec = &plan.light.light;
    let p = &rec.params;
    if let Some(env) = &options.env {
        p.ignore(&["L", "filename", "scale", "illuminance"]);
        warnings.push(rec.loc.diag("infinite light replaced by --env (its portals are kept)"));
        warnings.extend(p.unused("LightSource \"infinite\""));
        return Ok((Some(dome_from_env(env)?), portals));
    }
    let scale = p.float_or("scale", 1.0)? * imaging_ratio;
    let illuminance = p.float_or("illuminance", -1.0)?;
    if scale < 0.0 || !scale.is_finite() {
        return Err(rec.loc.err(format!("infinite light scale {scale} must be finite and non-negative")));
    }
    let l_value = p.spectrum("L", false)?;
    let dome = match (l_value, image) {
        (Some((_, at)), Some(_)) => return Err(at.err("an infinite light cannot have both \"L\" and \"filename\"")),
        (l_value, None) => {
            let radiance = match l_value {
                Some((v, at)) => emission(v, at)?,
                None => Rgb::ONE,
            };
            // pbrt-v4 Light::Create "infinite": illuminance E_v scales a uniform light by E_v / pi.
            let s = if illuminance > 0.0 { scale * illuminance / std::f32::consts::PI } else { scale };
            if !portals.is_empty() {
                warnings.push(rec.loc.diag("pbrt-v4 refuses portals on an infinite light without \"filename\"; skyport accepts them"));
            }
            DomeDesc::Constant { radiance: radiance * s }
        }
        (None, Some((file, img))) => {
            if img.width() != img.height() {
                return Err(rec.loc.err(format!(
                    "{}: {} x {} is not square; pbrt-v4 infinite lights take equal-area octahedral (square) images; \
                     convert a lat-long map first (e.g. pbrt's `imgtool makeequiarea`)",
                    file.display(),
                    img.width(),
                    img.height()
                )));
            }
            let mut s = scale;
            if illuminance > 0.0 {
                let e = envmap::pbrt_upper_hemisphere_illuminance(img);
                if e <= 0.0 {
                    return Err(rec.loc.err("\"illuminance\" given for a map that is black in its upper hemisphere"));
                }
                s *= illuminance / e;
            }
            let lat_long = envmap::equal_area_to_lat_long(img, Mat3::from_mat4(plan.light.to_world.m));
            DomeDesc::EnvMap { image: Arc::new(lat_long), scale: s, to_world: Mat4::IDENTITY, source: file }
        }
    };
    for l in &scene.lights {
        l.light.params.ignore(&["L", "filename", "scale", "illuminance", "portal"]);
        warnings.extend(l.light.params.unused("LightSource \"infinite\""));
    }
    Ok((Some(dome), portals))
}

/// The meshes and spheres being built.
struct Shapes<'a> {
    meshes: Vec<MeshDesc>,
    spheres: Vec<SphereDesc>,
    warnings: Vec<Diagnostic>,
    base_dir: &'a Path,
    plys: &'a HashMap<PathBuf, Arc<TriangleMesh>>,
    imaging_ratio: f32,
}

impl Shapes<'_> {
    fn shape(&mut self, s: &ShapeRecord, instance: Option<(&Transform, &Loc)>, mb: &mut MaterialBuilder) -> Result<(), SceneError> {
        let rec = &s.shape;
        let p = &rec.params;
        let what = format!("Shape \"{}\"", rec.ty);
        let to_world = match instance {
            Some((t, _)) => t.then(&s.to_world),
            None => s.to_world,
        };
        let alpha = match p.float_or_texture("alpha")? {
            None => None,
            Some((FloatValue::Constant(a), _)) if a >= 1.0 => None,
            Some((FloatValue::Constant(a), l)) => Some((Alpha::Constant(a), l.clone())),
            Some((FloatValue::Texture(t), l)) => Some((Alpha::Texture(t), l.clone())),
        };
        let material = mb.material_id(&s.material, alpha)?;
        let emission = match (&s.area_light, instance) {
            (None, _) => None,
            (Some(a), Some((_, at))) => {
                // pbrt-v4 BasicSceneBuilder::ObjectInstance does the same.
                self.warnings.push(at.diag(format!("area lights are not supported in object instances: the light at line {} is ignored", a.loc.line)));
                None
            }
            (Some(a), None) => Some(self.area_light(a)?),
        };
        let mesh = match rec.ty.as_str() {
            "trianglemesh" => shapes::triangle_mesh(p, &rec.loc)?,
            "bilinearmesh" => {
                let (m, non_planar) = shapes::bilinear_mesh(p, &rec.loc)?;
                if non_planar {
                    self.warnings.push(rec.loc.diag("bilinearmesh: non-planar patches are approximated by two triangles each"));
                }
                m
            }
            "disk" => shapes::disk(p, &rec.loc)?,
            "plymesh" => {
                let (file, at) = p.string("filename")?.ok_or_else(|| rec.loc.err("plymesh needs \"string filename\""))?;
                let path = resolve_existing(self.base_dir, at, file, "PLY mesh")?;
                if p.has("displacement") {
                    self.warnings.push(rec.loc.diag("plymesh: displacement is not supported, ignored"));
                }
                p.ignore(&["displacement", "edgelength"]);
                let mesh = self.plys.get(&path).ok_or_else(|| at.err(format!("PLY mesh {} was not loaded", path.display())))?;
                (**mesh).clone()
            }
            "sphere" => {
                self.sphere(s, &to_world, material, emission)?;
                self.warnings.extend(p.unused(&what));
                return Ok(());
            }
            other => {
                return Err(rec.loc.err(format!(
                    "shape \"{other}\" is not supported (trianglemesh, plymesh, bilinearmesh, sphere, disk)"
                )))
            }
        };
        self.warnings.extend(p.unused(&what));
        let at = |m: String| rec.loc.err(format!("{what}: {m}"));
        let w = mesh_to_world(mesh, to_world.m, s.reverse_orientation, &at)?;
        let name = match p.loc_of("filename") {
            Some(_) => format!("{} ({}:{})", rec.ty, rec.loc.file.display(), rec.loc.line),
            None => format!("{} (line {})", rec.ty, rec.loc.line),
        };
        self.meshes.push(MeshDesc { name, positions: w.positions, normals: w.normals, uvs: w.uvs, indices: w.indices, material, emission });
        Ok(())
    }

    fn sphere(&mut self, s: &ShapeRecord, to_world: &Transform, material: u32, emission: Option<Rgb>) -> Result<(), SceneError> {
        let p = &s.shape.params;
        let radius = p.float_or("radius", 1.0)?;
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(s.shape.loc.err(format!("sphere radius {radius} must be positive")));
        }
        let full = p.float_or("zmin", -radius)? <= -radius && p.float_or("zmax", radius)? >= radius && p.float_or("phimax", 360.0)? >= 360.0;
        if !full {
            return Err(s.shape.loc.err("partial spheres (zmin, zmax, phimax) are not supported"));
        }
        let lin = Mat3::from_mat4(to_world.m);
        let scale = lin.x_axis.length();
        let uniform = [lin.y_axis, lin.z_axis].iter().all(|c| (c.length() - scale).abs() <= 1e-4 * scale)
            && lin.x_axis.dot(lin.y_axis).abs() <= 1e-4 * scale * scale
            && lin.x_axis.dot(lin.z_axis).abs() <= 1e-4 * scale * scale
            && lin.y_axis.dot(lin.z_axis).abs() <= 1e-4 * scale * scale;
        if !(uniform && scale > 0.0) {
            return Err(s.shape.loc.err("sphere: the transform must be a similarity (non-uniform scale or shear makes an ellipsoid)"));
        }
        // pbrt-v4 Sphere: the normal points outwards unless ReverseOrientation (a mirroring
        // transform flips it back through transformSwapsHandedness).
        self.spheres.push(SphereDesc {
            center: to_world.m.transform_point3(Vec3::ZERO),
            radius: radius * scale,
            flip_normals: s.reverse_orientation,
            material,
            emission,
        });
        Ok(())
    }

    /// `AreaLightSource "diffuse"`: `L` (default: the colour space's white, 1) x `scale`.
    fn area_light(&mut self, a: &Record) -> Result<Rgb, SceneError> {
        if a.ty != "diffuse" {
            return Err(a.loc.err(format!("AreaLightSource \"{}\" is not supported (only diffuse)", a.ty)));
        }
        let p = &a.params;
        if p.bool_or("twosided", false)? {
            return Err(a.loc.err("two-sided area lights are not supported (emission is from the front side only)"));
        }
        if p.has("filename") {
            return Err(a.loc.err("image-textured area lights (\"filename\") are not supported"));
        }
        if p.float_or("power", -1.0)? > 0.0 {
            return Err(a.loc.err("area lights given by \"power\" are not supported (give L and scale)"));
        }
        let l = match p.spectrum("L", false)? {
            Some((v, at)) => emission(v, at)?,
            None => Rgb::ONE,
        };
        let scale = p.float_or("scale", 1.0)?;
        self.warnings.extend(p.unused("AreaLightSource \"diffuse\""));
        Ok(l * scale * self.imaging_ratio)
    }
}
