//! BSDF and texture plugins: `diffuse`, `roughdiffuse` (approximated), `conductor`,
//! `roughconductor`, `dielectric`, `roughdielectric`, `thindielectric`, `plastic`,
//! `roughplastic`, `principled`, `principledthin`, `blendbsdf`, and the wrappers `twosided`,
//! `mask`, `normalmap` and `bumpmap`; `bitmap` textures.

use std::sync::Arc;

use super::values::{Props, Val};
use super::xml::Elem;
use super::{Builder, TexMode};
use skyport::image_io::ColorEncoding;
use skyport::materials::{
    conductor_ior, dielectric_ior, Bitmap, Blend, Bsdf, Conductor, Dielectric, Diffuse, Material, MaterialId, Microfacet, MicrofacetKind, Perturbation, Plastic,
    ShadingMap, Texture, ThinDielectric,
};
use skyport::materials::{eta_from_specular, Principled, PrincipledThin, SamplingRates, ThinSamplingRates};
use skyport::spectrum::luminance;
use skyport::{Rgb, SceneError};

/// Every texture slot of a material, for replacing image placeholders after loading.
pub(super) fn for_each_texture(m: &mut Material, f: &mut impl FnMut(&mut Texture)) {
    if let Some(o) = &mut m.opacity {
        f(o);
    }
    match &mut m.shading {
        Some(Perturbation { map: ShadingMap::NormalMap(t), .. }) | Some(Perturbation { map: ShadingMap::BumpMap { height: t, .. }, .. }) => f(t),
        None => {}
    }
    match &mut m.bsdf {
        Bsdf::Diffuse(Diffuse { reflectance }) => f(reflectance),
        Bsdf::Conductor(c) => f(&mut c.specular_reflectance),
        Bsdf::Dielectric(Dielectric { specular_reflectance, specular_transmittance, .. })
        | Bsdf::ThinDielectric(ThinDielectric { specular_reflectance, specular_transmittance, .. }) => {
            f(specular_reflectance);
            f(specular_transmittance);
        }
        Bsdf::Plastic(m) => {
            f(&mut m.diffuse_reflectance);
            f(&mut m.specular_reflectance);
        }
        Bsdf::Blend(b) => {
            f(&mut b.weight);
            for_each_texture(&mut b.first, f);
            for_each_texture(&mut b.second, f);
        }
        Bsdf::Principled(m) => {
            for t in [
                &mut m.base_color,
                &mut m.roughness,
                &mut m.anisotropic,
                &mut m.metallic,
                &mut m.spec_trans,
                &mut m.spec_tint,
                &mut m.sheen,
                &mut m.sheen_tint,
                &mut m.flatness,
                &mut m.clearcoat,
                &mut m.clearcoat_gloss,
            ] {
                f(t);
            }
        }
        Bsdf::PrincipledThin(m) => {
            for t in [
                &mut m.base_color,
                &mut m.roughness,
                &mut m.anisotropic,
                &mut m.spec_trans,
                &mut m.spec_tint,
                &mut m.sheen,
                &mut m.sheen_tint,
                &mut m.flatness,
                &mut m.diff_trans,
                &mut m.eta,
            ] {
                f(t);
            }
        }
    }
}

impl<'a> Builder<'a> {
    /// The material of a `<bsdf>` element, built once per element.
    pub(super) fn material_id(&mut self, e: &'a Elem) -> Result<MaterialId, SceneError> {
        let key = e as *const Elem;
        if let Some(&id) = self.material_memo.get(&key) {
            return Ok(id);
        }
        let m = self.material(e)?;
        let id = self.materials.len() as MaterialId;
        self.materials.push(m);
        self.material_memo.insert(key, id);
        Ok(id)
    }

    /// Mitsuba's default for shapes without a BSDF: one-sided diffuse of albedo 0.5.
    pub(super) fn default_material(&mut self) -> MaterialId {
        *self.default_material.get_or_insert_with(|| {
            self.materials.push(Material {
                bsdf: Bsdf::Diffuse(Diffuse { reflectance: Texture::Constant(Rgb::splat(0.5)) }),
                two_sided: false,
                opacity: None,
                shading: None,
            });
            (self.materials.len() - 1) as MaterialId
        })
    }

    fn material(&mut self, e: &'a Elem) -> Result<Material, SceneError> {
        let key = e as *const Elem;
        if self.building.contains(&key) {
            return Err(e.err(format!("{} refers to itself (reference cycle)", e.describe())));
        }
        self.building.push(key);
        let m = self.material_inner(e);
        self.building.pop();
        m
    }

    fn material_inner(&mut self, e: &'a Elem) -> Result<Material, SceneError> {
        let ty = e.req_attr("type")?;
        let p = Props::new(e, &self.ids, &mut self.warnings)?;
        let plain = |bsdf| Material { bsdf, two_sided: false, opacity: None, shading: None };
        let m = match ty {
            "twosided" => {
                let inner = self.single_nested_bsdf(&p, 1)?;
                let mut m = self.material(inner)?;
                if let (Some(s), false) = (&mut m.shading, m.two_sided) {
                    // twosided(normalmap(X)): the back side sees the map mirrored.
                    s.inside_two_sided = true;
                }
                m.two_sided = true;
                m
            }
            "mask" => {
                let inner = self.single_nested_bsdf(&p, 1)?;
                let opacity = match p.get("opacity") {
                    Some(_) => self.texture(&p, "opacity", TexMode::Luminance, 1.0)?,
                    None => Texture::Constant(Rgb::splat(0.5)),
                };
                let mut m = self.material(inner)?;
                if m.opacity.is_some() {
                    return Err(e.err("<bsdf type=\"mask\">: nested masks are not supported"));
                }
                m.opacity = Some(match opacity {
                    Texture::Constant(c) => Texture::Constant(Rgb::splat(luminance(c).clamp(0.0, 1.0))),
                    t => t,
                });
                m
            }
            "bumpmap" | "normalmap" => {
                let inner = self.single_nested_bsdf(&p, 1)?;
                let map = if ty == "normalmap" {
                    match p.get("normalmap") {
                        Some(_) => ShadingMap::NormalMap(self.texture(&p, "normalmap", TexMode::Rgb, 0.5)?),
                        // Mitsuba 0.6 takes the map as an unnamed nested texture.
                        None => ShadingMap::NormalMap(self.bitmap_texture(single_nested_texture(&p)?, TexMode::Rgb)?),
                    }
                } else {
                    // Mitsuba 0.6 files scale the height by a nested `scale` texture.
                    let t = single_nested_texture(&p)?;
                    let (t, inner_scale) = if t.attr("type") == Some("scale") {
                        let q = Props::new(t, &self.ids, &mut self.warnings)?;
                        let k = q.float_or("scale", 1.0)?;
                        let nested = single_nested_texture(&q)?;
                        q.finish(&mut self.warnings)?;
                        (nested, k)
                    } else {
                        (t, 1.0)
                    };
                    let scale = p.float_or("scale", 1.0)? * inner_scale;
                    if !scale.is_finite() {
                        return Err(e.err("<bsdf type=\"bumpmap\">: \"scale\" must be finite"));
                    }
                    ShadingMap::BumpMap { height: self.bitmap_texture(t, TexMode::Luminance)?, scale }
                };
                let flip_invalid_normals = p.bool_or("flip_invalid_normals", true)?;
                let shadowing = p.bool_or("use_shadowing_function", true)?;
                let mut m = self.material(inner)?;
                if m.shading.is_some() {
                    return Err(e.err(format!("<bsdf type=\"{ty}\">: a normal or bump map inside another is not supported")));
                }
                m.shading = Some(Perturbation { map, flip_invalid_normals, shadowing, inside_two_sided: false });
                m
            }
            "diffuse" => plain(Bsdf::Diffuse(Diffuse { reflectance: self.texture(&p, "reflectance", TexMode::Rgb, 0.5)? })),
            "roughdiffuse" => {
                p.ignore(&["alpha", "use_fast_approx"]);
                self.warnings.push(e.diag(
                    "<bsdf type=\"roughdiffuse\">: Oren–Nayar not implemented, using Lambertian".to_string(),
                ));
                plain(Bsdf::Diffuse(Diffuse { reflectance: self.texture(&p, "reflectance", TexMode::Rgb, 0.5)? }))
            }
            "conductor" | "roughconductor" => {
                let (eta, k) = self.conductor_ior(&p)?;
                let specular_reflectance = self.texture(&p, "specular_reflectance", TexMode::Rgb, 1.0)?;
                let distribution = if ty == "conductor" {
                    None
                } else {
                    self.sample_visible(&p)?;
                    Some(microfacet(&p, true)?)
                };
                plain(Bsdf::Conductor(Conductor { distribution, eta, k, specular_reflectance }))
            }
            "dielectric" | "roughdielectric" | "thindielectric" => {
                let eta = ior_ratio(&p, "bk7")?;
                let specular_reflectance = self.texture(&p, "specular_reflectance", TexMode::Rgb, 1.0)?;
                let specular_transmittance = self.texture(&p, "specular_transmittance", TexMode::Rgb, 1.0)?;
                match ty {
                    "thindielectric" => plain(Bsdf::ThinDielectric(ThinDielectric { eta, specular_reflectance, specular_transmittance })),
                    "dielectric" => plain(Bsdf::Dielectric(Dielectric { distribution: None, eta, specular_reflectance, specular_transmittance })),
                    _ => {
                        self.sample_visible(&p)?;
                        let distribution = Some(microfacet(&p, true)?);
                        plain(Bsdf::Dielectric(Dielectric { distribution, eta, specular_reflectance, specular_transmittance }))
                    }
                }
            }
            "blendbsdf" => {
                let nested = p.objects("bsdf");
                if nested.len() != 2 {
                    return Err(e.err(format!("<bsdf type=\"blendbsdf\"> needs exactly two nested BSDFs, found {}", nested.len())));
                }
                if p.get("weight").is_none() {
                    return Err(e.err("<bsdf type=\"blendbsdf\"> needs a \"weight\" (float or texture)"));
                }
                let weight = match self.texture(&p, "weight", TexMode::Luminance, 0.5)? {
                    Texture::Constant(c) => Texture::Constant(Rgb::splat(luminance(c).clamp(0.0, 1.0))),
                    t => t,
                };
                let first = self.material(nested[0])?;
                let second = self.material(nested[1])?;
                if first.opacity.is_some() || second.opacity.is_some() {
                    return Err(e.err("<bsdf type=\"blendbsdf\">: a nested mask is not supported (put the mask around the blend)"));
                }
                plain(Bsdf::Blend(Blend { weight, first: Box::new(first), second: Box::new(second) }))
            }
            "plastic" | "roughplastic" => {
                let eta = ior_ratio(&p, "polypropylene")?;
                let diffuse_reflectance = self.texture(&p, "diffuse_reflectance", TexMode::Rgb, 0.5)?;
                let specular_reflectance = self.texture(&p, "specular_reflectance", TexMode::Rgb, 1.0)?;
                let nonlinear = p.bool_or("nonlinear", false)?;
                let distribution = if ty == "plastic" {
                    None
                } else {
                    self.sample_visible(&p)?;
                    Some(microfacet(&p, false)?)
                };
                plain(Bsdf::Plastic(Plastic::new(distribution, eta, diffuse_reflectance, specular_reflectance, nonlinear)))
            }
            "principled" => plain(Bsdf::Principled(self.principled(&p)?)),
            "principledthin" => plain(Bsdf::PrincipledThin(self.principled_thin(&p)?)),
            other => {
                return Err(e.err(format!(
                    "unknown or unsupported bsdf type \"{other}\" (supported: diffuse, roughdiffuse, conductor, \
                     roughconductor, dielectric, roughdielectric, thindielectric, plastic, roughplastic, principled, \
                     principledthin, blendbsdf, twosided, mask, normalmap, bumpmap)"
                )))
            }
        };
        p.finish(&mut self.warnings)?;
        Ok(m)
    }

    /// Mitsuba's `sample_visible` (default true): we always sample visible normals, which
    /// changes the noise but not the expected image; `false` is accepted with a warning.
    fn sample_visible(&mut self, p: &Props<'a>) -> Result<(), SceneError> {
        if !p.bool_or("sample_visible", true)? {
            self.warnings.push(p.plugin.diag(format!(
                "{}: sample_visible=false not supported, sampling visible normals (same image, other noise)",
                p.plugin.describe()
            )));
        }
        Ok(())
    }

    fn single_nested_bsdf(&self, p: &Props<'a>, n: usize) -> Result<&'a Elem, SceneError> {
        let nested = p.objects("bsdf");
        match nested.len() {
            1 => Ok(nested[0]),
            0 => Err(p.plugin.err(format!("{} needs a nested <bsdf>", p.plugin.describe()))),
            k => Err(p.plugin.err(format!(
                "{} has {k} nested BSDFs; {n} supported (different front and back BSDFs are not)",
                p.plugin.describe()
            ))),
        }
    }

    /// The (eta, k) of a conductor relative to the exterior.
    fn conductor_ior(&mut self, p: &Props<'a>) -> Result<(Rgb, Rgb), SceneError> {
        let eta = p.color("eta")?;
        let k = p.color("k")?;
        let (eta, k) = if eta.is_some() || k.is_some() {
            if let Some((_, m)) = p.string("material")? {
                self.warnings.push(m.diag("conductor: \"material\" ignored because eta/k are given"));
            }
            (eta.unwrap_or(Rgb::ZERO), k.unwrap_or(Rgb::ONE))
        } else {
            // Mitsuba 0.6 defaults to copper, Mitsuba 3 to a perfect mirror.
            let default = if p.plugin.legacy { "Cu" } else { "none" };
            let (name, at) = match p.string("material")? {
                Some((n, e)) => (n.to_string(), e),
                None => (default.to_string(), p.plugin),
            };
            conductor_ior(&name).ok_or_else(|| at.err(format!("{}: unknown conductor material \"{name}\"", p.plugin.describe())))?
        };
        if eta.min_element() < 0.0 || k.min_element() < 0.0 {
            return Err(p.plugin.err(format!("{}: eta and k must not be negative", p.plugin.describe())));
        }
        let ext = match p.get("ext_eta") {
            None => 1.0,
            Some(_) => ior_value(p, "ext_eta", 1.0)?,
        };
        Ok((eta / ext, k / ext))
    }

    /// A texture parameter: a constant colour, a nested texture or a reference to one.
    pub(super) fn texture(&mut self, p: &Props<'a>, name: &str, mode: TexMode, default: f32) -> Result<Texture, SceneError> {
        let Some(prop) = p.get(name) else { return Ok(Texture::Constant(Rgb::splat(default))) };
        let tex = match &prop.val {
            Val::Obj(t) if t.tag == "texture" => self.bitmap_texture(t, mode)?,
            _ => {
                let c = p.color_value(prop)?;
                if c.min_element() < 0.0 {
                    return Err(prop.elem.err(format!("{}: \"{name}\" must not be negative", p.plugin.describe())));
                }
                Texture::Constant(c)
            }
        };
        Ok(tex)
    }

    fn bitmap_texture(&mut self, t: &'a Elem, mode: TexMode) -> Result<Texture, SceneError> {
        let ty = t.req_attr("type")?;
        if ty != "bitmap" {
            return Err(t.err(format!("unsupported texture type \"{ty}\" (only bitmap is supported)")));
        }
        let p = Props::new(t, &self.ids, &mut self.warnings)?;
        let (filename, at) = p
            .string("filename")?
            .ok_or_else(|| t.err("<texture type=\"bitmap\"> is missing the \"filename\" parameter"))?;
        let path = self.resolve_file(at, filename, "texture")?;
        let encoding = if p.bool_or("raw", false)? { ColorEncoding::Linear } else { ColorEncoding::Auto };
        for key in ["wrap_mode", "wrap_mode_u", "wrap_mode_v"] {
            if let Some((w, e)) = p.string(key)? {
                if w != "repeat" {
                    self.warnings.push(e.diag(format!("bitmap: {key} \"{w}\" not supported, using repeat")));
                }
            }
        }
        let mode = match p.string("channel")? {
            None => mode,
            Some((c, e)) => match c.to_ascii_lowercase().as_str() {
                "r" => TexMode::Channel(0),
                "g" => TexMode::Channel(1),
                "b" => TexMode::Channel(2),
                "a" => TexMode::Channel(3),
                other => return Err(e.err(format!("bitmap: unknown channel \"{other}\" (r, g, b or a)"))),
            },
        };
        if let Some((_, e)) = p.transform("to_world")? {
            self.warnings.push(e.diag("bitmap: uv transform (to_world) not supported, ignored"));
        }
        p.ignore(&["filter_type", "max_anisotropy", "cache", "format", "gamma"]);
        p.finish(&mut self.warnings)?;
        let placeholder: Arc<Bitmap> = self.textures.request(path, encoding, mode, t.diag(""));
        Ok(Texture::Bitmap(placeholder))
    }
}

/// The one nested `<texture>` of a plugin (named or not).
fn single_nested_texture<'a>(p: &Props<'a>) -> Result<&'a Elem, SceneError> {
    let nested = p.objects("texture");
    match nested.len() {
        1 => Ok(nested[0]),
        k => Err(p.plugin.err(format!("{} needs exactly one nested <texture> (found {k})", p.plugin.describe()))),
    }
}

/// Interior over exterior index of refraction (`int_ior` / `ext_ior`, numbers or names);
/// `default_int` names the plugin's default interior (Mitsuba 3: "bk7" for the dielectrics,
/// "polypropylene" for the plastics).
fn ior_ratio(p: &Props, default_int: &str) -> Result<f32, SceneError> {
    let int = ior_value(p, "int_ior", dielectric_ior(default_int).unwrap_or(1.5))?;
    let ext = ior_value(p, "ext_ior", dielectric_ior("air").unwrap_or(1.000_277))?;
    Ok(int / ext)
}

fn ior_value(p: &Props, name: &str, default: f32) -> Result<f32, SceneError> {
    let Some(prop) = p.get(name) else { return Ok(default) };
    let v = match &prop.val {
        Val::Str(s) => dielectric_ior(s).ok_or_else(|| {
            prop.elem.err(format!("{}: unknown index of refraction name \"{s}\" for \"{name}\"", p.plugin.describe()))
        })?,
        _ => p.float_value(prop)?,
    };
    if v <= 0.0 {
        return Err(prop.elem.err(format!("{}: \"{name}\" must be positive", p.plugin.describe())));
    }
    Ok(v)
}

/// `distribution` and `alpha` (or `alpha_u`/`alpha_v` where `anisotropic`).
fn microfacet(p: &Props, anisotropic: bool) -> Result<Microfacet, SceneError> {
    let kind = match p.string("distribution")? {
        None => MicrofacetKind::Beckmann,
        Some((d, e)) => match d {
            "ggx" => MicrofacetKind::Ggx,
            "beckmann" => MicrofacetKind::Beckmann,
            other => return Err(e.err(format!("unsupported microfacet distribution \"{other}\" (ggx or beckmann)"))),
        },
    };
    let alpha = |name: &str| -> Result<Option<f32>, SceneError> {
        if let Some(prop) = p.get(name) {
            if let Val::Obj(_) = prop.val {
                return Err(prop.elem.err(format!("{}: textured roughness \"{name}\" is not supported", p.plugin.describe())));
            }
        }
        let v = p.float(name)?;
        if let Some(v) = v {
            if v < 0.0 {
                return Err(p.plugin.err(format!("{}: \"{name}\" must not be negative", p.plugin.describe())));
            }
        }
        Ok(v)
    };
    let a = alpha("alpha")?;
    let (au, av) = if anisotropic { (alpha("alpha_u")?, alpha("alpha_v")?) } else { (None, None) };
    let (alpha_u, alpha_v) = match (a, au, av) {
        (Some(a), None, None) => (a, a),
        (None, Some(u), Some(v)) => (u, v),
        (None, None, None) => (0.1, 0.1),
        _ => {
            return Err(p.plugin.err(format!(
                "{}: give either alpha or both alpha_u and alpha_v",
                p.plugin.describe()
            )))
        }
    };
    Ok(Microfacet { kind, alpha_u, alpha_v })
}

impl<'a> Builder<'a> {
    /// Mitsuba 3's `principled`: its parameters and defaults, `eta` or `specular` (not both),
    /// and the constructor's adjustments for transmission (`specular` 0 becomes 0.001, `eta`
    /// 1 becomes 1.001).
    fn principled(&mut self, p: &Props<'a>) -> Result<Principled, SceneError> {
        let base_color = self.texture(p, "base_color", TexMode::Rgb, 0.5)?;
        let mut scalar = |name: &str, default: f32| self.principled_scalar(p, name, default, 1.0);
        let roughness = scalar("roughness", 0.5)?;
        let anisotropic = scalar("anisotropic", 0.0)?;
        let metallic = scalar("metallic", 0.0)?;
        let spec_trans = scalar("spec_trans", 0.0)?;
        let spec_tint = scalar("spec_tint", 0.0)?;
        let sheen = scalar("sheen", 0.0)?;
        let sheen_tint = scalar("sheen_tint", 0.0)?;
        let flatness = scalar("flatness", 0.0)?;
        let clearcoat = scalar("clearcoat", 0.0)?;
        let clearcoat_gloss = scalar("clearcoat_gloss", 0.0)?;
        let transmissive = !matches!(spec_trans, Texture::Constant(c) if c.x <= 0.0);
        let what = p.plugin.describe();
        let eta = match (p.get("eta"), p.get("specular")) {
            (Some(_), Some(s)) => return Err(s.elem.err(format!("{what}: give either \"eta\" or \"specular\", not both"))),
            (Some(prop), None) => {
                let eta = p.float_value(prop)?;
                if eta.is_nan() || eta <= 0.0 {
                    return Err(prop.elem.err(format!("{what}: \"eta\" must be positive")));
                }
                if transmissive && eta == 1.0 {
                    1.001
                } else {
                    eta
                }
            }
            (None, s) => {
                let specular = s.map(|s| p.float_value(s)).transpose()?.unwrap_or(0.5);
                if !(0.0..12.5).contains(&specular) {
                    let at = s.map_or(p.plugin, |s| s.elem);
                    return Err(at.err(format!("{what}: \"specular\" must be in [0, 12.5)")));
                }
                eta_from_specular(if transmissive && specular == 0.0 { 1e-3 } else { specular })
            }
        };
        let rate = |name: &str| sampling_rate(p, name);
        let sampling_rates = SamplingRates {
            diffuse: rate("diffuse_reflectance_sampling_rate")?,
            specular: rate("main_specular_sampling_rate")?,
            clearcoat: rate("clearcoat_sampling_rate")?,
        };
        Ok(Principled {
            base_color,
            roughness,
            anisotropic,
            metallic,
            spec_trans,
            spec_tint,
            sheen,
            sheen_tint,
            flatness,
            clearcoat,
            clearcoat_gloss,
            eta,
            sampling_rates,
        })
    }

    /// Mitsuba 3's `principledthin`: its parameters and defaults (`eta` 1.5, float or texture;
    /// `diff_trans` in [0, 2]).
    fn principled_thin(&mut self, p: &Props<'a>) -> Result<PrincipledThin, SceneError> {
        let base_color = self.texture(p, "base_color", TexMode::Rgb, 0.5)?;
        let mut scalar = |name: &str, default: f32, max: f32| self.principled_scalar(p, name, default, max);
        let roughness = scalar("roughness", 0.5, 1.0)?;
        let anisotropic = scalar("anisotropic", 0.0, 1.0)?;
        let spec_trans = scalar("spec_trans", 0.0, 1.0)?;
        let spec_tint = scalar("spec_tint", 0.0, 1.0)?;
        let sheen = scalar("sheen", 0.0, 1.0)?;
        let sheen_tint = scalar("sheen_tint", 0.0, 1.0)?;
        let flatness = scalar("flatness", 0.0, 1.0)?;
        let diff_trans = scalar("diff_trans", 0.0, 2.0)?;
        let eta = scalar("eta", 1.5, f32::INFINITY)?;
        if let Texture::Constant(c) = eta {
            if c.x.is_nan() || c.x <= 0.0 {
                let at = p.get("eta").map_or(p.plugin, |prop| prop.elem);
                return Err(at.err(format!("{}: \"eta\" must be positive", p.plugin.describe())));
            }
        }
        let sampling_rates = ThinSamplingRates {
            specular_reflection: sampling_rate(p, "specular_reflectance_sampling_rate")?,
            specular_transmission: sampling_rate(p, "specular_transmittance_sampling_rate")?,
            diffuse_reflection: sampling_rate(p, "diffuse_reflectance_sampling_rate")?,
            diffuse_transmission: sampling_rate(p, "diffuse_transmittance_sampling_rate")?,
        };
        Ok(PrincipledThin {
            base_color,
            roughness,
            anisotropic,
            spec_trans,
            spec_tint,
            sheen,
            sheen_tint,
            flatness,
            diff_trans,
            eta,
            sampling_rates,
        })
    }

    /// A scalar parameter of `principled` / `principledthin`: a float (a constant colour counts
    /// by its luminance) or a texture read as grey (Mitsuba's `eval_1`); a constant above `max`
    /// is clamped by the model, with a warning.
    fn principled_scalar(&mut self, p: &Props<'a>, name: &str, default: f32, max: f32) -> Result<Texture, SceneError> {
        let tex = self.texture(p, name, TexMode::Luminance, default)?;
        Ok(match tex {
            Texture::Constant(c) => {
                let v = if c.x == c.y && c.y == c.z { c.x } else { luminance(c) };
                if v > max {
                    let at = p.get(name).map_or(p.plugin, |prop| prop.elem);
                    self.warnings.push(at.diag(format!("{}: \"{name}\" = {v} is clamped to {max}", p.plugin.describe())));
                }
                Texture::Constant(Rgb::splat(v))
            }
            t => t,
        })
    }
}

/// A lobe sampling rate of `principled` / `principledthin` (default 1, not negative).
fn sampling_rate(p: &Props, name: &str) -> Result<f32, SceneError> {
    let v = p.float_or(name, 1.0)?;
    if !(v >= 0.0 && v.is_finite()) {
        return Err(p.plugin.err(format!("{}: \"{name}\" must not be negative", p.plugin.describe())));
    }
    Ok(v)
}
