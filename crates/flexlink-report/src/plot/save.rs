//! A figure written as SVG, PNG and PDF into an output directory, its caption into `figures.md`.

use super::draw::render_svg;
use super::figure::Figure;
use super::layout::Layout;
use super::pdf::pdf;
use super::raster::rasterize;
use crate::{ReportDir, ReportError};

/// Write `stem.svg`, `stem.png` (rasterized from it, at least [`PNG_MIN_WIDTH`](super::PNG_MIN_WIDTH) wide)
/// and `stem.pdf` (converted from it) into `out`, and the figure's caption (its title)
/// into `out`'s `figures.md`.
pub fn save(out: &ReportDir, stem: &str, fig: &Figure) -> Result<(), ReportError> {
    let failed = |ext: &str, reason: String| ReportError::Plot {
        path: out
            .target()
            .join(format!("{stem}.{ext}"))
            .display()
            .to_string(),
        reason,
    };
    let (svg, _) = render_svg(fig, out.style()).map_err(|r| failed("svg", r))?;
    let png = rasterize(&svg, Layout::of(fig, out.style()).png_scale())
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
