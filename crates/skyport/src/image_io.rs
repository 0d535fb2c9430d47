//! Reading and writing images: HDR/EXR and 8-bit formats in, OpenEXR and PNG out.
//!
//! Reading: Radiance `.hdr` and OpenEXR give float data, taken as linear RGB; PNG and JPEG give
//! 8- or 16-bit data, sRGB-decoded unless read as [`ColorEncoding::Linear`] (Mitsuba's
//! `raw`). [`read_image`] rejects empty images and texels that are NaN, infinite or negative,
//! naming the file and texel; [`read_rgb`] reads any image unchecked, for comparing renders.
//!
//! Writing: [`write_exr`] (linear float32 RGB, optionally with text attributes in the header,
//! see [`write_exr_with_attributes`] and [`read_exr_attributes`]) and [`write_png`] (sRGB
//! 8-bit with an exposure). Both write a temporary file beside the target and rename it over
//! the target, so an interrupted write never leaves a truncated image behind.

use std::path::{Path, PathBuf};

use image::DynamicImage;

use crate::materials::{Bitmap, Encoding8};
use crate::spectrum::{linear_to_srgb, srgb_to_linear};
use crate::{Rgb, SceneError};

/// How the stored values of an image map to linear values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ColorEncoding {
    /// The values are sRGB-encoded (decoded with the sRGB curve), whatever the format.
    Srgb,
    /// The values are linear (Mitsuba's `raw`): integers are only divided by their maximum.
    Linear,
    /// sRGB for integer formats (8/16-bit PNG, JPEG), linear for float formats (HDR, EXR).
    Auto,
}

/// Why an image could not be read or written. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    /// The file could not be opened, read or created.
    #[error("{}: {cause}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error (in the message, so not also a `source`: the CLI prints
        /// the whole chain).
        cause: std::io::Error,
    },
    /// The file is not an image in a supported format, or its data is corrupt.
    #[error("{}: cannot decode image: {message}", path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// What the decoder said.
        message: String,
    },
    /// The image has no pixels.
    #[error("{}: image has zero size ({width} x {height})", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
    /// A texel is NaN, infinite or negative.
    #[error("{}: texel (x {x}, y {y}) is {what} ({value:?})", path.display())]
    BadTexel {
        /// The file.
        path: PathBuf,
        /// Column of the texel (0 = left).
        x: u32,
        /// Row of the texel (0 = top).
        y: u32,
        /// "NaN", "infinite" or "negative".
        what: &'static str,
        /// The offending channel values (R, G, B, and alpha where present).
        value: Vec<f32>,
    },
    /// The image has no alpha channel, but one was asked for.
    #[error("{}: image has no alpha channel", path.display())]
    NoAlpha {
        /// The file.
        path: PathBuf,
    },
    /// The pixel buffer given for writing does not match the size.
    #[error("{}: {len} pixels given for a {width} x {height} image", path.display())]
    SizeMismatch {
        /// The file.
        path: PathBuf,
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// Number of pixels given.
        len: usize,
    },
    /// The encoder failed.
    #[error("{}: cannot write image: {message}", path.display())]
    Encode {
        /// The file.
        path: PathBuf,
        /// What the encoder said.
        message: String,
    },
}

impl ImageError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            ImageError::Io { path, .. }
            | ImageError::Decode { path, .. }
            | ImageError::Empty { path, .. }
            | ImageError::BadTexel { path, .. }
            | ImageError::NoAlpha { path }
            | ImageError::SizeMismatch { path, .. }
            | ImageError::Encode { path, .. } => path,
        }
    }

    /// The message without the file name (for diagnostics that name the file separately).
    pub fn message_without_path(&self) -> String {
        let full = self.to_string();
        let prefix = format!("{}: ", self.path().display());
        full.strip_prefix(&prefix).map(str::to_string).unwrap_or(full)
    }
}

impl From<ImageError> for SceneError {
    fn from(e: ImageError) -> Self {
        SceneError::new(e.path(), None, e.message_without_path())
    }
}

/// A decoded image: colour, and alpha where the file has an alpha channel.
#[derive(Clone, Debug)]
pub struct DecodedImage {
    /// Linear RGB (grey images are replicated to three channels).
    pub rgb: Bitmap,
    /// The alpha channel as a grey bitmap (linear, in all three channels), if the file has one.
    pub alpha: Option<Bitmap>,
    /// True when the file stores floats (HDR, EXR), false for integer formats.
    pub is_float: bool,
}

/// Reads an image as linear RGB, checking that it is non-empty and every texel is finite and
/// non-negative.
pub fn read_image(path: &Path, encoding: ColorEncoding) -> Result<Bitmap, ImageError> {
    Ok(read_image_channels(path, encoding)?.rgb)
}

/// Reads the alpha channel of an image as a grey bitmap (alpha in all three channels).
/// Errors when the image has no alpha channel.
pub fn read_image_alpha(path: &Path) -> Result<Bitmap, ImageError> {
    read_image_channels(path, ColorEncoding::Linear)?
        .alpha
        .ok_or_else(|| ImageError::NoAlpha { path: path.to_path_buf() })
}

/// Reads colour and alpha of an image, with the same checks as [`read_image`].
pub fn read_image_channels(path: &Path, encoding: ColorEncoding) -> Result<DecodedImage, ImageError> {
    let img = decode(path)?;
    let (width, height) = (img.width(), img.height());
    if width == 0 || height == 0 {
        return Err(ImageError::Empty { path: path.to_path_buf(), width, height });
    }
    let decoded = convert(img, encoding);
    check_texels(path, &decoded.rgb, decoded.alpha.as_ref())?;
    Ok(decoded)
}

/// Reads any supported image as linear RGB without checking its values (NaN and negative
/// texels are kept), for comparing rendered images. Float formats are read as stored, integer
/// formats sRGB-decoded. Returns `(width, height, texels)`, row 0 at the top.
pub fn read_rgb(path: &Path) -> Result<(u32, u32, Vec<Rgb>), ImageError> {
    let img = decode(path)?;
    let b = convert(img, ColorEncoding::Auto).rgb;
    Ok((b.width(), b.height(), b.to_rgb_vec()))
}

/// Reads an OpenEXR (or any float) image's RGB as stored, unchecked; see [`read_rgb`].
pub fn read_exr_rgb(path: &Path) -> Result<(u32, u32, Vec<Rgb>), ImageError> {
    let img = decode(path)?;
    let b = convert(img, ColorEncoding::Linear).rgb;
    Ok((b.width(), b.height(), b.to_rgb_vec()))
}

/// Writes linear RGB as an OpenEXR file of 32-bit floats (row 0 at the top).
pub fn write_exr(path: &Path, width: u32, height: u32, pixels: &[Rgb]) -> Result<(), ImageError> {
    write_exr_with_attributes(path, width, height, pixels, &[])
}

/// Writes linear RGB as an OpenEXR file of 32-bit floats (row 0 at the top), with the text
/// attributes `(name, value)` in its header (such as skyport's `skyport.spp`), atomically.
pub fn write_exr_with_attributes(
    path: &Path,
    width: u32,
    height: u32,
    pixels: &[Rgb],
    attributes: &[(&str, String)],
) -> Result<(), ImageError> {
    use exr::prelude::*;
    check_len(path, width, height, pixels)?;
    let w = width as usize;
    let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
        let p = pixels[y * w + x];
        (p.x, p.y, p.z)
    });
    let mut layer_attributes = LayerAttributes::default();
    for (name, value) in attributes {
        let text = |s: &str| Text::from_bytes_unchecked(s.as_bytes().into());
        layer_attributes.other.insert(text(name), AttributeValue::Text(text(value)));
    }
    let image = Image::from_layer(Layer::new((w, height as usize), layer_attributes, Encoding::default(), channels));
    write_atomically(path, |tmp| {
        image.write().to_file(tmp).map_err(|e| match e {
            exr::error::Error::Io(source) => ImageError::Io { path: path.to_path_buf(), cause: source },
            other => ImageError::Encode { path: path.to_path_buf(), message: other.to_string() },
        })
    })
}

/// The text attributes of an OpenEXR file's first header, as `(name, value)` sorted by name
/// (values that are not text are left out). Reads only the header.
pub fn read_exr_attributes(path: &Path) -> Result<Vec<(String, String)>, ImageError> {
    let meta = exr::meta::MetaData::read_from_file(path, false).map_err(|e| match e {
        exr::error::Error::Io(source) => ImageError::Io { path: path.to_path_buf(), cause: source },
        other => ImageError::Decode { path: path.to_path_buf(), message: other.to_string() },
    })?;
    let header = meta.headers.first().ok_or_else(|| ImageError::Decode { path: path.to_path_buf(), message: "no header".into() })?;
    let text = |t: &exr::meta::attribute::Text| String::from_utf8_lossy(t.bytes()).into_owned();
    let mut out: Vec<(String, String)> = header
        .own_attributes
        .other
        .iter()
        .chain(&header.shared_attributes.other)
        .filter_map(|(k, v)| match v {
            exr::meta::attribute::AttributeValue::Text(t) => Some((text(k), text(t))),
            _ => None,
        })
        .collect();
    out.sort();
    Ok(out)
}

/// Runs `write` on a temporary path beside `path` (same folder, so the rename is atomic on
/// one file system), then renames it to `path`; removes the temporary file on failure.
pub fn write_atomically<E: From<ImageError>>(path: &Path, write: impl FnOnce(&Path) -> Result<(), E>) -> Result<(), E> {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(format!(".{}.tmp", std::process::id()));
    let tmp = path.with_file_name(name);
    match write(&tmp) {
        Ok(()) => std::fs::rename(&tmp, path).map_err(|source| {
            let _ = std::fs::remove_file(&tmp);
            E::from(ImageError::Io { path: path.to_path_buf(), cause: source })
        }),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// Writes linear RGB as an 8-bit sRGB PNG, scaled by `2^exposure_stops` first and clamped to
/// [0, 1]; NaN becomes 0.
pub fn write_png(
    path: &Path,
    width: u32,
    height: u32,
    pixels: &[Rgb],
    exposure_stops: f32,
) -> Result<(), ImageError> {
    check_len(path, width, height, pixels)?;
    let scale = exposure_stops.exp2();
    let mut bytes = Vec::with_capacity(pixels.len() * 3);
    for p in pixels {
        for v in [p.x, p.y, p.z] {
            let v = v * scale;
            let v = if v.is_nan() { 0.0 } else { v };
            bytes.push((linear_to_srgb(v) * 255.0 + 0.5).clamp(0.0, 255.0) as u8);
        }
    }
    let img = image::RgbImage::from_raw(width, height, bytes).ok_or_else(|| ImageError::SizeMismatch {
        path: path.to_path_buf(),
        width,
        height,
        len: pixels.len(),
    })?;
    write_atomically(path, |tmp| {
        img.save_with_format(tmp, image::ImageFormat::Png).map_err(|e| match e {
            image::ImageError::IoError(source) => ImageError::Io { path: path.to_path_buf(), cause: source },
            other => ImageError::Encode { path: path.to_path_buf(), message: other.to_string() },
        })
    })
}

fn check_len(path: &Path, width: u32, height: u32, pixels: &[Rgb]) -> Result<(), ImageError> {
    if width == 0 || height == 0 {
        return Err(ImageError::Empty { path: path.to_path_buf(), width, height });
    }
    if pixels.len() as u64 != width as u64 * height as u64 {
        return Err(ImageError::SizeMismatch { path: path.to_path_buf(), width, height, len: pixels.len() });
    }
    Ok(())
}

/// Largest width or height of an image skyport reads.
pub const MAX_IMAGE_SIDE: u32 = 1 << 16;
/// Most texels of an image skyport reads (2^27: a 16k x 8k environment map). Each becomes
/// 12 bytes of linear RGB, and as many again for an alpha channel.
pub const MAX_IMAGE_TEXELS: u64 = 1 << 27;
/// Most memory a decoder may allocate for one image (2 GiB: 2^27 RGBA float texels).
pub const MAX_IMAGE_BYTES: u64 = 2 << 30;

fn decode(path: &Path) -> Result<DynamicImage, ImageError> {
    let io_err = |source| ImageError::Io { path: path.to_path_buf(), cause: source };
    let open = || image::ImageReader::open(path).map_err(io_err)?.with_guessed_format().map_err(io_err);
    let reader = open()?;
    if reader.format().is_none() {
        return Err(ImageError::Decode {
            path: path.to_path_buf(),
            message: "unknown image format (supported: PNG, JPEG, Radiance HDR, OpenEXR)".into(),
        });
    }
    let decode_err = |e: image::ImageError| match e {
        image::ImageError::IoError(source) => ImageError::Io { path: path.to_path_buf(), cause: source },
        other => ImageError::Decode { path: path.to_path_buf(), message: other.to_string() },
    };
    // The header first: a header claiming a gigantic image is an error, not an attempt to
    // allocate it (found by fuzzing: a 19-byte PNG header asked for 275 GB, a 53-byte one for
    // 16384 x 65536 texels, 4 GiB to decode and 12 GiB as floats).
    let (width, height) = open()?.into_dimensions().map_err(decode_err)?;
    if width as u64 * height as u64 > MAX_IMAGE_TEXELS || width > MAX_IMAGE_SIDE || height > MAX_IMAGE_SIDE {
        return Err(ImageError::Decode {
            path: path.to_path_buf(),
            message: format!("{width} x {height} texels is more than skyport reads (at most {MAX_IMAGE_TEXELS} texels, {MAX_IMAGE_SIDE} a side)"),
        });
    }
    let mut reader = reader;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIDE);
    limits.max_image_height = Some(MAX_IMAGE_SIDE);
    limits.max_alloc = Some(MAX_IMAGE_BYTES);
    reader.limits(limits);
    reader.decode().map_err(decode_err)
}

fn convert(img: DynamicImage, encoding: ColorEncoding) -> DecodedImage {
    let (width, height) = (img.width(), img.height());
    let n = width as usize * height as usize;
    let bitmap = |texels: Vec<Rgb>| Bitmap::new(width, height, texels);
    match img {
        DynamicImage::ImageLuma8(_)
        | DynamicImage::ImageLumaA8(_)
        | DynamicImage::ImageRgb8(_)
        | DynamicImage::ImageRgba8(_) => {
            // Kept as 8-bit codes: the bitmap decodes them through the same table at lookup.
            let has_alpha = img.color().has_alpha();
            let rgba = img.into_rgba8();
            let codes = match encoding {
                ColorEncoding::Linear => Encoding8::Linear,
                _ => Encoding8::Srgb,
            };
            let mut rgb = Vec::with_capacity(n);
            let mut alpha = Vec::with_capacity(if has_alpha { n } else { 0 });
            for p in rgba.pixels() {
                rgb.push([p[0], p[1], p[2], 0]);
                if has_alpha {
                    alpha.push([p[3], p[3], p[3], 0]);
                }
            }
            DecodedImage {
                rgb: Bitmap::from_bytes(width, height, rgb, codes),
                alpha: has_alpha.then(|| Bitmap::from_bytes(width, height, alpha, Encoding8::Linear)),
                is_float: false,
            }
        }
        DynamicImage::ImageRgb32F(_) | DynamicImage::ImageRgba32F(_) => {
            let has_alpha = img.color().has_alpha();
            let rgba = img.into_rgba32f();
            let decode = |v: f32| match encoding {
                ColorEncoding::Srgb => srgb_to_linear(v),
                _ => v,
            };
            let mut rgb = Vec::with_capacity(n);
            let mut alpha = Vec::with_capacity(if has_alpha { n } else { 0 });
            for p in rgba.pixels() {
                rgb.push(Rgb::new(decode(p[0]), decode(p[1]), decode(p[2])));
                if has_alpha {
                    alpha.push(Rgb::splat(p[3]));
                }
            }
            DecodedImage { rgb: bitmap(rgb), alpha: has_alpha.then(|| bitmap(alpha)), is_float: true }
        }
        other => {
            // 16-bit integer formats (and anything newer): through 16-bit RGBA.
            let has_alpha = other.color().has_alpha();
            let rgba = other.into_rgba16();
            let decode = |v: u16| {
                let v = v as f32 / 65535.0;
                match encoding {
                    ColorEncoding::Linear => v,
                    _ => srgb_to_linear(v),
                }
            };
            let mut rgb = Vec::with_capacity(n);
            let mut alpha = Vec::with_capacity(if has_alpha { n } else { 0 });
            for p in rgba.pixels() {
                rgb.push(Rgb::new(decode(p[0]), decode(p[1]), decode(p[2])));
                if has_alpha {
                    alpha.push(Rgb::splat(p[3] as f32 / 65535.0));
                }
            }
            DecodedImage { rgb: bitmap(rgb), alpha: has_alpha.then(|| bitmap(alpha)), is_float: false }
        }
    }
}

fn check_texels(path: &Path, rgb: &Bitmap, alpha: Option<&Bitmap>) -> Result<(), ImageError> {
    let bad = |v: f32| !v.is_finite() || v < 0.0;
    for (i, c) in rgb.texels().enumerate() {
        let a = alpha.map(|a| a.get(i).x);
        if bad(c.x) || bad(c.y) || bad(c.z) || a.is_some_and(bad) {
            let mut value = vec![c.x, c.y, c.z];
            value.extend(a);
            let what = if value.iter().any(|v| v.is_nan()) {
                "NaN"
            } else if value.iter().any(|v| v.is_infinite()) {
                "infinite"
            } else {
                "negative"
            };
            let w = rgb.width() as usize;
            return Err(ImageError::BadTexel {
                path: path.to_path_buf(),
                x: (i % w) as u32,
                y: (i / w) as u32,
                what,
                value,
            });
        }
    }
    Ok(())
}
