//! The acceleration structure behind one trait, so that every backend gives the same hits.
//!
//! The default backend is obvhs's compressed wide BVH (CWBVH, 8-wide), pure Rust. The
//! primitive test is ours (watertight, [`crate::geometry::triangle`]), so results do not
//! depend on the backend's own triangle test.

use std::time::{Duration, Instant};

use glam::{Vec3, Vec3A};
use obvhs::cwbvh::CwBvh;
use obvhs::ray::{Ray as BvhRay, RayHit};
use obvhs::triangle::Triangle as BvhTriangle;
use obvhs::BvhBuildParams;

use super::triangle::WatertightRay;
use super::Ray;

/// A hit on a triangle of the soup.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    /// Index of the triangle in the [`crate::geometry::TriangleSoup`].
    pub prim: u32,
    /// Ray distance.
    pub t: f32,
    /// Barycentric weight of vertex 1.
    pub b1: f32,
    /// Barycentric weight of vertex 2.
    pub b2: f32,
}

/// Decides whether a candidate hit on a masked (alpha-tested) triangle counts.
pub type HitFilter<'a> = &'a dyn Fn(&TriangleHit) -> bool;

/// Which acceleration structure to build.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AccelKind {
    /// obvhs CWBVH (pure Rust).
    #[default]
    Obvhs,
}

/// Closest-hit and occlusion queries over a fixed set of triangles.
pub trait Accel: Send + Sync {
    /// Backend name for reports.
    fn name(&self) -> &'static str;
    /// The closest hit with t in (0, t_max). Triangles flagged as masked at build time are
    /// only accepted when `filter` says so.
    fn intersect(&self, ray: &Ray, t_max: f32, filter: HitFilter<'_>) -> Option<TriangleHit>;
    /// True when any accepted hit lies in (0, t_max).
    fn occluded(&self, ray: &Ray, t_max: f32, filter: HitFilter<'_>) -> bool;
    /// Time the build took.
    fn build_time(&self) -> Duration;
}

/// Builds the chosen acceleration structure over `triangles`; `masked[i]` marks triangles
/// whose hits must pass the query's filter.
pub fn build(kind: AccelKind, triangles: &[[Vec3; 3]], masked: &[bool]) -> Box<dyn Accel> {
    match kind {
        AccelKind::Obvhs => Box::new(ObvhsAccel::new(triangles, masked)),
    }
}

/// obvhs CWBVH with triangles stored in BVH leaf order.
pub struct ObvhsAccel {
    bvh: CwBvh,
    /// Triangles in the BVH's primitive order.
    tris: Vec<[Vec3; 3]>,
    /// For each BVH primitive slot: the soup index, with the top bit set when masked.
    ids: Vec<u32>,
    build_time: Duration,
}

const MASKED_BIT: u32 = 1 << 31;

impl ObvhsAccel {
    /// Builds the BVH (obvhs `fast_build` preset: as good for tracing as the slower presets
    /// in our measurements, see `../shared/docs/crates.md`).
    pub fn new(triangles: &[[Vec3; 3]], masked: &[bool]) -> Self {
        let start = Instant::now();
        let bvh_tris: Vec<BvhTriangle> = triangles
            .iter()
            .map(|t| BvhTriangle { v0: Vec3A::from(t[0]), v1: Vec3A::from(t[1]), v2: Vec3A::from(t[2]) })
            .collect();
        let bvh = if bvh_tris.is_empty() {
            CwBvh::default()
        } else {
            obvhs::cwbvh::builder::build_cwbvh_from_tris(&bvh_tris, BvhBuildParams::fast_build(), &mut Duration::default())
        };
        let tris = bvh.primitive_indices.iter().map(|&i| triangles[i as usize]).collect();
        let ids = bvh
            .primitive_indices
            .iter()
            .map(|&i| if masked.get(i as usize).copied().unwrap_or(false) { i | MASKED_BIT } else { i })
            .collect();
        Self { bvh, tris, ids, build_time: start.elapsed() }
    }

    /// The BVH ray. obvhs picks slab order from `direction < 0` but inverts `-0.0` to a
    /// large negative number, so a `-0.0` component makes every box miss; adding `+0.0`
    /// turns `-0.0` into `+0.0` and leaves every other value unchanged (IEEE 754).
    #[inline]
    fn bvh_ray(ray: &Ray, t_max: f32) -> BvhRay {
        BvhRay::new(Vec3A::from(ray.o), Vec3A::from(ray.d + Vec3::ZERO), 0.0, t_max)
    }

    #[inline]
    fn candidate(&self, wray: &WatertightRay, slot: usize, t_max: f32, filter: HitFilter<'_>) -> Option<TriangleHit> {
        let [p0, p1, p2] = self.tris[slot];
        let h = wray.intersect(p0, p1, p2, 0.0, t_max)?;
        let id = self.ids[slot];
        let hit = TriangleHit { prim: id & !MASKED_BIT, t: h.t, b1: h.b1, b2: h.b2 };
        if id & MASKED_BIT != 0 && !filter(&hit) {
            return None;
        }
        Some(hit)
    }
}

impl Accel for ObvhsAccel {
    fn name(&self) -> &'static str {
        "obvhs-cwbvh"
    }

    fn intersect(&self, ray: &Ray, t_max: f32, filter: HitFilter<'_>) -> Option<TriangleHit> {
        if self.tris.is_empty() {
            return None;
        }
        let wray = WatertightRay::new(ray.o, ray.d);
        let bray = Self::bvh_ray(ray, t_max);
        let mut best: Option<TriangleHit> = None;
        let mut hit = RayHit::none();
        self.bvh.ray_traverse(bray, &mut hit, |r, slot| match self.candidate(&wray, slot, r.tmax, filter) {
            Some(h) => {
                best = Some(h);
                h.t
            }
            None => f32::INFINITY,
        });
        best
    }

    fn occluded(&self, ray: &Ray, t_max: f32, filter: HitFilter<'_>) -> bool {
        if self.tris.is_empty() {
            return false;
        }
        let wray = WatertightRay::new(ray.o, ray.d);
        let bray = Self::bvh_ray(ray, t_max);
        !self.bvh.ray_traverse_miss(bray, |r, slot| self.candidate(&wray, slot, r.tmax, filter).map_or(f32::INFINITY, |h| h.t))
    }

    fn build_time(&self) -> Duration {
        self.build_time
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn floor() -> Vec<[Vec3; 3]> {
        let q = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(4.0, 0.0, 0.0), Vec3::new(4.0, 0.0, 4.0), Vec3::new(0.0, 0.0, 4.0)];
        vec![[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
    }

    #[test]
    fn axis_aligned_rays_hit_flat_geometry() {
        let accel = ObvhsAccel::new(&floor(), &[false, false]);
        for d in [Vec3::new(0.0, -1.0, 0.0), -Vec3::Y, Vec3::new(1e-3, -1.0, 0.0).normalize()] {
            let ray = Ray::new(Vec3::new(1.5, 1.0, 2.0), d);
            let hit = accel.intersect(&ray, f32::INFINITY, &|_| true);
            assert!(hit.is_some_and(|h| (h.t - 1.0).abs() < 1e-3), "{d}: {hit:?}");
            assert!(accel.occluded(&ray, f32::INFINITY, &|_| true));
        }
    }
}
