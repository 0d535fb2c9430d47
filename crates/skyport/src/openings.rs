//! Finding the openings through which the sky lights what the camera sees, and measuring how
//! much of that light a scene's portals cover.
//!
//! Camera paths (BSDF sampling only, so that no portal steers them; a fixed seed) record
//! every ray that leaves the scene for good, weighted by the luminance of its throughput
//! times the sky's radiance: the sky light that reaches the camera through that vertex.
//! [`find_portals`] then finds where each such ray leaves the scene's enclosure and hands
//! the rays to [`portal_sampling::placement`], which clusters and fits the openings;
//! [`measure_coverage`] checks a scene's own portals against the same kind of rays.
//!
//! Enclosure: a point is inside when, along at least two of the building's three axes
//! ([`building_axes`]), geometry lies on both sides (within the scene's size). Inside a
//! room all three hold; in a window's reveal or a roof hole two (the opening's sides);
//! outside the wall's outer face at most one. The exit is the last enclosed point along the
//! ray, marched back from the bounding box and then bisected.

use glam::{Vec2, Vec3};
pub use portal_sampling::placement::{Coverage, Escape, Placement};
use portal_sampling::placement::{place_portals, PlacementOptions};
use portal_sampling::{hash_u64s, Portal};
use rayon::prelude::*;

use crate::film::{spread_over_pixels, PixelFilter};
use crate::geometry::ray::offset_ray_origin;
use crate::geometry::Ray;
use crate::integrator::path::{same_side_consistent, shading_point};
use crate::sampler::{Sampler, SamplerKind};
use crate::scene::Scene;
use crate::spectrum::luminance;
use crate::Rgb;

/// Camera paths [`find_portals`] traces by default (with up to [`MAX_BOUNCES`] bounces,
/// about 80 000 rays, plus the enclosure probes).
pub const DEFAULT_PATHS: u32 = 32768;

/// Camera paths of the coverage check of a render ([`measure_coverage`]).
pub const COVERAGE_PATHS: u32 = 16384;

/// Longest camera path, in surface vertices.
pub const MAX_BOUNCES: u32 = 4;

/// At most this many escapes are located on the enclosure (an even stride over all of
/// them); coverage uses all.
pub const MAX_LOCATED_ESCAPES: usize = 16384;

/// Steps of the march back along an escape from the bounding box to its last enclosed point.
const EXIT_MARCH: u32 = 16;

/// Bisection steps locating an exit after the march (a precision of 2^-13 of the distance
/// to the bounding box).
const EXIT_STEPS: u32 = 8;

/// Seed of the escape paths unless told otherwise (the result depends on the scene only).
pub const DEFAULT_SEED: u64 = 0x6f70_656e_696e_6773;

/// Why openings cannot be looked for.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum OpeningsError {
    /// The scene has no dome light.
    #[error("{0}: the scene has no dome (environment) light, so there is no sky to find openings for")]
    NoDome(String),
}

/// Settings of the escape paths.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EscapeOptions {
    /// Camera paths, spread evenly over the image.
    pub paths: u32,
    /// Seed of their random streams.
    pub seed: u64,
}

impl Default for EscapeOptions {
    fn default() -> Self {
        Self { paths: DEFAULT_PATHS, seed: DEFAULT_SEED }
    }
}

/// The rays that left the scene, from camera paths.
#[derive(Clone, Debug, Default)]
pub struct EscapeSet {
    /// The escapes, in path order (exits unset).
    pub escapes: Vec<Escape>,
    /// The pixel (index in the film's region, row-major) of each escape's camera path.
    pub pixels: Vec<u32>,
    /// Camera paths traced.
    pub paths: u32,
    /// Rays traced.
    pub rays: u64,
}

/// Traces camera paths sampling only the BSDF and records every ray that leaves the scene
/// from a surface (weighted by the luminance of throughput times sky radiance).
/// Deterministic whatever the thread count.
pub fn trace_escapes(scene: &Scene, options: &EscapeOptions) -> Result<EscapeSet, OpeningsError> {
    if scene.lights.dome.is_none() {
        return Err(OpeningsError::NoDome(scene.settings.source.display().to_string()));
    }
    let (x0, y0, width, height) = scene.settings.film.region();
    let paths = options.paths.max(1);
    let filter = PixelFilter::new(scene.settings.film.filter);
    const CHUNK: u32 = 256;
    let chunks: Vec<EscapeSet> = (0..paths.div_ceil(CHUNK))
        .into_par_iter()
        .map(|chunk| {
            let mut out = EscapeSet::default();
            for path in chunk * CHUNK..((chunk + 1) * CHUNK).min(paths) {
                let (col, row) = spread_over_pixels(path, paths, width, height);
                let mut sampler = Sampler::new(SamplerKind::Independent, options.seed, x0 + col, y0 + row, path);
                let pos = Vec2::new((x0 + col) as f32 + 0.5, (y0 + row) as f32 + 0.5) + filter.sample_offset(&mut sampler);
                let pixel = (u64::from(row) * u64::from(width) + u64::from(col)) as u32;
                trace_path(scene, scene.camera.generate_ray(pos), &mut sampler, pixel, &mut out);
                out.paths += 1;
            }
            out
        })
        .collect();
    let mut set = EscapeSet::default();
    for c in chunks {
        set.escapes.extend(c.escapes);
        set.pixels.extend(c.pixels);
        set.paths += c.paths;
        set.rays += c.rays;
    }
    Ok(set)
}

/// One camera path of [`trace_escapes`].
fn trace_path(scene: &Scene, mut ray: Ray, sampler: &mut Sampler, pixel: u32, out: &mut EscapeSet) {
    let mut beta = Rgb::ONE;
    // The vertex the current ray left from, if it is not the camera.
    let mut from: Option<Vec3> = None;
    for _ in 0..=MAX_BOUNCES {
        out.rays += 1;
        let Some(si) = scene.intersect(&ray, f32::INFINITY, sampler.next_u64()) else {
            if let (Some(origin), Some(radiance)) = (from, scene.lights.escaped(ray.d)) {
                let (weight, throughput) = (f64::from(luminance(beta * radiance)), f64::from(luminance(beta)));
                if weight > 0.0 && weight.is_finite() && throughput.is_finite() {
                    out.escapes.push(Escape { origin, direction: ray.d, weight, throughput, exit: None });
                    out.pixels.push(pixel);
                }
            }
            return;
        };
        let material = &scene.materials[si.material as usize];
        let frame = si.shading_frame();
        let wo_world = -ray.d;
        let wo = frame.to_local(wo_world);
        let sp = shading_point(material, &si, &frame);
        let (u_lobe, u) = (sampler.next_1d(), sampler.next_2d());
        let Some(bs) = material.sample_at(&sp, wo, u_lobe, u) else { return };
        let wi_world = frame.to_world(bs.wi);
        if !same_side_consistent(&si, wo_world, wi_world, wo, bs.wi) {
            return;
        }
        beta *= bs.weight;
        if !(beta.max_element() > 0.0 && beta.max_element().is_finite()) {
            return;
        }
        from = Some(si.p);
        ray = Ray::new(offset_ray_origin(si.p, si.ng, wi_world), wi_world);
    }
}

/// The building's axes: the normal direction that carries the most triangle area (within
/// 5°, sign ignored), then the most carrying one perpendicular to it (within 5°), and their
/// cross product; the world axes where the geometry has no such directions.
pub fn building_axes(scene: &Scene) -> [Vec3; 3] {
    const COS_NEAR: f32 = 0.996; // cos 5°
    const SIN_NEAR: f32 = 0.087; // sin 5°
    const SNAP_COSINE: f32 = 0.99985; // cos 1°
    let normals: Vec<(Vec3, f32)> = scene
        .triangles
        .positions
        .iter()
        .filter_map(|[a, b, c]| {
            let n = (*b - *a).cross(*c - *a);
            let area = 0.5 * n.length();
            n.try_normalize().filter(|_| area.is_finite() && area > 0.0).map(|n| (n, area))
        })
        .collect();
    if normals.is_empty() {
        return [Vec3::X, Vec3::Y, Vec3::Z];
    }
    // Candidates: the world axes and the normals of the largest triangles.
    let mut largest: Vec<(Vec3, f32)> = normals.clone();
    largest.sort_by(|a, b| b.1.total_cmp(&a.1));
    let candidates: Vec<Vec3> = [Vec3::X, Vec3::Y, Vec3::Z].into_iter().chain(largest.iter().take(64).map(|n| n.0)).collect();
    // The area-weighted mean of the normals within 5° of `axis` (sign folded), and their area.
    let support = |axis: Vec3| -> (f32, Vec3) {
        let mut sum = Vec3::ZERO;
        let mut area = 0.0;
        for &(n, a) in &normals {
            let c = n.dot(axis);
            if c.abs() >= COS_NEAR {
                sum += n * (a * c.signum());
                area += a;
            }
        }
        (area, sum.try_normalize().unwrap_or(axis))
    };
    let best = |filter: &dyn Fn(Vec3) -> Option<Vec3>| -> Option<Vec3> {
        candidates.iter().filter_map(|&c| filter(c)).map(support).max_by(|a, b| a.0.total_cmp(&b.0)).map(|(_, axis)| axis)
    };
    // Modelled geometry is rarely exactly planar: an axis within 1° of a world axis is it.
    let snap = |a: Vec3| [Vec3::X, Vec3::Y, Vec3::Z].into_iter().map(|w| w * a.dot(w).signum()).find(|w| w.dot(a) > SNAP_COSINE).unwrap_or(a);
    let Some(a1) = best(&|c| Some(c)).map(snap) else { return [Vec3::X, Vec3::Y, Vec3::Z] };
    let perpendicular = |c: Vec3| (c.dot(a1).abs() < SIN_NEAR).then(|| (c - a1 * c.dot(a1)).try_normalize()).flatten();
    let a2 = best(&perpendicular).map(snap).and_then(|a| (a - a1 * a.dot(a1)).try_normalize()).unwrap_or_else(|| a1.any_orthonormal_vector());
    let a3 = a1.cross(a2).normalize();
    // Ordered as the world axes they are closest to, for readable output.
    let mut axes = [a1, a2, a3];
    axes.sort_by_key(|a| {
        let abs = a.abs();
        if abs.x >= abs.y && abs.x >= abs.z {
            0
        } else if abs.y >= abs.z {
            1
        } else {
            2
        }
    });
    axes.map(|a| if a.max_element() < -a.min_element() { -a } else { a })
}

/// The enclosure test of the module docs.
struct Enclosure<'s> {
    scene: &'s Scene,
    axes: [Vec3; 3],
    bounds: (Vec3, Vec3),
    reach: f32,
}

impl Enclosure<'_> {
    /// Whether geometry lies on both sides of `x` along at least two axes (`rays` counts
    /// the probes).
    fn encloses(&self, x: Vec3, rays: &mut u64) -> bool {
        let mut closed = 0;
        for (i, &a) in self.axes.iter().enumerate() {
            let mut blocked = |d: Vec3| {
                *rays += 1;
                self.scene.occluded(&Ray::new(x, d), self.reach, hash_u64s(&[u64::from(x.x.to_bits()), i as u64]))
            };
            if blocked(a) && blocked(-a) {
                closed += 1;
                if closed == 2 {
                    return true;
                }
            } else if closed + (2 - i) < 2 {
                return false;
            }
        }
        false
    }

    /// Where the escape leaves the enclosure for good, `None` if no point along it is
    /// enclosed (it starts outdoors); `rays` counts the probes. A point inside a room can
    /// fail the test where a probe leaves through an opening (under a skylight, in line with
    /// a window), so the exit is the last enclosed point: marched back from where the ray
    /// leaves the bounding box, then bisected.
    fn exit(&self, e: &Escape, rays: &mut u64) -> Option<Vec3> {
        let eps = 1e-4 * self.reach;
        let (o, d) = (e.origin, e.direction);
        // Where the ray leaves the bounding box (slab test).
        let inv = d.recip();
        let t = ((self.bounds.0 - o) * inv).max((self.bounds.1 - o) * inv);
        let far = t.min_element().max(eps);
        let at = |k: u32| eps + (far - eps) * k as f32 / EXIT_MARCH as f32;
        let inside = (0..=EXIT_MARCH).rev().find(|&k| self.encloses(o + d * at(k), rays))?;
        if inside == EXIT_MARCH {
            return Some(o + d * far);
        }
        let (mut lo, mut hi) = (at(inside), at(inside + 1));
        for _ in 0..EXIT_STEPS {
            let mid = 0.5 * (lo + hi);
            if self.encloses(o + d * mid, rays) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Some(o + d * hi)
    }
}

/// What [`find_portals`] found and measured.
#[derive(Clone, Debug)]
pub struct FoundPortals {
    /// The portals, clustering and enclosure share.
    pub placement: Placement,
    /// How much of the escaping light the found portals cover.
    pub coverage: Coverage,
    /// The building's axes used.
    pub axes: [Vec3; 3],
    /// Camera paths traced.
    pub paths: u32,
    /// Rays traced: camera paths plus enclosure probes.
    pub rays: u64,
    /// Escapes located on the enclosure.
    pub located: usize,
    /// The escapes of the camera paths (exits unset).
    pub escapes: EscapeSet,
}

impl FoundPortals {
    /// The found portals' rectangles.
    pub fn portals(&self) -> Vec<Portal> {
        self.placement.portals.iter().map(|p| p.portal).collect()
    }

    /// How much of the same escaping light other `portals` (e.g. the scene's own) cover.
    pub fn coverage_of(&self, portals: &[Portal]) -> Coverage {
        Coverage::measure(&self.escapes.escapes, portals)
    }
}

/// Finds the openings through which the sky lights what the camera sees and fits a portal to
/// each ([`portal_sampling::placement`]). Deterministic whatever the thread count.
pub fn find_portals(scene: &Scene, options: &EscapeOptions) -> Result<FoundPortals, OpeningsError> {
    let set = trace_escapes(scene, options)?;
    let axes = building_axes(scene);
    let Some(bounds) = scene.bounds().filter(|(lo, hi)| lo.is_finite() && hi.is_finite()) else {
        let coverage = Coverage::measure(&set.escapes, &[]);
        let placement = Placement { portals: Vec::new(), enclosed_share: 0.0, outdoors: true };
        return Ok(FoundPortals { placement, coverage, axes, paths: set.paths, rays: set.rays, located: 0, escapes: set });
    };
    let margin = 1e-3 * (bounds.1 - bounds.0).length().max(f32::MIN_POSITIVE);
    let bounds = (bounds.0 - Vec3::splat(margin), bounds.1 + Vec3::splat(margin));
    let size = (bounds.1 - bounds.0).length();
    let enclosure = Enclosure { scene, axes, bounds, reach: size };
    let stride = set.escapes.len().div_ceil(MAX_LOCATED_ESCAPES).max(1);
    let located: Vec<(Escape, u64)> = set
        .escapes
        .par_iter()
        .step_by(stride)
        .map(|e| {
            let mut rays = 0;
            let exit = enclosure.exit(e, &mut rays);
            (Escape { exit, ..*e }, rays)
        })
        .collect();
    let probe_rays: u64 = located.iter().map(|(_, r)| r).sum();
    let located: Vec<Escape> = located.into_iter().map(|(e, _)| e).collect();
    let placement = place_portals(&located, &PlacementOptions::new(axes, size));
    let portals: Vec<Portal> = placement.portals.iter().map(|p| p.portal).collect();
    let coverage = Coverage::measure(&set.escapes, &portals);
    Ok(FoundPortals { placement, coverage, axes, paths: set.paths, rays: set.rays + probe_rays, located: located.len(), escapes: set })
}

/// Share of the sky light reaching the camera that crosses none of the scene's portals,
/// measured on [`COVERAGE_PATHS`] camera paths (`None` without portals or without a dome).
pub fn measure_coverage(scene: &Scene, paths: u32) -> Option<(Coverage, EscapeSet)> {
    if scene.portals.is_empty() {
        return None;
    }
    let set = trace_escapes(scene, &EscapeOptions { paths, seed: DEFAULT_SEED }).ok()?;
    Some((Coverage::measure(&set.escapes, scene.portals.portals()), set))
}

/// Per pixel of the film's region, the sky light of the escape paths through it that crosses
/// no portal, and all of it: where the uncovered light lands.
pub fn coverage_map(scene: &Scene, set: &EscapeSet) -> (Vec<f32>, Vec<f32>) {
    let (_, _, width, height) = scene.settings.film.region();
    let n = width as usize * height as usize;
    let (mut uncovered, mut total) = (vec![0.0f32; n], vec![0.0f32; n]);
    let portals = scene.portals.portals();
    for (e, &pixel) in set.escapes.iter().zip(&set.pixels) {
        let Some(i) = usize::try_from(pixel).ok().filter(|&i| i < n) else { continue };
        total[i] += e.weight as f32;
        if Coverage::crossed_portal(e, portals).is_none() {
            uncovered[i] += e.weight as f32;
        }
    }
    (uncovered, total)
}

/// Camera paths of a coverage map of `width` x `height`: four per pixel, at least
/// [`COVERAGE_PATHS`], at most 2^20.
pub fn coverage_map_paths(width: u32, height: u32) -> u32 {
    (4 * u64::from(width) * u64::from(height)).clamp(u64::from(COVERAGE_PATHS), 1 << 20) as u32
}

/// The coverage map as an image: `image` in grey, and over it in false colour
/// ([`crate::compare::colormap`], dark to yellow) the share of the sky light that crosses no
/// portal, averaged over a box of about 2% of the image's width around each pixel (the
/// escape paths are few per pixel); pixels where no escape path lands stay grey.
pub fn coverage_overlay(image: &[Rgb], width: u32, height: u32, uncovered: &[f32], total: &[f32]) -> Vec<Rgb> {
    let (w, h) = (width as usize, height as usize);
    let radius = (w / 50).max(1);
    let blur = |values: &[f32]| -> Vec<f32> {
        // Separable box filter.
        let mut rows = vec![0.0f32; w * h];
        for y in 0..h {
            for x in 0..w {
                let (a, b) = (x.saturating_sub(radius), (x + radius).min(w - 1));
                rows[y * w + x] = values[y * w + a..=y * w + b].iter().sum();
            }
        }
        let mut out = vec![0.0f32; w * h];
        for y in 0..h {
            let (a, b) = (y.saturating_sub(radius), (y + radius).min(h - 1));
            for x in 0..w {
                out[y * w + x] = (a..=b).map(|yy| rows[yy * w + x]).sum();
            }
        }
        out
    };
    let (u, t) = (blur(uncovered), blur(total));
    image
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let y = luminance(*p);
            let grey = if y.is_finite() { 0.6 * y / (1.0 + y) } else { 0.0 };
            let base = Rgb::splat(grey);
            if t[i] > 0.0 {
                let share = (u[i] / t[i]).clamp(0.0, 1.0);
                base * 0.4 + crate::compare::colormap(share) * 0.6
            } else {
                base
            }
        })
        .collect()
}
