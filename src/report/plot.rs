//! Time-series figures, each written as SVG and PNG.

use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{OutputDir, ReportError};

/// One line of a figure.
#[derive(Debug, Clone)]
pub struct Series<'a> {
    pub label: String,
    pub t: &'a [f64],
    pub y: &'a [f64],
    pub color: RGBColor,
    pub dashed: bool,
}

/// A single-panel time-series figure.
#[derive(Debug, Clone)]
pub struct Figure<'a> {
    pub title: String,
    pub y_label: String,
    pub series: Vec<Series<'a>>,
}

/// Colours that stay distinguishable in print and for most colour-blind readers.
pub const PALETTE: [RGBColor; 5] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 86, 86),
];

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

/// The corner whose legend-sized box covers the fewest data points, so that the
/// legend hides as little as possible.
fn emptiest_corner(
    series: &[Vec<(f64, f64)>],
    (t0, t1): (f64, f64),
    (y0, y1): (f64, f64),
    entries: usize,
) -> (SeriesLabelPosition, usize) {
    let width = 0.45 * (t1 - t0);
    let height = legend_fraction(entries) * (y1 - y0);
    let corners = [
        (
            SeriesLabelPosition::UpperRight,
            (t1 - width, t1),
            (y1 - height, y1),
        ),
        (
            SeriesLabelPosition::LowerRight,
            (t1 - width, t1),
            (y0, y0 + height),
        ),
        (
            SeriesLabelPosition::UpperLeft,
            (t0, t0 + width),
            (y1 - height, y1),
        ),
        (
            SeriesLabelPosition::LowerLeft,
            (t0, t0 + width),
            (y0, y0 + height),
        ),
    ];
    let count = |(tx, ty): &((f64, f64), (f64, f64))| {
        series
            .iter()
            .flatten()
            .filter(|(t, y)| *t >= tx.0 && *t <= tx.1 && *y >= ty.0 && *y <= ty.1)
            .count()
    };
    corners
        .into_iter()
        .map(|(p, tx, ty)| (p, count(&(tx, ty))))
        .min_by_key(|(_, n)| *n)
        .unwrap_or((SeriesLabelPosition::UpperRight, 0))
}

/// Height of the legend box as a fraction of the plot height.
fn legend_fraction(entries: usize) -> f64 {
    (0.08 + 0.06 * entries as f64).min(0.6)
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &Figure) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let ((t0, t1), (y0, mut y1)) = range(fig);
    let decimated: Vec<Vec<(f64, f64)>> = fig.series.iter().map(|s| decimate(s.t, s.y)).collect();
    let (mut legend_at, covered) =
        emptiest_corner(&decimated, (t0, t1), (y0, y1), fig.series.len());
    if covered > 0 {
        // Every corner has data: make room above the curves instead.
        let f = legend_fraction(fig.series.len());
        y1 += f / (1.0 - f) * (y1 - y0);
        legend_at = SeriesLabelPosition::UpperRight;
    }
    let mut chart = ChartBuilder::on(&root)
        .caption(&fig.title, ("sans-serif", 24))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(72)
        .build_cartesian_2d(t0..t1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc(fig.y_label.as_str())
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(err)?;
    for (s, points) in fig.series.iter().zip(decimated) {
        let color = s.color;
        let style = ShapeStyle::from(&color).stroke_width(2);
        let anno = if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(points, 8, 5, style))
                .map_err(err)?
        } else {
            chart
                .draw_series(LineSeries::new(points, style))
                .map_err(err)?
        };
        anno.label(s.label.as_str()).legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2))
        });
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(legend_at)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Write `stem.svg` and `stem.png` into `out`.
pub fn save(out: &OutputDir, stem: &str, fig: &Figure) -> Result<(), ReportError> {
    register_font();
    for ext in ["svg", "png"] {
        let name = format!("{stem}.{ext}");
        let staged = out.file(&name)?;
        let result = if ext == "svg" {
            draw(SVGBackend::new(&staged, SIZE).into_drawing_area(), fig)
        } else {
            draw(BitMapBackend::new(&staged, SIZE).into_drawing_area(), fig)
        };
        if let Err(reason) = result {
            let _ = std::fs::remove_file(&staged);
            return Err(ReportError::Plot {
                path: out.target().join(&name).display().to_string(),
                reason,
            });
        }
    }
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
