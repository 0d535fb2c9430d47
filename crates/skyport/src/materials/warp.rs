//! The warps the BSDFs need. Private so that the materials do not depend on the names of
//! `portal_sampling::warp` while that module is being written.

use std::f32::consts::{FRAC_1_PI, FRAC_PI_2, FRAC_PI_4};

use glam::{Vec2, Vec3};

/// Cosine-weighted direction on the hemisphere `z ≥ 0`: Malley's method on Shirley & Chiu's
/// concentric disk (1997, eq. 4–5), as Mitsuba 3's `square_to_cosine_hemisphere`.
#[inline]
pub(crate) fn square_to_cosine_hemisphere(u: Vec2) -> Vec3 {
    let o = 2.0 * u - Vec2::ONE;
    let d = if o == Vec2::ZERO {
        Vec2::ZERO
    } else {
        let (r, theta) = if o.x.abs() > o.y.abs() {
            (o.x, FRAC_PI_4 * (o.y / o.x))
        } else {
            (o.y, FRAC_PI_2 - FRAC_PI_4 * (o.x / o.y))
        };
        let (sin, cos) = theta.sin_cos();
        r * Vec2::new(cos, sin)
    };
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

/// Density of [`square_to_cosine_hemisphere`]: `cos θ / π` for `z > 0`, else 0.
#[inline]
pub(crate) fn square_to_cosine_hemisphere_pdf(v: Vec3) -> f32 {
    if v.z > 0.0 {
        v.z * FRAC_1_PI
    } else {
        0.0
    }
}
