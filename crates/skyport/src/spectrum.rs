//! Colour: linear RGB (Rec. 709 primaries, as Mitsuba's `rgb` variants).

/// Linear RGB radiance, reflectance or throughput.
pub type Rgb = glam::Vec3;

/// Relative luminance of a linear Rec. 709 colour (ITU-R BT.709 weights).
#[inline]
pub fn luminance(c: Rgb) -> f32 {
    0.212_671 * c.x + 0.715_160 * c.y + 0.072_169 * c.z
}

/// True when every channel is finite.
#[inline]
pub fn is_finite(c: Rgb) -> bool {
    c.is_finite()
}

/// sRGB electro-optical transfer function: encoded \[0,1\] value to linear (IEC 61966-2-1).
#[inline]
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Inverse of [`srgb_to_linear`]: linear value to the sRGB-encoded \[0,1\] value (clamped).
#[inline]
pub fn linear_to_srgb(v: f32) -> f32 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}
