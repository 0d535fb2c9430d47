//! Next-event estimation's lights: one light picked uniformly (as Mitsuba 3 does), then a
//! direction towards it, by the integrator's dome sampling strategy for the dome and by the
//! light's own sampling for an area light; and the pdfs with which that would have produced
//! a direction that BSDF sampling found, for the MIS weights.

// `!(x > 0.0)` is meant: it is also true for NaN, which must drop the sample.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use glam::{Vec2, Vec3};

use super::dome_sampling::{PointMixture, ShadingContext};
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

/// Picks a light with `u_select` and samples it from `si` (the dome with `dome_sampling` as
/// seen from `at`, the shading context of `si`, whose techniques there are `mixture` if
/// already computed). The pdf includes the light's selection probability.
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
) -> Option<LightSample> {
    let lights = &scene.lights;
    let selection = lights.selection_probability();
    match lights.choose(u_select)? {
        LightRef::Dome => {
            let dome = lights.dome.as_ref()?;
            let s = match mixture {
                Some(point) => dome_sampling.sample_at(dome, point, u_extra, u)?,
                None => dome_sampling.sample(dome, at, u_extra, u)?,
            };
            // A zero radiance known now saves the shadow ray; one in a map is read only once
            // the shadow ray is free (SampleRadiance).
            if !(s.pdf > 0.0) || s.radiance == SampleRadiance::Known(Rgb::ZERO) {
                return None;
            }
            // The light is at infinity: the shadow ray goes on for ever.
            let shadow = Ray::new(offset_ray_origin(si.p, si.ng, s.direction), s.direction);
            Some(LightSample { wi: s.direction, radiance: s.radiance, pdf: s.pdf * selection, shadow, t_max: f32::INFINITY })
        }
        LightRef::Area(i) => {
            let mut s = lights.areas[i as usize].sample_li(&scene.triangles, &scene.spheres, si.p, si.ng, u_extra, u)?;
            s.pdf *= selection;
            Some(s)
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
