//! The figures' one typeface, DejaVu Sans from the `dejavu` crate, registered with
//! plotters once per process under [`FAMILY`]. Text is rasterised from these
//! bytes (plotters' `ab_glyph` feature), never from a system font, so a fresh
//! machine draws the same pixels.

use plotters::style::{FontStyle, register_font};
use std::sync::Once;

/// The family name the figures ask plotters for.
pub const FAMILY: &str = "sans-serif";

static REGISTER: Once = Once::new();

/// Registers the regular and bold faces (idempotent, cheap after the first call).
pub fn ensure() {
    REGISTER.call_once(|| {
        // The bytes are a valid TrueType file shipped by the crate; a failure here
        // would leave text undrawn (plotters then reports a font error per label).
        let _ = register_font(FAMILY, FontStyle::Normal, dejavu::sans::regular());
        let _ = register_font(FAMILY, FontStyle::Bold, dejavu::sans::bold());
    });
}
