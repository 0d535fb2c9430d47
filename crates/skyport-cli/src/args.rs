//! Parsing and checking what several commands take from the command line: strategy and
//! portal-pick names, `--portal` corners, the scene of `render`, and image sizes.

use anyhow::{bail, Context, Result};
use skyport::demo::demo_scene;
use skyport::glam::Vec3;
use skyport::integrator::{DomeStrategy, PortalPick};
use skyport::scene::description::{PortalDesc, SceneDescription};
use skyport::scene::load::{load_scene, CameraSpec, EnvSpec, SceneLoadOptions};
use skyport::Diagnostic;

use crate::commands::render::RenderArgs;

/// Parses a `--dome-sampling` name.
pub fn parse_strategy(s: &str) -> Result<DomeStrategy, String> {
    DomeStrategy::from_name(s).ok_or_else(|| {
        let names: Vec<_> = DomeStrategy::ALL.iter().map(|s| s.name()).collect();
        format!("unknown dome sampling '{s}' (one of: {})", names.join(", "))
    })
}

/// Parses a `--portal-pick` name.
pub fn parse_pick(s: &str) -> Result<PortalPick, String> {
    match s {
        "uniform" => Ok(PortalPick::Uniform),
        "solid-angle" => Ok(PortalPick::SolidAngle),
        "radiance" => Ok(PortalPick::SolidAngleRadiance),
        _ => Err(format!("unknown portal pick '{s}' (one of: uniform, solid-angle, radiance)")),
    }
}

/// Parses `--portal`'s twelve comma-separated numbers.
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

/// The scene description with the command line's portals added.
pub fn load_description(args: &RenderArgs) -> Result<SceneDescription> {
    let mut desc = load_scene_file(args)?;
    for (i, p) in args.portal.iter().enumerate() {
        desc.portals.push(parse_portal(p, i)?);
    }
    Ok(desc)
}

/// The scene description of a render: its file, or the demo.
fn load_scene_file(args: &RenderArgs) -> Result<SceneDescription> {
    if args.demo {
        let (w, h) = (args.width.unwrap_or(320), args.height.unwrap_or(240));
        return Ok(demo_scene(w, h));
    }
    let path = args.scene.as_ref().context("no scene given")?;
    let mut defaults = Vec::new();
    for d in &args.define {
        let Some((k, v)) = d.split_once('=') else { bail!("-D expects NAME=VALUE, got '{d}'") };
        defaults.push((k.trim().to_string(), v.trim().to_string()));
    }
    let env = match &args.env {
        Some(e) => Some(match e.to_str() {
            Some(text) => EnvSpec::parse(text).map_err(anyhow::Error::msg)?,
            None => EnvSpec::File(e.clone()),
        }),
        None => None,
    };
    let camera = args.camera.as_deref().map(CameraSpec::parse).transpose().map_err(anyhow::Error::msg)?;
    Ok(load_scene(path, &SceneLoadOptions { defaults, env, camera })?)
}

/// Largest image side and pixel count we accept from the command line.
pub const MAX_SIDE: u32 = 32768;
/// Largest pixel count.
pub const MAX_PIXELS: u64 = 1 << 28;

/// Checks an image size against [`MAX_SIDE`] and [`MAX_PIXELS`].
pub fn check_resolution(w: u32, h: u32) -> Result<()> {
    if w == 0 || h == 0 || w > MAX_SIDE || h > MAX_SIDE || w as u64 * h as u64 > MAX_PIXELS {
        bail!("resolution {w}x{h} is outside 1..={MAX_SIDE} per side or {MAX_PIXELS} pixels");
    }
    Ok(())
}
