//! What a figure holds: its series, labels and the figure style (screen or print).

use plotters::prelude::*;

/// One line of a figure.
#[derive(Debug, Clone)]
pub struct Series<'a> {
    /// Legend text.
    pub label: String,
    /// Times (s).
    pub t: &'a [f64],
    /// Values, one per time.
    pub y: &'a [f64],
    /// Line colour.
    pub color: RGBColor,
    /// Dashed instead of solid.
    pub dashed: bool,
}

/// A single-panel time-series figure.
#[derive(Debug, Clone)]
pub struct Figure<'a> {
    /// Title above the panel.
    pub title: String,
    /// Label of the vertical axis, with its unit.
    pub y_label: String,
    /// Label of the horizontal axis, with its unit (`t (s)` when `None`).
    pub x_label: Option<String>,
    /// The series hold log10 of the values: ticks are labelled with the values.
    pub y_log10: bool,
    /// The lines.
    pub series: Vec<Series<'a>>,
}

/// Colours that stay distinguishable in print and for most colour-blind readers.
/// (Okabe–Ito.) Number 4, grey, is for reference lines.
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 86, 86),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
];

/// The colour number of data curve `i`: the palette without the reference grey.
pub fn curve_color(i: usize) -> usize {
    const CURVES: [usize; 6] = [0, 1, 2, 3, 5, 6];
    CURVES[i % CURVES.len()]
}

/// A solid or dashed line in the palette's colour number `color`.
pub fn line<'a>(label: &str, t: &'a [f64], y: &'a [f64], color: usize, dashed: bool) -> Series<'a> {
    Series {
        label: label.to_string(),
        t,
        y,
        color: PALETTE[color % PALETTE.len()],
        dashed,
    }
}

/// How figures are laid out: `Screen` (960 × 540 px with a title) or `Paper` (a journal
/// column: 3.5 in, or 7.16 in across two columns for more than four curves; fonts of
/// 8 pt and more at print size; no title — the caption goes to `figures.md` and the
/// report).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Style {
    /// For a screen and the HTML report.
    #[default]
    Screen,
    /// For print.
    Paper,
}
