//! The one font of every picture the CLI draws (plots, labelled strips).
//!
//! Text must look the same on every machine, including CI's fresh one with no fonts
//! installed, so nothing is looked up on the system: the font is Hack Regular (MIT-style
//! Hack/Bitstream Vera licence), embedded at compile time by the `epaint_default_fonts`
//! crate, and handed to plotters' `ab_glyph` text backend under the family name [`FAMILY`].

use std::sync::OnceLock;

use anyhow::{anyhow, Result};
use plotters::style::FontStyle;

/// The font family to name in plotters text styles.
pub const FAMILY: &str = "sans-serif";

/// Registers the embedded font with plotters (once per process).
pub fn register() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, epaint_default_fonts::HACK_REGULAR).is_ok());
    if ok {
        Ok(())
    } else {
        Err(anyhow!("the embedded font (Hack Regular) could not be loaded"))
    }
}
