//! Area lights: shapes that emit a constant radiance from their front side (Mitsuba's `area`).
//! Sampled uniformly by area, pdf converted to solid angle at the shading point.

// `!(x > 0.0)` is meant: it is also true for NaN, which must drop the sample.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::ops::Range;

use glam::{Vec2, Vec3};
use portal_sampling::distribution::Distribution1D;
use portal_sampling::warp;

use super::{LightSample, SampleRadiance};
use crate::geometry::ray::offset_ray_origin;
use crate::geometry::{Ray, Sphere, SurfaceInteraction, TriangleSoup};
use crate::Rgb;

/// Why an area light cannot be completed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum AreaLightError {
    /// The emitting shape's area is zero, NaN or infinite, so it cannot be sampled.
    #[error("emitting shape has zero or non-finite area")]
    Area,
}

/// A point sampled on an area light.
#[derive(Clone, Copy, Debug)]
pub struct AreaSample {
    /// Position.
    pub p: Vec3,
    /// Unit geometric normal (the emitting side).
    pub n: Vec3,
    /// Pdf with respect to area.
    pub pdf_area: f32,
}

#[derive(Clone, Debug)]
enum Emitting {
    Triangles { range: Range<usize>, areas: Option<Distribution1D> },
    Sphere { index: u32 },
}

/// An emitting shape.
#[derive(Clone, Debug)]
pub struct AreaLight {
    /// Emitted radiance (front side).
    pub radiance: Rgb,
    shape: Emitting,
    area: f32,
}

impl AreaLight {
    /// An emitting triangle mesh; its triangles are set with [`AreaLight::set_triangles`].
    pub fn triangles(radiance: Rgb) -> Self {
        Self { radiance, shape: Emitting::Triangles { range: 0..0, areas: None }, area: 0.0 }
    }

    /// An emitting sphere.
    pub fn sphere(radiance: Rgb, index: u32) -> Self {
        Self { radiance, shape: Emitting::Sphere { index }, area: 0.0 }
    }

    /// Records which triangles of the soup belong to this light and builds their area
    /// distribution.
    pub fn set_triangles(&mut self, soup: &TriangleSoup, range: Range<usize>) {
        let areas: Vec<f32> = range.clone().map(|i| soup.area(i)).collect();
        self.area = areas.iter().sum();
        self.shape = Emitting::Triangles { range, areas: Distribution1D::new(&areas).ok() };
    }

    /// Completes the light once all shapes exist; fails for a light of zero area.
    pub fn finish(&mut self, spheres: &[Sphere]) -> Result<(), AreaLightError> {
        if let Emitting::Sphere { index } = self.shape {
            self.area = spheres.get(index as usize).map_or(0.0, Sphere::area);
        }
        if !(self.area > 0.0 && self.area.is_finite()) {
            return Err(AreaLightError::Area);
        }
        Ok(())
    }

    /// Total emitting area.
    pub fn area(&self) -> f32 {
        self.area
    }

    /// Samples a point uniformly by area and returns it as seen from shading point `p`
    /// (geometric normal `ng`): the direction, the solid-angle pdf `p_A r^2 / cos θ_light`,
    /// and the shadow ray between the two surfaces' offset points. `None` where the point is
    /// behind the light or coincides with `p`.
    pub fn sample_li(&self, soup: &TriangleSoup, spheres: &[Sphere], p: Vec3, ng: Vec3, u_select: f32, u: Vec2) -> Option<LightSample> {
        let s = self.sample(soup, spheres, u_select, u)?;
        let to_light = s.p - p;
        let dist2 = to_light.length_squared();
        if !(dist2 > 0.0) {
            return None;
        }
        let wi = to_light / dist2.sqrt();
        let cos_light = -s.n.dot(wi);
        if cos_light <= 0.0 {
            return None;
        }
        let origin = offset_ray_origin(p, ng, wi);
        let target = offset_ray_origin(s.p, s.n, -wi);
        let span = target - origin;
        let len = span.length();
        if !(len > 0.0) || span.dot(wi) <= 0.0 {
            return None;
        }
        Some(LightSample { wi, radiance: SampleRadiance::Known(self.radiance), pdf: s.pdf_area * dist2 / cos_light, shadow: Ray::new(origin, span / len), t_max: len * (1.0 - 1e-4) })
    }

    /// Solid-angle pdf with which [`sample_li`](Self::sample_li) from `p` picks the point
    /// `hit` on this light along `d`, times `selection`, the probability that next-event
    /// estimation picks this light.
    pub fn pdf_li(&self, hit: &SurfaceInteraction, p: Vec3, d: Vec3, selection: f32) -> f32 {
        let cos = hit.ng.dot(d).abs();
        if cos <= 0.0 {
            return 0.0;
        }
        let dist2 = (hit.p - p).length_squared();
        selection * dist2 / (cos * self.area())
    }

    /// Samples a point uniformly by area.
    pub fn sample(&self, soup: &TriangleSoup, spheres: &[Sphere], u_select: f32, u: Vec2) -> Option<AreaSample> {
        match &self.shape {
            Emitting::Triangles { range, areas } => {
                let (i, _, _) = areas.as_ref()?.sample_discrete(u_select)?;
                let [p0, p1, p2] = soup.positions[range.start + i];
                let b = warp::sample_uniform_triangle(u);
                let p = p0 * b.x + p1 * b.y + p2 * b.z;
                let mut n = (p1 - p0).cross(p2 - p0).normalize_or_zero();
                if let Some([n0, n1, n2]) = soup.normals(range.start + i) {
                    // The front side follows the vertex normals, as for hits.
                    if (n0 + n1 + n2).dot(n) < 0.0 {
                        n = -n;
                    }
                }
                Some(AreaSample { p, n, pdf_area: 1.0 / self.area })
            }
            Emitting::Sphere { index } => {
                let s = spheres.get(*index as usize)?;
                let d = warp::sample_uniform_sphere(u);
                let n = if s.flip_normals { -d } else { d };
                Some(AreaSample { p: s.center + d * s.radius, n, pdf_area: 1.0 / self.area })
            }
        }
    }
}
