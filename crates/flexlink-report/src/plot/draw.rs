//! The drawing: axes, curves, markers and legend into SVG, and the frame of the plot area.

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::curves::{Marker, curve_styles, decimate, range, tick_label};
use super::figure::{Figure, Style};
use super::layout::{FONT_FAMILY, Layout, font, register_font};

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

pub(super) fn draw<DB: DrawingBackend>(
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
pub fn render_svg(fig: &Figure, style: Style) -> Result<(String, Frame), String> {
    register_font();
    let k = Layout::of(fig, style);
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
