//! References and measuring against them: the seed references are rendered with (`reference`,
//! `demo`), reading a reference image and reporting an image's error against it (`bench`,
//! `render --reference`, `compare`).

use std::path::Path;

use anyhow::{bail, Result};
use skyport::compare::ErrorMetrics;
use skyport::film::Image;
use skyport::image_io;
use skyport::Rgb;

/// Seed of references: unlike the default of `render` and `bench` (0), so that a reference
/// never shares random streams with the images measured against it.
pub const REFERENCE_SEED: u64 = 1_000_003;

/// Reads the reference image at `path` (any format `compare` reads; EXR for real use) and
/// checks that it is `size` pixels, with a message naming both sizes otherwise.
pub fn read_reference(path: &Path, size: (u32, u32)) -> Result<Image> {
    let (width, height, pixels) = image_io::read_rgb(path)?;
    if (width, height) != size {
        bail!(
            "the reference {} is {width}x{height} but the scene renders {}x{}: render the reference at the scene's size (or give --width/--height to match it)",
            path.display(),
            size.0,
            size.1
        );
    }
    Ok(Image { width, height, variance: vec![Rgb::ZERO; pixels.len()], pixels })
}

/// Prints the metrics as `skyport compare` does.
pub fn print_metrics(m: &ErrorMetrics) {
    println!("MSE        {:.6e}", m.mse);
    println!("RMSE       {:.6e}", m.rmse);
    println!("relMSE     {:.6e}", m.rel_mse);
    println!("mean ratio {:.6}", m.mean_ratio);
    println!("non-finite {}", m.non_finite);
}
