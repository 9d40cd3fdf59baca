//! Time-series figures: drawn once as SVG, and the PNG rasterized from that SVG (resvg,
//! with the embedded font) at twice its size, so that the two are the same picture.

use std::sync::atomic::{AtomicU8, Ordering};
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

static STYLE: AtomicU8 = AtomicU8::new(0);

/// Set the style of every figure drawn from now on (the CLI's `--figure-style`).
pub fn set_style(style: Style) {
    STYLE.store(style as u8, Ordering::Relaxed);
}

/// The style figures are drawn in.
pub fn style() -> Style {
    match STYLE.load(Ordering::Relaxed) {
        1 => Style::Paper,
        _ => Style::Screen,
    }
}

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
const BUCKETS: usize = 2000;

/// Everything about a figure's size, in drawing units.
#[derive(Debug, Clone)]
struct Layout {
    /// Canvas (units).
    size: (u32, u32),
    /// The SVG's `width`/`height` attributes (with their unit).
    display: (String, String),
    /// Drawing units per CSS pixel (96 per inch).
    per_px: f64,
    title: bool,
    title_font: f64,
    tick_font: f64,
    axis_font: f64,
    legend_font: f64,
    stroke: u32,
    marker: f64,
    margin: u32,
    x_label_area: u32,
    y_label_area: u32,
    legend_row: u32,
    swatch: i32,
}

impl Layout {
    fn of(fig: &Figure) -> Layout {
        match style() {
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
    fn png_scale(&self) -> f32 {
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
fn font(em: f64) -> (&'static str, f64) {
    ("sans-serif", em * PLOTTERS_LINE)
}

/// The font the figures name, with fallbacks for a viewer without it.
pub const FONT_FAMILY: &str = "DejaVu Sans, Verdana, Arial, sans-serif";

fn register_font() {
    FONT.call_once(|| {
        // Embedded, so figures lay out the same on machines without system fonts.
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

/// A dash pattern (on, off) in CSS pixels; `None` is solid.
pub type Dash = Option<(f64, f64)>;

/// Dashes of the solid-flagged curves, in turn: solid, long dashes, dots, short dashes,
/// very long dashes (so that curves differ in greyscale too).
const SOLID_DASHES: [Dash; 5] = [
    None,
    Some((12.0, 5.0)),
    Some((2.0, 4.0)),
    Some((6.0, 3.0)),
    Some((16.0, 4.0)),
];
/// Dashes of the curves flagged dashed (references, nominal runs), in turn.
const DASHED_DASHES: [Dash; 3] = [Some((8.0, 5.0)), Some((3.0, 3.0)), Some((14.0, 6.0))];

/// A curve's marker shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// Filled circle.
    Circle,
    /// Filled triangle, point up.
    Triangle,
    /// Filled square.
    Square,
    /// Filled diamond.
    Diamond,
    /// Diagonal cross.
    Cross,
    /// Upright cross.
    Plus,
    /// Filled triangle, point down.
    TriangleDown,
    /// Open circle.
    Ring,
}

/// The markers, in the order curves take them.
pub const MARKERS: [Marker; 8] = [
    Marker::Circle,
    Marker::Triangle,
    Marker::Square,
    Marker::Diamond,
    Marker::Cross,
    Marker::Plus,
    Marker::TriangleDown,
    Marker::Ring,
];

/// How one curve is drawn: what a reader tells it apart by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurveStyle {
    /// Its colour.
    pub color: RGBColor,
    /// Its dash pattern.
    pub dash: Dash,
    /// Its marker.
    pub marker: Marker,
}

/// The curves' styles: the caller's colour, a dash by turn among the solid- or
/// dashed-flagged curves, and a marker by turn among all, so that within a figure no two
/// curves share (colour, dash, marker) as long as it has at most eight curves.
pub fn curve_styles(fig: &Figure) -> Vec<CurveStyle> {
    let (mut solid, mut dashed) = (0, 0);
    fig.series
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let dash = if s.dashed {
                dashed += 1;
                DASHED_DASHES[(dashed - 1) % DASHED_DASHES.len()]
            } else {
                solid += 1;
                SOLID_DASHES[(solid - 1) % SOLID_DASHES.len()]
            };
            CurveStyle {
                color: s.color,
                dash,
                marker: MARKERS[i % MARKERS.len()],
            }
        })
        .collect()
}

/// Tick text without "-0.0" or a dozen zeros: decimals from the axis' range, scientific
/// notation for very small or very large values, and a true minus sign (U+2212).
pub fn tick_label(v: f64, span: f64) -> String {
    let step = span / 8.0;
    if v.abs() < step * 1e-6 {
        return "0".to_string();
    }
    let magnitude = v.abs().max(step);
    let text = if !(1e-3..1e5).contains(&magnitude) {
        format!("{v:.1e}")
    } else {
        let decimals = (-step.log10().floor()).max(0.0) as usize;
        format!("{v:.decimals$}")
    };
    text.replace('-', "\u{2212}")
}

/// Legend entries per row: up to four, fewer when the labels are long (about 0.55 em
/// per character, plus the swatch).
fn legend_per_row(fig: &Figure, k: &Layout) -> usize {
    let longest = fig
        .series
        .iter()
        .map(|s| s.label.chars().count())
        .max()
        .unwrap_or(0);
    let entry = 0.56 * k.legend_font * longest as f64 + k.swatch as f64 + 1.2 * k.legend_font;
    let room = k.size.0 as f64 - k.y_label_area as f64;
    ((room / entry.max(1.0)) as usize).clamp(1, 4)
}

/// Markers per data curve.
const MARKS_PER_CURVE: usize = 10;

/// Marker `kind` of radius `r` (drawing units) at each of `spots`.
fn draw_markers<DB: DrawingBackend, CT: CoordTranslate>(
    area: &DrawingArea<DB, CT>,
    spots: &[CT::From],
    kind: Marker,
    r: i32,
    style: ShapeStyle,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    CT::From: Clone,
{
    let fill = style.filled();
    let h = r * 7 / 10;
    for p in spots {
        let at = EmptyElement::at(p.clone());
        match kind {
            Marker::Circle => area.draw(&(at + Circle::new((0, 0), r * 8 / 10, fill)))?,
            Marker::Ring => area.draw(&(at + Circle::new((0, 0), r * 8 / 10, style)))?,
            Marker::Square => area.draw(&(at + Rectangle::new([(-h, -h), (h, h)], fill)))?,
            Marker::Triangle => area.draw(
                &(at + Polygon::new(vec![(0, -r), (r, r * 7 / 10), (-r, r * 7 / 10)], fill)),
            )?,
            Marker::TriangleDown => area.draw(
                &(at + Polygon::new(vec![(0, r), (r, -r * 7 / 10), (-r, -r * 7 / 10)], fill)),
            )?,
            Marker::Diamond => {
                area.draw(&(at + Polygon::new(vec![(0, -r), (r, 0), (0, r), (-r, 0)], fill)))?
            }
            Marker::Cross => {
                area.draw(&(at + PathElement::new(vec![(-h, -h), (h, h)], style)))?;
                area.draw(
                    &(EmptyElement::at(p.clone())
                        + PathElement::new(vec![(-h, h), (h, -h)], style)),
                )?
            }
            Marker::Plus => {
                area.draw(&(at + PathElement::new(vec![(-r, 0), (r, 0)], style)))?;
                area.draw(
                    &(EmptyElement::at(p.clone()) + PathElement::new(vec![(0, -r), (0, r)], style)),
                )?
            }
        }
    }
    Ok(())
}

/// Where the plot frame is, in the SVG's CSS pixels (for the frame test).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Left.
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

/// A title without a baked-in figure number ("Fig. 3: ..." → "...").
fn drawn_title(title: &str) -> &str {
    match title.split_once(": ") {
        Some((head, rest)) if head.starts_with("Fig") && head.len() < 12 => rest,
        _ => title,
    }
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    fig: &Figure,
    k: &Layout,
) -> Result<Frame, String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let per_row = legend_per_row(fig, k);
    let rows = fig.series.len().div_ceil(per_row).max(1) as u32;
    let (plot_area, legend_area) =
        root.split_vertically(k.size.1 - rows * k.legend_row - k.margin / 2);
    let ((t0, t1), (y0, y1)) = range(fig);
    let decimated: Vec<Vec<(f64, f64)>> = fig.series.iter().map(|s| decimate(s.t, s.y)).collect();
    let mut builder = ChartBuilder::on(&plot_area);
    if k.title {
        builder.caption(drawn_title(&fig.title), font(k.title_font));
    }
    let mut chart = builder
        .margin(k.margin)
        .margin_right(k.margin * 5 / 2)
        .x_label_area_size(k.x_label_area)
        .y_label_area_size(k.y_label_area)
        .build_cartesian_2d(t0..t1, y0..y1)
        .map_err(err)?;
    let (x_span, y_span) = (t1 - t0, y1 - y0);
    let x_label = fig.x_label.as_deref().unwrap_or("t (s)");
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(fig.y_label.as_str())
        .label_style(font(k.tick_font))
        .axis_desc_style(font(k.axis_font))
        .axis_style(ShapeStyle::from(&BLACK).stroke_width((k.stroke / 2).max(1)))
        .set_all_tick_mark_size((k.per_px * 5.0) as i32)
        .light_line_style(WHITE.mix(0.0))
        .bold_line_style(RGBColor(0, 0, 0).mix(0.08))
        .x_label_formatter(&|v| tick_label(*v, x_span))
        .y_label_formatter(&|v| {
            if fig.y_log10 {
                format!("{:.0e}", 10f64.powf(*v)).replace('-', "\u{2212}")
            } else {
                tick_label(*v, y_span)
            }
        })
        .draw()
        .map_err(err)?;
    let styles = curve_styles(fig);
    // Dash lengths in stroke widths: `d` px at the screen's 2 px stroke.
    let dash_units = |d: (f64, f64)| {
        let per = k.stroke as f64 / 2.0;
        (((d.0 * per) as u32).max(1), ((d.1 * per) as u32).max(1))
    };
    let r = k.marker as i32;
    for (i, ((s, points), cs)) in fig.series.iter().zip(decimated).zip(&styles).enumerate() {
        let style = ShapeStyle::from(&s.color).stroke_width(k.stroke);
        // Markers offset along the curve by its number, so that coinciding curves still
        // show each one's markers.
        let spots: Vec<(f64, f64)> = if points.is_empty() {
            Vec::new()
        } else {
            (0..MARKS_PER_CURVE)
                .map(|j| {
                    let at = (j as f64 + 0.5 + 0.137 * i as f64).rem_euclid(MARKS_PER_CURVE as f64)
                        / MARKS_PER_CURVE as f64;
                    points[((at * points.len() as f64) as usize).min(points.len() - 1)]
                })
                .collect()
        };
        match cs.dash {
            Some(d) => {
                let (on, off) = dash_units(d);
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
        draw_markers(chart.plotting_area(), &spots, cs.marker, r, style).map_err(err)?;
    }
    // The legend in a band of its own below the plot: it never hides a curve.
    let left = k.y_label_area as i32;
    let width = (k.size.0 as i32 - left) / per_row as i32;
    for (i, (s, cs)) in fig.series.iter().zip(&styles).enumerate() {
        let (row, col) = ((i / per_row) as i32, (i % per_row) as i32);
        let (x, y) = (
            left + col * width,
            (k.legend_row as i32) / 2 + row * k.legend_row as i32,
        );
        let style = ShapeStyle::from(&s.color).stroke_width(k.stroke);
        let segment = vec![(x, y), (x + k.swatch, y)];
        match cs.dash {
            Some(d) => {
                let (on, off) = dash_units(d);
                legend_area
                    .draw(&DashedPathElement::new(segment, on, off, style))
                    .map_err(err)?
            }
            None => legend_area
                .draw(&PathElement::new(segment, style))
                .map_err(err)?,
        }
        draw_markers(&legend_area, &[(x + k.swatch / 2, y)], cs.marker, r, style).map_err(err)?;
        legend_area
            .draw(&Text::new(
                s.label.to_string(),
                (
                    x + k.swatch + (0.5 * k.legend_font) as i32,
                    y - (0.55 * k.legend_font) as i32,
                ),
                font(k.legend_font).into_font(),
            ))
            .map_err(err)?;
    }
    let (xs, ys) = chart.plotting_area().get_pixel_range();
    let px = |v: i32| (v as f64 / k.per_px).round() as i32;
    let frame = Frame {
        x0: px(xs.start),
        y0: px(ys.start),
        x1: px(xs.end),
        y1: px(ys.end),
        legend_top: px(legend_area.get_base_pixel().1),
    };
    root.present().map_err(err)?;
    Ok(frame)
}

fn hex(c: RGBColor) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

/// The figure as SVG text, and where its plot frame is (CSS pixels). The SVG names its
/// font with fallbacks, and carries each curve's (colour, dash, marker) in a
/// `<metadata>` element, one line per curve.
pub fn render_svg(fig: &Figure) -> Result<(String, Frame), String> {
    register_font();
    let k = Layout::of(fig);
    let mut svg = String::new();
    let frame = draw(
        SVGBackend::with_string(&mut svg, k.size).into_drawing_area(),
        fig,
        &k,
    )?;
    let (w, h) = k.size;
    let open = format!("<svg width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\"");
    if !svg.contains(&open) {
        return Err("the SVG backend wrote an unexpected header".into());
    }
    let mut meta = String::from("<metadata id=\"flexlink-curves\">\n");
    for (s, cs) in fig.series.iter().zip(curve_styles(fig)) {
        let dash = cs
            .dash
            .map_or("solid".to_string(), |d| format!("{},{}", d.0, d.1));
        let label = s
            .label
            .replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;");
        meta.push_str(&format!(
            "{}\t{dash}\t{:?}\t{label}\n",
            hex(cs.color),
            cs.marker
        ));
    }
    meta.push_str("</metadata>\n");
    let svg = svg
        .replacen(
            &open,
            &format!(
                "<svg width=\"{}\" height=\"{}\" viewBox=\"0 0 {w} {h}\"",
                k.display.0, k.display.1
            ),
            1,
        )
        .replace(
            "font-family=\"sans-serif\"",
            &format!("font-family=\"{FONT_FAMILY}\""),
        );
    let svg = match svg.find('>') {
        Some(end) => format!("{}\n{meta}{}", &svg[..=end], &svg[end + 1..]),
        None => svg,
    };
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

/// The figure's PDF, converted from its SVG (svg2pdf), the font embedded.
pub fn pdf(svg: &str) -> Result<Vec<u8>, String> {
    use svg2pdf::usvg;
    static DB: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    let db = DB
        .get_or_init(|| {
            let mut db = usvg::fontdb::Database::new();
            db.load_font_data(dejavu::sans::regular().to_vec());
            db.set_sans_serif_family("DejaVu Sans");
            Arc::new(db)
        })
        .clone();
    let options = usvg::Options {
        fontdb: db,
        font_family: "DejaVu Sans".to_string(),
        ..Default::default()
    };
    let tree = usvg::Tree::from_str(svg, &options).map_err(|e| e.to_string())?;
    // An SVG pixel is a CSS pixel, 1/96 in: a 3.5 in figure is a 3.5 in page.
    let page = svg2pdf::PageOptions { dpi: 96.0 };
    let pdf = svg2pdf::to_pdf(&tree, svg2pdf::ConversionOptions::default(), page)
        .map_err(|e| e.to_string())?;
    canonical_pdf(&pdf)
}

/// The PDF with every dictionary's keys in order: svg2pdf lists a page's resources in
/// hash-map order, which changes from process to process, and a run's files are the
/// same bytes on every run.
fn canonical_pdf(pdf: &[u8]) -> Result<Vec<u8>, String> {
    fn sorted(o: &mut lopdf::Object) {
        match o {
            lopdf::Object::Dictionary(d) => sort_dictionary(d),
            lopdf::Object::Stream(s) => sort_dictionary(&mut s.dict),
            lopdf::Object::Array(a) => a.iter_mut().for_each(sorted),
            _ => {}
        }
    }
    fn sort_dictionary(d: &mut lopdf::Dictionary) {
        let mut entries: Vec<(Vec<u8>, lopdf::Object)> =
            d.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
        entries.sort_by(|a, b| a.0.cmp(&b.0));
        for (_, v) in entries.iter_mut() {
            sorted(v);
        }
        *d = entries.into_iter().collect();
    }
    let mut doc = lopdf::Document::load_mem(pdf).map_err(|e| e.to_string())?;
    for o in doc.objects.values_mut() {
        sorted(o);
    }
    sort_dictionary(&mut doc.trailer);
    let mut out = Vec::with_capacity(pdf.len());
    doc.save_to(&mut out).map_err(|e| e.to_string())?;
    Ok(out)
}

/// Write `stem.svg`, `stem.png` (rasterized from it, at least [`PNG_MIN_WIDTH`] wide)
/// and `stem.pdf` (converted from it) into `out`, and the figure's caption (its title)
/// into `out`'s `figures.md`.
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
    let png = rasterize(&svg, Layout::of(fig).png_scale())
        .and_then(|p| p.encode_png().map_err(|e| e.to_string()))
        .map_err(|r| failed("png", r))?;
    let pdf = pdf(&svg).map_err(|r| failed("pdf", r))?;
    out.write(&format!("{stem}.svg"), svg.as_bytes())?;
    out.write(&format!("{stem}.png"), &png)?;
    out.write(&format!("{stem}.pdf"), &pdf)?;
    let mut captions = out
        .read("figures.md")
        .map(|b| String::from_utf8_lossy(&b).into_owned())
        .unwrap_or_else(|_| {
            "# Figures\n\nEach figure as SVG, PNG and PDF, with its caption.\n\n".into()
        });
    captions.push_str(&format!("- `{stem}` (.svg, .png, .pdf): {}\n", fig.title));
    out.write("figures.md", captions.as_bytes())?;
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
