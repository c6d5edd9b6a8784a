//! Inline SVG of the report's charts for the HTML pages: the same drawing as the PNG files
//! ([`super::plot`]), as markup. Text stays text (the browser's sans-serif renders it), and
//! plotters escapes every string it writes.

use super::plot::{register_font, Chart, PlotError};
use plotters::prelude::*;

/// The chart as an `<svg>` element for embedding in HTML: no XML declaration and no namespace
/// attribute (HTML puts `<svg>` in the SVG namespace by itself), so the page names no URL.
pub fn render(chart: &Chart) -> Result<String, PlotError> {
    register_font();
    let size = chart.size();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        chart.draw(&root)?;
        root.present()?;
    }
    Ok(svg.replacen(r#" xmlns="http://www.w3.org/2000/svg""#, "", 1))
}
