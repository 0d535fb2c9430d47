//! Which scene to render and what to change in it: a scene file in any format `skyport`
//! reads (Mitsuba XML, pbrt-v4, an OBJ/PLY/glTF mesh, see `skyport_loaders::load_scene`) or the
//! built-in demo, with `--env`, `--camera`, `-D`, `--width/--height`, `--max-depth`,
//! `--portal` and `--accel`. `render`, `bench` and `reference` take [`SceneArgs`]; `demo`
//! takes [`SceneOptions`] with its own optional scene file.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use clap::Args;
use skyport::demo::demo_scene;
use skyport::geometry::AccelKind;
use skyport::glam::Vec3;
use skyport::description::{PortalDesc, SceneDescription};
use skyport_loaders::load::{dome_from_env, load_scene, CameraSpec, EnvSpec, SceneLoadOptions};
use skyport::scene::{BuildOptions, Scene};
use skyport::Diagnostic;

/// Size of the demo scene in `render`, `bench` and `reference` when `--width`/`--height`
/// are not given.
pub const DEMO_SIZE: (u32, u32) = (320, 240);
/// Largest image side we accept from the command line.
pub const MAX_SIDE: u32 = 32768;
/// Largest pixel count we accept from the command line.
pub const MAX_PIXELS: u64 = 1 << 28;

/// A scene file or the built-in demo, and what to change in it.
#[derive(Args, Debug)]
pub struct SceneArgs {
    /// The scene file: Mitsuba XML (0.6 or 3.x dialect), pbrt-v4 (.pbrt), or a mesh (.obj, .ply, .gltf, .glb; light it with --env).
    #[arg(required_unless_present = "demo")]
    pub scene: Option<PathBuf>,
    /// Use the built-in demo scene (a room lit through a skylight) instead of a file.
    #[arg(long, conflicts_with = "scene")]
    pub demo: bool,
    /// What to change in the scene.
    #[command(flatten)]
    pub options: SceneOptions,
}

impl SceneArgs {
    /// The scene file, or `None` for the demo.
    pub fn file(&self) -> Option<&Path> {
        self.scene.as_deref().filter(|_| !self.demo)
    }

    /// Loads and builds the scene (the demo at [`DEMO_SIZE`] unless resized); prints its warnings.
    pub fn build(&self) -> Result<Scene> {
        self.options.build(self.file(), DEMO_SIZE)
    }

    /// A short name for output folders and files, see [`stem`].
    pub fn stem(&self) -> String {
        stem(self.file())
    }

    /// What determines the scene's image, see [`SceneOptions::identity`].
    pub fn identity(&self) -> Vec<(String, String)> {
        self.options.identity(self.file())
    }
}

/// What the command line changes in a scene.
#[derive(Args, Debug)]
pub struct SceneOptions {
    /// Image width in pixels (overrides the scene's film; give with --height).
    #[arg(long, requires = "height")]
    pub width: Option<u32>,
    /// Image height in pixels.
    #[arg(long, requires = "width")]
    pub height: Option<u32>,
    /// Longest path (Mitsuba's max_depth: 1 = emitters only, 2 = direct light, -1 = unbounded).
    #[arg(long, allow_negative_numbers = true)]
    pub max_depth: Option<i32>,
    /// The dome: a lat-long image FILE or constant:R (constant:R,G,B); replaces the scene's
    /// environment (or stands in for `sunsky`) and lights plain .obj/.ply/.gltf/.glb meshes.
    #[arg(long, value_name = "FILE|constant:R")]
    pub env: Option<PathBuf>,
    /// Camera as eye,target,up,fov (ten numbers, vertical fov in degrees); replaces the scene's.
    #[arg(long, value_name = "EYE,TARGET,UP,FOV", allow_negative_numbers = true)]
    pub camera: Option<String>,
    /// Set a scene <default> parameter (Mitsuba XML), e.g. -D spp=16.
    #[arg(short = 'D', value_name = "NAME=VALUE")]
    pub define: Vec<String>,
    /// Add a portal: four corners x0,y0,z0,...,x3,y3,z3, counter-clockwise seen from inside
    /// (normal into the room). May be repeated.
    #[arg(long, value_name = "12 NUMBERS", allow_negative_numbers = true)]
    pub portal: Vec<String>,
    /// Acceleration structure: bvh (default: skyport's SIMD BVH, pure Rust), obvhs (obvhs's
    /// CWBVH, pure Rust) or embree (a build with `--features embree`, which needs
    /// libembree-dev).
    #[arg(long, default_value = "bvh")]
    pub accel: AccelKind,
}

impl SceneOptions {
    /// Loads `file` (`None`: the demo scene, `demo_size` unless resized), applies the options,
    /// builds the scene and prints its warnings.
    pub fn build(&self, file: Option<&Path>, demo_size: (u32, u32)) -> Result<Scene> {
        let size = self.size()?;
        let mut desc = match file {
            Some(path) => load_scene(path, &self.load_options()?)?,
            None => self.demo(size.unwrap_or(demo_size))?,
        };
        for (i, p) in self.portal.iter().enumerate() {
            desc.portals.push(parse_portal(p, i)?);
        }
        if let Some((w, h)) = size {
            desc.film.width = w;
            desc.film.height = h;
            desc.film.crop = None;
        }
        if let Some(d) = self.max_depth {
            desc.integrator.max_depth = d;
        }
        let scene = Scene::build(desc, &BuildOptions { accel: self.accel })?;
        for w in &scene.warnings {
            eprintln!("warning: {w}");
        }
        Ok(scene)
    }

    /// What determines the scene's image, as `(key, value)` pairs (`scene` where the scene's
    /// own value is kept): the file (canonical) or `demo`, the size, the `-D` parameters, the
    /// dome, the camera, the added portals, the path depth and the accelerator.
    pub fn identity(&self, file: Option<&Path>) -> Vec<(String, String)> {
        let canonical = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf()).display().to_string();
        let env = match &self.env {
            Some(e) if e.to_str().is_some_and(|t| t.starts_with("constant:")) => e.display().to_string(),
            Some(e) => canonical(e),
            None => "scene".into(),
        };
        let size = match (self.width, self.height) {
            (Some(w), Some(h)) => format!("{w}x{h}"),
            _ => "scene".into(),
        };
        let pairs = [
            ("scene", file.map_or("demo".into(), canonical)),
            ("size", size),
            ("defines", self.define.join(" ")),
            ("env", env),
            ("camera", self.camera.clone().unwrap_or_else(|| "scene".into())),
            ("portals", self.portal.join(" ")),
            ("max_depth", self.max_depth.map_or("scene".into(), |d| d.to_string())),
            ("accel", self.accel.name().into()),
        ];
        pairs.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
    }

    /// `--width`/`--height`, checked.
    fn size(&self) -> Result<Option<(u32, u32)>> {
        let (Some(w), Some(h)) = (self.width, self.height) else { return Ok(None) };
        check_resolution(w, h)?;
        Ok(Some((w, h)))
    }

    /// `-D`, `--env` and `--camera` as the loaders take them.
    fn load_options(&self) -> Result<SceneLoadOptions> {
        let mut defaults = Vec::new();
        for d in &self.define {
            let Some((k, v)) = d.split_once('=') else { bail!("-D expects NAME=VALUE, got '{d}'") };
            defaults.push((k.trim().to_string(), v.trim().to_string()));
        }
        let env = match &self.env {
            Some(e) => Some(match e.to_str() {
                Some(text) => EnvSpec::parse(text)?,
                None => EnvSpec::File(e.clone()),
            }),
            None => None,
        };
        let camera = self.camera.as_deref().map(CameraSpec::parse).transpose()?;
        Ok(SceneLoadOptions { defaults, env, camera })
    }

    /// The demo scene of `size`, with `--env` and `--camera` applied as `load_scene` applies
    /// them to a file.
    fn demo(&self, (width, height): (u32, u32)) -> Result<SceneDescription> {
        let options = self.load_options()?;
        let mut desc = demo_scene(width, height);
        if let Some(env) = &options.env {
            desc.dome = Some(dome_from_env(env)?);
        }
        if let Some(camera) = &options.camera {
            desc.camera = camera.camera().map_err(|e| anyhow!("--camera: {e}"))?;
        }
        if !options.defaults.is_empty() {
            eprintln!("warning: -D sets Mitsuba <default> parameters: it has no effect on the demo scene");
        }
        Ok(desc)
    }
}

/// A short name for output folders and files: the scene file's stem, after its folder's name
/// when the stem is a generic `scene...` (`sponza/scene-with-portals.xml` gives
/// `sponza-scene-with-portals`), or `demo`.
pub fn stem(file: Option<&Path>) -> String {
    let Some(path) = file else { return "demo".into() };
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into());
    let folder = std::fs::canonicalize(path).ok().and_then(|p| p.parent()?.file_name().map(|n| n.to_string_lossy().into_owned()));
    match folder {
        Some(folder) if stem.starts_with("scene") => format!("{folder}-{stem}"),
        _ => stem,
    }
}

/// Parses `--portal`'s twelve comma-separated numbers (the `index`-th `--portal`).
fn parse_portal(text: &str, index: usize) -> Result<PortalDesc> {
    let values: Vec<f32> = text
        .split(',')
        .map(|v| v.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--portal '{text}': not a list of numbers"))?;
    if values.len() != 12 || values.iter().any(|v| !v.is_finite()) {
        bail!("--portal '{text}': expected 12 finite numbers (four corners x,y,z), got {}", values.len());
    }
    let c = |i: usize| Vec3::new(values[3 * i], values[3 * i + 1], values[3 * i + 2]);
    Ok(PortalDesc { corners: [c(0), c(1), c(2), c(3)], origin: Diagnostic::new("command line", None, format!("--portal #{}", index + 1)) })
}

/// Checks an image size from the command line against [`MAX_SIDE`] and [`MAX_PIXELS`].
pub fn check_resolution(w: u32, h: u32) -> Result<()> {
    if w == 0 || h == 0 || w > MAX_SIDE || h > MAX_SIDE || w as u64 * h as u64 > MAX_PIXELS {
        bail!("resolution {w}x{h} is outside 1..={MAX_SIDE} per side or {MAX_PIXELS} pixels");
    }
    Ok(())
}
