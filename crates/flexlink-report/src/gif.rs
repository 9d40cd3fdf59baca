//! `flexlink animate`: the link's motion as an animated GIF for slides and READMEs, each
//! frame drawn as SVG and rasterized like the figures.

use std::fmt::Write;

use crate::motion::LinkMotion;
use crate::plot::rasterize;

/// Most frames of one GIF (its memory is frames x size^2 bytes while encoding).
pub const MAX_GIF_FRAMES: usize = 1000;
/// Largest side of a GIF (pixels).
pub const MAX_GIF_SIZE: u32 = 1200;

/// Frame `i` as SVG of `size` pixels: the link, `theta_ref`, the time and the exaggeration.
fn frame_svg(m: &LinkMotion, i: usize, size: u32, title: &str) -> String {
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{size}\" height=\"{size}\" viewBox=\"-1.25 -1.25 2.5 2.5\">\
         <rect x=\"-1.25\" y=\"-1.25\" width=\"2.5\" height=\"2.5\" fill=\"#ffffff\"/>\
         <g transform=\"scale(1,-1)\">\
         <circle r=\"1.12\" fill=\"none\" stroke=\"#e4e4e4\" stroke-width=\"0.01\"/>\
         <line x2=\"{:.4}\" y2=\"{:.4}\" stroke=\"#999999\" stroke-width=\"0.012\" stroke-dasharray=\"0.04 0.03\"/>\
         <line x2=\"{:.4}\" y2=\"{:.4}\" stroke=\"#0072b2\" stroke-width=\"0.012\" stroke-dasharray=\"0.05 0.04\"/>\
         <polyline fill=\"none\" stroke=\"#d55e00\" stroke-width=\"0.035\" stroke-linecap=\"round\" points=\"",
        m.theta_ref[i].cos(),
        m.theta_ref[i].sin(),
        m.theta[i].cos(),
        m.theta[i].sin(),
    );
    let beam = m.beam(i);
    for (x, y) in &beam {
        let _ = write!(svg, "{x:.4},{y:.4} ");
    }
    let (tx, ty) = beam.last().copied().unwrap_or((1.0, 0.0));
    let _ = write!(
        svg,
        "\"/><circle cx=\"{tx:.4}\" cy=\"{ty:.4}\" r=\"0.04\" fill=\"#d55e00\"/>\
         <circle r=\"0.09\" fill=\"#333333\"/></g>\
         <text x=\"-1.18\" y=\"-1.1\" font-family=\"sans-serif\" font-size=\"0.09\" fill=\"#222222\">{}</text>\
         <text x=\"-1.18\" y=\"1.17\" font-family=\"sans-serif\" font-size=\"0.085\" fill=\"#222222\">t = {:.2} s · θ = {:.3} rad · deflection × {}</text></svg>",
        crate::html::escape(title),
        m.t[i],
        m.theta[i],
        m.exaggeration
    );
    svg
}

/// The GIF of `m`, `size` pixels square, `fps` frames per second, looping.
pub fn encode(m: &LinkMotion, size: u32, fps: f64, title: &str) -> Result<Vec<u8>, String> {
    if m.t.is_empty() {
        return Err("no frames".to_string());
    }
    let side = u16::try_from(size).map_err(|_| "size too large".to_string())?;
    let delay = (100.0 / fps).round().clamp(2.0, 1000.0) as u16; // hundredths of a second
    let mut out = Vec::new();
    {
        let mut encoder =
            gif::Encoder::new(&mut out, side, side, &[]).map_err(|e| e.to_string())?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(|e| e.to_string())?;
        for i in 0..m.t.len() {
            let pixmap = rasterize(&frame_svg(m, i, size, title), 1.0)?;
            let mut rgba = pixmap.take();
            let mut frame = gif::Frame::from_rgba_speed(side, side, &mut rgba, 10);
            frame.delay = delay;
            encoder.write_frame(&frame).map_err(|e| e.to_string())?;
        }
    }
    Ok(out)
}
