//! pbrt-v4 materials and textures mapped to skyport's BSDFs (pbrt-v4 book, chapters 9 and 10;
//! `materials.cpp`, `textures.cpp`):
//!
//! | pbrt-v4 | skyport |
//! | --- | --- |
//! | `diffuse` (reflectance) | `Diffuse` |
//! | `conductor` (eta, k or reflectance; roughness) | `Conductor`, smooth if alpha < 1e-3, else with a GGX distribution |
//! | `dielectric` (eta; roughness) | `Dielectric`, smooth if alpha < 1e-3, else with a GGX distribution (as Mitsuba's `roughdielectric`) |
//! | `thindielectric` (eta) | `ThinDielectric` |
//! | `coateddiffuse` (reflectance, roughness, eta) | `Plastic`, smooth or GGX (nonlinear), approximation |
//! | `coatedconductor` | its conductor base (`Conductor`), approximation |
//! | `mix` (materials, amount) | `Blend` of the two named materials (pbrt picks one per hit with probability `amount`; the blend is its expectation) |
//! | `interface`, `""`, `none` | invisible (opacity 0) |
//!
//! Roughness becomes alpha as pbrt-v4's `TrowbridgeReitzDistribution::RoughnessToAlpha`
//! (alpha = sqrt(roughness)) when `remaproughness` is true (the default). Every material is
//! two-sided, as pbrt's BxDFs are. Textures: `imagemap` (PNG sRGB-decoded, other formats
//! linear unless `encoding` says otherwise; `scale`, `invert`), `constant`, `scale`.

use std::collections::HashMap;
use std::sync::Arc;

use super::params::{FloatValue, Loc, ParamList, SpectrumValue};
use super::parser::{MaterialRef, ParsedScene, Record, TextureKind};
use super::spectra;
use skyport::materials::{Bitmap, Blend, Bsdf, Conductor, Dielectric, Diffuse, Material, MaterialId, Microfacet, MicrofacetKind, Plastic, Texture, ThinDielectric};
use skyport::{Diagnostic, Rgb, SceneError};

/// Where pbrt-v4 switches a microfacet distribution to its smooth (delta) form
/// (`TrowbridgeReitzDistribution::EffectivelySmooth`).
const SMOOTH_ALPHA: f32 = 1e-3;

/// The GGX distribution of roughnesses `au`, `av`; `None` (a smooth surface) below
/// [`SMOOTH_ALPHA`].
fn ggx_unless_smooth(au: f32, av: f32) -> Option<Microfacet> {
    if au.max(av) < SMOOTH_ALPHA {
        None
    } else {
        Some(Microfacet { kind: MicrofacetKind::Ggx, alpha_u: au, alpha_v: av })
    }
}

/// A shape's alpha, as a key for material variants.
#[derive(Clone, Debug, PartialEq)]
pub enum Alpha {
    /// A constant opacity.
    Constant(f32),
    /// A float texture's name.
    Texture(String),
}

/// Builds skyport materials from pbrt's, each at most once.
pub struct MaterialBuilder<'a> {
    scene: &'a ParsedScene,
    images: &'a HashMap<(TextureKind, String), Arc<Bitmap>>,
    /// The materials built so far, indexed by [`MaterialId`].
    pub materials: Vec<Material>,
    /// Warnings.
    pub warnings: Vec<Diagnostic>,
    memo: Vec<(MaterialRef, Option<Alpha>, MaterialId)>,
    textures: HashMap<String, Texture>,
    warned_coated: bool,
    /// Named materials being built (to refuse a `mix` that contains itself).
    building: Vec<String>,
}

impl<'a> MaterialBuilder<'a> {
    /// A builder over the parsed scene, with the decoded images of its `imagemap` textures.
    pub fn new(scene: &'a ParsedScene, images: &'a HashMap<(TextureKind, String), Arc<Bitmap>>) -> Self {
        Self { scene, images, materials: Vec::new(), warnings: Vec::new(), memo: Vec::new(), textures: HashMap::new(), warned_coated: false, building: Vec::new() }
    }

    /// The material of a shape, with its alpha.
    pub fn material_id(&mut self, r: &MaterialRef, alpha: Option<(Alpha, Loc)>) -> Result<MaterialId, SceneError> {
        let key_alpha = alpha.as_ref().map(|(a, _)| a.clone());
        if let Some((_, _, id)) = self.memo.iter().find(|(m, a, _)| m == r && *a == key_alpha) {
            return Ok(*id);
        }
        let mut material = match r {
            MaterialRef::Default => Material::diffuse(Rgb::splat(0.5)),
            MaterialRef::Anonymous(i) => {
                let rec = &self.scene.materials[*i];
                self.build(rec, None)?
            }
            MaterialRef::Named(name, loc) => self.named(name, loc)?,
        };
        if let Some((a, loc)) = alpha {
            let opacity = match a {
                Alpha::Constant(v) => Texture::Constant(Rgb::splat(v.clamp(0.0, 1.0))),
                Alpha::Texture(name) => self.float_texture(&name, &loc)?,
            };
            if material.opacity.is_none() {
                material.opacity = Some(opacity);
            }
        }
        self.materials.push(material);
        let id = (self.materials.len() - 1) as MaterialId;
        self.memo.push((r.clone(), key_alpha, id));
        Ok(id)
    }

    /// The material `MakeNamedMaterial` defines as `name`.
    fn named(&mut self, name: &str, loc: &Loc) -> Result<Material, SceneError> {
        let scene = self.scene;
        let rec = scene.named_materials.get(name).ok_or_else(|| loc.err(format!("NamedMaterial \"{name}\": no MakeNamedMaterial defines it")))?;
        if self.building.iter().any(|n| n == name) {
            return Err(loc.err(format!("material \"{name}\" contains itself (through \"mix\")")));
        }
        self.building.push(name.to_string());
        let m = self.build(rec, Some(name));
        self.building.pop();
        m
    }

    fn build(&mut self, rec: &Record, name: Option<&str>) -> Result<Material, SceneError> {
        let p = &rec.params;
        let what = match name {
            Some(n) => format!("material \"{n}\" (\"{}\")", rec.ty),
            None => format!("Material \"{}\"", rec.ty),
        };
        p.ignore(&["type"]);
        for unsupported in ["displacement", "normalmap"] {
            if let Some(l) = p.loc_of(unsupported) {
                self.warnings.push(l.diag(format!("{what}: \"{unsupported}\" is not supported, ignored")));
                p.ignore(&[unsupported]);
            }
        }
        let two_sided = |bsdf| Material { bsdf, two_sided: true, opacity: None, shading: None };
        let material = match rec.ty.as_str() {
            "diffuse" => two_sided(Bsdf::Diffuse(Diffuse { reflectance: self.spectrum_texture(p, "reflectance", Rgb::splat(0.5), &rec.loc)? })),
            "conductor" => two_sided(self.conductor(p, &rec.loc, "")?),
            "coatedconductor" => {
                self.warnings.push(rec.loc.diag(format!("{what}: approximated by its conductor base (the coating is left out)")));
                p.ignore(&["interface.roughness", "interface.uroughness", "interface.vroughness", "interface.eta", "thickness", "albedo", "g", "maxdepth", "nsamples"]);
                two_sided(self.conductor(p, &rec.loc, "conductor.")?)
            }
            "dielectric" | "thindielectric" => {
                let eta = self.eta(p, &rec.loc)?;
                let one = || Texture::Constant(Rgb::ONE);
                if rec.ty == "thindielectric" {
                    two_sided(Bsdf::ThinDielectric(ThinDielectric { eta, specular_reflectance: one(), specular_transmittance: one() }))
                } else {
                    // pbrt-v4's rough dielectric is GGX sampled by visible normals, as ours.
                    let (au, av) = self.alpha(p)?;
                    two_sided(Bsdf::Dielectric(Dielectric { distribution: ggx_unless_smooth(au, av), eta, specular_reflectance: one(), specular_transmittance: one() }))
                }
            }
            "coateddiffuse" => {
                if !self.warned_coated {
                    self.warned_coated = true;
                    self.warnings.push(rec.loc.diag(
                        "coateddiffuse is approximated by a (rough) plastic: diffuse base under a GGX dielectric coat, \
                         internal reflections included (Mitsuba's nonlinear plastic); thickness, albedo and g are ignored",
                    ));
                }
                let diffuse = self.spectrum_texture(p, "reflectance", Rgb::splat(0.5), &rec.loc)?;
                let eta = self.eta(p, &rec.loc)?;
                let (au, av) = self.alpha(p)?;
                if let Some((SpectrumValue::Rgb(a), l)) = p.spectrum("albedo", true)? {
                    if a.max_element() > 0.0 {
                        self.warnings.push(l.diag(format!("{what}: a scattering coat (albedo > 0) is not modelled")));
                    }
                }
                p.ignore(&["thickness", "albedo", "g", "maxdepth", "nsamples"]);
                let specular = Texture::Constant(Rgb::ONE);
                let distribution = ggx_unless_smooth(au, av);
                two_sided(Bsdf::Plastic(Plastic::new(distribution, eta, diffuse, specular, true)))
            }
            "mix" => {
                let (names, l) = p
                    .strings("materials")?
                    .ok_or_else(|| rec.loc.err(format!("{what}: needs \"string materials\" with two material names")))?;
                let [a, b] = names else {
                    return Err(l.err(format!("{what}: \"materials\" has {} names, needs two", names.len())));
                };
                let (a, b, l) = (a.clone(), b.clone(), l.clone());
                let weight = match p.float_or_texture("amount")? {
                    None => Texture::Constant(Rgb::splat(0.5)),
                    Some((FloatValue::Constant(v), _)) => Texture::Constant(Rgb::splat(v.clamp(0.0, 1.0))),
                    Some((FloatValue::Texture(t), tl)) => {
                        let tl = tl.clone();
                        self.float_texture(&t, &tl)?
                    }
                };
                let (first, second) = (self.named(&a, &l)?, self.named(&b, &l)?);
                two_sided(Bsdf::Blend(Blend { weight, first: Box::new(first), second: Box::new(second) }))
            }
            "interface" | "" | "none" => Material {
                bsdf: Bsdf::Diffuse(Diffuse { reflectance: Texture::Constant(Rgb::ZERO) }),
                two_sided: true,
                opacity: Some(Texture::Constant(Rgb::ZERO)),
                shading: None,
            },
            other => {
                return Err(rec.loc.err(format!(
                    "material type \"{other}\" is not supported (supported: diffuse, conductor, dielectric, thindielectric, \
                     coateddiffuse, coatedconductor, mix, interface)"
                )))
            }
        };
        self.warnings.extend(p.unused(&what));
        Ok(material)
    }

    /// `roughness` (or `uroughness`/`vroughness`) as GGX alphas.
    fn alpha(&self, p: &ParamList) -> Result<(f32, f32), SceneError> {
        self.alpha_prefixed(p, "")
    }

    fn alpha_prefixed(&self, p: &ParamList, prefix: &str) -> Result<(f32, f32), SceneError> {
        let r = self.float_param(p, &format!("{prefix}roughness"))?.unwrap_or(0.0);
        let u = self.float_param(p, &format!("{prefix}uroughness"))?.unwrap_or(r);
        let v = self.float_param(p, &format!("{prefix}vroughness"))?.unwrap_or(r);
        let remap = p.bool_or("remaproughness", true)?;
        // pbrt-v4 TrowbridgeReitzDistribution::RoughnessToAlpha: alpha = sqrt(roughness).
        let to_alpha = |x: f32| if remap { x.max(0.0).sqrt() } else { x.max(0.0) };
        Ok((to_alpha(u), to_alpha(v)))
    }

    fn eta(&mut self, p: &ParamList, at: &Loc) -> Result<f32, SceneError> {
        let eta = match p.spectrum("eta", true)? {
            None => 1.5,
            Some((SpectrumValue::Rgb(c), _)) if c.x == c.y && c.y == c.z => c.x,
            Some((SpectrumValue::Named(n), l)) => match spectra::named_glass(&n) {
                Some(v) => {
                    self.warnings.push(l.diag(format!("\"{n}\": dispersion is not modelled, eta = {v} (n_d)")));
                    v
                }
                None => return Err(l.err(format!("unknown glass spectrum \"{n}\" (known: glass-BK7, glass-BAF10, glass-FK51A, glass-LASF9; or give \"float eta\")"))),
            },
            Some((SpectrumValue::Texture(_), l)) => return Err(l.err("a textured eta is not supported")),
            Some((_, l)) => return Err(l.err("eta must be a float or a named glass spectrum")),
        };
        if !(eta > 0.0 && eta.is_finite()) {
            return Err(at.err(format!("eta {eta} must be positive")));
        }
        Ok(eta)
    }

    fn conductor(&mut self, p: &ParamList, at: &Loc, prefix: &str) -> Result<Bsdf, SceneError> {
        let (eta, k) = if let Some((r, l)) = p.spectrum("reflectance", true)? {
            // pbrt-v4 ConductorMaterial with "reflectance": eta = 1, k = 2 sqrt(r) / sqrt(1 - r).
            let r = match r {
                SpectrumValue::Rgb(c) => c,
                SpectrumValue::Texture(n) => match self.spectrum_texture_named(&n, l)? {
                    Texture::Constant(c) => c,
                    Texture::Bitmap(_) => return Err(l.err("a textured conductor reflectance is not supported")),
                },
                _ => return Err(l.err("conductor reflectance must be an rgb value")),
            };
            let r = r.clamp(Rgb::ZERO, Rgb::splat(0.9999));
            (Rgb::ONE, Rgb::new(k_of(r.x), k_of(r.y), k_of(r.z)))
        } else {
            let eta = self.metal_spectrum(p, at, &format!("{prefix}eta"), "metal-Cu-eta")?;
            let k = self.metal_spectrum(p, at, &format!("{prefix}k"), "metal-Cu-k")?;
            (eta, k)
        };
        let (au, av) = self.alpha_prefixed(p, prefix)?;
        let specular_reflectance = Texture::Constant(Rgb::ONE);
        if eta.min_element() < 0.0 || k.min_element() < 0.0 {
            return Err(at.err("conductor eta and k must not be negative"));
        }
        let distribution = ggx_unless_smooth(au, av);
        Ok(Bsdf::Conductor(Conductor { distribution, eta, k, specular_reflectance }))
    }

    fn metal_spectrum(&self, p: &ParamList, at: &Loc, name: &str, default: &str) -> Result<Rgb, SceneError> {
        match p.spectrum(name, true)? {
            None => spectra::named_metal(default).ok_or_else(|| at.err(format!("conductor: no spectrum named \"{default}\" for \"{name}\""))),
            Some((SpectrumValue::Rgb(c), _)) => Ok(c),
            Some((SpectrumValue::Named(n), l)) => spectra::named_metal(&n)
                .ok_or_else(|| l.err(format!("unknown conductor spectrum \"{n}\" (known: metal-<element>-eta / -k for Ag, Al, Au, Cu, Cr, ...)"))),
            Some((_, l)) => Err(l.err(format!("\"{name}\" must be an rgb value or a named metal spectrum"))),
        }
    }

    fn float_param(&self, p: &ParamList, name: &str) -> Result<Option<f32>, SceneError> {
        match p.float_or_texture(name)? {
            None => Ok(None),
            Some((FloatValue::Constant(v), _)) => Ok(Some(v)),
            Some((FloatValue::Texture(t), l)) => match self.constant_float_texture(&t, l)? {
                Some(v) => Ok(Some(v)),
                None => Err(l.err(format!("\"{name}\": a texture-varying value is not supported (only constant textures)"))),
            },
        }
    }

    fn constant_float_texture(&self, name: &str, at: &Loc) -> Result<Option<f32>, SceneError> {
        let rec = self.texture_record(TextureKind::Float, name, at)?;
        if rec.ty != "constant" {
            return Ok(None);
        }
        let v = rec.params.float_or("value", 1.0)?;
        Ok(Some(v))
    }

    fn texture_record(&self, kind: TextureKind, name: &str, at: &Loc) -> Result<&'a Record, SceneError> {
        self.scene.textures.get(&(kind, name.to_string())).map(|t| &t.texture).ok_or_else(|| {
            let k = if kind == TextureKind::Float { "float" } else { "spectrum" };
            at.err(format!("no {k} texture named \"{name}\""))
        })
    }

    /// A spectrum-valued material parameter as a texture.
    fn spectrum_texture(&mut self, p: &ParamList, name: &str, default: Rgb, at: &Loc) -> Result<Texture, SceneError> {
        let tex = match p.spectrum(name, true)? {
            None => Texture::Constant(default),
            Some((SpectrumValue::Rgb(c), l)) => {
                if c.min_element() < 0.0 || c.max_element() > 1.0 {
                    return Err(l.err(format!("\"{name}\" {c} is a reflectance: each component must be in [0, 1]")));
                }
                Texture::Constant(c)
            }
            Some((SpectrumValue::Texture(n), l)) => self.spectrum_texture_named(&n, l)?,
            Some((_, l)) => return Err(l.err(format!("\"{name}\": only rgb, float or texture values are supported for reflectances"))),
        };
        let _ = at;
        Ok(tex)
    }

    fn spectrum_texture_named(&mut self, name: &str, at: &Loc) -> Result<Texture, SceneError> {
        if let Some(t) = self.textures.get(name) {
            return Ok(t.clone());
        }
        let rec = self.texture_record(TextureKind::Spectrum, name, at)?;
        let tex = self.texture(rec, TextureKind::Spectrum, name)?;
        self.textures.insert(name.to_string(), tex.clone());
        Ok(tex)
    }

    /// A float texture (for alpha): a grey constant or image (channel average).
    fn float_texture(&mut self, name: &str, at: &Loc) -> Result<Texture, SceneError> {
        let rec = self.texture_record(TextureKind::Float, name, at)?;
        let tex = self.texture(rec, TextureKind::Float, name)?;
        Ok(match tex {
            Texture::Bitmap(b) => Texture::Bitmap(Arc::new(map_texels(&b, |t| Rgb::splat((t.x + t.y + t.z) / 3.0)))),
            c => c,
        })
    }

    fn texture(&mut self, rec: &Record, kind: TextureKind, name: &str) -> Result<Texture, SceneError> {
        let p = &rec.params;
        let what = format!("Texture \"{name}\" (\"{}\")", rec.ty);
        let tex = match rec.ty.as_str() {
            "constant" => Texture::Constant(match kind {
                TextureKind::Float => Rgb::splat(p.float_or("value", 1.0)?),
                TextureKind::Spectrum => match p.spectrum("value", true)? {
                    None => Rgb::ONE,
                    Some((SpectrumValue::Rgb(c), _)) => c,
                    Some((_, l)) => return Err(l.err(format!("{what}: \"value\" must be rgb or float"))),
                },
            }),
            "imagemap" => {
                let image = self.images.get(&(kind, name.to_string())).ok_or_else(|| rec.loc.err(format!("{what}: its image was not read")))?;
                for (param, default) in [("uscale", 1.0), ("vscale", 1.0), ("udelta", 0.0), ("vdelta", 0.0)] {
                    if p.float_or(param, default)? != default {
                        return Err(p.loc_of(param).unwrap_or(&rec.loc).err(format!("{what}: texture-coordinate \"{param}\" is not supported")));
                    }
                }
                if let Some((m, l)) = p.string("mapping")? {
                    if m != "uv" {
                        return Err(l.err(format!("{what}: mapping \"{m}\" is not supported (only uv)")));
                    }
                }
                if let Some((w, l)) = p.string("wrap")? {
                    if w != "repeat" {
                        self.warnings.push(l.diag(format!("{what}: wrap \"{w}\" is not supported, textures repeat")));
                    }
                }
                p.ignore(&["filename", "encoding", "filter", "maxanisotropy"]);
                let scale = p.float_or("scale", 1.0)?;
                let invert = p.bool_or("invert", false)?;
                if scale == 1.0 && !invert {
                    Texture::Bitmap(image.clone())
                } else {
                    Texture::Bitmap(Arc::new(map_texels(image, |t| {
                        let t = t * scale;
                        if invert { (Rgb::ONE - t).max(Rgb::ZERO) } else { t }
                    })))
                }
            }
            "scale" => {
                let base = match p.spectrum("tex", true)? {
                    None => Texture::Constant(Rgb::ONE),
                    Some((SpectrumValue::Rgb(c), _)) => Texture::Constant(c),
                    Some((SpectrumValue::Texture(n), l)) => match kind {
                        TextureKind::Spectrum => self.spectrum_texture_named(&n, l)?,
                        TextureKind::Float => {
                            let r = self.texture_record(TextureKind::Float, &n, l)?;
                            self.texture(r, TextureKind::Float, &n)?
                        }
                    },
                    Some((_, l)) => return Err(l.err(format!("{what}: \"tex\" must be a value or a texture"))),
                };
                let s = match p.float_or_texture("scale")? {
                    None => 1.0,
                    Some((FloatValue::Constant(v), _)) => v,
                    Some((FloatValue::Texture(n), l)) => self
                        .constant_float_texture(&n, l)?
                        .ok_or_else(|| l.err(format!("{what}: only a constant \"scale\" texture is supported")))?,
                };
                match base {
                    Texture::Constant(c) => Texture::Constant(c * s),
                    Texture::Bitmap(b) => Texture::Bitmap(Arc::new(map_texels(&b, |t| t * s))),
                }
            }
            other => {
                return Err(rec.loc.err(format!("texture class \"{other}\" is not supported (supported: imagemap, constant, scale)")))
            }
        };
        self.warnings.extend(p.unused(&what));
        Ok(tex)
    }
}

/// pbrt-v4's conductor absorption for a given normal-incidence reflectance (eta = 1).
fn k_of(r: f32) -> f32 {
    2.0 * r.sqrt() / (1.0 - r).sqrt()
}

fn map_texels(b: &Bitmap, f: impl Fn(Rgb) -> Rgb) -> Bitmap {
    b.map(f)
}
