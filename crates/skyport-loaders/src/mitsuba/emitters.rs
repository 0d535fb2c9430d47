//! Scene-level emitters: `constant` and `envmap` domes, `portal` rectangles, `sunsky`
//! (replaced by `--env` or refused), and emitter types that are ignored with a warning.

use std::path::PathBuf;

use glam::{Mat3, Mat4, Vec3};

use super::values::Props;
use super::xml::Elem;
use super::Builder;
use skyport::description::PortalDesc;
use skyport::{Rgb, SceneError};

/// The environment as written in the scene, before `--env` is applied.
pub(super) enum DomePlan<'a> {
    Constant { radiance: Rgb, elem: &'a Elem },
    EnvMap { filename: Option<PathBuf>, scale: f32, to_world: Mat4, elem: &'a Elem },
    SunSky { elem: &'a Elem },
}

impl DomePlan<'_> {
    pub(super) fn elem(&self) -> &Elem {
        match self {
            DomePlan::Constant { elem, .. } | DomePlan::EnvMap { elem, .. } | DomePlan::SunSky { elem } => elem,
        }
    }
}

impl<'a> Builder<'a> {
    pub(super) fn emitter(&mut self, e: &'a Elem) -> Result<(), SceneError> {
        let ty = e.req_attr("type")?;
        let p = Props::new(e, &self.ids, &mut self.warnings)?;
        let plan = match ty {
            "constant" => {
                let radiance = p.color("radiance")?.unwrap_or(Rgb::ONE);
                if radiance.min_element() < 0.0 {
                    return Err(e.err("constant emitter radiance must not be negative"));
                }
                Some(DomePlan::Constant { radiance, elem: e })
            }
            "envmap" => {
                let filename = match p.string("filename")? {
                    Some((f, at)) => {
                        if self.options.env_override.is_some() {
                            None // replaced: the scene's file need not exist
                        } else {
                            Some(self.resolve_file(at, f, "environment map")?)
                        }
                    }
                    None if self.options.env_override.is_some() => None,
                    None => return Err(e.err("<emitter type=\"envmap\"> is missing the \"filename\" parameter")),
                };
                let scale = p.float_or("scale", 1.0)?;
                if scale < 0.0 {
                    return Err(e.err("envmap scale must not be negative"));
                }
                let to_world = p.transform("to_world")?.map_or(Mat4::IDENTITY, |(m, _)| m);
                p.ignore(&["gamma", "cache", "filter_type", "mipmap_filter_type"]);
                Some(DomePlan::EnvMap { filename, scale, to_world, elem: e })
            }
            "sunsky" | "sun" | "sky" => {
                p.ignore_all();
                if let Some(DomePlan::SunSky { .. }) = &self.dome {
                    // sun + sky written separately (0.6): one environment.
                    None
                } else {
                    Some(DomePlan::SunSky { elem: e })
                }
            }
            "portal" => {
                let (m, at) = p.transform("to_world")?.unwrap_or((Mat4::IDENTITY, e));
                let corners = self.portal_corners(m, at)?;
                self.portals.push(PortalDesc { corners, origin: e.diag(e.attr("id").unwrap_or("portal").to_string()) });
                None
            }
            "area" => return Err(e.err("an area emitter must be nested inside a <shape>")),
            "point" | "spot" | "directional" | "projector" | "directionalarea" => {
                p.ignore_all();
                self.warnings.push(e.diag(format!("emitter type \"{ty}\" not supported: ignored")));
                None
            }
            other => return Err(e.err(format!("unknown emitter type \"{other}\""))),
        };
        p.finish(&mut self.warnings)?;
        if let Some(plan) = plan {
            if let Some(prev) = &self.dome {
                let pe = prev.elem();
                return Err(e.err(format!(
                    "only one environment emitter (constant, envmap or sunsky) is supported; another one is at {}:{}",
                    pe.file.display(),
                    pe.line
                )));
            }
            self.dome = Some(plan);
        }
        Ok(())
    }

    /// Corners of the portal `to_world` maps the [-1, 1]^2 square onto, counter-clockwise
    /// about the inward normal (local +Z).
    fn portal_corners(&mut self, m: Mat4, at: &Elem) -> Result<[Vec3; 4], SceneError> {
        let lin = Mat3::from_mat4(m);
        let (x, y, z) = (lin.x_axis, lin.y_axis, lin.z_axis);
        let (lx, ly) = (x.length(), y.length());
        let size = lx.max(ly);
        let resolvable = |l: f32| l.is_finite() && l > 1e-6 * size;
        if size == 0.0 || !resolvable(lx) || !resolvable(ly) {
            return Err(at.err("portal: to_world is degenerate (its X or Y column is zero: the rectangle has no area)"));
        }
        let cos = x.dot(y) / (lx * ly);
        if cos.abs() > 1e-4 {
            return Err(at.err(format!(
                "portal: to_world has a shear (X and Y columns at {:.3} degrees, not 90): a portal must be a rectangle",
                cos.clamp(-1.0, 1.0).acos().to_degrees()
            )));
        }
        let n = x.cross(y) / (lx * ly);
        let corner = |u: f32, v: f32| m.transform_point3(Vec3::new(u, v, 0.0));
        let mut corners = [corner(-1.0, -1.0), corner(1.0, -1.0), corner(1.0, 1.0), corner(-1.0, 1.0)];
        let lz = z.length();
        if lz == 0.0 {
            self.warnings.push(at.diag("portal: to_world's Z column is zero; inward normal taken as X x Y"));
        } else {
            let c = z.dot(n) / lz;
            if c.abs() < 1.0 - 1e-4 {
                return Err(at.err(format!(
                    "portal: to_world's Z column (the inward normal) is not perpendicular to the rectangle ({:.3} degrees off)",
                    c.clamp(-1.0, 1.0).acos().to_degrees().min(180.0 - c.clamp(-1.0, 1.0).acos().to_degrees())
                )));
            }
            if c < 0.0 {
                self.warnings.push(at.diag(
                    "portal: to_world's Z column (inward normal) points against X x Y (mirrored matrix); \
                     corners reordered so that the normal is Z",
                ));
                corners = [corners[0], corners[3], corners[2], corners[1]];
            }
        }
        Ok(corners)
    }
}
