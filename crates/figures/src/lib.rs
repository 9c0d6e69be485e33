//! PNG figures for the examples of the msph workspace: the DejaVu Sans font committed in
//! `assets/fonts` (Bitstream Vera licence, `assets/fonts/DejaVu-LICENSE`), registered with
//! plotters so that text needs no system font library, and the pieces of a figure the
//! examples share.

use plotters::style::FontStyle;

/// The committed DejaVu Sans.
pub static FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// Registers [`FONT`] as "sans-serif" once per process; later calls do nothing.
///
/// # Errors
/// When the font does not parse (a damaged checkout); the figures then lose their labels.
pub fn register_font() -> Result<(), String> {
    static RESULT: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    RESULT
        .get_or_init(|| {
            plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).map_err(|_| {
                "the font in crates/figures/assets is not a valid TrueType font".to_string()
            })
        })
        .clone()
}
