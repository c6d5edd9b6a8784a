//! PNG files of the report's charts: drawn by [`super::plot`] into an RGB buffer in memory and
//! encoded with the `png` crate, so a chart is either whole or not written at all.

use super::plot::{register_font, Chart, PlotError};
use plotters::prelude::*;

/// The chart as PNG bytes.
pub fn render(chart: &Chart) -> Result<Vec<u8>, PlotError> {
    register_font();
    let (w, h) = chart.size();
    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        chart.draw(&root)?;
        root.present()?;
    }
    encode(&rgb, w, h).map_err(|e| PlotError(format!("PNG encoding: {e}")))
}

fn encode(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Default);
    let mut writer = enc.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(out)
}
