//! Writing a render's images: the EXR (settings and sample counts in its header) and its PNG
//! preview, or a PNG alone (`render`, `merge`).

use std::path::Path;

use anyhow::{bail, Result};
use skyport::image_io;

/// Checks that `output` ends in .exr or .png.
pub fn output_kind(output: &Path) -> Result<()> {
    match output.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("exr" | "png") => Ok(()),
        _ => bail!("output {} must end in .exr or .png", output.display()),
    }
}

/// Writes the EXR (with `attributes` in its header) and its PNG preview, or only a PNG.
pub fn write_outputs(output: &Path, image: &skyport::film::Image, exposure: f32, attributes: &[(String, String)]) -> Result<()> {
    let ext = output.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    match ext.as_str() {
        "exr" => {
            let attributes: Vec<(&str, String)> = attributes.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
            image_io::write_exr_with_attributes(output, image.width, image.height, &image.pixels, &attributes)?;
            image_io::write_png(&output.with_extension("png"), image.width, image.height, &image.pixels, exposure)?;
        }
        "png" => image_io::write_png(output, image.width, image.height, &image.pixels, exposure)?,
        _ => bail!("output {} must end in .exr or .png", output.display()),
    }
    Ok(())
}
