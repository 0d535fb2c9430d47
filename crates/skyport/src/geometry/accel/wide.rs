//! skyport's own wide BVH for the CPU: obvhs builds the binary tree (PLOC with
//! reinsertion), which is collapsed to eight children per node where the CPU has AVX2, four
//! otherwise (Wald et al. 2008, "Getting rid of packets"; Dammertz et al. 2008, "Shallow
//! bounding volume hierarchies"). The child boxes of a node are stored as SIMD lanes (one
//! vector per slab plane), so a ray tests all of them with one set of AVX or SSE
//! operations; the triangles of a leaf are stored four to a block, also as lanes, and tested
//! four at a time.
//!
//! The triangle test is the watertight one of [`crate::geometry::triangle`], bit for bit: the
//! SIMD pass evaluates its edge functions and distance with the same float operations in
//! the same order, and only lanes it cannot reject (inside, within (0, t_max), or an edge
//! function exactly zero) go through the scalar test, which decides. So this backend
//! accepts exactly the hits the scalar test accepts.

use std::time::{Duration, Instant};

use glam::{BVec4A, Vec3, Vec3A, Vec4};
use obvhs::bvh2::Bvh2;
use obvhs::triangle::Triangle as BvhTriangle;
use obvhs::BvhBuildParams;
use portal_sampling::cache::prefetch;

use super::{Accel, AccelError, HitFilter, TriangleHit};
use crate::geometry::triangle::{t_error_bound, WatertightRay};
use crate::geometry::Ray;

/// Deepest tree (levels of nodes below the root) the fixed traversal stack holds.
pub const MAX_DEPTH: u32 = 64;
/// Each level pushes at most seven siblings beside the one it descends into.
const STACK: usize = 7 * MAX_DEPTH as usize + 8;

/// Child code: a leaf when the top bit is set (first block index above the low four bits,
/// the block count in them), an inner node's index otherwise.
const LEAF_BIT: u32 = 1 << 31;
const EMPTY: u32 = u32::MAX;
/// Blocks per leaf: the count is stored in four bits.
const MAX_LEAF_BLOCKS: usize = 15;
/// Triangles per leaf asked of obvhs's collapse: one block.
const LEAF_TRIANGLES: u32 = 4;
const MASKED_BIT: u32 = 1 << 31;

/// `W` child boxes as lanes: `planes[2 * axis]` the minima, `planes[2 * axis + 1]` the
/// maxima. An empty slot has minima +inf and maxima -inf, which every ray misses.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
struct Node<const W: usize> {
    planes: [[f32; W]; 6],
    child: [u32; W],
}

/// How many children a node has: eight needs AVX2 (checked when the tree is built).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeWidth {
    /// Four children, SSE (every x86-64 CPU; portable elsewhere through glam's fallback).
    Four,
    /// Eight children, AVX2 (x86-64 only).
    Eight,
}

impl NodeWidth {
    /// Eight where this CPU has AVX2, four otherwise.
    pub fn best() -> Self {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            return NodeWidth::Eight;
        }
        NodeWidth::Four
    }
}

/// The nodes, of one width.
enum Nodes {
    Four(Vec<Node<4>>),
    #[cfg(target_arch = "x86_64")]
    Eight(Vec<Node<8>>),
}

/// Four triangles as lanes: `p[vertex][axis]`. Unused lanes hold NaN, which no test
/// accepts. `ids[lane]` is the soup index, with the top bit set when masked (EMPTY when
/// unused): beside the vertices, so that a hit costs no further cache miss.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
struct TriangleBlock {
    p: [[Vec4; 3]; 3],
    ids: [u32; 4],
}

/// The wide BVH (see the module docs).
pub struct WideBvh {
    nodes: Nodes,
    blocks: Vec<TriangleBlock>,
    depth: u32,
    build_time: Duration,
}

/// Per-ray constants of the box test.
struct BoxRay {
    o: [Vec4; 3],
    inv_d: [Vec4; 3],
    /// Plane index (into `Node::planes`) of the near and far slab of each axis.
    near: [usize; 3],
    far: [usize; 3],
}

impl BoxRay {
    fn new(ray: &Ray) -> Self {
        // A zero component becomes a tiny positive one, so that (plane - o) * inv_d is never
        // 0 * inf = NaN; near/far planes follow the sign of that same value.
        let safe = |d: f32| if d.abs() < 1e-30 { 1e-30 } else { d };
        let d = [safe(ray.d.x), safe(ray.d.y), safe(ray.d.z)];
        let o = [ray.o.x, ray.o.y, ray.o.z];
        let near = [0, 1, 2].map(|a| 2 * a + usize::from(d[a] < 0.0));
        let far = near.map(|n| n ^ 1);
        Self { o: o.map(Vec4::splat), inv_d: d.map(|d| Vec4::splat(1.0 / d)), near, far }
    }

    /// Entry distances of the four children and the mask of those the ray enters before
    /// `t_max`. The exit distance is enlarged by 2 gamma(3) so that rounding never loses a
    /// box the ray grazes (pbrt-v4, section 6.8.2).
    #[inline(always)]
    fn hit4(&self, node: &Node<4>, t_max: f32) -> ([f32; 4], u32) {
        let p = |i: usize| Vec4::from_array(node.planes[i]);
        let tn = |a: usize| (p(self.near[a]) - self.o[a]) * self.inv_d[a];
        let tf = |a: usize| (p(self.far[a]) - self.o[a]) * self.inv_d[a];
        let t_near = tn(0).max(tn(1)).max(tn(2)).max(Vec4::ZERO);
        let t_far = tf(0).min(tf(1)).min(tf(2)).min(Vec4::splat(t_max)) * Vec4::splat(1.0 + 2.0 * GAMMA3);
        (t_near.to_array(), t_near.cmple(t_far).bitmask())
    }
}

/// [`BoxRay::hit4`] for eight children, in AVX registers.
#[cfg(target_arch = "x86_64")]
mod avx {
    use std::arch::x86_64::*;

    use super::{BoxRay, Node, GAMMA3};

    /// The ray's constants splatted to eight lanes.
    pub(super) struct BoxRay8 {
        o: [__m256; 3],
        inv_d: [__m256; 3],
        near: [usize; 3],
        far: [usize; 3],
    }

    impl BoxRay8 {
        /// # Safety
        /// The CPU must have AVX.
        #[inline(always)]
        pub(super) unsafe fn new(r: &BoxRay) -> Self {
            unsafe {
                Self {
                    o: r.o.map(|v| _mm256_set1_ps(v.x)),
                    inv_d: r.inv_d.map(|v| _mm256_set1_ps(v.x)),
                    near: r.near,
                    far: r.far,
                }
            }
        }

        /// # Safety
        /// The CPU must have AVX.
        #[inline(always)]
        pub(super) unsafe fn hit8(&self, node: &Node<8>, t_max: f32) -> ([f32; 8], u32) {
            unsafe {
                // Node is 32-byte aligned and each plane is 32 bytes: aligned loads.
                let p = |i: usize| _mm256_load_ps(node.planes[i].as_ptr());
                let tn = |a: usize| _mm256_mul_ps(_mm256_sub_ps(p(self.near[a]), self.o[a]), self.inv_d[a]);
                let tf = |a: usize| _mm256_mul_ps(_mm256_sub_ps(p(self.far[a]), self.o[a]), self.inv_d[a]);
                let t_near = _mm256_max_ps(_mm256_max_ps(tn(0), tn(1)), _mm256_max_ps(tn(2), _mm256_setzero_ps()));
                let t_far = _mm256_mul_ps(
                    _mm256_min_ps(_mm256_min_ps(tf(0), tf(1)), _mm256_min_ps(tf(2), _mm256_set1_ps(t_max))),
                    _mm256_set1_ps(1.0 + 2.0 * GAMMA3),
                );
                let mask = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(t_near, t_far)) as u32;
                let mut out = [0f32; 8];
                _mm256_storeu_ps(out.as_mut_ptr(), t_near);
                (out, mask)
            }
        }
    }
}

const GAMMA3: f32 = 3.0 * f32::EPSILON * 0.5 / (1.0 - 3.0 * f32::EPSILON * 0.5);

/// Per-ray constants of the block test: the watertight shear (see [`WatertightRay`]).
struct BlockRay {
    o: [Vec4; 3],
    k: [usize; 3],
    sx: Vec4,
    sy: Vec4,
    sz: Vec4,
}

impl BlockRay {
    fn new(w: &WatertightRay) -> Self {
        let (o, [kx, ky, kz], [sx, sy, sz]) = w.parts();
        Self { o: [o.x, o.y, o.z].map(Vec4::splat), k: [kx, ky, kz], sx: Vec4::splat(sx), sy: Vec4::splat(sy), sz: Vec4::splat(sz) }
    }

    /// The watertight test of [`WatertightRay::intersect`] on the four lanes of `b` below
    /// `t_max`, with the same float operations in the same order: the lanes it accepts, with
    /// their distances and barycentrics, and the lanes with an edge function exactly zero,
    /// which the scalar test decides (it redoes those in double precision).
    #[inline(always)]
    fn test(&self, b: &TriangleBlock, t_max: f32) -> BlockHits {
        let [kx, ky, kz] = self.k;
        let rel = |v: usize, axis: usize| b.p[v][axis] - self.o[axis];
        let (a_x, a_y, a_z) = (rel(0, kx), rel(0, ky), rel(0, kz));
        let (b_x, b_y, b_z) = (rel(1, kx), rel(1, ky), rel(1, kz));
        let (c_x, c_y, c_z) = (rel(2, kx), rel(2, ky), rel(2, kz));
        let ax = a_x - self.sx * a_z;
        let ay = a_y - self.sy * a_z;
        let bx = b_x - self.sx * b_z;
        let by = b_y - self.sy * b_z;
        let cx = c_x - self.sx * c_z;
        let cy = c_y - self.sy * c_z;
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        let zero = Vec4::ZERO;
        let any_zero = u.cmpeq(zero) | v.cmpeq(zero) | w.cmpeq(zero);
        let inside = (u.cmpge(zero) & v.cmpge(zero) & w.cmpge(zero)) | (u.cmple(zero) & v.cmple(zero) & w.cmple(zero));
        let det = u + v + w;
        let (az, bz, cz) = (self.sz * a_z, self.sz * b_z, self.sz * c_z);
        let t_scaled = u * az + v * bz + w * cz;
        let inv_det = Vec4::ONE / det;
        let t = t_scaled * inv_det;
        let in_range: BVec4A = t.cmpgt(zero) & t.cmplt(Vec4::splat(t_max)) & det.cmpne(zero);
        let exact = (inside & in_range).bitmask() & !any_zero.bitmask();
        let mut hits = BlockHits { accepted: 0, zero: any_zero.bitmask(), t: [0.0; 4], b1: [0.0; 4], b2: [0.0; 4] };
        if exact != 0 {
            // Rarely reached (most blocks a ray enters it misses): the error bound on t.
            let bound = t_error_bound([ax, bx, cx], [ay, by, cy], [az, bz, cz], [u, v, w], inv_det);
            // As the scalar test: rejected where t <= bound (a NaN bound rejects nothing).
            hits.accepted = exact & !t.cmple(bound).bitmask();
            hits.t = t.to_array();
            hits.b1 = (v * inv_det).to_array();
            hits.b2 = (w * inv_det).to_array();
        }
        hits
    }
}

/// What [`BlockRay::test`] found in a block.
struct BlockHits {
    /// Lanes hit, decided in single precision.
    accepted: u32,
    /// Lanes with an edge function exactly zero, left to the scalar test.
    zero: u32,
    t: [f32; 4],
    b1: [f32; 4],
    b2: [f32; 4],
}

impl WideBvh {
    /// Builds the tree over `triangles` (eight children per node where the CPU has AVX2);
    /// `masked[i]` marks triangles whose hits must pass the query's filter.
    pub fn new(triangles: &[[Vec3; 3]], masked: &[bool]) -> Result<Self, AccelError> {
        Self::with_params(triangles, masked, BvhBuildParams::fast_build(), NodeWidth::best())
    }

    /// Builds the tree from obvhs's binary build with `params` (its leaf size is replaced by
    /// four triangles, one block), with `width` children per node ([`NodeWidth::Eight`]
    /// falls back to four on a CPU without AVX2).
    pub fn with_params(triangles: &[[Vec3; 3]], masked: &[bool], params: BvhBuildParams, width: NodeWidth) -> Result<Self, AccelError> {
        assert!(triangles.len() < MASKED_BIT as usize, "too many triangles for 31-bit ids");
        let start = Instant::now();
        let width = if width == NodeWidth::Eight && NodeWidth::best() == NodeWidth::Eight { NodeWidth::Eight } else { NodeWidth::Four };
        let mut blocks = Vec::new();
        let (nodes, depth) = if triangles.is_empty() {
            (Nodes::Four(Vec::new()), 0)
        } else {
            let bvh_tris: Vec<BvhTriangle> = triangles
                .iter()
                .map(|t| BvhTriangle { v0: Vec3A::from(t[0]), v1: Vec3A::from(t[1]), v2: Vec3A::from(t[2]) })
                .collect();
            let params = BvhBuildParams { max_prims_per_leaf: LEAF_TRIANGLES, ..params };
            let bvh2 = obvhs::bvh2::builder::build_bvh2_from_tris(&bvh_tris, params, &mut Duration::default());
            match width {
                NodeWidth::Four => {
                    let mut b = Builder::<4> { bvh2: &bvh2, triangles, masked, nodes: Vec::new(), blocks: &mut blocks, depth: 0 };
                    b.root()?;
                    (Nodes::Four(b.nodes), b.depth)
                }
                NodeWidth::Eight => {
                    #[cfg(target_arch = "x86_64")]
                    {
                        let mut b = Builder::<8> { bvh2: &bvh2, triangles, masked, nodes: Vec::new(), blocks: &mut blocks, depth: 0 };
                        b.root()?;
                        (Nodes::Eight(b.nodes), b.depth)
                    }
                    #[cfg(not(target_arch = "x86_64"))]
                    unreachable!("NodeWidth::best is Four off x86-64")
                }
            }
        };
        Ok(Self { nodes, blocks, depth, build_time: start.elapsed() })
    }

    /// Levels of nodes below the root.
    pub fn depth(&self) -> u32 {
        self.depth
    }

    /// Node count, triangle blocks and filled triangle slots (for the bench).
    pub fn stats(&self) -> (usize, usize, usize) {
        let nodes = match &self.nodes {
            Nodes::Four(n) => n.len(),
            #[cfg(target_arch = "x86_64")]
            Nodes::Eight(n) => n.len(),
        };
        (nodes, self.blocks.len(), self.blocks.iter().flat_map(|b| b.ids).filter(|&i| i != EMPTY).count())
    }

    /// Children per node.
    pub fn width(&self) -> NodeWidth {
        match self.nodes {
            Nodes::Four(_) => NodeWidth::Four,
            #[cfg(target_arch = "x86_64")]
            Nodes::Eight(_) => NodeWidth::Eight,
        }
    }

    /// Tests the blocks of leaf `code` for hits below `t_max` that pass `filter`, handing each
    /// to `accept` (in the order found, each nearer than the one before); stops and returns
    /// true when `accept` does.
    #[inline(always)]
    fn leaf_hits(
        &self,
        code: u32,
        bray: &BlockRay,
        wray: &WatertightRay,
        t_max: f32,
        filter: HitFilter<'_>,
        mut accept: impl FnMut(TriangleHit) -> bool,
    ) -> bool {
        let first = ((code & !LEAF_BIT) >> 4) as usize;
        let count = (code & 15) as usize;
        let mut t_max = t_max;
        for block in first..first + count {
            let b = &self.blocks[block];
            let found = bray.test(b, t_max);
            let mut lanes = found.accepted | found.zero;
            while lanes != 0 {
                let lane = lanes.trailing_zeros() as usize;
                lanes &= lanes - 1;
                let (t, b1, b2) = if found.zero & (1 << lane) != 0 {
                    let [p0, p1, p2] = b.p.map(|v| Vec3::new(v[0][lane], v[1][lane], v[2][lane]));
                    let Some(h) = wray.intersect(p0, p1, p2, 0.0, t_max) else { continue };
                    (h.t, h.b1, h.b2)
                } else if found.t[lane] < t_max {
                    // Accepted below the block's t_max; a nearer hit in an earlier lane may
                    // have lowered it since.
                    (found.t[lane], found.b1[lane], found.b2[lane])
                } else {
                    continue;
                };
                let id = b.ids[lane];
                let hit = TriangleHit { prim: id & !MASKED_BIT, t, b1, b2 };
                if id & MASKED_BIT != 0 && !filter(&hit) {
                    continue;
                }
                if accept(hit) {
                    return true;
                }
                t_max = hit.t;
            }
        }
        false
    }

    /// Starts loading child `code` (a node or a leaf's first block) into the cache, so that
    /// the misses of the entered siblings overlap instead of being paid one after another.
    #[inline(always)]
    fn prefetch<const W: usize>(&self, nodes: &[Node<W>], code: u32) {
        let (ptr, bytes): (*const u8, usize) = if code & LEAF_BIT != 0 {
            let first = ((code & !LEAF_BIT) >> 4) as usize;
            let count = (code & 15) as usize;
            (self.blocks.as_ptr().wrapping_add(first).cast(), count * std::mem::size_of::<TriangleBlock>())
        } else {
            (nodes.as_ptr().wrapping_add(code as usize).cast(), std::mem::size_of::<Node<W>>())
        };
        let mut off = 0;
        while off < bytes.min(256) {
            prefetch(ptr.wrapping_add(off));
            off += 64;
        }
    }

    /// Closest-hit traversal of `nodes`, whose boxes `hit` tests (front to back: the
    /// entered children are pushed far to near).
    #[inline(always)]
    fn closest<const W: usize>(
        &self,
        nodes: &[Node<W>],
        ray: &Ray,
        t_max: f32,
        filter: HitFilter<'_>,
        hit: impl Fn(&Node<W>, f32) -> ([f32; W], u32),
    ) -> Option<TriangleHit> {
        let wray = WatertightRay::new(ray.o, ray.d);
        let bray = BlockRay::new(&wray);
        let mut best: Option<TriangleHit> = None;
        let mut t_best = t_max;
        let mut stack = Stack::<(u32, f32)>::new((0, 0.0));
        // A popped entry whose box starts beyond the best hit is skipped; the bound carries
        // the box test's rounding allowance.
        let slack = 1.0 + 2.0 * GAMMA3;
        while let Some((code, t_entry)) = stack.pop() {
            if t_entry > t_best * slack {
                continue;
            }
            if code & LEAF_BIT != 0 {
                self.leaf_hits(code, &bray, &wray, t_best, filter, |h| {
                    t_best = h.t;
                    best = Some(h);
                    false
                });
                continue;
            }
            let node = &nodes[code as usize];
            let (t_near, mut mask) = hit(node, t_best);
            let mut order = [(0f32, 0u32); W];
            let mut n = 0;
            while mask != 0 {
                let i = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                let entry = (t_near[i], node.child[i]);
                self.prefetch(nodes, entry.1);
                let mut j = n;
                while j > 0 && order[j - 1].0 < entry.0 {
                    order[j] = order[j - 1];
                    j -= 1;
                }
                order[j] = entry;
                n += 1;
            }
            for &(t, c) in &order[..n] {
                stack.push((c, t));
            }
        }
        best
    }

    /// Any-hit traversal of `nodes` (stops at the first accepted hit).
    #[inline(always)]
    fn any<const W: usize>(
        &self,
        nodes: &[Node<W>],
        ray: &Ray,
        t_max: f32,
        filter: HitFilter<'_>,
        hit: impl Fn(&Node<W>, f32) -> ([f32; W], u32),
    ) -> bool {
        let wray = WatertightRay::new(ray.o, ray.d);
        let bray = BlockRay::new(&wray);
        let mut stack = Stack::<u32>::new(0);
        while let Some(code) = stack.pop() {
            if code & LEAF_BIT != 0 {
                if self.leaf_hits(code, &bray, &wray, t_max, filter, |_| true) {
                    return true;
                }
                continue;
            }
            let node = &nodes[code as usize];
            let (_, mut mask) = hit(node, t_max);
            while mask != 0 {
                let i = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                stack.push(node.child[i]);
            }
        }
        false
    }

    /// [`closest`](Self::closest) over eight-wide nodes, compiled for AVX2.
    ///
    /// # Safety
    /// The CPU must have AVX2 (checked when the tree was built with eight-wide nodes).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn closest8(&self, nodes: &[Node<8>], ray: &Ray, t_max: f32, filter: HitFilter<'_>) -> Option<TriangleHit> {
        let xray = BoxRay::new(ray);
        // SAFETY: this function runs only on a CPU with AVX2.
        let r8 = unsafe { avx::BoxRay8::new(&xray) };
        self.closest(nodes, ray, t_max, filter, |n, t| unsafe { r8.hit8(n, t) })
    }

    /// [`any`](Self::any) over eight-wide nodes, compiled for AVX2.
    ///
    /// # Safety
    /// As [`closest8`](Self::closest8).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn any8(&self, nodes: &[Node<8>], ray: &Ray, t_max: f32, filter: HitFilter<'_>) -> bool {
        let xray = BoxRay::new(ray);
        // SAFETY: this function runs only on a CPU with AVX2.
        let r8 = unsafe { avx::BoxRay8::new(&xray) };
        self.any(nodes, ray, t_max, filter, |n, t| unsafe { r8.hit8(n, t) })
    }
}

impl Accel for WideBvh {
    fn name(&self) -> &'static str {
        match self.width() {
            NodeWidth::Four => "skyport-bvh4-sse",
            NodeWidth::Eight => "skyport-bvh8-avx2",
        }
    }

    fn intersect(&self, ray: &Ray, t_max: f32, filter: HitFilter<'_>) -> Option<TriangleHit> {
        match &self.nodes {
            Nodes::Four(nodes) if nodes.is_empty() => None,
            Nodes::Four(nodes) => {
                let xray = BoxRay::new(ray);
                self.closest(nodes, ray, t_max, filter, |n, t| xray.hit4(n, t))
            }
            // SAFETY: eight-wide nodes are only built where the CPU has AVX2.
            #[cfg(target_arch = "x86_64")]
            Nodes::Eight(nodes) => unsafe { self.closest8(nodes, ray, t_max, filter) },
        }
    }

    fn occluded(&self, ray: &Ray, t_max: f32, filter: HitFilter<'_>) -> bool {
        match &self.nodes {
            Nodes::Four(nodes) if nodes.is_empty() => false,
            Nodes::Four(nodes) => {
                let xray = BoxRay::new(ray);
                self.any(nodes, ray, t_max, filter, |n, t| xray.hit4(n, t))
            }
            // SAFETY: as in `intersect`.
            #[cfg(target_arch = "x86_64")]
            Nodes::Eight(nodes) => unsafe { self.any8(nodes, ray, t_max, filter) },
        }
    }

    fn build_time(&self) -> Duration {
        self.build_time
    }
}

/// The traversal stack: a fixed array, left uninitialised above its top (a ray's stack is
/// mostly shallow, and zeroing all of it per ray costs as much as a node test).
struct Stack<T: Copy> {
    items: [std::mem::MaybeUninit<T>; STACK],
    len: usize,
}

impl<T: Copy> Stack<T> {
    #[inline(always)]
    fn new(first: T) -> Self {
        let mut items = [const { std::mem::MaybeUninit::uninit() }; STACK];
        items[0].write(first);
        Self { items, len: 1 }
    }

    #[inline(always)]
    fn push(&mut self, item: T) {
        // The build bounds the depth (MAX_DEPTH), so that STACK entries always suffice.
        self.items[self.len].write(item);
        self.len += 1;
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<T> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        // SAFETY: entries below `len` were written by `new` or `push`.
        Some(unsafe { self.items[self.len].assume_init() })
    }
}

/// Collapses obvhs's binary tree into `W`-wide nodes, depth first (parents before
/// children, siblings' subtrees contiguous).
struct Builder<'a, const W: usize> {
    bvh2: &'a Bvh2,
    triangles: &'a [[Vec3; 3]],
    masked: &'a [bool],
    nodes: Vec<Node<W>>,
    blocks: &'a mut Vec<TriangleBlock>,
    depth: u32,
}

impl<const W: usize> Builder<'_, W> {
    fn root(&mut self) -> Result<(), AccelError> {
        let root = &self.bvh2.nodes[0];
        if root.prim_count > 0 {
            // A single leaf: a root node with one child.
            self.nodes.push(empty_node());
            let code = self.leaf(0);
            set_child(&mut self.nodes[0], 0, self.bvh2, 0, code);
            return Ok(());
        }
        self.inner(0, 0)?;
        Ok(())
    }

    /// Emits the node for binary inner node `n` at `depth` and returns its index.
    fn inner(&mut self, n: usize, depth: u32) -> Result<u32, AccelError> {
        if depth > MAX_DEPTH {
            return Err(AccelError::TooDeep { depth, max: MAX_DEPTH });
        }
        self.depth = self.depth.max(depth);
        let nodes = &self.bvh2.nodes;
        let first = nodes[n].first_index as usize;
        let mut children = vec![first, first + 1];
        // Open the largest inner child until there are W (surface-area order, as in
        // Dammertz et al.'s collapse).
        while children.len() < W {
            let widest = children
                .iter()
                .enumerate()
                .filter(|(_, &c)| nodes[c].prim_count == 0)
                .max_by(|a, b| nodes[*a.1].aabb.half_area().total_cmp(&nodes[*b.1].aabb.half_area()));
            let Some((i, &c)) = widest else { break };
            let f = nodes[c].first_index as usize;
            children[i] = f;
            children.push(f + 1);
        }
        let index = self.nodes.len();
        self.nodes.push(empty_node());
        for (slot, &c) in children.iter().enumerate() {
            let code = if nodes[c].prim_count > 0 { self.leaf(c) } else { self.inner(c, depth + 1)? };
            set_child(&mut self.nodes[index], slot, self.bvh2, c, code);
        }
        Ok(index as u32)
    }

    /// Emits the triangle blocks of binary leaf `n` and returns its child code.
    fn leaf(&mut self, n: usize) -> u32 {
        let node = &self.bvh2.nodes[n];
        let prims = &self.bvh2.primitive_indices[node.first_index as usize..(node.first_index + node.prim_count) as usize];
        let first = self.blocks.len();
        let count = prims.len().div_ceil(4);
        // obvhs collapses leaves to at most LEAF_TRIANGLES triangles, one block.
        assert!(count <= MAX_LEAF_BLOCKS && first + count < 1 << 27, "leaf of {count} blocks at block {first}");
        for chunk in prims.chunks(4) {
            let mut block = TriangleBlock { p: [[Vec4::NAN; 3]; 3], ids: [EMPTY; 4] };
            for lane in 0..4 {
                let Some(&i) = chunk.get(lane) else { continue };
                for (v, p) in self.triangles[i as usize].iter().enumerate() {
                    for axis in 0..3 {
                        block.p[v][axis][lane] = p[axis];
                    }
                }
                let masked = self.masked.get(i as usize).copied().unwrap_or(false);
                block.ids[lane] = if masked { i | MASKED_BIT } else { i };
            }
            self.blocks.push(block);
        }
        LEAF_BIT | ((first as u32) << 4) | count as u32
    }
}

fn empty_node<const W: usize>() -> Node<W> {
    let lo = [f32::INFINITY; W];
    let hi = [f32::NEG_INFINITY; W];
    Node { planes: [lo, hi, lo, hi, lo, hi], child: [EMPTY; W] }
}

fn set_child<const W: usize>(node: &mut Node<W>, slot: usize, bvh2: &Bvh2, n: usize, code: u32) {
    let b = &bvh2.nodes[n].aabb;
    for axis in 0..3 {
        node.planes[2 * axis][slot] = b.min[axis];
        node.planes[2 * axis + 1][slot] = b.max[axis];
    }
    node.child[slot] = code;
}
