//! The labelled comparison strip of a bench: one column per run (its tone-mapped image above
//! its false-colour relative-error map, `compare::error_map`), then the reference above the
//! error map's colour key. Labels are drawn with the embedded font (see [`crate::font`]).

use std::path::Path;

use anyhow::{Context, Result};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use skyport::compare::{error_map, REL_MSE_EPSILON};
use skyport::experiment::{compares_samplers_or_guiding, StrategyRun};
use skyport::film::Image;
use skyport::spectrum::linear_to_srgb;
use skyport::Rgb;

use crate::font::{self, FAMILY};

/// Black gap between columns and rows, in pixels.
const GAP: u32 = 6;
/// Height of the label band above each column.
const LABEL_BAND: u32 = 58;
const TITLE_PX: u32 = 22;
const DETAIL_PX: u32 = 17;

/// Writes the strip of `runs` and `reference` (all of one size) to `path` as PNG; images
/// are scaled by `2^exposure` before display encoding, error maps are not.
pub fn comparison_strip(path: &Path, runs: &[&StrategyRun], reference: &Image, reference_label: &str, exposure: f32) -> Result<()> {
    font::register()?;
    let full = compares_samplers_or_guiding(runs.iter().map(|r| r.technique));
    let (tw, th) = (reference.width, reference.height);
    let columns = runs.len() as u32 + 1;
    let width = columns * tw + (columns + 1) * GAP;
    let height = LABEL_BAND + 2 * th + 3 * GAP;
    let mut canvas = vec![0u8; width as usize * height as usize * 3];
    let column_x = |c: u32| GAP + c * (tw + GAP);
    let (image_y, map_y) = (LABEL_BAND + GAP, LABEL_BAND + 2 * GAP + th);
    for (c, r) in runs.iter().enumerate() {
        blit(&mut canvas, width, column_x(c as u32), image_y, tw, &display(&r.image.pixels, exposure));
        blit(&mut canvas, width, column_x(c as u32), map_y, tw, &display(&error_map(&r.image.pixels, &reference.pixels), 0.0));
    }
    let last = column_x(runs.len() as u32);
    blit(&mut canvas, width, last, image_y, tw, &display(&reference.pixels, exposure));
    blit(&mut canvas, width, last, map_y, tw, &display(&error_key(tw, th), 0.0));
    {
        let root = BitMapBackend::with_buffer(&mut canvas, (width, height)).into_drawing_area();
        let text = |s: &str, x: u32, y: u32, px: u32, anchor: HPos| -> Result<()> {
            // Shrink to the tile's width (Hack advances 0.6 em per character).
            let px = px.min(((tw.saturating_sub(8)) as f64 / (0.6 * s.chars().count().max(1) as f64)) as u32).max(8);
            let style = TextStyle::from((FAMILY, px as f64).into_font()).color(&WHITE).pos(Pos::new(anchor, VPos::Top));
            root.draw_text(s, &style, (x as i32, y as i32)).map_err(|e| anyhow::anyhow!("cannot draw text: {e}"))
        };
        for (c, r) in runs.iter().enumerate() {
            let x = column_x(c as u32) + tw / 2;
            text(&r.label(full), x, 8, TITLE_PX, HPos::Center)?;
            text(&format!("{}, relMSE {:.2e}", spp_label(r), r.metrics.rel_mse), x, 34, DETAIL_PX, HPos::Center)?;
        }
        text("reference", last + tw / 2, 8, TITLE_PX, HPos::Center)?;
        text(reference_label, last + tw / 2, 34, DETAIL_PX, HPos::Center)?;
        // The colour key's labels, over its dark upper half.
        let key_y = map_y + th / 2 - 3 * DETAIL_PX;
        text("relative squared error", last + tw / 2, key_y, DETAIL_PX, HPos::Center)?;
        text("1e-4", last + 8, key_y + 2 * DETAIL_PX, DETAIL_PX, HPos::Left)?;
        text("1e-2", last + tw / 2, key_y + 2 * DETAIL_PX, DETAIL_PX, HPos::Center)?;
        text("1", last + tw - 8, key_y + 2 * DETAIL_PX, DETAIL_PX, HPos::Right)?;
        root.present().map_err(|e| anyhow::anyhow!("cannot draw the strip: {e}"))?;
    }
    image::save_buffer(path, &canvas, width, height, image::ExtendedColorType::Rgb8).with_context(|| format!("cannot write {}", path.display()))
}

fn spp_label(r: &StrategyRun) -> String {
    match r.budget {
        skyport::experiment::Budget::Spp(n) => format!("{n} spp"),
        b @ skyport::experiment::Budget::Time(_) => format!("{} spp in {}", r.spp, b.label()),
    }
}

/// The colour key of [`error_map`] as a `w` x `h` tile: black above, and below a horizontal
/// ramp from relative squared error 1e-4 (left) to 1 (right), made by `error_map` itself
/// from pixel pairs of known error, so the key cannot drift from the map.
fn error_key(w: u32, h: u32) -> Vec<Rgb> {
    let ramp_top = h / 2 + 4;
    let ramp_bottom = (h * 3 / 4).max(ramp_top + 1);
    let reference = Rgb::ONE;
    let per_column: Vec<Rgb> = (0..w)
        .map(|x| {
            let e = 10f64.powf(-4.0 + 4.0 * x as f64 / (w.max(2) - 1) as f64);
            // error_map: mean over channels of d^2 / (ref^2 + eps) = e.
            let d = (e * (1.0 + REL_MSE_EPSILON)).sqrt() as f32;
            error_map(&[reference + Rgb::splat(d)], &[reference])[0]
        })
        .collect();
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| if (ramp_top..ramp_bottom).contains(&y) { per_column[x as usize] } else { Rgb::ZERO })
        .collect()
}

/// Linear RGB to 8-bit sRGB, scaled by `2^exposure` and clamped, NaN as 0: the encoding of
/// `image_io::write_png`, into a buffer instead of a file.
fn display(pixels: &[Rgb], exposure: f32) -> Vec<u8> {
    let scale = exposure.exp2();
    pixels
        .iter()
        .flat_map(|p| p.to_array())
        .map(|v| {
            let v = v * scale;
            (linear_to_srgb(if v.is_nan() { 0.0 } else { v }) * 255.0 + 0.5).clamp(0.0, 255.0) as u8
        })
        .collect()
}

/// Copies an RGB tile `tile_w` pixels wide into `canvas` (`canvas_w` wide) at (x0, y0).
fn blit(canvas: &mut [u8], canvas_w: u32, x0: u32, y0: u32, tile_w: u32, tile: &[u8]) {
    let row_bytes = tile_w as usize * 3;
    for (y, row) in tile.chunks_exact(row_bytes).enumerate() {
        let start = ((y0 as usize + y) * canvas_w as usize + x0 as usize) * 3;
        canvas[start..start + row_bytes].copy_from_slice(row);
    }
}
