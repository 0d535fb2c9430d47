//! Next-event estimation's lights: one light picked uniformly (as Mitsuba 3 does), then a
//! direction towards it, by the integrator's dome sampling strategy for the dome and by the
//! light's own sampling for an area light; and the pdfs with which that would have produced
//! a direction that BSDF sampling found, for the MIS weights.
//!
//! Where a learned dome is given (a directional quadtree of the dome radiance seen from the
//! shading point's region, [`super::guiding`]), the dome's directions come from the one-sample
//! mixture `LEARNED_DOME_FRACTION · learned + (1 - LEARNED_DOME_FRACTION) · strategy`, a
//! defensive mixture: the strategy keeps its share, so the estimate stays unbiased wherever
//! the learned distribution is wrong or empty.

// `!(x > 0.0)` is meant: it is also true for NaN, which must drop the sample.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use glam::{Vec2, Vec3};

use super::dome_sampling::PointMixture;
use super::guiding::quadtree::DirectionalQuadtree;
use super::guiding::{mixture_pdf, LEARNED_DOME_FRACTION};
use super::DomeSampling;
use crate::geometry::ray::offset_ray_origin;
use crate::geometry::{Ray, SurfaceInteraction};
use crate::lights::{Dome, LightRef, LightSample};
use crate::scene::Scene;
use crate::Rgb;

/// The dome strategy's solid-angle pdf of direction `d` at `p`, from the point's techniques
/// `mixture` if kept.
#[inline]
fn strategy_pdf(dome_sampling: &DomeSampling, dome: &Dome, p: Vec3, mixture: Option<&PointMixture>, d: Vec3) -> f32 {
    match mixture {
        Some(point) => dome_sampling.pdf_at(dome, point, d),
        None => dome_sampling.pdf(dome, p, d),
    }
}

/// Picks a light with `u_select` and samples it from `si` (the dome with `dome_sampling`,
/// whose techniques at `si` are `mixture` if already computed, mixed with `learned` if
/// given, which `u_learned` picks). The pdf includes the light's selection probability.
#[allow(clippy::too_many_arguments)]
pub(crate) fn sample_light(
    scene: &Scene,
    dome_sampling: &DomeSampling,
    si: &SurfaceInteraction,
    mixture: Option<&PointMixture>,
    learned: Option<&DirectionalQuadtree>,
    u_learned: f32,
    u_select: f32,
    u_extra: f32,
    u: Vec2,
) -> Option<LightSample> {
    let lights = &scene.lights;
    let selection = lights.selection_probability();
    match lights.choose(u_select)? {
        LightRef::Dome => {
            let dome = lights.dome.as_ref()?;
            let (direction, radiance, pdf) = match learned {
                Some(q) if u_learned < LEARNED_DOME_FRACTION => {
                    let (d, _) = q.sample(u)?;
                    (d, dome.radiance(d), mixture_pdf(learned, LEARNED_DOME_FRACTION, strategy_pdf(dome_sampling, dome, si.p, mixture, d), d))
                }
                _ => {
                    let s = match mixture {
                        Some(point) => dome_sampling.sample_at(dome, point, u_extra, u)?,
                        None => dome_sampling.sample(dome, si.p, u_extra, u)?,
                    };
                    (s.direction, s.radiance, mixture_pdf(learned, LEARNED_DOME_FRACTION, s.pdf, s.direction))
                }
            };
            if !(pdf > 0.0) || radiance == Rgb::ZERO {
                return None;
            }
            // The light is at infinity: the shadow ray goes on for ever.
            let shadow = Ray::new(offset_ray_origin(si.p, si.ng, direction), direction);
            Some(LightSample { wi: direction, radiance, pdf: pdf * selection, shadow, t_max: f32::INFINITY })
        }
        LightRef::Area(i) => {
            let mut s = lights.areas[i as usize].sample_li(&scene.triangles, &scene.spheres, si.p, si.ng, u_extra, u)?;
            s.pdf *= selection;
            Some(s)
        }
    }
}

/// Solid-angle pdf with which next-event estimation at `p` (whose dome techniques are
/// `mixture` if kept, mixed with `learned` if given) would have picked the escaping
/// direction `d`.
pub(crate) fn escaped_pdf(scene: &Scene, dome_sampling: &DomeSampling, p: Vec3, mixture: Option<&PointMixture>, learned: Option<&DirectionalQuadtree>, d: Vec3) -> f32 {
    let Some(dome) = &scene.lights.dome else { return 0.0 };
    scene.lights.selection_probability() * mixture_pdf(learned, LEARNED_DOME_FRACTION, strategy_pdf(dome_sampling, dome, p, mixture, d), d)
}

/// Solid-angle pdf with which next-event estimation at `p` would have picked the point
/// `hit` of an emitter along `d`.
pub(crate) fn emitter_pdf(scene: &Scene, hit: &SurfaceInteraction, p: Vec3, d: Vec3) -> f32 {
    scene.lights.areas[hit.emitter as usize].pdf_li(hit, p, d, scene.lights.selection_probability())
}
