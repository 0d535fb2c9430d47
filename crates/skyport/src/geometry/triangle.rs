//! Watertight ray-triangle intersection (Woop, Benthin and Wald 2013, "Watertight
//! Ray/Triangle Intersection", JCGT 2(1)): no ray slips through a shared edge.

use glam::Vec3;

/// Per-ray constants of the watertight test: the shear that maps the ray onto +z.
#[derive(Clone, Copy, Debug)]
pub struct WatertightRay {
    o: Vec3,
    kx: usize,
    ky: usize,
    kz: usize,
    sx: f32,
    sy: f32,
    sz: f32,
}

/// A hit on a triangle: distance and the barycentric weights of vertices 1 and 2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleIntersection {
    /// Ray distance.
    pub t: f32,
    /// Weight of vertex 1.
    pub b1: f32,
    /// Weight of vertex 2.
    pub b2: f32,
}

impl WatertightRay {
    /// Precomputes the shear for the ray `o + t d` (section 3 of the paper).
    #[inline]
    pub fn new(o: Vec3, d: Vec3) -> Self {
        let a = d.abs();
        let kz = if a.x > a.y { if a.x > a.z { 0 } else { 2 } } else if a.y > a.z { 1 } else { 2 };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let dz = d[kz];
        Self { o, kx, ky, kz, sx: d[kx] / dz, sy: d[ky] / dz, sz: 1.0 / dz }
    }

    /// The origin, the axis permutation (kx, ky, kz) and the shear (sx, sy, sz), for a
    /// vectorised evaluation of the same test.
    #[inline]
    pub fn parts(&self) -> (Vec3, [usize; 3], [f32; 3]) {
        (self.o, [self.kx, self.ky, self.kz], [self.sx, self.sy, self.sz])
    }

    /// Intersects the triangle (p0, p1, p2) for t in (t_min, t_max).
    #[inline]
    pub fn intersect(&self, p0: Vec3, p1: Vec3, p2: Vec3, t_min: f32, t_max: f32) -> Option<TriangleIntersection> {
        let a = p0 - self.o;
        let b = p1 - self.o;
        let c = p2 - self.o;
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        let ax = a[kx] - self.sx * a[kz];
        let ay = a[ky] - self.sy * a[kz];
        let bx = b[kx] - self.sx * b[kz];
        let by = b[ky] - self.sy * b[kz];
        let cx = c[kx] - self.sx * c[kz];
        let cy = c[ky] - self.sy * c[kz];
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        // Exactly zero edge functions: redo them in double precision (paper, section 3.3).
        if u == 0.0 || v == 0.0 || w == 0.0 {
            u = (cx as f64 * by as f64 - cy as f64 * bx as f64) as f32;
            v = (ax as f64 * cy as f64 - ay as f64 * cx as f64) as f32;
            w = (bx as f64 * ay as f64 - by as f64 * ax as f64) as f32;
        }
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let az = self.sz * a[kz];
        let bz = self.sz * b[kz];
        let cz = self.sz * c[kz];
        let t_scaled = u * az + v * bz + w * cz;
        let inv_det = 1.0 / det;
        let t = t_scaled * inv_det;
        if !(t > t_min && t < t_max) {
            return None;
        }
        // Reject t within its rounding error of zero: a ray leaving a surface must not hit
        // that surface again.
        if t <= t_error_bound([ax, bx, cx], [ay, by, cy], [az, bz, cz], [u, v, w], inv_det) {
            return None;
        }
        Some(TriangleIntersection { t, b1: v * inv_det, b2: w * inv_det })
    }
}

/// What [`t_error_bound`] computes with: `f32`, or four lanes of it with the same operations
/// (so the vectorised test of a block of triangles rounds as the scalar one does).
pub trait Lanes: Copy + std::ops::Add<Output = Self> + std::ops::Mul<Output = Self> {
    /// `x` in every lane.
    fn splat(x: f32) -> Self;
    /// Absolute value, per lane.
    fn abs(self) -> Self;
    /// Larger of the two, per lane.
    fn max(self, other: Self) -> Self;
}

impl Lanes for f32 {
    #[inline(always)]
    fn splat(x: f32) -> Self {
        x
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32::abs(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f32::max(self, other)
    }
}

impl Lanes for glam::Vec4 {
    #[inline(always)]
    fn splat(x: f32) -> Self {
        glam::Vec4::splat(x)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        glam::Vec4::abs(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        glam::Vec4::max(self, other)
    }
}

/// Conservative bound on the rounding error of the test's `t` (pbrt-v4, section 6.8.6), from
/// the sheared vertex coordinates `x`, `y`, `z` (`z` already scaled by `sz`), the edge
/// functions `e` and `1 / det`: a hit at `t` at or below it may be the surface the ray leaves.
#[inline(always)]
pub fn t_error_bound<T: Lanes>(x: [T; 3], y: [T; 3], z: [T; 3], e: [T; 3], inv_det: T) -> T {
    let max3 = |a: [T; 3]| a[0].abs().max(a[1].abs()).max(a[2].abs());
    let (max_xt, max_yt, max_zt) = (max3(x), max3(y), max3(z));
    let delta_z = T::splat(gamma(3)) * max_zt;
    let delta_x = T::splat(gamma(5)) * (max_xt + max_zt);
    let delta_y = T::splat(gamma(5)) * (max_yt + max_zt);
    let delta_e = T::splat(2.0) * (T::splat(gamma(2)) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
    let max_e = max3(e);
    T::splat(3.0) * (T::splat(gamma(3)) * max_e * max_zt + delta_e * max_zt + delta_z * max_e) * inv_det.abs()
}

/// Bound on the relative rounding error of `n` floating-point operations (Higham 2002;
/// pbrt-v4 eq. 6.46).
#[inline]
const fn gamma(n: i32) -> f32 {
    let e = n as f32 * f32::EPSILON * 0.5;
    e / (1.0 - e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_inside_and_misses_outside() {
        let (p0, p1, p2) = (Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0));
        let r = WatertightRay::new(Vec3::new(0.25, 0.25, 1.0), Vec3::new(0.0, 0.0, -1.0));
        let h = r.intersect(p0, p1, p2, 0.0, f32::INFINITY).expect("hit");
        assert!((h.t - 1.0).abs() < 1e-6 && (h.b1 - 0.25).abs() < 1e-6 && (h.b2 - 0.25).abs() < 1e-6);
        let r = WatertightRay::new(Vec3::new(0.75, 0.75, 1.0), Vec3::new(0.0, 0.0, -1.0));
        assert!(r.intersect(p0, p1, p2, 0.0, f32::INFINITY).is_none());
    }

    #[test]
    fn a_ray_leaving_a_far_triangle_does_not_hit_it_again() {
        // A large triangle far from the origin (Sponza-like centimetre coordinates); rays start
        // on it (no offset) and leave it at grazing angles.
        let (p0, p1, p2) = (Vec3::new(900.0, -2.5, -500.0), Vec3::new(1800.0, -2.5, -500.0), Vec3::new(900.0, -2.5, 600.0));
        let mut self_hits = 0;
        for i in 0..10_000 {
            let a = (i as f32 * 0.618_034).fract();
            let b = (i as f32 * 0.381_966).fract() * (1.0 - a);
            let o = p0 * (1.0 - a - b) + p1 * a + p2 * b;
            let phi = i as f32 * 2.399_963;
            let d = Vec3::new(phi.cos(), 0.02 + 0.1 * (i % 7) as f32 / 7.0, phi.sin()).normalize();
            if WatertightRay::new(o, d).intersect(p0, p1, p2, 0.0, f32::INFINITY).is_some() {
                self_hits += 1;
            }
        }
        assert_eq!(self_hits, 0);
    }

    #[test]
    fn shared_edge_is_watertight() {
        // Two triangles sharing the diagonal of the unit square: every ray through the square
        // hits at least one of them.
        let q = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 1.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];
        let mut misses = 0;
        for i in 0..2000 {
            let s = i as f32 / 2000.0;
            let o = Vec3::new(s, s, 3.0) + Vec3::new(0.3, -0.2, 0.0);
            let target = Vec3::new(s, s, 0.0);
            let d = (target - o).normalize();
            let r = WatertightRay::new(o, d);
            let h1 = r.intersect(q[0], q[1], q[2], 0.0, f32::INFINITY);
            let h2 = r.intersect(q[0], q[2], q[3], 0.0, f32::INFINITY);
            if h1.is_none() && h2.is_none() && s > 0.0 {
                misses += 1;
            }
        }
        assert_eq!(misses, 0);
    }
}
