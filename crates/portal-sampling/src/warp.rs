//! Warps from the unit square to common domains, each with its density.
//!
//! Directions are in a local frame with `z` up (use [`crate::Frame`] to orient them).
//! Densities of directions are per unit solid angle and zero outside the support; the
//! density functions expect unit vectors.

use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, FRAC_PI_2, FRAC_PI_4, TAU};

/// Uniform direction on the unit sphere (Archimedes' hat-box theorem: `z` uniform in `[-1, 1]`).
#[inline]
pub fn sample_uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    direction_from_cos_theta(z, u.y)
}

/// Density of [`sample_uniform_sphere`]: `1 / 4π` everywhere.
#[inline]
pub fn uniform_sphere_pdf() -> f32 {
    0.25 * FRAC_1_PI
}

/// Uniform direction on the hemisphere `z > 0` (`z = 1 - u.x`, never exactly 0).
#[inline]
pub fn sample_uniform_hemisphere(u: Vec2) -> Vec3 {
    direction_from_cos_theta(1.0 - u.x, u.y)
}

/// Density of [`sample_uniform_hemisphere`]: `1 / 2π` for `z > 0`, else 0.
#[inline]
pub fn uniform_hemisphere_pdf(v: Vec3) -> f32 {
    if v.z > 0.0 {
        0.5 * FRAC_1_PI
    } else {
        0.0
    }
}

/// Uniform point on the unit disk by Shirley & Chiu's concentric map (1997, "A Low
/// Distortion Map Between Disk and Square", eq. 4–5).
#[inline]
pub fn sample_concentric_disk(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o == Vec2::ZERO {
        return Vec2::ZERO;
    }
    let (r, theta) = if o.x.abs() > o.y.abs() {
        (o.x, FRAC_PI_4 * (o.y / o.x))
    } else {
        (o.y, FRAC_PI_2 - FRAC_PI_4 * (o.x / o.y))
    };
    let (sin, cos) = theta.sin_cos();
    r * Vec2::new(cos, sin)
}

/// Density of [`sample_concentric_disk`] per unit area: `1 / π` inside the unit disk, else 0.
#[inline]
pub fn concentric_disk_pdf(p: Vec2) -> f32 {
    if p.length_squared() <= 1.0 {
        FRAC_1_PI
    } else {
        0.0
    }
}

/// Smallest `z` returned by [`sample_cosine_hemisphere`], so that no sample has zero
/// density (which would turn `f · cos θ / pdf` into `0 / 0`).
const MIN_COSINE_Z: f32 = 1e-7;

/// Cosine-weighted direction on the hemisphere `z > 0` by Malley's method: project a
/// concentric-disk point up to the hemisphere (pbrt-v4 sec. A.5.3).
#[inline]
pub fn sample_cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = sample_concentric_disk(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt().max(MIN_COSINE_Z);
    Vec3::new(d.x, d.y, z)
}

/// Density of [`sample_cosine_hemisphere`]: `cos θ / π` for `z > 0`, else 0.
#[inline]
pub fn cosine_hemisphere_pdf(v: Vec3) -> f32 {
    if v.z > 0.0 {
        v.z * FRAC_1_PI
    } else {
        0.0
    }
}

/// Uniform barycentrics `(b0, b1, b2)` on a triangle by Heitz's low-distortion map
/// (Heitz 2019, "A Low-Distortion Map Between Triangle and Square", Listing 1).
/// The point is `b0·p0 + b1·p1 + b2·p2`.
#[inline]
pub fn sample_uniform_triangle(u: Vec2) -> Vec3 {
    let (b0, b1) = if u.x < u.y {
        let b0 = 0.5 * u.x;
        (b0, u.y - b0)
    } else {
        let b1 = 0.5 * u.y;
        (u.x - b1, b1)
    };
    Vec3::new(b0, b1, 1.0 - b0 - b1)
}

/// Density of [`sample_uniform_triangle`] per unit area of the `(b0, b1)` plane: 2 on the
/// triangle `b0, b1 ≥ 0, b0 + b1 ≤ 1` (area ½), else 0. (For a world-space triangle the
/// area density is `1 / area`.)
#[inline]
pub fn uniform_triangle_pdf(b: Vec3) -> f32 {
    if b.x >= 0.0 && b.y >= 0.0 && b.x + b.y <= 1.0 {
        2.0
    } else {
        0.0
    }
}

/// Uniform direction in the cone `cos θ ≥ cos_theta_max` around `+z` (pbrt-v4 sec. A.5.4).
/// `cos_theta_max` is clamped to `[-1, 1]`.
#[inline]
pub fn sample_uniform_cone(u: Vec2, cos_theta_max: f32) -> Vec3 {
    let cos_max = cos_theta_max.clamp(-1.0, 1.0);
    // Written as cos_max + positive so rounding never leaves the cone.
    let cos_theta = (cos_max + (1.0 - u.x) * (1.0 - cos_max)).min(1.0);
    direction_from_cos_theta(cos_theta, u.y)
}

/// Density of [`sample_uniform_cone`]: `1 / (2π (1 - cos θ_max))` inside the cone, else 0
/// (infinite for the degenerate cone `cos_theta_max = 1`).
#[inline]
pub fn uniform_cone_pdf(v: Vec3, cos_theta_max: f32) -> f32 {
    let cos_max = cos_theta_max.clamp(-1.0, 1.0);
    if v.z >= cos_max {
        1.0 / (TAU * (1.0 - cos_max))
    } else {
        0.0
    }
}

/// Unit vector with the given `cos θ` and azimuth `φ = 2π u_phi`.
#[inline]
fn direction_from_cos_theta(cos_theta: f32, u_phi: f32) -> Vec3 {
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let (sin_phi, cos_phi) = (TAU * u_phi).sin_cos();
    Vec3::new(sin_theta * cos_phi, sin_theta * sin_phi, cos_theta)
}
