//! Mitsuba XML scene loader (the 0.6 and 3.x dialects) producing a [`SceneDescription`].
//!
//! Loading runs in three steps: (1) the XML is read with its includes, parameters substituted
//! and every plugin interpreted, so that mistakes in the XML are reported before any mesh is
//! read; (2) all mesh and image files are read in parallel (rayon), each image file once per
//! encoding; (3) the description is assembled. Every error and warning names the file and line.
//!
//! Supported: sensor `perspective` (`thinlens` as a pinhole), film `hdrfilm`, rfilter `box` and
//! `gaussian`, sampler `independent` (stratified and low-discrepancy ones as the Owen-scrambled
//! Sobol sampler, others as independent; all with their sample count), integrator `path` (others:
//! their `max_depth`); shapes `obj`, `ply`, `rectangle`, `cube`, `sphere`; BSDFs `diffuse`,
//! `roughdiffuse` (as Lambertian), `conductor`, `roughconductor`, `dielectric`,
//! `roughdielectric`, `thindielectric`, `plastic`, `roughplastic`, `principled`,
//! `principledthin`, `blendbsdf`, `twosided`, `mask`, `normalmap`, `bumpmap`; texture `bitmap`; emitters `constant`, `envmap`, `area`, `portal`
//! (Mitsuba 3 PR #1953 syntax) and `sunsky` (only replaced through [`LoadOptions::env_override`]).

mod bsdf;
mod emitters;
mod sensor;
mod shapes;
mod values;
mod xml;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Mat4;
use rayon::prelude::*;

use self::emitters::DomePlan;
use self::shapes::Shape;
use self::values::{Ids, Props};
use self::xml::Elem;
use skyport::image_io::{read_image_channels, ColorEncoding, DecodedImage};
use skyport::materials::{Bitmap, Material, MaterialId, Texture};
use skyport::description::{DomeDesc, IntegratorDesc, MeshDesc, PortalDesc, SceneDescription, SphereDesc};
use skyport::spectrum::luminance;
use skyport::{Diagnostic, Rgb, SceneError};

/// Options of [`load`].
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// Parameter values that override the scene's `<default>`s (the CLI's `-D name=value`).
    pub defaults: Vec<(String, String)>,
    /// An environment map that replaces the scene's dome: the `envmap` file (its scale and
    /// rotation kept), a `constant` or `sunsky` emitter (with a warning), or is added where the
    /// scene has none.
    pub env_override: Option<PathBuf>,
}

/// Loads a Mitsuba XML scene.
pub fn load(path: &Path, options: &LoadOptions) -> Result<SceneDescription, SceneError> {
    let mut ctx = xml::ParseContext::new(&options.defaults);
    let root = xml::parse_scene_file(path, &mut ctx)?;
    let mut ids = Ids::new();
    values::collect_ids(&root, &mut ids)?;
    let mut warnings = std::mem::take(&mut ctx.warnings);
    warnings.extend(ctx.unused_cli_params(path));

    let mut b = Builder::new(ids, warnings, options, path);

    // Step 1: interpret the XML.
    let mut integrator: Option<(IntegratorDesc, &Elem)> = None;
    let mut sensor = None;
    let mut jobs = Vec::new();
    let mut spheres: Vec<SphereDesc> = Vec::new();
    let mut portal_weight = None;
    let scene_props = Props::new_values_only(&root, &mut b.warnings)?;
    for child in &root.children {
        match child.tag.as_str() {
            "integrator" => {
                let desc = b.integrator(child)?;
                match integrator {
                    Some((_, first)) => b.warnings.push(child.diag(format!(
                        "more than one <integrator>: using the first one (line {})",
                        first.line
                    ))),
                    None => integrator = Some((desc, child)),
                }
            }
            "sensor" => {
                let s = b.sensor(child)?;
                match sensor {
                    Some((_, first)) => b.warnings.push(child.diag(format!(
                        "more than one <sensor>: using the first one (line {})",
                        first
                    ))),
                    None => sensor = Some((s, child.line)),
                }
            }
            "bsdf" => {
                b.material_id(child)?;
            }
            "texture" => {
                // Built where it is referenced (the use decides colour or opacity).
                child.req_attr("type")?;
            }
            "shape" => match b.shape(child)? {
                Shape::Mesh(job) => jobs.push(job),
                Shape::Sphere(s) => spheres.push(s),
            },
            "emitter" => b.emitter(child)?,
            "medium" | "phase" | "volume" => {
                b.warnings.push(child.diag(format!("{}: participating media are not supported, ignored", child.describe())))
            }
            "shapegroup" | "instance" => {
                return Err(child.err(format!("<{}> (instancing) is not supported", child.tag)))
            }
            t if values::VALUE_TAGS.contains(&t) => {}
            "ref" => return Err(child.err("<ref> is not allowed directly inside <scene>")),
            other => return Err(child.err(format!("unknown element <{other}>"))),
        }
    }
    if let Some(v) = scene_props.float("portal_weight")? {
        if !(0.0..=1.0).contains(&v) {
            let at = root.children.iter().find(|c| c.attr("name") == Some("portal_weight")).unwrap_or(&root);
            return Err(at.err(format!("portal_weight {v} must be in [0, 1]")));
        }
        portal_weight = Some(v);
    }
    scene_props.finish(&mut b.warnings)?;

    let (sensor, _) = sensor.ok_or_else(|| root.err("scene has no <sensor> (a perspective camera is needed)"))?;
    if jobs.is_empty() && spheres.is_empty() {
        return Err(root.err("scene has no shapes"));
    }
    let dome = b.dome_request()?;

    // Step 2: read meshes and images in parallel.
    let requests = std::mem::take(&mut b.textures);
    let (meshes, images) = rayon::join(
        || jobs.into_par_iter().map(shapes::ShapeJob::run).collect::<Vec<_>>(),
        || requests.load(),
    );
    let meshes: Vec<MeshDesc> = meshes.into_iter().collect::<Result<_, _>>()?;
    let (images, image_warnings) = images?;
    b.warnings.extend(image_warnings);

    // Step 3: assemble.
    let mut materials = std::mem::take(&mut b.materials);
    resolve_textures(&mut materials, &images);
    let dome = dome.map(|d| match d {
        DomeDesc::EnvMap { image, scale, to_world, source } => DomeDesc::EnvMap {
            image: images.get(&(Arc::as_ptr(&image) as usize)).cloned().unwrap_or(image),
            scale,
            to_world,
            source,
        },
        other => other,
    });

    let scene = SceneDescription {
        source: path.to_path_buf(),
        camera: sensor.camera,
        film: sensor.film,
        spp: sensor.spp,
        integrator: integrator.map(|(d, _)| d).unwrap_or_default(),
        materials,
        meshes,
        spheres,
        dome,
        portals: b.portals,
        portal_weight,
        sampler: sensor.sampler,
        warnings: b.warnings,
    };
    Ok(scene)
}

/// One BSDF read from a file of its own, with the loader's warnings.
#[derive(Clone, Debug)]
pub struct LoadedBsdf {
    /// The material, its textures read.
    pub material: Material,
    /// What the loader approximated or ignored.
    pub warnings: Vec<Diagnostic>,
}

/// Loads a file whose root is one `<bsdf version="...">` element (either dialect), as Mitsuba
/// 3's `load_file` loads a single plugin; texture files are relative to it.
pub fn load_bsdf(path: &Path) -> Result<LoadedBsdf, SceneError> {
    let mut ctx = xml::ParseContext::new(&[]);
    let root = xml::parse_bsdf_file(path, &mut ctx)?;
    let mut ids = Ids::new();
    values::collect_ids(&root, &mut ids)?;
    let options = LoadOptions::default();
    let mut b = Builder::new(ids, std::mem::take(&mut ctx.warnings), &options, path);
    let id = b.material_id(&root.children[0])?;
    let (images, image_warnings) = std::mem::take(&mut b.textures).load()?;
    b.warnings.extend(image_warnings);
    let mut materials = std::mem::take(&mut b.materials);
    resolve_textures(&mut materials, &images);
    Ok(LoadedBsdf { material: materials.swap_remove(id as usize), warnings: b.warnings })
}

/// Replaces every image placeholder of `materials` with the image read for it.
fn resolve_textures(materials: &mut [Material], images: &HashMap<usize, Arc<Bitmap>>) {
    for m in materials {
        bsdf::for_each_texture(m, &mut |t| {
            if let Texture::Bitmap(placeholder) = t {
                if let Some(real) = images.get(&(Arc::as_ptr(placeholder) as usize)) {
                    *placeholder = real.clone();
                }
            }
        });
    }
}

/// How a bitmap's channels become a texture.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) enum TexMode {
    /// Colour as stored.
    Rgb,
    /// Grey: the luminance of the colour (Mitsuba's scalar use of an RGB texture, e.g. opacity).
    Luminance,
    /// Grey: one channel (0 = R, 1 = G, 2 = B, 3 = alpha), Mitsuba 0.6's `channel`.
    Channel(usize),
}

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct TexKey {
    path: PathBuf,
    encoding: ColorEncoding,
    mode: TexMode,
}

struct TexRequest {
    key: TexKey,
    placeholder: Arc<Bitmap>,
    origin: Diagnostic,
}

/// Images to read in step 2; each is stood in for by a unique empty placeholder bitmap.
#[derive(Default)]
pub(super) struct TextureRequests {
    list: Vec<TexRequest>,
    index: HashMap<TexKey, usize>,
}

impl TextureRequests {
    fn request(&mut self, path: PathBuf, encoding: ColorEncoding, mode: TexMode, origin: Diagnostic) -> Arc<Bitmap> {
        let path = std::fs::canonicalize(&path).unwrap_or(path);
        let key = TexKey { path, encoding, mode };
        if let Some(&i) = self.index.get(&key) {
            return self.list[i].placeholder.clone();
        }
        let placeholder = Arc::new(Bitmap::new(0, 0, Vec::new()));
        self.index.insert(key.clone(), self.list.len());
        self.list.push(TexRequest { key, placeholder: placeholder.clone(), origin });
        placeholder
    }

    /// Decodes every (file, encoding) once, in parallel, then derives the requested channels.
    /// Returns placeholder address -> image, and warnings.
    #[allow(clippy::type_complexity)]
    fn load(self) -> Result<(HashMap<usize, Arc<Bitmap>>, Vec<Diagnostic>), SceneError> {
        let mut files: Vec<(PathBuf, ColorEncoding)> = Vec::new();
        let mut first_use: HashMap<(PathBuf, ColorEncoding), usize> = HashMap::new();
        for (i, r) in self.list.iter().enumerate() {
            let k = (r.key.path.clone(), r.key.encoding);
            if !first_use.contains_key(&k) {
                first_use.insert(k.clone(), i);
                files.push(k);
            }
        }
        let decoded: Vec<Result<DecodedImage, SceneError>> = files
            .par_iter()
            .map(|(path, enc)| {
                read_image_channels(path, *enc).map_err(|e| {
                    let o = &self.list[first_use[&(path.clone(), *enc)]].origin;
                    let msg = if o.file == e.path() { e.message_without_path() } else { e.to_string() };
                    SceneError::new(&o.file, o.line, msg)
                })
            })
            .collect();
        let mut by_file: HashMap<(PathBuf, ColorEncoding), DecodedImage> = HashMap::new();
        for (k, d) in files.into_iter().zip(decoded) {
            by_file.insert(k, d?);
        }
        let mut out = HashMap::new();
        let mut warnings = Vec::new();
        for r in &self.list {
            let img = &by_file[&(r.key.path.clone(), r.key.encoding)];
            let at = |msg: String| SceneError::new(&r.origin.file, r.origin.line, msg);
            let bitmap = match r.key.mode {
                TexMode::Rgb => img.rgb.clone(),
                TexMode::Luminance => {
                    if img.alpha.is_some() {
                        warnings.push(Diagnostic::new(
                            &r.origin.file,
                            r.origin.line,
                            format!(
                                "{}: opacity taken from the colour's luminance, as Mitsuba does; the image's alpha \
                                 channel is ignored (add <string name=\"channel\" value=\"a\"/> to use it)",
                                r.key.path.display()
                            ),
                        ));
                    }
                    grey(&img.rgb, luminance)
                }
                TexMode::Channel(3) => match &img.alpha {
                    Some(a) => a.clone(),
                    None => return Err(at(format!("{}: image has no alpha channel", r.key.path.display()))),
                },
                TexMode::Channel(c) => grey(&img.rgb, |t: Rgb| t[c]),
            };
            out.insert(Arc::as_ptr(&r.placeholder) as usize, Arc::new(bitmap));
        }
        Ok((out, warnings))
    }
}

fn grey(b: &Bitmap, f: impl Fn(Rgb) -> f32) -> Bitmap {
    b.map(|t| Rgb::splat(f(t)))
}

/// State while interpreting a scene's elements.
pub(super) struct Builder<'a> {
    ids: Ids<'a>,
    warnings: Vec<Diagnostic>,
    materials: Vec<Material>,
    material_memo: HashMap<*const Elem, MaterialId>,
    /// BSDF elements being built (to refuse reference cycles).
    building: Vec<*const Elem>,
    default_material: Option<MaterialId>,
    textures: TextureRequests,
    options: &'a LoadOptions,
    scene_dir: PathBuf,
    dome: Option<DomePlan<'a>>,
    portals: Vec<PortalDesc>,
}

impl<'a> Builder<'a> {
    /// A builder with nothing built yet for the file at `path`.
    fn new(ids: Ids<'a>, warnings: Vec<Diagnostic>, options: &'a LoadOptions, path: &Path) -> Self {
        Builder {
            ids,
            warnings,
            materials: Vec::new(),
            material_memo: HashMap::new(),
            building: Vec::new(),
            default_material: None,
            textures: TextureRequests::default(),
            options,
            scene_dir: path.parent().unwrap_or(Path::new(".")).to_path_buf(),
            dome: None,
            portals: Vec::new(),
        }
    }

    /// Resolves a file name written in element `at`: relative to that element's file, then to
    /// the main scene's folder. A missing file is an error naming `at`.
    fn resolve_file(&self, at: &Elem, filename: &str, what: &str) -> Result<PathBuf, SceneError> {
        let own = at.dir().join(filename);
        if own.is_file() {
            return Ok(own);
        }
        let from_scene = self.scene_dir.join(filename);
        if from_scene.is_file() {
            return Ok(from_scene);
        }
        Err(at.err(format!("{what} file not found: {}", own.display())))
    }

    /// The dome to build, with `--env` applied; its image is requested for step 2.
    fn dome_request(&mut self) -> Result<Option<DomeDesc>, SceneError> {
        let env = self.options.env_override.clone();
        let plan = self.dome.take();
        let (file, scale, to_world, origin_line) = match (plan, env) {
            (None, None) => return Ok(None),
            (Some(DomePlan::Constant { radiance, .. }), None) => return Ok(Some(DomeDesc::Constant { radiance })),
            (Some(DomePlan::SunSky { elem }), None) => {
                return Err(elem.err(format!(
                    "sunsky is not supported: pass --env FILE (e.g. {})",
                    suggest_env(elem.dir())
                )))
            }
            (Some(DomePlan::EnvMap { filename: Some(filename), scale, to_world, elem }), None) => (filename, scale, to_world, Some(elem)),
            (Some(DomePlan::EnvMap { filename: None, elem, .. }), None) => {
                return Err(elem.err("<emitter type=\"envmap\"> is missing the \"filename\" parameter"))
            }
            (Some(DomePlan::EnvMap { scale, to_world, elem, .. }), Some(env)) => (env, scale, to_world, Some(elem)),
            (Some(DomePlan::SunSky { elem }), Some(env)) => {
                self.warnings.push(elem.diag(format!(
                    "sunsky is not supported: replaced by the environment map {} (--env)",
                    env.display()
                )));
                (env, 1.0, Mat4::IDENTITY, Some(elem))
            }
            (Some(DomePlan::Constant { elem, .. }), Some(env)) => {
                self.warnings.push(elem.diag(format!(
                    "constant emitter replaced by the environment map {} (--env)",
                    env.display()
                )));
                (env, 1.0, Mat4::IDENTITY, Some(elem))
            }
            (None, Some(env)) => (env, 1.0, Mat4::IDENTITY, None),
        };
        if !file.is_file() {
            return Err(match (origin_line, &self.options.env_override) {
                (_, Some(env)) => SceneError::new(env, None, "environment map given with --env not found"),
                (Some(e), None) => e.err(format!("environment map file not found: {}", file.display())),
                (None, None) => unreachable!("no dome without a plan or --env"),
            });
        }
        let origin = match origin_line {
            Some(e) => e.diag(""),
            None => Diagnostic::new(&file, None, ""),
        };
        let image = self.textures.request(file.clone(), ColorEncoding::Auto, TexMode::Rgb, origin);
        Ok(Some(DomeDesc::EnvMap { image, scale, to_world, source: file }))
    }
}

/// A concrete `--env` suggestion: an `.hdr` in a sibling `env/` folder, if there is one.
fn suggest_env(scene_dir: &Path) -> String {
    const PREFERRED: &str = "kloofendal_48d_partly_cloudy_puresky_1k.hdr";
    let env_dir = match scene_dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.join("env"),
        _ => scene_dir.join("../env"),
    };
    if env_dir.join(PREFERRED).is_file() {
        return env_dir.join(PREFERRED).display().to_string();
    }
    if let Ok(entries) = std::fs::read_dir(&env_dir) {
        let mut hdrs: Vec<PathBuf> =
            entries.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|x| x == "hdr")).collect();
        hdrs.sort();
        if let Some(h) = hdrs.first() {
            return h.display().to_string();
        }
    }
    format!("../shared/scenes/env/{PREFERRED}")
}
