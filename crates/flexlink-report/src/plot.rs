//! Time-series figures: drawn once as SVG, and the PNG rasterized from that SVG (resvg,
//! with the embedded font) at twice its size, so that the two are the same picture.

use std::sync::{Arc, Once, OnceLock};

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use crate::{OutputDir, ReportError};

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

const SIZE: (u32, u32) = (960, 540);
/// The PNG's scale: 1920 x 1080 pixels, enough for print.
pub const PNG_SCALE: f32 = 2.0;
/// Height of the legend band below the plot, per row of entries.
const LEGEND_ROW: u32 = 26;
/// Legend entries per row.
const LEGEND_PER_ROW: usize = 4;
/// At most this many min/max buckets per series: the drawn envelope of a chattering
/// signal is kept, the file size is not proportional to the run length.
const BUCKETS: usize = 2000;

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // Embedded, so figures render on machines without system fonts.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

/// Min/max decimation: per bucket, the samples at the minimum and maximum, in order.
fn decimate(t: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let n = t.len().min(y.len());
    if n <= 2 * BUCKETS {
        return t.iter().copied().zip(y.iter().copied()).take(n).collect();
    }
    let per = n.div_ceil(BUCKETS);
    let mut out = Vec::with_capacity(2 * BUCKETS + 2);
    for start in (0..n).step_by(per) {
        let end = (start + per).min(n);
        let (mut lo, mut hi) = (start, start);
        for k in start..end {
            if y[k] < y[lo] {
                lo = k;
            }
            if y[k] > y[hi] {
                hi = k;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push((t[a], y[a]));
        if b != a {
            out.push((t[b], y[b]));
        }
    }
    out
}

fn range(fig: &Figure) -> ((f64, f64), (f64, f64)) {
    let mut t = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &fig.series {
        for (&ti, &yi) in s.t.iter().zip(s.y) {
            if ti.is_finite() && yi.is_finite() {
                t = (t.0.min(ti), t.1.max(ti));
                y = (y.0.min(yi), y.1.max(yi));
            }
        }
    }
    if !t.0.is_finite() {
        return ((0.0, 1.0), (-1.0, 1.0));
    }
    let pad = ((y.1 - y.0) * 0.05).max(1e-12 + 1e-6 * y.1.abs().max(y.0.abs()));
    ((t.0, t.1.max(t.0 + 1e-9)), (y.0 - pad, y.1 + pad))
}

/// The dash pattern of series number `i` among the solid ones (so that curves differ
/// in greyscale too): solid, long dashes, dots, dash-dot-like short dashes.
fn pattern(i: usize) -> Option<(u32, u32)> {
    [
        None,
        Some((12, 5)),
        Some((2, 4)),
        Some((6, 3)),
        Some((16, 4)),
    ][i % 5]
}

/// Tick text without "-0.0" or a dozen zeros: decimals from the axis' range, scientific
/// notation for very small or very large values.
pub fn tick_label(v: f64, span: f64) -> String {
    let step = span / 8.0;
    if v.abs() < step * 1e-6 {
        return "0".to_string();
    }
    let magnitude = v.abs().max(step);
    if !(1e-3..1e5).contains(&magnitude) {
        return format!("{v:.1e}");
    }
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    format!("{v:.decimals$}")
}

/// Legend entries per row: up to four, fewer when the labels are long (about 8 px per
/// character at 15 px, plus the swatch).
fn legend_per_row(fig: &Figure) -> usize {
    let longest = fig
        .series
        .iter()
        .map(|s| s.label.chars().count())
        .max()
        .unwrap_or(0);
    let entry = 8 * longest + 60;
    ((SIZE.0 as usize - 100) / entry.max(1)).clamp(1, LEGEND_PER_ROW)
}

/// Markers per data curve.
const MARKERS: usize = 10;

/// Marker `kind` (0 filled circle, 1 triangle, 2 cross) at each of `spots`.
fn draw_markers<DB: DrawingBackend, CT: CoordTranslate>(
    area: &mut DrawingArea<DB, CT>,
    spots: &[CT::From],
    kind: Option<usize>,
    style: ShapeStyle,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    CT::From: Clone,
{
    for p in spots {
        match kind {
            Some(0) => area.draw(&Circle::new(p.clone(), 4, style.filled()))?,
            Some(1) => area.draw(&TriangleMarker::new(p.clone(), 6, style.filled()))?,
            Some(_) => area.draw(&Cross::new(p.clone(), 5, style))?,
            None => {}
        }
    }
    Ok(())
}

/// Where the plot frame is, in the SVG's pixels (for the frame test).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Left, top, right, bottom.
    pub x0: i32,
    /// Top.
    pub y0: i32,
    /// Right.
    pub x1: i32,
    /// Bottom.
    pub y1: i32,
    /// Top of the legend band below the plot.
    pub legend_top: i32,
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &Figure) -> Result<Frame, String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let per_row = legend_per_row(fig);
    let rows = fig.series.len().div_ceil(per_row).max(1) as u32;
    let (plot_area, legend_area) = root.split_vertically(SIZE.1 - rows * LEGEND_ROW - 6);
    let ((t0, t1), (y0, y1)) = range(fig);
    let decimated: Vec<Vec<(f64, f64)>> = fig.series.iter().map(|s| decimate(s.t, s.y)).collect();
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(&fig.title, ("sans-serif", 24))
        .margin(14)
        .margin_right(34)
        .x_label_area_size(44)
        .y_label_area_size(84)
        .build_cartesian_2d(t0..t1, y0..y1)
        .map_err(err)?;
    let (x_span, y_span) = (t1 - t0, y1 - y0);
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc(fig.y_label.as_str())
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .light_line_style(WHITE.mix(0.0))
        .x_label_formatter(&|v| tick_label(*v, x_span))
        .y_label_formatter(&|v| {
            if fig.y_log10 {
                format!("{:.0e}", 10f64.powf(*v))
            } else {
                tick_label(*v, y_span)
            }
        })
        .draw()
        .map_err(err)?;
    let mut solid = 0;
    let mut swatches = Vec::with_capacity(fig.series.len());
    for (s, points) in fig.series.iter().zip(decimated) {
        let style = ShapeStyle::from(&s.color).stroke_width(2);
        let dash = if s.dashed {
            Some((8, 5))
        } else {
            solid += 1;
            pattern(solid - 1)
        };
        // Data curves carry a few markers too (shape by curve), offset along the curve so
        // that coinciding curves still show each marker.
        let marker = (!s.dashed).then_some((solid - 1) % 3);
        let spots: Vec<(f64, f64)> = match marker {
            Some(_) if !points.is_empty() => (0..MARKERS)
                .map(|j| {
                    let at = (j as f64 + 0.5 + 0.23 * (solid - 1) as f64) / MARKERS as f64;
                    points[((at * points.len() as f64) as usize).min(points.len() - 1)]
                })
                .collect(),
            _ => Vec::new(),
        };
        match dash {
            Some((on, off)) => {
                chart
                    .draw_series(DashedLineSeries::new(points, on, off, style))
                    .map_err(err)?;
            }
            None => {
                chart
                    .draw_series(LineSeries::new(points, style))
                    .map_err(err)?;
            }
        }
        draw_markers(&mut chart.plotting_area().clone(), &spots, marker, style).map_err(err)?;
        swatches.push((s.label.as_str(), style, dash, marker));
    }
    // The legend in a band of its own below the plot: it never hides a curve.
    let width = (SIZE.0 as i32 - 100) / per_row as i32;
    for (k, (label, style, dash, marker)) in swatches.into_iter().enumerate() {
        let (row, col) = ((k / per_row) as i32, (k % per_row) as i32);
        let (x, y) = (90 + col * width, 10 + row * LEGEND_ROW as i32);
        let segment = vec![(x, y), (x + 34, y)];
        match dash {
            Some((on, off)) => legend_area
                .draw(&DashedPathElement::new(segment, on, off, style))
                .map_err(err)?,
            None => legend_area
                .draw(&PathElement::new(segment, style))
                .map_err(err)?,
        }
        draw_markers(&mut legend_area.clone(), &[(x + 17, y)], marker, style).map_err(err)?;
        legend_area
            .draw(&Text::new(
                label.to_string(),
                (x + 42, y - 8),
                ("sans-serif", 15).into_font(),
            ))
            .map_err(err)?;
    }
    let (xs, ys) = chart.plotting_area().get_pixel_range();
    let frame = Frame {
        x0: xs.start,
        y0: ys.start,
        x1: xs.end,
        y1: ys.end,
        legend_top: legend_area.get_base_pixel().1,
    };
    root.present().map_err(err)?;
    Ok(frame)
}

/// The figure as SVG text, and where its plot frame is.
pub fn render_svg(fig: &Figure) -> Result<(String, Frame), String> {
    register_font();
    let mut svg = String::new();
    let frame = draw(
        SVGBackend::with_string(&mut svg, SIZE).into_drawing_area(),
        fig,
    )?;
    Ok((svg, frame))
}

/// The fonts resvg may use: the embedded DejaVu Sans, as `sans-serif`.
fn fonts() -> Arc<resvg::usvg::fontdb::Database> {
    static FONTS: OnceLock<Arc<resvg::usvg::fontdb::Database>> = OnceLock::new();
    FONTS
        .get_or_init(|| {
            let mut db = resvg::usvg::fontdb::Database::new();
            db.load_font_data(dejavu::sans::regular().to_vec());
            db.set_sans_serif_family("DejaVu Sans");
            Arc::new(db)
        })
        .clone()
}

/// Rasterize SVG text at `scale`: the pixels and their PNG encoding.
pub fn rasterize(svg: &str, scale: f32) -> Result<resvg::tiny_skia::Pixmap, String> {
    let options = resvg::usvg::Options {
        fontdb: fonts(),
        font_family: "DejaVu Sans".to_string(),
        ..Default::default()
    };
    let tree = resvg::usvg::Tree::from_str(svg, &options).map_err(|e| e.to_string())?;
    let size = tree
        .size()
        .to_int_size()
        .scale_by(scale)
        .ok_or("empty figure")?;
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or("figure too large to rasterize")?;
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    Ok(pixmap)
}

/// Write `stem.svg` and `stem.png` (rasterized from it) into `out`.
pub fn save(out: &OutputDir, stem: &str, fig: &Figure) -> Result<(), ReportError> {
    let failed = |ext: &str, reason: String| ReportError::Plot {
        path: out
            .target()
            .join(format!("{stem}.{ext}"))
            .display()
            .to_string(),
        reason,
    };
    let (svg, _) = render_svg(fig).map_err(|r| failed("svg", r))?;
    let png = rasterize(&svg, PNG_SCALE)
        .and_then(|p| p.encode_png().map_err(|e| e.to_string()))
        .map_err(|r| failed("png", r))?;
    out.write(&format!("{stem}.svg"), svg.as_bytes())?;
    out.write(&format!("{stem}.png"), &png)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_the_envelope() {
        let t: Vec<f64> = (0..100_000).map(|k| k as f64).collect();
        let y: Vec<f64> = (0..100_000)
            .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let d = decimate(&t, &y);
        assert!(d.len() <= 2 * BUCKETS + 2);
        assert!(d.iter().any(|p| p.1 == 1.0) && d.iter().any(|p| p.1 == -1.0));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
    }
}
