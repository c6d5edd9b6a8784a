//! PNG files of the report's charts: drawn by [`super::plot`] into an RGB buffer in memory and
//! encoded with the `png` crate, so a chart is either whole or not written at all.

use super::plot::{register_font, Chart, PlotError};
use plotters::prelude::*;

/// The chart as PNG bytes.
pub fn render(chart: &Chart) -> Result<Vec<u8>, PlotError> {
    render_on(chart, &mut Vec::new())
}

/// The chart as PNG bytes, drawn on `canvas` (resized as needed): a report reuses one canvas
/// for all its charts instead of faulting in a fresh few megabytes for each.
pub fn render_on(chart: &Chart, canvas: &mut Vec<u8>) -> Result<Vec<u8>, PlotError> {
    register_font();
    let (w, h) = chart.size();
    // The chart paints its own white background over whatever the canvas held.
    canvas.resize(w as usize * h as usize * 3, 0);
    {
        let root = BitMapBackend::with_buffer(canvas, (w, h)).into_drawing_area();
        chart.draw(&root)?;
        root.present()?;
    }
    encode(canvas, w, h).map_err(|e| PlotError(format!("PNG encoding: {e}")))
}

/// Encodes an RGB buffer as PNG bytes.
pub fn encode(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    // fdeflate, with rows predicted from the row above: charts are mostly flat colour and
    // vertical lines, so most filtered bytes are zero. A third faster than the default filter.
    enc.set_compression(png::Compression::Fast);
    enc.set_filter(png::FilterType::Up);
    let mut writer = enc.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(out)
}
