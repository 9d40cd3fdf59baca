//! Histograms of a study's metrics over its runs.

use std::fmt::Write;

use super::escape;

/// Histograms of each metric over the runs of a study (failed runs left out).
pub fn histograms(metrics: &[(&str, Vec<f64>)]) -> String {
    let mut html = String::from("<div class=\"histograms\">");
    for (name, values) in metrics {
        let values: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        let _ = write!(
            html,
            "<figure class=\"hist\">{}",
            histogram(values.as_slice())
        );
        let _ = write!(
            html,
            "<figcaption>{} ({} runs)</figcaption></figure>",
            escape(name),
            values.len()
        );
    }
    html.push_str("</div>");
    html
}

fn histogram(values: &[f64]) -> String {
    let (w, h, bins) = (320.0, 160.0, 20usize);
    let mut svg = format!("<svg viewBox=\"0 0 {w} {h}\" role=\"img\">");
    if values.is_empty() {
        svg.push_str("<text x=\"10\" y=\"80\">no runs</text></svg>");
        return svg;
    }
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = if hi > lo { hi - lo } else { 1.0 };
    let mut counts = vec![0usize; bins];
    for v in values {
        let b = (((v - lo) / span) * bins as f64).floor() as usize;
        counts[b.min(bins - 1)] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64;
    // Room on the left for the count axis.
    let (x0, y0, pw, ph) = (34.0, 10.0, w - 44.0, h - 40.0);
    let _ = write!(
        svg,
        "<line x1=\"{x0}\" y1=\"{y0}\" x2=\"{x0}\" y2=\"{yb}\" class=\"axis\"/>\
         <text x=\"{tx}\" y=\"{ty0}\" text-anchor=\"end\">{top}</text>\
         <text x=\"{tx}\" y=\"{yb}\" text-anchor=\"end\">0</text>\
         <text x=\"8\" y=\"{ym}\" transform=\"rotate(-90 8 {ym})\" text-anchor=\"middle\">count</text>",
        yb = y0 + ph,
        tx = x0 - 4.0,
        ty0 = y0 + 8.0,
        ym = y0 + ph / 2.0,
    );
    for (i, &c) in counts.iter().enumerate() {
        let bh = ph * c as f64 / top;
        let _ = write!(
            svg,
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{bh:.1}\" class=\"bar\"/>",
            x0 + pw * i as f64 / bins as f64 + 0.5,
            y0 + ph - bh,
            pw / bins as f64 - 1.0
        );
    }
    let _ = write!(
        svg,
        "<line x1=\"{x0}\" y1=\"{y}\" x2=\"{x1}\" y2=\"{y}\" class=\"axis\"/>\
         <text x=\"{x0}\" y=\"{ty}\">{lo}</text><text x=\"{x1}\" y=\"{ty}\" text-anchor=\"end\">{hi}</text></svg>",
        y = y0 + ph,
        x1 = x0 + pw,
        ty = h - 12.0,
        lo = crate::plot::tick_label(lo, span),
        hi = crate::plot::tick_label(hi, span),
    );
    svg
}
