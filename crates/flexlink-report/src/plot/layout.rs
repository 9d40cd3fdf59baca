//! A figure's sizes (canvas, fonts, strokes, margins) for its style, and the embedded font.

use std::sync::Once;

use plotters::prelude::*;

use super::figure::{Figure, Style};

/// The screen figure's size in CSS pixels.
const SCREEN: (f64, f64) = (960.0, 540.0);
/// The PNG's scale for a screen figure: 1920 x 1080 pixels.
pub const PNG_SCALE: f32 = 2.0;
/// Least width of any figure's PNG (px): enough for print.
pub const PNG_MIN_WIDTH: u32 = 1920;
/// Drawing units per CSS pixel on screen: plotters draws on an integer grid, so the
/// canvas is this much finer than the display and `viewBox` scales it back (0.1 px).
const FINE: f64 = 10.0;
/// At most this many min/max buckets per series: the drawn envelope of a chattering
/// signal is kept, the file size is not proportional to the run length.
pub(super) const BUCKETS: usize = 2000;

/// Everything about a figure's size, in drawing units.
#[derive(Debug, Clone)]
pub(super) struct Layout {
    /// Canvas (units).
    pub(super) size: (u32, u32),
    /// The SVG's `width`/`height` attributes (with their unit).
    pub(super) display: (String, String),
    /// Drawing units per CSS pixel (96 per inch).
    pub(super) per_px: f64,
    pub(super) title: bool,
    pub(super) title_font: f64,
    pub(super) tick_font: f64,
    pub(super) axis_font: f64,
    pub(super) legend_font: f64,
    pub(super) stroke: u32,
    pub(super) marker: f64,
    pub(super) margin: u32,
    pub(super) x_label_area: u32,
    pub(super) y_label_area: u32,
    pub(super) legend_row: u32,
    pub(super) swatch: i32,
}

impl Layout {
    pub(super) fn of(fig: &Figure, style: Style) -> Layout {
        match style {
            Style::Screen => {
                let u = FINE;
                Layout {
                    size: ((SCREEN.0 * u) as u32, (SCREEN.1 * u) as u32),
                    display: (format!("{}", SCREEN.0), format!("{}", SCREEN.1)),
                    per_px: u,
                    title: true,
                    title_font: 20.0 * u,
                    tick_font: 14.0 * u,
                    axis_font: 15.0 * u,
                    legend_font: 14.0 * u,
                    stroke: (2.0 * u) as u32,
                    marker: 5.0 * u,
                    margin: (14.0 * u) as u32,
                    x_label_area: (46.0 * u) as u32,
                    y_label_area: (88.0 * u) as u32,
                    legend_row: (26.0 * u) as u32,
                    swatch: (56.0 * u) as i32,
                }
            }
            Style::Paper => {
                // One unit is 0.01 pt; a point is 1/72 in, a CSS pixel 1/96 in.
                let pt = 100.0;
                let (w_in, h_in) = if fig.series.len() > 4 {
                    (7.16, 2.6)
                } else {
                    (3.5, 2.45)
                };
                Layout {
                    size: ((w_in * 72.0 * pt) as u32, (h_in * 72.0 * pt) as u32),
                    display: (format!("{w_in}in"), format!("{h_in}in")),
                    per_px: pt * 72.0 / 96.0,
                    title: false,
                    title_font: 9.0 * pt,
                    tick_font: 8.0 * pt,
                    axis_font: 8.5 * pt,
                    legend_font: 8.0 * pt,
                    stroke: pt as u32,
                    marker: 2.6 * pt,
                    margin: (5.0 * pt) as u32,
                    x_label_area: (24.0 * pt) as u32,
                    y_label_area: (40.0 * pt) as u32,
                    legend_row: (11.0 * pt) as u32,
                    swatch: (26.0 * pt) as i32,
                }
            }
        }
    }

    /// The PNG's scale: at least [`PNG_MIN_WIDTH`] pixels across.
    pub(super) fn png_scale(&self) -> f32 {
        // The rasterizer rounds the CSS size down before scaling it.
        let css_width = (self.size.0 as f64 / self.per_px).floor().max(1.0);
        if css_width * PNG_SCALE as f64 >= PNG_MIN_WIDTH as f64 {
            PNG_SCALE
        } else {
            ((PNG_MIN_WIDTH as f64 + 0.5) / css_width) as f32
        }
    }
}

static FONT: Once = Once::new();

/// plotters writes `font-size` as the size it is given over 1.24 (its size is a line
/// height): the sizes of a [`Layout`] are the em sizes the reader sees.
const PLOTTERS_LINE: f64 = 1.24;

/// A plotters font of em size `em`.
pub(super) fn font(em: f64) -> (&'static str, f64) {
    ("sans-serif", em * PLOTTERS_LINE)
}

/// The font the figures name, with fallbacks for a viewer without it.
pub const FONT_FAMILY: &str = "DejaVu Sans, Verdana, Arial, sans-serif";

pub(super) fn register_font() {
    FONT.call_once(|| {
        // Embedded, so figures lay out the same on machines without system fonts.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}
