//! How each curve is told apart (colour, dash, marker), its decimation, the axes' ranges and tick text.

use plotters::prelude::*;

use super::figure::Figure;
use super::layout::BUCKETS;

/// Min/max decimation: per bucket, the samples at the minimum and maximum, in order.
pub(super) fn decimate(t: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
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

pub(super) fn range(fig: &Figure) -> ((f64, f64), (f64, f64)) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::layout::BUCKETS;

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
