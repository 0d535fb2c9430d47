//! Unidirectional path tracing with next-event estimation, combined with BSDF sampling by
//! multiple importance sampling (Veach 1997, ch. 9, power heuristic with beta = 2), Russian
//! roulette and `max_depth` with exactly Mitsuba 3's meaning (`path.cpp`).

// `!(x > 0.0)` is meant: it is also true for NaN, which must end a path or drop a sample.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::sync::Arc;

use glam::Vec3;
use portal_sampling::frame::Frame;
use portal_sampling::mis::power_heuristic;

use super::dome_sampling::{PointMixture, ShadingContext};
use super::guiding::quadtree::DirectionalQuadtree;
use super::guiding::{orientation, Guide, PathRecorder, GUIDE_FRACTION};
use super::light_sampler::{emitter_pdf, escaped_pdf, sample_light};
use super::DomeSampling;
use crate::geometry::mesh::NO_EMITTER;
use crate::geometry::ray::offset_ray_origin;
use crate::geometry::{Ray, SurfaceInteraction};
use crate::materials::{BsdfSample, LocalGeometry, Material, ShadingPoint};
use crate::sampler::Sampler;
use crate::description::IntegratorDesc;
use crate::scene::Scene;
use crate::Rgb;

/// Ray counts of one or more paths.
#[derive(Clone, Copy, Debug, Default)]
pub struct PathCounters {
    /// Closest-hit rays traced (camera and continuation rays).
    pub rays: u64,
    /// Shadow rays traced.
    pub shadow_rays: u64,
}

/// The path tracer's settings.
#[derive(Clone, Debug)]
pub struct PathIntegrator {
    /// Longest path in vertices (Mitsuba: 1 = emitters seen directly, 2 = direct lighting);
    /// `None` for unbounded.
    pub max_depth: Option<u32>,
    /// Depth from which Russian roulette may end paths.
    pub rr_depth: u32,
    /// Camera rays that hit an emitter directly see black.
    pub hide_emitters: bool,
    /// How next-event estimation samples the dome.
    pub dome_sampling: DomeSampling,
    /// The trained guide of the bounces ([`super::guiding`]), if guiding is on.
    pub guide: Option<Arc<Guide>>,
}

/// The previous path vertex, for the MIS weight of an emitter hit by a BSDF-sampled ray.
struct PrevVertex {
    /// The point, its normal turned to the side the path arrived from, and its material's
    /// side of light, as the dome techniques saw them.
    at: ShadingContext,
    bsdf_pdf: f32,
    delta: bool,
    /// Which of the path's two mixture slots holds the dome techniques there, kept from
    /// next-event estimation (computing them again for the escaped ray's pdf costs as much,
    /// for portal-masked sampling, as sampling).
    mixture: Option<usize>,
}

/// A shading point where next-event estimation runs, as a [`VertexObserver`] sees it
/// (`'m`: the lifetime of the integrator's dome techniques).
pub struct NeeVertex<'a, 'm> {
    /// The surface point.
    pub si: &'a SurfaceInteraction,
    /// Its shading frame.
    pub frame: Frame,
    /// Direction towards the previous vertex, world space.
    pub wo_world: Vec3,
    /// The same in the shading frame.
    pub wo: Vec3,
    /// The material there.
    pub material: &'a Material,
    /// What the material needs of the point (uv, perturbed normal).
    pub sp: ShadingPoint,
    /// Path throughput up to this vertex.
    pub beta: Rgb,
    /// The dome techniques at the point (`None` without a dome).
    pub(crate) mixture: Option<&'a PointMixture<'m>>,
}

/// Sees every vertex where a path does next-event estimation (the pilot pass of
/// [`super::mixture_tuning`]); `()` sees nothing and costs nothing.
pub trait VertexObserver {
    /// Called before next-event estimation at `vertex`.
    fn observe(&mut self, scene: &Scene, vertex: &NeeVertex<'_, '_>);
}

impl VertexObserver for () {
    #[inline(always)]
    fn observe(&mut self, _scene: &Scene, _vertex: &NeeVertex<'_, '_>) {}
}

impl PathIntegrator {
    /// The integrator a scene asks for, with the dome's own sampling.
    pub fn from_desc(desc: &IntegratorDesc) -> Self {
        Self {
            max_depth: u32::try_from(desc.max_depth).ok(),
            rr_depth: desc.rr_depth,
            hide_emitters: desc.hide_emitters,
            dome_sampling: DomeSampling::dome(),
            guide: None,
        }
    }

    /// Radiance arriving along `ray` (an estimate with one path).
    pub fn li(&self, scene: &Scene, ray: Ray, sampler: &mut Sampler, counters: &mut PathCounters) -> Rgb {
        self.li_observed(scene, ray, sampler, counters, &mut ())
    }

    /// [`li`](Self::li), showing `observer` every vertex where next-event estimation runs.
    pub fn li_observed<O: VertexObserver>(
        &self,
        scene: &Scene,
        ray: Ray,
        sampler: &mut Sampler,
        counters: &mut PathCounters,
        observer: &mut O,
    ) -> Rgb {
        self.trace(scene, ray, sampler, counters, observer, &mut ())
    }

    /// [`li`](Self::li), showing `recorder` the guided vertices and every contribution (the
    /// guide's training).
    pub fn li_recorded<R: PathRecorder>(
        &self,
        scene: &Scene,
        ray: Ray,
        sampler: &mut Sampler,
        counters: &mut PathCounters,
        recorder: &mut R,
    ) -> Rgb {
        self.trace(scene, ray, sampler, counters, &mut (), recorder)
    }

    fn trace<O: VertexObserver, R: PathRecorder>(
        &self,
        scene: &Scene,
        mut ray: Ray,
        sampler: &mut Sampler,
        counters: &mut PathCounters,
        observer: &mut O,
        recorder: &mut R,
    ) -> Rgb {
        let max_depth = self.max_depth.unwrap_or(u32::MAX);
        let mut l = Rgb::ZERO;
        if max_depth == 0 {
            return l;
        }
        let mut beta = Rgb::ONE;
        let mut eta = 1.0f32;
        let mut depth = 0u32;
        let mut prev: Option<PrevVertex> = None;
        // The dome techniques at this vertex and at the previous one, updated in place (a
        // mixture holds every portal's view, kilobytes that moving per vertex would copy).
        let mut mixtures = [PointMixture::empty(), PointMixture::empty()];
        let mut slot = 0;
        loop {
            counters.rays += 1;
            let show_emitters = depth > 0 || !self.hide_emitters;
            // Next-event estimation's random numbers for the vertex this ray finds, drawn
            // whether or not they are used so that each path consumes its stream in the same
            // pattern, and before the ray is traced so that the dome's sampling tables load
            // during the traversal.
            let (u_light, u_light_extra, u_light2) = (sampler.next_1d(), sampler.next_1d(), sampler.next_2d());
            let mask_seed = sampler.next_u64();
            let dome = scene.lights.dome.as_ref().filter(|_| depth + 1 < max_depth);
            if let Some(dome) = dome {
                self.dome_sampling.prefetch(dome, u_light2);
            }
            let Some(si) = scene.intersect(&ray, f32::INFINITY, sampler.next_u64()) else {
                if let (Some(dome), true) = (scene.lights.dome.as_ref(), show_emitters) {
                    // Radiance and pdf read the same map coordinates, converted once; the
                    // pdf's table is loaded while the radiance's texels are.
                    let toward = dome.towards(ray.d);
                    let mis = prev.as_ref().filter(|pv| !pv.delta);
                    if mis.is_some() {
                        dome.prefetch_towards(&toward);
                    }
                    let radiance = dome.radiance_towards(&toward);
                    let weight = match mis {
                        Some(pv) => {
                            recorder.dome_seen(pv.at.p, orientation(pv.at.n), ray.d, radiance, pv.bsdf_pdf);
                            power_heuristic(1.0, pv.bsdf_pdf, 1.0, escaped_pdf(scene, &self.dome_sampling, &pv.at, pv.mixture.map(|i| &mixtures[i]), &toward))
                        }
                        None => 1.0,
                    };
                    let c = beta * radiance * weight;
                    recorder.contribution(c);
                    l += c;
                }
                break;
            };
            let wo_world = -ray.d;
            if si.emitter != NO_EMITTER && show_emitters {
                let le = scene.emitted(&si, wo_world);
                if le != Rgb::ZERO {
                    let weight = match &prev {
                        Some(pv) if !pv.delta => {
                            power_heuristic(1.0, pv.bsdf_pdf, 1.0, emitter_pdf(scene, &si, pv.at.p, ray.d))
                        }
                        _ => 1.0,
                    };
                    let c = beta * le * weight;
                    recorder.contribution(c);
                    l += c;
                }
            }
            if depth + 1 >= max_depth {
                break;
            }
            let material = &scene.materials[si.material as usize];
            material.prefetch(si.uv);
            if let Some(dome) = dome {
                self.dome_sampling.prefetch_cells(dome, u_light2);
            }
            let frame = si.shading_frame();
            let wo = frame.to_local(wo_world);
            let sp = shading_point(material, &si, &frame);
            // The guide's distribution here, where the material may be guided (it reflects
            // only, and not only by delta lobes).
            let guidable = material.has_smooth_component() && !material.has_transmission();
            let n = if si.ng.dot(wo_world) < 0.0 { -si.ng } else { si.ng };
            let at = ShadingContext { p: si.p, n, reflects_only: !material.has_transmission() };
            let class = orientation(n);
            let guide: Option<&DirectionalQuadtree> = self.guide.as_deref().filter(|_| guidable).and_then(|g| g.at(si.p, class));

            // Next-event estimation.
            let mut kept = None;
            if material.has_smooth_component() {
                if scene.lights.dome.is_some() {
                    self.dome_sampling.update(&mut mixtures[slot], &at);
                    kept = Some(slot);
                }
                let mixture = kept.map(|i| &mixtures[i]);
                observer.observe(scene, &NeeVertex { si: &si, frame, wo_world, wo, material, sp, beta, mixture });
                if let Some(ls) = sample_light(scene, &self.dome_sampling, &si, &at, mixture, u_light, u_light_extra, u_light2) {
                    let wi = frame.to_local(ls.wi);
                    let consistent = same_side_consistent(&si, wo_world, ls.wi, wo, wi);
                    // A shadow ray is only traced where the BSDF can be nonzero. Where that
                    // is decided by the side alone (a reflecting, unperturbed material is
                    // zero below its surface), the ray goes first and the BSDF is read after
                    // it, by when the texels prefetched at the hit have arrived; otherwise
                    // the BSDF is evaluated first.
                    // `early`: the BSDF evaluated before the shadow ray, `None` where it is read after.
                    let reflects_unperturbed = material.shading.is_none() && !material.has_transmission();
                    let early = if !consistent {
                        Some(Rgb::ZERO)
                    } else if reflects_unperturbed {
                        None
                    } else {
                        Some(material.eval_at(&sp, wo, wi))
                    };
                    let may_contribute = early.map_or(wo.z * wi.z > 0.0, |f| f != Rgb::ZERO);
                    if may_contribute {
                        counters.shadow_rays += 1;
                        let f = if scene.occluded(&ls.shadow, ls.t_max, mask_seed) { Rgb::ZERO } else { early.unwrap_or_else(|| material.eval_at(&sp, wo, wi)) };
                        if f != Rgb::ZERO {
                            if let Some(pdf) = ls.pdf(scene, &self.dome_sampling, mixture) {
                                let radiance = scene.lights.resolve(ls.radiance);
                                if ls.t_max == f32::INFINITY {
                                    recorder.dome_seen(si.p, class, ls.wi, radiance, pdf);
                                }
                                let bsdf_pdf = material.pdf_at(&sp, wo, wi);
                                let weight = power_heuristic(1.0, pdf, 1.0, guided_pdf(guide, bsdf_pdf, ls.wi));
                                let c = beta * f * radiance * (weight / pdf);
                                recorder.contribution(c);
                                l += c;
                            }
                        }
                    }
                }
            }

            // BSDF sampling, or where a guide is, the one-sample mixture of the guide and the
            // BSDF (Müller et al. 2017, sec. 4): the guide drawn with `GUIDE_FRACTION`, each
            // direction weighted by the mixture's pdf; a delta lobe, which only the BSDF
            // draws, by its probability `1 - GUIDE_FRACTION` of being drawn at all.
            let u_guide = if self.guide.is_some() { sampler.next_1d() } else { 1.0 };
            let (u_lobe, u_bsdf) = (sampler.next_1d(), sampler.next_2d());
            let bs = match guide {
                Some(q) if u_guide < GUIDE_FRACTION => {
                    let Some((wi_world, _)) = q.sample(u_bsdf) else { break };
                    let wi = frame.to_local(wi_world);
                    if !same_side_consistent(&si, wo_world, wi_world, wo, wi) {
                        break;
                    }
                    let f = material.eval_at(&sp, wo, wi);
                    let pdf = guided_pdf(guide, material.pdf_at(&sp, wo, wi), wi_world);
                    if f == Rgb::ZERO || !(pdf > 0.0) {
                        break;
                    }
                    BsdfSample { wi, weight: f / pdf, pdf, delta: false, eta: 1.0 }
                }
                _ => {
                    let Some(mut bs) = material.sample_at(&sp, wo, u_lobe, u_bsdf) else { break };
                    if guide.is_some() {
                        if bs.delta {
                            bs.weight /= 1.0 - GUIDE_FRACTION;
                        } else {
                            let pdf = guided_pdf(guide, bs.pdf, frame.to_world(bs.wi));
                            bs.weight *= bs.pdf / pdf;
                            bs.pdf = pdf;
                        }
                    }
                    bs
                }
            };
            let wi_world = frame.to_world(bs.wi);
            if !same_side_consistent(&si, wo_world, wi_world, wo, bs.wi) {
                break;
            }
            beta *= bs.weight;
            eta *= bs.eta;
            prev = Some(PrevVertex { at, bsdf_pdf: bs.pdf, delta: bs.delta, mixture: kept });
            slot ^= 1;
            ray = Ray::new(offset_ray_origin(si.p, si.ng, wi_world), wi_world);
            depth += 1;

            // Russian roulette (Mitsuba 3: survival probability max(beta) * eta^2, at most 0.95).
            let beta_max = beta.max_element();
            if !(beta_max > 0.0) || !beta_max.is_finite() {
                break;
            }
            let u_rr = sampler.next_1d();
            if depth >= self.rr_depth {
                let q = (beta_max * eta * eta).min(0.95);
                if u_rr >= q {
                    break;
                }
                beta /= q;
            }
            if guidable && !bs.delta {
                recorder.vertex(si.p, class, wi_world, bs.pdf, beta);
            }
        }
        l
    }
}

/// The density of the direction `d` (world space) at a vertex whose BSDF gives it
/// `bsdf_pdf`: that alone without a guide, the guide mixture's with one.
#[inline]
fn guided_pdf(guide: Option<&DirectionalQuadtree>, bsdf_pdf: f32, d: Vec3) -> f32 {
    match guide {
        Some(q) => GUIDE_FRACTION * q.pdf(d) + (1.0 - GUIDE_FRACTION) * bsdf_pdf,
        None => bsdf_pdf,
    }
}

/// The material's view of the hit `si` with shading frame `frame`: the perturbed normal is
/// computed (one texture lookup) only for a material with a normal or bump map.
#[inline]
pub(crate) fn shading_point(material: &Material, si: &SurfaceInteraction, frame: &Frame) -> ShadingPoint {
    match material.shading {
        None => ShadingPoint::unperturbed(si.uv),
        Some(_) => material.shading_point(si.uv, &LocalGeometry::new(frame, si.dp_du, si.dp_dv, si.ng)),
    }
}

/// Rejects directions whose side of the geometric surface disagrees with their side of the
/// shading frame (reflection seen as transmission or vice versa), the usual guard against
/// light leaks from shading normals (Veach 1997, section 5.3).
#[inline]
pub(crate) fn same_side_consistent(si: &SurfaceInteraction, wo_world: Vec3, wi_world: Vec3, wo: Vec3, wi: Vec3) -> bool {
    let geometric_reflection = si.ng.dot(wo_world) * si.ng.dot(wi_world) > 0.0;
    let shading_reflection = wo.z * wi.z > 0.0;
    geometric_reflection == shading_reflection
}
