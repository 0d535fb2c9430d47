//! Small floating-point helpers shared by the samplers (crate-internal).

/// The largest `f32` strictly below one (`1 - 2^-24`).
pub(crate) const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;

/// Clamps a sample coordinate into `[0, 1)`; NaN and negative values map to 0.
#[inline]
pub(crate) fn unit_interval(u: f32) -> f32 {
    if u >= 0.0 {
        u.min(ONE_MINUS_EPSILON)
    } else {
        0.0
    }
}

/// Next representable value above a finite, non-negative `x`.
#[inline]
pub(crate) fn next_up(x: f32) -> f32 {
    if x == 0.0 {
        f32::from_bits(1)
    } else {
        f32::from_bits(x.to_bits() + 1)
    }
}

/// Next representable value below a finite, positive `x` (0 stays 0).
#[inline]
pub(crate) fn next_down(x: f32) -> f32 {
    if x <= 0.0 {
        0.0
    } else {
        f32::from_bits(x.to_bits() - 1)
    }
}
