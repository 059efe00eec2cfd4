//! Shared set-up for charts drawn with plotters (`mercury plot`, `cargo xtask chart`), behind
//! the `plot` feature so that drivers do not build plotters.

use std::sync::OnceLock;

use plotters::style::{FontStyle, register_font};

/// DejaVu Sans (Bitstream Vera licence, see `assets/DejaVuSans-LICENSE.txt`), embedded so
/// that bitmap text works on any machine: plotters' bitmap backend panics when it has no
/// font to draw text with.
pub static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Registers [`FONT`] as plotters' "sans-serif" once per process; must run before anything
/// is drawn. The error says that the embedded font is invalid.
pub fn register_fonts() -> Result<(), String> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        register_font("sans-serif", FontStyle::Normal, FONT).map_err(|_| "the embedded font is invalid".to_string())
    })
    .clone()
}
