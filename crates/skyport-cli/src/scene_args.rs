//! The scene options that `bench` and `reference` share: a scene file or the built-in
//! demo, its size and `<default>` parameters, and the acceleration structure.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use skyport::demo::demo_scene;
use skyport::geometry::AccelKind;
use skyport::scene::mitsuba::{self, LoadOptions};
use skyport::scene::{BuildOptions, Scene};

/// Size of the demo scene when `--width`/`--height` are not given.
const DEMO_SIZE: (u32, u32) = (320, 240);

/// Which scene to render.
#[derive(Args, Debug)]
pub struct SceneArgs {
    /// The scene file (Mitsuba XML, 0.6 or 3.x dialect).
    #[arg(required_unless_present = "demo")]
    pub scene: Option<PathBuf>,
    /// Use the built-in demo scene (a room lit through a skylight) instead of a file.
    #[arg(long, conflicts_with = "scene")]
    pub demo: bool,
    /// Image width in pixels (overrides the scene's film; give with --height).
    #[arg(long, requires = "height")]
    pub width: Option<u32>,
    /// Image height in pixels.
    #[arg(long, requires = "width")]
    pub height: Option<u32>,
    /// Set a scene <default> parameter, e.g. -D resx=320.
    #[arg(short = 'D', value_name = "NAME=VALUE")]
    pub define: Vec<String>,
    /// Acceleration structure: obvhs (default) or embree (a build with `--features embree`).
    #[arg(long, default_value = "obvhs")]
    pub accel: AccelKind,
}

impl SceneArgs {
    /// Loads and builds the scene; prints its warnings.
    pub fn build(&self) -> Result<Scene> {
        let mut desc = if self.demo {
            let (w, h) = (self.width.unwrap_or(DEMO_SIZE.0), self.height.unwrap_or(DEMO_SIZE.1));
            crate::args::check_resolution(w, h)?;
            demo_scene(w, h)
        } else {
            let path = self.scene.as_ref().context("no scene given")?;
            mitsuba::load(path, &LoadOptions { defaults: self.defines()?, env_override: None })?
        };
        if let (Some(w), Some(h)) = (self.width, self.height) {
            crate::args::check_resolution(w, h)?;
            desc.film.width = w;
            desc.film.height = h;
            desc.film.crop = None;
        }
        let scene = Scene::build(desc, &BuildOptions { accel: self.accel })?;
        for w in &scene.warnings {
            eprintln!("warning: {w}");
        }
        Ok(scene)
    }

    /// A short name for output folders and files: the scene file's stem, after its folder's
    /// name when the stem is a generic `scene...` (`sponza/scene-with-portals.xml` gives
    /// `sponza-scene-with-portals`), or `demo`.
    pub fn stem(&self) -> String {
        let Some(path) = self.scene.as_ref().filter(|_| !self.demo) else { return "demo".into() };
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into());
        let folder = std::fs::canonicalize(path).ok().and_then(|p| p.parent()?.file_name().map(|n| n.to_string_lossy().into_owned()));
        match folder {
            Some(folder) if stem.starts_with("scene") => format!("{folder}-{stem}"),
            _ => stem,
        }
    }

    /// What determines the scene's image, as `(key, value)` pairs: the (canonical) file or
    /// `demo`, the `-D` parameters, the size override and the accelerator.
    pub fn identity(&self) -> Vec<(&'static str, String)> {
        let scene = match &self.scene {
            Some(p) if !self.demo => std::fs::canonicalize(p).unwrap_or_else(|_| p.clone()).display().to_string(),
            _ => "demo".into(),
        };
        let size = match (self.width, self.height) {
            (Some(w), Some(h)) => format!("{w}x{h}"),
            _ => "scene".into(),
        };
        vec![("scene", scene), ("defines", self.define.join(" ")), ("size", size), ("accel", self.accel.name().into())]
    }

    fn defines(&self) -> Result<Vec<(String, String)>> {
        self.define
            .iter()
            .map(|d| match d.split_once('=') {
                Some((k, v)) => Ok((k.trim().to_string(), v.trim().to_string())),
                None => bail!("-D expects NAME=VALUE, got '{d}'"),
            })
            .collect()
    }
}
