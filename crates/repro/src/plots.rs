//! Figures with plotters, as PNG and SVG. Text uses DejaVu Sans compiled into the binary
//! (no system fonts needed); see `assets/DejaVuSans-LICENSE.txt`.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;
use std::sync::Once;

static FONT: Once = Once::new();

/// Registers the embedded font once per process.
pub fn register_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../assets/DejaVuSans.ttf");
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| ())
            .expect("embedded DejaVu Sans is a valid font");
    });
}

/// Line colours, one per case in order (black first).
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(0, 0, 0),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

pub type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// The series' legend as every figure draws it: on white at 85 %, framed in black, in the
/// sans-serif font at `font_size`, at `position`.
pub fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    font_size: u32,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", font_size))
        .position(position)
        .draw()?;
    Ok(())
}

/// Draws a figure twice, as `<stem>.png` and `<stem>.svg`, with the same drawing code
/// (one closure per backend type).
pub fn png_and_svg(
    stem: &Path,
    size: (u32, u32),
    draw_png: &dyn Fn(DrawingArea<BitMapBackend, Shift>) -> DrawResult,
    draw_svg: &dyn Fn(DrawingArea<SVGBackend, Shift>) -> DrawResult,
) -> anyhow::Result<()> {
    let (png, svg) = (stem.with_extension("png"), stem.with_extension("svg"));
    draw_png(BitMapBackend::new(&png, size).into_drawing_area())
        .map_err(|e| anyhow::anyhow!("drawing {}: {e}", png.display()))?;
    draw_svg(SVGBackend::new(&svg, size).into_drawing_area())
        .map_err(|e| anyhow::anyhow!("drawing {}: {e}", svg.display()))?;
    Ok(())
}
