//! The portal-rectified parameterisation of directions (Bitterli, Novák, Jarosz 2015,
//! "Portal-Masked Environment Map Sampling", CGF 34(4); pbrt-v4 `PortalImageInfiniteLight`)
//! and an environment's luminance tabulated in it.
//!
//! In a portal's frame (`x` along its first axis, `y` along the second, `z` along the
//! outward direction `−n`) a direction `(x, y, z)` with `z > 0` has angles
//! `α = atan(x/z)`, `β = atan(y/z)` in `(−π/2, π/2)` and rectified coordinates
//! `(s, t) = ((α + π/2)/π, (β + π/2)/π)` in `[0, 1]^2`. As `α` and `β` depend only on
//! `x/z` and `y/z`, every rectangle parallel to the portal plane, seen from a point in
//! front of it, is an axis-aligned box in `(s, t)`.

use crate::frame::Frame;
use crate::masked_env::MaskedEnvError;
use crate::portal::Portal;
use crate::summed_area::{Window, WindowedDistribution};
use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_PI_2, PI};

/// Directions per texel edge when tabulating (`SUPERSAMPLES²` per texel): enough to find
/// the texels a sun touches, which [`REFINED_SUPERSAMPLES`] then resolves by coverage
/// (4 per edge cost 3.5x as much to build, and Sponza's sun renders with portal-masked
/// sampling came out equal to 4 digits of relMSE).
pub const SUPERSAMPLES: usize = 2;

/// Directions per texel edge in and around texels whose first `SUPERSAMPLES²` luminances
/// differ by more than [`REFINE_CONTRAST`] (the edge of a sun, the horizon), so that
/// partly covered texels get their coverage right: its error makes `L / pdf` vary
/// across the texel.
pub const REFINED_SUPERSAMPLES: usize = 16;

/// Ratio of the largest to the smallest luminance among a texel's first supersamples
/// above which it is supersampled again with [`REFINED_SUPERSAMPLES`].
pub const REFINE_CONTRAST: f32 = 4.0;

/// Every texel gets at least this fraction of the hemisphere's mean luminance (times its
/// Jacobian), so that light from a texel whose supersamples all missed a small bright
/// source is still sampled, at the cost of at most this fraction of the samples going to
/// dark texels. Only an environment that is black at every supersample has empty texels.
pub const DEFENSIVE_FRACTION: f64 = 1e-3;

/// Largest `|a × b|` (sine of the angle) between axes that count as parallel when deciding
/// whether a portal can use a map built for another orientation.
pub const ORIENTATION_TOLERANCE: f32 = 1e-4;

/// Rectified coordinates `(s, t)` of a direction in the portal's local frame (`z`
/// outward; need not be unit length); `None` unless `z > 0` and finite.
#[inline]
pub fn rectify(local: Vec3) -> Option<Vec2> {
    (local.z > 0.0 && local.is_finite())
        .then(|| Vec2::new(local.x.atan2(local.z), local.y.atan2(local.z)) / PI + Vec2::splat(0.5))
}

/// Unit local direction with rectified coordinates `st`: `normalize(tan α, tan β, 1)`,
/// written as `normalize(sin α cos β, cos α sin β, cos α cos β)` to stay finite at `|α| → π/2`.
#[inline]
pub fn unrectify(st: Vec2) -> Vec3 {
    let (sin_a, cos_a) = (PI * st.x - FRAC_PI_2).sin_cos();
    let (sin_b, cos_b) = (PI * st.y - FRAC_PI_2).sin_cos();
    // f32 π/2 exceeds π/2: keep the cosines of the edge angles at 0, not slightly below.
    let (cos_a, cos_b) = (cos_a.max(0.0), cos_b.max(0.0));
    Vec3::new(sin_a * cos_b, cos_a * sin_b, cos_a * cos_b).normalize()
}

/// `|dω / dα dβ|` at a local direction `(x, y, z)`, `z > 0` (any length `r`). With
/// `a = tan α`, `b = tan β` the direction meets the plane `z = 1` at `(a, b)`, where
/// `dω = da db / (1 + a² + b²)^(3/2)` (`cos θ / r²`); `da/dα = 1 + a²`, `db/dβ = 1 + b²`
/// give `J = (1 + a²)(1 + b²) / (1 + a² + b²)^(3/2) = (x² + z²)(y² + z²) / (z r³)`
/// (pbrt-v4's `π²(1 − x²)(1 − y²)/z` per unit `(s, t)` for `r = 1`). Per unit area of
/// the rectified square it is `π² J`. 0 unless `z > 0`.
#[inline]
pub fn jacobian(local: Vec3) -> f32 {
    let Vec3 { x, y, z } = local;
    if z > 0.0 {
        let r = local.length();
        (x * x + z * z) * (y * y + z * z) / (z * r * r * r)
    } else {
        0.0
    }
}

/// An environment's luminance tabulated over the rectified coordinates of one portal
/// orientation, weighted by the Jacobian: texel values are the mean of `L(ω) J(ω)` over
/// `SUPERSAMPLES²` directions (`REFINED_SUPERSAMPLES²` where those differ strongly), plus
/// a small floor ([`DEFENSIVE_FRACTION`]), so that the windowed distribution over the table is
/// proportional to luminance per unit solid angle (up to the piecewise-constant
/// approximation). Shared by every portal with the same orientation.
#[derive(Clone, Debug, PartialEq)]
pub struct RectifiedEnvMap {
    /// `s`: first axis, `t`: second, `n`: portal normal into the room (local `z` is `−n`).
    frame: Frame,
    distribution: WindowedDistribution,
}

impl RectifiedEnvMap {
    /// Tabulates `luminance(world direction)` over a `resolution[0] × resolution[1]`
    /// (`α × β`) grid for a portal orientation given as `frame` (`s`, `t`: the portal's
    /// axes, `n`: its normal into the room; orthonormal and right-handed to 1e-4, then
    /// re-orthonormalised). Errors on a zero resolution, a bad frame, or a negative, NaN
    /// or infinite luminance.
    pub fn new(
        frame: Frame,
        resolution: [usize; 2],
        luminance: impl Fn(Vec3) -> f32,
    ) -> Result<Self, MaskedEnvError> {
        let [width, height] = resolution;
        let texel_count = width
            .checked_mul(height)
            .filter(|&count| count > 0)
            .ok_or(MaskedEnvError::ZeroResolution)?;
        let frame = orthonormalized(frame).ok_or(MaskedEnvError::InvalidFrame)?;
        let texel_size = Vec2::new(1.0 / width as f32, 1.0 / height as f32);
        let tabulate = |index: usize, per_edge| {
            let corner = Vec2::new((index % width) as f32, (index / width) as f32) * texel_size;
            Texel::tabulate(&frame, &luminance, corner, texel_size, per_edge)
        };
        let mut texels = (0..texel_count)
            .map(|index| tabulate(index, SUPERSAMPLES))
            .collect::<Result<Vec<_>, _>>()?;
        // Refine around every high-contrast texel: a neighbour's supersamples may all have
        // missed the disc of a sun that still covers part of it.
        let contrast: Vec<bool> = texels
            .iter()
            .map(|t| t.max_luminance > REFINE_CONTRAST * t.min_luminance)
            .collect();
        let near_contrast = |index: usize| {
            let (column, row) = (index % width, index / width);
            (row.saturating_sub(1)..(row + 2).min(height)).any(|r| {
                (column.saturating_sub(1)..(column + 2).min(width)).any(|c| contrast[r * width + c])
            })
        };
        for (index, texel) in texels.iter_mut().enumerate() {
            if near_contrast(index) {
                *texel = tabulate(index, REFINED_SUPERSAMPLES)?;
            }
        }
        let mut values: Vec<f64> = texels.iter().map(|t| t.value).collect();
        let jacobians: Vec<f64> = texels.iter().map(|t| t.jacobian).collect();
        // Defensive floor; the mean luminance per unit solid angle is Σ L J / Σ J.
        let mean_luminance = values.iter().sum::<f64>() / jacobians.iter().sum::<f64>();
        for (value, jacobian) in values.iter_mut().zip(&jacobians) {
            *value += DEFENSIVE_FRACTION * mean_luminance * jacobian;
        }
        let distribution =
            WindowedDistribution::new(&values, width, height).map_err(MaskedEnvError::Table)?;
        Ok(Self {
            frame,
            distribution,
        })
    }

    /// [`new`](Self::new) with the orientation of `portal`.
    pub fn for_portal(
        portal: &Portal,
        resolution: [usize; 2],
        luminance: impl Fn(Vec3) -> f32,
    ) -> Result<Self, MaskedEnvError> {
        Self::new(portal_frame(portal), resolution, luminance)
    }

    /// The orientation: portal axes `s`, `t` and normal `n` into the room.
    pub fn frame(&self) -> Frame {
        self.frame
    }

    /// Texels along `α` and `β`.
    pub fn resolution(&self) -> [usize; 2] {
        [self.distribution.width(), self.distribution.height()]
    }

    /// The tabulated `L J` and its windowed sampler.
    pub fn distribution(&self) -> &WindowedDistribution {
        &self.distribution
    }

    /// World direction → local coordinates (`z` outward, along `−n`).
    #[inline]
    pub fn to_local(&self, direction: Vec3) -> Vec3 {
        let f = &self.frame;
        Vec3::new(direction.dot(f.s), direction.dot(f.t), -direction.dot(f.n))
    }

    /// Local coordinates → world direction.
    #[inline]
    pub fn to_world(&self, local: Vec3) -> Vec3 {
        local_to_world(&self.frame, local)
    }

    /// Whether `portal` lies in a plane of this orientation with edges along its axes (in
    /// either order and sense), to [`ORIENTATION_TOLERANCE`]: then its window from any
    /// point is the box between its corners' coordinates, which it fills up to that
    /// tolerance.
    pub fn matches(&self, portal: &Portal) -> bool {
        let parallel = |a: Vec3, b: Vec3| a.cross(b).length() <= ORIENTATION_TOLERANCE;
        let f = &self.frame;
        portal.normal.dot(f.n) > 0.0
            && parallel(portal.normal, f.n)
            && (parallel(portal.axis_u, f.s) || parallel(portal.axis_u, f.t))
    }

    /// The box in rectified coordinates that holds `portal` seen from `p`: the bounds of
    /// its corners' coordinates (`atan` is monotonic, so the extreme ratios `x/z`, `y/z`
    /// give them). `None` unless every corner is strictly in front of `p` (and finite).
    pub(crate) fn window(&self, portal: &Portal, p: Vec3) -> Option<Window> {
        let (mut lo, mut hi) = (Vec2::INFINITY, Vec2::NEG_INFINITY);
        for corner in portal.corners() {
            let local = self.to_local(corner - p);
            if !(local.z > 0.0 && local.is_finite()) {
                return None;
            }
            let ratio = Vec2::new(local.x, local.y) / local.z;
            lo = lo.min(ratio);
            hi = hi.max(ratio);
        }
        let st = |ratio: Vec2| Vec2::new(ratio.x.atan(), ratio.y.atan()) / PI + Vec2::splat(0.5);
        Some(Window::new(st(lo), st(hi)))
    }
}

/// Local coordinates (`z` along `−frame.n`) → world direction.
#[inline]
fn local_to_world(frame: &Frame, local: Vec3) -> Vec3 {
    frame.s * local.x + frame.t * local.y - frame.n * local.z
}

/// One texel's tabulated values.
struct Texel {
    /// Mean of `L J` over the supersamples.
    value: f64,
    /// Mean of `J`.
    jacobian: f64,
    min_luminance: f32,
    max_luminance: f32,
}

impl Texel {
    /// Evaluates `luminance` on a `per_edge × per_edge` grid of directions at the centres
    /// of the sub-cells of the texel `[corner, corner + size]`.
    fn tabulate(
        frame: &Frame,
        luminance: impl Fn(Vec3) -> f32,
        corner: Vec2,
        size: Vec2,
        per_edge: usize,
    ) -> Result<Self, MaskedEnvError> {
        let mut texel = Self {
            value: 0.0,
            jacobian: 0.0,
            min_luminance: f32::INFINITY,
            max_luminance: 0.0,
        };
        for k in 0..per_edge * per_edge {
            let offset = Vec2::new((k % per_edge) as f32, (k / per_edge) as f32) + 0.5;
            let local = unrectify(corner + size * offset / per_edge as f32);
            let direction = local_to_world(frame, local);
            let l = luminance(direction);
            if !(l >= 0.0 && l.is_finite()) {
                return Err(MaskedEnvError::InvalidLuminance {
                    direction,
                    value: l,
                });
            }
            let j = f64::from(jacobian(local));
            texel.value += f64::from(l) * j;
            texel.jacobian += j;
            texel.min_luminance = texel.min_luminance.min(l);
            texel.max_luminance = texel.max_luminance.max(l);
        }
        let count = (per_edge * per_edge) as f64;
        texel.value /= count;
        texel.jacobian /= count;
        Ok(texel)
    }
}

/// The portal's orientation as a frame: axes `s`, `t`, normal `n` into the room.
fn portal_frame(portal: &Portal) -> Frame {
    Frame {
        s: portal.axis_u,
        t: portal.axis_v,
        n: portal.normal,
    }
}

/// `frame` made exactly orthonormal, if it is orthonormal and right-handed to 1e-4.
fn orthonormalized(frame: Frame) -> Option<Frame> {
    let Frame { s, t, n } = frame;
    let tolerance = 1e-4;
    let unit = |v: Vec3| (v.length() - 1.0).abs() <= tolerance;
    let ok = [s, t, n].iter().all(|v| v.is_finite() && unit(*v))
        && s.dot(t).abs() <= tolerance
        && s.dot(n).abs() <= tolerance
        && t.dot(n).abs() <= tolerance
        && s.cross(t).dot(n) > 0.0;
    ok.then(|| {
        let n = n.normalize();
        let s = (s - n * n.dot(s)).normalize();
        Frame {
            s,
            t: n.cross(s),
            n,
        }
    })
}
