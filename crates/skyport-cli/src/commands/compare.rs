//! `skyport compare`: an image against a reference, as numbers and an error map.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Args;
use skyport::compare::{compare, error_map};
use skyport::image_io;

use crate::measure::print_metrics;

/// Options of `skyport compare`.
#[derive(Args)]
pub struct CompareArgs {
    /// The image to measure.
    image: PathBuf,
    /// The reference image.
    reference: PathBuf,
    /// Write a false-colour map of the per-pixel relative error (PNG).
    #[arg(long)]
    error_map: Option<PathBuf>,
    /// Also compare the float bits of every channel: print `bit-identical yes` or how many
    /// pixels differ, and fail (exit status 1) unless all are equal. EXR headers (sample counts,
    /// pass ranges) are not compared, only the pixels.
    #[arg(long)]
    exact: bool,
}

/// Runs `skyport compare`.
pub fn run(args: CompareArgs) -> Result<()> {
    let (aw, ah, a) = image_io::read_rgb(&args.image)?;
    let (bw, bh, b) = image_io::read_rgb(&args.reference)?;
    if (aw, ah) != (bw, bh) {
        bail!("{} is {aw}x{ah} but the reference {} is {bw}x{bh}", args.image.display(), args.reference.display());
    }
    let m = compare(&a, &b)?;
    print_metrics(&m);
    let bits = |p: &skyport::Rgb| p.to_array().map(f32::to_bits);
    let differ = if args.exact { a.iter().zip(&b).filter(|(p, q)| bits(p) != bits(q)).count() } else { 0 };
    if args.exact {
        if differ == 0 {
            println!("bit-identical yes ({} pixels)", a.len());
        } else {
            println!("bit-identical no ({differ} of {} pixels differ)", a.len());
        }
    }
    if let Some(path) = &args.error_map {
        image_io::write_png(path, aw, ah, &error_map(&a, &b), 0.0)?;
        eprintln!("wrote {}", path.display());
    }
    if args.exact && differ != 0 {
        bail!("{} and {} differ in {differ} of {} pixels", args.image.display(), args.reference.display(), a.len());
    }
    Ok(())
}
