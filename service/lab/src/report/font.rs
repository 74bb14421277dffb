//! The bundled font, DejaVu Sans 2.37 (`service/assets/DejaVuSans.ttf`,
//! Bitstream Vera / Arev licence in `service/assets/DejaVuSans-LICENSE.txt`).
//!
//! plotters is built with its `ab_glyph` text backend, which loads no
//! system fonts; the TTF is compiled into the binary with
//! [`include_bytes!`] and registered once per process under the family name
//! [`FONT_FAMILY`], so a fresh machine needs no font installed.

use std::sync::OnceLock;

use plotters::style::FontStyle;

use super::PlotError;

/// The family name the embedded font is registered under. It is plotters'
/// generic sans-serif name, so plotters' own default text styles (tick
/// labels, legends) use the embedded font too.
pub const FONT_FAMILY: &str = "sans-serif";

/// DejaVu Sans, unmodified.
static FONT_TTF: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Whether registration succeeded, decided by the first call.
static REGISTERED: OnceLock<bool> = OnceLock::new();

/// Registers the embedded font with plotters under [`FONT_FAMILY`] (for
/// every style: plotters falls back to the normal face for bold and
/// italic). Idempotent and thread-safe: the work is done by the first call,
/// later calls return its outcome. Every plotting function of this module
/// calls it; call it yourself only to draw with plotters directly.
///
/// # Errors
///
/// [`PlotError::Font`] if the embedded TTF cannot be parsed.
pub fn ensure_font() -> Result<(), PlotError> {
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_TTF).is_ok()
    });
    if ok { Ok(()) } else { Err(PlotError::Font) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registration_is_idempotent() {
        assert_eq!(ensure_font(), Ok(()));
        assert_eq!(ensure_font(), Ok(()));
        let handles: Vec<_> = (0..4).map(|_| std::thread::spawn(ensure_font)).collect();
        for h in handles {
            assert_eq!(h.join().ok(), Some(Ok(())));
        }
    }

    #[test]
    fn embedded_font_is_a_truetype_file() {
        // TrueType outlines start with the sfnt version 0x00010000.
        assert_eq!(&FONT_TTF[..4], &[0, 1, 0, 0]);
        assert!(FONT_TTF.len() > 100_000);
    }
}
