//! Materials: textures and BSDFs, evaluated in the local shading frame (z = shading normal).
//!
//! Conventions (Mitsuba 3's): `wo` points away from the surface towards the viewer (the
//! negated incoming ray), `wi` towards the light; both are unit vectors in the local frame.
//! [`Material::eval`] returns `f(wo, wi) * |cos theta_i|` and [`Material::sample`] returns the
//! sampled `wi` with the weight `f * |cos theta_i| / pdf`.
//!
//! Each BSDF follows the Mitsuba 3 plugin of the same name, one private module per family
//! (Fresnel terms, microfacet distributions, diffuse, conductors, dielectrics, coated
//! "plastic" materials, blends). Every family is one owned struct with the same `eval` / `pdf` /
//! `sample` shape (smooth and rough variants differ by an optional [`Microfacet`]
//! distribution); [`Bsdf`] is the closed set of them, and this module dispatches and handles
//! the two-sided logic and the shading-frame perturbations of [`shading`] (`normalmap`,
//! `bumpmap`).

mod blend;
mod conductor;
mod dielectric;
mod diffuse;
mod fresnel;
mod ior;
mod microfacet;
mod plastic;
mod principled;
mod quadrature;
pub mod shading;
mod special_functions;
pub mod texture;

use glam::{Vec2, Vec3};
use portal_sampling::frame::Frame;

use crate::Rgb;
pub use blend::Blend;
pub use conductor::Conductor;
pub use dielectric::{Dielectric, ThinDielectric};
pub use diffuse::Diffuse;
pub use ior::{conductor_ior, dielectric_ior};
pub use plastic::Plastic;
pub use principled::{eta_from_specular, Principled, PrincipledThin, SamplingRates, ThinSamplingRates};
pub use shading::{LocalGeometry, Perturbation, ShadingMap, ShadingPoint};
pub use texture::{Bitmap, BitmapStorage, Encoding8, Texture};

/// Index of a material in the scene's material list.
pub type MaterialId = u32;

/// The result of sampling a BSDF.
#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    /// Sampled direction towards the light, local frame, unit length.
    pub wi: Vec3,
    /// `f * |cos theta_i| / pdf` (for a delta component: the component's weight).
    pub weight: Rgb,
    /// Solid-angle pdf of `wi` (for a delta component: the probability of choosing it).
    pub pdf: f32,
    /// True when `wi` came from a Dirac delta component (mirror, smooth glass).
    pub delta: bool,
    /// Relative index of refraction along the sampled direction (1 for reflection).
    pub eta: f32,
}

/// Microfacet normal distribution family.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MicrofacetKind {
    /// Trowbridge-Reitz / GGX.
    Ggx,
    /// Beckmann.
    Beckmann,
}

/// A microfacet distribution with (possibly anisotropic) roughness.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Microfacet {
    /// The family.
    pub kind: MicrofacetKind,
    /// Roughness along the local x axis.
    pub alpha_u: f32,
    /// Roughness along the local y axis.
    pub alpha_v: f32,
}

/// The scattering model of a surface (the Mitsuba plugins of the same names), one owned model
/// per BSDF family.
#[derive(Clone, Debug)]
pub enum Bsdf {
    /// Lambertian reflection (`diffuse`; also `roughdiffuse`, approximated).
    Diffuse(Diffuse),
    /// Metal (`conductor`, `roughconductor`): mirror or microfacet reflection with the
    /// conductor Fresnel term.
    Conductor(Conductor),
    /// Glass interface, smooth (`dielectric`) or microfacet (`roughdielectric`).
    Dielectric(Dielectric),
    /// Thin glass sheet (`thindielectric`): reflection and straight transmission.
    ThinDielectric(ThinDielectric),
    /// Diffuse base under a smooth or rough dielectric coating (`plastic`, `roughplastic`).
    Plastic(Plastic),
    /// Linear blend of two nested materials (`blendbsdf`).
    Blend(Blend),
    /// The Disney BSDF (`principled`): diffuse, sheen, GGX specular reflection and
    /// transmission, clearcoat.
    Principled(Principled),
    /// The Disney BSDF for thin sheets (`principledthin`): the same from both faces.
    PrincipledThin(PrincipledThin),
}

/// The shape every BSDF family shares: evaluation, density and sampling in the oriented local
/// frame (the two-sided logic is [`Material`]'s), with the semantics of [`Material::eval`],
/// [`Material::pdf`] and [`Material::sample`].
trait BsdfModel {
    /// `f(wo, wi) · |cos θi|` of the non-delta components.
    fn eval(&self, uv: Vec2, wo: Vec3, wi: Vec3) -> Rgb;
    /// Solid-angle pdf with which [`BsdfModel::sample`] produces `wi` through non-delta components.
    fn pdf(&self, uv: Vec2, wo: Vec3, wi: Vec3) -> f32;
    /// Samples `wi`: `u_lobe` chooses among components, `u` warps within one.
    fn sample(&self, uv: Vec2, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample>;
}

/// A surface material: a BSDF plus how its back face and its alpha mask behave.
#[derive(Clone, Debug)]
pub struct Material {
    /// The BSDF.
    pub bsdf: Bsdf,
    /// Mitsuba's `twosided`: the back face behaves like the front (otherwise a
    /// reflection-only BSDF is black from behind).
    pub two_sided: bool,
    /// Mitsuba's `mask`: opacity in [0, 1]; where it is below 1 the surface is
    /// stochastically transparent.
    pub opacity: Option<Texture>,
    /// Mitsuba's `normalmap` / `bumpmap`: the shading frame tilted by a map.
    pub shading: Option<Perturbation>,
}

/// A material's view of a perturbed shading point: the perturbed frame (in the coordinates
/// of the unperturbed one) and how the two-sided logic composes with it.
struct PerturbedView<'a> {
    perturbation: &'a Perturbation,
    frame: Frame,
    /// A back-side hit of `twosided(normalmap(X))`: directions are mirrored to the front
    /// before the map applies.
    mirrored: bool,
    /// Whether the BSDF inside the map is two-sided (`normalmap(twosided(X))`).
    nested_two_sided: bool,
}

impl Material {
    /// A two-sided Lambertian material of constant albedo.
    pub fn diffuse(albedo: Rgb) -> Self {
        Self {
            bsdf: Bsdf::Diffuse(Diffuse {
                reflectance: Texture::Constant(albedo),
            }),
            two_sided: true,
            opacity: None,
            shading: None,
        }
    }

    /// What the material needs of a shading point with texture coordinates `uv` and local
    /// differential geometry `geometry` (see [`ShadingPoint`]); computed once per path vertex.
    #[inline]
    pub fn shading_point(&self, uv: Vec2, geometry: &LocalGeometry) -> ShadingPoint {
        ShadingPoint { uv, normal: self.shading.as_ref().map(|p| p.normal(uv, geometry)) }
    }

    /// `f(wo, wi) * |cos theta_i|` of the non-delta components at texture coordinates `uv`
    /// of a flat surface with the unit parameterisation ([`LocalGeometry::FLAT`]; what matters
    /// only for a `bumpmap`).
    pub fn eval(&self, uv: Vec2, wo: Vec3, wi: Vec3) -> Rgb {
        self.eval_at(&self.shading_point(uv, &LocalGeometry::FLAT), wo, wi)
    }

    /// Solid-angle pdf with which [`Material::sample`] produces `wi` through non-delta
    /// components (at `uv` of a flat surface, as [`Material::eval`]).
    ///
    /// For a material mixing a delta and a smooth lobe (`plastic`) this is the probability of
    /// choosing the smooth lobe times its density, so it integrates to less than one.
    pub fn pdf(&self, uv: Vec2, wo: Vec3, wi: Vec3) -> f32 {
        self.pdf_at(&self.shading_point(uv, &LocalGeometry::FLAT), wo, wi)
    }

    /// Samples a direction `wi`; `u_lobe` chooses among components, `u` warps within one (at
    /// `uv` of a flat surface, as [`Material::eval`]).
    ///
    /// Delta samples (`delta = true`) carry the probability of their lobe as `pdf`; smooth
    /// samples carry `pdf(wi)` and `weight = eval(wi) / pdf(wi)`. `None` when nothing is
    /// scattered (seen from behind, sampled below the surface, degenerate input).
    pub fn sample(&self, uv: Vec2, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        self.sample_at(&self.shading_point(uv, &LocalGeometry::FLAT), wo, u_lobe, u)
    }

    /// [`Material::eval`] at the shading point `sp` (directions in its unperturbed frame).
    ///
    /// With a [`Perturbation`] (Mitsuba's `PerturbedBSDF::eval`): zero unless `wi` lies on the
    /// same side of the unperturbed and the perturbed surface; else the BSDF's value in the
    /// perturbed frame, times the shadowing term.
    pub fn eval_at(&self, sp: &ShadingPoint, wo: Vec3, wi: Vec3) -> Rgb {
        let value = match self.perturbed_view(sp, wo) {
            None => self.eval_oriented(sp.uv, wo, wi, self.two_sided),
            Some(v) => match v.to_local(wo, wi) {
                Some((wo_p, wi_p, wi)) => self.eval_oriented(sp.uv, wo_p, wi_p, v.nested_two_sided) * v.perturbation.shadowing(v.frame.n, wi),
                None => Rgb::ZERO,
            },
        };
        if value.is_finite() {
            value.max(Rgb::ZERO)
        } else {
            Rgb::ZERO
        }
    }

    /// [`Material::pdf`] at the shading point `sp` (the nested BSDF's pdf in the perturbed
    /// frame, zero where [`Material::eval_at`] rejects `wi`).
    pub fn pdf_at(&self, sp: &ShadingPoint, wo: Vec3, wi: Vec3) -> f32 {
        let pdf = match self.perturbed_view(sp, wo) {
            None => self.pdf_oriented(sp.uv, wo, wi, self.two_sided),
            Some(v) => match v.to_local(wo, wi) {
                Some((wo_p, wi_p, _)) => self.pdf_oriented(sp.uv, wo_p, wi_p, v.nested_two_sided),
                None => 0.0,
            },
        };
        if is_positive_finite(pdf) {
            pdf
        } else {
            0.0
        }
    }

    /// [`Material::sample`] at the shading point `sp`: with a [`Perturbation`], the BSDF is
    /// sampled in the perturbed frame and the sample dropped where it lies on different sides
    /// of the two frames; its weight carries the shadowing term.
    pub fn sample_at(&self, sp: &ShadingPoint, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if !wo.is_finite() {
            return None;
        }
        let s = match self.perturbed_view(sp, wo) {
            None => self.sample_oriented(sp.uv, wo, u_lobe, u, self.two_sided)?,
            Some(v) => {
                let (wo, _) = v.mirror(wo, wo);
                let mut s = self.sample_oriented(sp.uv, v.frame.to_local(wo), u_lobe, u, v.nested_two_sided)?;
                let wi = v.frame.to_world(s.wi);
                if !(s.wi.z * wi.z > 0.0) {
                    return None;
                }
                s.weight *= v.perturbation.shadowing(v.frame.n, wi);
                s.wi = v.mirror(wi, wi).0;
                s
            }
        };
        let valid = s.wi.is_finite() && s.weight.is_finite() && s.pdf.is_finite() && s.pdf > 0.0;
        valid.then(|| BsdfSample {
            weight: s.weight.max(Rgb::ZERO),
            ..s
        })
    }

    /// The perturbed frame at `sp` seen from `wo`, where the material has a perturbation.
    #[inline]
    fn perturbed_view(&self, sp: &ShadingPoint, wo: Vec3) -> Option<PerturbedView<'_>> {
        let (perturbation, normal) = (self.shading.as_ref()?, sp.normal?);
        let inner = perturbation.inside_two_sided && self.two_sided && !self.bsdf.is_inherently_two_sided();
        let mirrored = inner && wo.z < 0.0;
        let wo = if mirrored { flip_z(wo) } else { wo };
        Some(PerturbedView { perturbation, frame: perturbation.frame(normal, wo), mirrored, nested_two_sided: self.two_sided && !inner })
    }

    /// The BSDF's value with the two-sided logic `two_sided`.
    #[inline]
    fn eval_oriented(&self, uv: Vec2, wo: Vec3, wi: Vec3, two_sided: bool) -> Rgb {
        match self.orient(wo, wi, two_sided) {
            Some((wo, wi)) => self.bsdf.eval(uv, wo, wi),
            None => Rgb::ZERO,
        }
    }

    /// The BSDF's pdf with the two-sided logic `two_sided`.
    #[inline]
    fn pdf_oriented(&self, uv: Vec2, wo: Vec3, wi: Vec3, two_sided: bool) -> f32 {
        match self.orient(wo, wi, two_sided) {
            Some((wo, wi)) => self.bsdf.pdf(uv, wo, wi),
            None => 0.0,
        }
    }

    /// The BSDF's sample with the two-sided logic `two_sided` (unvalidated).
    #[inline]
    fn sample_oriented(&self, uv: Vec2, wo: Vec3, u_lobe: f32, u: Vec2, two_sided: bool) -> Option<BsdfSample> {
        let flip = self.flips(wo, two_sided)?;
        let local_wo = if flip { flip_z(wo) } else { wo };
        let mut s = self.bsdf.sample(uv, local_wo, u_lobe, u)?;
        if flip {
            s.wi = flip_z(s.wi);
        }
        Some(s)
    }

    /// Starts loading the albedo texels at `uv` into the cache (a hint: no effect on any
    /// result), so that the miss of the lookups to come overlaps the work before them.
    #[inline]
    pub fn prefetch(&self, uv: Vec2) {
        match &self.bsdf {
            Bsdf::Diffuse(m) => m.reflectance.prefetch(uv),
            Bsdf::Plastic(m) => m.diffuse_reflectance.prefetch(uv),
            Bsdf::Principled(m) => m.base_color.prefetch(uv),
            _ => {}
        }
    }

    /// True when the material has a non-delta component, so that light sampling can help.
    pub fn has_smooth_component(&self) -> bool {
        match &self.bsdf {
            Bsdf::Conductor(m) => m.distribution.is_some(),
            Bsdf::Dielectric(m) => m.distribution.is_some(),
            Bsdf::ThinDielectric(_) => false,
            Bsdf::Diffuse(_) | Bsdf::Plastic(_) | Bsdf::Principled(_) | Bsdf::PrincipledThin(_) => true,
            Bsdf::Blend(m) => m.has_smooth_component(),
        }
    }

    /// True when the material can transmit light to the other side of the surface.
    pub fn has_transmission(&self) -> bool {
        match &self.bsdf {
            Bsdf::Blend(m) => m.has_transmission(),
            bsdf => bsdf.is_inherently_two_sided(),
        }
    }

    /// Opacity at `uv` (1 when the material has no mask).
    pub fn opacity(&self, uv: Vec2) -> f32 {
        self.opacity.as_ref().map_or(1.0, |t| t.eval(uv).x.clamp(0.0, 1.0))
    }

    /// Whether `(wo, wi)` are mirrored to the front side before the BSDF sees them, with the
    /// two-sided logic `two_sided`: `false` from the front, for dielectrics (they tell inside
    /// from outside by the sign of `wo.z`) and for blends that are not two-sided themselves
    /// (their nested materials decide); `true` for two-sided materials seen from behind;
    /// `None` when a one-sided reflective material is seen from behind.
    fn flips(&self, wo: Vec3, two_sided: bool) -> Option<bool> {
        if wo.z >= 0.0 || self.bsdf.is_inherently_two_sided() {
            Some(false)
        } else if two_sided {
            Some(true)
        } else if matches!(self.bsdf, Bsdf::Blend(_)) {
            Some(false)
        } else {
            None
        }
    }

    /// `(wo, wi)` as the BSDF sees them (see [`Material::flips`]).
    fn orient(&self, wo: Vec3, wi: Vec3, two_sided: bool) -> Option<(Vec3, Vec3)> {
        Some(if self.flips(wo, two_sided)? { (flip_z(wo), flip_z(wi)) } else { (wo, wi) })
    }
}

impl PerturbedView<'_> {
    /// `(a, b)` mirrored to the front for a back-side hit of `twosided(normalmap(X))`.
    #[inline]
    fn mirror(&self, a: Vec3, b: Vec3) -> (Vec3, Vec3) {
        if self.mirrored {
            (flip_z(a), flip_z(b))
        } else {
            (a, b)
        }
    }

    /// `wo` and `wi` in the perturbed frame, with `wi` as mirrored (for the shadowing term);
    /// `None` where `wi` lies on different sides of the unperturbed and the perturbed surface
    /// (Mitsuba's `PerturbedBSDF` evaluates nothing there).
    #[inline]
    fn to_local(&self, wo: Vec3, wi: Vec3) -> Option<(Vec3, Vec3, Vec3)> {
        let (wo, wi) = self.mirror(wo, wi);
        let (wo_p, wi_p) = (self.frame.to_local(wo), self.frame.to_local(wi));
        (wi.z * wi_p.z > 0.0).then_some((wo_p, wi_p, wi))
    }
}

/// `x > 0` and finite (false for NaN).
#[inline]
pub(crate) fn is_positive_finite(x: f32) -> bool {
    x > 0.0 && x.is_finite()
}

/// Mirror image through the tangent plane.
#[inline]
fn flip_z(v: Vec3) -> Vec3 {
    Vec3::new(v.x, v.y, -v.z)
}

impl Bsdf {
    /// Dielectrics (and a transmissive `principled`, and `principledthin`) scatter from both faces by construction
    /// and are never flipped.
    fn is_inherently_two_sided(&self) -> bool {
        match self {
            Bsdf::Dielectric(_) | Bsdf::ThinDielectric(_) | Bsdf::PrincipledThin(_) => true,
            Bsdf::Principled(m) => m.has_transmission(),
            _ => false,
        }
    }
}

/// Dispatch to the model of the family.
impl BsdfModel for Bsdf {
    fn eval(&self, uv: Vec2, wo: Vec3, wi: Vec3) -> Rgb {
        match self {
            Bsdf::Diffuse(m) => m.eval(uv, wo, wi),
            Bsdf::Conductor(m) => m.eval(uv, wo, wi),
            Bsdf::Dielectric(m) => m.eval(uv, wo, wi),
            Bsdf::ThinDielectric(m) => m.eval(uv, wo, wi),
            Bsdf::Plastic(m) => m.eval(uv, wo, wi),
            Bsdf::Blend(m) => m.eval(uv, wo, wi),
            Bsdf::Principled(m) => m.eval(uv, wo, wi),
            Bsdf::PrincipledThin(m) => m.eval(uv, wo, wi),
        }
    }

    fn pdf(&self, uv: Vec2, wo: Vec3, wi: Vec3) -> f32 {
        match self {
            Bsdf::Diffuse(m) => m.pdf(uv, wo, wi),
            Bsdf::Conductor(m) => m.pdf(uv, wo, wi),
            Bsdf::Dielectric(m) => m.pdf(uv, wo, wi),
            Bsdf::ThinDielectric(m) => m.pdf(uv, wo, wi),
            Bsdf::Plastic(m) => m.pdf(uv, wo, wi),
            Bsdf::Blend(m) => m.pdf(uv, wo, wi),
            Bsdf::Principled(m) => m.pdf(uv, wo, wi),
            Bsdf::PrincipledThin(m) => m.pdf(uv, wo, wi),
        }
    }

    fn sample(&self, uv: Vec2, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        match self {
            Bsdf::Diffuse(m) => m.sample(uv, wo, u_lobe, u),
            Bsdf::Conductor(m) => m.sample(uv, wo, u_lobe, u),
            Bsdf::Dielectric(m) => m.sample(uv, wo, u_lobe, u),
            Bsdf::ThinDielectric(m) => m.sample(uv, wo, u_lobe, u),
            Bsdf::Plastic(m) => m.sample(uv, wo, u_lobe, u),
            Bsdf::Blend(m) => m.sample(uv, wo, u_lobe, u),
            Bsdf::Principled(m) => m.sample(uv, wo, u_lobe, u),
            Bsdf::PrincipledThin(m) => m.sample(uv, wo, u_lobe, u),
        }
    }
}
