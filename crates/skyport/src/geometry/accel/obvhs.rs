//! The default backend: obvhs's compressed wide BVH (CWBVH, 8-wide), pure Rust, with our
//! watertight triangle test.

use std::time::{Duration, Instant};

use glam::{Vec3, Vec3A};
use obvhs::cwbvh::CwBvh;
use obvhs::ray::{Ray as BvhRay, RayHit};
use obvhs::triangle::Triangle as BvhTriangle;
use obvhs::BvhBuildParams;

use super::{Accel, HitFilter, TriangleHit};
use crate::geometry::triangle::WatertightRay;
use crate::geometry::Ray;

/// obvhs build presets (`BvhBuildParams::{fast,medium,slow}_build`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ObvhsPreset {
    /// `fast_build`: the default. It traces as fast as the slower presets on Sponza and on
    /// the survey's scenes (`cargo bench -p skyport --bench accel`) and builds faster.
    #[default]
    Fast,
    /// `medium_build`.
    Medium,
    /// `slow_build`.
    Slow,
}

impl ObvhsPreset {
    fn params(self) -> BvhBuildParams {
        match self {
            ObvhsPreset::Fast => BvhBuildParams::fast_build(),
            ObvhsPreset::Medium => BvhBuildParams::medium_build(),
            ObvhsPreset::Slow => BvhBuildParams::slow_build(),
        }
    }

    /// The preset's name (`fast_build`, ...).
    pub fn name(self) -> &'static str {
        match self {
            ObvhsPreset::Fast => "fast_build",
            ObvhsPreset::Medium => "medium_build",
            ObvhsPreset::Slow => "slow_build",
        }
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

/// Deepest BVH obvhs can traverse: its traversal stack has 32 entries.
pub const MAX_DEPTH: u32 = 31;

impl ObvhsAccel {
    /// Builds the BVH with the default preset ([`ObvhsPreset::Fast`]).
    pub fn new(triangles: &[[Vec3; 3]], masked: &[bool]) -> Self {
        Self::with_preset(triangles, masked, ObvhsPreset::default())
    }

    /// Builds the BVH with the given obvhs preset.
    pub fn with_preset(triangles: &[[Vec3; 3]], masked: &[bool], preset: ObvhsPreset) -> Self {
        assert!(triangles.len() < MASKED_BIT as usize, "too many triangles for 31-bit ids");
        let start = Instant::now();
        let bvh_tris: Vec<BvhTriangle> = triangles
            .iter()
            .map(|t| BvhTriangle { v0: Vec3A::from(t[0]), v1: Vec3A::from(t[1]), v2: Vec3A::from(t[2]) })
            .collect();
        let bvh = if bvh_tris.is_empty() {
            CwBvh::default()
        } else {
            obvhs::cwbvh::builder::build_cwbvh_from_tris(&bvh_tris, preset.params(), &mut Duration::default())
        };
        let tris = bvh.primitive_indices.iter().map(|&i| triangles[i as usize]).collect();
        let ids = bvh
            .primitive_indices
            .iter()
            .map(|&i| if masked.get(i as usize).copied().unwrap_or(false) { i | MASKED_BIT } else { i })
            .collect();
        Self { bvh, tris, ids, build_time: start.elapsed() }
    }

    /// Levels of inner nodes below the root. obvhs traverses with a stack of
    /// `MAX_DEPTH` + 1 entries (and its debug builds assert the depth is below that).
    pub fn depth(&self) -> u32 {
        let mut deepest = 0;
        let mut stack = vec![(0usize, 0u32)];
        while let Some((i, depth)) = stack.pop() {
            let Some(node) = self.bvh.nodes.get(i) else { continue };
            deepest = deepest.max(depth);
            for ch in 0..8 {
                if !node.is_child_empty(ch) && !node.is_leaf(ch) {
                    stack.push((node.child_node_index(ch) as usize, depth + 1));
                }
            }
        }
        deepest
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
