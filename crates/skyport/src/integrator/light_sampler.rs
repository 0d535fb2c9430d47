//! Next-event estimation's lights: one light picked uniformly (as Mitsuba 3 does), then a
//! direction towards it, by the integrator's dome sampling strategy for the dome and by the
//! light's own sampling for an area light; and the pdfs with which that would have produced
//! a direction that BSDF sampling found, for the MIS weights.

// `!(x > 0.0)` is meant: it is also true for NaN, which must drop the sample.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use glam::{Vec2, Vec3};

use super::dome_sampling::{DeferredPdf, PointMixture, ShadingContext};
use super::DomeSampling;
use crate::geometry::ray::offset_ray_origin;
use crate::geometry::{Ray, SurfaceInteraction};
use crate::lights::{Dome, DomeDirection, LightRef, LightSample, SampleRadiance};
use crate::scene::Scene;
use crate::Rgb;

/// The dome strategy's solid-angle pdf of direction `d` at shading point `at`, from the
/// point's techniques `mixture` if kept.
#[inline]
fn strategy_pdf(dome_sampling: &DomeSampling, dome: &Dome, at: &ShadingContext, mixture: Option<&PointMixture>, d: &DomeDirection) -> f32 {
    match mixture {
        Some(point) => dome_sampling.pdf_towards_at(dome, point, d),
        None => dome_sampling.pdf(dome, at, d.d),
    }
}

/// A light sample of next-event estimation, whose pdf ([`NeeSample::pdf`]) a dome sample of
/// a mixture of techniques completes only where it is asked for (once its shadow ray is free).
#[derive(Clone, Copy, Debug)]
pub(crate) struct NeeSample {
    /// Unit direction from the shading point towards the light.
    pub wi: Vec3,
    /// Radiance arriving along `wi` if nothing blocks it (read with `Lights::resolve`).
    pub radiance: SampleRadiance,
    /// The shadow ray.
    pub shadow: Ray,
    /// How far the shadow ray must be free.
    pub t_max: f32,
    /// The dome strategy's pdf, or the area light's; the light's selection probability
    /// multiplies either.
    pdf: DeferredPdf,
    selection: f32,
}

impl NeeSample {
    /// The sample's solid-angle pdf, with the light's selection probability, from the same
    /// `mixture` that [`sample_light`] was given; `None` where it is not positive and finite
    /// (the sample is dropped).
    pub(crate) fn pdf(&self, scene: &Scene, dome_sampling: &DomeSampling, mixture: Option<&PointMixture>) -> Option<f32> {
        let pdf = match (&self.pdf, &scene.lights.dome, mixture) {
            (DeferredPdf::Known(pdf), _, _) => *pdf,
            (deferred, Some(dome), Some(point)) => dome_sampling.deferred_pdf(dome, point, deferred),
            _ => return None,
        } * self.selection;
        (pdf > 0.0 && pdf.is_finite()).then_some(pdf)
    }
}

/// Picks a light with `u_select` and samples it from `si` (the dome with `dome_sampling` as
/// seen from `at`, the shading context of `si`, whose techniques there are `mixture` if
/// already computed).
#[allow(clippy::too_many_arguments)]
pub(crate) fn sample_light(
    scene: &Scene,
    dome_sampling: &DomeSampling,
    si: &SurfaceInteraction,
    at: &ShadingContext,
    mixture: Option<&PointMixture>,
    u_select: f32,
    u_extra: f32,
    u: Vec2,
) -> Option<NeeSample> {
    let lights = &scene.lights;
    let selection = lights.selection_probability();
    match lights.choose(u_select)? {
        LightRef::Dome => {
            let dome = lights.dome.as_ref()?;
            let (direction, radiance, pdf) = match mixture {
                Some(point) => {
                    let s = dome_sampling.sample_deferred_at(dome, point, u_extra, u)?;
                    (s.direction, s.radiance, s.pdf)
                }
                None => {
                    let s = dome_sampling.sample(dome, at, u_extra, u)?;
                    (s.direction, s.radiance, DeferredPdf::Known(s.pdf))
                }
            };
            // A zero radiance known now saves the shadow ray; one in a map is read only once
            // the shadow ray is free (SampleRadiance).
            if !pdf.is_positive() || radiance == SampleRadiance::Known(Rgb::ZERO) {
                return None;
            }
            // The light is at infinity: the shadow ray goes on for ever.
            let shadow = Ray::new(offset_ray_origin(si.p, si.ng, direction), direction);
            Some(NeeSample { wi: direction, radiance, shadow, t_max: f32::INFINITY, pdf, selection })
        }
        LightRef::Area(i) => {
            let s: LightSample = lights.areas[i as usize].sample_li(&scene.triangles, &scene.spheres, si.p, si.ng, u_extra, u)?;
            Some(NeeSample { wi: s.wi, radiance: s.radiance, shadow: s.shadow, t_max: s.t_max, pdf: DeferredPdf::Known(s.pdf), selection })
        }
    }
}

/// Solid-angle pdf with which next-event estimation at shading point `at` (dome techniques
/// `mixture` if kept) would have picked the escaping direction `d` (converted for the dome).
pub(crate) fn escaped_pdf(scene: &Scene, dome_sampling: &DomeSampling, at: &ShadingContext, mixture: Option<&PointMixture>, d: &DomeDirection) -> f32 {
    let Some(dome) = &scene.lights.dome else { return 0.0 };
    scene.lights.selection_probability() * strategy_pdf(dome_sampling, dome, at, mixture, d)
}

/// Solid-angle pdf with which next-event estimation at `p` would have picked the point
/// `hit` of an emitter along `d`.
pub(crate) fn emitter_pdf(scene: &Scene, hit: &SurfaceInteraction, p: Vec3, d: Vec3) -> f32 {
    scene.lights.areas[hit.emitter as usize].pdf_li(hit, p, d, scene.lights.selection_probability())
}
