//! Image comparison: error metrics of an image against a reference, and a false-colour map
//! of the per-pixel error.

use crate::Rgb;

/// Error metrics of an image against a reference of the same size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorMetrics {
    /// Mean squared error over pixels and channels.
    pub mse: f64,
    /// Root of [`ErrorMetrics::mse`].
    pub rmse: f64,
    /// Relative MSE: mean of (a - b)^2 / (b^2 + 1e-2) over pixels and channels.
    pub rel_mse: f64,
    /// Mean of the image over mean of the reference (1 = same brightness).
    pub mean_ratio: f64,
    /// Pixels of the image with a NaN or infinite channel (left out of the other metrics).
    pub non_finite: usize,
}

/// The offset in the relative MSE's denominator, as in Rousselle et al. 2011 and the brief.
pub const REL_MSE_EPSILON: f64 = 1e-2;

/// Why two images cannot be compared.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum CompareError {
    /// The images have different pixel counts.
    #[error("the images differ in size: {image} against {reference} pixels")]
    Size {
        /// Pixels of the image.
        image: usize,
        /// Pixels of the reference.
        reference: usize,
    },
    /// Both images have no pixels.
    #[error("the images are empty")]
    Empty,
}

/// Compares `image` against `reference` (same length, row-major RGB).
pub fn compare(image: &[Rgb], reference: &[Rgb]) -> Result<ErrorMetrics, CompareError> {
    if image.len() != reference.len() {
        return Err(CompareError::Size { image: image.len(), reference: reference.len() });
    }
    if image.is_empty() {
        return Err(CompareError::Empty);
    }
    let (mut se, mut rel, mut sum_a, mut sum_b, mut n, mut bad) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0usize, 0usize);
    for (a, b) in image.iter().zip(reference) {
        if !a.is_finite() || !b.is_finite() {
            bad += 1;
            continue;
        }
        for k in 0..3 {
            let (x, y) = (a[k] as f64, b[k] as f64);
            let d = x - y;
            se += d * d;
            rel += d * d / (y * y + REL_MSE_EPSILON);
            sum_a += x;
            sum_b += y;
        }
        n += 3;
    }
    let n_f = n.max(1) as f64;
    let mse = se / n_f;
    Ok(ErrorMetrics {
        mse,
        rmse: mse.sqrt(),
        rel_mse: rel / n_f,
        mean_ratio: if sum_b != 0.0 { sum_a / sum_b } else { f64::NAN },
        non_finite: bad,
    })
}

/// A false-colour picture of the per-pixel relative squared error, on a log scale from
/// 1e-4 (black) to 1 (light yellow), magenta for non-finite pixels; linear RGB in [0, 1],
/// ready for an sRGB-encoding writer such as [`crate::image_io::write_png`] at exposure 0.
pub fn error_map(image: &[Rgb], reference: &[Rgb]) -> Vec<Rgb> {
    image
        .iter()
        .zip(reference)
        .map(|(a, b)| {
            if !a.is_finite() {
                return Rgb::new(1.0, 0.0, 1.0);
            }
            let mut e = 0.0f64;
            for k in 0..3 {
                let d = (a[k] - b[k]) as f64;
                e += d * d / ((b[k] as f64).powi(2) + REL_MSE_EPSILON);
            }
            let t = (((e / 3.0).max(1e-12).log10() + 4.0) / 4.0).clamp(0.0, 1.0) as f32;
            colormap(t)
        })
        .collect()
}

/// A perceptually ordered colour ramp (black-purple-red-orange-yellow, like "inferno"),
/// interpolated in display (sRGB) space and returned as linear RGB.
pub fn colormap(t: f32) -> Rgb {
    const STOPS: [[f32; 3]; 5] = [[0.0, 0.0, 0.02], [0.25, 0.04, 0.45], [0.73, 0.21, 0.33], [0.98, 0.55, 0.04], [0.99, 1.0, 0.64]];
    let x = t * (STOPS.len() - 1) as f32;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f32;
    let c = |k: usize| crate::spectrum::srgb_to_linear(STOPS[i][k] * (1.0 - f) + STOPS[i + 1][k] * f);
    Rgb::new(c(0), c(1), c(2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_of_known_images() {
        let a = vec![Rgb::splat(1.0), Rgb::splat(2.0)];
        let b = vec![Rgb::splat(1.0), Rgb::splat(1.0)];
        let m = compare(&a, &b).unwrap();
        assert!((m.mse - 0.5).abs() < 1e-12);
        assert!((m.rel_mse - 0.5 / 1.01).abs() < 1e-12);
        assert!((m.mean_ratio - 1.5).abs() < 1e-12);
        assert_eq!(m.non_finite, 0);
        assert!(compare(&a, &b[..1]).is_err());
    }
}
