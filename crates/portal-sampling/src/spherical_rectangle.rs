//! Solid-angle sampling of rectangles (Ureña, Fajardo, King 2013, "An Area-Preserving
//! Parametrization for Spherical Rectangles", EGSR; Algorithm 1 and sec. 4).

use crate::portal::Portal;
use glam::{Vec2, Vec3};
use std::f32::consts::TAU;

/// Below this solid angle (sr) `f32` cannot resolve the parametrisation: the angle
/// `k + u·S` carries ~24 bits, of which `log2(S / ulp(π))` are left to place the sample,
/// and the angle sum that the parametrisation integrates has an absolute error ~1e-6 sr
/// (relative disagreement with the exact solid angle stays below 1e-3 above this
/// threshold; at 3e-4 sr a 1e6-sample chi-square test already fails). Area sampling is
/// nearly uniform in solid angle for rectangles this small.
pub const MIN_WELL_CONDITIONED_SOLID_ANGLE: f32 = 1e-3;

/// A rectangle in the frame of a viewpoint: `x` along the first edge, `y` along the
/// second, `z` perpendicular, viewpoint at the origin and the rectangle in the plane
/// `z = z0 < 0`, spanning `[x0, x1] × [y0, y1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LocalRectangle {
    x0: f32,
    x1: f32,
    y0: f32,
    y1: f32,
    z0: f32,
    length_x: f32,
    length_y: f32,
}

impl LocalRectangle {
    /// `rectangle` in the frame of `origin`; `None` if `origin` lies in its plane or is
    /// not finite. Works from either side.
    pub(crate) fn new(origin: Vec3, rectangle: &Portal) -> Option<Self> {
        let offset = rectangle.corner - origin;
        let (mut z0, x0, y0) = (
            offset.dot(rectangle.normal),
            offset.dot(rectangle.axis_u),
            offset.dot(rectangle.axis_v),
        );
        if z0 > 0.0 {
            z0 = -z0;
        }
        (z0 < 0.0 && x0.is_finite() && y0.is_finite()).then_some(Self {
            x0,
            x1: x0 + rectangle.length_u,
            y0,
            y1: y0 + rectangle.length_v,
            z0,
            length_x: rectangle.length_u,
            length_y: rectangle.length_v,
        })
    }

    /// Solid angle as two triangles, each by Van Oosterom & Strackee (1983, "The Solid
    /// Angle of a Plane Triangle", eq. 8): `tan(Ω/2) = |a·(b×c)| / (abc + (a·b)c + (a·c)b + (b·c)a)`.
    /// Unlike "sum of angles − 2π" this keeps full relative precision for tiny or distant
    /// rectangles; coordinates are rescaled so that nothing under- or overflows.
    pub(crate) fn solid_angle(&self) -> f32 {
        let (triple, d1, d2) = self.half_angle_terms();
        // The two half angles are the arguments of d1 + i·triple and d2 + i·triple (this
        // runs for every portal at every shading point); their sum is at most π.
        2.0 * argument_sum((d1, triple), (d2, triple))
    }

    /// `(|a·(b×c)|, d1, d2)`: the numerator and the two triangles' denominators of
    /// [`solid_angle`](Self::solid_angle), whose half angles are `atan2(triple, d)`.
    fn half_angle_terms(&self) -> (f32, f32, f32) {
        let scale = 1.0
            / self
                .x0
                .abs()
                .max(self.x1.abs())
                .max(self.y0.abs())
                .max(self.y1.abs())
                .max(self.z0.abs());
        let (x0, x1, y0, y1, z0) = (
            self.x0 * scale,
            self.x1 * scale,
            self.y0 * scale,
            self.y1 * scale,
            self.z0 * scale,
        );
        let v00 = Vec3::new(x0, y0, z0);
        let v10 = Vec3::new(x1, y0, z0);
        let v11 = Vec3::new(x1, y1, z0);
        let v01 = Vec3::new(x0, y1, z0);
        let (r00, r10, r11, r01) = (v00.length(), v10.length(), v11.length(), v01.length());
        // Both triangles (v00, v10, v11) and (v00, v11, v01) have triple product |z0|·lx·ly.
        let triple = z0.abs() * (self.length_x * scale) * (self.length_y * scale);
        let d1 = r00 * r10 * r11 + v00.dot(v10) * r11 + v00.dot(v11) * r10 + v10.dot(v11) * r00;
        let d2 = r00 * r11 * r01 + v00.dot(v11) * r01 + v00.dot(v01) * r11 + v11.dot(v01) * r00;
        (triple, d1, d2)
    }

    /// Interior angle `γ_corner` (0..4) at the corners `(x1,y0)`, `(x1,y1)`, `(x0,y1)`,
    /// `(x0,y0)`: the angle between the planes through the viewpoint and consecutive edges,
    /// whose normals are `(0, z0, -y0)`, `(-z0, 0, x1)`, `(0, -z0, y1)`, `(z0, 0, -x0)`
    /// (sec. 4). Evaluated as `atan2(|n_a × n_b|, -n_a · n_b)` so angles near 0 and π stay
    /// accurate. The reference the tests hold sampling to: sampling itself takes `γ2 + γ3`
    /// from [`sampling_terms`](Self::sampling_terms), in one `atan2`.
    #[cfg(test)]
    fn interior_angle(&self, corner: usize) -> f32 {
        let Self {
            x0, x1, y0, y1, z0, ..
        } = *self;
        let r = |x: f32, y: f32| (x * x + y * y + z0 * z0).sqrt();
        let z = z0.abs();
        match corner {
            0 => (z * r(x1, y0)).atan2(y0 * x1),
            1 => (z * r(x1, y1)).atan2(-x1 * y1),
            2 => (z * r(x0, y1)).atan2(x0 * y1),
            _ => (z * r(x0, y0)).atan2(-x0 * y0),
        }
    }

    /// What sampling needs besides the solid angle: `(b0, b1, k)`, the z-components of the
    /// unit normals of the planes through the edges at `y0` and `y1`, and `k = 2π − γ2 − γ3`.
    /// The two interior angles are the arguments of `x0·y1 + i·|z0|·r(x0, y1)` and
    /// `−x0·y0 + i·|z0|·r(x0, y0)` (see `interior_angle`), summed by [`argument_sum`]. The
    /// coordinates are rescaled first, so that the product neither over- nor underflows.
    #[inline]
    fn sampling_terms(&self) -> (f32, f32, f32) {
        let scale = 1.0 / self.x0.abs().max(self.y0.abs()).max(self.y1.abs()).max(self.z0.abs());
        let (x0, y0, y1, z0) = (self.x0 * scale, self.y0 * scale, self.y1 * scale, self.z0 * scale);
        let (yz0, yz1) = ((y0 * y0 + z0 * z0).sqrt(), (y1 * y1 + z0 * z0).sqrt());
        let z = z0.abs();
        let (a2, b2) = (x0 * y1, z * (x0 * x0 + yz1 * yz1).sqrt());
        let (a3, b3) = (-x0 * y0, z * (x0 * x0 + yz0 * yz0).sqrt());
        (-y0 / yz0, y1 / yz1, TAU - argument_sum((a2, b2), (a3, b3)))
    }
}

/// The sum of the arguments of the complex numbers `a.0 + i·a.1` and `b.0 + i·b.1`, both
/// with a non-negative imaginary part (arguments in [0, π]) and summing to less than 2π: the
/// argument of their product, one `atan2` for both. A negative principal value is then a sum
/// past π and is wrapped; the product's imaginary part can only be negative where a real
/// part is, an argument over π/2, so no small sum is ever wrapped.
#[inline]
fn argument_sum(a: (f32, f32), b: (f32, f32)) -> f32 {
    let sum = (a.0 * b.1 + a.1 * b.0).atan2(a.0 * b.0 - a.1 * b.1);
    if sum < 0.0 {
        sum + TAU
    } else {
        sum
    }
}

/// A rectangle as seen from a viewpoint, ready for uniform sampling of the solid angle it
/// subtends. Works from either side of the rectangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphericalRectangle {
    corner: Vec3,
    axis_x: Vec3,
    axis_y: Vec3,
    local: LocalRectangle,
    /// z-components of the normals of the planes through the edges at y0 and y1.
    b0: f32,
    b1: f32,
    /// `2π − γ2 − γ3`: the parameter angle of the edge at `x0`.
    k: f32,
    solid_angle: f32,
}

/// See [`SphericalRectangle::is_well_conditioned`].
#[inline]
pub(crate) fn is_well_conditioned(solid_angle: f32) -> bool {
    solid_angle >= MIN_WELL_CONDITIONED_SOLID_ANGLE
}

impl SphericalRectangle {
    /// Sets up sampling of `rectangle` (a portal, any orientation) from `origin`; `None`
    /// if `origin` lies in the rectangle's plane (zero solid angle) or is not finite.
    pub fn new(origin: Vec3, rectangle: &Portal) -> Option<Self> {
        let local = LocalRectangle::new(origin, rectangle)?;
        Self::from_local(rectangle, local, local.solid_angle())
    }

    /// Completes the setup from the local frame and its (robust) solid angle.
    pub(crate) fn from_local(
        rectangle: &Portal,
        local: LocalRectangle,
        solid_angle: f32,
    ) -> Option<Self> {
        if !(solid_angle > 0.0 && solid_angle.is_finite()) {
            return None;
        }
        let (b0, b1, k) = local.sampling_terms();
        Some(Self {
            corner: rectangle.corner,
            axis_x: rectangle.axis_u,
            axis_y: rectangle.axis_v,
            local,
            b0,
            b1,
            k,
            solid_angle,
        })
    }

    /// Solid angle subtended at the viewpoint (sr), accurate also for tiny rectangles.
    pub fn solid_angle(&self) -> f32 {
        self.solid_angle
    }

    /// Whether `f32` resolves the parametrisation: the solid angle is at least
    /// [`MIN_WELL_CONDITIONED_SOLID_ANGLE`]. If not, sample the rectangle by area instead.
    pub fn is_well_conditioned(&self) -> bool {
        is_well_conditioned(self.solid_angle)
    }

    /// Point on the rectangle whose direction from the viewpoint is uniformly distributed
    /// in the subtended solid angle (density `1 / solid_angle`); `u ∈ [0, 1)^2`.
    pub fn sample(&self, u: Vec2) -> Vec3 {
        let LocalRectangle {
            x0, x1, y0, y1, z0, ..
        } = self.local;
        // Algorithm 1: invert the solid angle of the sub-rectangle [x0, xu] × [y0, y1] ...
        let au = u.x * self.solid_angle + self.k;
        let (sin_au, cos_au) = au.sin_cos();
        let fu = (cos_au * self.b0 - self.b1) / sin_au;
        let cu_magnitude = (fu * fu + self.b0 * self.b0).sqrt().recip();
        let cu = (if fu > 0.0 {
            cu_magnitude
        } else {
            -cu_magnitude
        })
        .clamp(-1.0, 1.0);
        let xu = clamp_or_low(-(cu * z0) / ((1.0 - cu) * (1.0 + cu)).sqrt(), x0, x1);
        // ... then the segment at xu uniformly in the sine of its elevation.
        let d = xu.hypot(z0);
        let h0 = y0 / d.hypot(y0);
        let h1 = y1 / d.hypot(y1);
        let hv = h0 + u.y * (h1 - h0);
        let yv = clamp_or_low(hv * d / ((1.0 - hv) * (1.0 + hv)).sqrt(), y0, y1);
        self.corner + self.axis_x * (xu - x0) + self.axis_y * (yv - y0)
    }
}

/// `value` clamped into `[low, high]`, with NaN mapped to `low`.
#[inline]
fn clamp_or_low(value: f32, low: f32, high: f32) -> f32 {
    if value.is_nan() {
        low
    } else {
        value.clamp(low, high)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Pcg32;

    /// Above the solid-angle threshold the angle sum (what the parametrisation integrates)
    /// agrees with the robust solid angle, so the threshold alone decides conditioning.
    #[test]
    fn angle_sum_agrees_above_threshold() {
        let mut rng = Pcg32::new(17, 3);
        let mut worst = 0.0f32;
        for _ in 0..200_000 {
            let size = Vec2::new(0.01 + 3.0 * rng.next_f32(), 0.01 + 3.0 * rng.next_f32());
            let portal = Portal::new(
                Vec3::new(0.3, -0.2, 0.1),
                Vec3::X * size.x,
                Vec3::Y * size.y,
            )
            .unwrap();
            let spread = 10f32.powf(3.0 * rng.next_f32() - 1.0);
            let height = 10f32.powf(4.0 * rng.next_f32() - 3.0);
            let p = Vec3::new(
                spread * (2.0 * rng.next_f32() - 1.0),
                spread * (2.0 * rng.next_f32() - 1.0),
                height,
            );
            let Some(rect) = SphericalRectangle::new(p, &portal) else {
                continue;
            };
            if rect.solid_angle() < MIN_WELL_CONDITIONED_SOLID_ANGLE {
                continue;
            }
            let [g0, g1, g2, g3] = [0, 1, 2, 3].map(|c| rect.local.interior_angle(c));
            let relative =
                ((g0 + g1 + g2 + g3 - TAU) - rect.solid_angle()).abs() / rect.solid_angle();
            worst = worst.max(relative);
        }
        println!("worst relative disagreement {worst:e}");
        assert!(worst < 1e-3);
    }

    /// A rectangle of 1e-2 to 1e2 a side seen from 1e-4 to 1e4 away, every fourth time from
    /// 1e-7 to 1e-3 above its plane (views near 2π and edge-on ones).
    fn random_view(rng: &mut Pcg32, k: usize) -> Option<LocalRectangle> {
        let size = Vec2::new(10f32.powf(4.0 * rng.next_f32() - 2.0), 10f32.powf(4.0 * rng.next_f32() - 2.0));
        let portal = Portal::new(Vec3::ZERO, Vec3::X * size.x, Vec3::Y * size.y).unwrap();
        let spread = 10f32.powf(8.0 * rng.next_f32() - 4.0);
        let height = if k % 4 == 0 { 10f32.powf(-4.0 * rng.next_f32() - 3.0) } else { 10f32.powf(8.0 * rng.next_f32() - 4.0) };
        let p = Vec3::new(size.x * rng.next_f32() + spread * (rng.next_f32() - 0.5), size.y * rng.next_f32() + spread * (rng.next_f32() - 0.5), height);
        LocalRectangle::new(p, &portal)
    }

    /// One atan2 of the product gives the two half angles' sum as their two atan2s do, from
    /// rectangles 1e-6 of their distance across to a viewpoint almost in the plane of a large
    /// one (solid angle near 2π, where the principal value wraps). That form's accuracy is
    /// tested against Monte Carlo (tests/portal.rs) and the angle sum (above).
    #[test]
    fn solid_angle_of_one_atan2_agrees_with_two() {
        let mut rng = Pcg32::new(5, 9);
        let (mut worst, mut largest) = (0.0f64, 0.0f32);
        for k in 0..400_000 {
            let Some(local) = random_view(&mut rng, k) else { continue };
            let ours = f64::from(local.solid_angle());
            let (triple, d1, d2) = local.half_angle_terms();
            let two = f64::from(2.0 * (triple.atan2(d1) + triple.atan2(d2)));
            if !(two > 0.0) {
                assert!(!(ours > 1e-30), "{ours} where two atan2s give {two}: {local:?}");
                continue;
            }
            largest = largest.max(ours as f32);
            worst = worst.max((ours - two).abs() / two);
        }
        println!("worst relative difference from two atan2s {worst:e}, largest solid angle {largest}");
        assert!(worst < 1e-5, "one atan2 against two: {worst:e}");
        assert!(largest > 0.99 * TAU, "largest solid angle {largest}");
    }

    /// The sampling terms from one atan2 and rescaled coordinates equal those of the two
    /// interior angles and `hypot` (k to 1e-5 absolute of its 2π range, the b's to 1e-6),
    /// over the same views, and stay finite at coordinates of 1e-15 and 1e15.
    #[test]
    fn sampling_terms_of_one_atan2_agree_with_two() {
        let mut rng = Pcg32::new(8, 1);
        let (mut worst_k, mut worst_b) = (0.0f32, 0.0f32);
        for k in 0..400_000 {
            let Some(local) = random_view(&mut rng, k) else { continue };
            let (b0, b1, kk) = local.sampling_terms();
            let two = TAU - local.interior_angle(2) - local.interior_angle(3);
            worst_k = worst_k.max((kk - two).abs());
            worst_b = worst_b.max((b0 + local.y0 / local.y0.hypot(local.z0)).abs()).max((b1 - local.y1 / local.y1.hypot(local.z0)).abs());
        }
        println!("worst difference in k {worst_k:e}, in b {worst_b:e}");
        assert!(worst_k < 1e-5 && worst_b < 1e-6, "k {worst_k:e}, b {worst_b:e}");
        for scale in [1e-15f32, 1e15] {
            let portal = Portal::new(Vec3::ZERO, Vec3::X * scale, Vec3::Y * 2.0 * scale).unwrap();
            let local = LocalRectangle::new(Vec3::new(0.3, -0.4, 0.7) * scale, &portal).unwrap();
            let (b0, b1, k) = local.sampling_terms();
            assert!(b0.is_finite() && b1.is_finite() && k.is_finite() && k > 0.0, "at scale {scale}: {b0} {b1} {k}");
        }
    }
}
